"""Counter-based random numbers: every draw is a pure function of (key, stream, index).

Why not ``numpy.random.Generator`` directly? Sub-env ``i`` of the vector env must reproduce a
single env seeded the same way, and the vector env must reset any subset of its sub-envs without
a Python loop over them. A stateful generator per sub-env forces that loop; a counter-based
generator does not: the whole episode's exogenous randomness (prey route, sensor noise,
dropouts, delay jitter, wind) is ``hash(episode_key, stream, index)``, computed for any number
of sub-envs in one batched call.

The per-sub-env *seed* still flows through Gymnasium's seeded generator (``env.np_random``): it
draws the 63-bit ``base_key`` once per seeding, and episode ``e`` of that seeding uses
``episode_key(base_key, e)``. Nothing here touches NumPy's or Python's global random state.

The mixer is SplitMix64 (Steele, Lea & Flood, "Fast splittable pseudorandom number generators",
OOPSLA 2014), which passes BigCrush when used as a counter-based generator. Uniforms take the top
53 bits (``uniform_at``); the sensing noise turns pairs of them into normals by Box-Muller
(``core.sensing``).

One source for both backends: the column functions (``mix``, ``hash_at``, ``to_unit``,
``uniform_at``, ``episode_key``) are what NumPy runs over uint64 arrays and what the compiled
backend compiles for uint64 scalars (``numba_kernels.rng``). Integer arithmetic and an exact
conversion: the two backends draw bit-identical uniforms and keys.
"""

from __future__ import annotations

import math

import numpy as np

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_STREAM_MUL = np.uint64(0xD1B54A32D192ED03)
_S30, _S27, _S31, _S11 = np.uint64(30), np.uint64(27), np.uint64(31), np.uint64(11)
_ONE = np.uint64(1)
_TWO_M53 = 1.0 / 9007199254740992.0  # 2**-53


# ----------------------------------------------------------------- column functions
# Written once for both backends: over uint64 arrays for NumPy (whose integer arrays wrap
# around silently, as the hash intends; NumPy *scalars* would warn, so the NumPy path always
# passes arrays), and over uint64 scalars when compiled (``numba_kernels.rng``). Every operand
# is uint64: mixed uint64/int64 arithmetic would turn into float64 in Numba.
def mix(z):
    """SplitMix64 finaliser, elementwise on uint64 (a new array: the input is never modified)."""
    z = z ^ (z >> _S30)
    z *= _M1
    z ^= z >> _S27
    z *= _M2
    z ^= z >> _S31
    return z


def hash_at(keys, salts, index):
    """Raw 64-bit draw at flat position ``index`` (non-negative integers) of the stream whose salt
    is ``salts`` (``stream_salt``), for episode ``keys``; the three broadcast together."""
    counter = (np.uint64(index) + _ONE) * _GOLDEN
    return mix(keys ^ (salts + counter))


def to_unit(h):
    """Top 53 bits of uint64 draws as floats on [0, 1). They fit in int64, whose conversion to
    float64 is exact and much faster in NumPy than uint64's."""
    return np.int64(h >> _S11) * _TWO_M53


def uniform_at(keys, salts, index):
    """Uniform draws of several streams at chosen positions, in one batched pass.

    Each element is the draw that ``uniform(key, stream, shape)`` puts at flat position
    ``index`` of that key's row, where ``salt = stream_salt(stream)``; the three arguments
    broadcast together.
    Lets a caller draw only the entries it needs (for example one step's measurement noise)
    with exactly the values a full-episode draw would give.

    Args:
        keys: uint64 episode keys, broadcastable against ``index`` (e.g. ``(M, 1, 1)``).
        salts: uint64 stream salts, broadcastable against ``index`` (e.g. ``(C, 1, 1)``).
        index: non-negative integer flat positions (e.g. ``(C, M, B)``).
    """
    return to_unit(hash_at(keys, salts, index))


def episode_key(base_key, episode):
    """Key of episode ``episode`` of a seeding whose base key is ``base_key`` (uint64, elementwise)."""
    return mix(mix(base_key + _GOLDEN) ^ (episode * _STREAM_MUL + _GOLDEN))


# ----------------------------------------------------------------- NumPy front ends
def hash_u64(keys: np.ndarray, stream: int, n: int) -> np.ndarray:
    """Raw 64-bit draws.

    Args:
        keys: ``(M,)`` uint64 episode keys, one per sub-env.
        stream: a small integer naming what the draws are for (see ``Stream``).
        n: how many draws per key.

    Returns:
        ``(M, n)`` uint64 array; row ``i`` depends only on ``keys[i]``, ``stream`` and the column.
    """
    keys = np.asarray(keys, dtype=np.uint64).reshape(-1, 1)
    return hash_at(keys, stream_salt(stream), np.arange(n))


def uniform(keys: np.ndarray, stream: int, shape: tuple[int, ...]) -> np.ndarray:
    """Uniform draws on [0, 1), shape ``(M, *shape)``."""
    n = math.prod(shape)
    u = to_unit(hash_u64(keys, stream, n))
    return u.reshape((u.shape[0], *shape))


def stream_salt(stream: int) -> np.uint64:
    """The 64-bit salt that ``hash_at`` mixes into draws of ``stream``."""
    return mix(np.asarray([stream], dtype=np.uint64) * _STREAM_MUL + _GOLDEN)[0]


def episode_keys(base_keys: np.ndarray, episode_index: np.ndarray) -> np.ndarray:
    """Key of episode ``e`` of a seeding whose base key is ``base_key`` (elementwise)."""
    return episode_key(np.asarray(base_keys, dtype=np.uint64), np.asarray(episode_index, dtype=np.uint64))


def base_key_from_generator(generator: np.random.Generator) -> np.uint64:
    """Draw a seeding's base key from a (Gymnasium-seeded) NumPy generator."""
    return np.uint64(generator.integers(0, 2**63, dtype=np.int64))


class Stream:
    """Stream ids: one per kind of draw, so adding a draw never shifts another."""

    ROUTE = 1
    ROUTE_B = 2
    POS_NOISE = 10
    VEL_NOISE = 11
    DROPOUT_START = 20
    DROPOUT_LEN = 21
    JITTER = 30
    INIT = 40
    WIND = 50
    PREY_SENSE = 60  # the game's prey sensing noise (uav_chase_env.games.prey_view)
    PREY_SENSE_B = 61
    BUILDINGS = 62  # the road grid's building heights (core.buildings)
