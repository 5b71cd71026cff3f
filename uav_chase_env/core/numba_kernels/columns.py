"""Compile the model's column functions (``core.ops``' ``xp`` form) as they are written.

A column function refers to the column functions it calls by their global names; compiled, those
names must resolve to compiled functions. :func:`jit_columns` clones a function with those
globals replaced, so the source in ``core`` stays the one NumPy runs; :func:`jit_model` does the
same for every function of ``uav_chase_env.core`` a function calls, recursively, so a driver
only names the entry points. Either way, the compiled path passes ``core.numba_kernels.ops`` as
the ``xp`` namespace and a record (``core.params.as_record``) as the constants.
"""

from __future__ import annotations

import types

import numba

from uav_chase_env.core.numba_kernels import cache

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache

_PACKAGE = "uav_chase_env.core."
#: The compiled version of each model function, built once per process (the first compile of
#: a function decides its options; :func:`jit_model` reuses it).
_COMPILED: dict = {}


def jit_columns(func, options=None, /, **callees):
    """``func`` compiled by Numba (cached on disk), called with ``core.numba_kernels.ops`` as
    its ``xp``.

    Args:
        func: the column function (its module's globals are what it sees).
        options: extra ``numba.njit`` options, e.g. ``{"inline": "always"}`` for a small
            function a hot loop must vectorise through.
        **callees: the functions it calls, by their global names, in compiled form (Numba
            cannot call a plain Python function).
    """
    scope = dict(func.__globals__, **callees)
    clone = types.FunctionType(func.__code__, scope, func.__name__, func.__defaults__, func.__closure__)
    clone.__qualname__, clone.__module__ = func.__qualname__, func.__module__
    out = numba.njit(cache=True, **(options or {}))(clone)
    _COMPILED.setdefault(func, out)
    return out


def jit_model(func: types.FunctionType, options=None):
    """:func:`jit_columns` of ``func`` (with ``options``) with every function of
    ``uav_chase_env.core`` it calls by a global name compiled the same way first (recursively;
    each once per process)."""
    done = _COMPILED.get(func)
    if done is not None:
        return done
    callees = {}
    for name in func.__code__.co_names:
        obj = func.__globals__.get(name)
        if isinstance(obj, types.FunctionType) and obj.__module__.startswith(_PACKAGE):
            callees[name] = jit_model(obj)
    return jit_columns(func, options, **callees)
