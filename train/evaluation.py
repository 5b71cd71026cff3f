"""Evaluation of policies on fixed seeds: the EvalCallback reference line and ``eval.json``.

The metrics and seeding are those of ``baselines.evaluate`` when that package is importable
(:func:`evaluate_with_baselines`); :func:`evaluate_on_seeds` is a small self-contained batched
evaluator (episode ``j`` is a fresh env seeded ``seeds[j]``) used when it is not, and by tests.
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode

from baselines.evaluate import restart_ended
from train.common import airframe_of
from uav_chase_env import MAX_EPISODE_STEPS, UAVChaseVectorEnv


def evaluate_on_seeds(policy, env_id: str, env_kwargs: dict[str, Any],
                      seeds: Sequence[int]) -> dict[str, Any]:
    """Run ``policy`` for one episode per seed (all batched) and summarise.

    Args:
        policy: an object with SB3-style ``predict``, or a ``baselines`` policy spec (``"paper"``,
            a run folder, ...) built for the evaluation env.

    Returns:
        ``{"in_view_fraction", "mean_norm_distance", "mean_distance", "loss_rate", "mean_return",
        "mean_altitude", "episodes": [{"seed", "return", "length", "in_view_fraction", "mean_norm_distance",
        "lost"}]}``; the metrics are defined as in ``baselines.metrics`` (in-view fraction: the
        fraction of the episode's steps in view, so read it together with the loss rate).
    """
    n = len(seeds)
    env = UAVChaseVectorEnv(n, autoreset_mode=AutoresetMode.DISABLED, max_episode_steps=MAX_EPISODE_STEPS,
                            airframe=airframe_of(env_id), **env_kwargs)
    if isinstance(policy, str):
        from baselines.registry import make_policy

        policy = make_policy(policy, env)
    obs, _ = env.reset(seed=[int(s) for s in seeds])
    if hasattr(policy, "reset"):
        policy.reset(n)
    alive = np.ones(n, dtype=bool)
    ret, length, in_view, nd_sum, alt_sum, d_sum = (np.zeros(n) for _ in range(6))
    lost = np.zeros(n, dtype=bool)
    state, start = None, np.ones(n, dtype=bool)
    while alive.any():
        action, state = policy.predict(obs, state=state, episode_start=start, deterministic=True)
        start[:] = False
        obs, rew, term, trunc, info = env.step(np.asarray(action, dtype=np.float32).reshape(n, 3))
        ret += np.where(alive, rew, 0.0)
        length += alive
        in_view += alive & info["in_fov"]
        nd_sum += np.where(alive, info["distance"] / info["fov_radius"], 0.0)
        alt_sum += np.where(alive, info["chaser_pos"][:, 2], 0.0)
        d_sum += np.where(alive, info["distance"], 0.0)
        lost |= alive & term
        alive &= ~(term | trunc)
        if alive.any():
            obs = restart_ended(env, obs, term | trunc)
    env.close()
    frac = in_view / np.maximum(length, 1)
    nd = nd_sum / np.maximum(length, 1)
    episodes = [
        {"seed": int(s), "return": float(ret[j]), "length": int(length[j]),
         "in_view_fraction": float(frac[j]),
         "mean_norm_distance": float(nd[j]), "lost": bool(lost[j])}
        for j, s in enumerate(seeds)
    ]
    return {
        "in_view_fraction": float(frac.mean()),
        "mean_norm_distance": float(nd.mean()),
        "mean_distance": float((d_sum / np.maximum(length, 1)).mean()),
        "loss_rate": float(lost.mean()),
        "mean_return": float(ret.mean()),
        "mean_altitude": float((alt_sum / np.maximum(length, 1)).mean()),
        "episodes": episodes,
    }


def baselines_available() -> bool:
    try:
        import baselines.evaluate  # noqa: F401
    except ImportError:
        return False
    return True


def evaluate_with_baselines(env_id: str, specs: list[str], seeds: Sequence[int],
                            env_kwargs: dict[str, Any]) -> dict[str, Any] | None:
    """``baselines.evaluate.evaluate_policies`` on ``seeds`` (consecutive), or ``None`` if absent."""
    if not baselines_available():
        return None
    from baselines.evaluate import evaluate_policies

    seeds = list(seeds)
    if seeds != list(range(seeds[0], seeds[0] + len(seeds))):
        raise ValueError("baselines.evaluate takes consecutive seeds")
    return evaluate_policies(env_id, specs, episodes=len(seeds), seed=seeds[0], env_kwargs=dict(env_kwargs),
                             progress=False)


def paper_reference(env_id: str,
                    settings: Sequence[tuple[dict[str, Any], Sequence[int]]]) -> dict[str, Any] | None:
    """The paper controller's score on the eval episodes: the reference line of the learning curves.

    Args:
        settings: ``(env_kwargs, seeds)`` per env setting (one, or several for an ``env_mix``);
            the scores are averaged over all episodes, as the EvalCallback averages its own.
    """
    parts = []
    for kw, seeds in settings:
        try:
            res = evaluate_with_baselines(env_id, ["paper"], seeds, kw)
        except Exception as e:  # the reference is a nice-to-have: never kill a training run for it
            print(f"warning: paper reference not computed ({e})", file=sys.stderr)
            return None
        if res is None:
            print("warning: baselines.evaluate is not importable: no paper reference line", file=sys.stderr)
            return None
        parts.append((len(seeds), res["policies"]["paper"], kw))
    n = sum(c for c, _, _ in parts)

    def avg(key: str) -> float:
        return float(sum(c * p[key] for c, p, _ in parts) / n)

    return {
        "paper_mean_return": avg("mean_return"),
        "paper_in_view_fraction": avg("in_view_fraction"),
        "paper_mean_norm_distance": avg("mean_norm_distance"),
        "seeds": [int(x) for _, seeds in settings for x in seeds],
        "env": env_id,
        "settings": [{"env_kwargs": dict(kw), "episodes": c, "paper_mean_return": p["mean_return"],
                      "paper_in_view_fraction": p["in_view_fraction"],
                      "paper_mean_norm_distance": p["mean_norm_distance"]} for c, p, kw in parts],
    }
