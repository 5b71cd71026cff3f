"""Print the figures of ``docs/game.md``: how long classical chasers keep scripted preys in view.

Usage::

    python scripts/game_numbers.py [--episodes N] [--backend auto|numpy|numba]

For each airframe and prey dynamics, the in-view fraction (``uav_chase_env.games.evaluate``)
of every classical chaser of ``train.selfplay`` against every scripted prey, over ``N``
held-out seeds (``baselines.seeds.HELDOUT_SEED_START`` on; default 20). Deterministic: the
same table on every machine.
"""

from __future__ import annotations

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from baselines.seeds import HELDOUT_SEED_START  # noqa: E402
from train.selfplay import _policy, classical_chasers, scripted_preys  # noqa: E402
from uav_chase_env.games import pursuit_evasion_v0 as pe  # noqa: E402
from uav_chase_env.games.evaluate import in_view_fraction  # noqa: E402

CASES = (("hover", "free"), ("fixed_wing", "free"), ("hover", "road"), ("fixed_wing", "road"))


def table(episodes: int, backend: str) -> str:
    """The markdown table of in-view fractions."""
    seeds = [HELDOUT_SEED_START + j for j in range(episodes)]
    lines = ["| airframe | prey dynamics | chaser | " + " | ".join(scripted_preys("free")) + " |",
             "|---|---|---|" + "---|" * len(scripted_preys("free"))]
    for airframe, dyn in CASES:
        batch = pe.batch(len(seeds), airframe=airframe, prey_dynamics=dyn, backend=backend)
        for chaser in classical_chasers(airframe):
            cells = []
            for prey in scripted_preys("free"):
                if prey not in scripted_preys(dyn):
                    cells.append("-")
                    continue
                pair = _policy(chaser, None, batch.cfg), _policy(prey, None, batch.cfg)
                frac = in_view_fraction(batch, [pair[0]], pair[1], seeds)
                cells.append(f"{frac:.3f}")
            lines.append(f"| {airframe} | {dyn} | {chaser} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--episodes", type=int, default=20)
    p.add_argument("--backend", default="auto", choices=("auto", "numpy", "numba"))
    args = p.parse_args(argv)
    print(f"In-view fraction, {args.episodes} held-out episodes (seeds {HELDOUT_SEED_START}.."
          f"{HELDOUT_SEED_START + args.episodes - 1}) per entry:\n")
    print(table(args.episodes, args.backend))
    return 0


if __name__ == "__main__":
    sys.exit(main())
