"""Chaser dynamics, batch-first: hover-capable (eq. (2)) and fixed-wing (loitering autopilot).

The ``*_cols`` functions are the dynamics, written once over columns (one value per sub-env:
``(N,)`` arrays or Python floats, see ``core.ops``); ``hover_step`` / ``fixed_wing_step`` are their
``(N, 3)``-array form.

Hover-capable chaser: eq. (2) of the paper per axis,

    x_c(k+1) = x_c(k) + T v_c(k)
    v_c(k+1) = v_c(k) + T u(k),   u = (x_ref - x_c) / (tau_x tau_v) - v_c / tau_v,

which is the paper's ``v(k+1) = -(T/(tau_x tau_v)) x + (1 - T/tau_v) v + (T/(tau_x tau_v)) x_ref``
rearranged. Then the envelope of Section V: |u| <= a_max (3-D), horizontal speed <= speed_max,
|v_z| <= climb_rate_max and the altitude band. Inside the envelope the response is exactly (2).

Fixed-wing chaser. Model (2) with a minimum-speed clamp is not an aircraft (it can stall the
velocity loop and diverge into huge loops; ``docs/model.md``, "Fixed-wing chaser: the
autopilot"), so the fixed wing is a coordinated-turn autopilot that can really loiter:

* airspeed V held in [speed_min, speed_max]; its set point is the position loop of (2) along
  the flight path (thrust acts along it), ``V_cmd = (x_ref - x) . (cos psi, sin psi) / tau_x``,
  reached with the velocity-loop lag ``tau_v`` and |dV/dt| <= a_max; a waypoint behind the
  aircraft asks for the minimum speed, hence the tightest turn;
* heading psi steered toward the waypoint with time constant ``tau_psi`` and turn rate bounded by
  the coordinated-turn limit |psi_dot| <= a_max / V (lateral acceleration V psi_dot <= a_max), so
  the minimum turn radius is speed_min^2 / a_max (62.5 m with the paper's numbers);
* altitude through the vertical channel of (2), as for the hover chaser.

A waypoint inside the turn circle cannot be reached: the aircraft orbits it, which is the loiter.
"""

from __future__ import annotations

import math

import numpy as np

from uav_chase_env.core.ops import NUMPY
from uav_chase_env.core.params import Params


# --------------------------------------------------------------------------- waypoints
def action_to_waypoint_cols(p: Params, a0, a1, a2, cx, cy):
    """``[-1, 1]^3`` action -> world waypoint ``(x, y, z)`` in column form.

    Planar: the chaser's position plus ``max_offset * a``; altitude: the band mapped linearly,
    -1 -> alt_min, +1 -> alt_max.
    """
    return cx + p.max_offset * a0, cy + p.max_offset * a1, p.mid_band + p.half_band * a2


def waypoint_to_action_cols(xp, p: Params, wx, wy, wz, ox, oy):
    """Inverse of :func:`action_to_waypoint_cols` (origin ``(ox, oy)``), clipped to [-1, 1]."""
    return (xp.clip((wx - ox) / p.max_offset, -1.0, 1.0), xp.clip((wy - oy) / p.max_offset, -1.0, 1.0),
            xp.clip((wz - p.mid_band) / p.half_band, -1.0, 1.0))


def action_to_waypoint(action: np.ndarray, chaser_xy: np.ndarray, p: Params) -> np.ndarray:
    """:func:`action_to_waypoint_cols` on arrays: actions ``(N, 3)`` -> waypoints ``(N, 3)``."""
    action = np.asarray(action, dtype=np.float64)
    return np.stack(action_to_waypoint_cols(p, *action.T, *np.asarray(chaser_xy).T), -1)


def waypoint_to_action(waypoint: np.ndarray, origin_xy: np.ndarray, p: Params) -> np.ndarray:
    """:func:`waypoint_to_action_cols` on arrays: waypoints ``(N, 3)`` -> actions ``(N, 3)``."""
    waypoint = np.asarray(waypoint, dtype=np.float64)
    origin_xy = np.broadcast_to(np.asarray(origin_xy, dtype=np.float64), (waypoint.shape[0], 2))
    return np.stack(waypoint_to_action_cols(NUMPY, p, *waypoint.T, *origin_xy.T), -1)


# --------------------------------------------------------------------------- vertical channel
def _band(xp, z, vz, p: Params):
    """Altitude band: clamp z, and stop the vertical motion where it was clamped."""
    zc = xp.clip(z, p.z_lo, p.z_hi)
    return zc, xp.where(zc != z, 0.0, vz)


# --------------------------------------------------------------------------- hover
def wind_drift_cols(p: Params, px, py, windx, windy):
    """The new position ``(px, py)`` moved by the wind ``(windx, windy)`` [m/s] over the step:
    the airframe's own dynamics are relative to the air mass (the last term of each airframe's
    position update)."""
    return px + p.dt * windx, py + p.dt * windy


def hover_cols(xp, p: Params, px, py, pz, vx, vy, vz, wx, wy, wz, windx=None, windy=None):
    """One step of eq. (2) per axis within the envelope, in column form (see ``core.ops``).

    Returns the new ``(px, py, pz, vx, vy, vz)``.
    """
    ux = p.k_pos * (wx - px) - p.inv_tau_v * vx
    uy = p.k_pos * (wy - py) - p.inv_tau_v * vy
    uz = p.k_pos * (wz - pz) - p.inv_tau_v * vz
    # |u| <= a_max (3-D): scale down, keeping the direction. The sum is ordered (x + z) + y,
    # the order the earlier einsum-based version used, so results are unchanged.
    u_sq = (ux * ux + uz * uz) + uy * uy
    scale = xp.where(u_sq > p.a_max * p.a_max, p.a_max / xp.sqrt(xp.maximum(u_sq, 1e-30)), 1.0)
    npx = px + p.dt * vx
    npy = py + p.dt * vy
    npz = pz + p.dt * vz
    if windx is not None:
        npx, npy = wind_drift_cols(p, npx, npy, windx, windy)
    k = p.dt * scale
    nvx = vx + k * ux
    nvy = vy + k * uy
    nvz = vz + k * uz
    h_sq = nvx * nvx + nvy * nvy
    hs = xp.where(h_sq > p.v_max * p.v_max, p.v_max / xp.sqrt(xp.maximum(h_sq, 1e-30)), 1.0)
    nvx = nvx * hs
    nvy = nvy * hs
    nvz = xp.clip(nvz, -p.climb_max, p.climb_max)
    npz, nvz = _band(xp, npz, nvz, p)
    return npx, npy, npz, nvx, nvy, nvz


def hover_step(
    pos: np.ndarray, vel: np.ndarray, waypoint: np.ndarray, wind: np.ndarray | None, p: Params
) -> tuple[np.ndarray, np.ndarray]:
    """One step of eq. (2) per axis within the envelope. Shapes ``(N, 3)``; wind ``(N, 2)``."""
    w = (None, None) if wind is None else (wind[:, 0], wind[:, 1])
    out = hover_cols(NUMPY, p, *pos.T, *vel.T, *waypoint.T, *w)
    return np.stack(out[:3], -1), np.stack(out[3:], -1)


# --------------------------------------------------------------------------- fixed wing
def fixed_wing_cols(xp, p: Params, px, py, pz, speed, heading, vz, wx, wy, wz, windx=None, windy=None,
                    cos_h=None, sin_h=None):
    """One step of the loitering autopilot in column form (see ``core.ops``).

    ``cos_h``, ``sin_h``: ``cos(heading)`` and ``sin(heading)`` if the caller has them (the
    compiled backend keeps them from the step before); computed here otherwise.

    Returns the new ``(px, py, pz, airspeed, heading, vertical speed)``.
    """
    dt = p.dt
    ex = wx - px
    ey = wy - py
    # Heading loop with the coordinated-turn rate limit a_max / V.
    err = xp.mod(xp.arctan2(ey, ex) - heading + math.pi, 2 * math.pi) - math.pi
    r_max = p.a_max / speed
    rate = xp.clip(p.inv_tau_psi * err, -r_max, r_max)
    # Speed loop: thrust acts along the flight path, so the position loop of (2) sees the
    # along-track error (x_ref - x) . (cos psi, sin psi); the velocity loop gives the lag. A
    # waypoint behind (turning round) asks for v_min: the tightest turn the airframe can fly.
    ch, sh = (xp.cos(heading), xp.sin(heading)) if cos_h is None else (cos_h, sin_h)
    v_cmd = xp.clip(p.inv_tau_x * (ex * ch + ey * sh), p.v_min, p.v_max)
    dv = xp.clip(p.inv_tau_v * (v_cmd - speed), -p.a_max, p.a_max)
    npx = px + dt * speed * ch
    npy = py + dt * speed * sh
    if windx is not None:
        npx, npy = wind_drift_cols(p, npx, npy, windx, windy)
    new_speed = xp.clip(speed + dt * dv, p.v_min, p.v_max)
    new_heading = xp.mod(heading + dt * rate + math.pi, 2 * math.pi) - math.pi
    # Vertical channel of eq. (2).
    uz = xp.clip(p.k_pos * (wz - pz) - p.inv_tau_v * vz, -p.a_max, p.a_max)
    z = pz + dt * vz
    nvz = xp.clip(vz + dt * uz, -p.climb_max, p.climb_max)
    npz, nvz = _band(xp, z, nvz, p)
    return npx, npy, npz, new_speed, new_heading, nvz


def fixed_wing_step(
    pos: np.ndarray,
    speed: np.ndarray,
    heading: np.ndarray,
    vz: np.ndarray,
    waypoint: np.ndarray,
    wind: np.ndarray | None,
    p: Params,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One step of the loitering autopilot. ``pos``/``waypoint`` ``(N, 3)``; others ``(N,)``.

    Returns new (pos, airspeed, heading, vertical speed).
    """
    w = (None, None) if wind is None else (wind[:, 0], wind[:, 1])
    px, py, pz, spd, head, nvz = fixed_wing_cols(NUMPY, p, *pos.T, speed, heading, vz, *waypoint.T, *w)
    return np.stack([px, py, pz], -1), spd, head, nvz


def fixed_wing_velocity_cols(xp, speed, heading, vz, cos_h=None, sin_h=None):
    """Ground-frame velocity columns ``(vx, vy, vz)`` of the fixed wing (no wind); ``cos_h``,
    ``sin_h`` as in :func:`fixed_wing_cols`."""
    if cos_h is None:
        return speed * xp.cos(heading), speed * xp.sin(heading), vz
    return speed * cos_h, speed * sin_h, vz


def fixed_wing_velocity(speed: np.ndarray, heading: np.ndarray, vz: np.ndarray) -> np.ndarray:
    """Ground-frame velocity ``(N, 3)`` of the fixed wing (no wind)."""
    return np.stack(fixed_wing_velocity_cols(NUMPY, speed, heading, vz), axis=-1)
