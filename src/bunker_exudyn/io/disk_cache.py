"""A small on-disk cache of computed values, as JSON files (no pickle: nothing is executed on load).

Used for what every new process would otherwise compute again with the same inputs: the belt
wrapping of a vehicle (:func:`bunker_exudyn.model.track_geometry.layout_track`, about 5 s).
Entries are keyed by a hash of their inputs and of the package's source, so a code change never
reuses an old entry; each entry also holds the whole key text it was made for, and is read only
for that key (a file planted or copied under another key's name is not used). The folder is ``$BUNKER_EXUDYN_CACHE_DIR``, else
``$XDG_CACHE_HOME/bunker-exudyn``, else ``~/.cache/bunker-exudyn``; ``BUNKER_EXUDYN_CACHE_DIR=``
(empty) turns the cache off. A folder that cannot be written, or an entry that cannot be read or
does not decode, only means the value is computed (and a bad entry is replaced): the cache never
changes a result or stops a run. An entry is read only from a regular file of at most
:data:`MAX_ENTRY_BYTES`, opened without following a symlink and without waiting on a FIFO
(:func:`read_entry`), and any failure to read or decode it means "compute" (the entry is then
written anew). JSON stores floats by their shortest repr, so a cached value is bit-identical to
the computed one.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import Any, Callable, TypeVar

from bunker_exudyn.jit import CACHE_VARIABLE, cache_folder  # noqa: F401  (the one definition; re-exported)

T = TypeVar("T")

#: Largest entry file read [bytes] (a belt layout of 1000 elements takes about 0.1 MB).
MAX_ENTRY_BYTES = 8 * 1024 * 1024
#: Layout of an entry file: {"schema": ENTRY_SCHEMA, "key": key text, "value": encoded value}.
ENTRY_SCHEMA = 1


def _no_constant(name: str):
    raise ValueError(f"{name} in a cache entry")


def read_regular_file(path: str | os.PathLike[str], max_bytes: int) -> bytes:
    """The bytes of ``path`` if it is a regular file of at most ``max_bytes``; OSError or
    ValueError otherwise. Checked on the opened descriptor: a symlink is not followed and a FIFO
    or device is not waited on or read (the cache folders are the user's, but what lies in them
    may not be what the toolkit put there)."""
    flags = os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_NONBLOCK", 0)
    descriptor = os.open(path, flags)
    with os.fdopen(descriptor, "rb") as handle:
        info = os.fstat(handle.fileno())
        if not stat.S_ISREG(info.st_mode) or info.st_size > max_bytes:
            raise ValueError(f"{path}: not a regular file of at most {max_bytes} bytes")
        data = handle.read(max_bytes + 1)
    if len(data) > max_bytes:
        raise ValueError(f"{path}: larger than {max_bytes} bytes")
    return data


def read_entry(path: Path, key_text: str, max_bytes: int = MAX_ENTRY_BYTES) -> Any:
    """The value kept in the entry file ``path`` for ``key_text``. Raises for anything else: a
    path that is not a regular file of at most ``max_bytes`` (:func:`read_regular_file`), text
    that is not UTF-8 JSON (NaN and infinities refused), an entry of another schema or made for
    another key."""
    data = read_regular_file(path, max_bytes)
    entry = json.loads(data.decode("utf-8"), parse_constant=_no_constant)
    if not isinstance(entry, dict) or entry.get("schema") != ENTRY_SCHEMA or entry.get("key") != key_text:
        raise ValueError(f"{path}: not the entry of this key")
    return entry["value"]


def cached(kind: str, key_text: str, compute: Callable[[], T], encode: Callable[[T], Any],
           decode: Callable[[Any], T]) -> T:
    """``compute()``, or the value kept for ``(kind, key_text)`` by an earlier call.

    ``encode(value)`` makes a JSON-able object, ``decode(obj)`` the value again and raises for
    an entry that does not fit (it should check every type and shape: a cache entry may only
    make a run faster); such an entry, or one :func:`read_entry` refuses, is computed and
    written anew.
    """
    folder = cache_folder()
    if folder is None:
        return compute()
    path = folder / kind / (hashlib.sha256(key_text.encode("utf-8")).hexdigest()[:32] + ".json")
    try:
        return decode(read_entry(path, key_text))
    except Exception:  # any failure to read or decode an entry means: compute it (and replace it below)
        pass
    value = compute()
    with contextlib.suppress(OSError, ValueError, TypeError):  # a cache that cannot be written: no cache
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=".entry-", suffix=".tmp")
        try:
            with os.fdopen(handle, "w", encoding="utf-8") as out:
                json.dump({"schema": ENTRY_SCHEMA, "key": key_text, "value": encode(value)}, out, allow_nan=False)
            os.replace(tmp, path)  # atomic: a concurrent reader sees the old entry or the new one
        finally:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return value
