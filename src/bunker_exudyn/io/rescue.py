"""Writing results so that nothing computed is lost when the target cannot take them (issue 18).

A write into the asked folder that fails with an OSError (full disk, file system turned
read-only, folder removed) is repeated into a new folder next to it, then into one in the
system's temporary folder; the caller says where the results went, in one line.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import time
from pathlib import Path
from typing import Callable


class ResultsLost(OSError):
    """No folder took the results (the target and every rescue folder failed); one line."""


def rescue_folders(out: Path) -> list[Path]:
    """Where results go when ``out`` cannot take them: a new folder next to it, then one in the
    system's temporary folder (both named for the time and process, so nothing is overwritten)."""
    stamp = f"{time.strftime('%Y%m%d-%H%M%S')}-{os.getpid()}"
    return [out.parent / f"{out.name}.rescued-{stamp}",
            Path(tempfile.gettempdir()) / f"bunker-exudyn-rescued-{out.name}-{stamp}"]


def _reason(exc: OSError) -> str:
    return exc.strerror or " ".join(str(exc).split())


def write_with_rescue(write: Callable[[Path], object], out: Path) -> tuple[Path, str | None]:
    """``write(out)``, or, if that raises an OSError, ``write(folder)`` for the first
    :func:`rescue_folders` folder that takes it.

    Returns (the folder written, None) or (the rescue folder, why ``out`` failed). Raises
    :class:`ResultsLost` naming every folder tried when none took the results.
    """
    try:
        write(out)
        return out, None
    except OSError as exc:
        first = _reason(exc)
    tried = [f"{out} ({first})"]
    for folder in rescue_folders(out):
        try:
            write(folder)
        except OSError as exc:
            tried.append(f"{folder} ({_reason(exc)})")
            shutil.rmtree(folder, ignore_errors=True)  # a new folder of this call: no half-written leftovers
            continue
        return folder, first
    raise ResultsLost(f"cannot write the results to {'; nor to '.join(tried)}: they are lost")
