"""The sweep's append-only ledger (``DIR/ledger.jsonl``) and its atomic file writes: what makes an
interrupted sweep resume where it stopped.
"""
from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from bunker_exudyn.io.rescue import ResultsLost
from bunker_exudyn.studies.runs.sweep.spec import SweepError
from bunker_exudyn.io.safe_files import check_target, write_text_atomic


LEDGER_NAME = "ledger.jsonl"


def json_safe(value: Any) -> Any:
    """NaN and inf -> None (strict JSON), recursively."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


class Ledger:
    """Append-only JSON-lines record of a sweep; one ``write`` + ``fsync`` per line.

    Parameters
    ----------
    path : Path
        ``DIR/ledger.jsonl``. [-]
    """

    def __init__(self, path: Path) -> None:
        self.path = path

    def _exists(self) -> bool:
        """Whether the ledger is there, as a regular file. A symlink at its name (the sweep makes
        none) is removed, not its target: the ledger is never read or written through a link
        planted in the folder. Any other kind of file is refused (UnsafeTarget, one line)."""
        if self.path.is_symlink():
            self.path.unlink()
        check_target(self.path)
        return self.path.exists()

    def _open(self, flags: int) -> int:
        """A descriptor of the ledger opened with ``flags``, never through a link (O_NOFOLLOW:
        one planted between :meth:`_exists` and here fails with ELOOP)."""
        return os.open(self.path, flags | getattr(os, "O_NOFOLLOW", 0), 0o644)

    def _complete_lines(self) -> bytes:
        """The file up to its last newline (a torn last line from a power cut is not a record)."""
        if not self._exists():
            return b""
        fd = self._open(os.O_RDONLY)
        with os.fdopen(fd, "rb") as f:
            data = f.read()
        return data[:data.rfind(b"\n") + 1]

    def repair(self) -> None:
        """Cut a torn last line off the file, so that the next append starts a new line."""
        good = self._complete_lines()
        if self._exists() and self.path.stat().st_size != len(good):
            fd = self._open(os.O_WRONLY)
            try:
                os.ftruncate(fd, len(good))
            finally:
                os.close(fd)

    def records(self) -> list[dict[str, Any]]:
        """All complete records (read only)."""
        out = []
        for number, line in enumerate(self._complete_lines().decode("utf-8").splitlines(), start=1):
            try:
                out.append(json.loads(line))
            except json.JSONDecodeError:
                raise SweepError(f"{self.path}: line {number}: not a JSON record (the ledger was edited?)") from None
        return out

    def append(self, record: Mapping[str, Any]) -> None:
        """Append one record as one line, durably."""
        line = (json.dumps(json_safe(dict(record)), allow_nan=False) + "\n").encode("utf-8")
        new = not self._exists()
        try:
            fd = self._open(os.O_WRONLY | os.O_APPEND | os.O_CREAT)
            try:
                os.write(fd, line)
                os.fsync(fd)
            finally:
                os.close(fd)
        except OSError as exc:  # the sweep cannot go on without its record (exit 4, one line)
            raise ResultsLost(f"sweep ledger {self.path}: cannot write ({exc.strerror or exc}); the points "
                              f"recorded before are kept, a rerun resumes from them") from exc
        if new:
            _fsync_folder(self.path.parent)


def _fsync_folder(folder: Path) -> None:
    with contextlib.suppress(OSError):
        fd = os.open(folder, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)


def write_atomic(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` (:func:`bunker_exudyn.io.safe_files.write_text_atomic`)."""
    write_text_atomic(path, text)
