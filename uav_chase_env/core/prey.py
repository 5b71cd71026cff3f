"""The controlled prey: eq. (1) driven by an external planar acceleration (an agent's action).

Scenario ``controlled`` (``uav_chase_env.games``): the prey is a double integrator whose
acceleration is the prey agent's action ``(ux, uy)`` in [-1, 1]^2 scaled by ``accel_max``
(its norm capped at ``accel_max``, so the limit does not depend on the direction), its speed
capped at ``v_max`` and its position kept inside the square map ``|x|, |y| <= bound`` (the
velocity component that would leave the map is zeroed at the wall). The integration is the
evasive prey's (``core.scenarios.evasive_prey_cols``): position with the old velocity, then
the velocity, so a prey that replays the evasive prey's accelerations drives its track.
"""

from __future__ import annotations


def controlled_prey_cols(xp, p, ppx, ppy, pvx, pvy, ux, uy):
    """One step of the controlled prey: new ``(px, py, vx, vy)`` [m, m/s].

    Args:
        xp: the column namespace.
        p: the ``core.params.Params`` (reads ``dt``, ``pc_accel_max``, ``pc_v_max``,
            ``pc_bound``).
        ppx, ppy, pvx, pvy: the prey's position [m] and velocity [m/s] now.
        ux, uy: the action, already clipped to [-1, 1].
    """
    # Cap the norm: a diagonal action must not accelerate sqrt(2) times harder.
    un = xp.hypot(ux, uy)
    k = xp.where(un > 1.0, 1.0 / xp.maximum(un, 1e-12), 1.0)
    ax, ay = p.pc_accel_max * ux * k, p.pc_accel_max * uy * k
    nvx, nvy = pvx + p.dt * ax, pvy + p.dt * ay
    sp = xp.hypot(nvx, nvy)
    s = xp.where(sp > p.pc_v_max, p.pc_v_max / xp.maximum(sp, 1e-12), 1.0)
    nvx, nvy = nvx * s, nvy * s
    npx, npy = ppx + p.dt * pvx, ppy + p.dt * pvy
    # Map walls: clamp the position, stop the motion into the wall.
    b = p.pc_bound
    nvx = xp.where(((npx >= b) & (nvx > 0)) | ((npx <= -b) & (nvx < 0)), 0.0, nvx)
    nvy = xp.where(((npy >= b) & (nvy > 0)) | ((npy <= -b) & (nvy < 0)), 0.0, nvy)
    return xp.clip(npx, -b, b), xp.clip(npy, -b, b), nvx, nvy
