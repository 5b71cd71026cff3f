"""Compile a column function (``core.ops``' ``xp`` form) as it is written.

A column function refers to the column functions it calls by their global names; compiled, those
names must resolve to compiled functions. :func:`jit_columns` clones the function with those
globals replaced, so the source in ``core`` stays the one NumPy runs.
"""

from __future__ import annotations

import types

import numba

from uav_chase_env.core.numba_kernels import cache

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache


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
    return numba.njit(cache=True, **(options or {}))(clone)
