"""A software prefetch for the kernels: ask the CPU to start loading a cache line now.

The prey ring of a sub-env (``ChaseState.prey``) is read at two rows per step (the current
sample and the one the delivered measurement captured), at offsets that differ between sub-envs
(their episodes are at different steps), so the hardware prefetchers do not foresee them; in a
large vector env, whose state does not fit in the cache, these two loads were a fifth of a step.
The step kernel names those rows a few sub-envs ahead with :func:`prefetch`, which has no effect
on any value (LLVM's ``llvm.prefetch``; it never faults, even for an address out of bounds).
"""

from __future__ import annotations

from llvmlite import ir
from numba.core import cgutils, types
from numba.extending import intrinsic


@intrinsic
def prefetch(typingctx, a, i, j):
    """Prefetch (for reading) the cache line holding ``a[i, j, 0...]`` of a 2-D or 3-D array."""
    if not (isinstance(a, types.Array) and a.ndim in (2, 3) and isinstance(i, types.Integer)
            and isinstance(j, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        arr_t = signature.args[0]
        arr = context.make_array(arr_t)(context, builder, args[0])
        idx = [context.cast(builder, args[1], signature.args[1], types.intp),
               context.cast(builder, args[2], signature.args[2], types.intp)]
        idx += [context.get_constant(types.intp, 0)] * (arr_t.ndim - 2)
        ptr = cgutils.get_item_pointer2(context, builder, data=arr.data, shape=cgutils.unpack_tuple(
            builder, arr.shape), strides=cgutils.unpack_tuple(builder, arr.strides), layout=arr_t.layout,
            inds=idx, wraparound=False, boundscheck=False)
        i8p = ir.IntType(8).as_pointer()
        i32 = ir.IntType(32)
        fn_t = ir.FunctionType(ir.VoidType(), (i8p, i32, i32, i32))
        fn = cgutils.get_or_insert_function(builder.module, fn_t,
                                            "llvm.prefetch.p0i8")
        builder.call(fn, (builder.bitcast(ptr, i8p), i32(0), i32(3), i32(1)))  # read, keep, data cache
        return context.get_dummy_value()

    return types.none(a, i, j), codegen
