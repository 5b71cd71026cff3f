"""Where the losses of track begin (baselines.losses)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from baselines.evaluate import evaluate_policies
from baselines.losses import main, onset, slow_starts, study, summarize_losses
from baselines.metrics import EpisodeData


def _episode(in_fov, speed, terminated=True, dt=0.5):
    in_fov = np.asarray(in_fov, dtype=bool)
    n = in_fov.size
    return EpisodeData(seed=0, in_fov=in_fov, norm_distance=np.ones(n), altitude=np.ones(n),
                       reward=np.zeros(n), terminated=terminated, dt=dt, prey_speed=np.asarray(speed, float))


def test_onset_is_the_first_step_of_the_last_spell_out_of_view():
    assert onset(_episode([1, 0, 1, 1, 0, 0, 0], np.ones(7))) == 4
    assert onset(_episode([0, 0, 0], np.ones(3))) == 0
    assert onset(_episode([1, 0, 0], np.ones(3), terminated=False)) is None  # not lost
    assert list(slow_starts(np.array([9, 5, 5, 9, 9, 5, 9]), 8.0)) == [1, 5]
    assert list(slow_starts(np.array([5, 9]), 8.0)) == [0]


def test_summary_counts_the_turns_before_the_loss_and_whether_it_began_at_one():
    # dt 0.5 s, window 1 s = 2 steps. Slow-downs begin at steps 2 and 8; the loss begins at 9.
    speed = [12, 12, 5, 5, 12, 12, 12, 12, 5, 5, 12, 12]
    lost = _episode([1] * 9 + [0] * 3, speed)
    early = _episode([1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0], speed)  # onset at 4, after the first slow-down
    kept = _episode([1] * 12, speed, terminated=False)
    s = summarize_losses([lost, early, kept], slow=8.0, window=1.0)
    assert s["episodes"] == 3 and s["loss_rate"] == pytest.approx(2 / 3, abs=1e-6)
    assert s["onset_time"] == pytest.approx((4.5 + 2.0) / 2)
    assert s["prey_speed_at_onset"] == pytest.approx((5 + 12) / 2)
    assert s["onset_at_slow"] == pytest.approx(1.0)  # step 9 at a slow-down; step 4 two steps after one
    assert s["slowdowns_before_onset"] == pytest.approx((1 + 0) / 2)  # step 2 < 9 - 2; 2 is not < 4 - 2
    none = summarize_losses([kept])
    assert none["loss_rate"] == 0.0 and none["onset_time"] is None
    with pytest.raises(ValueError, match="prey speed"):
        summarize_losses([EpisodeData(0, np.ones(2, bool), np.ones(2), np.ones(2), np.ones(2), True, 0.1)])


def test_valid_measurements_before_the_onset_against_the_share_overall():
    # dt 0.5 s, valid window 1 s = 2 steps; onset at step 4 of the lost episode.
    lost = _episode([1, 1, 1, 1, 0, 0], np.ones(6))
    lost.measurement_valid = np.array([1, 1, 0, 0, 1, 1], bool)  # the two steps before the onset dropped
    kept = _episode([1] * 6, np.ones(6), terminated=False)
    kept.measurement_valid = np.ones(6, bool)
    s = summarize_losses([lost, kept], valid_window=1.0)
    assert s["valid_before_onset"] == pytest.approx(0.0)
    assert s["valid_share"] == pytest.approx(10 / 12)
    s = summarize_losses([lost, kept], valid_window=2.0)  # steps 0-3: half valid
    assert s["valid_before_onset"] == pytest.approx(0.5)
    assert summarize_losses([kept])["valid_before_onset"] is None  # nothing lost
    assert summarize_losses([kept])["valid_share"] == pytest.approx(1.0)
    bare = _episode([1, 0, 0], np.ones(3))  # not recorded: no shares
    assert summarize_losses([bare])["valid_share"] is None
    assert summarize_losses([bare])["valid_before_onset"] is None


def test_study_runs_the_evaluation_episodes_and_agrees_with_their_loss_rate(tmp_path, capsys):
    kw = {"episode_seconds": 12.0, "lost_time": 1.0}
    res = study("FixedWingChase-v0", ["paper", "orbit"], 3, 1000, kw)
    ev = evaluate_policies("FixedWingChase-v0", ["paper", "orbit"], 3, 1000, kw, progress=False)
    for name in ("paper", "orbit"):
        assert res["policies"][name]["loss_rate"] == ev["policies"][name]["loss_rate"]
    assert res["seeds"] == [1000, 1001, 1002]
    out = tmp_path / "losses.json"
    assert main(["--env", "FixedWingChase-v0", "--policy", "paper", "--episodes", "2",
                 "--env-kwargs", "episode_seconds=12.0", "lost_time=1.0", "--json", str(out)]) == 0
    assert "| paper |" in capsys.readouterr().out
    assert json.loads(out.read_text())["policies"]["paper"]["episodes"] == 2


@pytest.mark.parametrize("argv, word", [
    (["--env", "Nope-v0", "--policy", "paper"], "Nope"),
    (["--env", "HoverChase-v0", "--policy", "nope"], "nope"),
    (["--env", "HoverChase-v0", "--policy", "paper", "--slow", "0"], "slow"),
])
def test_bad_input_exits_2_with_one_line(argv, word, capsys):
    try:
        code = main(argv)
    except SystemExit as e:  # argparse's own errors (through baselines.cli's one-line parser)
        code = e.code
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error:") and word in err[0]


def test_the_oracles_episodes_carry_what_the_summary_needs():
    from baselines.bounds import oracle_episodes

    kw = {"episode_seconds": 12.0, "lost_time": 1.0}
    eps, chosen, _, _ = oracle_episodes("FixedWingChase-v0", 2, 1000, kw, plan_seconds=4.0)
    assert len(eps) == len(chosen) == 2 and all(ep.prey_speed.shape == (ep.steps,) for ep in eps)
    assert all(ep.measurement_valid.shape == (ep.steps,) and ep.measurement_valid.dtype == bool for ep in eps)
    assert summarize_losses(eps)["episodes"] == 2


def test_the_published_fixed_wing_losses_match_their_json_and_the_claims():
    from pathlib import Path

    from baselines.losses import format_table

    root = Path(__file__).resolve().parents[1]
    res = json.loads((root / "docs/results/losses_FixedWingChase-v0.json").read_text())
    page = (root / "docs/results.md").read_text()
    for row in format_table(res).splitlines()[2:]:  # the table, exactly as the script prints it
        assert row in page
    p = res["policies"]
    assert res["episodes"] == 50 and res["seed"] == 1000
    for name in ("paper", "kalman"):  # lost at the first turn
        assert p[name]["slowdowns_before_onset"] == 0 and p[name]["onset_at_slow"] >= 0.9
    for name in ("orbit", "standoff"):  # through about one turn, lost at the next
        assert 1 <= p[name]["slowdowns_before_onset"] < 2 and p[name]["onset_at_slow"] == 1.0
    assert all(r["loss_rate"] == 1.0 for k, r in p.items() if k != "bound")
    assert p["bound"]["loss_rate"] == 0.82 and p["bound"]["slowdowns_before_onset"] > 2
    for name in ("FixedWingChase-v0-residual-orbit", "FixedWingChase-v0-residual-standoff-dagger"):
        # the imitation agents come through a little more than orbit, far less than the bound
        turns = p[f"learned:{name}"]["slowdowns_before_onset"]
        assert p["orbit"]["slowdowns_before_onset"] < turns < p["bound"]["slowdowns_before_onset"] - 0.5


def test_the_published_hover_dropout_losses_match_their_json_and_the_claims():
    from pathlib import Path

    from baselines.losses import format_table

    root = Path(__file__).resolve().parents[1]
    res = json.loads((root / "docs/results/losses_HoverChase-v0-dropout.json").read_text())
    page = (root / "docs/results.md").read_text()
    for row in format_table(res).splitlines()[2:]:
        assert row in page
    p = res["policies"]
    assert res["episodes"] == 200 and res["seed"] == 1050
    assert res["env_kwargs"] == {"dropout_prob": 0.1, "dropout_burst_mean": 0.5}
    # Kalman's losses follow bursts of dropouts at turns; climbing while blind loses fewer.
    k = p["kalman"]
    assert k["valid_before_onset"] < 0.5 * k["valid_share"] and k["onset_at_slow"] > 0.9
    assert p["kalman_climb"]["loss_rate"] < k["loss_rate"] / 2
    assert p["bound"]["loss_rate"] == 0.0
