"""The benchmark script runs end to end in --quick mode (no timing assertions: timings are the
machine's business, the script's correctness is ours)."""

import importlib.util
import json
import subprocess
import sys
from pathlib import Path

import pytest

import uav_chase_env

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_env.py"


def _run(*args, timeout=120):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench") / "bench.json"
    proc = _run("--quick", "--sizes", "1,8,256", "--json", str(out), timeout=240)
    return proc, out


def test_quick_run_prints_table_and_writes_json(quick):
    proc, out = quick
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    assert "machine:" in text and "NumPy" in text and "cores" in text
    for name in ("CartPole-v1 gym.make", "hover gym.make", "fixed_wing raw", "CartPoleVectorEnv",
                 "hover vector", "fixed_wing vector", "[numpy]", "[default:"):
        assert name in text
    data = json.loads(out.read_text())
    rows = data["rows"]
    names = {(r["name"], r["num_envs"]) for r in rows}
    assert ("hover vector [numpy]", 8) in names and ("CartPoleVectorEnv", 8) in names
    for r in rows:
        assert r["env_steps_per_s"] > 0 and r["us_per_env_step"] > 0
        is_ref = r["name"].startswith("CartPole")
        assert (r["ratio_vs_cartpole"] is None) == is_ref
        if not is_ref:
            assert r["ratio_vs_cartpole"] > 0
    assert data["machine"]["numpy"] and data["machine"]["cores"] >= 1
    for mem in data["memory"]:
        assert mem["n"] == 256 and mem["state_bytes_per_env"] > 0
    assert data["backends"] == ["default", "numpy"]  # what users get, and the NumPy path
    default = f"[default: numba x{uav_chase_env.ChaseConfig().resolved_threads}]"
    assert (f"hover gym.make {default}", 1) in names and (f"fixed_wing vector {default}", 8) in names
    assert ("hover gym.make [numpy]", 1) in names
    assert {m["backend"] for m in data["memory"]} == {"default", "numpy"}
    assert "compile" not in data  # --quick skips the cold compile unless asked
    assert data["vector_windows"] >= 1 and "timed as" in text


@pytest.mark.parametrize("args, flag", [(("--sizes", "0,abc"), "--sizes"),
                                        (("--backends", "numpy,cuda"), "--backends"),
                                        (("--vector-windows", "0"), "--vector-windows")])
def test_bad_arguments_exit_nonzero_with_one_line(args, flag):
    proc = _run(*args)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and flag in lines[0] and "Traceback" not in proc.stderr


@pytest.mark.skipif(importlib.util.find_spec("numba") is None, reason="numba not installed")
def test_numba_profile_runs():
    script = SCRIPT.parent / "profile_numba.py"
    proc = subprocess.run([sys.executable, str(script), "--n", "300", "--repeats", "1"],
                          capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr
    for what in ("vector step, 2 thread(s)", "step kernel alone, 1 thread(s)", "reset:",
                 "us as autoresets in a step", "sensing row", "observation",
                 "reset, compiled loop: whole reset", "with lost_time=inf"):
        assert what in proc.stdout


def test_ppo_share_benchmark_runs():
    script = SCRIPT.parent / "bench_ppo.py"
    proc = subprocess.run([sys.executable, str(script), "--n-envs", "4", "--timesteps", "512"],
                          capture_output=True, text=True, timeout=240)
    assert proc.returncode == 0, proc.stderr
    assert "% of training time" in proc.stdout and "auto" in proc.stdout


def test_episode_digests_repeat_and_tell_configurations_apart():
    script = SCRIPT.parent / "digest_episodes.py"
    run = [sys.executable, str(script), "--backend", "numpy", "--steps", "120"]
    first, again = (subprocess.run(run, capture_output=True, text=True, timeout=240) for _ in range(2))
    assert first.returncode == 0, first.stderr
    lines = first.stdout.strip().splitlines()
    assert first.stdout == again.stdout  # the same seeds: the same episodes, the same hashes
    digests = [line.split()[-1] for line in lines]
    assert len(lines) == 11 and len(set(digests)) == len(digests)  # every configuration its own
    bad = subprocess.run([sys.executable, str(script), "--steps", "0"], capture_output=True, text=True,
                         timeout=60)
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
