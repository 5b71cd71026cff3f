"""Plot a shipped pair's learned prey escaping a chaser, and measure what it does.

Usage::

    python scripts/game_escape_plot.py --pair train/pretrained/pursuit_evasion/hover_free
        [--chaser paper] [--episodes 100] [--out docs/figures]

Plays the pair's learned prey against ``--chaser`` (a classical chaser of ``train.selfplay``
or ``learned``, the pair's) on the study's held-out seeds (``train.game_study``), records the
true states, and writes into ``--out``:

* ``game_escape_<airframe>_<prey_dynamics>.png``: top-down x-y paths of prey and chaser in two
  episodes, the one with the median in-view fraction (typical) and the one with the lowest (one
  episode if none is lower),
  the camera footprint drawn at a few instants and the out-of-view stretches marked;
* ``game_escape_<airframe>_<prey_dynamics>.json``: what the prey does over all the episodes
  (its speed, how often it brakes, how sharply it turns, how far it runs) and the two plotted
  episodes' figures, the numbers ``docs/game.md`` quotes.

Needs matplotlib (the ``render`` extra), imported only when the figure is drawn.
"""

from __future__ import annotations

import json
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from baselines.cli import EXIT_BAD_INPUT, ArgumentParser, positive_int  # noqa: E402
from baselines.seeds import HELDOUT_SEED_START  # noqa: E402
from train.game_study import LEARNED, game_kwargs, load_config, policy  # noqa: E402

#: Footprints drawn per episode (evenly spaced instants).
FOOTPRINTS = 5
#: A step "brakes" when the prey's acceleration points against its velocity by more than this
#: cosine (and it accelerates at more than half its limit): a deliberate stop, not steering.
BRAKE_COS = -0.5


def record(pair: Path, chaser: str, episodes: int, backend: str | None = None) -> dict[str, Any]:
    """Play the learned prey against ``chaser``; per game the true paths of its first episode.

    Returns:
        ``{"seeds", "dt", "accel_max", "bound", "in_view_fraction" (G,), "prey" (G, T, 4),
        "chaser" (G, T, 3), "radius" (G, T), "in_view" (G, T), "steps" (G,)}`` (NaN-padded
        after a game's end).
    """
    from uav_chase_env.games import pursuit_evasion_v0 as pe
    from uav_chase_env.games.evaluate import in_view_fractions

    cfg = load_config(pair)
    seeds = [HELDOUT_SEED_START + j for j in range(episodes)]
    batch = pe.batch(len(seeds), **game_kwargs(cfg, backend))
    frames: list[tuple[np.ndarray, ...]] = []

    def on_step(b, live):
        nan = np.where(live, 1.0, np.nan)
        frames.append((b.prey_state() * nan[:, None], b.chaser_states()[:, 0, :3] * nan[:, None],
                       b.last_info["fov_radius"].reshape(b.G, b.k)[:, 0] * nan,
                       np.where(live, b.in_view, False)))

    fr = in_view_fractions(batch, [policy(chaser, pair, "chaser", batch.cfg)],
                           policy(LEARNED, pair, "prey", batch.cfg), seeds, on_step)
    prey, ch, radius, view = (np.stack(x, 1) for x in zip(*frames, strict=True))
    opts = batch.cfg.scenario_options
    return {"seeds": seeds, "dt": batch.cfg.dt, "accel_max": float(opts["accel_max"]),
            "bound": float(opts["bound"]), "in_view_fraction": fr, "prey": prey, "chaser": ch,
            "radius": radius, "in_view": view, "steps": np.sum(~np.isnan(radius), axis=1)}


def behaviour(rec: dict[str, Any]) -> dict[str, float]:
    """What the prey does over all recorded episodes (means over their steps)."""
    prey, dt = rec["prey"], rec["dt"]
    vel = prey[..., 2:]
    acc = np.diff(vel, axis=1) / dt  # [m/s^2], (G, T-1, 2)
    v = vel[:, 1:]
    speed = np.hypot(v[..., 0], v[..., 1])
    amag = np.hypot(acc[..., 0], acc[..., 1])
    cos = np.sum(acc * v, -1) / np.maximum(amag * speed, 1e-9)
    ok = ~np.isnan(amag)
    brake = (cos < BRAKE_COS) & (amag > 0.5 * rec["accel_max"])
    heading = np.unwrap(np.arctan2(vel[..., 1], vel[..., 0]), axis=1)
    turn = np.abs(np.diff(heading, axis=1)) / dt  # [rad/s]
    moving = ok & (speed > 1.0)  # the heading of a stopped prey is meaningless
    dist = np.hypot(prey[..., 0], prey[..., 1])
    edge = np.nanmax(np.maximum(np.abs(prey[..., 0]), np.abs(prey[..., 1])), axis=1) >= rec["bound"] - 1.0
    return {"mean_speed": float(np.nanmean(speed)),
            "mean_accel_fraction": float(np.nanmean(amag) / rec["accel_max"]),
            "braking_fraction": float(np.sum(brake & ok) / np.sum(ok)),
            "mean_turn_rate_deg_s": float(np.degrees(np.mean(turn[moving]))),
            "mean_max_distance_from_start": float(np.mean(np.nanmax(dist, axis=1))),
            "edge_fraction": float(np.mean(edge))}


def pick(fractions: np.ndarray) -> list[int]:
    """The games plotted: the median in-view fraction's (typical), then the lowest's (unless it
    is no lower)."""
    order = np.argsort(fractions, kind="stable")
    typical, worst = int(order[len(order) // 2]), int(order[0])
    return [typical] if fractions[worst] >= fractions[typical] else [typical, worst]


def _stretches(flags: np.ndarray) -> list[tuple[int, int]]:
    """``[start, end)`` index ranges where ``flags`` is true."""
    d = np.diff(np.concatenate([[0], flags.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist(), strict=True))


def episode_facts(rec: dict[str, Any], g: int) -> dict[str, Any]:
    n = int(rec["steps"][g])
    out = _stretches(~rec["in_view"][g, :n])
    return {"seed": rec["seeds"][g], "in_view_fraction": float(rec["in_view_fraction"][g]),
            "seconds": n * rec["dt"], "out_of_view_stretches": len(out),
            "longest_out_of_view_s": max((b - a for a, b in out), default=0) * rec["dt"]}


def plot(rec: dict[str, Any], games: list[int], chaser: str, title: str, path: Path) -> None:
    """Draw the chosen games side by side (see the module)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Circle

    fig, axes = plt.subplots(1, len(games), figsize=(6.0 * len(games), 5.6), squeeze=False)
    for ax, g, label in zip(axes[0], games, ("typical (median)", "lowest in view"), strict=False):
        n = int(rec["steps"][g])
        prey, ch, radius = rec["prey"][g, :n], rec["chaser"][g, :n], rec["radius"][g, :n]
        ax.plot(prey[:, 0], prey[:, 1], color="tab:blue", lw=2.0, label="learned prey")
        ax.plot(ch[:, 0], ch[:, 1], color="tab:orange", lw=1.0, ls="--", label=f"{chaser} chaser")
        for k, (a, b) in enumerate(_stretches(~rec["in_view"][g, :n])):
            ax.plot(prey[a:b, 0], prey[a:b, 1], color="tab:red", lw=3.0, alpha=0.8,
                    label="out of view" if k == 0 else None)
        for i in np.linspace(0, n - 1, FOOTPRINTS).astype(int):
            ax.add_patch(Circle((ch[i, 0], ch[i, 1]), radius[i], fill=False, color="tab:orange", alpha=0.6))
            ax.plot(*prey[i, :2], "o", color="tab:blue", ms=4)
            ax.plot(*ch[i, :2], "^", color="tab:orange", ms=4)
            # Times at the chaser: a prey that brakes stays in a few metres and its labels would pile up.
            ax.annotate(f"{i * rec['dt']:.1f} s", ch[i, :2], textcoords="offset points", xytext=(4, 4),
                        fontsize=8, color="tab:orange")
        ax.plot(*prey[0, :2], "s", color="k", ms=5, label="start")
        f = episode_facts(rec, g)
        ax.set_title(f"{label}: seed {f['seed']}, in view {f['in_view_fraction']:.2f}", fontsize=10)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    fig.suptitle(title + ": footprints (circles) at evenly spaced instants, prey (dots), chaser (triangles)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="scripts/game_escape_plot.py", description=__doc__.split("\n\n")[0])
    p.add_argument("--pair", required=True, help="a shipped pair folder")
    p.add_argument("--chaser", default="paper", help="paper, kalman, orbit (fixed wing) or learned")
    p.add_argument("--episodes", type=positive_int, default=100, help="held-out episodes played")
    p.add_argument("--out", default="docs/figures", help="folder for the .png and .json")
    p.add_argument("--backend", choices=("auto", "numpy", "numba"), default=None)
    args = p.parse_args(argv)
    pair = Path(args.pair)
    try:
        cfg = load_config(pair)
        from train.selfplay import classical_chasers

        if args.chaser not in (*classical_chasers(cfg["airframe"]), LEARNED):
            raise ValueError(f"invalid --chaser {args.chaser!r}: choose from "
                             f"{', '.join((*classical_chasers(cfg['airframe']), LEARNED))}")
        rec = record(pair, args.chaser, args.episodes, args.backend)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    games = pick(rec["in_view_fraction"])
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    stem = out / f"game_escape_{cfg['airframe']}_{cfg['prey_dynamics']}"
    title = f"Learned prey vs {args.chaser} ({cfg['airframe']}, {cfg['prey_dynamics']})"
    plot(rec, games, args.chaser, title, stem.with_suffix(".png"))
    facts = {"pair": pair.as_posix(), "chaser": args.chaser, "episodes": args.episodes,
             "seeds": [rec["seeds"][0], rec["seeds"][-1]], "behaviour": behaviour(rec),
             "plotted": [episode_facts(rec, g) for g in games]}
    stem.with_suffix(".json").write_text(json.dumps(facts, indent=2) + "\n")
    print(json.dumps(facts, indent=2))
    print(f"wrote {stem.with_suffix('.png')} and {stem.with_suffix('.json')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
