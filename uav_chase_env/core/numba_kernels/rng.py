"""``core.rng``'s column functions compiled for one (key, stream, index) at a time.

Not a re-implementation: the functions of ``core.rng`` compiled as they are written (see
:mod:`.columns`), for uint64 scalars. Integer arithmetic and an exact float conversion, so the
draws are bit-identical to the NumPy backend's.
"""

from __future__ import annotations

from uav_chase_env.core import rng as _rng
from uav_chase_env.core.numba_kernels import cache
from uav_chase_env.core.numba_kernels.columns import jit_columns

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache

_INLINE = {"inline": "always"}  # a few integer instructions each: inlined into the hot loops

mix = jit_columns(_rng.mix, _INLINE)
hash_at = jit_columns(_rng.hash_at, _INLINE, mix=mix)
to_unit = jit_columns(_rng.to_unit, _INLINE)
#: The uniform on [0, 1) at flat position ``index`` (int) of stream ``salt`` for ``key``.
uniform_at = jit_columns(_rng.uniform_at, _INLINE, hash_at=hash_at, to_unit=to_unit)
#: ``core.rng.episode_keys`` for one (base key, episode index) pair of uint64.
episode_key = jit_columns(_rng.episode_key, _INLINE, mix=mix)
#: Salts are computed once, in Python, by the reference.
stream_salt = _rng.stream_salt
