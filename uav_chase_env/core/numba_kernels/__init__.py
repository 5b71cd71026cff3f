"""The optional compiled backend (``backend="numba"``): the hot path as Numba kernels.

The NumPy backend is the reference. This package re-expresses its per-sub-env work (resets,
lazy prey blocks, sensing rows, the step, the observation) as loops over sub-envs compiled by
Numba, so a step costs one kernel call instead of a few hundred NumPy calls. The dynamics,
the FOV geometry, the reward terms, the evasive prey, the counter-based draws and the sensing
rows are not rewritten: the column functions of ``core.chaser``, ``core.reward``,
``core.scenarios``, ``core.rng`` and ``core.sensing`` are compiled as they are
(:mod:`.columns`), with :mod:`.ops` as their ``xp`` namespace.

Results agree with the NumPy backend up to the rounding of transcendental functions: NumPy
dispatches ``log1p``, ``hypot`` and ``arctan2`` to SIMD kernels (SVML on AVX-512 machines) that
differ from the C library's by an ulp now and then, while Numba calls the C library
(``tests/test_numba_backend.py`` bounds the difference). Within the backend everything is exact:
sub-env ``i`` of the vector env reproduces a single env seeded the same way bit for bit.

Nothing here imports Numba until a model asks for this backend.
"""

from __future__ import annotations

import importlib.util

#: Vector envs with fewer sub-envs step serially whatever ``threads`` says: waking Numba's
#: thread pool costs more than it saves.
PARALLEL_MIN_ENVS = 256


def available() -> bool:
    """Whether Numba can be imported (the ``fast`` extra)."""
    return importlib.util.find_spec("numba") is not None


def require() -> None:
    """Raise a clear error if Numba is missing."""
    if not available():
        raise ValueError(
            "invalid backend='numba': Numba is not installed; pip install 'uav-chase-env[fast]' "
            "(or numba) or use backend='numpy'"
        )
