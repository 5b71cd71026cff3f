"""Which execution path steps the model: ``backend="auto"`` and the default thread count.

A leaf module: the config asks it what ``"auto"`` means on this machine without importing
either execution path (:func:`compiled_unsupported` reads the compiled driver's route table,
for a config that may run compiled, where Numba imports).

* ``"numba"``: the compiled driver (``core.numba_kernels``), the default wherever Numba
  imports (it is a core dependency);
* ``"numpy"``: the NumPy driver (``core.sim``), the fallback, and the one to pick when Numba's
  first compile (about 20 s, cached on disk afterwards) is not worth it for a short script.

Both run the same model functions and agree within the tolerances documented in
``docs/performance.md`` (each is bit-for-bit reproducible with itself for a seed).
"""

from __future__ import annotations

import functools
import os

BACKENDS = ("auto", "numpy", "numba")


@functools.cache
def numba_available() -> bool:
    """Whether Numba imports here (cached per process)."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


def resolve_backend(requested: str, unsupported: str | None = None) -> str:
    """``"numba"`` or ``"numpy"`` for a requested backend.

    Args:
        requested: one of :data:`BACKENDS`.
        unsupported: why the compiled path cannot run this configuration, or ``None``. With
            ``"auto"`` such a configuration runs on NumPy; with ``"numba"`` it is an error.

    Raises:
        ValueError: ``"numba"`` requested where Numba does not import or the configuration
            needs a feature the compiled path lacks.
    """
    if requested == "numpy":
        return "numpy"
    if requested == "numba":
        if not numba_available():
            raise ValueError(
                "invalid backend='numba': Numba does not import here (pip install numba), "
                "use backend='auto' or 'numpy'"
            )
        if unsupported is not None:
            raise ValueError(f"invalid backend='numba': {unsupported}; use backend='auto' or 'numpy'")
        return "numba"
    return "numba" if numba_available() and unsupported is None else "numpy"


def default_threads() -> int:
    """Threads a large compiled vector env uses by default: the cores this process may run
    on, capped by ``NUMBA_NUM_THREADS`` when set (results never depend on it)."""
    try:
        cores = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        cores = os.cpu_count() or 1
    cap = os.environ.get("NUMBA_NUM_THREADS", "")
    if cap.isdigit() and int(cap) > 0:
        cores = min(cores, int(cap))
    return max(1, cores)


def compiled_unsupported(cfg) -> str | None:
    """Why the compiled path cannot run ``cfg`` (a config), or ``None`` if it can (or if Numba
    does not import, when nothing runs compiled anyway).

    Every model feature runs on both paths today. A feature added to the NumPy driver first is
    named here, so that ``backend="numba"`` refuses it at construction and ``"auto"`` falls back
    to NumPy, instead of the compiled driver running another branch: a scenario whose route the
    compiled driver does not evaluate is found by that driver's own table
    (``core.numba_kernels.routes.unsupported``, imported only here and only with Numba).
    """
    if not numba_available():
        return None
    from uav_chase_env.core.numba_kernels.routes import unsupported

    return unsupported(cfg.scenario)
