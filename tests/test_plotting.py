"""Plots: each function writes a real PNG (non-empty, not one colour); bad input is rejected."""

import json
import math

import numpy as np
import pytest

from uav_chase_env import ChaseConfig, plotting

matplotlib = pytest.importorskip("matplotlib")


def _pixels(path):
    from matplotlib.image import imread

    img = imread(path)
    assert img.ndim == 3 and img.shape[0] > 50 and img.shape[1] > 50
    return img


def _is_real_png(path):
    with open(path, "rb") as fh:
        assert fh.read(8) == b"\x89PNG\r\n\x1a\n"
    img = _pixels(path)
    return img.reshape(-1, img.shape[-1]).std(axis=0).max() > 0.01


def _chase(k=301, dt=0.1):
    t = np.arange(k) * dt
    prey = np.stack([10.0 * t, 50.0 + 5.0 * np.sin(0.3 * t)], 1)
    chaser = np.stack([prey[:, 0] - 2.0, prey[:, 1] + 1.0, 30.0 + 0.02 * t], 1)
    return prey, chaser


def test_plot_chase_writes_png_with_and_without_roads(tmp_path):
    prey, chaser = _chase()
    a = plotting.plot_chase(prey, chaser, 0.1, tmp_path / "plain.png", title="t")
    b = plotting.plot_chase(prey, chaser, 0.1, tmp_path / "sub" / "roads.png",
                            road=ChaseConfig().scenario_options)
    assert a == str(tmp_path / "plain.png")
    assert _is_real_png(a) and _is_real_png(b)
    assert not np.array_equal(_pixels(a), _pixels(b))  # the streets are drawn


def test_plot_chase_rejects_bad_input(tmp_path):
    prey, chaser = _chase()
    with pytest.raises(ValueError, match="same length"):
        plotting.plot_chase(prey, chaser[:-1], 0.1, tmp_path / "x.png")
    with pytest.raises(ValueError, match="prey_xy"):
        plotting.plot_chase(prey[:, :1], chaser, 0.1, tmp_path / "x.png")
    bad = prey.copy()
    bad[3, 0] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        plotting.plot_chase(bad, chaser, 0.1, tmp_path / "x.png")
    with pytest.raises(ValueError, match="dt"):
        plotting.plot_chase(prey, chaser, 0.0, tmp_path / "x.png")
    with pytest.raises(ValueError, match="road"):
        plotting.plot_chase(prey, chaser, 0.1, tmp_path / "x.png", road={"block": 50.0})


def test_plot_altitude_writes_png_and_band_changes_it(tmp_path):
    t = np.arange(401) * 0.1
    z = 30.0 + 0.7 * (1 - np.exp(-t / 10.0))
    a = plotting.plot_altitude(t, z, tmp_path / "a.png", title="hover")
    b = plotting.plot_altitude(t, z, tmp_path / "b.png", paper_band=(30.0, 30.7))
    assert _is_real_png(a) and _is_real_png(b)
    assert not np.array_equal(_pixels(a), _pixels(b))
    with pytest.raises(ValueError, match="paper_band"):
        plotting.plot_altitude(t, z, tmp_path / "c.png", paper_band=(31.0, 30.0))
    with pytest.raises(ValueError, match="same length"):
        plotting.plot_altitude(t, z[:-1], tmp_path / "c.png")


def test_plot_heatmap_writes_png_and_handles_nan(tmp_path):
    v = np.array([[0.9, 0.8, np.nan], [0.5, 0.3, 0.1]])
    p = plotting.plot_heatmap(v, ["a", "b"], [0, 5, 20], tmp_path / "h.png", title="t", cbar_label="x",
                              fmt=".1%")
    assert _is_real_png(p)
    const = plotting.plot_heatmap(np.ones((2, 2)), ["a", "b"], ["c", "d"], tmp_path / "k.png")
    assert _is_real_png(const)  # a constant grid still renders (degenerate colour range)
    with pytest.raises(ValueError, match="labels"):
        plotting.plot_heatmap(v, ["a"], [0, 5, 20], tmp_path / "x.png")
    with pytest.raises(ValueError, match="2-D"):
        plotting.plot_heatmap(np.ones(3), ["a"], ["b"], tmp_path / "x.png")
    with pytest.raises(ValueError, match="fmt"):
        plotting.plot_heatmap(v, ["a", "b"], [0, 5, 20], tmp_path / "x.png", fmt="q!")


def _run(tmp_path, reference=None, name="reference.json"):
    run = tmp_path / "run"
    run.mkdir(exist_ok=True)
    rng = np.random.default_rng(0)
    steps = np.arange(1, 9) * 5000
    results = rng.normal(np.linspace(50.0, 300.0, 8)[:, None], 15.0, (8, 5))
    np.savez(run / "evaluations.npz", timesteps=steps, results=results, ep_lengths=np.full((8, 5), 400))
    if reference is not None:
        (run / name).write_text(json.dumps(reference))
    return run


def test_plot_training_curves_with_and_without_reference(tmp_path):
    run = _run(tmp_path)
    a = plotting.plot_training_curves(run, tmp_path / "a.png")
    assert _is_real_png(a)
    assert plotting.read_reference(run) is None
    (run / "eval.json").write_text(json.dumps({"paper_mean_return": 280.0, "other": [1, 2]}))
    assert plotting.read_reference(run) == 280.0
    b = plotting.plot_training_curves(run, tmp_path / "b.png")
    assert not np.array_equal(_pixels(a), _pixels(b))  # the reference line is drawn
    (run / "reference.json").write_text(json.dumps({"paper_mean_return": 123.5}))
    assert plotting.read_reference(run) == 123.5  # reference.json wins over eval.json


def test_plot_training_curves_errors(tmp_path):
    with pytest.raises(ValueError, match="evaluations.npz"):
        plotting.plot_training_curves(tmp_path, tmp_path / "x.png")
    run = _run(tmp_path, reference={"unrelated": 1})
    assert plotting.read_reference(run) is None  # no key: no line, no error
    (run / "reference.json").write_text("{not json")
    with pytest.raises(ValueError, match="JSON"):
        plotting.plot_training_curves(run, tmp_path / "x.png")
    (run / "reference.json").write_text(json.dumps({"paper_mean_return": "high"}))
    with pytest.raises(ValueError, match="finite number"):
        plotting.read_reference(run)
    np.savez(run / "evaluations.npz", timesteps=np.arange(3), results=np.ones((2, 4)))
    with pytest.raises(ValueError, match="n_evals"):
        plotting.load_evaluations(run)
    np.savez(run / "evaluations.npz", steps=np.arange(3))
    with pytest.raises(ValueError, match="timesteps"):
        plotting.load_evaluations(run)
    # A file cut short, and one that is not an .npz at all: the file is named either way.
    good = (run / "evaluations.npz").read_bytes()
    (run / "evaluations.npz").write_bytes(good[: len(good) // 2])
    with pytest.raises(ValueError, match="evaluations.npz.*not a readable"):
        plotting.load_evaluations(run)
    (run / "evaluations.npz").write_bytes(b"not an archive at all")
    with pytest.raises(ValueError, match="evaluations.npz.*not a readable"):
        plotting.load_evaluations(run)


def test_marker_times_past_the_end_are_skipped(tmp_path):
    prey, chaser = _chase(k=51)  # 5 s: only the 1, 2, 3 s markers exist
    p = plotting.plot_chase(prey, chaser, 0.1, tmp_path / "short.png", marker_times=(1, 2, 3, 7, 14, math.pi))
    assert _is_real_png(p)
    assert _is_real_png(plotting.plot_chase(prey, chaser, 0.1, tmp_path / "none.png", marker_times=()))
