"""The textbook better estimator feeding the paper's control laws."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.policies.base import AltitudeLaw, ChasePolicy, tracking_waypoint
from baselines.policies.kalman_filter import DelayedKalmanFilter


class KalmanController(ChasePolicy):
    """Constant-acceleration Kalman filter (delay, jitter and dropouts handled) + laws (7), (12).

    The estimator replaces the paper's FIR differentiator and open-loop prediction by a
    :class:`~baselines.policies.kalman_filter.DelayedKalmanFilter` that uses the env's public
    noise levels; the control is the same: ``x_ref = x_p + tau_x v_p + tau_x tau_v a_p`` on the
    filter's estimate of the prey now, and the altitude law (12) on the estimated planar error.

    Args:
        env: the env it will act in (single or vector, wrapped or not) or its ``ChaseConfig``.
        gamma: altitude-law gain (paper: 1).
        accel_noise: the filter's acceleration random-walk intensity [m/s^2/sqrt(s)]; 5 was
            chosen on seeds 0-59 (not the evaluation seeds) among 0.5-12 for the mean
            normalised distance at the default, noisy, jittered and dropout settings.
        accel_tau: ``None`` (constant acceleration, the default) or a Singer acceleration time
            constant [s] (see :mod:`baselines.policies.kalman_filter`).
    """

    name = "kalman"

    def __init__(
        self, env: Any, gamma: float = 1.0, accel_noise: float = 5.0, accel_tau: float | None = None
    ) -> None:
        super().__init__(env)
        self.tau_x, self.tau_v = self.config.tau_x, self.config.tau_v
        self.filter = DelayedKalmanFilter(self.config, accel_noise=accel_noise, accel_tau=accel_tau)
        self.altitude = AltitudeLaw(self.config, gamma)

    def _allocate(self, n: int) -> None:
        self.filter.allocate(n)
        self.altitude.allocate(n)

    def _start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        self.filter.start(idx)
        self.altitude.start(idx, obs[:, 3])

    def _control(self, obs, start, shift):
        est = self.filter.step(obs, start, shift)
        self.last_estimate = {k: est[k] for k in ("pos", "vel", "acc")}
        wp = np.empty((obs.shape[0], 3))
        wp[:, :2] = tracking_waypoint(est["pos"], est["vel"], est["acc"], self.tau_x, self.tau_v)
        wp[:, 2] = self.altitude.step(est["pos"], obs[:, 3])
        return wp, est["pos"]
