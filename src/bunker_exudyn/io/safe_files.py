"""One way to write a file: every result, summary, plot, export, ledger and cache entry of the
toolkit is written through :func:`atomic_target` (or its two shorthands).

The content goes to a private temporary file in the target's folder, created exclusively under an
unpredictable name (``.<name>.bunker-tmp-<random><suffix>``), so nothing planted in the folder is written through;
that file is then renamed over the target in one step. So:

* a reader (or a kill -9) sees the old file or the new one, never half a file;
* a symlink planted at the target is replaced by the new file, never followed: nothing outside
  the folder changes;
* a target that exists and is neither a regular file nor a symlink (a folder, a FIFO, a device
  node) is refused with :class:`UnsafeTarget`, a one-line bad-input error;
* a write that fails removes its temporary file; :func:`remove_stale_temporaries` clears those a
  killed process left.
"""
from __future__ import annotations

import contextlib
import os
import secrets
import stat
import time
from pathlib import Path
from typing import Iterator

from bunker_exudyn.schema import InputError

#: Part of the name of every temporary file this module makes (``.<target name><mark><random>``).
TEMP_MARK = ".bunker-tmp-"


class UnsafeTarget(InputError, OSError):
    """The file to write exists and is not a regular file (a folder, a FIFO, a device node).
    Bad input (one line) and a failed write at once, so that a run's results then go to the
    rescue folder (:mod:`bunker_exudyn.io.rescue`) instead of being lost."""


def check_target(path: str | os.PathLike[str]) -> Path:
    """``path`` as a Path if it can be written (absent, a regular file or a symlink, which is
    replaced); UnsafeTarget otherwise."""
    path = Path(path)
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return path
    if not (stat.S_ISREG(mode) or stat.S_ISLNK(mode)):
        raise UnsafeTarget(f"{path}: exists and is not a regular file; not written over")
    return path


def _new_private_file(path: Path) -> Path:
    """A new empty file beside ``path`` under an unpredictable name, created exclusively (never
    an existing file or a link), with the permissions the umask gives a new file."""
    for _ in range(100):
        # ends in the target's suffix: writers that choose the format by the name (Pillow) see it
        candidate = path.parent / f".{path.name}{TEMP_MARK}{secrets.token_hex(8)}{path.suffix}"
        try:
            os.close(os.open(candidate, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o666))
        except FileExistsError:
            continue
        return candidate
    raise FileExistsError(f"{path.parent}: cannot make a temporary file")


@contextlib.contextmanager
def atomic_target(path: str | os.PathLike[str]) -> Iterator[Path]:
    """Yield a fresh private file in ``path``'s folder (created, empty) to write the content to;
    on leaving without an exception it is synced and renamed over ``path``, on an exception
    removed. The folder is created if needed."""
    path = check_target(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    temporary = _new_private_file(path)
    try:
        yield temporary
        with open(temporary, "rb+") as written:  # the content on disk before the rename
            os.fsync(written.fileno())
        check_target(path)  # still nothing but a file or a link at the target
        os.replace(temporary, path)
    except BaseException:
        with contextlib.suppress(OSError):
            temporary.unlink()
        raise


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write ``data`` to ``path`` through :func:`atomic_target`; returns the path."""
    with atomic_target(path) as temporary:
        with open(temporary, "wb") as out:
            out.write(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` through :func:`atomic_target`; returns the path."""
    return write_bytes_atomic(path, text.encode(encoding, errors="replace"))


def save_figure(fig, path: str | os.PathLike[str], **savefig_kwargs) -> Path:
    """``fig.savefig`` to ``path`` through :func:`atomic_target` (the format from ``path``'s suffix)."""
    path = Path(path)
    with atomic_target(path) as temporary:
        fig.savefig(temporary, format=path.suffix.lstrip(".") or "png", **savefig_kwargs)
    return path


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> list[Path]:
    """Remove the temporary files of this module in ``folder`` (not below it) that no process is
    writing any more: those not modified for an hour. Returns what was removed; errors are
    ignored (a folder that cannot be listed, a file another process removed)."""
    removed = []
    with contextlib.suppress(OSError):
        for entry in os.scandir(folder):
            if TEMP_MARK not in entry.name or not entry.is_file(follow_symlinks=False):
                continue
            with contextlib.suppress(OSError):
                if time.time() - entry.stat(follow_symlinks=False).st_mtime > 3600.0:
                    os.unlink(entry.path)
                    removed.append(Path(entry.path))
    return removed
