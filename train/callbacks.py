"""Training callbacks: evaluation with the paper reference line, saving the best model."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from stable_baselines3.common.callbacks import BaseCallback, EvalCallback


class ChaseEvalCallback(EvalCallback):
    """``EvalCallback`` that also logs in-view fraction, normalised distance and the paper's score.

    The two tracking metrics are defined as in ``baselines.metrics`` (per episode: the fraction
    of its steps in view and the mean of distance / footprint radius; then the mean over
    episodes).

    The eval env must be a :class:`train.vec_adapter.ChaseVecEnv` (fixed seeds, one episode per
    sub-env) built with ``info_keys=("in_fov", "norm_distance")``. Every evaluation records
    ``eval/in_view_fraction``, ``eval/mean_norm_distance`` and, if ``reference`` is given,
    ``eval/paper_mean_return`` / ``eval/paper_in_view_fraction`` (constant lines to compare the
    learning curve against) into the same tensorboard step as ``eval/mean_reward``.

    Args:
        reference: ``reference.json`` content or ``None``.
        history: previous ``evaluations.npz`` arrays to continue (on ``--resume``).
        best_mean_reward: best score so far (on ``--resume``).
    """

    def __init__(self, *args, reference: dict[str, Any] | None = None,
                 history: dict[str, np.ndarray] | None = None, best_mean_reward: float = -np.inf,
                 **kwargs) -> None:
        super().__init__(*args, **kwargs)
        self.reference = reference
        self.best_mean_reward = best_mean_reward
        self.last_metrics: dict[str, float] = {}
        if history is not None:
            self.evaluations_timesteps = [int(t) for t in history["timesteps"]]
            self.evaluations_results = [list(map(float, r)) for r in history["results"]]
            self.evaluations_length = [list(map(int, r)) for r in history["ep_lengths"]]
        self._reset_acc()

    def _reset_acc(self) -> None:
        n = self.eval_env.num_envs
        self._in_view = np.zeros(n)
        self._nd = np.zeros(n)
        self._len = np.zeros(n)
        self._fracs: list[float] = []
        self._nds: list[float] = []

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self._reset_acc()
            if self.reference is not None:
                self.logger.record("eval/paper_mean_return", self.reference["paper_mean_return"])
                self.logger.record("eval/paper_in_view_fraction", self.reference["paper_in_view_fraction"])
        return super()._on_step()

    def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
        # Called by evaluate_policy for every sub-env still collecting, every step.
        i, info = locals_["i"], locals_["info"]
        self._in_view[i] += info.get("in_fov", 0.0)
        self._nd[i] += info.get("norm_distance", 0.0)
        self._len[i] += 1
        if locals_["done"]:
            self._fracs.append(self._in_view[i] / max(self._len[i], 1))
            self._nds.append(self._nd[i] / max(self._len[i], 1))
            self._in_view[i] = self._nd[i] = self._len[i] = 0
            if len(self._fracs) == self.n_eval_episodes:  # last episode: record before the dump
                self.last_metrics = {"in_view_fraction": float(np.mean(self._fracs)),
                                     "mean_norm_distance": float(np.mean(self._nds))}
                self.logger.record("eval/in_view_fraction", self.last_metrics["in_view_fraction"])
                self.logger.record("eval/mean_norm_distance", self.last_metrics["mean_norm_distance"])


class SaveBestCallback(BaseCallback):
    """On a new best evaluation, save model, VecNormalize and config into ``best_dir``.

    Args:
        save_fn: ``save_fn(folder, extra)`` writes a loadable run folder (model.zip,
            vecnormalize.pkl, config.yml); ``extra`` holds ``selected_at_timesteps`` and the score.
    """

    def __init__(self, best_dir: Path, save_fn: Callable[[Path, dict[str, Any]], None]) -> None:
        super().__init__()
        self.best_dir = Path(best_dir)
        self.save_fn = save_fn

    def _on_step(self) -> bool:
        parent = self.parent
        self.save_fn(self.best_dir, {"selected_at_timesteps": int(self.num_timesteps),
                                     "selected_mean_reward": float(parent.best_mean_reward)})
        return True
