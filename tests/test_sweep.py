"""Tests of ``train.sweep``: grid parsing, tables, CLI errors, and tiny eval / train sweeps on a
local Ray with 2 CPUs (one Ray session for the whole module)."""

from __future__ import annotations

import csv
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from train import sweep
from train.sweeps import grid as G
from train.sweeps import tables
from train.sweeps.train_sweep import make_trial, route, trial_state

from .conftest import one_line_error

FAST_ENV = ["episode_seconds=3"]


def read_csv(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


# --------------------------------------------------------------------------- grids (no Ray)
def test_parse_grid_parses_each_value_as_yaml():
    g = G.parse_grid(["delay=0,0.5,1.0", "fov_gated=true,false", "scenario_options={a: 1, b: 2},{a: 3}"])
    assert list(g) == ["delay", "fov_gated", "scenario_options"]
    assert g["delay"] == [0, 0.5, 1.0] and [type(v) for v in g["delay"]] == [int, float, float]
    assert g["fov_gated"] == [True, False]
    assert g["scenario_options"] == [{"a": 1, "b": 2}, {"a": 3}]


@pytest.mark.parametrize("items, match", [
    (["delay"], "expected key=v1"),
    (["=1,2"], "expected key=v1"),
    (["delay="], "expected key=v1"),
    (["delay=0,", ], "empty value"),
    (["delay=0", "delay=1"], "given twice"),
    (["delay=0.5,0.5"], "listed twice"),
    (["delay=[1,"], "cannot parse"),
])
def test_parse_grid_rejects_bad_items(items, match):
    with pytest.raises(ValueError, match=match):
        G.parse_grid(items)


def test_cells_are_the_product_in_order_and_ids_are_stable():
    g = G.parse_grid(["pos_noise_var=0,5", "delay=0,0.5"])
    cs = G.cells(g)
    assert cs == [{"pos_noise_var": 0, "delay": 0}, {"pos_noise_var": 0, "delay": 0.5},
                  {"pos_noise_var": 5, "delay": 0}, {"pos_noise_var": 5, "delay": 0.5}]
    # sorted keys: the id does not depend on the order the keys were given in
    assert G.cell_id(cs[3]) == "delay=0.5__pos_noise_var=5"
    assert G.cell_id({"delay": 0.5, "pos_noise_var": 5}) == G.cell_id({"pos_noise_var": 5, "delay": 0.5})
    assert G.cell_id({}) == "default"
    # unsafe characters are replaced, and a hash keeps look-alike cells apart
    a, b = G.cell_id({"scenario_options": {"a": 1}}), G.cell_id({"scenario_options": {"a": 2}})
    assert a != b and "/" not in a and "{" not in a and " " not in a


def test_parse_range_and_int_list():
    assert G.parse_range("lr=loguniform:1e-4:1e-3") == ("lr", ("loguniform", 1e-4, 1e-3))
    assert G.parse_range("n_epochs=int:1:5") == ("n_epochs", ("int", 1.0, 5.0))
    for bad in ("lr=loguniform:0:1", "lr=uniform:2:1", "lr=int:1.5:3", "lr=uniform:1", "lr=normal:0:1"):
        with pytest.raises(ValueError):
            G.parse_range(bad)
    assert G.parse_int_list("0,1,2", "--seeds") == [0, 1, 2]
    with pytest.raises(ValueError, match="not an integer"):
        G.parse_int_list("0,a", "--seeds")
    with pytest.raises(ValueError, match="twice"):
        G.parse_int_list("1,1", "--seeds")


def test_train_grid_routes_keys_and_builds_run_folders(tmp_path):
    assert route("delay") == "env" and route("timesteps") == "timesteps" and route("n_envs") == "n_envs"
    assert route("learning_rate") == "hp"
    g = sweep.parse_train_grid(["delay=0,0.5", "learning_rate=loguniform:1e-4:1e-3"])
    assert g == {"delay": [0, 0.5], "learning_rate": ("loguniform", 1e-4, 1e-3)}
    base = {"algo": "ppo", "env": "uav_chase_env/HoverChase-v0", "env_kwargs": {"episode_seconds": 2},
            "params": {"n_steps": 32}, "timesteps": 64, "n_envs": 2, "eval_episodes": 1, "eval_freq": 0}
    t = make_trial(base, {"delay": 0.5, "learning_rate": 1e-3, "timesteps": 128}, 3, tmp_path)
    assert t["name"] == "delay=0.5__learning_rate=0.001__timesteps=128__seed=3"
    assert Path(t["run_dir"]) == tmp_path / "trials" / t["name"]
    argv = t["argv"]
    assert argv[argv.index("--seed") + 1] == "3" and argv[argv.index("--timesteps") + 1] == "128"
    assert "episode_seconds=2" in argv and "delay=0.5" in argv and "learning_rate=0.001" in argv
    assert t["spec"]["env_kwargs"] == {"episode_seconds": 2, "delay": 0.5}
    assert t["spec"]["params"] == {"n_steps": 32, "learning_rate": 0.001}
    assert trial_state(t) == "new"
    Path(t["run_dir"]).mkdir(parents=True)
    assert trial_state(t) == "partial"  # no eval.json: retrained (folder replaced)


# --------------------------------------------------------------------------- tables (no Ray)
def test_heatmap_slices_for_one_two_and_three_keys():
    assert tables.heatmap_slices({}) == []
    assert tables.heatmap_slices({"delay": [0, 1]}) == [("delay", None, {})]
    two = tables.heatmap_slices({"delay": [0, 1], "pos_noise_var": [0, 5]})
    assert two == [("delay", "pos_noise_var", {})]
    three = tables.heatmap_slices({"delay": [0, 1], "pos_noise_var": [0, 5], "dropout_prob": [0.0, 0.1]})
    assert three == [("delay", "pos_noise_var", {"dropout_prob": 0.0}),
                     ("delay", "pos_noise_var", {"dropout_prob": 0.1})]


def test_seed_summary_mean_and_sample_std():
    rows = [{"lr": 1, "seed": 0, "in_view_fraction": 0.2}, {"lr": 1, "seed": 1, "in_view_fraction": 0.4},
            {"lr": 2, "seed": 0, "in_view_fraction": 0.9}]
    s = tables.seed_summary(rows, ["lr"], ["in_view_fraction"])
    assert [r["lr"] for r in s] == [1, 2] and [r["n_seeds"] for r in s] == [2, 1]
    assert s[0]["seeds"] == "0,1"
    assert s[0]["in_view_fraction_mean"] == pytest.approx(0.3)
    assert s[0]["in_view_fraction_std"] == pytest.approx(np.std([0.2, 0.4], ddof=1), abs=1e-6)
    assert math.isnan(s[1]["in_view_fraction_std"])  # one seed: no spread


# --------------------------------------------------------------------------- CLI errors (no Ray)
@pytest.mark.parametrize("argv, match", [
    (["eval", "--env", "HoverChase-v0", "--policy", "paper", "--grid", "delay", "--out", "X"],
     "expected key="),
    (["eval", "--env", "Nope-v0", "--policy", "paper", "--out", "X"], "unknown env"),
    (["eval", "--env", "HoverChase-v0", "--policy", "papr", "--out", "X"], "unknown policy"),
    (["eval", "--env", "HoverChase-v0", "--policy", "paper", "--grid", "dlay=0,1", "--out", "X"],
     "not an env configuration field"),
    (["eval", "--env", "HoverChase-v0", "--policy", "paper", "--episodes", "0", "--out", "X"],
     "must be >= 1"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--grid", "learning_rate=uniform:0.1:0.2",
      "--out", "X"], "need --search optuna"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--seeds", "0,x", "--out", "X"], "not an integer"),
    (["train", "--algo", "dqn", "--env", "HoverChase-v0", "--out", "X"], "unknown algorithm"),
    (["eval", "--env", "HoverChase-v0", "--policy", "paper", "--seed", "-1", "--out", "X"], "--seed"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--eval-freq", "-1", "--out", "X"], "--eval-freq"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--cpus-per-trial", "0", "--out", "X"],
     "--cpus-per-trial"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--cpus-per-trial", "nan", "--out", "X"],
     "--cpus-per-trial"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--search-seed", "-2", "--out", "X"],
     "--search-seed"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--seeds", "0,-1", "--out", "X"], "must be >= 0"),
    (["train", "--algo", "ppo", "--env", "HoverChase-v0", "--params", "n_steps", "--out", "X"],
     "invalid --params entry 'n_steps'"),
])
def test_cli_bad_input_is_one_line_and_exit_2(argv, match, tmp_path, capsys):
    argv = [str(tmp_path / "out") if a == "X" else a for a in argv]
    try:
        rc = sweep.main(argv)
    except SystemExit as e:  # argparse-level errors
        rc = e.code
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1 and err.startswith("error:") and match in err


# --------------------------------------------------------------------------- on a local Ray
@pytest.fixture(scope="module")
def ray_2cpu():
    pytest.importorskip("ray")
    from train.sweeps.runtime import init_ray

    started = init_ray(num_cpus=2)
    import ray

    assert ray.cluster_resources().get("CPU", 0) >= 1
    yield
    if started:
        ray.shutdown()


def _eval_argv(out: Path, grid: list[str], episodes: int = 2,
               heatmaps: tuple[str, ...] = ("in_view_fraction",)) -> list[str]:
    return ["eval", "--env", "HoverChase-v0", "--policy", "paper", "kalman", "--grid", *grid,
            "--env-kwargs", *FAST_ENV, "--episodes", str(episodes), "--seed", "7", "--out", str(out),
            "--heatmap-metrics", *heatmaps]


def test_eval_sweep_writes_tables_and_a_rerun_skips_finished_cells(ray_2cpu, tmp_path, capsys):
    from baselines.evaluate import evaluate_policies
    from train.sweeps.eval_sweep import run_eval_sweep

    out = tmp_path / "ev"
    assert sweep.main(_eval_argv(out, ["delay=0,0.5"])) == 0
    rows = read_csv(out / "results.csv")
    assert list(rows[0]) == ["policy", "delay", *tables.METRICS, "episodes", "seed"]
    assert [(r["policy"], r["delay"]) for r in rows] == [("paper", "0"), ("kalman", "0"),
                                                         ("paper", "0.5"), ("kalman", "0.5")]
    # every number is the one baselines.evaluate gives for that cell, run directly
    for delay in (0, 0.5):
        direct = evaluate_policies("HoverChase-v0", ["paper", "kalman"], 2, 7,
                                   {"episode_seconds": 3, "delay": delay}, progress=False)
        for r in (r for r in rows if r["delay"] == str(delay)):
            for m in tables.METRICS:
                assert float(r[m]) == pytest.approx(direct["policies"][r["policy"]][m], abs=1e-9)
            assert r["episodes"] == "2" and r["seed"] == "7"
    cell_files = sorted((out / "cells").glob("*.json"))
    assert [p.name for p in cell_files] == ["delay=0.5.json", "delay=0.json"]
    assert json.loads((out / "failures.json").read_text())["failures"] == []
    maps = sorted(p.name for p in (out / "heatmaps").glob("*.png"))
    assert maps == ["kalman__in_view_fraction.png", "paper__in_view_fraction.png"]

    # rerun: nothing recomputed, same table
    stamps = {p: p.stat().st_mtime_ns for p in cell_files}
    table = (out / "results.csv").read_text()
    capsys.readouterr()
    assert sweep.main(_eval_argv(out, ["delay=0,0.5"])) == 0
    assert "skipped 2 finished cells, 0 to run" in capsys.readouterr().out
    assert {p: p.stat().st_mtime_ns for p in cell_files} == stamps
    assert (out / "results.csv").read_text() == table

    # a grown grid runs only the new cell; a changed spec (episodes) recomputes
    o = run_eval_sweep("HoverChase-v0", ["paper", "kalman"], {"delay": [0, 0.5, 1.0]}, 2, 7, out,
                       env_kwargs={"episode_seconds": 3}, heatmap_metrics=(), log=lambda m: None)
    assert o.skipped == ["delay=0", "delay=0.5"] and o.ran == ["delay=1.0"] and o.ok
    o = run_eval_sweep("HoverChase-v0", ["paper", "kalman"], {"delay": [0]}, 3, 7, out,
                       env_kwargs={"episode_seconds": 3}, heatmap_metrics=(), log=lambda m: None)
    assert o.skipped == [] and o.ran == ["delay=0"]
    assert read_csv(out / "results.csv")[0]["episodes"] == "3"


def test_eval_sweep_failed_cell_is_reported_not_fatal(ray_2cpu, tmp_path, capsys):
    out = tmp_path / "ev"
    # Both cells are valid configs (a bad value is refused before Ray starts, below), but the
    # shipped agent reads 56-entry observations: with history_len=9 (62 entries) its cell fails
    # when evaluated, and the other cell still runs.
    argv = ["eval", "--env", "HoverChase-v0", "--policy", "paper", "train/pretrained/HoverChase-v0",
            "--grid", "history_len=9,8", "--env-kwargs", *FAST_ENV, "--episodes", "2", "--seed", "7",
            "--out", str(out), "--heatmap-metrics", "none"]
    assert sweep.main(argv) == 1
    err = capsys.readouterr().err
    assert "FAILED cell history_len=9" in err and "56-dim observations" in err
    fails = json.loads((out / "failures.json").read_text())["failures"]
    assert [f["cell_id"] for f in fails] == ["history_len=9"] and "62" in fails[0]["error"]
    rows = read_csv(out / "results.csv")
    assert [r["history_len"] for r in rows] == ["8", "8"]
    assert not (out / "cells" / "history_len=9.json").exists()


def test_eval_sweep_takes_a_zoo_run_folder_and_a_bare_model_zip(ray_2cpu, tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    import shutil

    import yaml

    # the specs baselines.evaluate takes: an rl-baselines3-zoo run folder and a bare SB3 zip
    src = Path("train/pretrained/HoverChase-v0")
    run = tmp_path / "logs" / "ppo" / "uav_chase_env-HoverChase-v0_1"
    params = run / "uav_chase_env-HoverChase-v0"
    params.mkdir(parents=True)
    shutil.copy(src / "model.zip", run / "uav_chase_env-HoverChase-v0.zip")
    shutil.copy(src / "vecnormalize.pkl", params / "vecnormalize.pkl")
    (params / "args.yml").write_text(yaml.safe_dump({"algo": "ppo", "env": "uav_chase_env/HoverChase-v0",
                                                     "env_kwargs": {}}))
    (params / "config.yml").write_text(yaml.safe_dump({"policy": "MlpPolicy", "normalize": True}))
    bare = tmp_path / "bare.zip"
    shutil.copy(src / "model.zip", bare)
    out = tmp_path / "ev"
    argv = ["eval", "--env", "HoverChase-v0", "--policy", str(run), str(bare), "--grid", "delay=0",
            "--env-kwargs", *FAST_ENV, "--episodes", "1", "--out", str(out), "--heatmap-metrics", "none"]
    assert sweep.main(argv) == 0, capsys.readouterr().err
    rows = read_csv(out / "results.csv")
    assert [r["policy"] for r in rows] == ["learned:uav_chase_env-HoverChase-v0_1", "learned:bare.zip"]
    spec = json.loads((out / "cells" / "delay=0.json").read_text())["spec"]
    assert set(spec["run_fingerprints"]) == {str(run), str(bare)}
    # a missing one is still refused up front, naming it
    capsys.readouterr()
    assert sweep.main([*argv[:4], str(tmp_path / "nope.zip"), *argv[6:]]) == 2
    assert "no such run directory or model file" in one_line_error(capsys)


@pytest.fixture
def no_ray(monkeypatch):
    """Fail if the sweep gets as far as starting Ray."""
    import train.sweeps.eval_sweep as es

    def never(*a, **k):
        raise AssertionError("Ray was started")

    monkeypatch.setattr(es, "ray_session", never)


def _quick_eval_argv(out, *grid):
    return ["eval", "--env", "HoverChase-v0", "--policy", "paper", "--episodes", "1", "--out", str(out),
            "--grid", *grid]


def test_sweep_eval_refuses_a_bad_grid_value_before_ray(no_ray, tmp_path, capsys):
    out = tmp_path / "sweep"
    assert sweep.main(_quick_eval_argv(out, "delay=0,nope")) == 2
    err = one_line_error(capsys)
    assert "grid cell delay=nope" in err and "delay='nope'" in err
    assert not out.exists()


def test_sweep_eval_refuses_an_out_that_is_a_file(no_ray, tmp_path, capsys):
    afile = tmp_path / "afile"
    afile.write_text("mine")
    assert sweep.main(_quick_eval_argv(afile, "delay=0")) == 2
    assert f"--out {afile}: is a file" in one_line_error(capsys)
    assert afile.read_text() == "mine"


@pytest.mark.parametrize("argv", [
    ["eval", "--env", "HoverChase-v0", "--policy", "paper", "--grid", "delay=0,0.5", "--episodes", "1"],
    ["train", "--algo", "ppo", "--env", "HoverChase-v0", "--grid", "delay=0,0.5", "--timesteps", "64"],
    ["train", "--algo", "ppo", "--env", "HoverChase-v0", "--grid", "delay=uniform:0:0.5", "--search",
     "optuna", "--num-samples", "1", "--timesteps", "64"],
], ids=["eval", "train", "optuna"])
def test_sweep_without_ray_is_one_line_and_writes_nothing(argv, monkeypatch, tmp_path, capsys):
    for name in ("ray", "ray.tune"):
        monkeypatch.setitem(sys.modules, name, None)  # import ray: ModuleNotFoundError
    out = tmp_path / "sweep"
    assert sweep.main([*argv, "--out", str(out)]) == 2
    assert one_line_error(capsys) == "error: train.sweep needs Ray: pip install -e '.[sweep]'"
    assert not out.exists()


@pytest.mark.parametrize("grid, match", [
    (["n_envs=1,1.5"], "grid key 'n_envs': invalid n_envs=1.5: must be an integer >= 1"),
    (["timesteps=abc"], "grid key 'timesteps': invalid timesteps='abc'"),
    (["n_envs=0"], "grid key 'n_envs': invalid n_envs=0"),
    (["timesteps=-5,64"], "grid key 'timesteps': invalid timesteps=-5"),
    (["n_steps=0,8"], "grid key 'n_steps': invalid n_steps=0"),
    (["n_envs=uniform:1:4", "--search", "optuna"], "grid key 'n_envs': uniform:1:4 is not an integer range"),
    (["timesteps=int:0:64", "--search", "optuna"], "grid key 'timesteps': invalid timesteps=0"),
    # The seed check counts the grid's largest n_envs: seed 500 with 600 sub-envs leaves [0, 1000).
    (["n_envs=2,600", "--seeds", "500"], "training seeds 500..1099 leave the training range"),
    (["n_envs=int:2:600", "--seeds", "500", "--search", "optuna"], "training seeds 500..1099"),
])
def test_train_sweep_refuses_a_bad_integer_grid_value_up_front(grid, match, monkeypatch, tmp_path, capsys):
    import train.sweeps.train_sweep as ts

    def never(*a, **k):
        raise AssertionError("Ray Tune was started")

    monkeypatch.setattr(ts, "_tune_run", never)
    out = tmp_path / "sweep"
    argv = ["train", "--algo", "ppo", "--env", "HoverChase-v0", "--out", str(out), "--grid", *grid]
    assert sweep.main(argv) == 2
    assert match in one_line_error(capsys)
    assert not out.exists()


def test_docs_failures_paragraph_matches_what_a_bad_grid_value_does(no_ray, tmp_path, capsys):
    pytest.importorskip("stable_baselines3")

    doc = " ".join(Path("docs/sweeps.md").read_text().split())
    # eval: refused up front, one error line, nothing written
    out = tmp_path / "ev"
    assert sweep.main(_quick_eval_argv(out, "delay=0.05")) == 2
    err = one_line_error(capsys)
    assert not out.exists()
    assert f"`{err}`" in doc and "exit status 2, nothing written and no `failures.json`" in doc
    # train: the same, before Ray starts
    out = tmp_path / "tr"
    argv = ["train", "--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "64", "--out", str(out),
            "--grid", "delay=0.05"]
    assert sweep.main(argv) == 2
    assert one_line_error(capsys) == err and not out.exists()
    argv = ["train", "--algo", "ppo", "--env", "HoverChase-v0", "--timesteps", "64", "--out", str(out),
            "--search", "optuna", "--grid", "delay=0.0,0.05"]
    assert sweep.main(argv) == 2
    assert one_line_error(capsys) == err and not out.exists()


def test_train_sweep_summary_over_seeds_and_rerun_skips_finished_trials(ray_2cpu, tmp_path, capsys):
    pytest.importorskip("stable_baselines3")
    from train.sweeps.train_sweep import run_train_sweep

    out = tmp_path / "tr"
    kw = dict(timesteps=64, n_envs=2, env_kwargs={"episode_seconds": 2},
              params={"n_steps": 32, "batch_size": 64, "n_epochs": 1}, eval_episodes=1, eval_freq=0,
              log=lambda m: None)
    o = run_train_sweep("ppo", "HoverChase-v0", [0, 1], out, **kw)
    assert o.ok, o.failed
    assert sorted(o.ran) == ["seed=0", "seed=1"] and o.skipped == []
    evals = {}
    for s in (0, 1):
        run = out / "trials" / f"seed={s}"
        assert {"config.yml", "model.zip", "eval.json"} <= {p.name for p in run.iterdir()}
        evals[s] = json.loads((run / "eval.json").read_text())["policies"][f"learned:seed={s}"]
    trials = read_csv(out / "trials.csv")
    assert [t["seed"] for t in trials] == ["0", "1"]
    (summary,) = read_csv(out / "summary.csv")
    assert summary["n_seeds"] == "2" and summary["seeds"] == "0,1"
    for metric in ("in_view_fraction", "mean_return", "mean_norm_distance"):
        vals = [evals[0][metric], evals[1][metric]]
        assert float(summary[f"{metric}_mean"]) == pytest.approx(np.mean(vals), abs=1e-6)
        assert float(summary[f"{metric}_std"]) == pytest.approx(np.std(vals, ddof=1), abs=1e-6)

    stamps = {s: (out / "trials" / f"seed={s}" / "eval.json").stat().st_mtime_ns for s in (0, 1)}
    o2 = run_train_sweep("ppo", "HoverChase-v0", [0, 1], out, **kw)
    assert o2.ran == [] and sorted(o2.skipped) == ["seed=0", "seed=1"]
    assert {s: (out / "trials" / f"seed={s}" / "eval.json").stat().st_mtime_ns for s in (0, 1)} == stamps

    # a finished folder is never overwritten by a trial of another spec
    with pytest.raises(ValueError, match="n_timesteps"):
        run_train_sweep("ppo", "HoverChase-v0", [0], out, **{**kw, "timesteps": 128})


def test_optuna_search_runs_samples_and_resumes_without_rerunning(ray_2cpu, tmp_path):
    pytest.importorskip("optuna")
    from train.sweeps.train_sweep import run_train_sweep

    out = tmp_path / "opt"
    kw = dict(timesteps=64, n_envs=2, env_kwargs={"episode_seconds": 2},
              params={"n_steps": 32, "batch_size": 64, "n_epochs": 1}, eval_episodes=1, eval_freq=0,
              grid={"learning_rate": ("loguniform", 1e-4, 1e-3)}, search="optuna", log=lambda m: None)
    o = run_train_sweep("ppo", "HoverChase-v0", [0], out, num_samples=1, **kw)
    assert o.ok, o.failed
    assert len(o.ran) == 1 and o.skipped == []
    first = sorted(p.name for p in (out / "samples").glob("*.json"))
    assert len(first) == 1
    sample = json.loads((out / "samples" / first[0]).read_text())
    lr = float(sample["sample"].split("=", 1)[1])
    assert 1e-4 <= lr <= 1e-3  # drawn from the log-uniform range
    assert 0.0 <= sample["in_view_fraction"] <= 1.0  # the metric Optuna optimised
    # growing the study to 2 samples runs exactly one more; the finished one is kept
    o2 = run_train_sweep("ppo", "HoverChase-v0", [0], out, num_samples=2, **kw)
    assert o2.ok, o2.failed
    assert len(o2.ran) == 1 and len(o2.skipped) == 1
    assert len(list((out / "samples").glob("*.json"))) == 2


def test_an_unreachable_cluster_address_is_refused_not_waited_for():
    """Ray retries a dead host:port without end; the sweep refuses it with one error instead."""
    import socket

    from train.sweeps.runtime import check_reachable

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    for address in (f"127.0.0.1:{port}", f"ray://127.0.0.1:{port}"):
        with pytest.raises(ValueError, match="nothing answers at 127.0.0.1"):
            check_reachable(address, timeout=2.0)
    check_reachable("auto")  # no port: Ray's to resolve
    with socket.create_server(("127.0.0.1", 0)) as live:
        check_reachable(f"127.0.0.1:{live.getsockname()[1]}", timeout=2.0)


def test_an_optuna_search_without_a_grid_writes_nothing(monkeypatch, tmp_path, capsys):
    import train.sweeps.train_sweep as ts

    monkeypatch.setattr(ts, "_tune_run", lambda *a, **k: pytest.fail("Ray Tune was started"))
    out = tmp_path / "sweep"
    argv = ["train", "--algo", "ppo", "--env", "HoverChase-v0", "--out", str(out), "--search", "optuna"]
    assert sweep.main(argv) == 2
    assert "--search optuna needs at least one --grid key" in one_line_error(capsys)
    assert not out.exists()
