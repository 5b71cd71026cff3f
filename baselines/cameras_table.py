"""Cameras study: the classical policies and the shipped learned agents per camera x occlusion.

Usage::

    python -m baselines.cameras_table --out docs/results [--episodes 20] [--seed 1000]
        [--agents train/pretrained]

For each chaser, every camera (``nadir``, ``body``, ``gimbal``) x occlusion (off, on: buildings
in the road grid's blocks, ``building_height_range`` at its default) x policy (paper, kalman and
naive; orbit and standoff for the fixed wing) runs the same ``--episodes`` seeded episodes (seeds
``seed .. seed + episodes - 1``, held out from the training seeds) through
:func:`baselines.evaluate.evaluate_policies`, with the registered env's defaults otherwise (paper
road-grid scenario, ``lost_time`` = 3 s). With the gimbal every policy points it at its predicted
prey (``baselines.policies.base.pointing_action``); the body camera is not compensated (the
policies fly as they would with the nadir camera). The metrics count *visible* steps (in the
camera's cone and, with buildings, in line of sight; ``baselines.metrics``).

Each cell also evaluates, on the same seeds, every learned agent of ``--agents`` (the shipped
agents of ``train/pretrained/`` by default) that was trained on that cell's env
(:func:`baselines.learned_agents.agents_for`: its env id, and a training setting equal to the
cell's camera and occlusion with every other field at the registered env's default, reward
weights and ``lost_time`` aside). An agent is never evaluated on an env it was not trained for.

Writes ``cameras_<env>.json`` (every cell's full evaluation) and ``cameras_<env>.md`` (a table
of visible fraction, loss rate and mean d/r per cell) into ``--out``.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any

from baselines.cli import ArgumentParser, nonnegative_int, positive_int
from baselines.evaluate import evaluate_policies
from baselines.learned_agents import PRETRAINED, ShippedAgent, agents_for, shipped_agents
from baselines.registry import policy_label

CAMERAS = ("nadir", "body", "gimbal")
OCCLUSION = (False, True)
CHASERS = {
    "HoverChase-v0": ("paper", "kalman", "naive"),
    "FixedWingChase-v0": ("paper", "kalman", "naive", "orbit", "standoff"),
}
METRICS = (("in_view_fraction", "visible", ".2f"), ("loss_rate", "loss", ".2f"),
           ("mean_norm_distance", "mean d/r", ".2f"))


def _shown_path(path) -> str:
    """``path`` relative to the repository when it is inside it (as the JSON records it)."""
    root = PRETRAINED.parents[1]
    try:
        return str(path.resolve().relative_to(root))
    except ValueError:
        return str(path)


def run_study(env: str, episodes: int, seed: int, progress: bool = False,
              policies: tuple[str, ...] | None = None,
              agents: list[ShippedAgent] | None = None) -> dict[str, Any]:
    """Every camera x occlusion cell of ``env``.

    Args:
        env: a key of :data:`CHASERS`.
        episodes: episodes per cell (seeds ``seed .. seed + episodes - 1``).
        seed: base seed.
        progress: show progress bars.
        policies: classical controllers (default ``CHASERS[env]``).
        agents: learned agents to consider (default :func:`shipped_agents`); each cell evaluates
            those trained on it.

    Returns:
        ``{"env", "episodes", "seed", "policies", "agents", "cells": [...]}``: ``policies`` the
        classical names, ``agents`` ``{label: folder}`` of the learned agents evaluated anywhere,
        each cell ``{"camera", "occlusion", "learned", "result"}`` with ``learned`` the labels of
        its learned agents and ``result`` from ``evaluate_policies`` (classical and learned).

    Raises:
        ValueError: unknown ``env``, or an unreadable agent folder.
    """
    if env not in CHASERS:
        raise ValueError(f"unknown env {env!r}: choose from {', '.join(CHASERS)}")
    names = list(policies or CHASERS[env])
    pool = shipped_agents() if agents is None else list(agents)
    cells, shown = [], {}
    for camera in CAMERAS:
        for occlusion in OCCLUSION:
            kwargs = {"camera": camera, "occlusion": occlusion}
            trained = agents_for(env, kwargs, pool)
            learned = [str(a.path) for a in trained]
            labels = [policy_label(p) for p in learned]
            shown.update((label, _shown_path(a.path)) for label, a in zip(labels, trained, strict=True))
            result = evaluate_policies(env, names + learned, episodes, seed, kwargs, progress=progress)
            cells.append({"camera": camera, "occlusion": occlusion, "learned": labels, "result": result})
    return {"env": env, "episodes": int(episodes), "seed": int(seed), "policies": names,
            "agents": shown, "cells": cells}


def to_markdown(study: dict[str, Any]) -> str:
    """One table: a row per (camera, occlusion, policy), the metrics as columns; a cell's learned
    agents follow its classical policies."""
    head = ["camera", "buildings", "policy"] + [label for _, label, _ in METRICS]
    lines = [f"### {study['env']}: cameras x occlusion ({study['episodes']} episodes, seeds "
             f"{study['seed']}..{study['seed'] + study['episodes'] - 1})", "",
             "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for cell in study["cells"]:
        for name in study["policies"] + cell.get("learned", []):
            m = cell["result"]["policies"][name]
            vals = ["-" if m[key] is None else format(m[key], spec) for key, _, spec in METRICS]
            row = [cell["camera"], "on" if cell["occlusion"] else "off", name, *vals]
            lines.append("| " + " | ".join(row) + " |")
    return "\n".join(lines) + "\n"


def lookup(study: dict[str, Any], camera: str, occlusion: bool, policy: str) -> dict[str, Any]:
    """The summary of ``policy`` in the cell (``camera``, ``occlusion``)."""
    for cell in study["cells"]:
        if cell["camera"] == camera and cell["occlusion"] == occlusion:
            return cell["result"]["policies"][policy]
    raise KeyError((camera, occlusion))


def build_parser() -> ArgumentParser:
    p = ArgumentParser(prog="python -m baselines.cameras_table", description=__doc__.splitlines()[0])
    p.add_argument("--out", required=True, help="directory for cameras_<env>.md / .json")
    p.add_argument("--env", nargs="+", default=list(CHASERS), choices=list(CHASERS),
                   help="chasers to run (default both)")
    p.add_argument("--episodes", type=positive_int, default=20, help="episodes per cell (default 20)")
    p.add_argument("--seed", type=nonnegative_int, default=1000,
                   help="base seed S: episode i uses seed S+i (default 1000, held out)")
    p.add_argument("--agents", default=str(PRETRAINED), metavar="DIR",
                   help="folder of learned agents: each cell evaluates those trained on it "
                        "(default: the shipped agents, train/pretrained)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bars")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        if not os.path.isdir(args.agents):
            raise ValueError(f"--agents {args.agents}: no such folder")
        agents = shipped_agents(args.agents)
        os.makedirs(args.out, exist_ok=True)
        for env in args.env:
            study = run_study(env, args.episodes, args.seed, progress=not args.no_progress,
                              agents=agents)
            base = os.path.join(args.out, f"cameras_{env}")
            with open(base + ".json", "w", encoding="utf-8") as fh:
                json.dump(study, fh, indent=2, sort_keys=True, allow_nan=False)
                fh.write("\n")
            text = to_markdown(study)
            with open(base + ".md", "w", encoding="utf-8") as fh:
                fh.write(text)
            print(text)
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except (ValueError, OSError) as exc:
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
