"""The compiled backend (``backend="numba"``, what ``"auto"`` resolves to): Numba kernels.

This package runs the per-sub-env work (resets, lazy prey blocks, sensing rows, the step, the
observation) as loops over sub-envs compiled by Numba, so a step costs a kernel call (two with
autoresets, on one thread) instead of a few hundred NumPy calls. Nothing of the model is
rewritten here: the column functions of ``core`` (step, chaser, reward, observation, scenarios,
rng, sensing) are compiled as they are (:mod:`.columns`), with :mod:`.ops` as their ``xp``
namespace.

Results agree with the NumPy backend up to the rounding of transcendental functions: NumPy
dispatches ``log1p``, ``hypot`` and ``arctan2`` to SIMD kernels (SVML on AVX-512 machines) that
differ from the C library's by an ulp now and then, while Numba calls the C library
(``tests/test_numba_backend.py`` bounds the difference). Within the backend everything is exact:
sub-env ``i`` of the vector env reproduces a single env seeded the same way bit for bit.

Nothing here imports Numba until a model asks for this backend (``uav_chase_env.backends``
resolves ``backend="auto"`` without importing this package).
"""

from __future__ import annotations

import sys
import threading

#: A first call that takes longer than this [s] is compiling: say so on stderr.
COMPILE_NOTICE_S = 2.0

_WARM: set = set()
_NOTICED: list = []  # the notice was printed in this process

#: Vector envs with fewer sub-envs step serially whatever ``threads`` says: waking Numba's
#: thread pool costs more than it saves.
PARALLEL_MIN_ENVS = 256


def first_use(kernel):
    """``kernel``, or on its first use in this process a wrapper that runs it and, if that takes
    more than :data:`COMPILE_NOTICE_S` (compiling rather than loading from Numba's disk cache),
    prints one line saying so on stderr, once per process. Later calls get the kernel itself
    (no overhead)."""
    if kernel in _WARM:
        return kernel
    _WARM.add(kernel)

    def announced(*args):
        def notice() -> None:
            if not _NOTICED:
                _NOTICED.append(True)
                print("uav_chase_env: compiling the Numba kernels (once; later runs load them from the "
                      "cache, or pass backend='numpy')", file=sys.stderr, flush=True)

        timer = threading.Timer(COMPILE_NOTICE_S, notice)
        timer.daemon = True
        timer.start()
        try:
            return kernel(*args)
        finally:
            timer.cancel()

    return announced
