"""The textbook better estimator feeding the paper's control laws."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.policies.base import AltitudeLaw, ChasePolicy, check_number, own_altitude, tracking_waypoint
from baselines.policies.kalman_filter import DelayedKalmanFilter
from uav_chase_env.core import observation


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
        blind_climb: ``None`` (the default: law (12) alone sets the altitude) or a time [s]:
            while the newest valid measurement is older than the delay plus this (a dropout
            burst, or the prey out of view with ``fov_gated``), the altitude set point is the
            top of the band, whose wider footprint keeps a prey that turned unseen in view; once
            a measurement is that fresh again, law (12)'s set point returns. See
            :class:`KalmanClimbController`.
    """

    name = "kalman"

    def __init__(
        self, env: Any, gamma: float = 1.0, accel_noise: float = 5.0, accel_tau: float | None = None,
        blind_climb: float | None = None,
    ) -> None:
        super().__init__(env)
        self.tau_x, self.tau_v = self.config.tau_x, self.config.tau_v
        self.filter = DelayedKalmanFilter(self.config, accel_noise=accel_noise, accel_tau=accel_tau)
        self.altitude = AltitudeLaw(self.config, gamma)
        if blind_climb is not None:
            blind_climb = check_number("blind_climb", blind_climb)
        self.blind_climb = blind_climb
        # The age of the newest valid measurement beyond which the chaser is blind [s]: a
        # measurement is never fresher than the delay (plus its jitter). Ages are whole steps
        # (float32 in the observation): comparing half a step above the limit lets no rounding
        # decide.
        self._blind_age = (None if blind_climb is None else
                           self.config.delay + self.config.delay_jitter + blind_climb + 0.5 * self.dt)

    def _allocate(self, n: int) -> None:
        self.filter.allocate(n)
        self.altitude.allocate(n)

    def _start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        self.filter.start(idx)
        self.altitude.start(idx, own_altitude(obs))

    def _control(self, obs, start, shift):
        est = self.filter.step(obs, start, shift)
        self.last_estimate = {k: est[k] for k in ("pos", "vel", "acc")}
        wp = np.empty((obs.shape[0], 3))
        wp[:, :2] = tracking_waypoint(est["pos"], est["vel"], est["acc"], self.tau_x, self.tau_v)
        wp[:, 2] = self.altitude.step(est["pos"], own_altitude(obs))
        if self._blind_age is not None:
            wp[obs[:, observation.TIME_SINCE_VALID] > self._blind_age, 2] = self.config.alt_max
        return wp, est["pos"]


class KalmanClimbController(KalmanController):
    """:class:`KalmanController` that climbs while it is blind (``blind_climb=0.5`` s).

    Under dropouts the Kalman controller loses the prey where a burst hides a turn: in the 5 s
    before its losses about a quarter of the measurements are valid, against six in ten overall
    (``python -m baselines.losses``, docs/results.md). Climbing to the top of the band while
    no measurement is fresher than the delay plus 0.5 s widens the footprint (r = z tan(alpha/2):
    87 m at 50 m against 52 m at 30 m) until the prey is seen again, and costs nothing where the
    sensing never goes blind. 0.5 s was chosen on seeds 0-199 (not the evaluation seeds) among
    0.1-1.5 s for the mean return under the env's default reward under the dropouts and in
    ``combined`` (``scripts/blind_climb.py``).

    Args:
        env: as for :class:`KalmanController`; ``blind_climb`` and the other keywords too.
    """

    name = "kalman_climb"

    def __init__(self, env: Any, blind_climb: float = 0.5, **kwargs: Any) -> None:
        super().__init__(env, blind_climb=blind_climb, **kwargs)
