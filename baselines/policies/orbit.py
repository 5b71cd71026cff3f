"""Loitering controller for the fixed-wing chaser: orbit the predicted prey."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.policies.base import (
    ChasePolicy,
    check_number,
    covering_altitude,
    own_velocity,
    require_fixed_wing,
)
from baselines.policies.tracker import PreyTracker


class OrbitController(ChasePolicy):
    """Circle the predicted prey on an orbit the airframe can fly, high enough to see it.

    Why: a fixed wing cannot hover over a slow prey. Its minimum turn radius is
    ``R_min = speed_min^2 / accel_max`` (62.5 m with the paper's numbers), larger than the camera
    footprint at 30 m (52 m), so the paper's law (waypoint ahead of the prey) makes it overshoot
    and fly wide loops: the autopilot's speed loop is ``V_cmd = e_along / tau_x`` (``e_along`` the
    waypoint's along-track distance), so any waypoint more than ``speed_min tau_x`` (6.25 m) ahead
    asks for more than the minimum speed and a wider turn. This controller instead

    * estimates the prey now with the delay-aware Kalman filter (or the paper's FIR predictor,
      ``estimator="paper"``) and predicts it ``lead`` seconds ahead (the orbit centre);
    * steers along a vector field about that centre: tangent to the circle of radius
      ``R = radius_factor R_min`` and turned inward/outward by ``atan(k (d - R) / R)`` to converge
      onto it (``d`` the distance to the centre; the circulation sense is that of the chaser's
      current motion about the centre, kept when ambiguous);
    * flies at the minimum airspeed (the tightest turns), or at the prey's speed when that is
      higher, clipped to ``[speed_min, speed_max]``, by placing the waypoint ``tau_x V`` ahead
      of the chaser in the field's direction (the autopilot then commands exactly that speed and
      heading);
    * holds the altitude whose footprint radius ``z tan(alpha/2)`` covers the orbit plus
      ``margin`` (estimation error, the lead), clipped to the altitude band.

    It needs a minimum airspeed (``speed_min > 0``): a hover-capable chaser has no orbit to fly
    (use :class:`~baselines.policies.paper.PaperController` there). The defaults were chosen on
    seeds 0-59 of ``FixedWingChase-v0`` (not the evaluation seeds), among vector fields in the
    ground and prey-relative frames and pure pursuit at minimum speed.

    Args:
        env: the env it will act in (single or vector, wrapped or not) or its ``ChaseConfig``.
        radius_factor: orbit radius in units of the minimum turn radius.
        margin: footprint radius beyond the orbit radius [m].
        convergence_gain: ``k`` of the vector field (larger: sharper approach to the circle).
        lead: how far ahead the orbit centre is predicted [s].
        estimator: ``"kalman"`` (default) or ``"paper"``.
        accel_noise: the Kalman filter's acceleration noise intensity.
    """

    name = "orbit"

    def __init__(
        self,
        env: Any,
        radius_factor: float = 1.0,
        margin: float = 25.0,
        convergence_gain: float = 1.0,
        lead: float = 1.0,
        estimator: str = "kalman",
        accel_noise: float = 5.0,
    ) -> None:
        super().__init__(env)
        radius_factor = check_number("radius_factor", radius_factor, strict=True)
        convergence_gain = check_number("convergence_gain", convergence_gain, strict=True)
        margin = check_number("margin", margin)
        lead = check_number("lead", lead)
        self.tracker = PreyTracker(self.config, estimator, accel_noise)
        cfg = self.config
        require_fixed_wing(cfg, self.name)
        self.estimator = estimator
        self.v_min, self.v_max = cfg.speed_min, cfg.speed_max
        self.radius = radius_factor * cfg.speed_min**2 / cfg.accel_max
        self.gain = convergence_gain
        self.lead = float(lead)
        self.altitude_cmd = float(covering_altitude(cfg, self.radius + margin))
        self._sense = np.ones(0)

    def _allocate(self, n: int) -> None:
        self.tracker.allocate(n)
        self._sense = np.ones(n)

    def _start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        self.tracker.start(idx, obs)
        self._sense[idx] = 1.0

    def _control(self, obs, start, shift):
        est = self.tracker.step(obs, start, shift)
        self.last_estimate = est
        prey, v_prey = est["pos"], est["vel"]
        e = -(prey + self.lead * v_prey)  # chaser relative to the orbit centre
        d = np.hypot(e[:, 0], e[:, 1])
        u_r = np.where((d > 1e-6)[:, None], e / np.maximum(d, 1e-6)[:, None], np.array([1.0, 0.0]))
        v = own_velocity(obs)
        cross = u_r[:, 0] * v[:, 1] - u_r[:, 1] * v[:, 0]
        self._sense = np.where(np.abs(cross) > 1.0, np.sign(cross), self._sense)
        u_t = self._sense[:, None] * np.stack([-u_r[:, 1], u_r[:, 0]], axis=1)
        chi = np.arctan(self.gain * (d - self.radius) / self.radius)
        direction = np.cos(chi)[:, None] * u_t - np.sin(chi)[:, None] * u_r  # unit vector
        speed = np.clip(np.hypot(v_prey[:, 0], v_prey[:, 1]), self.v_min, self.v_max)
        wp = np.empty((obs.shape[0], 3))
        wp[:, :2] = self.config.tau_x * speed[:, None] * direction
        wp[:, 2] = self.altitude_cmd
        return wp, prey
