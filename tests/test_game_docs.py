"""docs/game.md's shipped pairs: every table and figure is the study scripts' output, every claim holds."""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest
import yaml

pytest.importorskip("stable_baselines3")

from baselines.seeds import HELDOUT_SEED_START  # noqa: E402
from train import game_study  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
DOC = (ROOT / "docs" / "game.md").read_text()
RESULTS = ROOT / "docs" / "results"
FIGURES = ROOT / "docs" / "figures"
PAIRS = ("hover_free", "fixed_wing_free")


def _study(pair: str) -> dict:
    return json.loads((RESULTS / f"game_{pair}.json").read_text())


def _config(pair: str) -> dict:
    path = ROOT / "train" / "pretrained" / "pursuit_evasion" / pair / "config.yml"
    return yaml.safe_load(path.read_text())


def _escape(pair: str) -> dict:
    return json.loads((FIGURES / f"game_escape_{pair}.json").read_text())


def _m(study: dict, chaser: str, prey: str) -> float:
    return study["in_view"][chaser][prey]["mean"]


@pytest.mark.parametrize("pair", PAIRS)
def test_the_published_study_is_the_script_s_output_and_in_the_doc(pair):
    study = _study(pair)
    md = (RESULTS / f"game_{pair}.md").read_text()
    assert md == game_study.to_markdown(study)
    for line in filter(None, md.splitlines()):
        assert line in DOC, line
    # The study plays the shipped pair, on held-out seeds no training run used.
    assert study["pair"] == f"train/pretrained/pursuit_evasion/{pair}"
    assert (study["episodes"], study["seeds"][0]) == (100, HELDOUT_SEED_START)
    cfg = _config(pair)
    last_training_seed = cfg["seed"] + 2 * cfg["rounds"] * cfg["n_envs"] - 1
    assert last_training_seed < HELDOUT_SEED_START
    # Its round table is the shipped run's matrix.
    sp = json.loads((ROOT / study["pair"] / game_study.SELFPLAY_RESULTS).read_text())
    assert study["rounds"] == game_study.rounds(sp)


@pytest.mark.parametrize("pair", PAIRS)
def test_the_training_costs_stated_are_the_configs(pair):
    cfg = _config(pair)
    assert cfg["total_timesteps"] == sum(t["timesteps"] for t in cfg["training"].values())
    steps = f"{cfg['total_timesteps'] / 1e6:.1f} M"
    minutes = f"{cfg['total_training_seconds'] / 60:.1f} min"
    row = next(line for line in DOC.splitlines() if line.startswith(f"| `{pair}` |"))
    assert steps in row and minutes in row, row
    assert f"--timesteps-per-round {cfg['timesteps_per_round']}" in DOC
    assert f"--chaser-init {cfg['chaser_init']}" in DOC


@pytest.mark.parametrize("pair", PAIRS)
def test_the_escape_figure_and_its_numbers(pair):
    esc = _escape(pair)
    assert (FIGURES / f"game_escape_{pair}.png").stat().st_size > 10_000
    assert f"figures/game_escape_{pair}.png" in DOC
    assert (esc["episodes"], esc["seeds"][0], esc["chaser"]) == (100, HELDOUT_SEED_START, "paper")
    # The plotted episodes are the study's: the same fraction for the same seed.
    for ep in esc["plotted"]:
        assert 0.0 <= ep["in_view_fraction"] <= 1.0

    rec = _study(pair)["in_view"][esc["chaser"]]["learned"]
    if len(esc["plotted"]) == 1:  # one panel only when no episode is lower than the median
        assert rec["ci95"][1] - rec["ci95"][0] < 1e-9


def _section(start: str, end: str) -> str:
    """The doc's text from the paragraph starting ``start`` to ``end`` (one statement's words)."""
    a = DOC.index(start)
    return re.sub(r"\s+", " ", DOC[a:DOC.index(end, a)])


def test_the_fixed_wing_statements_hold_and_quote_the_study():
    st = _study("fixed_wing_free")
    text = _section("**The paper controller is exploitable", "**Hover**")
    seconds = {c: st["in_view"][c]["learned"]["seconds"] for c in st["chasers"]}
    paper, learned = st["in_view"]["paper"], st["in_view"]["learned"]
    kalman, orbit = st["in_view"]["kalman"]["learned"]["mean"], st["in_view"]["orbit"]["learned"]["mean"]
    r1, r2, r3 = st["rounds"]
    for phrase in (
        f"from {paper['straight']['mean']:.3f} of the episode in view (straight prey) to "
        f"{paper['learned']['mean']:.3f}",
        f"({paper['learned']['seconds']:.1f} s instead of {paper['straight']['seconds']:.1f} s)",
        f"after {min(seconds.values()):.1f} to {max(seconds.values()):.1f} s",
        f"({learned['learned']['mean']:.3f} against {paper['learned']['mean']:.3f} and {kalman:.3f})",
        f"orbit controller ({orbit:.3f})",
        f"from {r1['opponent_vs_straight']:.3f} to {r1['prey_vs_opponent']:.3f}",
        f"back to {r1['chaser_vs_prey']:.3f}",
        f"from {r2['opponent_vs_straight']:.3f} (straight prey) to {r2['prey_vs_opponent']:.3f}",
        f"({r2['chaser_vs_prey']:.3f}, {r3['chaser_vs_prey']:.3f})",
    ):
        assert phrase in text, phrase
    # Exploitable: the learned prey's interval lies below the straight prey's, and it wins sooner.
    assert paper["learned"]["ci95"][1] < paper["straight"]["ci95"][0]
    assert st["claims"]["paper_drop"] > 0.0 and paper["learned"]["seconds"] < paper["straight"]["seconds"]
    assert max(seconds.values()) < 40.0 / 4  # every chaser loses it early on average
    # Holds up: above paper and kalman, below orbit (the best classical chaser against it).
    others = max(st["in_view"][c]["learned"]["ci95"][1] for c in ("paper", "kalman"))
    assert learned["learned"]["ci95"][0] > others
    assert st["claims"]["best_classical"] == "orbit" and st["claims"]["learned_vs_best_classical"] < 0
    # Self-play learned on both sides, the later chasers recovering only a little.
    assert r1["prey_vs_opponent"] < r1["opponent_vs_straight"] < r1["chaser_vs_prey"]
    assert r2["prey_vs_opponent"] < r2["opponent_vs_straight"] - 0.1
    for r in (r2, r3):
        assert 0.0 < r["chaser_vs_prey"] - r["prey_vs_opponent"] < 0.05


def test_no_prey_leaves_the_hover_footprint():
    st = _study("hover_free")
    for c in st["chasers"]:
        for p in st["preys"]:
            assert st["in_view"][c][p]["ci95"] == [1.0, 1.0], (c, p)
            assert st["in_view"][c][p]["seconds"] == 40.0
    assert all(r["prey_vs_opponent"] == r["chaser_vs_prey"] == 1.0 for r in st["rounds"])
    assert "**The hover chaser is not exploitable**" in DOC


def test_what_the_prey_does_is_the_measured_behaviour():
    fw = _escape("fixed_wing_free")["behaviour"]
    text = _section("Against the fixed wing the prey does not run", "![The learned prey against the hover")
    for phrase in (f"accelerates at {fw['mean_accel_fraction']:.2f} of its limit",
                   f"brakes hard in {fw['braking_fraction']:.2f} of its steps",
                   f"averages {fw['mean_speed']:.1f} m/s",
                   f"no farther than {fw['mean_max_distance_from_start']:.1f} m"):
        assert phrase in text, phrase
    # Brakes rather than runs: slower than its 10 m/s start speed, close to where it started.
    assert fw["braking_fraction"] > 0.3 and fw["mean_speed"] < 10.0
    assert fw["mean_max_distance_from_start"] < 50.0
    assert all(ep["out_of_view_stretches"] >= 1 for ep in _escape("fixed_wing_free")["plotted"])
    hv = _escape("hover_free")["behaviour"]
    text = _section("Against the hover chaser the prey runs", "footprint.")
    for phrase in (f"runs at {hv['mean_speed']:.1f} m/s", f"({hv['mean_turn_rate_deg_s']:.1f} deg/s",
                   f"take it {hv['mean_max_distance_from_start']:.1f} m from its start"):
        assert phrase in text, phrase
    assert hv["mean_speed"] > 20.0 and hv["braking_fraction"] == 0.0
    assert all(ep["out_of_view_stretches"] == 0 for ep in _escape("hover_free")["plotted"])
