"""Held-out comparison of a learned agent with the classical controllers, over several settings.

Usage::

    python -m train.compare --env HoverChase-v0 --agent train/pretrained/HoverChase-v0 \\
        [--episodes 50] [--seed 1000] [--settings default delay noise dropout fov_gated] \\
        [--policies paper kalman naive ...] [--bound] [--json out.json] [--markdown out.md]

``--policies`` defaults to the classical controllers that fly the env's airframe
(:func:`default_policies`: orbit and standoff only for the fixed wing). Every setting is one
``baselines.evaluate.evaluate_policies`` call (same seeds and metrics for
every policy). The seeds must be held out: in ``[HELDOUT_SEED_START, EVAL_SEED_START)``, i.e.
never used for training (``< 1000``) nor for model selection (``>= 10000``). The markdown table
marks whether the agent beats the paper controller on both in-view fraction (higher or equal)
and mean normalised distance (lower). Beside the in-view fraction (over the steps an episode
lasted) it shows the in-view fraction over the whole horizon and the time to loss, which do
not flatter an episode lost early, and the mean planar distance in metres
(``mean_distance_m``, the ``mean_planar_distance`` of ``baselines.evaluate``), because the
normalised distance d / r also falls when a policy simply flies higher.

``--bound`` adds, per setting, the oracle reference of :mod:`baselines.bounds` on the same
seeds (row ``bound``: a clairvoyant plan, not a policy) with its reachability upper bound, and
a "gap closed" column: ``(policy - paper) / (bound - paper)`` of the in-view horizon fraction
(``-`` where the bound does not exceed the paper controller).
"""

from __future__ import annotations

import json
import math
import sys
import time
from collections.abc import Sequence
from typing import Any

from baselines.cli import ArgumentParser, check_output_file, nonnegative_int, one_line_errors, positive_int
from baselines.registry import policy_label
from train.common import EVAL_SEED_START, HELDOUT_SEED_START, airframe_of, parse_env_kwargs

#: The harder settings of the results tables (env kwargs on top of the defaults).
SETTINGS: dict[str, dict[str, Any]] = {
    "default": {},
    "delay": {"delay": 1.0},
    "noise": {"pos_noise_var": 20.0, "vel_noise_var": 20.0},
    "dropout": {"dropout_prob": 0.1, "dropout_burst_mean": 0.5},
    "fov_gated": {"fov_gated": True},
    # All of the above at once: not a setting any agent was trained on.
    "combined": {"delay": 1.0, "pos_noise_var": 20.0, "vel_noise_var": 20.0, "dropout_prob": 0.1,
                 "dropout_burst_mean": 0.5, "fov_gated": True},
    # The paper's own protocol (baselines.reproduce_paper): the chase never ends on a loss.
    "lost_time_inf": {"lost_time": math.inf},
    # A prey that stops and goes on a straight road: the fixed wing must loiter.
    "stop_and_go": {"scenario": "stop_and_go"},
}

#: The per-episode lists a comparison keeps of each policy (episode metric -> list key), in the
#: order of the seeds: ``train.verdict`` pairs the policies episode by episode with them.
PER_EPISODE = {"in_view_fraction": "in_view_per_episode",
               "in_view_horizon_fraction": "in_view_horizon_per_episode",
               "time_to_loss": "time_to_loss_per_episode"}

#: Label of the oracle reference's row.
BOUND_ROW = "bound"


#: The classical controllers each airframe is compared with by default: all that fly it (orbit
#: and standoff hold a fixed wing's minimum airspeed round the prey; a hover chaser has none).
DEFAULT_POLICIES = {"hover": ("paper", "kalman", "kalman_climb", "naive"),
                    "fixed_wing": ("paper", "kalman", "kalman_climb", "naive", "orbit", "standoff")}


def default_policies(env: str) -> list[str]:
    """The classical controllers that fly ``env``'s airframe (:data:`DEFAULT_POLICIES`)."""
    return list(DEFAULT_POLICIES[airframe_of(env)])


def compare(env: str, agent: str, episodes: int, seed: int, settings: Sequence[str],
            policies: Sequence[str] | None = None, extra_kwargs: dict[str, Any] | None = None,
            bound: bool = False) -> dict[str, Any]:
    """Run the comparison; returns ``{"env", "agent", "seeds", "settings": {name: result}}``.

    With ``bound``, each setting's ``policies`` also holds the oracle reference as
    ``"bound"`` (a :mod:`baselines.bounds` summary, plus ``reachability_upper``: the provable
    upper bound on the in-view horizon fraction).
    """
    from baselines.evaluate import evaluate_policies
    from baselines.registry import is_run_path

    if not is_run_path(agent):
        raise ValueError(f"--agent {agent!r} is not a run folder: the agent is a learned one (a path); "
                         "classical controllers go in --policies")
    if policies is None:
        policies = default_policies(env)
    if seed < HELDOUT_SEED_START or seed + episodes > EVAL_SEED_START:
        raise ValueError(f"seeds {seed}..{seed + episodes - 1} are not held out: use seeds in "
                         f"[{HELDOUT_SEED_START}, {EVAL_SEED_START})")
    unknown = [s for s in settings if s not in SETTINGS]
    if unknown:
        raise ValueError(f"unknown setting(s) {unknown}; known: {list(SETTINGS)}")
    if bound:  # every setting before the first evaluation: the oracle cannot fly some
        from baselines.bounds import check_oracle_setting

        for name in settings:
            check_oracle_setting(env, {**SETTINGS[name], **(extra_kwargs or {})})
    out: dict[str, Any] = {"env": env, "agent": agent, "episodes": episodes, "seed": seed, "settings": {}}
    for name in settings:
        kw = {**SETTINGS[name], **(extra_kwargs or {})}
        t0 = time.perf_counter()
        res = evaluate_policies(env, [agent, *policies], episodes=episodes, seed=seed, env_kwargs=kw,
                                progress=False)
        if bound:
            from baselines.bounds import oracle_bound

            ref = oracle_bound(env, episodes, seed, kw)
            res["policies"][BOUND_ROW] = {**ref["bound"], "reachability_upper":
                                          ref["reachability"]["in_view_horizon_fraction"]}
        for p in res["policies"].values():
            # Keep the summary small, but the per-episode values pair the policies seed by seed
            # (train.verdict's intervals of the differences).
            if "episodes" in p:
                eps = p.pop("episodes")
                for key, per in PER_EPISODE.items():
                    p[per] = [row[key] for row in eps]
            # Planar distance in metres: d/r alone rewards flying higher (r grows with altitude).
            p["mean_distance_m"] = p["mean_planar_distance"]
        out["settings"][name] = {"env_kwargs": res["env_kwargs"], "policies": res["policies"]}
        print(f"{name}: {time.perf_counter() - t0:.1f} s", file=sys.stderr)
    return out


def gap_closed(policy: dict[str, Any], paper: dict[str, Any] | None,
               bound: dict[str, Any] | None) -> float | None:
    """``(policy - paper) / (bound - paper)`` of the in-view horizon fraction, or ``None``.

    ``None`` without a paper or bound row, or when the bound does not exceed the paper
    controller (nothing to close).
    """
    if paper is None or bound is None:
        return None
    key = "in_view_horizon_fraction"
    room = bound[key] - paper[key]
    if not room > 0:
        return None
    return (policy[key] - paper[key]) / room


def markdown(result: dict[str, Any]) -> str:
    """One table: a row per (setting, policy), the oracle reference last when present."""
    lines = ["| setting | policy | in-view | in-view/horizon | gap closed | mean d/r | p95 d/r "
             "| mean d [m] | loss rate | time to loss [s] | mean z [m] | return |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for name, s in result["settings"].items():
        pols = s["policies"]
        learned = policy_label(result["agent"])
        paper = pols.get("paper")
        bound = pols.get(BOUND_ROW)
        for label, m in sorted(pols.items(), key=lambda kv: kv[0] == BOUND_ROW):
            tag = label
            if label == learned and paper is not None:
                win = (m["in_view_fraction"] >= paper["in_view_fraction"]
                       and m["mean_norm_distance"] < paper["mean_norm_distance"])
                tag = f"**{label}** ({'beats' if win else 'does not beat'} paper)"
            if label == BOUND_ROW:
                tag = f"*{label}* (oracle; upper <= {m['reachability_upper']:.3f})"
            gap = None if label in ("paper", BOUND_ROW) else gap_closed(m, paper, bound)
            lines.append(f"| {name} | {tag} | {m['in_view_fraction']:.3f} | "
                         f"{m['in_view_horizon_fraction']:.3f} | {'-' if gap is None else f'{gap:.2f}'} | "
                         f"{m['mean_norm_distance']:.3f} | "
                         f"{m['p95_norm_distance']:.3f} | {m['mean_distance_m']:.2f} | "
                         f"{m['loss_rate']:.2f} | {m['mean_time_to_loss']:.1f} | {m['mean_altitude']:.1f} | "
                         f"{m['mean_return']:.1f} |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m train.compare", description=__doc__.split("\n\n")[0])
    p.add_argument("--env", required=True)
    p.add_argument("--agent", required=True, help="run folder of the learned agent")
    p.add_argument("--episodes", type=positive_int, default=50)
    p.add_argument("--seed", type=nonnegative_int, default=HELDOUT_SEED_START)
    p.add_argument("--settings", nargs="+", default=list(SETTINGS))
    p.add_argument("--policies", nargs="+",
                   help="classical controllers (default: those that fly the env's airframe, "
                        "paper kalman kalman_climb naive, and orbit standoff for the fixed wing)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="extra env kwargs applied to every setting")
    p.add_argument("--bound", action="store_true",
                   help="add the oracle reference row (baselines.bounds) and the gap-closed column")
    p.add_argument("--json", help="write the results here")
    p.add_argument("--markdown", help="write the markdown table here")
    args = p.parse_args(argv)

    def body() -> int:
        # The outputs first: a bad path must not throw the whole comparison away.
        for flag, path in (("--json", args.json), ("--markdown", args.markdown)):
            if path:
                check_output_file(path, flag)
        res = compare(args.env, args.agent, args.episodes, args.seed, args.settings, args.policies,
                      parse_env_kwargs(args.env_kwargs), bound=args.bound)
        table = markdown(res)
        if args.json:
            with open(args.json, "w") as f:
                json.dump(res, f, indent=2, sort_keys=True)
        if args.markdown:
            with open(args.markdown, "w") as f:
                f.write(table)
        print(table)
        return 0

    return one_line_errors(body, (ValueError, OSError))


if __name__ == "__main__":
    sys.exit(main())
