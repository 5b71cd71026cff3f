"""Standoff tracking for the fixed wing: a Lyapunov guidance vector field around the predicted prey.

The field (Frew, Lawrence & Morris, "Coordinated standoff tracking of moving targets using
Lyapunov guidance vector fields", JGCD 2008). With ``p = (x, y)`` the chaser's position relative
to the target, ``r = |p|`` and ``r_d`` the standoff radius, the Lyapunov function
``V(p) = (r^2 - r_d^2)^2`` is decreased by the velocity field

    u(p) = -v0 / (r (r^2 + r_d^2)) [x (r^2 - r_d^2) + s y (2 r r_d);
                                    y (r^2 - r_d^2) - s x (2 r r_d)],

``s = +1`` counter-clockwise (the published form), ``-1`` clockwise. Its properties, from the
two components ``(r^2 - r_d^2, 2 r r_d)`` whose norm is ``r^2 + r_d^2``:

* ``|u| = v0`` everywhere (the field only chooses a direction);
* radial speed ``u . p / r = -v0 (r^2 - r_d^2) / (r^2 + r_d^2)``: inward outside the circle,
  outward inside, zero on it, so ``r -> r_d``;
* on the circle ``u = s v0 (-y, x) / r_d``, the tangent: the circle is the limit cycle.

For a moving target the field gives the velocity *relative* to it, so the commanded ground
velocity is ``v_t + v0 u_hat`` (``u_hat = u / v0``), with ``v0`` solved so that the airspeed
``|v_t + v0 u_hat|`` is the one the controller wants to fly (see :func:`relative_speed`).
"""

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


def lyapunov_field(
    rel: np.ndarray, radius: np.ndarray | float, sense: np.ndarray | float = 1.0
) -> np.ndarray:
    """Unit direction ``(N, 2)`` of the Lyapunov guidance field at relative positions ``rel``.

    Args:
        rel: ``(N, 2)`` chaser position relative to the circle's centre [m]; ``|rel| > 0``
            (at the centre the field is undefined and this returns zeros).
        radius: standoff radius ``r_d`` [m], scalar or ``(N,)``.
        sense: ``+1`` counter-clockwise, ``-1`` clockwise, scalar or ``(N,)``.

    Returns:
        ``u / v0`` of the module docstring: a unit vector wherever ``|rel| > 0``.
    """
    x, y = rel[:, 0], rel[:, 1]
    r2 = x * x + y * y
    r = np.sqrt(r2)
    rd = np.broadcast_to(np.asarray(radius, dtype=np.float64), r.shape)
    s = np.broadcast_to(np.asarray(sense, dtype=np.float64), r.shape)
    radial = r2 - rd * rd
    tangential = s * 2.0 * r * rd
    scale = -1.0 / np.maximum(r * (r2 + rd * rd), 1e-300)
    return np.stack([scale * (x * radial + y * tangential), scale * (y * radial - x * tangential)], axis=1)


def relative_speed(target_vel: np.ndarray, direction: np.ndarray, airspeed: np.ndarray) -> np.ndarray:
    """``v0 >= 0`` with ``|target_vel + v0 direction| = airspeed`` (``direction`` a unit vector).

    The positive root of ``v0^2 + 2 v0 (v_t . d) + |v_t|^2 - V^2 = 0``; where ``V < |v_t|`` has
    no root (the chaser cannot keep up) the discriminant is floored at 0, which gives the ground
    speed closest to ``V`` along ``direction``.

    Args:
        target_vel: ``(N, 2)`` target velocity [m/s].
        direction: ``(N, 2)`` unit directions.
        airspeed: ``(N,)`` wanted speed [m/s].
    """
    b = np.einsum("nd,nd->n", target_vel, direction)
    c = np.einsum("nd,nd->n", target_vel, target_vel) - airspeed * airspeed
    return np.maximum(-b + np.sqrt(np.maximum(b * b - c, 0.0)), 0.0)


class StandoffController(ChasePolicy):
    """Fly the Lyapunov guidance field to a circle of radius ``R`` about the predicted prey.

    Each step:

    1. the prey now (position relative to the chaser, velocity) from the delay-aware Kalman
       filter or the paper's eqs. (9)-(10) (:class:`~baselines.policies.tracker.PreyTracker`),
       and the circle's centre, the prey predicted ``lead`` seconds ahead (it makes up for the
       autopilot's lag and for the field's own: the circle's centre keeps moving);
    2. the radius ``R = radius_factor R_min``, ``R_min = v_min^2 / a_max`` the minimum turn
       radius (62.5 m with the paper's numbers); with ``adapt_radius`` it grows to
       ``(v_min + |v_t|)^2 / a_max`` for a prey moving at ``|v_t|``, capped at ``max_radius``.
       Why that bound: on a circle about a moving target the aircraft meets the target's motion
       head-on once per turn; to keep its airspeed above ``v_min`` there its speed relative to
       the target is ``v_min + v_t``, and flying that around a circle of radius ``R`` takes a
       lateral acceleration ``(v_min + v_t)^2 / R <= a_max``;
    3. the field's direction at the chaser (:func:`lyapunov_field`); the sense of rotation is
       that of the chaser's motion about the centre once it is clear (``|p x (v_c - v_t)| > 1``
       m^2/s), else the previous one (counter-clockwise at the episode start). Right above the
       centre, where the field is undefined, the chaser steps out along its own motion. The
       field is read ``lookahead`` (default ``tau_psi``) seconds ahead on the chaser's relative
       motion: the heading loop turns at ``heading error / tau_psi``, so it lags a steady turn
       by ``tau_psi`` times the turn rate, and without the look-ahead the chaser settles where
       the field's inward angle equals that lag, outside the circle (more than 10 % outside
       in the tests' 3 m/s case);
    4. the ground velocity ``v_t + v0 u_hat`` with ``v0`` solved for the airspeed
       ``V = clip(|v_t| + speed_excess, v_min, v_max)`` (:func:`relative_speed`): the minimum
       airspeed (the tightest turns) for a slow prey, enough to close in on a fast one;
    5. the waypoint ``tau_x`` times that velocity ahead of the chaser: the autopilot steers its
       heading toward the waypoint and sets its speed to the along-track distance over
       ``tau_x``, i.e. exactly the commanded velocity once aligned;
    6. the altitude whose footprint radius ``z tan(alpha/2)`` is ``R + margin``, clipped to the
       band: a circle the airframe can fly does not fit in the 52 m footprint at 30 m, so the
       chaser climbs to the top of the band (86.6 m footprint at 50 m) with the defaults.

    The default circle (0.75 R_min = 46.9 m) is tighter than the aircraft can fly about a
    stationary prey; it then flies the tightest circle it can (the field still points inward
    there). The prey of ``FixedWingChase-v0`` is rarely stationary, and about a moving prey every
    flown loop is wider than the commanded circle (step 2: 105 m at the 7.5 m/s of the prey's
    turns); the 86.6 m footprint caps the loops that keep it in view, so a tight command wins.
    Growing the radius with the prey's speed (``adapt_radius``) lost on the training seeds.

    The hover chaser is refused (``ValueError``): it can stop above the prey, where the footprint
    is centred on it, so a standoff circle would only push the prey toward the footprint's edge
    (use ``paper`` or ``kalman`` there).

    The defaults were chosen on seeds 0-59 of ``FixedWingChase-v0`` (training seeds, not the
    evaluation seeds from 1000), default and ``lost_time=inf`` settings (``docs/baselines.md``).

    Args:
        env: the env it will act in (single or vector, wrapped or not) or its ``ChaseConfig``.
        radius_factor: standoff radius in units of ``R_min`` (> 0).
        adapt_radius: grow the radius with the estimated prey speed (step 2).
        max_radius: cap of the adapted radius [m]; ``None``: the footprint radius at
            ``alt_max`` (the widest circle the camera can cover), but at least the base radius.
        margin: footprint radius beyond the standoff radius [m] (estimation error, lag).
        speed_excess: airspeed above the prey's speed [m/s] (step 4).
        lead: the circle's centre is the prey predicted this far ahead [s], ``x_p + lead v_t``.
        lookahead: the field is read where the chaser will be this far ahead [s] (step 3);
            ``None``: the heading loop's time constant ``tau_psi``.
        estimator: ``"kalman"`` (default) or ``"paper"``.
        accel_noise: the Kalman filter's acceleration noise intensity.

    Raises:
        ValueError: a bad argument (named), or an env without a minimum airspeed.
    """

    name = "standoff"

    def __init__(
        self,
        env: Any,
        radius_factor: float = 0.75,
        adapt_radius: bool = False,
        max_radius: float | None = None,
        margin: float = 50.0,
        speed_excess: float = 5.0,
        lead: float = 1.5,
        lookahead: float | None = None,
        estimator: str = "kalman",
        accel_noise: float = 5.0,
    ) -> None:
        super().__init__(env)
        cfg = self.config
        radius_factor = check_number("radius_factor", radius_factor, strict=True)
        margin = check_number("margin", margin)
        speed_excess = check_number("speed_excess", speed_excess)
        self.lead = check_number("lead", lead)
        if not isinstance(adapt_radius, (bool, np.bool_)):
            raise ValueError(f"invalid adapt_radius={adapt_radius!r}: must be True or False")
        require_fixed_wing(cfg, self.name)
        self.tracker = PreyTracker(cfg, estimator, accel_noise)
        self.estimator = estimator
        self.r_min = cfg.speed_min**2 / cfg.accel_max  # minimum turn radius [m]
        self.base_radius = radius_factor * self.r_min
        if max_radius is None:
            max_radius = max(cfg.alt_max * cfg.tan_half_fov, self.base_radius)
        self.max_radius = check_number("max_radius", max_radius, strict=True)
        if self.max_radius < self.base_radius:
            raise ValueError(
                f"invalid max_radius={max_radius!r}: must be >= the base radius "
                f"radius_factor * speed_min^2 / accel_max = {self.base_radius:g} m"
            )
        self.adapt_radius = bool(adapt_radius)
        self.margin = margin
        self.speed_excess = speed_excess
        self.v_min, self.v_max = cfg.speed_min, cfg.speed_max
        self.tau_x = cfg.tau_x
        self.lookahead = cfg.tau_psi if lookahead is None else check_number("lookahead", lookahead)
        self.radius = np.zeros(0)  # per-env standoff radius of the last step [m]
        self._sense = np.ones(0)

    def standoff_radius(self, prey_speed: np.ndarray) -> np.ndarray:
        """Radius ``(N,)`` [m] for estimated prey speeds ``(N,)`` [m/s] (step 2)."""
        r = np.full(prey_speed.shape, self.base_radius)
        if self.adapt_radius:
            r = np.maximum(r, (self.v_min + prey_speed) ** 2 / self.config.accel_max)
        return np.minimum(r, self.max_radius)

    def _allocate(self, n: int) -> None:
        self.tracker.allocate(n)
        self.radius = np.full(n, self.base_radius)
        self._sense = np.ones(n)

    def _start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        self.tracker.start(idx, obs)
        self._sense[idx] = 1.0

    def _control(self, obs, start, shift):
        est = self.tracker.step(obs, start, shift)
        self.last_estimate = est
        prey, v_t = est["pos"], est["vel"]
        v_c = own_velocity(obs)
        rel = -(prey + self.lead * v_t)  # chaser relative to the circle's centre
        r = np.hypot(rel[:, 0], rel[:, 1])
        # At the centre the field is undefined (it points outward in every direction): step
        # out along the chaser's own motion.
        speed_c = np.maximum(np.hypot(v_c[:, 0], v_c[:, 1]), 1e-9)
        ahead = 1e-3 * v_c / speed_c[:, None]
        rel = np.where((r < 1e-3)[:, None], ahead, rel)
        v_rel = v_c - v_t
        cross = rel[:, 0] * v_rel[:, 1] - rel[:, 1] * v_rel[:, 0]
        self._sense = np.where(np.abs(cross) > 1.0, np.sign(cross), self._sense)
        prey_speed = np.hypot(v_t[:, 0], v_t[:, 1])
        self.radius = self.standoff_radius(prey_speed)
        # The heading loop lags a turn by tau_psi (rate = heading error / tau_psi): read the
        # field where the chaser will be then, or the lag settles it outside the circle.
        ahead = rel + self.lookahead * v_rel
        rel = np.where((np.hypot(ahead[:, 0], ahead[:, 1]) > 1e-3)[:, None], ahead, rel)
        direction = lyapunov_field(rel, self.radius, self._sense)
        airspeed = np.clip(prey_speed + self.speed_excess, self.v_min, self.v_max)
        v0 = relative_speed(v_t, direction, airspeed)
        wp = np.empty((obs.shape[0], 3))
        wp[:, :2] = self.tau_x * (v_t + v0[:, None] * direction)
        wp[:, 2] = covering_altitude(self.config, self.radius + self.margin)
        return wp, prey
