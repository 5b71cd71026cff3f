"""The first compile on two cores (``numba_kernels.split_compile``): when a helper starts, that
it compiles for the kernel's own argument types, and that it runs."""

import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from uav_chase_env.core.numba_kernels import columns, routes, split_compile, warmup
from uav_chase_env.core.numba_kernels import sim as ks
from uav_chase_env.core.numba_kernels.sensing import draw_rows_one
from uav_chase_env.envs.chase_env import UAVChaseEnv


@pytest.fixture
def empty_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path))
    monkeypatch.delenv(split_compile.ENV_VAR, raising=False)
    monkeypatch.setattr(split_compile, "_cores", lambda: 2)
    (where,) = split_compile.kernel_cache_dirs()  # NUMBA_CACHE_DIR's alone
    return where


class _Popen:
    calls: list = []

    def __init__(self, cmd, **kw):
        _Popen.calls.append((cmd, kw))


def test_a_helper_starts_only_for_an_empty_cache_on_two_cores(empty_cache, monkeypatch):
    monkeypatch.setattr(split_compile.subprocess, "Popen", _Popen)
    monkeypatch.setattr(split_compile, "_HELPERS", [])
    _Popen.calls.clear()
    assert not split_compile.kernels_cached()
    assert isinstance(split_compile.start_helper(), _Popen)
    (cmd, kw), = _Popen.calls
    assert cmd[1:] == ["-m", "uav_chase_env.core.numba_kernels.split_compile", "--after-reset"]
    assert kw["env"]["NUMBA_CACHE_DIR"] == os.environ["NUMBA_CACHE_DIR"]  # the same cache
    assert kw["env"]["PYTHONPATH"].split(os.pathsep)[0] == [p for p in sys.path if p][0]
    monkeypatch.setattr(split_compile, "_cores", lambda: 1)
    assert split_compile.start_helper() is None  # one core: nothing to gain
    monkeypatch.setattr(split_compile, "_cores", lambda: 2)
    monkeypatch.setenv(split_compile.ENV_VAR, "0")
    assert split_compile.start_helper() is None  # switched off
    monkeypatch.delenv(split_compile.ENV_VAR)
    empty_cache.mkdir(parents=True, exist_ok=True)
    (empty_cache / "sim._step_chunks-612.py311.nbi").write_bytes(b"")
    assert split_compile.kernels_cached()
    assert split_compile.start_helper() is None  # a cached kernel: loading is quick
    assert len(_Popen.calls) == 1


def _signatures() -> dict:
    found = {f: len(f.signatures) for f in columns._COMPILED.values() if hasattr(f, "signatures")}
    for d in (ks._fill_prey_one, ks._reset_info_row, routes.params_one, routes.positions_one,
              draw_rows_one):
        found[d] = len(d.signatures)
    return found


def test_the_helper_compiles_only_what_the_kernels_call():
    # Compiled for other argument types than the envs' calls, the helper would compile a step
    # kernel (and callees) the process does not load (and the split would save nothing): after
    # a first use, no function may gain a signature, and both kernels have one.
    warmup.first_use()
    before = _signatures()
    env = UAVChaseEnv(backend="numba", airframe="fixed_wing", camera="gimbal", wind_speed=3.0, occlusion=True)
    env.reset(seed=1)
    state, model = env.unwrapped._state, env.unwrapped._model
    waited = []
    ks.compile_step_kernel(state, model, lambda: waited.append(True))
    assert waited == [True]
    n = state.n
    done, pending, keys = np.empty(n, dtype=bool), np.ones(n, dtype=bool), np.zeros(n, dtype=np.uint64)
    args = ks._kernel_args(state, model, state.head, ks._NO_ACTION, *ks._NO_BLOCKS, done,
                           pending, keys, ks._NO_KEYS, ks._NO_KEYS)
    assert ks._step_chunks.signatures == [ks.kernel_types(ks.STEP, 1, args)]
    assert ks._reset_chunks.signatures == [ks.kernel_types(ks.RESET, 1, args)]
    assert _signatures() == before


def test_the_first_step_waits_for_the_helper(monkeypatch):
    class Helper:
        def __init__(self):
            self.waited = 0

        def wait(self, timeout=None):
            time.sleep(0.3)
            self.waited += 1

    helper = Helper()
    monkeypatch.setattr(split_compile, "_HELPERS", [helper])
    assert split_compile.helper_running()
    # A second thread stepping meanwhile waits too (or it would compile the step kernel itself).
    first = threading.Thread(target=split_compile.wait_for_helper)
    first.start()
    time.sleep(0.05)
    split_compile.wait_for_helper()
    assert helper.waited == 1  # returned only after the first thread's wait
    first.join()
    assert helper.waited == 1 and not split_compile.helper_running()
    split_compile.wait_for_helper()  # nothing left to wait for
    assert helper.waited == 1


@pytest.mark.parametrize("first, starts", [("reset", True), ("step", False)])
def test_only_a_first_reset_starts_the_helper(monkeypatch, first, starts):
    # A first step (an env unpickled after its reset) would wait for a helper that waits for
    # the reset kernel's prey refill: it compiles both kernels itself instead.
    env = UAVChaseEnv(backend="numba")
    env.reset(seed=0)
    started = []
    monkeypatch.setattr(split_compile, "start_helper", lambda: started.append(True))
    monkeypatch.setattr(ks, "_KERNEL_CALLED", [])
    if first == "reset":
        env.reset(seed=1)
    env.step(np.zeros(3, dtype=np.float32))
    env.reset(seed=2)
    assert started == ([True] if starts else [])


def test_the_threaded_kernel_calls_the_serial_signatures():
    # The threaded kernel calls both kernels with the serial calls' argument types: it adds
    # no signature of its own (which the process would compile while the helper compiles the
    # step kernel).
    warmup.everything()
    assert len(ks._step_chunks.signatures) == 1
    assert len(ks._reset_chunks.signatures) == 1


def test_the_helper_runs():
    env = dict(os.environ, **{split_compile.ENV_VAR: "1"})
    cmd = [sys.executable, "-m", "uav_chase_env.core.numba_kernels.split_compile", "--after-reset"]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, env=env)
    assert out.returncode == 0, out.stderr
