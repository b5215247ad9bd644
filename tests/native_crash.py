"""A process of the FMU tools killed by a signal is started once more, with a warning that names
the crash (tests/integration/test_fmu_simulation.py and the documented fmpy block of
docs/controllers.md, through tests/doc_running.py).

In about one CI run of ten (2026-12-24 and 25) the process simulating the reduced model's FMU
with fmpy aborted in the C library's heap check ("corrupted double-linked list", SIGABRT) inside
fmpy/pythonfmu; 40 runs of the same simulation one after the other did not repeat it (the same
native teardown as pythonfmu issue #228, by its look; not this toolkit's code, which the FMU runs
in Python). A second crash, or any non-zero exit, is the caller's to fail.
"""
from __future__ import annotations

import subprocess
import warnings

#: Times a process is started again after it died by a signal. [-]
NATIVE_CRASH_RETRIES = 1


def run_once_more_after_a_signal(argv: list[str], what: str, **options) -> subprocess.CompletedProcess:
    """``subprocess.run(argv, **options)``; a process killed by a signal is run once more (at most
    :data:`NATIVE_CRASH_RETRIES` times) with a RuntimeWarning naming ``what`` died, the signal,
    what it had printed and its last words."""
    for attempt in range(NATIVE_CRASH_RETRIES + 1):
        done = subprocess.run(argv, **options)
        if done.returncode >= 0 or attempt == NATIVE_CRASH_RETRIES:
            return done
        out, err = (s.decode() if isinstance(s, bytes) else (s or "") for s in (done.stdout, done.stderr))
        warnings.warn(f"{what} died by signal {-done.returncode} after {out.split()[-6:] or ['nothing']} "
                      f"({err.strip()[-200:]}); started again", RuntimeWarning)
    return done
