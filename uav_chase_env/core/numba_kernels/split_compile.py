"""Compile the kernels on two cores the first time, when Numba's cache holds none of them.

Numba compiles in one thread, and the compiled step (:func:`.sim._chunks`) with its callees is
most of a new user's first ``make`` + ``reset`` + ``step`` (about 20 s here). Its callees form
two halves that share little: what a reset calls (the prey routes, the start state) and what
``core.step.advance`` calls (the chaser, camera and reward models). On its first kernel call a
process whose cache is empty starts a helper process (``python -m`` this module), which
compiles the second half (:func:`.sim._step_side`) while the process itself compiles the first
(:func:`.sim._reset_side`); Numba's disk cache carries the helper's work over, so compiling
:func:`.sim._chunks` afterwards only loads it. Both halves are compiled for the argument types
of a real call, so what is loaded is what the kernel asks for. The compiled code is the same
whichever process compiles it.

Nothing waits for the helper: if it is slow, or fails, the process compiles what it still
needs itself. It is started only with two or more cores and no step kernel in the cache (set
``UAV_CHASE_ENV_SPLIT_COMPILE=0`` to never start it); the helper itself never starts one.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from uav_chase_env.core.numba_kernels import cache

#: Set to ``0`` to compile in one process.
ENV_VAR = "UAV_CHASE_ENV_SPLIT_COMPILE"
_KERNELS = Path(os.path.abspath(__file__)).parent


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not on Linux
        return os.cpu_count() or 1


def kernel_cache_dirs() -> list[Path]:
    """Where Numba looks for the kernels' cache files: under ``NUMBA_CACHE_DIR`` alone if it is
    set, else beside the sources and in the user-wide cache (of :func:`.cache.cache_dirs`)."""
    dirs = cache.cache_dirs([_KERNELS])
    user = os.environ.get("NUMBA_CACHE_DIR")
    return [d for d in dirs if d.is_relative_to(user)] if user else dirs


def kernels_cached() -> bool:
    """Whether Numba's cache has a compiled step kernel (index files of ``sim._chunks``) where
    it looks for this package's kernels (:func:`kernel_cache_dirs`)."""
    return any(any(d.glob("sim._chunks-*.nbi")) for d in kernel_cache_dirs() if d.is_dir())


_HELPERS: list = []  # the started helpers (kept, so that none is reported as lost at exit)


def start_helper() -> subprocess.Popen | None:
    """Start the helper if the cache has no step kernel, there are two cores or more and
    :data:`ENV_VAR` is not ``0``; returns it (``None`` if not started)."""
    python = os.path.basename(sys.executable or "").lower()  # (an embedding program's is not a Python)
    if os.environ.get(ENV_VAR, "1") == "0" or _cores() < 2 or not python.startswith("python"):
        return None
    if kernels_cached():
        return None
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in sys.path if p))  # this process's imports
    try:
        helper = subprocess.Popen([sys.executable, "-m", __name__], env=env, stdin=subprocess.DEVNULL,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    except OSError:
        return None
    _HELPERS.append(helper)
    return helper


def main() -> int:
    """The helper: compile the step's half for a single env's kernel calls."""
    os.environ[ENV_VAR] = "0"  # (never a helper of its own)
    from uav_chase_env.core.numba_kernels import sim
    from uav_chase_env.envs.chase_env import UAVChaseEnv

    env = UAVChaseEnv(backend="numba")
    sim.compile_step_side(env._state, env._model)
    return 0


if __name__ == "__main__":
    sys.exit(main())
