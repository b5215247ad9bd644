"""A small on-disk cache of computed values, as JSON files (no pickle: nothing is executed on load).

Used for what every new process would otherwise compute again with the same inputs: the belt
wrapping of a vehicle (:func:`bunker_exudyn.model.track_geometry.layout_track`, about 5 s).
Entries are keyed by a hash of their inputs and of the package's source, so a code change never
reuses an old entry. The folder is ``$BUNKER_EXUDYN_CACHE_DIR``, else
``$XDG_CACHE_HOME/bunker-exudyn``, else ``~/.cache/bunker-exudyn``; ``BUNKER_EXUDYN_CACHE_DIR=``
(empty) turns the cache off. A folder that cannot be written, or an entry that cannot be read or
does not decode, only means the value is computed (and a bad entry is replaced): the cache never
changes a result or stops a run. JSON stores floats by their shortest repr, so a cached value is
bit-identical to the computed one.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from typing import Any, Callable, TypeVar

from bunker_exudyn.jit import CACHE_VARIABLE, cache_folder  # noqa: F401  (the one definition; re-exported)

T = TypeVar("T")


def cached(kind: str, key_text: str, compute: Callable[[], T], encode: Callable[[T], Any],
           decode: Callable[[Any], T]) -> T:
    """``compute()``, or the value kept for ``(kind, key_text)`` by an earlier call.

    ``encode(value)`` makes a JSON-able object, ``decode(obj)`` the value again and raises
    (ValueError, KeyError, TypeError) for an entry that does not fit; such an entry is computed
    and written anew.
    """
    folder = cache_folder()
    if folder is None:
        return compute()
    path = folder / kind / (hashlib.sha256(key_text.encode("utf-8")).hexdigest()[:32] + ".json")
    with contextlib.suppress(OSError, ValueError, KeyError, TypeError, IndexError):
        return decode(json.loads(path.read_text(encoding="utf-8")))
    value = compute()
    with contextlib.suppress(OSError, ValueError, TypeError):  # a cache that cannot be written: no cache
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, tmp = tempfile.mkstemp(dir=path.parent, prefix=".entry-", suffix=".tmp")
        try:
            with os.fdopen(handle, "w", encoding="utf-8") as out:
                json.dump(encode(value), out, allow_nan=False)
            os.replace(tmp, path)  # atomic: a concurrent reader sees the old entry or the new one
        finally:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
    return value
