"""Records the title of every figure a command saves (issue 35: every figure has one), for the
tests that run commands: ``with recording_figure_titles() as figures: main(argv)`` gives a list of
(file, title)."""
from __future__ import annotations

import contextlib

import pytest


def figure_title(fig) -> str:
    """The figure's title: its suptitle, else the titles of its axes (a one-panel figure's)."""
    title = fig._suptitle.get_text() if fig._suptitle is not None else ""
    return title or " / ".join(a.get_title() for a in fig.axes if a.get_title())


@contextlib.contextmanager
def recording_figure_titles():
    from matplotlib.figure import Figure
    figures: list[tuple[str, str]] = []
    save = Figure.savefig

    def recording_savefig(fig, fname, *args, **kwargs):
        figures.append((str(fname), figure_title(fig)))
        return save(fig, fname, *args, **kwargs)

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(Figure, "savefig", recording_savefig)
        yield figures


def untitled(figures: list[tuple[str, str]]) -> list[str]:
    """The files of the figures saved without a title."""
    return [name for name, title in figures if not title.strip()]
