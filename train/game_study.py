"""The exploitability study of a shipped pursuit-evasion pair.

Usage::

    python -m train.game_study --pair train/pretrained/pursuit_evasion/hover_free
        [--episodes 100] [--out docs/results] [--backend auto|numpy|numba]

Every chaser (the classical ones of ``train.selfplay``: paper, kalman, orbit for the fixed
wing; and the pair's learned ``chaser``) plays every prey (the scripted ones: straight, and for
``"free"`` dynamics evasive and flee; and the pair's learned ``prey``) on the same ``--episodes``
held-out seeds (``baselines.seeds.HELDOUT_SEED_START`` on, disjoint from the training seeds),
in the game the pair was trained in (its ``config.yml``). Each entry is the in-view fraction
of ``uav_chase_env.games.evaluate.in_view_fractions`` (selfplay's score: over the steps the
episode lasted) with its 95 % interval (``baselines.metrics.ci95_interval``), and the episode
length [s] (an episode ends early when the chaser loses the prey). Writes
``game_<airframe>_<prey_dynamics>.json`` and ``.md`` into ``--out``.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from baselines.cli import ArgumentParser, check_output_dir, one_line_errors, positive_int
from baselines.metrics import ci95_interval
from baselines.seeds import HELDOUT_SEED_START
from train.selfplay import PAIR_FILES, FrozenModel, _policy, classical_chasers, scripted_preys

#: The name of the pair's own models in the matrix.
LEARNED = "learned"
#: The run's round-by-round matrix, shipped with the pair (``train.selfplay.export_pair``).
SELFPLAY_RESULTS = "selfplay_results.json"


def load_config(pair: Path) -> dict[str, Any]:
    """The pair's ``config.yml``, after checking the folder holds a complete pair.

    Raises:
        ValueError: a missing file or a config without ``airframe`` / ``prey_dynamics``.
    """
    missing = [f for f in (*PAIR_FILES, "config.yml", SELFPLAY_RESULTS) if not (pair / f).is_file()]
    if missing:
        raise ValueError(f"invalid --pair {pair}: missing {', '.join(missing)}")
    cfg = yaml.safe_load((pair / "config.yml").read_text())
    if not isinstance(cfg, dict) or not {"airframe", "prey_dynamics"} <= set(cfg):
        raise ValueError(f"invalid --pair {pair}: config.yml names no airframe and prey_dynamics")
    return cfg


def game_kwargs(cfg: dict[str, Any], backend: str | None = None) -> dict[str, Any]:
    """The game arguments of a pair's config (``pursuit_evasion_v0.parallel_env`` / ``batch``)."""
    kw = {"airframe": cfg["airframe"], "prey_dynamics": cfg["prey_dynamics"], **(cfg.get("env_kwargs") or {})}
    if backend is not None:
        kw["backend"] = backend
    return kw


def pair_policy(pair: Path, side: str) -> FrozenModel:
    """The pair's learned ``side`` (``"chaser"`` or ``"prey"``) as a game policy."""
    return FrozenModel(pair / f"{side}.zip", pair / f"{side}_vecnormalize.pkl")


def policy(name: str, pair: Path, side: str, chase_cfg) -> Any:
    """A matrix entry's policy: :data:`LEARNED` (the pair's) or a classical / scripted name."""
    return pair_policy(pair, side) if name == LEARNED else _policy(name, None, chase_cfg)


def run_study(pair: Path, episodes: int, backend: str | None = None) -> dict[str, Any]:
    """The in-view matrix of ``pair`` (see the module) as a JSON-ready dict."""
    from uav_chase_env.games import pursuit_evasion_v0 as pe
    from uav_chase_env.games.evaluate import in_view_fractions

    cfg = load_config(pair)
    airframe, dyn = cfg["airframe"], cfg["prey_dynamics"]
    chasers = classical_chasers(airframe) + [LEARNED]
    preys = scripted_preys(dyn) + [LEARNED]
    seeds = [HELDOUT_SEED_START + j for j in range(episodes)]
    batch = pe.batch(len(seeds), **game_kwargs(cfg, backend))
    matrix: dict[str, dict[str, Any]] = {}
    for c in chasers:
        for p in preys:
            chaser, prey = policy(c, pair, "chaser", batch.cfg), policy(p, pair, "prey", batch.cfg)
            steps = np.zeros(len(seeds))

            def count(b, live, steps=steps):  # each game's first episode's length
                steps[live] += 1

            fr = in_view_fractions(batch, [chaser], prey, seeds, count)
            mean, ci = ci95_interval(fr, 0.0, 1.0)
            secs, secs_ci = ci95_interval(steps * batch.cfg.dt, 0.0)
            matrix.setdefault(c, {})[p] = {"mean": mean, "ci95": ci, "seconds": secs, "seconds_ci95": secs_ci}
    return {"pair": pair.as_posix(), "airframe": airframe, "prey_dynamics": dyn, "episodes": episodes,
            "seeds": [seeds[0], seeds[-1]], "chasers": chasers, "preys": preys, "in_view": matrix,
            "claims": claims(matrix), "rounds": rounds(json.loads((pair / SELFPLAY_RESULTS).read_text()))}


def rounds(selfplay: dict[str, Any]) -> list[dict[str, Any]]:
    """Per self-play round, from the run's matrix (``train.selfplay``, its held-out seeds): the
    in-view fraction of the round's prey against the chaser it was trained against, against the
    paper controller, and against the round's chaser (trained against it)."""
    m = selfplay["in_view"]
    rows = []
    for r in range(1, int(selfplay["rounds"]) + 1):
        opp, prey = ("paper" if r == 1 else f"chaser_r{r - 1}"), f"prey_r{r}"
        rows.append({"round": r, "opponent": opp, "opponent_vs_straight": m[opp]["straight"],
                     "prey_vs_opponent": m[opp][prey], "prey_vs_paper": m["paper"][prey],
                     "chaser_vs_prey": m[f"chaser_r{r}"][prey]})
    return rows


def claims(matrix: dict[str, dict[str, Any]]) -> dict[str, float]:
    """The figures the study's statements rest on.

    ``paper_drop``: how far the learned prey drives the paper controller's in-view fraction
    below the straight-driving prey's (the exploitability); ``learned_gain``: how much more of
    the learned prey the learned chaser keeps in view than the paper controller does;
    ``best_classical``: the classical chaser keeping the learned prey in view longest, and
    ``learned_vs_best_classical`` the learned chaser's margin over it against that prey.
    """
    paper, learned = matrix["paper"], matrix[LEARNED]
    classical = [c for c in matrix if c != LEARNED]
    best = max(classical, key=lambda c: matrix[c][LEARNED]["mean"])  # first of equals: paper
    return {"paper_drop": paper["straight"]["mean"] - paper[LEARNED]["mean"],
            "learned_gain": learned[LEARNED]["mean"] - paper[LEARNED]["mean"],
            "best_classical": best,
            "learned_vs_best_classical": learned[LEARNED]["mean"] - matrix[best][LEARNED]["mean"]}


def _cell(entry: dict[str, Any], key: str = "mean", fmt: str = ".3f") -> str:
    ci = entry["ci95" if key == "mean" else f"{key}_ci95"]
    return f"{entry[key]:{fmt}}" + ("" if ci is None else f" [{ci[0]:{fmt}}, {ci[1]:{fmt}}]")


def _matrix(study: dict[str, Any], key: str, fmt: str) -> list[str]:
    """The chaser x prey table of ``key`` (``mean``: in view, ``seconds``: episode length)."""
    preys, m = study["preys"], study["in_view"]
    lines = ["| chaser \\ prey | " + " | ".join(f"{p} prey" if p == LEARNED else p for p in preys) + " |",
             "|---|" + "---|" * len(preys)]
    for ch in study["chasers"]:
        name = f"{ch} chaser" if ch == LEARNED else ch
        lines.append(f"| {name} | " + " | ".join(_cell(m[ch][p], key, fmt) for p in preys) + " |")
    return lines


def to_markdown(study: dict[str, Any]) -> str:
    """The matrix (rows: chasers, columns: preys; mean [95 % interval]), the episode lengths,
    the self-play rounds and the statements."""
    m, c = study["in_view"], study["claims"]
    lines = [f"In-view fraction, {study['airframe']} chaser, {study['prey_dynamics']} prey, "
             f"{study['episodes']} held-out episodes (seeds {study['seeds'][0]}..{study['seeds'][1]}) "
             "per entry, mean [95 % interval]:", "", *_matrix(study, "mean", ".3f")]
    lines += ["", "Episode length [s], mean [95 % interval] (an episode ends at the horizon, or when no "
              "chaser has seen the prey for `lost_time`: the prey's win):", "",
              *_matrix(study, "seconds", ".1f")]
    lines += ["", "Self-play rounds (in-view fraction on the run's held-out seeds; round r's prey was "
              "trained against the opponent, round r's chaser against that prey):", "",
              "| round | opponent | opponent vs straight | opponent vs prey | paper vs prey | "
              "round's chaser vs prey |", "|---|---|---|---|---|---|"]
    for row in study["rounds"]:
        cells = [f"{row[k]:.3f}" for k in ("opponent_vs_straight", "prey_vs_opponent", "prey_vs_paper",
                                            "chaser_vs_prey")]
        lines.append(f"| {row['round']} | {row['opponent']} | " + " | ".join(cells) + " |")
    lines += ["", f"The learned prey drives the paper controller's in-view fraction from "
              f"{m['paper']['straight']['mean']:.3f} (straight prey) to {m['paper'][LEARNED]['mean']:.3f} "
              f"(a drop of {c['paper_drop']:.3f}). Against the learned prey the learned chaser keeps "
              f"{m[LEARNED][LEARNED]['mean']:.3f} in view, {c['learned_gain']:+.3f} relative to the paper "
              f"controller and {c['learned_vs_best_classical']:+.3f} relative to the best classical chaser "
              f"against it ({c['best_classical']}, {m[c['best_classical']][LEARNED]['mean']:.3f})."]
    return "\n".join(lines) + "\n"


def write(study: dict[str, Any], out: Path) -> tuple[Path, Path]:
    """Write the study's ``.json`` and ``.md`` into ``out``; returns both paths."""
    out.mkdir(parents=True, exist_ok=True)
    stem = out / f"game_{study['airframe']}_{study['prey_dynamics']}"
    js, md = stem.with_suffix(".json"), stem.with_suffix(".md")
    js.write_text(json.dumps(study, indent=2) + "\n")
    md.write_text(to_markdown(study))
    return js, md


def build_parser() -> ArgumentParser:
    p = ArgumentParser(prog="python -m train.game_study", description=__doc__.split("\n\n")[0])
    p.add_argument("--pair", required=True, help="a shipped pair folder (chaser.zip, prey.zip, config.yml)")
    p.add_argument("--episodes", type=positive_int, default=100, help="held-out episodes per entry")
    p.add_argument("--out", default="docs/results", help="folder for the .json and .md (docs/results)")
    p.add_argument("--backend", choices=("auto", "numpy", "numba"), default=None,
                   help="the game's backend (default: the pair's config, else auto)")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)

    def body() -> int:
        out = Path(args.out)
        check_output_dir(out, "--out")  # before the study, not after it
        study = run_study(Path(args.pair), args.episodes, args.backend)
        for path in write(study, out):
            print(f"wrote {path}")
        print(to_markdown(study), end="")
        return 0

    return one_line_errors(body)


if __name__ == "__main__":
    sys.exit(main())
