"""The CLI's progress lines (cli.common.ProgressPrinter, issue 35): the phases of a run are named,
and a heartbeat fills every stretch without a line, so a first run's minute of compiling (or a
hard step) never goes silent for longer than the heartbeat. Checked with a 0.2 s heartbeat in
place of the CLI's 10 s."""
from __future__ import annotations

import time

from bunker_exudyn.cli.common import ProgressPrinter


class _Lines:
    """A stream that keeps each line with the time it was written."""

    def __init__(self) -> None:
        self.lines: list[tuple[float, str]] = []

    def write(self, text: str) -> None:
        for line in text.splitlines():
            if line.strip():
                self.lines.append((time.monotonic(), line))

    def flush(self) -> None:
        pass


def test_no_stretch_goes_silent_for_longer_than_the_heartbeat():
    stream = _Lines()
    progress = ProgressPrinter(1.0, quiet=False, heartbeat_s=0.2, stream=stream)
    start = time.monotonic()
    progress.phase("building the vehicle: 80 belt elements per track", "building the vehicle")
    time.sleep(0.7)  # a build that compiles
    progress.phase("built in 0.7 s; settling 0.5 s", "settling")
    progress(-0.5, 0.8)
    time.sleep(0.5)  # a long first step
    progress(0.0, 1.4)
    progress(1.0, 1.5)  # the last sample always prints
    progress.close()
    stamps = [start] + [t for t, _ in stream.lines]
    assert max(b - a for a, b in zip(stamps, stamps[1:])) <= 0.2 + 0.15  # the heartbeat plus its tick
    text = [line for _, line in stream.lines]
    assert text[0] == "  building the vehicle: 80 belt elements per track"
    assert any(line.startswith("  ... still building the vehicle (") for line in text)
    assert any(line.startswith("  ... still settling, 0.50 s to go (") for line in text)
    assert text[-1].startswith("  t =    1.00 / 1.00 s")
    assert any(line.startswith("  t =    0.00 / 1.00 s") for line in text)  # settled: said at once
    count = len(stream.lines)
    time.sleep(0.4)
    assert len(stream.lines) == count  # closed: no more heartbeats


def test_quiet_prints_nothing():
    stream = _Lines()
    progress = ProgressPrinter(1.0, quiet=True, heartbeat_s=0.05, stream=stream)
    progress.phase("building", "building")
    progress(0.5, 1.0)
    time.sleep(0.2)
    progress.close()
    assert stream.lines == []
