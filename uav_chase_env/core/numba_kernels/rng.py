"""``core.rng``'s counter-based draws for one (key, stream, index) at a time, compiled.

Bit-identical to ``core.rng`` (integer arithmetic; the float conversion is exact). Every
operand is ``uint64``: Numba turns mixed ``uint64``/``int64`` arithmetic into float64.
"""

from __future__ import annotations

import numba
import numpy as np

from uav_chase_env.core import rng as _ref
from uav_chase_env.core.numba_kernels import cache

cache.ensure_fresh()  # before any kernel is compiled or loaded from the disk cache

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_ONE = np.uint64(1)
_STREAM_MUL = np.uint64(0xD1B54A32D192ED03)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2**-53


@numba.njit(inline="always", cache=True)
def mix(z):
    """SplitMix64 finaliser of one uint64 (as ``core.rng._mix``)."""
    z = z ^ (z >> _S30)
    z = z * _M1
    z = z ^ (z >> _S27)
    z = z * _M2
    return z ^ (z >> _S31)


@numba.njit(inline="always", cache=True)
def uniform_at(key, salt, index):
    """The uniform on [0, 1) at flat position ``index`` (int) of stream ``salt`` for ``key``:
    ``core.rng.uniform_at`` for one element."""
    counter = (np.uint64(index) + _ONE) * _GOLDEN
    h = mix(key ^ (salt + counter))
    return np.int64(h >> _S11) * _TWO_M53


def stream_salt(stream: int) -> np.uint64:
    """The salt of ``stream`` (computed by the reference)."""
    return _ref.stream_salt(stream)


@numba.njit(inline="always", cache=True)
def episode_key(base_key, episode):
    """``core.rng.episode_keys`` for one (base key, episode index) pair of uint64."""
    return mix(mix(base_key + _GOLDEN) ^ (episode * _STREAM_MUL + _GOLDEN))
