"""Evaluation of policies on fixed seeds: the EvalCallback reference line and ``eval.json``.

The episodes, metrics and seeding are ``baselines.evaluate``'s: :func:`evaluate_with_baselines`
is its table for consecutive seeds, :func:`evaluate_on_seeds` one policy object's summary on any
seeds (episode ``j`` is a fresh env seeded ``seeds[j]``).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from typing import Any

from baselines.evaluate import evaluate_policies, make_eval_env, run_episodes
from baselines.metrics import summarize


def evaluate_on_seeds(policy, env_id: str, env_kwargs: dict[str, Any],
                      seeds: Sequence[int]) -> dict[str, Any]:
    """Run ``policy`` for one episode per seed (all batched) and summarise.

    The episodes are ``baselines.evaluate.run_episodes``' and the metrics
    ``baselines.metrics.summarize``'s (in view: visible, i.e. in the camera's view and, with
    buildings, in line of sight), for any seeds, consecutive or not.

    Args:
        policy: an object with SB3-style ``predict``, or a ``baselines`` policy spec (``"paper"``,
            a run folder, ...) built for the evaluation env.

    Returns:
        ``{"in_view_fraction", "mean_norm_distance", "mean_distance", "loss_rate", "mean_return",
        "mean_altitude", "episodes": [{"seed", "return", "length", "in_view_fraction", "mean_norm_distance",
        "lost"}]}``; the metrics are defined as in ``baselines.metrics`` (in-view fraction: the
        fraction of the episode's steps in view, so read it together with the loss rate).
    """
    env = make_eval_env(env_id, len(seeds), env_kwargs)
    try:
        if isinstance(policy, str):
            from baselines.registry import make_policy

            policy = make_policy(policy, env)
        episodes, _ = run_episodes(policy, env, [int(s) for s in seeds])
    finally:
        env.close()
    s = summarize(episodes)
    return {
        "in_view_fraction": s["in_view_fraction"],
        "mean_norm_distance": s["mean_norm_distance"],
        "mean_distance": s["mean_planar_distance"],
        "loss_rate": s["loss_rate"],
        "mean_return": s["mean_return"],
        "mean_altitude": s["mean_altitude"],
        "episodes": [{"seed": row["seed"], "return": row["return"], "length": row["steps"],
                      "in_view_fraction": row["in_view_fraction"],
                      "mean_norm_distance": row["mean_norm_distance"], "lost": row["terminated"]}
                     for row in s["episodes"]],
    }


def eval_settings(env_kwargs: dict[str, Any], mix, n_episodes: int) -> list[tuple[dict[str, Any], list[int]]]:
    """``(env_kwargs, seeds)`` of each setting of a run's evaluation env: one, or one per group
    of an ``env_mix`` (``mix``), the ``n_episodes`` evaluation seeds split between them as the
    training envs are."""
    from train.common import eval_seeds
    from train.vec_adapter import mix_groups, split_counts

    groups = mix_groups(env_kwargs, mix)
    seeds = eval_seeds(n_episodes)
    out, start = [], 0
    for kw, c in zip(groups, split_counts(len(seeds), len(groups)), strict=True):
        out.append((kw, seeds[start:start + c]))
        start += c
    return out


def evaluate_with_baselines(env_id: str, specs: list[str], seeds: Sequence[int],
                            env_kwargs: dict[str, Any]) -> dict[str, Any]:
    """``baselines.evaluate.evaluate_policies`` on ``seeds`` (consecutive)."""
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
