"""Bad input, one way: the base of every input error and the helpers their messages are made of.

Every reader of user input (vehicle, soil, terrain, recorded inputs, reference signals, sweep
specifications, run options, result files handed to a command) raises a subclass of
:class:`InputError` whose message is one line: where (file or option), which field, what is
allowed and what was found. The CLI turns any of them into ``error: <message>`` and exit code 2.
This module sits on the floor of the package: it imports nothing of it.
"""
from __future__ import annotations

import difflib
import errno
import math
import os
import stat
from dataclasses import dataclass
from typing import Any, Callable, Sequence


class InputError(ValueError):
    """Bad user input. The message is collapsed to one line (a quoted value or a parser message
    may hold line breaks)."""

    def __init__(self, message: object = "") -> None:
        super().__init__(one_line(message))


def one_line(text: object) -> str:
    """``text`` with every run of whitespace (line breaks included) as one space."""
    return " ".join(str(text).split())


def short(value: Any, limit: int = 60) -> str:
    """``repr(value)`` cut to ``limit`` characters, for messages (a 400-digit integer stays readable)."""
    text = repr(value)
    return text if len(text) <= limit else text[:limit - 3] + "..."


def as_float(value: int | float) -> float:
    """``float(value)``; +-inf for an integer beyond the float range (TOML integers are unbounded)."""
    try:
        return float(value)
    except OverflowError:
        return math.inf if value > 0 else -math.inf


def is_number(value: Any) -> bool:
    """A finite real number: ``int`` or ``float``, not ``bool``, within the float range."""
    if not isinstance(value, (int, float)) or isinstance(value, bool):
        return False
    return math.isfinite(as_float(value))


def closest(key: str, allowed: Sequence[str]) -> str | None:
    """The allowed name closest to ``key`` (difflib, ratio >= 0.6), or None."""
    found = difflib.get_close_matches(key, list(allowed), n=1, cutoff=0.6)
    return found[0] if found else None


def suggestion(key: str, allowed: Sequence[str]) -> str:
    """`` (did you mean 'x'?)`` for the closest allowed name, else `` (allowed: a, b, ...)``."""
    close = closest(key, allowed)
    return f" (did you mean '{close}'?)" if close else f" (allowed: {', '.join(allowed)})"


def did_you_mean(key: str, allowed: Sequence[str]) -> str:
    """Suggestion text for an unknown file key: ``; did you mean 'k_c_N_per_m_n1'? (units are in
    the key)`` for a key that lacks its unit suffix, ``; did you mean 'x'?`` for a near miss, else
    the allowed keys."""
    prefixed = [a for a in allowed if a.startswith(key + "_")]  # e.g. 'k_c' -> unit variants
    if prefixed:
        return f"; did you mean {' or '.join(repr(a) for a in prefixed)}? (units are in the key)"
    close = closest(key, allowed)
    if close:
        return f"; did you mean '{close}'?"
    return f"; allowed keys: {', '.join(allowed)}"


def is_bare_name(name_or_path: object) -> bool:
    """True for a built-in name (a ``str`` with no folder part and no ``.toml`` suffix), False
    for a path to a user's file."""
    if not isinstance(name_or_path, str):
        return False
    return "/" not in name_or_path and os.sep not in name_or_path and not name_or_path.endswith(".toml")


def is_file(resource: Any) -> bool:
    """``resource.is_file()`` (a Path or a package resource), False where the name cannot be a
    file at all (too long for the file system, a NUL byte) instead of an OSError or ValueError."""
    try:
        return bool(resource.is_file())
    except (OSError, ValueError):
        return False


#: Largest text input file (TOML, CSV) a reader accepts [bytes]: the largest built-in one is
#: 40 KB; a larger file is most likely not what was meant (and a TOML parser's time and memory
#: grow with it).
MAX_TEXT_FILE_BYTES: int = 16 * 2 ** 20
#: Largest binary input file (MAT, NPY) a reader accepts [bytes] (recorded files are 50-70 KB).
MAX_DATA_FILE_BYTES: int = 256 * 2 ** 20
#: Largest result file (HDF5) a command reads [bytes] (a 40 s run with element fields: ~100 MB).
MAX_RESULT_FILE_BYTES: int = 16 * 2 ** 30
#: Memory one terrain grid or compaction map may need before it is refused, estimated from its
#: size before anything is allocated [GiB]; the environment variable of
#: MEMORY_BUDGET_VARIABLE sets another budget (for every command and the Python API alike).
DEFAULT_MEMORY_BUDGET_GB: float = 8.0
MEMORY_BUDGET_VARIABLE = "BUNKER_EXUDYN_MEMORY_BUDGET_GB"


def memory_budget_bytes() -> float:
    """The memory budget [bytes]: DEFAULT_MEMORY_BUDGET_GB, or the GiB of the environment variable
    MEMORY_BUDGET_VARIABLE (InputError, one line, when it is not a number in (0, 1e6])."""
    text = os.environ.get(MEMORY_BUDGET_VARIABLE)
    if text is None:
        return DEFAULT_MEMORY_BUDGET_GB * 2.0 ** 30
    try:
        value = float(text.strip())
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and 0.0 < value <= 1e6):
        raise InputError(f"environment variable {MEMORY_BUDGET_VARIABLE}={short(text)}: must be a number of GiB "
                         f"in (0, 1e6]")
    return value * 2.0 ** 30


def over_memory_budget(what: str, needed_bytes: float) -> str | None:
    """None if ``what`` fits the memory budget, else the one-line reason (with how to raise it)."""
    budget = memory_budget_bytes()
    if needed_bytes <= budget:
        return None
    return (f"{what} would need about {needed_bytes / 2.0 ** 30:.3g} GiB, above the memory budget of "
            f"{budget / 2.0 ** 30:g} GiB (set {MEMORY_BUDGET_VARIABLE} to raise it)")


class InputFileError(OSError):
    """A path that is no input file (see :func:`check_input_file`); its text is the reason alone."""

    def __str__(self) -> str:
        return str(self.strerror)


def check_input_file(path: str | os.PathLike, max_bytes: int = MAX_TEXT_FILE_BYTES) -> None:
    """Refuse, before reading, what is not a regular file (a pipe would block, a device such as
    /dev/zero never ends) and a file larger than ``max_bytes``: an :class:`InputFileError` (an
    ``OSError``) whose ``strerror`` says why, so that the caller's "cannot read ... (reason)" message names it. A missing file
    raises FileNotFoundError as ``os.stat`` does."""
    info = os.stat(path)
    if not stat.S_ISREG(info.st_mode):
        raise InputFileError(errno.EINVAL, "not a regular file (a device, a pipe or a folder)")
    if info.st_size > max_bytes:
        raise InputFileError(errno.EFBIG, f"{info.st_size / 2 ** 20:.1f} MiB, more than the {max_bytes / 2 ** 20:.0f} MiB "
                                   f"an input file of this kind may hold")


def read_input(resource: Any, binary: bool = False, max_bytes: int = MAX_TEXT_FILE_BYTES) -> str | bytes:
    """The content of an input file (a path, checked by :func:`check_input_file` first, or a
    package resource): UTF-8 text, or bytes with ``binary``."""
    if isinstance(resource, (str, os.PathLike)):
        check_input_file(resource, max_bytes)
    return resource.read_bytes() if binary else resource.read_text(encoding="utf-8")


def read_utf8(resource: Any, origin: str, what: str, fail: Callable[[str, str | None, str], InputError]) -> str:
    """Text of a UTF-8 file (a ``Path`` or a package resource); any failure as the one-line error
    ``fail(origin, None, message)`` of the caller's reader."""
    try:
        return read_input(resource)
    except OSError as exc:
        raise fail(origin, None, f"cannot read {what} ({exc.strerror or exc})") from None
    except UnicodeDecodeError as exc:
        raise fail(origin, None, f"not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    except ValueError as exc:  # a NUL byte in the name
        raise fail(origin, None, f"cannot read {what} ({exc})") from None


@dataclass(frozen=True)
class Range:
    """An allowed interval of a number, the one way every reader states and checks a range.

    ``lo``/``hi`` of None are unbounded; ``lo_open``/``hi_open`` exclude the end; ``unit`` (SI, as
    in the field's name) is shown after the interval in messages.
    """

    lo: float | None = None
    hi: float | None = None
    lo_open: bool = False
    hi_open: bool = False
    unit: str = ""

    def contains(self, value: float) -> bool:
        """``value`` lies in the interval (finite values only)."""
        if not math.isfinite(as_float(value)):
            return False
        if self.lo is not None and (value < self.lo or (self.lo_open and value == self.lo)):
            return False
        return not (self.hi is not None and (value > self.hi or (self.hi_open and value == self.hi)))

    def text(self) -> str:
        """The interval as written in messages, e.g. ``(0, 100000] kg`` or ``[20, 1000]``."""
        left = "(-inf" if self.lo is None else ("(" if self.lo_open else "[") + f"{self.lo:g}"
        right = "inf)" if self.hi is None else f"{self.hi:g}" + (")" if self.hi_open else "]")
        unit = f" {self.unit}" if self.unit and self.unit != "-" else ""
        return f"{left}, {right}{unit}"


def checked_number(value: Any, allowed: Range, integer: bool = False) -> float | int:
    """``value`` as a float (an int with ``integer``) inside ``allowed``; ValueError otherwise, with
    a message that says what is allowed and what was found (the caller adds where)."""
    kind = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)) or (integer and not isinstance(value, int)):
        raise ValueError(f"must be {kind} in {allowed.text()}, got {short(value)}")
    if not math.isfinite(as_float(value)):
        raise ValueError(f"must be a finite number in {allowed.text()}, got {short(value)}")
    if not allowed.contains(value):
        raise ValueError(f"must be in {allowed.text()}, got {short(value)}")
    return int(value) if integer else float(value)
