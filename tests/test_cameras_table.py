"""baselines.cameras_table: the study script, and what its published results show."""

import json
import re
from pathlib import Path

import pytest
import yaml

from baselines import cameras_table
from baselines.learned_agents import PRETRAINED, agents_for, shipped_agents
from baselines.registry import policy_label

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"
DOC = ROOT / "docs" / "cameras.md"
GIMBAL = "learned:FixedWingChase-v0-gimbal"
GIMBAL_RES = "learned:FixedWingChase-v0-gimbal-residual-standoff"
OCCLUSION_RES = "learned:FixedWingChase-v0-gimbal-occlusion-residual-standoff"


def _study(env):
    return json.loads((RESULTS / f"cameras_{env}.json").read_text())


def _cell(study, camera, occlusion):
    return next(c for c in study["cells"] if (c["camera"], c["occlusion"]) == (camera, occlusion))


def _all_policies(study, camera, occlusion):
    """The classical and the learned policies of one cell."""
    return study["policies"] + _cell(study, camera, occlusion)["learned"]


def test_the_published_tables_are_the_script_s_output_of_its_json():
    for env in cameras_table.CHASERS:
        study = _study(env)
        assert (study["episodes"], study["seed"]) == (20, 1000)
        assert (RESULTS / f"cameras_{env}.md").read_text() == cameras_table.to_markdown(study)
        cells = {(c["camera"], c["occlusion"]) for c in study["cells"]}
        assert cells == {(c, o) for c in cameras_table.CAMERAS for o in cameras_table.OCCLUSION}


def test_the_doc_s_tables_are_the_published_ones():
    doc = DOC.read_text()
    for env in cameras_table.CHASERS:
        lines = (RESULTS / f"cameras_{env}.md").read_text().splitlines()
        table = [line for line in lines if line.startswith("|")]
        section = doc.split(f"#### {env}\n\n", 1)[1].splitlines()
        assert section[: len(table)] == table and not section[len(table)].startswith("|")


def test_each_cell_has_exactly_the_shipped_agents_trained_on_it():
    """No agent is evaluated on an env it was not trained for, and none trained for a cell is
    left out."""
    agents = shipped_agents(PRETRAINED)
    for env in cameras_table.CHASERS:
        study = _study(env)
        for cell in study["cells"]:
            kwargs = {"camera": cell["camera"], "occlusion": cell["occlusion"]}
            assert cell["learned"] == [f"learned:{a.name}" for a in agents_for(env, kwargs, agents)]
            assert set(cell["learned"]) <= set(cell["result"]["policies"])
    fw = _study("FixedWingChase-v0")
    assert _cell(fw, "gimbal", False)["learned"] == [GIMBAL, GIMBAL_RES]
    assert _cell(fw, "gimbal", True)["learned"] == [OCCLUSION_RES]
    assert _cell(fw, "body", False)["learned"] == _cell(fw, "nadir", True)["learned"] == []
    assert fw["agents"][GIMBAL] == "train/pretrained/FixedWingChase-v0-gimbal"


def test_the_doc_s_training_figures_are_the_agents_config():
    doc = DOC.read_text()
    for name in ("FixedWingChase-v0-gimbal", "FixedWingChase-v0-gimbal-residual-standoff",
                 "FixedWingChase-v0-gimbal-occlusion-residual-standoff"):
        cfg = yaml.safe_load((PRETRAINED / name / "config.yml").read_text())
        run = f"{cfg['timesteps_total_run'] / 1e6:.1f} M steps, {cfg['wall_seconds_total_run']:.0f} s"
        sel = f"{cfg['selected_at_timesteps'] / 1e6:.1f} M steps, {cfg['wall_seconds']:.0f} s"
        row = next(line for line in doc.splitlines() if line.startswith(f"| `{name}` |"))
        assert row.endswith(f"| {run} | {sel} |"), row
        kwargs = " ".join(f"{k}={str(v).lower()}" for k, v in cfg["env_kwargs"].items())
        assert f"| `{kwargs}` |" in row
        for command in cfg["command"]:  # the doc gives the recorded commands
            flat = re.sub(r"\s+", " ", doc.replace("\\\n", " "))
            assert command in flat, command


def test_with_a_gimbal_the_fixed_wing_keeps_the_prey_in_view():
    study = _study("FixedWingChase-v0")
    for policy in _all_policies(study, "gimbal", False):  # learned agents included
        gimbal = cameras_table.lookup(study, "gimbal", False, policy)
        assert gimbal["in_view_fraction"] > 0.9 and gimbal["loss_rate"] < 0.1
    for policy in _all_policies(study, "nadir", False):
        nadir = cameras_table.lookup(study, "nadir", False, policy)
        assert nadir["loss_rate"] > 0.9  # no policy keeps a nadir camera on the prey
    assert len(_cell(study, "gimbal", False)["learned"]) == 2
    assert len(_cell(study, "nadir", False)["learned"]) == 4


def test_a_body_camera_costs_the_fixed_wing():
    study = _study("FixedWingChase-v0")
    for policy in cameras_table.CHASERS["FixedWingChase-v0"]:
        body = cameras_table.lookup(study, "body", False, policy)
        nadir = cameras_table.lookup(study, "nadir", False, policy)
        assert body["in_view_fraction"] < nadir["in_view_fraction"] - 0.05
    hover = _study("HoverChase-v0")
    for policy in cameras_table.CHASERS["HoverChase-v0"]:  # the hover chaser pays too, rarely a loss
        body = cameras_table.lookup(hover, "body", False, policy)
        nadir = cameras_table.lookup(hover, "nadir", False, policy)
        assert body["in_view_fraction"] < nadir["in_view_fraction"]
        assert body["loss_rate"] <= 0.1


def test_buildings_cost_the_fixed_wing_but_not_the_hover_chaser():
    """The expectation "buildings cost everyone" holds for the fixed wing, whose line of sight
    is slanted; the hover chaser flies above the prey and its line of sight clears the blocks."""
    fw, hover = _study("FixedWingChase-v0"), _study("HoverChase-v0")
    for policy in cameras_table.CHASERS["FixedWingChase-v0"]:
        for camera in ("nadir", "gimbal"):
            on = cameras_table.lookup(fw, camera, True, policy)["in_view_fraction"]
            off = cameras_table.lookup(fw, camera, False, policy)["in_view_fraction"]
            assert on < off, (camera, policy)
            if camera == "gimbal":  # the gimbal's loss-free tracking becomes a loss per episode
                assert on < off - 0.3
                assert cameras_table.lookup(fw, camera, True, policy)["loss_rate"] > 0.9
    learned = cameras_table.lookup(fw, "gimbal", True, OCCLUSION_RES)  # the learned agent's too
    worst_off = min(cameras_table.lookup(fw, "gimbal", False, p)["in_view_fraction"]
                    for p in _all_policies(fw, "gimbal", False))
    assert learned["loss_rate"] > 0.9 and learned["in_view_fraction"] < worst_off - 0.3
    for policy in cameras_table.CHASERS["HoverChase-v0"]:
        for camera in cameras_table.CAMERAS:
            on = cameras_table.lookup(hover, camera, True, policy)["in_view_fraction"]
            off = cameras_table.lookup(hover, camera, False, policy)["in_view_fraction"]
            assert abs(on - off) < 0.01, (camera, policy)


def _ranges(kwargs, specs, episodes=20):
    """``scripts/camera_range.py``'s ranges on the table's seeds."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("camera_range", ROOT / "scripts" / "camera_range.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return {s: mod.ranges("FixedWingChase-v0", kwargs, s, episodes, 1000) for s in specs}


def test_the_learned_gimbal_agent_tracks_from_afar_and_its_residual_stays_with_standoff():
    fw = _study("FixedWingChase-v0")
    m = {p: cameras_table.lookup(fw, "gimbal", False, p) for p in _all_policies(fw, "gimbal", False)}
    assert m[GIMBAL]["in_view_fraction"] == 1.0 and m[GIMBAL]["loss_rate"] == 0.0
    assert m[GIMBAL]["mean_norm_distance"] == max(v["mean_norm_distance"] for v in m.values())
    assert all(m[GIMBAL]["mean_altitude"] < m[p]["mean_altitude"] for p in fw["policies"])
    assert abs(m[GIMBAL_RES]["mean_norm_distance"] - m["standoff"]["mean_norm_distance"]) < 0.02
    far = _ranges({"camera": "gimbal"}, ["standoff", str(PRETRAINED / "FixedWingChase-v0-gimbal"),
                                         str(PRETRAINED / "FixedWingChase-v0-gimbal-residual-standoff")])
    standoff, scratch, residual = far.values()
    doc = DOC.read_text()
    for spec, r in far.items():  # the doc's table is the script's output
        assert f"| {policy_label(spec)} | {r['range_m']:.0f} | {r['tilt_deg']:.0f} |" in doc
    assert scratch["range_m"] > 3 * standoff["range_m"]  # "several times theirs"
    assert abs(residual["range_m"] - standoff["range_m"]) < 0.2 * standoff["range_m"]


def test_no_learned_agent_rescues_the_line_of_sight_among_the_buildings():
    fw = _study("FixedWingChase-v0")
    agent = cameras_table.lookup(fw, "gimbal", True, OCCLUSION_RES)
    standoff = cameras_table.lookup(fw, "gimbal", True, "standoff")
    classical = [cameras_table.lookup(fw, "gimbal", True, p) for p in fw["policies"]]
    assert agent["loss_rate"] == 1.0 and standoff["loss_rate"] == 0.95
    # longer on average than every classical policy, but inside standoff's intervals
    assert agent["mean_time_to_loss"] > max(c["mean_time_to_loss"] for c in classical)
    assert agent["in_view_horizon_fraction"] > max(c["in_view_horizon_fraction"] for c in classical)
    lo, hi = standoff["time_to_loss_ci95"]
    assert lo < agent["mean_time_to_loss"] < hi
    lo, hi = standoff["in_view_horizon_ci95"]
    assert lo < agent["in_view_horizon_fraction"] < hi
    assert abs(agent["mean_altitude"] - standoff["mean_altitude"]) < 1.0  # not higher
    r = _ranges({"camera": "gimbal", "occlusion": True},
                ["standoff", str(PRETRAINED / "FixedWingChase-v0-gimbal-occlusion-residual-standoff")])
    agent_m = r[str(PRETRAINED / "FixedWingChase-v0-gimbal-occlusion-residual-standoff")]["range_m"]
    assert agent_m > r["standoff"]["range_m"]  # not closer
    assert f"{agent_m:.0f} m against {r['standoff']['range_m']:.0f} m" in DOC.read_text()


def test_the_nadir_agents_keep_their_ranks():
    hover = _study("HoverChase-v0")
    m = {p: cameras_table.lookup(hover, "nadir", False, p) for p in _all_policies(hover, "nadir", False)}
    residuals = ["learned:HoverChase-v0-residual-kalman", "learned:HoverChase-v0-residual-kalman-climb",
                 "learned:HoverChase-v0-residual-kalman-fov-cost",
                 "learned:HoverChase-v0-residual-kalman-planar"]
    assert _cell(hover, "nadir", False)["learned"] == ["learned:HoverChase-v0", *residuals]
    best = min(v["mean_norm_distance"] for v in m.values())
    assert m["learned:HoverChase-v0"]["mean_norm_distance"] == best
    for residual in residuals:  # the residual agents track closer than their base controller
        assert m[residual]["mean_norm_distance"] < m["kalman"]["mean_norm_distance"]


def test_the_script_writes_both_files(tmp_path, monkeypatch):
    calls = []

    def fake(env, names, episodes, seed, kwargs, progress=False):
        calls.append((env, kwargs))
        return {"policies": {policy_label(n): {"in_view_fraction": 0.5, "loss_rate": 0.0,
                                               "mean_norm_distance": None} for n in names}}

    monkeypatch.setattr(cameras_table, "evaluate_policies", fake)
    assert cameras_table.main(["--out", str(tmp_path), "--env", "HoverChase-v0", "--episodes", "2",
                               "--no-progress"]) == 0
    assert len(calls) == 6 and {c[1]["camera"] for c in calls} == set(cameras_table.CAMERAS)
    text = (tmp_path / "cameras_HoverChase-v0.md").read_text()
    assert "| gimbal | on | kalman | 0.50 | 0.00 | - |" in text
    assert "| nadir | off | learned:HoverChase-v0 | 0.50 | 0.00 | - |" in text  # the shipped agent
    assert json.loads((tmp_path / "cameras_HoverChase-v0.json").read_text())["episodes"] == 2
    empty = tmp_path / "no_agents"
    empty.mkdir()
    assert cameras_table.main(["--out", str(tmp_path), "--env", "HoverChase-v0", "--agents", str(empty),
                               "--no-progress"]) == 0
    assert "learned" not in (tmp_path / "cameras_HoverChase-v0.md").read_text()


def test_bad_arguments_exit_2_with_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        cameras_table.main(["--out", "x", "--env", "Nope-v0"])
    assert e.value.code == 2
    assert capsys.readouterr().err.startswith("error: ")
    with pytest.raises(ValueError, match="unknown env"):
        cameras_table.run_study("Nope-v0", 1, 0)
    assert cameras_table.main(["--out", "x", "--agents", "/nonexistent/agents"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: --agents /nonexistent/agents") and err.count("\n") == 1
