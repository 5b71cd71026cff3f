"""The oracle reference bound and the reachability upper bound (baselines.bounds, baselines.oracle)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from baselines.bounds import check_oracle_setting, main, oracle_bound, reachable_in_view
from baselines.evaluate import evaluate_policies, make_eval_env, run_episodes
from baselines.losses import main as losses_main
from baselines.oracle import OraclePlanner
from baselines.registry import POLICIES, make_policy

from .conftest import one_line_error

# Short episodes and a short rollout keep the tests fast; a short lost_time makes losses happen.
SHORT = {"episode_seconds": 12.0, "lost_time": 1.0}
PLAN = {"plan_seconds": 4.0}


@pytest.fixture(scope="module")
def bounds():
    return {env: oracle_bound(env, 2, 1000, SHORT, **PLAN) for env in ("HoverChase-v0", "FixedWingChase-v0")}


@pytest.mark.parametrize("env", ["HoverChase-v0", "FixedWingChase-v0"])
def test_bound_json_has_the_evaluate_keys_per_episode_and_in_summary(bounds, env):
    res = bounds[env]
    policy = evaluate_policies(env, ["paper"], 2, 1000, SHORT, progress=False)["policies"]["paper"]
    assert set(res["bound"]) == set(policy)
    assert set(res["bound"]["episodes"][0]) == set(policy["episodes"][0])
    assert res["seeds"] == [1000, 1001] and res["env"] == f"uav_chase_env/{env}"
    assert [r["seed"] for r in res["bound"]["episodes"]] == [1000, 1001]
    assert res["planner"]["plan_steps"] == 40
    json.dumps(res, allow_nan=False)  # JSON-safe


@pytest.mark.parametrize("env", ["HoverChase-v0", "FixedWingChase-v0"])
def test_bound_is_at_least_the_paper_controller_and_at_most_the_reachability_bound(bounds, env):
    res = bounds[env]
    paper = evaluate_policies(env, ["paper"], 2, 1000, SHORT, progress=False)["policies"]["paper"]
    for b, p, up in zip(res["bound"]["episodes"], paper["episodes"], res["reachability"]["episodes"],
                        strict=True):
        assert b["seed"] == p["seed"] == up["seed"]
        assert b["in_view_horizon_fraction"] >= p["in_view_horizon_fraction"]
        assert b["in_view_horizon_fraction"] <= up["in_view_horizon_fraction"]


def test_on_the_fixed_wing_the_oracle_keeps_the_prey_seconds_longer_than_the_paper_controller(bounds):
    # The paper's law overshoots a slowing prey and loses it after about 5.5 s on these seeds;
    # the best plan of the family holds it about 3 s longer (its worst plan: 1 s longer).
    paper = evaluate_policies("FixedWingChase-v0", ["paper"], 2, 1000, SHORT, progress=False)
    for b, p in zip(bounds["FixedWingChase-v0"]["bound"]["episodes"],
                    paper["policies"]["paper"]["episodes"], strict=True):
        assert b["time_to_loss"] >= p["time_to_loss"] + 2.0


@pytest.mark.parametrize("env,extra", [
    ("HoverChase-v0", {}), ("FixedWingChase-v0", {}),
    # The rollout is the env's own step: the camera, the range and the buildings too.
    ("FixedWingChase-v0", {"camera": "body"}), ("HoverChase-v0", {"max_range": 45.0}),
    ("FixedWingChase-v0", {"occlusion": True, "scenario": "paper"}),
], ids=["hover", "fixed_wing", "body_camera", "max_range", "buildings"])
def test_a_plan_flown_to_its_end_delivers_the_in_view_steps_its_rollout_predicted(env, extra):
    # One plan for the whole 8 s episode, from up to 90 m off the prey (so not every step is
    # in view): the env's steps must reproduce the rollout exactly.
    kw = {"episode_seconds": 8.0, "lost_time": float("inf"), "init_offset": 90.0,
          "backend": "numpy", **extra}  # the oracle reads the NumPy driver's state
    vec = make_eval_env(env, 3, kw)
    planner = OraclePlanner(vec, plan_seconds=8.0, replan_seconds=8.0)
    eps, _ = run_episodes(planner, vec, [1000, 1001, 1002])
    vec.close()
    assert planner.plan_steps == planner.replan_steps == 80
    got = [int(e.in_fov.sum()) for e in eps]
    assert got == planner.predicted_in_view.tolist()
    assert min(got) < 80


def test_reachability_excludes_a_prey_faster_than_the_envelope():
    # A replayed prey at 100 m/s leaves any chaser (25 m/s at most) behind: after a few
    # seconds no viewing position is reachable, and the oracle cannot beat that.
    track = [[100.0 * 0.1 * k, 0.0] for k in range(41)]
    kw = {"scenario": "replay", "prey_trajectory": track, "replay_speed_max": 150.0}
    env = make_eval_env("HoverChase-v0", 1, kw)
    env.reset(seed=[0])
    ok = reachable_in_view(env)[0]
    env.close()
    assert ok[:5].all() and not ok[30:40].any() and not ok[40:].any()  # beyond the 40-step replay
    res = oracle_bound("HoverChase-v0", 1, 0, {**kw, "lost_time": float("inf")}, **PLAN)
    up = res["reachability"]["episodes"][0]["in_view_horizon_fraction"]
    assert up == pytest.approx(ok.sum() / 40)
    assert res["bound"]["in_view_horizon_fraction"] <= up < 1.0


def test_the_bound_runs_on_the_numpy_backend_whatever_the_env_kwargs_ask():
    kw = {"episode_seconds": 2.0}
    plain = oracle_bound("FixedWingChase-v0", 1, 1000, kw, plan_seconds=1.0)
    asked = oracle_bound("FixedWingChase-v0", 1, 1000, {**kw, "backend": "numba", "threads": 2},
                         plan_seconds=1.0)
    assert asked["bound"] == plain["bound"]
    assert asked["env_kwargs"]["backend"] == "numba"  # echoed as given


def test_the_bound_is_not_a_policy():
    assert "bound" not in POLICIES and "oracle" not in POLICIES
    env = make_eval_env("HoverChase-v0", 1)
    with pytest.raises(ValueError, match="unknown policy"):
        make_policy("bound", env)
    env.close()


def test_settings_the_oracle_cannot_plan_in_are_value_errors():
    with pytest.raises(ValueError, match="evasive"):
        oracle_bound("HoverChase-v0", 1, 0, {"scenario": "evasive"})
    with pytest.raises(ValueError, match="plan_seconds"):
        oracle_bound("HoverChase-v0", 1, 0, SHORT, plan_seconds=0.0)
    with pytest.raises(ValueError, match="episodes"):
        oracle_bound("HoverChase-v0", 0, 0)


@pytest.mark.parametrize("argv", [
    ["--env", "CartPole-v1"],
    ["--env", "HoverChase-v0", "--env-kwargs", "delay=-1"],
    ["--env", "HoverChase-v0", "--env-kwargs", "no_such_field=1"],
    ["--env", "HoverChase-v0", "--env-kwargs", "scenario=evasive"],
    ["--env", "HoverChase-v0", "--episodes", "0"],
    ["--env", "HoverChase-v0", "--plan-seconds", "-2"],
    ["--episodes", "2"],
])
def test_cli_bad_input_exits_2_with_one_error_line(argv, capsys):
    try:
        code = main(argv)
    except SystemExit as exc:  # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2
    assert len(err) == 1 and err[0].startswith("error: "), err


def test_cli_writes_the_json_and_prints_both_bounds(tmp_path, capsys):
    out = tmp_path / "b.json"
    argv = ["--env", "HoverChase-v0", "--episodes", "1", "--seed", "1000", "--plan-seconds", "1",
            "--env-kwargs", "episode_seconds=1.0", "--json", str(out)]
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "bound" in text and "reachability upper bound" in text
    res = json.loads(out.read_text())
    assert res["bound"]["n_episodes"] == 1 and res["episodes"] == 1
    assert 0.0 <= res["reachability"]["in_view_horizon_fraction"] <= 1.0
    assert np.isfinite(res["bound"]["in_view_horizon_fraction"])


def test_the_real_command_line_exits_2_without_traceback():
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-m", "baselines.bounds", "--env", "HoverChase-v0",
                          "--env-kwargs", "scenario=evasive"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and "evasive" in lines[0]


@pytest.mark.parametrize("value", ["1e9", "nan", "41"])
def test_a_rollout_longer_than_the_episode_is_refused(capsys, value):
    assert main(["--env", "HoverChase-v0", "--episodes", "1", "--plan-seconds", value]) == 2
    err = one_line_error(capsys)
    assert "plan_seconds" in err and "at most 40 s" in err and "horizon (40 s" in err


def test_the_default_rollout_is_allowed_on_a_short_episode():
    check_oracle_setting("HoverChase-v0", {"episode_seconds": 2.0})  # 20 s default > 2 s episode
    with pytest.raises(ValueError, match="at most 20 s"):
        check_oracle_setting("HoverChase-v0", {"episode_seconds": 2.0}, plan_seconds=21.0)


@pytest.mark.parametrize("main,argv", [
    (main, ["--env", "FixedWingChase-v0", "--episodes", "1"]),
    (losses_main, ["--env", "HoverChase-v0", "--policy", "paper", "--episodes", "1", "--bound"]),
])
def test_the_oracle_refuses_the_gimbal_camera(capsys, main, argv):
    assert main([*argv, "--env-kwargs", "camera=gimbal"]) == 2
    err = one_line_error(capsys)
    assert "camera='gimbal' is not supported by the oracle" in err and "camera=body" in err


def test_a_json_path_that_is_a_folder_is_refused_before_planning(tmp_path, capsys):
    assert main(["--env", "HoverChase-v0", "--episodes", "1", "--json", str(tmp_path)]) == 2
    assert f"--json {tmp_path}: is a folder" in one_line_error(capsys)


def test_the_published_headroom_of_the_best_fixed_wing_agent():
    # docs/bounds.md: the gap closed by the residual on standoff, standoff and orbit, from the
    # comparison file its table was written from (and the table from the file).
    import json
    from pathlib import Path

    from train.compare import BOUND_ROW, gap_closed, markdown

    docs = Path(__file__).resolve().parents[1] / "docs"
    stem = "bounds/headroom_FixedWingChase-v0-residual-standoff-dagger"
    res = json.loads((docs / f"{stem}.json").read_text())
    # (the JSON's keys are sorted, the table has the comparison's order)
    assert sorted((docs / f"{stem}.md").read_text().splitlines()) == sorted(markdown(res).splitlines())
    text = " ".join((docs / "bounds.md").read_text().split())

    def closed(setting: str, label: str) -> str:
        pols = res["settings"][setting]["policies"]
        return f"{gap_closed(pols[label], pols['paper'], pols[BOUND_ROW]):.2f}"

    agent = "learned:FixedWingChase-v0-residual-standoff-dagger"
    readme = " ".join((docs.parent / "README.md").read_text().split())
    assert (f"it closes {closed('default', agent)} of the gap between the paper's controller and a "
            f"clairvoyant bound, orbit {closed('default', 'orbit')}") in readme
    assert (f"imitated the oracle closes {closed('default', agent)} "
            f"(standoff alone {closed('default', 'standoff')})") in text
    assert (f"The residual on standoff closes {closed('lost_time_inf', agent)} of that gap, standoff "
            f"{closed('lost_time_inf', 'standoff')}, orbit {closed('lost_time_inf', 'orbit')}.") in text
