"""How far from the prey each policy flies with a steerable camera: the horizontal chaser-prey
range and the camera's tilt from nadir, per policy, on the cameras table's held-out seeds.

    PYTHONPATH=. python scripts/camera_range.py [--env FixedWingChase-v0] [--env-kwargs camera=gimbal]
        [--policy standoff train/pretrained/FixedWingChase-v0-gimbal ...] [--episodes 20] [--seed 1000]

The cameras table's ``mean d`` is the prey's distance from the camera's axis, which stays small
for a camera that looks at the prey from far away; this script reports the range itself. Means
are over every step of every episode up to its end (a loss of track ends it). Prints a markdown
table.
"""

from __future__ import annotations

import sys

import numpy as np

from baselines.cli import ArgumentParser, nonnegative_int, positive_int
from baselines.evaluate import make_eval_env, restart_ended
from baselines.registry import make_policy, parse_assignments, policy_label


def ranges(env_id: str, env_kwargs: dict, spec: str, episodes: int, seed: int) -> dict[str, float]:
    """Mean horizontal range [m] and mean camera tilt from nadir [deg] of ``spec`` over
    ``episodes`` episodes (seeds ``seed ..``), each counted until it ends."""
    env = make_eval_env(env_id, episodes, env_kwargs)
    policy = make_policy(spec, env)
    if hasattr(policy, "reset"):
        policy.reset(episodes)
    obs, _ = env.reset(seed=[seed + i for i in range(episodes)])
    live = np.ones(episodes, dtype=bool)
    starts = np.ones(episodes, dtype=bool)
    state, rng, tilt = None, [], []
    while live.any():
        action, state = policy.predict(obs, state=state, episode_start=starts, deterministic=True)
        obs, _, term, trunc, info = env.step(action)
        starts[:] = False
        rel = np.asarray(info["chaser_pos"])[:, :2] - np.asarray(info["prey_pos"])[:, :2]
        rng.append(np.hypot(rel[:, 0], rel[:, 1])[live])
        tilt.append(np.degrees(np.arccos(np.clip(-np.asarray(info["camera_dir"])[:, 2], -1, 1)))[live])
        live &= ~(term | trunc)
        if live.any():
            obs = restart_ended(env, obs, term | trunc)
    env.close()
    return {"range_m": float(np.mean(np.concatenate(rng))), "tilt_deg": float(np.mean(np.concatenate(tilt)))}


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="scripts/camera_range.py", description=__doc__.splitlines()[0])
    p.add_argument("--env", default="FixedWingChase-v0")
    p.add_argument("--env-kwargs", nargs="*", default=["camera=gimbal"], metavar="KEY=VALUE")
    p.add_argument("--policy", nargs="+", default=["paper", "kalman", "naive", "orbit", "standoff",
                                                   "train/pretrained/FixedWingChase-v0-gimbal",
                                                   "train/pretrained/FixedWingChase-v0-gimbal-residual-standoff"])
    p.add_argument("--episodes", type=positive_int, default=20)
    p.add_argument("--seed", type=nonnegative_int, default=1000)
    args = p.parse_args(argv)
    try:
        kwargs = parse_assignments(args.env_kwargs, "env kwarg")
        rows = [(policy_label(s), ranges(args.env, kwargs, s, args.episodes, args.seed)) for s in args.policy]
    except ValueError as exc:
        print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    print(f"{args.env} {kwargs}, seeds {args.seed}..{args.seed + args.episodes - 1}\n")
    print("| policy | mean horizontal range [m] | mean camera tilt [deg] |\n|---|---|---|")
    for label, r in rows:
        print(f"| {label} | {r['range_m']:.0f} | {r['tilt_deg']:.0f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
