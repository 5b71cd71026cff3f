"""Does a learned agent beat the best classical controller? A verdict per setting of a comparison.

Usage::

    python -m train.verdict docs/results/learned_vs_classical_<id>.json [--markdown out.md]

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


def _margin(a: dict[str, Any], b: dict[str, Any]) -> tuple[float, bool]:
    """Half-width of the 95 % interval of ``a``'s in-view fraction minus ``b``'s, and whether it
    is paired (per episode over the same seeds) rather than the ``hypot`` of the two intervals."""
    xa, xb = a.get("in_view_per_episode"), b.get("in_view_per_episode")
    if xa is not None and xb is not None:
        if len(xa) != len(xb):
            raise ValueError(f"in_view_per_episode has {len(xa)} and {len(xb)} episodes: not the same seeds")
        if len(xa) >= 2:
            return mean_ci95(np.subtract(xa, xb, dtype=np.float64))[1], True
    return math.hypot(_half(a["in_view_ci95"]), _half(b["in_view_ci95"])), False


def _number(x: Any, where: str, low: float, high: float) -> None:
    if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x) \
            or not low <= x <= high:
        bounds = f" in [{low:g}, {high:g}]" if math.isfinite(high) else f" >= {low:g}"
        raise ValueError(f"{where} must be a finite number{bounds}, got {x!r}")


def _check_policy(p: Any, where: str) -> None:
    """The metrics :func:`verdict` and :func:`markdown` read of one policy's entry."""
    if not isinstance(p, dict):
        raise ValueError(f"{where} must be a mapping of metrics, got {p!r}")
    for key, low, high in (("in_view_fraction", 0, 1), ("loss_rate", 0, 1),
                           ("mean_norm_distance", 0, math.inf)):
        if key not in p:
            raise ValueError(f"{where} has no {key!r}")
        _number(p[key], f"{where}: {key}", low, high)
    ci = p.get("in_view_ci95")
    if ci is None:  # what summarize writes for a single episode
        raise ValueError(f"{where} has no in_view_ci95 (one episode has no interval: compare at least 2)")
    if not isinstance(ci, list) or len(ci) != 2:
        raise ValueError(f"{where}: in_view_ci95 must be [low, high], got {ci!r}")
    for x in ci:
        _number(x, f"{where}: in_view_ci95", 0, 1)
    per = p.get("in_view_per_episode")
    if per is not None:
        if not isinstance(per, list):
            raise ValueError(f"{where}: in_view_per_episode must be a list, got {per!r}")
        for x in per:
            _number(x, f"{where}: in_view_per_episode", 0, 1)


def check_result(result: Any) -> None:
    """``ValueError`` naming the setting and key where ``result`` is not a ``train.compare`` JSON
    :func:`verdict` can read (the agent's and the classical controllers' entries are checked)."""
    from baselines.registry import policy_label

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
                _check_policy(p, f"setting {name!r}, policy {label!r}")


def _is_classical(label: str) -> bool:
    return not label.startswith("learned:") and label != BOUND_ROW


def verdict(result: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per setting: the agent, the best classical controller and the verdict.

    Raises:
        ValueError: ``result`` is malformed (:func:`check_result`), or a setting lacks the agent
            or a classical controller.
    """
    from baselines.registry import policy_label

    check_result(result)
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
        best_key = max(classical, key=lambda k: (classical[k]["in_view_fraction"],
                                                 -classical[k]["mean_norm_distance"]))
        a, b = pols[agent_key], classical[best_key]
        diff = a["in_view_fraction"] - b["in_view_fraction"]
        margin, paired = _margin(a, b)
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
        rows.append({"setting": name, "agent": agent_key, "best": best_key,
                     "agent_in_view": a["in_view_fraction"],
                     "agent_ci95": a["in_view_ci95"], "best_in_view": b["in_view_fraction"],
                     "best_ci95": b["in_view_ci95"], "difference": diff, "margin": margin,
                     "difference_ci95": [diff - margin, diff + margin], "paired": paired,
                     "agent_loss": a["loss_rate"], "best_loss": b["loss_rate"],
                     "agent_norm_distance": a["mean_norm_distance"],
                     "best_norm_distance": b["mean_norm_distance"], "verdict": word})
    return rows


def markdown(rows: Sequence[dict[str, Any]]) -> str:
    """The verdict rows as a markdown table."""
    lines = ["| setting | agent in-view [95 % CI] | best classical | its in-view [95 % CI] "
             "| difference [95 % CI] | loss rate (agent / best) | mean d/r (agent / best) | verdict |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ci_a, ci_b, ci_d = r["agent_ci95"], r["best_ci95"], r["difference_ci95"]
        unpaired = "" if r["paired"] else " (unpaired)"
        lines.append(f"| {r['setting']} | {r['agent_in_view']:.3f} [{ci_a[0]:.3f}, {ci_a[1]:.3f}] | "
                     f"{r['best']} | {r['best_in_view']:.3f} [{ci_b[0]:.3f}, {ci_b[1]:.3f}] | "
                     f"{r['difference']:+.3f} [{ci_d[0]:+.3f}, {ci_d[1]:+.3f}]{unpaired} | "
                     f"{r['agent_loss']:.2f} / {r['best_loss']:.2f} | "
                     f"{r['agent_norm_distance']:.3f} / {r['best_norm_distance']:.3f} | {r['verdict']} |")
    return "\n".join(lines) + "\n"


def main(argv: Sequence[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m train.verdict", description=__doc__.split("\n\n")[0])
    p.add_argument("json", help="a train.compare --json file")
    p.add_argument("--markdown", help="write the table here")
    args = p.parse_args(argv)

    def body() -> int:
        if args.markdown:
            check_output_file(args.markdown, "--markdown")
        try:
            with open(args.json) as f:
                result = json.load(f)
            table = markdown(verdict(result))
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
