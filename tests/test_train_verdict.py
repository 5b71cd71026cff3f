"""The agent-versus-best-classical verdict of a comparison JSON."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
import yaml

from train.verdict import main, verdict
from train.verdict import markdown as markdown_table


def _pol(fov, half=0.01, loss=1.0, nd=0.8):
    return {"in_view_fraction": fov, "in_view_ci95": [fov - half, fov + half], "loss_rate": loss,
            "mean_norm_distance": nd}


def _result(agent, **classical):
    pols = {"learned:a": agent, "learned:other": _pol(0.99), "bound": _pol(0.95), **classical}
    return {"agent": "runs/a", "settings": {"stop_and_go": {"policies": pols},
                                            "default": {"policies": dict(pols)}}}


@pytest.mark.parametrize("agent,word", [
    (_pol(0.80), "win"), (_pol(0.71), "ahead"), (_pol(0.70), "even"), (_pol(0.69), "behind"),
    (_pol(0.60), "loss"), (_pol(0.80, nd=0.9), "behind"), (_pol(0.80, loss=1.0), "win")])
def test_verdict_against_the_best_classical(agent, word):
    rows = verdict(_result(agent, orbit=_pol(0.70), paper=_pol(0.5)))
    assert [r["setting"] for r in rows] == ["default", "stop_and_go"]  # the table's order
    assert {r["best"] for r in rows} == {"orbit"}  # learned entries and the bound are not classical
    assert {r["verdict"] for r in rows} == {word}


def test_equal_in_view_picks_the_closer_controller_and_a_worse_loss_rate_is_behind():
    res = _result(_pol(1.0, 0.0, loss=0.2, nd=0.1), kalman=_pol(1.0, 0.0, loss=0.1, nd=0.2),
                  paper=_pol(1.0, 0.0, loss=0.0, nd=0.3))
    rows = verdict(res)
    assert rows[0]["best"] == "kalman" and rows[0]["verdict"] == "behind"


def test_cli_writes_markdown_and_refuses_bad_files(tmp_path, capsys):
    f = tmp_path / "c.json"
    f.write_text(json.dumps(_result(_pol(0.8), orbit=_pol(0.7))))
    assert main([str(f), "--markdown", str(tmp_path / "v.md")]) == 0
    assert "| default | 0.800" in (tmp_path / "v.md").read_text()
    capsys.readouterr()
    f.write_text(json.dumps({"agent": "runs/b", "settings": {"default": {"policies": {"orbit": _pol(0.7)}}}}))
    assert main([str(f)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and "learned:b" in err[0]


ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _published(stem: str) -> tuple[dict, list[dict]]:
    """A published comparison ``docs/results/<stem>.json`` and its verdict rows."""
    result = json.loads((DOCS / f"results/{stem}.json").read_text())
    return result, verdict(result)


def _assert_closer_than_kalman_at_its_altitude(result: dict, name: str) -> None:
    """In every setting of ``result`` agent ``name`` is closer than Kalman in d/r and in metres,
    not by flying higher, with a higher return under the env's default reward."""
    for where, setting in result["settings"].items():
        agent, kalman = setting["policies"][f"learned:{name}"], setting["policies"]["kalman"]
        assert agent["mean_norm_distance"] < kalman["mean_norm_distance"], where
        assert agent["mean_planar_distance"] < kalman["mean_planar_distance"], where  # closer in metres
        assert agent["mean_altitude"] <= kalman["mean_altitude"] + 0.1, where  # not by flying higher
        assert agent["mean_return"] > kalman["mean_return"], where  # under the env's default reward


def test_the_published_hover_residual_is_behind_kalman_nowhere():
    # The claims of docs/results.md and docs/training.md about the residual agent on Kalman,
    # checked against its comparison file.
    name = "HoverChase-v0-residual-kalman"
    result, rows = _published(f"learned_vs_classical_{name}")
    assert len(rows) == 8 and not [r for r in rows if r["verdict"] in ("behind", "loss")]
    _assert_closer_than_kalman_at_its_altitude(result, name)
    sg = result["settings"]["stop_and_go"]["policies"]
    readme = (ROOT / "README.md").read_text()
    ours, theirs = sg[f"learned:{name}"]["mean_norm_distance"], sg["kalman"]["mean_norm_distance"]
    assert f"{ours:.3f} against {theirs:.3f} with the stop-and-go prey" in readme.replace("\n", " ")


def test_paired_margin_from_the_per_episode_fractions():
    import numpy as np

    from baselines.metrics import Z95

    base = [0.6, 0.9, 0.7, 0.8, 0.5, 0.75]  # route-driven spread, shared by both policies
    ours = [b + d for b, d in zip(base, [0.02, 0.03, 0.01, 0.02, 0.03, 0.02], strict=True)]

    def pol(xs):
        return {**_pol(float(np.mean(xs)), half=0.1), "in_view_per_episode": xs}

    row = verdict(_result(pol(ours), orbit=pol(base)))[0]
    diffs = np.subtract(ours, base)
    assert row["paired"] and row["margin"] == pytest.approx(Z95 * diffs.std(ddof=1) / np.sqrt(6))
    # Unpaired, the same +0.022 is inside the hypot of the two 0.1 half-widths; paired it is a win.
    assert row["verdict"] == "win"
    assert row["difference_ci95"][0] > 0
    plain = _result(_pol(float(np.mean(ours)), half=0.1), orbit=_pol(float(np.mean(base)), half=0.1))
    unpaired = verdict(plain)[0]
    assert not unpaired["paired"] and unpaired["verdict"] == "ahead"
    assert "(unpaired)" in markdown_table([unpaired]) and "(unpaired)" not in markdown_table([row])
    with pytest.raises(ValueError, match="not the same seeds"):
        verdict(_result(pol(ours), orbit=pol(base[:5])))


def _horizon_pol(fov, horizon, times):
    """A policy entry with per-episode in-view horizon fractions and times to loss."""
    import numpy as np

    from baselines.metrics import mean_ci95

    def ci(xs):
        m, h = mean_ci95(np.asarray(xs, dtype=float))
        return [m - h, m + h]

    return {**_pol(fov), "in_view_horizon_fraction": float(np.mean(horizon)),
            "in_view_horizon_ci95": ci(horizon), "in_view_horizon_per_episode": horizon,
            "mean_time_to_loss": float(np.mean(times)), "time_to_loss_ci95": ci(times),
            "time_to_loss_per_episode": times}


def test_the_horizon_verdict_judges_the_horizon_fraction_and_pairs_the_time_to_loss():
    import numpy as np

    from baselines.metrics import Z95

    times = [8.0, 12.0, 10.0, 14.0, 9.0, 11.0]  # route-driven spread, shared
    base = _horizon_pol(0.75, [t / 40 * 0.75 for t in times], times)
    later = [t + d for t, d in zip(times, [1.0, 0.5, 1.5, 1.0, 0.5, 1.0], strict=True)]
    # The agent loses the prey later in every episode at the same in-view fraction while it sees it.
    ours = _horizon_pol(0.75, [t / 40 * 0.75 for t in later], later)
    other = _horizon_pol(0.80, [t / 40 * 0.5 for t in times], times)  # higher in-view, lower horizon
    res = _result(ours, orbit=base, standoff=other)
    in_view = verdict(res)[0]
    assert in_view["best"] == "standoff" and in_view["verdict"] == "loss" and in_view["metric"] == "in_view"
    row = verdict(res, "in_view_horizon")[0]
    assert row["metric"] == "in_view_horizon" and row["best"] == "orbit"  # the best by the judged metric
    assert row["verdict"] == "win" and row["paired"] and row["time_to_loss_paired"]
    d = np.subtract(later, times)
    assert row["time_to_loss_difference"] == pytest.approx(d.mean())
    half = Z95 * d.std(ddof=1) / np.sqrt(6)
    assert row["time_to_loss_ci95"] == pytest.approx([d.mean() - half, d.mean() + half])
    table = markdown_table([row])
    assert "in-view/horizon" in table and "time to loss, difference [s, 95 % CI]" in table
    assert f"+{d.mean():.1f} [+{d.mean() - half:.1f}, +{d.mean() + half:.1f}] |" in table
    assert "time to loss" not in markdown_table(verdict(res))  # the in-view table is as it was


def test_the_horizon_verdict_refuses_a_file_without_the_time_to_loss(tmp_path, capsys):
    f = tmp_path / "c.json"
    f.write_text(json.dumps(_result(_pol(0.8), orbit=_pol(0.7))))
    assert main([str(f), "--metric", "in_view_horizon"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "has no 'in_view_horizon_fraction'" in err
    with pytest.raises(ValueError, match="metric must be one of in_view, in_view_horizon"):
        verdict(_result(_pol(0.8), orbit=_pol(0.7)), "horizon")


def _fresh_seeds(name: str) -> tuple[dict, list[dict]]:
    """The comparison of agent ``name`` on the 200 fresh seeds 1050-1249 and its verdict rows,
    after checking that its published verdict file and docs/training.md show exactly them."""
    result, rows = _published(f"fresh_seeds_{name}")
    assert result["seed"] == 1050 and result["episodes"] == 200
    text = markdown_table(rows)
    assert (DOCS / f"results/verdict_fresh_seeds_{name}.md").read_text() == text
    assert text in (DOCS / "training.md").read_text()
    return result, rows


def _fresh_seed_rows(name: str) -> list[dict]:
    """The verdict rows of :func:`_fresh_seeds`."""
    return _fresh_seeds(name)[1]


def _assert_residual_on_the_default_reward(name: str, base: str) -> None:
    """The shipped agent ``name`` is a residual on ``base`` trained on the env's default reward:
    neither its env kwargs nor any entry of its mix set reward weights."""
    cfg = yaml.safe_load((ROOT / f"train/pretrained/{name}/config.yml").read_text())
    assert cfg["hyperparams"]["residual"]["base"] == base
    assert "reward_weights" not in cfg["env_kwargs"]
    assert not any("reward_weights" in entry for entry in cfg["hyperparams"]["env_mix"])


@pytest.mark.parametrize("name", ["HoverChase-v0", "FixedWingChase-v0", "HoverChase-v0-residual-kalman",
                                  "FixedWingChase-v0-residual-standoff", "FixedWingChase-v0-residual-orbit",
                                  "FixedWingChase-v0-residual-standoff-dagger",
                                  "HoverChase-v0-residual-kalman-fov-cost",
                                  "HoverChase-v0-residual-kalman-planar",
                                  "HoverChase-v0-residual-kalman-climb"])
def test_the_published_verdicts_are_those_of_their_comparison_files(name):
    _, rows = _published(f"learned_vs_classical_{name}")
    assert all(r["paired"] for r in rows)  # written with the per-episode fractions
    text = markdown_table(rows)
    assert (DOCS / f"results/verdict_{name}.md").read_text() == text
    assert text in (DOCS / "results.md").read_text() and text in (DOCS / "training.md").read_text()


def test_the_published_fixed_wing_residual_on_orbit():
    # The claims of docs/results.md and docs/training.md about the residual agent on orbit,
    # checked against its comparison file and its config.
    name = "FixedWingChase-v0-residual-orbit"
    words = {r["setting"]: r for r in _published(f"learned_vs_classical_{name}")[1]}
    assert words["stop_and_go"]["verdict"] == "win"
    assert sorted(k for k, r in words.items() if r["verdict"] == "ahead") == [
        "default", "fov_gated", "lost_time_inf", "noise"]
    behind = {k: r["difference"] for k, r in words.items() if r["verdict"] == "behind"}
    assert sorted(behind) == ["combined", "delay", "dropout"] and all(-0.008 < d < 0 for d in behind.values())
    for where, r in words.items():  # closer than the controller it is set against, everywhere
        assert r["agent_norm_distance"] < r["best_norm_distance"], where
    _assert_residual_on_the_default_reward(name, "orbit")


def test_the_fixed_wing_residual_on_orbit_on_fresh_seeds():
    # docs/training.md's test on seeds 1050-1249: five wins, ahead under the delay and in
    # combined, behind standoff only over the 40 s chase (inside the interval).
    rows = _fresh_seed_rows("FixedWingChase-v0-residual-orbit")
    words = {r["setting"]: r["verdict"] for r in rows}
    assert sorted(k for k, w in words.items() if w == "win") == [
        "default", "dropout", "fov_gated", "noise", "stop_and_go"]
    assert words["delay"] == words["combined"] == "ahead" and words["lost_time_inf"] == "behind"
    lost = next(r for r in rows if r["setting"] == "lost_time_inf")
    assert lost["best"] == "standoff" and lost["difference_ci95"][0] < 0 < lost["difference_ci95"][1]


def test_the_published_fixed_wing_residual_on_standoff_by_imitation():
    # The claims of docs/results.md and docs/training.md about the residual on standoff trained
    # by imitation, checked against its comparison files and its config: held out, a win over
    # the 40 s chase and with the stop-and-go prey, ahead in five, behind under the dropouts
    # inside the interval; on the 200 fresh seeds ahead or a win in every setting.
    name = "FixedWingChase-v0-residual-standoff-dagger"
    words = {r["setting"]: r for r in _published(f"learned_vs_classical_{name}")[1]}
    assert sorted(k for k, r in words.items() if r["verdict"] == "win") == ["lost_time_inf", "stop_and_go"]
    assert sorted(k for k, r in words.items() if r["verdict"] == "ahead") == [
        "combined", "default", "delay", "fov_gated", "noise"]
    dropout = words["dropout"]
    low, high = dropout["difference_ci95"]
    assert dropout["verdict"] == "behind" and low < 0 < high
    for where, r in words.items():  # closer than the controller it is set against, everywhere
        assert r["agent_norm_distance"] < r["best_norm_distance"], where
    rows = _fresh_seed_rows(name)
    seen = {r["setting"]: r["verdict"] for r in rows}
    assert sorted(k for k, w in seen.items() if w == "win") == ["default", "delay", "noise", "stop_and_go"]
    assert sorted(k for k, w in seen.items() if w == "ahead") == ["combined", "dropout", "fov_gated",
                                                                  "lost_time_inf"]
    assert all(r["agent_norm_distance"] < r["best_norm_distance"] for r in rows)
    _assert_residual_on_the_default_reward(name, "standoff")


def test_the_hover_agents_on_fresh_seeds():
    # docs/training.md's test of both hover agents on seeds 1050-1249: the PPO agent wins where
    # Kalman loses the prey (dropouts, combined) with fewer losses, is even where both keep it
    # throughout and behind only with the stop-and-go prey, on d/r; the residual on Kalman is
    # behind nowhere and closer everywhere, ahead (not a win) in those two settings.
    ppo = {r["setting"]: r for r in _fresh_seed_rows("HoverChase-v0")}
    for where in ("dropout", "combined"):
        r = ppo[where]
        assert r["verdict"] == "win" and r["difference_ci95"][0] > 0, where
        assert r["agent_loss"] < r["best_loss"], where
    assert sorted(k for k, r in ppo.items() if r["verdict"] == "even") == [
        "default", "delay", "fov_gated", "lost_time_inf", "noise"]
    sg = ppo["stop_and_go"]
    assert sg["verdict"] == "behind" and sg["agent_norm_distance"] > sg["best_norm_distance"]
    residual = _fresh_seed_rows("HoverChase-v0-residual-kalman")
    assert {r["setting"]: r["verdict"] for r in residual if r["verdict"] != "even"} == {
        "dropout": "ahead", "combined": "ahead"}
    assert all(r["best"] == "kalman" and r["agent_norm_distance"] < r["best_norm_distance"] for r in residual)


def test_the_hover_residual_with_the_fov_cost_beats_kalman_wherever_kalman_loses_the_prey():
    # docs/training.md's and docs/results.md's claims about the residual on Kalman trained with
    # the fov_cost weight at 1.0: behind Kalman in no setting held out; on the 200 fresh seeds
    # a win under the dropouts and in combined (fewer losses), even in the other six; closer
    # in d/r and in metres everywhere, not by flying higher, and a higher return under the
    # env's default reward than Kalman's.
    name = "HoverChase-v0-residual-kalman-fov-cost"
    held, held_rows = _published(f"learned_vs_classical_{name}")
    assert not [r for r in held_rows if r["verdict"] in ("behind", "loss")]
    fresh, fresh_rows = _fresh_seeds(name)
    words = {r["setting"]: r["verdict"] for r in fresh_rows}
    assert {k: w for k, w in words.items() if w != "even"} == {"dropout": "win", "combined": "win"}
    assert all(r["agent_loss"] < r["best_loss"] for r in fresh_rows if r["verdict"] == "win")
    for result in (held, fresh):
        _assert_closer_than_kalman_at_its_altitude(result, name)
    cfg = yaml.safe_load((ROOT / f"train/pretrained/{name}/config.yml").read_text())
    assert cfg["hyperparams"]["residual"] == {"base": "kalman", "scale": 0.4}
    assert cfg["env_kwargs"]["reward_weights"] == {"fov_cost": 1.0}  # the deviation the docs state


def test_the_planar_hover_residual_on_the_default_reward_is_behind_kalman_nowhere():
    # docs/training.md's and docs/results.md's claims about the residual on Kalman that may move
    # the planar waypoint only, trained on the env's default reward: behind Kalman in no
    # setting, held out and on the 200 fresh seeds, with fewer losses under the dropouts and in
    # combined on the fresh seeds; closer in d/r and in metres everywhere at Kalman's own
    # altitude (the residual never moves the altitude set point), with a higher return.
    name = "HoverChase-v0-residual-kalman-planar"
    held, held_rows = _published(f"learned_vs_classical_{name}")
    fresh, fresh_rows = _fresh_seeds(name)
    for rows in (held_rows, fresh_rows):
        assert not [r for r in rows if r["verdict"] in ("behind", "loss")]
        assert {r["setting"] for r in rows if r["verdict"] != "even"} == {"dropout", "combined"}
    assert all(r["agent_loss"] < r["best_loss"] for r in fresh_rows if r["verdict"] != "even")
    for result in (held, fresh):
        _assert_closer_than_kalman_at_its_altitude(result, name)
        for where, setting in result["settings"].items():  # Kalman's altitude, to 0.1 m
            agent, kalman = setting["policies"][f"learned:{name}"], setting["policies"]["kalman"]
            assert abs(agent["mean_altitude"] - kalman["mean_altitude"]) < 0.1, where
    cfg = yaml.safe_load((ROOT / f"train/pretrained/{name}/config.yml").read_text())
    assert cfg["hyperparams"]["residual"] == {"base": "kalman", "scale": [0.4, 0.4, 0.0]}
    _assert_residual_on_the_default_reward(name, "kalman")


def _doctored(tmp_path, edit) -> Path:
    """A copy of a published comparison with ``edit(result)`` applied."""
    result = json.loads((DOCS / "results" / "learned_vs_classical_HoverChase-v0.json").read_text())
    result = edit(result)
    f = tmp_path / "doctored.json"
    f.write_text(json.dumps(result))  # json writes NaN as NaN, which json.load reads back
    return f


def _set(path, value):
    def edit(result):
        node = result
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value
        return result
    return edit


PAPER = ("settings", "default", "policies", "paper")


@pytest.mark.parametrize("edit,words", [
    (_set(("settings",), [1]), "'settings' must be a non-empty mapping"),
    (_set(("settings",), {}), "got an empty one"),
    (_set((*PAPER, "in_view_ci95"), [0.1]), "setting 'default', policy 'paper': in_view_ci95 must be"),
    (_set((*PAPER, "in_view_ci95"), None), "policy 'paper' has no in_view_ci95"),
    (_set(("settings", "delay", "policies", "learned:HoverChase-v0", "in_view_fraction"), float("nan")),
     "setting 'delay', policy 'learned:HoverChase-v0': in_view_fraction must be a finite number"),
    (_set((*PAPER, "mean_norm_distance"), "far"), "mean_norm_distance must be a finite number"),
    (_set(("settings", "default"), {"policies": [1]}), "setting 'default' must be a mapping with 'policies'"),
    (lambda r: [r], "expected a train.compare result"),
])
def test_a_malformed_comparison_is_one_line_naming_the_setting_and_key(tmp_path, capsys, edit, words):
    f = _doctored(tmp_path, edit)
    assert main([str(f), "--markdown", str(tmp_path / "v.md")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"error: {f}: ") and "\n" not in err and words in err, err
    assert not (tmp_path / "v.md").exists()


def test_an_unwritable_markdown_is_refused_before_reading(tmp_path, capsys):
    assert main([str(tmp_path / "missing.json"), "--markdown", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"error: --markdown {tmp_path}: is a folder, expected a file name"


@pytest.mark.parametrize("name", ["HoverChase-v0", "HoverChase-v0-residual-kalman",
                                  "HoverChase-v0-residual-kalman-fov-cost",
                                  "HoverChase-v0-residual-kalman-planar"])
def test_the_verdicts_against_kalman_climb_are_those_of_their_comparison_files(name):
    """docs/results.md, "Where the hover loses the prey under the dropouts": on the 200 fresh
    seeds, the controller that climbs while blind is the best classical one under the dropouts
    and in combined; the shipped PPO agent (which flies higher) beats it there, the residuals on
    Kalman (which do not climb) lose to it."""
    result, rows = _published(f"kalman_climb_{name}")
    assert result["seed"] == 1050 and result["episodes"] == 200
    assert (DOCS / f"results/verdict_kalman_climb_{name}.md").read_text() == markdown_table(rows)
    by = {r["setting"]: r for r in rows}
    for setting in ("dropout", "combined"):
        assert by[setting]["best"] == "kalman_climb"
        assert by[setting]["verdict"] == ("win" if name == "HoverChase-v0" else "loss")
    assert all(r["best"] != "kalman_climb" for s, r in by.items() if s not in ("dropout", "combined"))


def test_the_planar_residual_on_kalman_climb_is_behind_no_classical_controller_on_the_fresh_seeds():
    # docs/results.md's and docs/training.md's claims about HoverChase-v0-residual-kalman-climb:
    # against paper, Kalman, kalman_climb and naive, on the 200 fresh seeds behind nowhere and a
    # win in combined; held out ahead in combined and behind only under the dropouts, by less
    # than 0.001 with the same loss rate; closer than Kalman everywhere at its altitude, with a
    # higher return; trained on the default reward.
    name = "HoverChase-v0-residual-kalman-climb"
    held, held_rows = _published(f"learned_vs_classical_{name}")
    fresh, fresh_rows = _fresh_seeds(name)
    assert all(set(s["policies"]) == {f"learned:{name}", "paper", "kalman", "kalman_climb", "naive"}
               for r in (held, fresh) for s in r["settings"].values())
    by = {r["setting"]: r for r in fresh_rows}
    assert not [r for r in fresh_rows if r["verdict"] in ("behind", "loss")]
    assert by["combined"]["verdict"] == "win" and by["dropout"]["verdict"] == "ahead"
    assert all(by[s]["best"] == "kalman_climb" and by[s]["agent_loss"] < by[s]["best_loss"]
               for s in ("dropout", "combined"))
    held_by = {r["setting"]: r for r in held_rows}
    assert [r["setting"] for r in held_rows if r["verdict"] in ("behind", "loss")] == ["dropout"]
    assert held_by["dropout"]["difference"] > -0.001
    assert held_by["dropout"]["agent_loss"] == held_by["dropout"]["best_loss"]
    assert held_by["combined"]["verdict"] == "ahead"
    for result in (held, fresh):
        for where, setting in result["settings"].items():
            agent, climb = setting["policies"][f"learned:{name}"], setting["policies"]["kalman_climb"]
            kalman = setting["policies"]["kalman"]
            assert agent["mean_planar_distance"] < min(climb["mean_planar_distance"],
                                                       kalman["mean_planar_distance"]), where
            assert abs(agent["mean_altitude"] - climb["mean_altitude"]) < 0.5, where
            assert agent["mean_return"] > max(climb["mean_return"], kalman["mean_return"]), where
    cfg = yaml.safe_load((ROOT / f"train/pretrained/{name}/config.yml").read_text())
    assert cfg["hyperparams"]["residual"] == {"base": "kalman_climb", "scale": [0.4, 0.4, 0.0]}
    _assert_residual_on_the_default_reward(name, "kalman_climb")


def _horizon_rows(stem: str, name: str) -> dict[str, dict]:
    """The horizon verdict rows of comparison ``stem``, by setting, after checking that the
    published table ``verdict_horizon_<name>.md`` and docs/training.md show exactly them."""
    result = json.loads((DOCS / f"results/{stem}.json").read_text())
    rows = verdict(result, "in_view_horizon")
    text = markdown_table(rows)
    assert (DOCS / f"results/verdict_horizon_{name}.md").read_text() == text
    assert text in (DOCS / "training.md").read_text()
    return {r["setting"]: r for r in rows}


def test_the_published_horizon_verdicts():
    # docs/training.md, "Judged over the whole horizon".
    fw = "FixedWingChase-v0-residual-standoff-dagger"
    fresh = _horizon_rows(f"fresh_seeds_{fw}", f"fresh_seeds_{fw}")
    wins = {s for s, r in fresh.items() if r["verdict"] == "win"}
    assert wins == {"default", "delay", "noise", "fov_gated", "stop_and_go"}
    assert {r["verdict"] for s, r in fresh.items() if s not in wins} == {"ahead"}
    lost = [r["time_to_loss_difference"] for r in fresh.values() if r["agent_loss"] > 0]
    assert len(lost) == 7 and 0.35 < min(lost) and max(lost) < 1.55  # later, by 0.4-1.5 s
    readme = " ".join((ROOT / "README.md").read_text().split())
    assert "loses the prey 0.4-1.5 s later than orbit and, over the whole 40 s horizon, wins five" in readme
    held = _horizon_rows(f"learned_vs_classical_{fw}", fw)
    assert sorted(s for s, r in held.items() if r["verdict"] in ("behind", "loss")) == ["delay", "dropout"]
    assert all(r["verdict"] == "behind" for s, r in held.items() if s in ("delay", "dropout"))
    orbit = "FixedWingChase-v0-residual-orbit"
    o_fresh = _horizon_rows(f"fresh_seeds_{orbit}", f"fresh_seeds_{orbit}")
    assert {s for s, r in o_fresh.items() if r["verdict"] == "win"} == {
        "default", "noise", "dropout", "fov_gated", "stop_and_go"}
    assert sorted(s for s, r in o_fresh.items() if r["verdict"] == "behind") == ["delay", "lost_time_inf"]
    assert _horizon_rows(f"learned_vs_classical_{orbit}", orbit)["delay"]["verdict"] == "loss"
    hover = "HoverChase-v0-residual-kalman-climb"
    h_fresh = _horizon_rows(f"fresh_seeds_{hover}", f"fresh_seeds_{hover}")
    assert {s for s, r in h_fresh.items() if r["verdict"] == "ahead"} == {"dropout", "combined"}
    assert {r["verdict"] for s, r in h_fresh.items() if s not in ("dropout", "combined")} == {"even"}
    h_held = _horizon_rows(f"learned_vs_classical_{hover}", hover)
    assert [s for s, r in h_held.items() if r["verdict"] in ("behind", "loss")] == ["dropout"]
    dropout = h_held["dropout"]
    assert dropout["difference"] > -0.001 and dropout["agent_loss"] == dropout["best_loss"]
