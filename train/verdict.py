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

from baselines.cli import ArgumentParser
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


def verdict(result: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per setting: the agent, the best classical controller and the verdict."""
    from baselines.registry import policy_label

    agent_key = policy_label(result["agent"])
    order = {k: i for i, k in enumerate(SETTINGS)}  # the JSON's keys are sorted: use the table's order
    rows = []
    for name, s in sorted(result["settings"].items(), key=lambda kv: order.get(kv[0], len(order))):
        pols = s["policies"]
        if agent_key not in pols:
            raise ValueError(f"setting {name!r} has no entry {agent_key!r}")
        classical = {k: v for k, v in pols.items() if not k.startswith("learned:") and k != BOUND_ROW}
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
    try:
        with open(args.json) as f:
            result = json.load(f)
        rows = verdict(result)
    except (OSError, ValueError, KeyError, TypeError) as e:
        what = f"missing entry {e}" if isinstance(e, KeyError) else str(e)
        print(f"error: {args.json}: {what}", file=sys.stderr)
        return 2
    table = markdown(rows)
    if args.markdown:
        with open(args.markdown, "w") as f:
            f.write(table)
    print(table, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
