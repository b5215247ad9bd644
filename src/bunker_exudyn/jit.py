"""One way to compile the physics: every law is written once, in plain Python on floats and numpy
arrays, and compiled by numba where it is defined.

``@compiled`` returns numba's dispatcher: Python code calls it like the function it decorates
(the arguments are converted on each call, about 0.2-2 us), compiled code calls it directly,
and ``.py_func`` is the uncompiled definition (the tests compare the two). Compiled functions
are cached on disk (numba ``cache=True``), so a process compiles a function only the first time
that code is ever used with those argument types.

The cache is kept per version of the package's source: in
``$BUNKER_EXUDYN_CACHE_DIR/numba/<source hash>`` (default ``~/.cache/bunker-exudyn``;
:func:`numba_cache_directory`). Numba checks a cached kernel only against the file that defines
it, so a kernel that inlines a law from another module (the belt kernels inline the contact
laws) would otherwise keep the old law after that module changed (found in issue 30: a changed
force point did not reach the cached force kernel). With the source hash in the path any change
of the package compiles afresh (about 40 s once). ``NUMBA_CACHE_DIR`` set by the user wins; with
``BUNKER_EXUDYN_CACHE_DIR`` set empty (the other caches off) the kernels stay in the default place.

``error_model="numpy"``: a division by zero gives inf/NaN as in numpy instead of raising; the
laws guard their divisions, so this only removes the exception checks from the compiled code.
``fastmath`` stays off: the compiled code performs the same IEEE operations as ``.py_func``.
"""
from __future__ import annotations

import functools
import hashlib
import os
from pathlib import Path
from typing import Callable, TypeVar

import numba
import numpy as np
from numba import njit

F = TypeVar("F", bound=Callable)

#: The package folder (its ``.py`` files identify the code, :func:`tree_sha256`).
PACKAGE_ROOT = Path(__file__).resolve().parent


def tree_sha256(folder: Path) -> str:
    """SHA-256 over every ``.py`` file below ``folder`` (sub-packages included), by
    folder-relative POSIX path and content, in sorted path order. Data files do not count."""
    digest = hashlib.sha256()
    for path in sorted(folder.rglob("*.py"), key=lambda p: p.relative_to(folder).as_posix()):
        if "__pycache__" in path.parts:
            continue
        digest.update(f"{path.relative_to(folder).as_posix()}\0".encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()


#: Environment variable of the toolkit's cache folder (empty: no cache).
CACHE_VARIABLE = "BUNKER_EXUDYN_CACHE_DIR"


def cache_folder(environ=None) -> Path | None:
    """The toolkit's cache folder (created when first written), or None when the cache is off:
    ``$BUNKER_EXUDYN_CACHE_DIR``, else ``$XDG_CACHE_HOME/bunker-exudyn``, else
    ``~/.cache/bunker-exudyn``."""
    environ = os.environ if environ is None else environ
    chosen = environ.get(CACHE_VARIABLE)
    if chosen is not None:
        return Path(chosen) if chosen.strip() else None
    base = environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "bunker-exudyn"


def numba_cache_directory(environ=None, root: Path = PACKAGE_ROOT) -> Path | None:
    """Where the compiled kernels of this version of the source are kept: ``numba/<first 16
    hex digits of the source hash>`` in the :func:`cache_folder` (with the toolkit's cache off,
    in its default place: a kernel kept per source version cannot be stale, and numba's own
    place next to the modules can); None where the user's ``NUMBA_CACHE_DIR`` stands."""
    environ = os.environ if environ is None else environ
    if environ.get("NUMBA_CACHE_DIR"):
        return None
    folder = cache_folder(environ) or cache_folder({k: v for k, v in environ.items() if k != CACHE_VARIABLE})
    return folder / "numba" / tree_sha256(root)[:16]


def kernels_cached(environ=None) -> bool | None:
    """Whether compiled kernels of this version of the source are on disk (numba's index files
    in :func:`numba_cache_directory`): False before a first run compiles them (about a minute),
    None where that cannot be told (the user's ``NUMBA_CACHE_DIR``)."""
    directory = numba_cache_directory(environ)
    if directory is None:
        return None
    return directory.is_dir() and any(directory.rglob("*.nbi"))


def _keep_kernels_per_source_version() -> None:
    """Point numba's cache at :func:`numba_cache_directory` (left alone if that cannot be made)."""
    directory = numba_cache_directory()
    if directory is None:
        return
    try:
        directory.mkdir(parents=True, exist_ok=True)
    except OSError:
        return
    numba.config.CACHE_DIR = str(directory)


_keep_kernels_per_source_version()


def compiled(fn: F | None = None, *, inline: bool = False):
    """Compile ``fn`` with numba (nopython mode, cached on disk, IEEE arithmetic).

    ``@compiled(inline=True)`` inlines the function into compiled callers (numba's
    ``inline="always"``): for small kernels called in inner loops with tuples of arrays, whose
    reference counting at each call cost more than their arithmetic (measured 0.6 us per call).
    """
    def wrap(f: F) -> F:
        return njit(cache=True, error_model="numpy", inline="always" if inline else "never")(f)
    return wrap if fn is None else wrap(fn)


def vectorised(scalar: Callable, outputs: int = 1, dtype: type = np.float64) -> Callable:
    """The array form of a scalar law: numpy broadcasting over its arguments, every element
    evaluated by the law's one (compiled) definition. Returns an array, or a tuple of
    ``outputs`` arrays for a law that returns a tuple.

    For rigs, post-processing and plots: it costs about 1 us per element (a Python call into the
    compiled function); the solver's kernels call the scalar law from compiled code instead.
    """
    array_form = np.vectorize(scalar, otypes=[dtype] * outputs)
    name = getattr(scalar, "__name__", "law")

    @functools.wraps(getattr(scalar, "py_func", scalar))
    def evaluate(*args, **kwargs):
        return array_form(*args, **kwargs)
    evaluate.__name__ = evaluate.__qualname__ = f"{name}_array"
    evaluate.__doc__ = (f"Array form of :func:`{name}` (numpy broadcasting over the arguments; the same law "
                        f"element by element, :func:`bunker_exudyn.jit.vectorised`).")
    return evaluate


def uncompiled(fn: Callable, _memo: dict | None = None) -> Callable:
    """The pure-Python version of a compiled function *and of every compiled function it calls*
    (its globals, and the attributes of the project modules it reads, replaced by their
    uncompiled versions): the independent reference the tests compare compiled laws with."""
    import types

    from numba.core.registry import CPUDispatcher

    memo = {} if _memo is None else _memo
    if id(fn) in memo:
        return memo[id(fn)]
    py = fn.py_func if isinstance(fn, CPUDispatcher) else fn
    namespace = dict(py.__globals__)
    clone = types.FunctionType(py.__code__, namespace, py.__name__, py.__defaults__, py.__closure__)
    memo[id(fn)] = clone
    for name, value in list(namespace.items()):
        if isinstance(value, CPUDispatcher):
            namespace[name] = uncompiled(value, memo)
        elif isinstance(value, types.ModuleType) and value.__name__.startswith("bunker_exudyn"):
            proxy = types.SimpleNamespace(**vars(value))
            for attr, item in vars(value).items():
                if isinstance(item, CPUDispatcher):
                    setattr(proxy, attr, uncompiled(item, memo))
            namespace[name] = proxy
    return clone
