"""Evaluate chase policies on the same seeded episodes and report tracking metrics.

Usage::

    python -m baselines.evaluate --env HoverChase-v0 --policy paper naive kalman [RUN_DIR|MODEL.zip ...] \\
        --episodes N --seed S [--env-kwargs key=value ...] [--json out.json]

Episodes. Every policy runs the same ``N`` episodes: episode ``i`` is the registered env (the
``gym.make`` one, with its ``max_episode_steps``) reset with seed ``seeds[i] = S + i``
(:func:`episode_seeds`). They run on the project's vector env, ``UAVChaseVectorEnv`` with
autoreset disabled, in chunks of at most ``chunk_size`` sub-envs; sub-env ``j`` of a chunk is
exactly the single env reset with its seed, so results do not depend on the chunking.

Metrics are defined in :mod:`baselines.metrics`. The JSON (``json.dumps(indent=2,
sort_keys=True)``, floats rounded to 6 decimals, NaN as ``null``) is a deterministic function of
the arguments: the same arguments give byte-identical files. The only non-deterministic number,
env steps per wall-clock second, is printed in the table and kept out of the JSON.

Bad input (unknown policy or env, missing or corrupt run directory, bad env kwarg) exits with
status 2 and one ``error: ...`` line on stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode

import uav_chase_env
from baselines.cli import ArgumentParser, check_output_file, nonnegative_int, one_line_errors, positive_int
from baselines.metrics import EpisodeData, summarize
from baselines.registry import POLICIES, make_policy, parse_assignments, policy_label

DEFAULT_CHUNK = 64


#: Most episodes one evaluation runs: every episode's per-step records are kept (about 25 kB at
#: the 400-step horizon), so a typo such as ``--episodes 10**11`` would otherwise exhaust memory.
MAX_EPISODES = 100_000


def check_episodes(episodes: Any) -> int:
    """``episodes`` as an ``int`` after checking it is an integer in ``[1, MAX_EPISODES]``.

    Raises:
        ValueError: anything else, naming ``episodes``.
    """
    if isinstance(episodes, bool) or not isinstance(episodes, (int, np.integer)) \
            or not 1 <= episodes <= MAX_EPISODES:
        raise ValueError(f"invalid episodes={episodes!r}: must be an integer in [1, {MAX_EPISODES}]")
    return int(episodes)


def episode_seeds(seed: int, episodes: int) -> list[int]:
    """The documented seed list: ``[seed + i for i in range(episodes)]`` (``episodes`` checked by
    :func:`check_episodes`)."""
    return [int(seed) + i for i in range(check_episodes(episodes))]


def resolve_env_id(env: str) -> str:
    """Full registered id of ``env`` (``HoverChase-v0`` or ``uav_chase_env/HoverChase-v0``).

    Raises:
        ValueError: if ``env`` is not one of the project's envs.
    """
    ids = list(uav_chase_env.ENV_IDS)
    for full in ids:
        if env in (full, full.split("/", 1)[1]):
            return full
    short = ", ".join(i.split("/", 1)[1] for i in ids)
    raise ValueError(f"unknown env {env!r}: choose from {short} (optionally prefixed uav_chase_env/)")


def make_eval_env(env_id: str, num_envs: int, env_kwargs: dict[str, Any] | None = None):
    """The registered env's vector env with ``num_envs`` sub-envs and autoreset disabled."""
    return gym.make_vec(
        resolve_env_id(env_id),
        num_envs=num_envs,
        vectorization_mode="vector_entry_point",
        autoreset_mode=AutoresetMode.DISABLED,
        **dict(env_kwargs or {}),
    )


def horizon_steps(env) -> int:
    """Steps of an episode of ``env``: the config's horizon, or ``max_episode_steps`` if shorter."""
    u = env.unwrapped
    k = u.config.n_steps
    return min(k, u.max_episode_steps) if u.max_episode_steps else k


def restart_ended(env, obs: np.ndarray, ended: np.ndarray) -> np.ndarray:
    """The observations after resetting the sub-envs ``ended`` marks, of a vector env whose
    autoreset is disabled (it refuses to step them until then); their new episodes are for the
    caller to ignore, so that the other sub-envs can go on."""
    if ended.any():
        obs, _ = env.reset(options={"reset_mask": ended})
    return obs


def run_episodes(policy: Any, env, seeds: list[int], bar=None) -> tuple[list[EpisodeData], int]:
    """Run one episode per sub-env of ``env`` (``len(seeds)`` of them) with ``policy``.

    Sub-envs that finish are reset (their new episodes are ignored) so the others can go on.

    Returns:
        The finished episodes in seed order and the number of recorded env steps.
    """
    n = env.num_envs
    if len(seeds) != n:
        raise ValueError(f"{len(seeds)} seeds for {n} sub-envs")
    horizon = horizon_steps(env)
    dt = env.unwrapped.config.dt
    obs, _ = env.reset(seed=list(seeds))
    # Each sub-env's own horizon: a replayed track shorter than max_episode_steps ends earlier.
    own_horizon = np.minimum(env.unwrapped.state.ep_len, horizon)
    if hasattr(policy, "reset"):
        policy.reset(n)
    rec = {k: np.zeros((horizon, n)) for k in ("in_fov", "nd", "z", "rew", "d", "prey_speed", "valid")}
    length = np.full(n, horizon, dtype=np.int64)
    terminated = np.zeros(n, dtype=bool)
    done = np.zeros(n, dtype=bool)
    starts = np.ones(n, dtype=bool)
    state = None
    steps = 0
    for k in range(horizon):
        action, state = policy.predict(obs, state=state, episode_start=starts, deterministic=True)
        obs, rew, term, trunc, info = env.step(action)
        live = ~done
        # Visible: in the camera's cone and, with buildings, in line of sight (= in_fov otherwise).
        rec["in_fov"][k] = info.get("visible", info["in_fov"])
        rec["nd"][k] = info["distance"] / info["fov_radius"]
        rec["d"][k] = info["distance"]
        rec["z"][k] = info["chaser_pos"][:, 2]
        rec["prey_speed"][k] = np.hypot(info["prey_vel"][:, 0], info["prey_vel"][:, 1])
        rec["valid"][k] = info["measurement_valid"]
        rec["rew"][k] = rew
        active = int(live.sum())
        steps += active
        ended = live & (term | trunc)
        length[ended] = k + 1
        terminated[ended] = term[ended]
        done |= ended
        starts = ended.copy()
        if bar is not None:
            bar.update(active + int(((horizon - k - 1) * ended).sum()))
        if done.all():
            break
        obs = restart_ended(env, obs, term | trunc)  # recorded or ignored episodes alike
    episodes = []
    for j in range(n):
        L = int(length[j])
        episodes.append(EpisodeData(
            seed=int(seeds[j]),
            in_fov=rec["in_fov"][:L, j].astype(bool),
            norm_distance=rec["nd"][:L, j].copy(),
            altitude=rec["z"][:L, j].copy(),
            reward=rec["rew"][:L, j].copy(),
            terminated=bool(terminated[j]),
            dt=dt,
            horizon=int(own_horizon[j]),
            planar_distance=rec["d"][:L, j].copy(),
            prey_speed=rec["prey_speed"][:L, j].copy(),
            measurement_valid=rec["valid"][:L, j].astype(bool),
        ))
    return episodes, steps


def run_header(full_id: str, env_kwargs: dict[str, Any] | None, episodes: int, seed: int,
               seeds: list[int]) -> dict[str, Any]:
    """The keys every evaluation JSON starts with: what was run, on which seeds."""
    return {"env": full_id, "env_kwargs": _jsonable(env_kwargs), "episodes": int(episodes), "seed": int(seed),
            "seeds": seeds}


def _jsonable(value: Any) -> Any:
    """``value`` with non-finite floats as strings (``"inf"``) and arrays as lists, for JSON."""
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (float, np.floating)):
        return float(value) if np.isfinite(value) else str(float(value))
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    return value


def _unique_labels(specs: list[str]) -> list[str]:
    labels = [policy_label(s) for s in specs]
    seen: set[str] = set()
    for spec, label in zip(specs, labels, strict=True):
        if label in seen:
            raise ValueError(f"policy {spec!r} appears twice (as {label!r})")
        seen.add(label)
    return labels


def evaluate_policies(
    env_id: str,
    policy_specs: list[str],
    episodes: int,
    seed: int,
    env_kwargs: dict[str, Any] | None = None,
    progress: bool = True,
    chunk_size: int = DEFAULT_CHUNK,
    timing: dict[str, float] | None = None,
) -> dict[str, Any]:
    """Run every policy on the same ``episodes`` seeded episodes and summarise them.

    Args:
        env_id: ``HoverChase-v0`` / ``FixedWingChase-v0`` (with or without ``uav_chase_env/``).
        policy_specs: controller names or SB3 run directories (see :mod:`baselines.registry`).
        episodes: number of episodes N (>= 1).
        seed: base seed S; episode i uses seed S + i.
        env_kwargs: keyword arguments of the env (``ChaseConfig`` fields).
        progress: show a tqdm progress bar on stderr (when it is a terminal).
        chunk_size: most sub-envs run at once.
        timing: if given, filled with ``{label: env steps per second}`` (kept out of the result
            because it is not deterministic).

    Returns:
        ``{"env", "env_kwargs", "episodes", "seed", "seeds", "policies": {label: summary}}``
        with the summaries of :func:`baselines.metrics.summarize`; JSON-serialisable
        (``env_kwargs`` echoed with non-finite floats as strings, e.g. ``"inf"``).

    Raises:
        ValueError: bad env id, env kwargs, policy spec or counts.
    """
    full_id = resolve_env_id(env_id)
    env_kwargs = dict(env_kwargs or {})
    results: dict[str, Any] = {}
    for label, eps, rate in policy_episodes(full_id, policy_specs, episodes, seed, env_kwargs, progress,
                                            chunk_size):
        if timing is not None:
            timing[label] = rate
        results[label] = summarize(eps)
    return {**run_header(full_id, env_kwargs, episodes, seed, episode_seeds(seed, episodes)),
            "policies": results}


def policy_episodes(env_id: str, policy_specs: list[str], episodes: int, seed: int,
                    env_kwargs: dict[str, Any] | None = None, progress: bool = False,
                    chunk_size: int = DEFAULT_CHUNK):
    """Yield ``(label, episodes, env steps per second)`` for every policy in turn: the
    :class:`EpisodeData` of the same seeded episodes (see :func:`evaluate_policies`, whose
    arguments these are)."""
    full_id = resolve_env_id(env_id)
    check_episodes(episodes)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, (int, np.integer)) or chunk_size < 1:
        raise ValueError(f"invalid chunk_size={chunk_size!r}: must be an integer >= 1")
    if not policy_specs:
        raise ValueError("no policy given")
    labels = _unique_labels(list(policy_specs))
    env_kwargs = dict(env_kwargs or {})
    seeds = episode_seeds(seed, episodes)
    chunks = [seeds[i : i + chunk_size] for i in range(0, len(seeds), chunk_size)]
    envs: dict[int, Any] = {}

    def env_for(n: int):
        if n not in envs:
            envs[n] = make_eval_env(full_id, n, env_kwargs)
        return envs[n]

    try:
        first = env_for(len(chunks[0]))
        horizon = horizon_steps(first)
        policies = [make_policy(spec, first) for spec in policy_specs]
        for label, policy in zip(labels, policies, strict=True):
            bar = _progress_bar(label, episodes * horizon) if progress else None
            eps: list[EpisodeData] = []
            steps, t0 = 0, time.perf_counter()
            try:
                for chunk in chunks:
                    got, s = run_episodes(policy, env_for(len(chunk)), chunk, bar)
                    eps.extend(got)
                    steps += s
            finally:
                if bar is not None:
                    bar.close()
            yield label, eps, steps / max(time.perf_counter() - t0, 1e-9)
    finally:
        for e in envs.values():
            e.close()


def _progress_bar(label: str, total: int):
    try:
        from tqdm import tqdm
    except ImportError:  # the bar is a convenience; evaluation works without it
        return None
    return tqdm(total=total, desc=label, unit="step", file=sys.stderr, disable=None, leave=False)


def to_json(result: dict[str, Any]) -> str:
    """The canonical JSON text of an evaluation result."""
    return json.dumps(result, indent=2, sort_keys=True, allow_nan=False) + "\n"


def format_table(result: dict[str, Any], timing: dict[str, float] | None = None) -> str:
    """A plain-text table of the aggregate metrics, one row per policy."""
    def f(x, spec):
        return "-" if x is None else format(x, spec)

    def with_ci(x, ci, spec):
        return f(x, spec) + ("" if ci is None else f" [{ci[0]:{spec}}, {ci[1]:{spec}}]")

    head = ["policy", "in-view (95% CI)", "in-view/horizon (95% CI)", "mean d/r", "p95 d/r",
            "mean d [m] (95% CI)", "loss", "time to loss [s] (95% CI)", "reacq [s]", "mean z",
            "max z", "return", "steps/s"]
    rows = []
    for label, m in result["policies"].items():
        rate = None if timing is None else timing.get(label)
        rows.append([label, with_ci(m["in_view_fraction"], m["in_view_ci95"], ".3f"),
                     with_ci(m["in_view_horizon_fraction"], m["in_view_horizon_ci95"], ".3f"),
                     f(m["mean_norm_distance"], ".3f"), f(m["p95_norm_distance"], ".3f"),
                     with_ci(m["mean_planar_distance"], m["planar_distance_ci95"], ".2f"),
                     f(m["loss_rate"], ".3f"),
                     with_ci(m["mean_time_to_loss"], m["time_to_loss_ci95"], ".1f"),
                     f(m["mean_reacquisition_time"], ".2f"),
                     f(m["mean_altitude"], ".2f"), f(m["max_altitude"], ".2f"),
                     f(m["mean_return"], ".1f"), f(rate, ".0f")])
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = ["  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths,
             strict=True))) for r in [head, *rows]]
    title = (f"{result['env']}  episodes={result['episodes']}  seeds={result['seed']}.."
             f"{result['seed'] + result['episodes'] - 1}"
             + (f"  env_kwargs={result['env_kwargs']}" if result["env_kwargs"] else ""))
    return "\n".join([title, lines[0], "-" * len(lines[0]), *lines[1:]])


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        prog="python -m baselines.evaluate",
        description="Evaluate chase policies on the same seeded episodes (seed list S, S+1, ...).",
    )
    p.add_argument("--env", required=True,
                   help="HoverChase-v0 or FixedWingChase-v0 (the uav_chase_env/ prefix is optional)")
    p.add_argument("--policy", nargs="+", required=True, metavar="SPEC",
                   help=f"controllers ({', '.join(POLICIES)}; NAME:key=value,... for options) "
                        "and/or trained agents: train.train run directories, rl-baselines3-zoo run "
                        "folders, model zips")
    p.add_argument("--episodes", type=positive_int, default=20, help="episodes per policy (default 20)")
    p.add_argument("--seed", type=nonnegative_int, default=0,
                   help="base seed S: episode i uses seed S+i (default 0)")
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE",
                   help="env configuration fields, values parsed as YAML (0.5, true, [1, 2])")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON to PATH")
    p.add_argument("--chunk-size", type=positive_int, default=DEFAULT_CHUNK,
                   help=f"sub-envs run at once (default {DEFAULT_CHUNK}; does not change results)")
    p.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)

    def run() -> int:
        env_kwargs = parse_assignments(args.env_kwargs, "--env-kwargs entry")
        check_episodes(args.episodes)
        if args.json:  # before the episodes, so that a typo in the path never throws them away
            check_output_file(args.json, "--json")
        timing: dict[str, float] = {}
        result = evaluate_policies(
            args.env, args.policy, args.episodes, args.seed, env_kwargs,
            progress=not args.no_progress, chunk_size=args.chunk_size, timing=timing,
        )
        text = to_json(result)
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                fh.write(text)
        print(format_table(result, timing))
        return 0

    return one_line_errors(run, (ValueError, TypeError, OSError, gym.error.Error))


if __name__ == "__main__":
    sys.exit(main())
