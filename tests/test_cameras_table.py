"""baselines.cameras_table: the study script, and what its published results show."""

import json
from pathlib import Path

import pytest

from baselines import cameras_table

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "docs" / "results"


def _study(env):
    return json.loads((RESULTS / f"cameras_{env}.json").read_text())


def test_the_published_tables_are_the_script_s_output_of_its_json():
    for env in cameras_table.CHASERS:
        study = _study(env)
        assert (study["episodes"], study["seed"]) == (20, 1000)
        assert (RESULTS / f"cameras_{env}.md").read_text() == cameras_table.to_markdown(study)
        cells = {(c["camera"], c["occlusion"]) for c in study["cells"]}
        assert cells == {(c, o) for c in cameras_table.CAMERAS for o in cameras_table.OCCLUSION}


def test_with_a_gimbal_the_fixed_wing_keeps_the_prey_in_view():
    study = _study("FixedWingChase-v0")
    for policy in cameras_table.CHASERS["FixedWingChase-v0"]:
        gimbal = cameras_table.lookup(study, "gimbal", False, policy)
        nadir = cameras_table.lookup(study, "nadir", False, policy)
        assert gimbal["in_view_fraction"] > 0.9 and gimbal["loss_rate"] < 0.1
        assert nadir["loss_rate"] > 0.9  # no policy keeps a nadir camera on the prey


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
    for policy in cameras_table.CHASERS["HoverChase-v0"]:
        for camera in cameras_table.CAMERAS:
            on = cameras_table.lookup(hover, camera, True, policy)["in_view_fraction"]
            off = cameras_table.lookup(hover, camera, False, policy)["in_view_fraction"]
            assert abs(on - off) < 0.01, (camera, policy)


def test_the_script_writes_both_files(tmp_path, monkeypatch):
    calls = []

    def fake(env, names, episodes, seed, kwargs, progress=False):
        calls.append((env, kwargs))
        return {"policies": {n: {"in_view_fraction": 0.5, "loss_rate": 0.0, "mean_norm_distance": None}
                             for n in names}}

    monkeypatch.setattr(cameras_table, "evaluate_policies", fake)
    assert cameras_table.main(["--out", str(tmp_path), "--env", "HoverChase-v0", "--episodes", "2",
                               "--no-progress"]) == 0
    assert len(calls) == 6 and {c[1]["camera"] for c in calls} == set(cameras_table.CAMERAS)
    text = (tmp_path / "cameras_HoverChase-v0.md").read_text()
    assert "| gimbal | on | kalman | 0.50 | 0.00 | - |" in text
    assert json.loads((tmp_path / "cameras_HoverChase-v0.json").read_text())["episodes"] == 2


def test_bad_arguments_exit_2_with_one_line(capsys):
    with pytest.raises(SystemExit) as e:
        cameras_table.main(["--out", "x", "--env", "Nope-v0"])
    assert e.value.code == 2
    assert capsys.readouterr().err.startswith("error: ")
    with pytest.raises(ValueError, match="unknown env"):
        cameras_table.run_study("Nope-v0", 1, 0)
