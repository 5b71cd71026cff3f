"""Compile a column function (``core.ops``' ``xp`` form) as it is written."""

from __future__ import annotations

import types

import numba

from uav_chase_env.core.numba_kernels import cache

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache


def jit_columns(func, **callees):
    """``func`` compiled by Numba (cached on disk), called with ``core.numba_kernels.ops`` as
    its ``xp``; the functions it calls by their global names ``callees`` are replaced by their
    compiled versions (Numba cannot call a plain Python function)."""
    scope = dict(func.__globals__, **callees)
    clone = types.FunctionType(func.__code__, scope, func.__name__, func.__defaults__, func.__closure__)
    clone.__qualname__, clone.__module__ = func.__qualname__, func.__module__
    return numba.njit(cache=True)(clone)
