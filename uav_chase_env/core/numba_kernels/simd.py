"""Four-lane arithmetic that LLVM would not vectorise on its own, as a Numba intrinsic.

A measurement slot of the observation is four values computed alike from four adjacent ring
entries: ``clip((r[q] - c[q]) * valid, lo[q], hi[q])`` cast to float32. Numba leaves LLVM's
SLP vectoriser off, and its loop vectoriser sees no loop here, so the scalar code spends about
ten instructions a value. :func:`clip_slot4` emits the same IEEE operations on one
``<4 x double>`` (subtract, multiply, two selects, one rounding to ``<4 x float>``): the result
is bit for bit the scalar code's (``tests/test_numba_simd.py``). No fast-math flag is set, so
LLVM may not reassociate or contract anything.
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.core import errors
from numba.extending import intrinsic

from uav_chase_env.core.numba_kernels import cache

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache

_F64, _F32, _I32 = ir.DoubleType(), ir.FloatType(), ir.IntType(32)


def _lanes(builder, values):
    vec = ir.Constant(ir.VectorType(_F64, len(values)), ir.Undefined)
    for k, x in enumerate(values):
        vec = builder.insert_element(vec, x, ir.Constant(_I32, k))
    return vec


@intrinsic
def clip_slot4(typingctx, src, src_at, dst, dst_at, cx, cy, valid, p_lo, p_hi, v_lo, v_hi):
    """``dst.flat[dst_at + q] = float32(clip((src.flat[src_at + q] - c[q]) * valid, lo[q], hi[q]))``
    for ``q = 0 .. 3``, with ``c = (cx, cy, 0, 0)``, ``lo = (p_lo, p_lo, v_lo, v_lo)``, ``hi =
    (p_hi, p_hi, v_hi, v_hi)`` and ``clip(x, lo, hi)`` as ``ops.clip`` (``lo`` if ``x < lo``, then
    ``hi`` if above ``hi``; NaN passes through).

    ``src``: a C-contiguous float64 array; ``dst``: a C-contiguous float32 array; the four
    entries from ``src_at`` and from ``dst_at`` (flat indices) must lie inside them (unchecked).
    """
    for name, arr, dtype in (("src", src, types.float64), ("dst", dst, types.float32)):
        if not isinstance(arr, types.Array) or arr.dtype != dtype or arr.layout != "C":
            raise errors.TypingError(f"clip_slot4: {name} must be a C-contiguous {dtype} array, got {arr}")
    sig = types.void(src, types.intp, dst, types.intp, *([types.float64] * 7))

    def codegen(context, builder, signature, args):
        s_arr = context.make_array(signature.args[0])(context, builder, args[0])
        d_arr = context.make_array(signature.args[2])(context, builder, args[2])
        _, s_at, _, d_at, c_x, c_y, ok, plo, phi, vlo, vhi = args
        v4d, v4f = ir.VectorType(_F64, 4), ir.VectorType(_F32, 4)
        zero = ir.Constant(_F64, 0.0)
        x = builder.load(builder.bitcast(builder.gep(s_arr.data, [s_at]), v4d.as_pointer()), align=8)
        x = builder.fsub(x, _lanes(builder, [c_x, c_y, zero, zero]))
        x = builder.fmul(x, _lanes(builder, [ok] * 4))
        lo = _lanes(builder, [plo, plo, vlo, vlo])
        hi = _lanes(builder, [phi, phi, vhi, vhi])
        x = builder.select(builder.fcmp_ordered("<", x, lo), lo, x)
        x = builder.select(builder.fcmp_ordered(">", x, hi), hi, x)
        out = builder.bitcast(builder.gep(d_arr.data, [d_at]), v4f.as_pointer())
        builder.store(builder.fptrunc(x, v4f), out, align=4)
        return context.get_dummy_value()

    return sig, codegen
