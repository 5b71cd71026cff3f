"""The prey estimate the loitering controllers steer by: the Kalman filter or the paper's eqs. (9)-(10).

:class:`PreyTracker` owns the per-env estimator state and hides which estimator runs, so the
controllers that only need "where is the prey now and how fast does it move" (``orbit``,
``standoff``) share one implementation of the choice instead of each carrying both branches.
"""

from __future__ import annotations

import numpy as np

from baselines.policies import estimation
from baselines.policies.base import own_velocity
from baselines.policies.kalman_filter import DelayedKalmanFilter
from uav_chase_env.config import ChaseConfig

ESTIMATORS = ("kalman", "paper")


class PreyTracker:
    """Per-env estimate of the prey now, from one of two estimators.

    * ``"kalman"``: :class:`~baselines.policies.kalman_filter.DelayedKalmanFilter` (delay,
      jitter and dropouts handled);
    * ``"paper"``: eq. (9) FIR acceleration and eq. (10) prediction over the delay, carried
      through dropouts (:func:`baselines.policies.estimation.tracked_estimate`).

    Args:
        cfg: the env configuration.
        estimator: ``"kalman"`` or ``"paper"``.
        accel_noise: the Kalman filter's acceleration noise intensity (unused by ``"paper"``).

    Raises:
        ValueError: on an unknown ``estimator`` or a bad ``accel_noise``.
    """

    def __init__(self, cfg: ChaseConfig, estimator: str = "kalman", accel_noise: float = 5.0) -> None:
        if estimator not in ESTIMATORS:
            raise ValueError(f"invalid estimator={estimator!r}: must be 'kalman' or 'paper'")
        self.estimator = estimator
        self.dt = cfg.dt
        self.history_len = cfg.history_len
        self.filter = DelayedKalmanFilter(cfg, accel_noise=accel_noise) if estimator == "kalman" else None
        self._pos = self._vel = self._acc = np.zeros((0, 2))

    def allocate(self, n: int) -> None:
        """Allocate the state of ``n`` envs."""
        if self.filter is not None:
            self.filter.allocate(n)
        self._pos, self._vel, self._acc = np.zeros((n, 2)), np.zeros((n, 2)), np.zeros((n, 2))

    def start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        """Start episodes in envs ``idx`` whose first observations are ``obs``."""
        if self.filter is not None:
            self.filter.start(idx)
        # Without any measurement yet, assume the prey below moving with the chaser (the track is
        # handed over established).
        self._pos[idx], self._vel[idx], self._acc[idx] = 0.0, own_velocity(obs), 0.0

    def step(self, obs: np.ndarray, start: np.ndarray, shift: np.ndarray) -> dict[str, np.ndarray]:
        """Advance to the observations ``obs`` ``(N, D)``.

        Args:
            obs: ``(N, D)`` observations.
            start: ``(N,)`` True where this observation starts an episode.
            shift: ``(N, 2)`` chaser planar displacement since the previous call.

        Returns:
            dict of ``pos`` (relative to the chaser), ``vel`` and ``acc`` of the prey now, each
            ``(N, 2)`` and owned by the caller.
        """
        if self.filter is not None:
            est = self.filter.step(obs, start, shift)
            return {k: est[k] for k in ("pos", "vel", "acc")}
        self._pos, self._vel, self._acc = estimation.tracked_estimate(
            obs, self.history_len, self.dt, self._pos, self._vel, self._acc, start, shift
        )
        return {"pos": self._pos.copy(), "vel": self._vel.copy(), "acc": self._acc.copy()}
