"""Camera models in column form: where the camera looks, and whether the prey is in its cone.

Written once over columns (one value per sub-env: ``(N,)`` arrays, Python floats, or compiled
scalars) and an ``xp`` namespace (``core.ops``), like ``core.chaser``: the NumPy driver runs
them as they are and the compiled driver compiles them (``core.numba_kernels.columns``). The
constants come from ``core.params.Params``. All vectors are world-frame (x east, y north, z up).

Cameras (``ChaseConfig.camera``):

* ``"nadir"``: the paper's stabilised downward cone, boresight ``(0, 0, -1)``. Its in-view test
  keeps the paper's footprint arithmetic ``d <= z tan(alpha/2)`` (``reward.fov_cols``) bit for
  bit.
* ``"body"``: fixed to the airframe, looking along the body's down axis. Rotor thrust and
  wing lift are along the body's up axis, and the airframe's specific force is
  ``f = a + (0, 0, g)``, so the boresight is the unit vector along ``-(a_x, a_y, g + a_z)``
  with ``a`` the chaser's acceleration over the step, ``(v_new - v_old) / dt``, for both
  airframes (the fixed wing's ``v`` is its ground velocity, so ``a`` holds the coordinated
  turn's lateral ``V psi_dot``, the along-track ``dV/dt`` and the vertical acceleration). A
  hover chaser accelerating forward tilts nose down and its camera looks backward; a fixed
  wing banked by ``atan(V psi_dot / g)`` looks away from its turn centre. The vertical
  specific force is floored at ``MIN_LIFT_G * g``: thrust and lift are one-signed, and the
  altitude band's hard stop (an instant vertical deceleration) must not flip the camera up.
* ``"gimbal"``: a pan/tilt gimbal under the airframe, stabilised in the world frame (pan is
  the azimuth from +x, counter-clockwise; tilt the angle from nadir). It slews toward a
  pointing set point, a ground offset ``(ox, oy)`` from the point beneath the chaser, at most
  ``gimbal_rate_max`` per axis (pan the short way round), with tilt within
  ``[0, gimbal_tilt_max]``.

Step convention: the step's cone test looks from the chaser's position *after* the step, along
the boresight the step ends with: for ``"body"`` the acceleration of that step, for
``"gimbal"`` the angles it reached during it. At reset the camera is at rest (nadir boresight,
gimbal at pan = tilt = 0).

In-view test (every camera but ``"nadir"``, which is the same test in the paper's form): the
angle between the boresight ``b`` and the camera-to-prey vector ``v`` is at most
``fov_deg / 2`` and the slant range ``|v|`` at most ``max_range``. Its two reward quantities
generalise the footprint's: ``d`` is the prey's distance from the boresight axis and ``r`` the
cone's radius at the prey's depth ``b . v`` (``r = (b . v) tan(alpha / 2)``), so ``d / r`` is
``tan(off-axis angle) / tan(alpha / 2)`` (the angle capped at ``MAX_OFF_AXIS_DEG``); for a nadir
boresight they are the planar distance and the footprint radius.
"""

from __future__ import annotations

import math

from uav_chase_env.core.buildings import line_of_sight_cols
from uav_chase_env.core.reward import fov_cols

#: Standard gravity [m/s^2].
G = 9.81

#: Floor of the vertical specific force, in g (see the module docstring).
MIN_LIFT_G = 0.05

#: Largest off-axis angle ``d / r`` measures [deg]: a prey beside or behind the camera counts
#: as this far off the boresight, so that ``d / r`` stays finite (at most
#: ``tan(89 deg) / tan(alpha / 2)``, 33 for the default 120 deg cone) and grows with the angle.
MAX_OFF_AXIS_DEG = 89.0
_MIN_COS = math.cos(math.radians(MAX_OFF_AXIS_DEG))

#: The nadir boresight.
NADIR = (0.0, 0.0, -1.0)

#: Gimbal state columns: pan [rad], tilt [rad], their rates over the last step [rad/s].
GIMBAL_STATE = 4

#: Action entries per camera: the waypoint (3), and with the gimbal its pointing set point (2).
ACTION_SIZES = {"nadir": 3, "body": 3, "gimbal": 5}

_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------- boresights
def body_boresight_cols(xp, dvx, dvy, dvz, dt):
    """Unit boresight of the body-fixed camera from the step's velocity change ``dv`` [m/s].

    ``-(a_x, a_y, g + a_z) / |.|`` with ``a = dv / dt`` and ``g + a_z`` floored at
    ``MIN_LIFT_G g`` (see the module docstring).
    """
    ax = dvx / dt
    ay = dvy / dt
    fz = xp.maximum(G + dvz / dt, MIN_LIFT_G * G)
    n = xp.sqrt(ax * ax + ay * ay + fz * fz)
    return -ax / n, -ay / n, -fz / n


def gimbal_boresight_cols(xp, pan, tilt):
    """Unit boresight of the gimbal at ``pan``, ``tilt`` [rad]."""
    s = xp.sin(tilt)
    return s * xp.cos(pan), s * xp.sin(pan), -xp.cos(tilt)


def gimbal_step_cols(xp, p, pan, tilt, ox, oy, cz):
    """One step of the gimbal toward the ground point ``(ox, oy)`` [m] off the point beneath
    the camera at altitude ``cz`` [m].

    The set point is ``tilt = atan(|o| / z)`` (capped at ``gimbal_tilt_max``) and
    ``pan = atan2(oy, ox)`` (held where ``o = 0``: nadir has no azimuth); each axis moves at
    most ``gimbal_rate_max * dt``, pan the short way round.

    Returns:
        The new ``(pan, tilt, pan_rate, tilt_rate)`` [rad, rad/s], pan in ``[-pi, pi)``.
    """
    rho = xp.hypot(ox, oy)
    tilt_cmd = xp.minimum(xp.arctan2(rho, cz), p.tilt_max)
    pan_err = xp.mod(xp.arctan2(oy, ox) - pan + math.pi, _TWO_PI) - math.pi
    d_pan = xp.clip(xp.where(rho > 0.0, pan_err, 0.0), -p.gimbal_step, p.gimbal_step)
    d_tilt = xp.clip(tilt_cmd - tilt, -p.gimbal_step, p.gimbal_step)
    new_pan = xp.mod(pan + d_pan + math.pi, _TWO_PI) - math.pi
    return new_pan, tilt + d_tilt, d_pan / p.dt, d_tilt / p.dt


def look_cols(xp, p, v_old, v_new, cz, gim, aim):
    """Where the camera looks at the end of a step, and the gimbal's new state.

    Args:
        v_old, v_new: the chaser's velocity before and after the step, 3-tuples [m/s].
        cz: the chaser's altitude after the step [m].
        gim: ``(pan, tilt, pan_rate, tilt_rate)`` before the step (read by ``"gimbal"``).
        aim: the pointing entries of the action ``(a3, a4)`` in [-1, 1] (read by
            ``"gimbal"``): the set point is ``max_offset`` times them.

    Returns:
        The unit boresight 3-tuple, and the gimbal state (``gim`` itself but for ``"gimbal"``).
    """
    if p.cam_body:
        bore = body_boresight_cols(xp, v_new[0] - v_old[0], v_new[1] - v_old[1], v_new[2] - v_old[2], p.dt)
        return bore, gim
    if p.cam_gimbal:
        g = gimbal_step_cols(xp, p, gim[0], gim[1], aim[0] * p.max_offset, aim[1] * p.max_offset, cz)
        return gimbal_boresight_cols(xp, g[0], g[1]), g
    return NADIR, gim


# --------------------------------------------------------------------------- in-view test
def cone_cols(xp, p, bx, by, bz, cx, cy, cz, px, py):
    """The cone test of boresight ``b`` from camera ``c`` at the ground point ``p``.

    Returns:
        ``d`` (the prey's distance from the boresight axis [m]), ``r`` (the cone's radius at
        the prey's depth [m]), both with the off-axis angle capped at ``MAX_OFF_AXIS_DEG``, and
        the in-view flag (off-axis angle <= fov/2, slant range <= max_range).
    """
    vx = px - cx
    vy = py - cy
    vz = -cz  # the prey is on the ground
    along = bx * vx + by * vy + bz * vz  # depth along the boresight [m]
    dist_sq = vx * vx + vy * vy + vz * vz
    dist = xp.sqrt(dist_sq)
    # cos(angle) = along / |v| >= cos(fov / 2) > 0 (fov < 180 deg)
    inside = along >= dist * p.cos_half
    if p.limited_range:
        inside = inside & (dist_sq <= p.range_sq)
    along = xp.maximum(along, _MIN_COS * dist)  # the angle capped at MAX_OFF_AXIS_DEG
    d = xp.sqrt(xp.maximum(dist_sq - along * along, 0.0))
    r = along * p.tan
    return d, r, inside


def nadir_cols(xp, p, cx, cy, cz, px, py):
    """The nadir camera's test in the paper's footprint form (``reward.fov_cols``, the exact
    arithmetic of the default model), plus the slant range when it is limited."""
    d, r, inside = fov_cols(xp, cx, cy, cz, px, py, p.tan)
    if p.limited_range:
        inside = inside & (d * d + cz * cz <= p.range_sq)
    return d, r, inside


def sight_cols(xp, p, bore, cx, cy, cz, px, py, heights):
    """What the camera looking along ``bore`` from ``(cx, cy, cz)`` sees of the ground point
    ``(px, py)``.

    Args:
        heights: the episode's building heights, indexable by box (see
            ``buildings.line_of_sight_cols``; read only with buildings).

    Returns:
        ``(d, r, in_fov, clear, visible)``: the cone test (:func:`cone_cols`), whether the line
        of sight clears every building, and both (``in_fov`` itself without buildings).
    """
    if p.cam_body or p.cam_gimbal:
        d, r, inside = cone_cols(xp, p, bore[0], bore[1], bore[2], cx, cy, cz, px, py)
    else:
        d, r, inside = nadir_cols(xp, p, cx, cy, cz, px, py)
    if p.occlusion:
        clear = line_of_sight_cols(xp, p, cx, cy, cz, px, py, heights)
        return d, r, inside, clear, inside & clear
    return d, r, inside, True, inside
