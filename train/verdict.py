"""Does a learned agent beat the best classical controller? A verdict per setting of a comparison.

Usage::

    python -m train.verdict docs/results/learned_vs_classical_<id>.json [--markdown out.md] \\
        [--metric in_view|in_view_horizon]

Reads the JSON of ``train.compare`` and, per setting, sets the agent (the comparison's
``--agent``) against the classical controller with the highest in-view fraction there (the
lowest mean d/r among equals; any learned entry among ``--policies`` and the oracle ``bound``
row are not classical). The agent
beats it when its in-view fraction is higher, its loss rate not higher and its mean d/r not
higher.

The margin is the half-width of the 95 % interval of the in-view difference. Both policies
flew the same seeds, so the difference is taken episode by episode (a paired interval: the
prey's route, which drives most of an episode's in-view fraction, cancels) from the
comparison's ``in_view_per_episode`` lists. A comparison file written before those lists
existed gets the unpaired margin, the ``hypot`` of both policies' half-widths (wider), and its
table says so. ``win``: the difference exceeds the margin and neither loss rate nor d/r is
worse; ``loss``: the deficit exceeds the margin; inside it ``ahead`` (higher, nothing worse),
``even`` (equal, nothing worse) or ``behind`` (lower, or a worse loss rate or d/r).

``--metric in_view_horizon`` judges the in-view fraction over the whole horizon instead (steps
after a loss count as out of view: it does not flatter an episode lost early), against the
classical controller with the highest one, by the same rule, and adds the difference of the
time to loss [s] with its interval (paired from ``time_to_loss_per_episode``). Where every
policy loses the prey in every episode (the fixed wing under the 3 s rule) the loss rates are
all 1.00 and the time to loss is what tells them apart.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Sequence
from typing import Any

import numpy as np

from baselines.cli import ArgumentParser, check_output_file, one_line_errors
from baselines.metrics import mean_ci95
from train.compare import BOUND_ROW, SETTINGS


def _half(ci: Sequence[float]) -> float:
    return (ci[1] - ci[0]) / 2


#: What a verdict can judge: ``--metric`` -> (the summary's key, its 95 % interval's key, the
#: per-episode list of ``train.compare``, the metric's upper bound).
METRICS: dict[str, tuple[str, str, str, float]] = {
    "in_view": ("in_view_fraction", "in_view_ci95", "in_view_per_episode", 1.0),
    "in_view_horizon": ("in_view_horizon_fraction", "in_view_horizon_ci95", "in_view_horizon_per_episode",
                        1.0),
}
#: The time to loss [s]: its summary, interval and per-episode keys.
TIME_TO_LOSS = ("mean_time_to_loss", "time_to_loss_ci95", "time_to_loss_per_episode", math.inf)


def _margin(a: dict[str, Any], b: dict[str, Any], keys: tuple = METRICS["in_view"]) -> tuple[float, bool]:
    """Half-width of the 95 % interval of ``a``'s metric minus ``b``'s (``keys``: an entry of
    :data:`METRICS`), and whether it is paired (per episode over the same seeds) rather than the
    ``hypot`` of the two intervals."""
    _, ci_key, per_key, _ = keys
    xa, xb = a.get(per_key), b.get(per_key)
    if xa is not None and xb is not None:
        if len(xa) != len(xb):
            raise ValueError(f"{per_key} has {len(xa)} and {len(xb)} episodes: not the same seeds")
        if len(xa) >= 2:
            return mean_ci95(np.subtract(xa, xb, dtype=np.float64))[1], True
    return math.hypot(_half(a[ci_key]), _half(b[ci_key])), False


def _number(x: Any, where: str, low: float, high: float) -> None:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) \
            or not low <= x <= high:
        bounds = f" in [{low:g}, {high:g}]" if math.isfinite(high) else f" >= {low:g}"
        raise ValueError(f"{where} must be a finite number{bounds}, got {x!r}")


def _check_measure(p: dict, where: str, keys: tuple) -> None:
    """One measure of a policy's entry: its value, its interval and its per-episode list if any."""
    key, ci_key, per_key, high = keys
    if key not in p:
        raise ValueError(f"{where} has no {key!r}")
    _number(p[key], f"{where}: {key}", 0, high)
    ci = p.get(ci_key)
    if ci is None:  # what summarize writes for a single episode
        raise ValueError(f"{where} has no {ci_key} (one episode has no interval: compare at least 2)")
    if not isinstance(ci, list) or len(ci) != 2:
        raise ValueError(f"{where}: {ci_key} must be [low, high], got {ci!r}")
    for x in ci:
        _number(x, f"{where}: {ci_key}", 0, high)
    per = p.get(per_key)
    if per is not None:
        if not isinstance(per, list):
            raise ValueError(f"{where}: {per_key} must be a list, got {per!r}")
        for x in per:
            _number(x, f"{where}: {per_key}", 0, high)


def _check_policy(p: Any, where: str, metric: str = "in_view") -> None:
    """The metrics :func:`verdict` and :func:`markdown` read of one policy's entry."""
    if not isinstance(p, dict):
        raise ValueError(f"{where} must be a mapping of metrics, got {p!r}")
    for key, low, high in (("loss_rate", 0, 1), ("mean_norm_distance", 0, math.inf)):
        if key not in p:
            raise ValueError(f"{where} has no {key!r}")
        _number(p[key], f"{where}: {key}", low, high)
    _check_measure(p, where, METRICS[metric])
    if metric == "in_view_horizon":
        _check_measure(p, where, TIME_TO_LOSS)


def check_result(result: Any, metric: str = "in_view") -> None:
    """``ValueError`` naming the setting and key where ``result`` is not a ``train.compare`` JSON
    :func:`verdict` can read for ``metric`` (the agent's and the classical controllers' entries
    are checked)."""
    from baselines.registry import policy_label

    if metric not in METRICS:
        raise ValueError(f"metric must be one of {', '.join(METRICS)}, got {metric!r}")
    if not isinstance(result, dict):
        raise ValueError(f"expected a train.compare result (a mapping with 'agent' and 'settings'), "
                         f"got a {type(result).__name__}")
    agent = result.get("agent")
    if not isinstance(agent, str) or not agent:
        raise ValueError(f"'agent' must be the compared run folder, got {agent!r}")
    settings = result.get("settings")
    if not isinstance(settings, dict) or not settings:
        got = "an empty one" if settings == {} else f"a {type(settings).__name__}"
        raise ValueError(f"'settings' must be a non-empty mapping of setting names to results, got {got}")
    agent_key = policy_label(agent)
    for name, s in settings.items():
        pols = s.get("policies") if isinstance(s, dict) else None
        if not isinstance(pols, dict):  # a type, not the value: a whole setting is a long line
            got = type(s.get("policies") if isinstance(s, dict) else s).__name__
            raise ValueError(f"setting {name!r} must be a mapping with 'policies' (label -> metrics), "
                             f"got {got}")
        for label, p in pols.items():
            if label == agent_key or _is_classical(label):
                _check_policy(p, f"setting {name!r}, policy {label!r}", metric)


def _is_classical(label: str) -> bool:
    return not label.startswith("learned:") and label != BOUND_ROW


def verdict(result: dict[str, Any], metric: str = "in_view") -> list[dict[str, Any]]:
    """One row per setting: the agent, the best classical controller and the verdict.

    Args:
        result: a ``train.compare`` JSON.
        metric: what is judged, a key of :data:`METRICS`: the in-view fraction (``in_view``) or
            the in-view fraction over the whole horizon (``in_view_horizon``). The rows' keys
            ``agent_in_view``, ``best_in_view``, ``agent_ci95``, ``best_ci95``, ``difference``
            hold that metric (``metric`` names it); with ``in_view_horizon`` a row also has
            ``time_to_loss_difference`` [s] and its ``time_to_loss_ci95``.

    Raises:
        ValueError: ``result`` is malformed (:func:`check_result`), or a setting lacks the agent
            or a classical controller.
    """
    from baselines.registry import policy_label

    check_result(result, metric)
    key, ci_key = METRICS[metric][:2]
    agent_key = policy_label(result["agent"])
    order = {k: i for i, k in enumerate(SETTINGS)}  # the JSON's keys are sorted: use the table's order
    rows = []
    for name, s in sorted(result["settings"].items(), key=lambda kv: order.get(kv[0], len(order))):
        pols = s["policies"]
        if agent_key not in pols:
            raise ValueError(f"setting {name!r} has no entry {agent_key!r}")
        classical = {k: v for k, v in pols.items() if _is_classical(k)}
        if not classical:
            raise ValueError(f"setting {name!r} has no classical controller to compare with")
        # Highest in-view fraction; among equals (every hover controller holds 1.000) the closest.
        best_key = max(classical, key=lambda k: (classical[k][key], -classical[k]["mean_norm_distance"]))
        a, b = pols[agent_key], classical[best_key]
        diff = a[key] - b[key]
        margin, paired = _margin(a, b, METRICS[metric])
        not_worse = (a["loss_rate"] <= b["loss_rate"]
                     and a["mean_norm_distance"] <= b["mean_norm_distance"])
        if diff < -margin:
            word = "loss"
        elif not not_worse:
            word = "behind"
        elif diff > margin:
            word = "win"
        else:
            word = "even" if diff == 0 else ("ahead" if diff > 0 else "behind")
        row = {"setting": name, "metric": metric, "agent": agent_key, "best": best_key,
               "agent_in_view": a[key], "agent_ci95": a[ci_key], "best_in_view": b[key],
               "best_ci95": b[ci_key], "difference": diff, "margin": margin,
               "difference_ci95": [diff - margin, diff + margin], "paired": paired,
               "agent_loss": a["loss_rate"], "best_loss": b["loss_rate"],
               "agent_norm_distance": a["mean_norm_distance"],
               "best_norm_distance": b["mean_norm_distance"], "verdict": word}
        if metric == "in_view_horizon":
            t_diff = a[TIME_TO_LOSS[0]] - b[TIME_TO_LOSS[0]]
            t_margin, t_paired = _margin(a, b, TIME_TO_LOSS)
            row.update(time_to_loss_difference=t_diff, time_to_loss_paired=t_paired,
                       time_to_loss_ci95=[t_diff - t_margin, t_diff + t_margin])
        rows.append(row)
    return rows


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The verdict rows as a markdown table (with a time-to-loss column for ``in_view_horizon``)."""
    horizon = bool(rows) and rows[0].get("metric") == "in_view_horizon"
    what = "in-view/horizon" if horizon else "in-view"
    ttl = " time to loss, difference [s, 95 % CI] |" if horizon else ""
    lines = [f"| setting | agent {what} [95 % CI] | best classical | its {what} [95 % CI] "
             f"| difference [95 % CI] |{ttl} loss rate (agent / best) | mean d/r (agent / best) | verdict |",
             "|---|---|---|---|---|" + ("---|" if horizon else "") + "---|---|---|"]
    for r in rows:
        ci_a, ci_b, ci_d = r["agent_ci95"], r["best_ci95"], r["difference_ci95"]
        unpaired = "" if r["paired"] else " (unpaired)"
        t_cell = ""
        if horizon:
            t_ci = r["time_to_loss_ci95"]
            t_cell = (f" {r['time_to_loss_difference']:+.1f} [{t_ci[0]:+.1f}, {t_ci[1]:+.1f}]"
                      f"{'' if r['time_to_loss_paired'] else ' (unpaired)'} |")
        lines.append(f"| {r['setting']} | {r['agent_in_view']:.3f} [{ci_a[0]:.3f}, {ci_a[1]:.3f}] | "
                     f"{r['best']} | {r['best_in_view']:.3f} [{ci_b[0]:.3f}, {ci_b[1]:.3f}] | "
                     f"{r['difference']:+.3f} [{ci_d[0]:+.3f}, {ci_d[1]:+.3f}]{unpaired} |{t_cell} "
                     f"{r['agent_loss']:.2f} / {r['best_loss']:.2f} | "
                     f"{r['agent_norm_distance']:.3f} / {r['best_norm_distance']:.3f} | {r['verdict']} |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m train.verdict", description=__doc__.split("\n\n")[0])
    p.add_argument("json", help="a train.compare --json file")
    p.add_argument("--markdown", help="write the table here")
    p.add_argument("--metric", choices=list(METRICS), default="in_view",
                   help="what is judged: the in-view fraction, or the in-view fraction over the whole "
                        "horizon (with the time to loss)")
    args = p.parse_args(argv)

    def body() -> int:
        if args.markdown:
            check_output_file(args.markdown, "--markdown")
        try:
            with open(args.json) as f:
                result = json.load(f)
            table = markdown(verdict(result, args.metric))
        except (OSError, ValueError, KeyError, TypeError) as e:  # the input file's fault: name it
            what = f"missing entry {e}" if isinstance(e, KeyError) else str(e)
            raise ValueError(f"{args.json}: {what}") from None
        if args.markdown:
            with open(args.markdown, "w") as f:
                f.write(table)
        print(table, end="")
        return 0

    return one_line_errors(body, (ValueError, OSError))


if __name__ == "__main__":
    sys.exit(main())
