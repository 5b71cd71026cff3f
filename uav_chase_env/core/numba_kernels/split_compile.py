"""Compile the kernels on two cores the first time, when Numba's cache holds none of them.

Numba compiles in one thread, and compiling is most of a new user's first ``make`` + ``reset``
+ ``step`` (about 20 s here). The compiled driver has two kernels that share little: the reset
kernel (:func:`.sim._reset_chunks`: the prey routes, the start state) and the step kernel
(:func:`.sim._step_chunks`: ``core.step.advance``, the measurement delivery, the observation).
When its first kernel call is a reset (a step comes after one, except in an env unpickled
after its reset, which compiles both kernels itself), a process whose cache has no step kernel
starts a helper process (``python -m`` this module), which compiles the step kernel while the
process itself compiles the reset kernel; the first step, and the threaded kernel, which calls
both, wait for the helper (:func:`wait_for_helper`) and load its work from Numba's disk cache.
The helper compiles for the argument types of a real call, so what is loaded is what the
kernel asks for, and the compiled code is the same whichever process compiles it.

The one callee both kernels call and neither compiles cheaply is the prey refill
(``sim._fill_prey_one``, the routes' positions): the process compiles it first, with the reset,
and the helper compiles the rest of the step's callees first and then waits for it
(:data:`FILL_WAIT_S` at most) rather than compile it twice. If the helper fails, the process
compiles what it still needs itself. A helper is started only with two or more cores and no
step kernel in the cache (set ``UAV_CHASE_ENV_SPLIT_COMPILE=0`` to never start one); the helper
itself never starts one.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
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


def _cached(name: str) -> bool:
    """Whether Numba's cache has an index file of ``sim.<name>`` where it looks for this
    package's kernels (:func:`kernel_cache_dirs`)."""
    return any(any(d.glob(f"sim.{name}-*.nbi")) for d in kernel_cache_dirs() if d.is_dir())


def kernels_cached() -> bool:
    """Whether Numba's cache has a compiled step kernel (``sim._step_chunks``)."""
    return _cached("_step_chunks")


_HELPERS: list = []  # the started helpers (kept, so that none is reported as lost at exit)
#: The helper's flag: a process compiling the reset kernel started it (so the prey refill comes).
_AFTER_RESET = "--after-reset"
#: How long [s] the helper waits for the process's prey refill before compiling it itself.
FILL_WAIT_S = 120.0
#: How long [s] the first step waits for the helper before compiling the step kernel itself
#: (several times a slow machine's whole compile).
HELPER_WAIT_S = 300.0
_WAIT = threading.Lock()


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
        quiet = {"stdin": subprocess.DEVNULL, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
        helper = subprocess.Popen([sys.executable, "-m", __name__, _AFTER_RESET], env=env, **quiet)
    except OSError:
        return None
    _HELPERS.append(helper)
    return helper


def helper_running() -> bool:
    """Whether this process started a helper that :func:`wait_for_helper` has not waited for."""
    return bool(_HELPERS)


def wait_for_helper() -> None:
    """Wait for the helpers this process started (at most :data:`HELPER_WAIT_S`; one still
    running then is stopped, and the caller compiles what it lacks itself). Another thread
    calling it meanwhile waits too, so that no thread compiles what the helper is compiling."""
    with _WAIT:
        for helper in _HELPERS:
            try:
                helper.wait(timeout=HELPER_WAIT_S)
            except subprocess.TimeoutExpired:
                helper.kill()
                helper.wait()
        _HELPERS.clear()


def _wait_for_fill() -> None:
    """Until the process that started the helper has cached the prey refill, it is alive, and
    :data:`FILL_WAIT_S` has not passed."""
    parent, deadline = os.getppid(), time.monotonic() + FILL_WAIT_S
    while not _cached("_fill_prey_one") and os.getppid() == parent and time.monotonic() < deadline:
        time.sleep(0.05)


def main(argv: list[str] | None = None) -> int:
    """The helper: compile the step kernel for a single env's kernel calls (with
    ``--after-reset``, waiting for the starting process's prey refill before the kernel)."""
    argv = sys.argv[1:] if argv is None else argv
    os.environ[ENV_VAR] = "0"  # (never a helper of its own)
    from uav_chase_env.core.numba_kernels import sim
    from uav_chase_env.envs.chase_env import UAVChaseEnv

    env = UAVChaseEnv(backend="numba")
    sim.compile_step_kernel(env._state, env._model, _wait_for_fill if _AFTER_RESET in argv else None)
    return 0


if __name__ == "__main__":
    sys.exit(main())
