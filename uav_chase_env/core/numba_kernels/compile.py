"""Compile the model's column functions as they are written.

:func:`jit_model` compiles a function of ``uav_chase_env.core`` with Numba and, first, every
plain function of the package it calls by a global name, recursively: the compiled clone sees
the compiled callees under the same names. The source is read once, by both paths; the
compiled path passes ``core.numba_kernels.ops`` as the ``xp`` namespace and a record
(``core.params.as_record``) as the constants.
"""

from __future__ import annotations

import types

import numba

from uav_chase_env.core.numba_kernels import cache

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache

_PACKAGE = "uav_chase_env.core."
_COMPILED: dict = {}


def jit_model(func: types.FunctionType):
    """The compiled version of the column function ``func`` (built once per process)."""
    done = _COMPILED.get(func)
    if done is not None:
        return done
    callees = {}
    for name in func.__code__.co_names:
        obj = func.__globals__.get(name)
        if isinstance(obj, types.FunctionType) and obj.__module__.startswith(_PACKAGE):
            callees[name] = jit_model(obj)
    scope = dict(func.__globals__, **callees)
    clone = types.FunctionType(func.__code__, scope, func.__name__, func.__defaults__, func.__closure__)
    clone.__qualname__, clone.__module__ = func.__qualname__, func.__module__
    _COMPILED[func] = out = numba.njit(cache=True)(clone)
    return out
