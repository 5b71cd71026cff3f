"""Reference bounds on the achievable in-view time: a clairvoyant plan and a reachability bound.

Usage::

    python -m baselines.bounds --env FixedWingChase-v0 --episodes N --seed S \\
        [--env-kwargs key=value ...] [--plan-seconds 20] [--replan-seconds 0.5] [--json PATH]

``--plan-seconds`` is at most the episode's horizon (or the default 20 s if that is longer).

Neither number is a policy's score; both use ground truth no policy has.

* ``bound`` (the **oracle reference**): the episodes of :class:`baselines.oracle.OraclePlanner`,
  a receding-horizon planner that knows the prey's whole future track, run through the real env
  (:func:`baselines.evaluate.run_episodes`, the same seeds ``S + i`` and metrics as
  ``baselines.evaluate``, so its summary has the same keys). The planner runs once per
  :data:`VARIANTS` entry (its switch times); per episode the run with the most in-view steps
  (then the lowest mean d/r, then the first) is kept: a receding-horizon search is greedy, so
  which candidate family does best differs from episode to episode, and every run is a
  feasible trajectory. So the kept in-view time is a **lower** bound on the clairvoyant
  optimum; it is an upper reference for a causal policy only as far as the planner is good (a
  policy can beat it on an episode where the planner's finite horizon or candidate family
  misses a better plan).
* ``reachability`` (a **provable upper** bound on the in-view horizon fraction): step ``k`` of an
  episode is counted when a viewing position is not excluded by the envelope alone
  (:func:`reachable_in_view`). No chaser, clairvoyant or not, can have more in-view steps. It
  ignores the coupling between steps, so it is loose.

The oracle's episodes always run on the NumPy backend (``backend`` and ``threads`` in the env
kwargs are overridden): the planner rolls out the NumPy column functions, and the bound is a
property of the model, not of the backend that steps it.

Sensing noise, dropouts and FOV gating do not enter either number: with the same seeds the prey
tracks, the initial states and the wind are the same in those settings. The delay does, but
only through the pre-roll: a longer delay starts the prey later on its route.

Bad input exits with status 2 and one ``error: ...`` line on stderr.
"""

from __future__ import annotations

import argparse
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np

from baselines.cli import ArgumentParser, check_output_file, one_line_errors, positive_int
from baselines.evaluate import (
    DEFAULT_CHUNK,
    episode_seeds,
    format_table,
    horizon_steps,
    make_eval_env,
    resolve_env_id,
    run_episodes,
    run_header,
    to_json,
)
from baselines.metrics import EpisodeData, clean, summarize
from baselines.oracle import DEFAULT_PLAN_SECONDS, DEFAULT_REPLAN_SECONDS, OraclePlanner
from uav_chase_env.core import sim

#: Name of the oracle's row in tables and JSON.
BOUND_LABEL = "bound"

#: Switch times [s] of the planner runs whose best episode is kept (see the module docstring).
VARIANTS: tuple[tuple[float, ...], ...] = ((2.0, 6.0), (1.0, 3.0), (3.0, 8.0))


def reachable_in_view(env: Any) -> np.ndarray:
    """Which steps of the env's current episodes a viewing position is reachable at.

    Necessary conditions, from the state right after reset, for step ``k`` (1-based) to have the
    prey in view; each comes from the envelope the chaser models share (``core.chaser``), so a
    step failing one is out of view whatever the chaser does:

    * planar: the position after ``k`` steps is ``p_0 + dt (v_0 + ... + v_{k-1}) + drift_k``
      (``drift_k``: the wind's displacement). ``|v_i| <= speed_max`` and the velocity changes by
      at most ``dt a`` a step (``a = accel_max`` for the hover chaser, whose acceleration is
      bounded in 3-D and whose speed clip is a projection; ``2 accel_max`` for the fixed wing:
      ``accel_max`` along the path plus the coordinated-turn limit across it), so the position
      lies in the disc around ``p_0 + drift_k + dt v_0`` of radius ``dt (k - 1) speed_max`` and
      in the disc around ``p_0 + drift_k + k dt v_0`` of radius ``dt^2 a k (k - 1) / 2``;
    * altitude: ``z_k <= z_0 + dt sum_{i<k} min(climb_rate_max, i dt accel_max)`` (the reset
      vertical speed is 0), within the band, so the footprint radius is at most
      ``z_k tan(alpha/2)``;

    and step ``k`` counts when the prey is within that radius of both discs.

    Args:
        env: a project vector env right after ``reset`` (NumPy backend).

    Returns:
        ``(N, K)`` bool, column ``k - 1`` for step ``k``; steps beyond a sub-env's horizon False.
    """
    u = env.unwrapped
    s, m = u.state, sim.Model(u.config)
    p, dt, K = m.params, m.dt, m.K
    k = np.arange(1, K + 1, dtype=np.float64)  # (K,)
    a_step = p.a_max * (2.0 if m.fixed_wing else 1.0)
    p0 = s.chaser_pos[:, None, :2]
    v0 = s.chaser_vel[:, None, :2]
    if s.wind is not None:  # wind of step i moves the chaser by dt * wind_i
        drift = dt * np.cumsum(s.wind[:, :K], axis=1)
    else:
        drift = np.zeros((s.n, K, 2))
    base = p0 + drift
    c1, r1 = base + dt * v0, dt * (k - 1) * p.v_max
    c2, r2 = base + (k * dt)[None, :, None] * v0, dt * dt * a_step * k * (k - 1) / 2
    vz = np.minimum(p.climb_max, np.arange(K) * dt * p.a_max)  # vz_i bound, vz_0 = 0
    z = np.clip(s.chaser_pos[:, 2:3] + dt * np.cumsum(vz)[None, :], p.z_lo, p.z_hi)
    r_fov = z * m.tan
    tracks = np.stack([sim.full_track(s, m, i)[m.P + 1 : m.P + K + 1] for i in range(s.n)])

    def gap(center, radius):  # distance of the prey from the disc [m]
        return np.maximum(np.hypot(*np.moveaxis(tracks - center, -1, 0)) - radius, 0.0)

    ok = (gap(c1, r1) <= r_fov) & (gap(c2, r2) <= r_fov)
    return ok & (k[None, :] <= s.ep_len[:, None])


def _run_kwargs(env_kwargs: dict[str, Any] | None) -> dict[str, Any]:
    """The env kwargs the oracle's episodes run with: the NumPy backend, whose column functions
    the planner rolls out (``threads`` means nothing there)."""
    run_kwargs = {k: v for k, v in (env_kwargs or {}).items() if k != "threads"}
    run_kwargs["backend"] = "numpy"
    return run_kwargs


def check_oracle_setting(env_id: str, env_kwargs: dict[str, Any] | None = None,
                         plan_seconds: float = DEFAULT_PLAN_SECONDS) -> None:
    """Refuse, before any episode runs, a setting the planner cannot fly.

    The planner (:class:`baselines.oracle.OraclePlanner`) plans the 3-entry waypoint action with
    the nadir footprint as its in-view test, so it cannot point a gimbal (whose action has 5
    entries). A rollout longer than the episode scores nothing past its end but costs memory in
    proportion (``--plan-seconds 1e9`` would ask for tens of GiB), so ``plan_seconds`` is at most
    the episode's horizon, or the default :data:`~baselines.oracle.DEFAULT_PLAN_SECONDS` when that
    is longer (the default always runs, also on a short episode).

    Raises:
        ValueError: bad env id or env kwargs, ``camera="gimbal"``, or ``plan_seconds`` not a
            number in ``(0, horizon]``.
    """
    env = make_eval_env(resolve_env_id(env_id), 1, _run_kwargs(env_kwargs))
    try:
        cfg, steps = env.unwrapped.config, horizon_steps(env)
    finally:
        env.close()
    if cfg.camera == "gimbal":
        raise ValueError("camera='gimbal' is not supported by the oracle: the clairvoyant planner "
                         "(baselines.oracle) steers the waypoint of the nadir or body camera only and "
                         "cannot point a gimbal; use camera=nadir or camera=body")
    horizon = steps * cfg.dt
    cap = max(horizon, DEFAULT_PLAN_SECONDS)
    if isinstance(plan_seconds, bool) or not isinstance(plan_seconds, (int, float)) \
            or not 0 < plan_seconds <= cap:
        raise ValueError(f"invalid plan_seconds={plan_seconds!r} (--plan-seconds): must be > 0 and at "
                         f"most {cap:g} s, the longer of the episode's horizon ({horizon:g} s; a "
                         f"rollout scores nothing past it) and the default {DEFAULT_PLAN_SECONDS:g} s")


def oracle_bound(
    env_id: str,
    episodes: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    plan_seconds: float = DEFAULT_PLAN_SECONDS,
    replan_seconds: float = DEFAULT_REPLAN_SECONDS,
    chunk_size: int = DEFAULT_CHUNK,
    variants: tuple[tuple[float, ...], ...] = VARIANTS,
) -> dict[str, Any]:
    """The oracle reference and the reachability bound on ``episodes`` seeded episodes.

    Args:
        env_id: ``HoverChase-v0`` / ``FixedWingChase-v0`` (with or without ``uav_chase_env/``).
        episodes: number of episodes N (>= 1); episode i uses seed ``seed + i``.
        seed: base seed S.
        env_kwargs: env configuration fields, as for ``baselines.evaluate``.
        plan_seconds: the planner's rollout length [s].
        replan_seconds: time between the planner's replans [s].
        chunk_size: most sub-envs run at once (does not change the results).
        variants: the switch times [s] of each planner run (at least one run).

    Returns:
        ``{"env", "env_kwargs", "episodes", "seed", "seeds", "planner", "bound", "reachability"}``:
        ``bound`` is a :func:`baselines.metrics.summarize` summary (the keys of a policy in
        ``baselines.evaluate``'s JSON, per-episode rows included); ``reachability`` holds the
        upper bound ``in_view_horizon_fraction`` (mean) and its per-episode values;
        ``planner`` its settings and ``chosen_variant``, per episode the index of the kept run.

    Raises:
        ValueError: bad env id, env kwargs, counts, or a setting the oracle cannot plan in.
    """
    full_id = resolve_env_id(env_id)
    env_kwargs = dict(env_kwargs or {})
    seeds = episode_seeds(seed, episodes)
    eps, chosen, reach_rows, planners = oracle_episodes(full_id, episodes, seed, env_kwargs, plan_seconds,
                                                        replan_seconds, chunk_size, variants)
    fractions = [r["in_view_horizon_fraction"] for r in reach_rows]
    return {
        **run_header(full_id, env_kwargs, episodes, seed, seeds),
        "planner": {"plan_seconds": float(plan_seconds), "plan_steps": planners[0].plan_steps,
                    "replan_seconds": float(replan_seconds), "replan_steps": planners[0].replan_steps,
                    "variants": [list(pl.switch_seconds) for pl in planners],
                    "candidates": [pl.n_candidates for pl in planners], "chosen_variant": chosen},
        "bound": summarize(eps),
        "reachability": {"in_view_horizon_fraction": clean(np.mean(fractions)), "episodes": reach_rows},
    }


def oracle_episodes(
    env_id: str,
    episodes: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    plan_seconds: float = DEFAULT_PLAN_SECONDS,
    replan_seconds: float = DEFAULT_REPLAN_SECONDS,
    chunk_size: int = DEFAULT_CHUNK,
    variants: tuple[tuple[float, ...], ...] = VARIANTS,
) -> tuple[list[EpisodeData], list[int], list[dict[str, Any]], list[OraclePlanner]]:
    """The oracle's kept episodes (in seed order), the index of the kept run per episode, the
    reachability rows and the last chunk's planners (arguments as for :func:`oracle_bound`)."""
    full_id = resolve_env_id(env_id)
    for name, v in (("episodes", episodes), ("chunk_size", chunk_size)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"invalid {name}={v!r}: must be an integer >= 1")
    if not variants:
        raise ValueError("invalid variants=(): at least one planner run is needed")
    check_oracle_setting(full_id, env_kwargs, plan_seconds)
    # The planner's rollouts are the NumPy column functions: step the episodes with them too.
    run_kwargs = _run_kwargs(env_kwargs)
    seeds = episode_seeds(seed, episodes)
    eps: list[EpisodeData] = []
    chosen: list[int] = []
    reach_rows: list[dict[str, Any]] = []
    planners: list[OraclePlanner] = []
    for start in range(0, len(seeds), chunk_size):
        chunk = seeds[start : start + chunk_size]
        env = make_eval_env(full_id, len(chunk), run_kwargs)
        try:
            planners = [OraclePlanner(env, plan_seconds, replan_seconds, sw) for sw in variants]
            env.reset(seed=list(chunk))
            reach = reachable_in_view(env)
            horizon = np.minimum(env.unwrapped.state.ep_len, reach.shape[1])
            runs = [run_episodes(pl, env, list(chunk))[0] for pl in planners]
        finally:
            env.close()
        for j in range(len(chunk)):
            # Most in-view steps, then the lowest mean d/r, then the first run.
            best = min(range(len(runs)), key=lambda v: (-int(np.count_nonzero(runs[v][j].in_fov)),
                                                        float(np.mean(runs[v][j].norm_distance)), v))
            eps.append(runs[best][j])
            chosen.append(best)
        for j, sd in enumerate(chunk):
            reach_rows.append({"seed": int(sd), "in_view_horizon_fraction":
                               clean(reach[j].sum() / max(int(horizon[j]), 1))})
    return eps, chosen, reach_rows, planners


def format_bounds(result: dict[str, Any]) -> str:
    """The table of the oracle's episodes (``baselines.evaluate``'s layout) and the upper bound."""
    table = format_table({**result, "policies": {BOUND_LABEL: result["bound"]}})
    up = result["reachability"]["in_view_horizon_fraction"]
    pl = result["planner"]
    return (f"{table}\nreachability upper bound on in-view/horizon: {up:.3f}"
            f"  (planner: best of {len(pl['variants'])} runs with switch times {pl['variants']} s, "
            f"{'/'.join(map(str, pl['candidates']))} candidate plans, {pl['plan_seconds']:g} s "
            f"rollouts, replanned every {pl['replan_seconds']:g} s)")


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="python -m baselines.bounds",
        description="Oracle reference (clairvoyant plan) and reachability upper bound of the "
                    "in-view time on seeded episodes (seed list S, S+1, ...).",
    )
    p.add_argument("--env", required=True,
                   help="HoverChase-v0 or FixedWingChase-v0 (the uav_chase_env/ prefix is optional)")
    p.add_argument("--episodes", type=positive_int, default=20, help="episodes (default 20)")
    p.add_argument("--seed", type=int, default=0, help="base seed S: episode i uses seed S+i (default 0)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env configuration fields, values parsed as YAML (0.5, true, [1, 2])")
    p.add_argument("--plan-seconds", type=float, default=DEFAULT_PLAN_SECONDS,
                   help=f"the planner's rollout length [s] (default {DEFAULT_PLAN_SECONDS:g})")
    p.add_argument("--replan-seconds", type=float, default=DEFAULT_REPLAN_SECONDS,
                   help=f"time between replans [s] (default {DEFAULT_REPLAN_SECONDS:g})")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON to PATH")
    p.add_argument("--chunk-size", type=positive_int, default=DEFAULT_CHUNK,
                   help=f"sub-envs run at once (default {DEFAULT_CHUNK}; does not change results)")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from baselines.registry import parse_assignments

    def run() -> int:
        env_kwargs = parse_assignments(args.env_kwargs, "--env-kwargs entry")
        if args.json:
            check_output_file(args.json, "--json")
        t0 = time.perf_counter()
        result = oracle_bound(args.env, args.episodes, args.seed, env_kwargs,
                              plan_seconds=args.plan_seconds, replan_seconds=args.replan_seconds,
                              chunk_size=args.chunk_size)
        wall = time.perf_counter() - t0
        text = to_json(result)
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                fh.write(text)
        print(format_bounds(result))
        print(f"wall time: {wall:.1f} s", file=sys.stderr)
        return 0

    return one_line_errors(run, (ValueError, TypeError, OSError, gym.error.Error))


if __name__ == "__main__":
    sys.exit(main())
