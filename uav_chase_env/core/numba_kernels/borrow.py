"""Borrowed array views for the kernels: the same arrays without an owner.

Inside a compiled function, every array taken out of a tuple (``S.prey`` of the state's
:class:`~uav_chase_env.core.numba_kernels.sim.Arrays`) or sliced (``S.heights[i]``) is a new
reference: Numba increments its owner's reference count, atomically, and decrements it when
the variable dies, and the pairs its pruning pass cannot prove redundant stay in the loop. In
the step kernel that was a few hundred atomic operations per sub-env step, more than the
model's arithmetic, and worse with threads, which all count on the same owners.

:func:`borrowed` returns arrays with no owner (a null ``meminfo`` and ``parent``): the
reference counting of a view of them is a null test. Only a kernel's arguments are borrowed:
the caller holds them for the whole call (an array allocated inside a kernel could be freed
after its last use while a borrowed view of it is still read), and a borrowed view never
outlives the call (the kernels return or store none).
"""

from __future__ import annotations

from numba.core import cgutils, types
from numba.extending import intrinsic


def _is_borrowable(ty) -> bool:
    if isinstance(ty, types.Array):
        return True
    return isinstance(ty, types.BaseTuple) and any(_is_borrowable(t) for t in ty)


def _borrow_value(context, builder, ty, value):
    """``value`` of type ``ty`` with the owner of every array in it cleared."""
    if isinstance(ty, types.Array):
        view = context.make_array(ty)(context, builder, value)
        view.meminfo = cgutils.get_null_value(view.meminfo.type)
        view.parent = cgutils.get_null_value(view.parent.type)
        return view._getvalue()
    if isinstance(ty, types.BaseTuple):
        for k, item in enumerate(ty):
            if _is_borrowable(item):
                part = _borrow_value(context, builder, item, builder.extract_value(value, k))
                value = builder.insert_value(value, part, k)
    return value


@intrinsic
def borrowed(typingctx, value):
    """``value`` (an array, or a tuple holding arrays, nested or not) with every array's owner
    cleared; other values pass through."""
    if not _is_borrowable(value):
        return None

    def codegen(context, builder, signature, args):
        return _borrow_value(context, builder, value, args[0])

    return value(value), codegen
