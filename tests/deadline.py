"""Run a call that must not hang, with a deadline (tests of FIFOs and other hostile files)."""
from __future__ import annotations

import threading
from typing import Any, Callable


def outcome_within(call: Callable[[], Any], seconds: float = 20.0, catch: tuple = ()) -> list:
    """``[call()]``, or ``[the exception]`` if it raised one of ``catch``, when ``call`` ends
    within ``seconds``; ``[]`` if it did not (it runs in a daemon thread, so a hang fails the
    test instead of hanging the suite)."""
    outcome: list = []

    def run() -> None:
        try:
            outcome.append(call())
        except catch as exc:
            outcome.append(exc)

    worker = threading.Thread(target=run, daemon=True)
    worker.start()
    worker.join(timeout=seconds)
    return outcome
