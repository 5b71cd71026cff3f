"""backend="auto" (the default) and the thread count: resolution, exposure, Numba's absence."""

import subprocess
import sys

import gymnasium as gym
import pytest

import uav_chase_env  # noqa: F401
from uav_chase_env import ChaseConfig, backends

HOVER = "uav_chase_env/HoverChase-v0"


def test_auto_is_the_default_and_resolves_to_the_compiled_path():
    cfg = ChaseConfig()
    assert cfg.backend == "auto" and backends.numba_available()
    assert cfg.resolved_backend == "numba"
    assert cfg.resolved_threads == backends.default_threads() >= 1
    env = gym.make(HOVER)
    assert env.unwrapped.backend == "numba"
    vec = gym.make_vec(HOVER, num_envs=2, vectorization_mode="vector_entry_point")
    assert vec.backend == "numba"
    assert gym.make(HOVER, backend="numpy").unwrapped.backend == "numpy"


def test_explicit_backends_and_threads():
    assert ChaseConfig(backend="numpy").resolved_backend == "numpy"
    assert ChaseConfig(backend="numpy").resolved_threads == 1
    assert ChaseConfig(backend="numba", threads=3).resolved_threads == 3
    assert ChaseConfig(threads=1).resolved_threads == 1


def test_default_threads_follow_numba_num_threads(monkeypatch):
    monkeypatch.setenv("NUMBA_NUM_THREADS", "1")
    assert backends.default_threads() == 1


def test_without_numba_auto_falls_back_and_numba_is_a_clear_error(monkeypatch):
    monkeypatch.setattr(backends, "numba_available", lambda: False)
    cfg = ChaseConfig()
    assert cfg.resolved_backend == "numpy" and cfg.resolved_threads == 1
    with pytest.raises(ValueError, match=r"invalid backend='numba'.*pip install numba"):
        ChaseConfig(backend="numba")


def test_a_compiled_gap_is_refused_for_numba_and_falls_back_for_auto(monkeypatch):
    monkeypatch.setattr(backends, "compiled_unsupported", lambda cfg: "feature X needs NumPy")
    assert ChaseConfig().resolved_backend == "numpy"
    with pytest.raises(ValueError, match="invalid backend='numba': feature X needs NumPy"):
        ChaseConfig(backend="numba")


def test_a_process_where_numba_does_not_import_runs_on_numpy():
    code = (
        "import sys; sys.modules['numba'] = None\n"  # `import numba` raises ImportError
        "import gymnasium as gym, uav_chase_env\n"
        "env = gym.make('uav_chase_env/HoverChase-v0')\n"
        "env.reset(seed=0); env.step(env.action_space.sample())\n"
        "print(env.unwrapped.backend)\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "numpy"
