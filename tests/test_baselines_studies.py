"""The paper reproduction and the robustness study scripts produce their outputs."""

import json

import numpy as np
import pytest

from baselines import reproduce_paper, robustness


def _png_ok(path):
    from PIL import Image

    im = np.asarray(Image.open(path).convert("RGB"))
    return im.size > 0 and im.reshape(-1, 3).std(axis=0).max() > 1.0


def test_reproduce_paper_writes_figures_and_summary(tmp_path):
    summary = reproduce_paper.reproduce(str(tmp_path), seed=0, episodes=1)
    on_disk = json.loads((tmp_path / "summary.json").read_text())
    assert on_disk["chasers"].keys() == {"hover", "fixed_wing"}
    for name in ("fig2_hover_chase.png", "fig3_hover_altitude.png", "fig4_fixed_wing_chase.png",
                 "fig5_fixed_wing_altitude.png"):
        assert _png_ok(tmp_path / name)
    hover = summary["chasers"]["hover"]["figure_chase"]
    assert hover["duration_s"] == pytest.approx(40.0)  # lost_time=inf: the full chase
    assert hover["altitude_min_m"] >= 30.0 - 1e-9  # the altitude law only climbs
    # The FIR noise measurement agrees with its closed form and grows as 1/T.
    fir = summary["fir_acceleration_noise"]
    for row in fir:
        assert row["measured_std_per_axis_mps2"] == pytest.approx(row["theory_std_per_axis_mps2"], rel=0.15)
    assert fir[1]["theory_std_per_axis_mps2"] == pytest.approx(2 * fir[0]["theory_std_per_axis_mps2"])


def test_reproduce_paper_cli_error(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    assert reproduce_paper.main(["--out", str(blocker / "sub"), "--episodes", "1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:")


def test_robustness_study_small_grid(tmp_path):
    study = robustness.run_study(episodes=2, seed=5, delays=(0.0, 0.5), noises=(0.0, 5.0),
                                 chasers={"HoverChase-v0": ("paper", "naive")}, steps=60)
    tab = study["tables"]["HoverChase-v0"]
    assert np.array(tab["paper"]["in_view_fraction"]).shape == (2, 2)
    nd = np.array(tab["naive"]["mean_norm_distance"])
    assert nd[1, 0] > nd[0, 0]  # a longer delay puts the naive chaser further behind
    md = robustness.to_markdown(study)
    assert "| paper | 0.5 |" in md
    paths = robustness.write_heatmaps(study, str(tmp_path))
    assert len(paths) == 4 and all(_png_ok(p) for p in paths)


@pytest.mark.parametrize("module", ["robustness", "reproduce_paper"])
@pytest.mark.parametrize("argv", [["--seed", "-1"], ["--episodes", "0"]])
def test_numeric_flags_are_checked_by_the_parser(tmp_path, capsys, module, argv):
    import importlib

    mod = importlib.import_module(f"baselines.{module}")
    with pytest.raises(SystemExit) as e:
        mod.main(["--out", str(tmp_path / "o"), *argv])
    err = capsys.readouterr().err.strip()
    assert e.value.code == 2 and err.startswith("error:") and argv[0] in err and "\n" not in err
    assert not (tmp_path / "o").exists()
