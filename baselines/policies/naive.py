"""The naive baseline: fly to where the prey was last seen."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.policies import estimation
from baselines.policies.base import ChasePolicy, own_altitude


class NaiveController(ChasePolicy):
    """Waypoint = the newest valid measured prey position; altitude held.

    No prediction over the delay, no filtering: the reference point that shows what the paper's
    estimator buys. Without any valid measurement it keeps flying to the last target (a fixed
    ground point, moved into the chaser's new frame each step). The altitude set point is the
    altitude observed at the episode start.

    Args:
        env: the env it will act in (single or vector, wrapped or not) or its ``ChaseConfig``.
    """

    name = "naive"

    def __init__(self, env: Any) -> None:
        super().__init__(env)
        self._target = np.zeros((0, 2))
        self._z = np.zeros(0)

    def _allocate(self, n: int) -> None:
        self._target, self._z = np.zeros((n, 2)), np.zeros(n)

    def _start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        self._target[idx] = 0.0
        self._z[idx] = own_altitude(obs)

    def _control(self, obs, start, shift):
        s = estimation.measurement_slots(obs, self.history_len)
        order, ok = estimation.sort_by_capture(s["age"], s["valid"], self.dt)
        newest = s["pos"][np.arange(obs.shape[0]), order[:, 0]]
        self._target = np.where(ok[:, :1], newest, self._target - shift)
        wp = np.concatenate([self._target, self._z[:, None]], axis=1)
        return wp, self._target.copy()
