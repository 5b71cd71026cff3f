"""Compiled kernels are cached on disk: a second process loads them instead of compiling, and a
first call that compiles for long says so in one line."""

import os
import subprocess
import sys
import time

CHILD = """
import gymnasium as gym, uav_chase_env
from uav_chase_env.core.numba_kernels import sim as ks
from uav_chase_env.core.numba_kernels import warmup
warmup.first_use()
# The entry kernels (a cached kernel brings the model functions it calls along, compiled).
kernels = [ks._step_chunks, ks._reset_chunks]
print(sum(k.stats.cache_misses.total() for k in kernels), sum(k.stats.cache_hits.total() for k in kernels))
"""


def _run(env=None):
    out = subprocess.run([sys.executable, "-c", CHILD], capture_output=True, text=True, timeout=900, env=env)
    assert out.returncode == 0, out.stderr
    misses, hits = map(int, out.stdout.split())
    return misses, hits, out.stderr


def test_a_second_process_loads_the_kernels_from_the_cache(tmp_path, monkeypatch):
    # An empty cache directory, as on a fresh clone (the first run compiles: about 15-50 s).
    from uav_chase_env.core.numba_kernels import split_compile

    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path))
    env.pop(split_compile.ENV_VAR, None)
    misses, _, _ = _run(env)
    assert misses >= 1
    # With two cores the run started a helper, which compiled the step kernel into the cache.
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    (where,) = split_compile.kernel_cache_dirs()
    if split_compile._cores() >= 2:
        deadline = time.monotonic() + 300
        while not any(where.glob("sim._step_chunks-*.nbi")) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert any(where.glob("sim._step_chunks-*.nbi"))
    misses, hits, err = _run(env)
    assert misses == 0, f"{misses} kernels were compiled again"
    assert hits >= 1  # the kernel was loaded from the cache
    assert "compiling the Numba kernels" not in err  # loading is quick: no notice


def test_a_long_first_call_prints_one_notice(monkeypatch, capsys):
    from uav_chase_env.core import numba_kernels

    monkeypatch.setattr(numba_kernels, "COMPILE_NOTICE_S", 0.05)
    monkeypatch.setattr(numba_kernels, "_NOTICED", [])

    def slow(x):
        time.sleep(0.3)
        return x + 1

    def slow2(x):
        time.sleep(0.3)
        return x

    assert numba_kernels.first_use(slow)(1) == 2
    assert numba_kernels.first_use(slow2)(1) == 1
    assert numba_kernels.first_use(slow) is slow  # later uses: the kernel itself
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1 and "compiling the Numba kernels" in lines[0]
