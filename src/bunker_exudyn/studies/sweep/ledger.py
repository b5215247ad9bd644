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
from bunker_exudyn.studies.sweep.spec import SweepError
from bunker_exudyn.io.safe_files import write_text_atomic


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

    def _complete_lines(self) -> bytes:
        """The file up to its last newline (a torn last line from a power cut is not a record)."""
        data = self.path.read_bytes() if self.path.is_file() else b""
        return data[:data.rfind(b"\n") + 1]

    def repair(self) -> None:
        """Cut a torn last line off the file, so that the next append starts a new line."""
        good = self._complete_lines()
        if self.path.is_file() and self.path.stat().st_size != len(good):
            with open(self.path, "r+b") as f:
                f.truncate(len(good))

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
        new = not self.path.exists()
        try:
            fd = os.open(self.path, os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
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
