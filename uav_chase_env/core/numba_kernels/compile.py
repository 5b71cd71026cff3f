"""Compile the model's column functions (written once over an ``xp`` namespace) for the kernels.

A column function refers to the column functions it calls by their global names; compiled, those
names must resolve to compiled functions. :func:`jit` clones the function with those globals
replaced, so the source in ``core`` stays the one NumPy runs.
"""

from __future__ import annotations

import types

import numba

from uav_chase_env.core.numba_kernels import cache


def jit(func, options=None, /, **callees):
    """Compile a column function as it is written, cached on disk.

    Args:
        func: the column function (its module's globals are what it sees).
        options: extra ``numba.njit`` options, e.g. ``{"inline": "always"}`` for a small
            function a hot loop must vectorise through.
        **callees: the column functions it calls, by their global names, in compiled form.
    """
    cache.ensure_fresh()  # before the first kernel is compiled or loaded from the disk cache
    scope = dict(func.__globals__, **callees)
    clone = types.FunctionType(func.__code__, scope, func.__name__, func.__defaults__, func.__closure__)
    clone.__qualname__, clone.__module__ = func.__qualname__, func.__module__
    return numba.njit(cache=True, **(options or {}))(clone)
