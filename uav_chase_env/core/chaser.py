"""Chaser dynamics, batch-first: hover-capable (eq. (2)) and fixed-wing (loitering autopilot).

All functions take arrays with a leading batch axis ``N`` and return new arrays.

Hover-capable chaser: eq. (2) of the paper per axis,

    x_c(k+1) = x_c(k) + T v_c(k)
    v_c(k+1) = v_c(k) + T u(k),   u = (x_ref - x_c) / (tau_x tau_v) - v_c / tau_v,

which is the paper's ``v(k+1) = -(T/(tau_x tau_v)) x + (1 - T/tau_v) v + (T/(tau_x tau_v)) x_ref``
rearranged. Then the envelope of Section V: |u| <= a_max (3-D), horizontal speed <= speed_max,
|v_z| <= climb_rate_max and the altitude band. Inside the envelope the response is exactly (2).

Fixed-wing chaser. Model (2) with a minimum-speed clamp is not an aircraft (it can stall the
velocity loop and diverge into huge loops; DESIGN.md, "Known traps"), so the fixed wing is a
coordinated-turn autopilot that can really loiter:

* airspeed V held in [speed_min, speed_max]; its set point is the position loop of (2),
  ``V_cmd = |x_ref - x| / tau_x``, reached with the velocity-loop lag ``tau_v`` and |dV/dt| <= a_max;
* heading psi steered toward the waypoint with time constant ``tau_psi`` and turn rate bounded by
  the coordinated-turn limit |psi_dot| <= a_max / V (lateral acceleration V psi_dot <= a_max), so
  the minimum turn radius is speed_min^2 / a_max (62.5 m with the paper's numbers);
* altitude through the vertical channel of (2), as for the hover chaser.

A waypoint inside the turn circle cannot be reached: the aircraft orbits it, which is the loiter.
"""

from __future__ import annotations

import math

import numpy as np

from uav_chase_env.config import ChaseConfig


class ChaserParams:
    """Numeric constants of the chaser derived once from a config (hot-path friendly)."""

    __slots__ = (
        "dt", "k_pos", "inv_tau_v", "inv_tau_x", "inv_tau_psi", "a_max", "v_min", "v_max",
        "climb_max", "z_lo", "z_hi", "max_offset", "half_band", "mid_band",
    )

    def __init__(self, cfg: ChaseConfig) -> None:
        self.dt = cfg.dt
        self.k_pos = 1.0 / (cfg.tau_x * cfg.tau_v)  # [1/s^2]
        self.inv_tau_v = 1.0 / cfg.tau_v
        self.inv_tau_x = 1.0 / cfg.tau_x
        self.inv_tau_psi = 1.0 / cfg.tau_psi
        self.a_max = cfg.accel_max
        self.v_min = cfg.speed_min
        self.v_max = cfg.speed_max
        self.climb_max = cfg.climb_rate_max
        self.z_lo = cfg.alt_min
        self.z_hi = cfg.alt_max
        self.max_offset = cfg.max_offset
        self.half_band = 0.5 * (cfg.alt_max - cfg.alt_min)
        self.mid_band = 0.5 * (cfg.alt_max + cfg.alt_min)


# --------------------------------------------------------------------------- waypoints
def action_to_waypoint(action: np.ndarray, chaser_xy: np.ndarray, p: ChaserParams) -> np.ndarray:
    """``[-1, 1]^3`` action -> world waypoint ``(N, 3)``.

    Planar: ``chaser_xy + max_offset * action[:, :2]``; altitude: the band mapped linearly,
    -1 -> alt_min, +1 -> alt_max.
    """
    wp = np.empty_like(action, dtype=np.float64)
    wp[:, :2] = chaser_xy + p.max_offset * action[:, :2]
    wp[:, 2] = p.mid_band + p.half_band * action[:, 2]
    return wp


def waypoint_to_action(waypoint: np.ndarray, origin_xy: np.ndarray, p: ChaserParams) -> np.ndarray:
    """Inverse of :func:`action_to_waypoint`, clipped to ``[-1, 1]^3``."""
    a = np.empty(waypoint.shape, dtype=np.float64)
    a[:, :2] = (waypoint[:, :2] - origin_xy) / p.max_offset
    a[:, 2] = (waypoint[:, 2] - p.mid_band) / p.half_band
    return np.minimum(np.maximum(a, -1.0), 1.0)


# --------------------------------------------------------------------------- vertical channel
def _band(z: np.ndarray, vz: np.ndarray, p: ChaserParams) -> tuple[np.ndarray, np.ndarray]:
    """Altitude band: clamp z, and stop the vertical motion where it was clamped."""
    zc = np.minimum(np.maximum(z, p.z_lo), p.z_hi)
    return zc, np.where(zc != z, 0.0, vz)


# --------------------------------------------------------------------------- hover
def hover_step(
    pos: np.ndarray, vel: np.ndarray, waypoint: np.ndarray, wind: np.ndarray | None, p: ChaserParams
) -> tuple[np.ndarray, np.ndarray]:
    """One step of eq. (2) per axis within the envelope. Shapes ``(N, 3)``; wind ``(N, 2)``."""
    u = p.k_pos * (waypoint - pos) - p.inv_tau_v * vel
    # |u| <= a_max (3-D): scale down, keeping the direction.
    u_sq = np.einsum("ij,ij->i", u, u)
    scale = np.where(u_sq > p.a_max * p.a_max, p.a_max / np.sqrt(np.maximum(u_sq, 1e-30)), 1.0)
    new_pos = pos + p.dt * vel
    if wind is not None:
        new_pos[:, :2] += p.dt * wind
    new_vel = vel + (p.dt * scale)[:, None] * u
    h_sq = new_vel[:, 0] ** 2 + new_vel[:, 1] ** 2
    hs = np.where(h_sq > p.v_max * p.v_max, p.v_max / np.sqrt(np.maximum(h_sq, 1e-30)), 1.0)
    new_vel[:, 0] *= hs
    new_vel[:, 1] *= hs
    new_vel[:, 2] = np.minimum(np.maximum(new_vel[:, 2], -p.climb_max), p.climb_max)
    new_pos[:, 2], new_vel[:, 2] = _band(new_pos[:, 2], new_vel[:, 2], p)
    return new_pos, new_vel


# --------------------------------------------------------------------------- fixed wing
def fixed_wing_step(
    pos: np.ndarray,
    speed: np.ndarray,
    heading: np.ndarray,
    vz: np.ndarray,
    waypoint: np.ndarray,
    wind: np.ndarray | None,
    p: ChaserParams,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One step of the loitering autopilot. ``pos``/``waypoint`` ``(N, 3)``; others ``(N,)``.

    Returns new (pos, airspeed, heading, vertical speed).
    """
    dt = p.dt
    ex = waypoint[:, 0] - pos[:, 0]
    ey = waypoint[:, 1] - pos[:, 1]
    dist = np.hypot(ex, ey)
    # Heading loop with the coordinated-turn rate limit a_max / V.
    err = np.mod(np.arctan2(ey, ex) - heading + math.pi, 2 * math.pi) - math.pi
    r_max = p.a_max / speed
    rate = np.minimum(np.maximum(p.inv_tau_psi * err, -r_max), r_max)
    # Speed loop: position loop of (2) gives the set point, velocity loop the lag.
    v_cmd = np.minimum(np.maximum(p.inv_tau_x * dist, p.v_min), p.v_max)
    dv = np.minimum(np.maximum(p.inv_tau_v * (v_cmd - speed), -p.a_max), p.a_max)
    new_pos = np.empty_like(pos)
    new_pos[:, 0] = pos[:, 0] + dt * speed * np.cos(heading)
    new_pos[:, 1] = pos[:, 1] + dt * speed * np.sin(heading)
    if wind is not None:
        new_pos[:, :2] += dt * wind
    new_speed = np.minimum(np.maximum(speed + dt * dv, p.v_min), p.v_max)
    new_heading = np.mod(heading + dt * rate + math.pi, 2 * math.pi) - math.pi
    # Vertical channel of eq. (2).
    uz = p.k_pos * (waypoint[:, 2] - pos[:, 2]) - p.inv_tau_v * vz
    uz = np.minimum(np.maximum(uz, -p.a_max), p.a_max)
    z = pos[:, 2] + dt * vz
    new_vz = np.minimum(np.maximum(vz + dt * uz, -p.climb_max), p.climb_max)
    new_pos[:, 2], new_vz = _band(z, new_vz, p)
    return new_pos, new_speed, new_heading, new_vz


def fixed_wing_velocity(speed: np.ndarray, heading: np.ndarray, vz: np.ndarray) -> np.ndarray:
    """Ground-frame velocity ``(N, 3)`` of the fixed wing (no wind)."""
    return np.stack([speed * np.cos(heading), speed * np.sin(heading), vz], axis=-1)
