"""The chase's step, start state and measurement delivery as pure column functions.

One source for every execution path: the NumPy driver (``core.sim``) runs these functions
over ``(N,)`` arrays (vector env) or Python floats (single env) with ``core.ops``'s
namespaces; the compiled driver (``core.numba_kernels.sim``) compiles them and runs them over
scalars in its loop over sub-envs. The drivers own only the memory: where the state lives,
the rings, the blocks of pre-drawn randomness, the info buffers. Constants come from a
``core.params.Params`` (a NamedTuple, or its record when compiled); flags such as
``p.fixed_wing`` are ordinary branches on constants.

Timeline of one sub-env (``t`` counts steps since reset). The prey track is indexed from
``P`` samples before t = 0 (sample ``P + t`` is time t), so the first observation already
holds H delayed measurements. Within a step: the action becomes a waypoint, the prey moves
(the evasive prey reacts to the chaser's current position), the chaser moves, ``t``
advances, the camera turns (``core.camera``), what it sees is evaluated on the new true state
(its cone and, with buildings, the line of sight: "visible"), the measurement of step ``t`` is
delivered (captured at step ``t - n - jitter``), and the reward and episode end follow.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from uav_chase_env.core.camera import NADIR, look_cols, sight_cols
from uav_chase_env.core.chaser import (
    action_to_waypoint_cols,
    fixed_wing_cols,
    fixed_wing_velocity_cols,
    hover_cols,
    waypoint_to_action_cols,
    wind_drift_cols,
)
from uav_chase_env.core.prey import controlled_prey_cols, road_prey_cols
from uav_chase_env.core.reward import combine_values, term_values_cols
from uav_chase_env.core.scenarios import evasive_prey_cols

_TWO_PI = 2.0 * math.pi


class Advance(NamedTuple):
    """The columns a step produces (each an ``(N,)`` array or a scalar)."""

    t: object  # steps since reset, after the step
    wp: tuple  # waypoint (x, y, z) [m]
    pos: tuple  # chaser position (x, y, z) [m]
    vel: tuple  # chaser ground velocity (vx, vy, vz) [m/s]
    fw: tuple  # fixed wing (airspeed [m/s], heading [rad], cos, sin of the heading)
    prey: tuple  # prey (x, y, vx, vy) after the step [m, m/s]
    d: object  # planar chaser-prey distance [m]
    r: object  # footprint radius [m] (for a tilted camera: the cone's radius at the prey)
    inside: object  # prey inside the camera's cone
    bore: tuple  # the camera's world-frame unit boresight after the step
    gim: tuple  # the gimbal's (pan, tilt, pan rate, tilt rate) after the step [rad, rad/s]
    clear: object  # no building between the camera and the prey
    visible: object  # inside and clear: what gates measurements, the reward and the loss rule
    terms: tuple  # raw reward terms in ``reward.TERMS`` order
    reward: object
    oov: object  # consecutive out-of-view steps
    terminated: object
    truncated: object


def advance(xp, p, t, ep_len, a, last_a, cpos, cvel, fw, prey_now, prey_next, weave, wind, oov,
            prey_a, gim, aim, heights) -> Advance:
    """One step of the chase: physics, camera, FOV and line of sight, reward and episode end.

    Args:
        xp: the column namespace (``core.ops.NUMPY``, ``core.ops.SCALAR`` or the compiled one).
        p: the ``core.params.Params`` of the config.
        t: steps since reset, before this step; ``ep_len``: the episode's horizon [steps].
        a, last_a: this and the previous clipped action, 3-tuples of columns.
        cpos, cvel: chaser position and velocity, 3-tuples.
        fw: ``(airspeed, heading, cos heading, sin heading)`` of the fixed wing (any values
            for the hover chaser).
        prey_now: the prey ``(x, y, vx, vy)`` now (read by the evasive prey only).
        prey_next: the prey after the step from its track (exogenous scenarios; any values
            for the evasive prey, which is integrated here).
        weave: ``(frequency, phase)`` of the evasive prey; ``wind``: ``(wx, wy)`` [m/s] (read
            only if ``p.wind_on``).
        oov: consecutive out-of-view (not visible) steps so far.
        prey_a: the controlled prey's action ``(ux, uy)`` in [-1, 1] (read only if
            ``p.controlled``).
        gim: the gimbal's ``(pan, tilt, pan rate, tilt rate)`` (read with ``camera="gimbal"``).
        aim: the action's pointing entries ``(a3, a4)`` (read with ``camera="gimbal"``).
        heights: the episode's building heights, ``heights[k]`` those of box ``k`` (read with
            buildings).
    """
    cx, cy, cz = cpos
    wp = action_to_waypoint_cols(p, a[0], a[1], a[2], cx, cy)
    if p.evasive:  # reacts to where the chaser is now
        prey_next = evasive_prey_cols(
            xp, prey_now[0], prey_now[1], prey_now[2], prey_now[3], cx, cy, t * p.dt, weave[0], weave[1],
            p.dt, (p.ev_accel_max, p.ev_cruise_speed, p.ev_react_radius, p.ev_brake_radius, p.ev_v_max))
    if p.controlled:  # the prey agent's action
        if p.pc_road:
            prey_next = road_prey_cols(xp, p, prey_now[0], prey_now[1], prey_now[2], prey_now[3],
                                       prey_a[0], prey_a[1])
        else:
            prey_next = controlled_prey_cols(xp, p, prey_now[0], prey_now[1], prey_now[2], prey_now[3],
                                             prey_a[0], prey_a[1])
    if p.fixed_wing:
        npx, npy, npz, spd, head, nvz = fixed_wing_cols(
            xp, p, cx, cy, cz, fw[0], fw[1], cvel[2], wp[0], wp[1], wp[2], None, None, fw[2], fw[3])
        sh, ch = xp.sincos(head)
        vel = fixed_wing_velocity_cols(xp, spd, head, nvz, ch, sh)
        fw = (spd, head, ch, sh)
    else:
        npx, npy, npz, nvx, nvy, nvz = hover_cols(
            xp, p, cx, cy, cz, cvel[0], cvel[1], cvel[2], wp[0], wp[1], wp[2], None, None)
        vel = (nvx, nvy, nvz)
    # The wind's drift is added here, not passed in: one compiled version of each airframe.
    if p.wind_on:
        npx, npy = wind_drift_cols(p, npx, npy, wind[0], wind[1])
    pos = (npx, npy, npz)
    t = t + 1
    bore, gim = look_cols(xp, p, cvel, vel, pos[2], gim, aim)
    d, r, inside, clear, visible = sight_cols(xp, p, bore, pos[0], pos[1], pos[2], prey_next[0],
                                              prey_next[1], heights)
    terms = term_values_cols(xp, d, r, visible, pos[2], a, last_a, p.alt_min, p.alt_band)
    rew = combine_values(terms, p.weights)
    oov = xp.where(visible, 0, oov + 1)
    return Advance(t, wp, pos, vel, fw, prey_next, d, r, inside, bore, gim, clear, visible, terms, rew, oov,
                   oov >= p.n_lost, t >= ep_len)


def start_chaser(xp, p, u0, u1, u2, u3, p0x, p0y, vpx, vpy):
    """The chaser's start state above the prey at ``alt_start``, matching its velocity,
    perturbed by ``init_offset`` / ``init_heading_range`` / ``init_speed_range``.

    Args:
        u0..u3: the episode's four ``Stream.INIT`` uniforms in [0, 1).
        p0x, p0y, vpx, vpy: the prey's position and velocity at t = 0.

    Returns:
        ``(x, y, airspeed, heading, cos heading, sin heading, vx, vy)``; z is ``alt_start``,
        the vertical speed 0.
    """
    rad = p.init_offset * xp.sqrt(u0)  # uniform in the disc
    ang = _TWO_PI * u1
    cx = p0x + rad * xp.cos(ang)
    cy = p0y + rad * xp.sin(ang)
    head = xp.arctan2(vpy, vpx) + p.init_heading * (2 * u2 - 1)
    speed = xp.clip(xp.hypot(vpx, vpy) + p.init_speed * (2 * u3 - 1), p.v_min, p.v_max)
    sh, ch = xp.sincos(head)
    vx, vy, _ = fixed_wing_velocity_cols(xp, speed, head, 0.0, ch, sh)
    return cx, cy, speed, head, ch, sh, vx, vy


class Start(NamedTuple):
    """The columns of a sub-env's state at reset (see :func:`start_state`)."""

    pos: tuple  # chaser (x, y, z) [m], z = alt_start
    vel: tuple  # chaser (vx, vy, vz) [m/s], vz = 0
    fw: tuple  # fixed wing (airspeed [m/s], heading [rad], cos, sin of the heading)
    bore: tuple  # the camera at rest: the nadir
    gim: tuple  # the gimbal at rest (pan, tilt, pan rate, tilt rate)
    visible: object  # the prey visible at t = 0 through the camera at rest
    oov: object  # consecutive out-of-view steps: 0 if visible, else 1
    wp: tuple  # the waypoint: the chaser's own position (hold)
    last_action: tuple  # the hold action, the "previous" action of the first step's smoothness


def start_state(xp, p, u0, u1, u2, u3, p0x, p0y, vpx, vpy, heights) -> Start:
    """A sub-env's state at reset: the chaser of :func:`start_chaser` at ``alt_start`` without
    vertical speed, the camera at rest (steady flight, gimbal at nadir), what it sees of the prey
    at t = 0 (the pre-roll before it counts as in view: the track is handed over established),
    and the hold-position waypoint and action.

    Args:
        u0..u3: the episode's four ``Stream.INIT`` uniforms in [0, 1).
        p0x, p0y, vpx, vpy: the prey's position and velocity at t = 0.
        heights: the episode's building heights (as :func:`advance` takes them).
    """
    cx, cy, speed, head, ch, sh, vx, vy = start_chaser(xp, p, u0, u1, u2, u3, p0x, p0y, vpx, vpy)
    cz = 0.0 * cx + p.alt_start  # (columns of cx's shape; exactly alt_start)
    vz = 0.0 * cx + 0.0  # (+0.0, whatever the sign of cx)
    _, _, _, _, visible = sight_cols(xp, p, NADIR, cx, cy, cz, p0x, p0y, heights)
    return Start((cx, cy, cz), (vx, vy, vz), (speed, head, ch, sh), NADIR, (0.0, 0.0, 0.0, 0.0), visible,
                 xp.where(visible, 0, 1), (cx, cy, cz), waypoint_to_action_cols(xp, p, cx, cy, cz, cx, cy))


def sensing_row(p, t):
    """The episode's sensing row whose measurement is delivered at step ``t``: the reset delivers
    rows ``0 .. H - 1`` (the pre-roll fills the observation's ``H`` slots), step ``t`` row
    ``t + H - 1``."""
    return t + (p.H - 1)


def delivery_step(p, row):
    """The step at which sensing row ``row`` is delivered (the inverse of :func:`sensing_row`; the
    pre-roll's rows come out at steps ``-(H - 1) .. 0``)."""
    return row - (p.H - 1)


def capture_index(p, t, jit):
    """Prey-track sample captured by the measurement delivered at step ``t`` with ``jit``
    extra steps of delay."""
    return p.P + t - p.n - jit


def measurement(xp, p, noise, drop, jit, prey_c, in_fov_c):
    """The measurement delivered with sensing row ``(noise, drop, jit)`` of the prey sample
    ``prey_c`` (x, y, vx, vy) captured when its in-view flag was ``in_fov_c`` (eq. (8)).

    Returns:
        ``(slot, valid)``: the slot's six values ``(x, y, vx, vy, valid 0/1, age [s])`` as
        stored in the measurement ring, and the validity flag (no dropout and, with
        ``fov_gated``, the prey was in view at capture).
    """
    valid = (drop == 0.0) & (in_fov_c | (not p.gated))
    slot = (noise[0] + prey_c[0], noise[1] + prey_c[1], noise[2] + prey_c[2], noise[3] + prey_c[3],
            xp.to_float(valid), (p.n + jit) * p.dt)
    return slot, valid
