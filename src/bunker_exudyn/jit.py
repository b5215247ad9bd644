"""One way to compile the physics: every law is written once, in plain Python on floats and numpy
arrays, and compiled by numba where it is defined.

``@compiled`` returns numba's dispatcher: Python code calls it like the function it decorates
(the arguments are converted on each call, about 0.2-2 us), compiled code calls it directly,
and ``.py_func`` is the uncompiled definition (the tests compare the two). Compiled functions
are cached on disk next to their module (numba ``cache=True``), so a process compiles a function
only the first time it is ever used with those argument types.

``error_model="numpy"``: a division by zero gives inf/NaN as in numpy instead of raising; the
laws guard their divisions, so this only removes the exception checks from the compiled code.
``fastmath`` stays off: the compiled code performs the same IEEE operations as ``.py_func``.
"""
from __future__ import annotations

import functools
from typing import Callable, TypeVar

import numpy as np
from numba import njit

F = TypeVar("F", bound=Callable)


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
