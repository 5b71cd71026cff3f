"""The evaluation harness (baselines.evaluate): seeds, determinism, learned runs, CLI errors."""

from __future__ import annotations

import json
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import uav_chase_env  # noqa: F401
from baselines import PaperController
from baselines.evaluate import episode_seeds, evaluate_policies, main, resolve_env_id
from baselines.metrics import EpisodeData, episode_row

SHORT = {"episode_seconds": 3.0}
SHORT_ARGS = ["--env-kwargs", "episode_seconds=3.0"]


def test_seed_list_and_env_ids():
    assert episode_seeds(1000, 3) == [1000, 1001, 1002]
    assert resolve_env_id("HoverChase-v0") == "uav_chase_env/HoverChase-v0"
    assert resolve_env_id("uav_chase_env/FixedWingChase-v0") == "uav_chase_env/FixedWingChase-v0"
    with pytest.raises(ValueError, match="unknown env"):
        resolve_env_id("CartPole-v1")


def test_episode_i_is_the_single_env_reset_with_seed_s_plus_i_whatever_the_chunking():
    kw = {"episode_seconds": 4.0, "pos_noise_var": 30.0, "lost_time": 0.5}
    a = evaluate_policies("HoverChase-v0", ["paper"], 5, 40, kw, progress=False, chunk_size=2)
    b = evaluate_policies("HoverChase-v0", ["paper"], 5, 40, kw, progress=False)
    assert a == b
    rows = a["policies"]["paper"]["episodes"]
    assert [r["seed"] for r in rows] == [40, 41, 42, 43, 44]
    # Episode 3 by hand on the single env from gym.make.
    env = gym.make("uav_chase_env/HoverChase-v0", **kw)
    pol = PaperController(env)
    obs, _ = env.reset(seed=43)
    rec = {"in_fov": [], "nd": [], "z": [], "r": [], "d": []}
    start, term = True, False
    while True:
        action, _ = pol.predict(obs, episode_start=[start])
        start = False
        obs, r, term, trunc, info = env.step(action)
        rec["in_fov"].append(info["in_fov"])
        rec["nd"].append(info["distance"] / info["fov_radius"])
        rec["z"].append(info["chaser_pos"][2])
        rec["r"].append(r)
        rec["d"].append(info["distance"])
        if term or trunc:
            break
    want = episode_row(EpisodeData(43, np.array(rec["in_fov"]), np.array(rec["nd"]), np.array(rec["z"]),
                                   np.array(rec["r"]), term, 0.1, horizon=40,
                                   planar_distance=np.array(rec["d"])))
    assert rows[3] == want


def test_json_structure_and_byte_identical_reruns(tmp_path, capsys):
    out1, out2 = tmp_path / "a.json", tmp_path / "b.json"
    args = ["--env", "FixedWingChase-v0", "--policy", "paper", "naive", "kalman", "orbit",
            "--episodes", "3", "--seed", "5", "--no-progress", *SHORT_ARGS, "lost_time=1.0"]
    assert main([*args, "--json", str(out1)]) == 0
    assert main([*args, "--json", str(out2)]) == 0
    assert out1.read_bytes() == out2.read_bytes()
    table = capsys.readouterr().out
    for name in ("paper", "naive", "kalman", "orbit", "in-view", "steps/s"):
        assert name in table
    res = json.loads(out1.read_text())
    assert res["env"] == "uav_chase_env/FixedWingChase-v0" and res["seeds"] == [5, 6, 7]
    assert res["env_kwargs"] == {"episode_seconds": 3.0, "lost_time": 1.0}
    for m in res["policies"].values():
        for key in ("in_view_fraction", "mean_norm_distance", "p95_norm_distance", "loss_rate",
                    "mean_altitude", "max_altitude", "mean_return", "episodes", "in_view_ci95",
                    "mean_reacquisition_time"):
            assert key in m
        assert len(m["episodes"]) == 3
    assert "steps_per_second" not in out1.read_text()


def test_a_learned_run_is_loaded_by_the_registered_loader_and_named_by_its_folder(tmp_path, monkeypatch):
    from baselines import registry

    run = tmp_path / "HoverChase-v0"
    run.mkdir()
    calls = []

    def load_agent(run_dir, env, env_id=None):
        calls.append(str(run_dir))
        return PaperController(env)  # stands in for the learned policy: same predict()

    # Only this loader, and no entry points: the registry must use what is registered.
    monkeypatch.setattr(registry, "_LOADERS", [])
    monkeypatch.setattr(registry, "_plugins_loaded", True)
    registry.register_loader(lambda d: d == str(run), load_agent)
    res = evaluate_policies("HoverChase-v0", ["paper", str(run)], 2, 0, SHORT, progress=False)
    assert calls == [str(run)]
    assert list(res["policies"]) == ["paper", "learned:HoverChase-v0"]
    assert res["policies"]["paper"] == res["policies"]["learned:HoverChase-v0"]


def _fail(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "\n" not in err and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("argv, needle", [
    (["--env", "HoverChase-v0", "--policy", "pid"], "unknown policy 'pid'"),
    (["--env", "Nope-v0", "--policy", "paper"], "unknown env 'Nope-v0'"),
    (["--env", "HoverChase-v0", "--policy", "./no/such/run"], "no such run directory"),
    (["--env", "HoverChase-v0", "--policy", "paper", "--env-kwargs", "foo=1"], "'foo'"),
    (["--env", "HoverChase-v0", "--policy", "paper", "--env-kwargs", "dt=-1"], "dt"),
    (["--env", "HoverChase-v0", "--policy", "paper", "--env-kwargs", "dt"], "expected key=value"),
    (["--env", "HoverChase-v0", "--policy", "paper", "--env-kwargs", "dt=[1"], "cannot parse"),
    (["--env", "HoverChase-v0", "--policy", "paper", "paper"], "appears twice"),
    (["--env", "HoverChase-v0", "--policy", "orbit"], "fixed-wing"),
    (["--env", "HoverChase-v0", "--policy", "paper:gamma=-2"], "gamma"),
])
def test_bad_cli_input_gives_one_clear_line(capsys, argv, needle):
    assert needle in _fail(capsys, [*argv, "--episodes", "1", "--no-progress"])


@pytest.mark.parametrize("module", ["baselines.evaluate", "baselines.bounds"])
def test_an_absurd_episode_count_is_refused_before_anything_runs(capsys, module):
    import importlib

    run = importlib.import_module(module).main
    argv = ["--env", "HoverChase-v0", "--episodes", str(10**11), "--no-progress"]
    if module == "baselines.evaluate":
        argv += ["--policy", "paper"]
    else:
        argv.remove("--no-progress")
    assert run(argv) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: ") and "episodes" in err and "100000" in err and "\n" not in err


def test_a_bad_json_path_is_refused_before_the_episodes(tmp_path, capsys, monkeypatch):
    import baselines.evaluate as ev

    monkeypatch.setattr(ev, "evaluate_policies", lambda *a, **k: pytest.fail("episodes ran"))
    err = _fail(capsys, ["--env", "HoverChase-v0", "--policy", "paper", "--episodes", "1", "--no-progress",
                         "--json", str(tmp_path / "no" / "such" / "dir" / "x.json")])
    assert "--json" in err and "does not exist" in err


def test_a_corrupt_model_file_gives_one_clear_line(tmp_path, capsys):
    run = tmp_path / "broken_run"
    run.mkdir()
    (run / "model.zip").write_bytes(b"not a zip archive")
    (run / "config.yml").write_text("{algo: ppo, env: uav_chase_env/HoverChase-v0, normalize: false}\n")
    err = _fail(capsys, ["--env", "HoverChase-v0", "--policy", str(run), "--episodes", "1", "--no-progress"])
    assert "broken_run" in err or "train" in err


def test_the_real_command_line_exits_2_without_traceback():
    proc = subprocess.run([sys.executable, "-m", "baselines.evaluate", "--env", "HoverChase-v0",
                           "--policy", "pid"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip().count("\n") == 0 and "Traceback" not in proc.stderr
    assert proc.stderr.startswith("error: unknown policy")


@pytest.mark.parametrize("argv", [["--seed", "-1"], ["--episodes", "0"], ["--chunk-size", "-4"]])
def test_numeric_flags_are_checked_by_the_parser(capsys, argv):
    with pytest.raises(SystemExit) as e:
        main(["--env", "HoverChase-v0", "--policy", "paper", *argv])
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and err.startswith("error:") and argv[0] in err and "\n" not in err


NEW_KEYS = ("in_view_horizon_fraction", "in_view_horizon_ci95", "mean_time_to_loss", "time_to_loss_ci95",
            "mean_planar_distance", "planar_distance_ci95")


def test_loss_aware_metrics_in_the_json_and_the_table(capsys):
    kw = {"episode_seconds": 3.0, "lost_time": 0.3, "pos_noise_var": 400.0, "vel_noise_var": 400.0}
    res = evaluate_policies("FixedWingChase-v0", ["naive"], 3, 7, kw, progress=False)
    m = res["policies"]["naive"]
    for key in NEW_KEYS:
        assert key in m
    rows = m["episodes"]
    for r in rows:
        assert r["horizon"] == 30
        want = r["in_view_fraction"] * r["steps"] / 30
        assert r["in_view_horizon_fraction"] == pytest.approx(want, abs=1e-6)
        assert r["time_to_loss"] == pytest.approx(0.1 * (r["steps"] if r["terminated"] else 30))
    assert m["mean_planar_distance"] > 0
    assert main(["--env", "FixedWingChase-v0", "--policy", "naive", "--episodes", "2", "--no-progress",
                 "--env-kwargs", "episode_seconds=3.0"]) == 0
    head = capsys.readouterr().out.splitlines()[1]
    for col in ("in-view/horizon", "time to loss [s]", "mean d [m]"):
        assert col in head


def test_a_replay_shorter_than_the_horizon_is_scored_over_its_own_length():
    track = [[2.0 * k, 0.0] for k in range(21)]  # 20 steps at 20 m/s, shorter than 400
    kw = {"scenario": "replay", "prey_trajectory": track}
    row = evaluate_policies("HoverChase-v0", ["paper"], 1, 0, kw, progress=False)["policies"]["paper"]
    ep = row["episodes"][0]
    assert ep["steps"] == ep["horizon"] == 20
    assert ep["in_view_horizon_fraction"] == ep["in_view_fraction"] == 1.0
    assert row["mean_time_to_loss"] == pytest.approx(2.0)
