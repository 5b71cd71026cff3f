"""The controlled prey: eq. (1) driven by an external planar acceleration (an agent's action).

Scenario ``controlled`` (``uav_chase_env.games``): the prey is a double integrator whose
acceleration is the prey agent's action ``(ux, uy)`` in [-1, 1]^2 scaled by ``accel_max``
(its norm capped at ``accel_max``, so the limit does not depend on the direction), its speed
capped at ``v_max`` and its position kept inside the square map ``|x|, |y| <= bound`` (the
velocity component that would leave the map is zeroed at the wall). The integration is the
evasive prey's (``core.scenarios.evasive_prey_cols``): position with the old velocity, then
the velocity, so a prey that replays the evasive prey's accelerations drives its track.

With ``road`` (:func:`road_prey_cols`) the prey drives the road grid of the ``paper``
scenario instead: streets along both axes every ``block`` m through the origin, inside the
map. The action is ``(throttle, turn)``: the along-road acceleration ``throttle * accel_max``
and what to do at the next intersection, left (``turn < -1/3``), straight, or right
(``turn > 1/3``). A turn is taken at the intersection (a corner, not the paper's quarter
circle) only at a speed of at most ``v_turn`` [7.5 m/s]: a faster prey goes straight on, so it
must brake to turn. The prey does not reverse; it slows to ``ROAD_MIN_SPEED`` at the least
(which keeps its heading). Where a street ends at the map's edge the prey stops at the last
intersection until it turns.
"""


from __future__ import annotations

#: The road prey's lowest speed [m/s]: it never stops dead, so its velocity keeps its heading.
ROAD_MIN_SPEED = 0.01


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


def road_frame_cols(xp, p, ppx, ppy, pvx, pvy):
    """The road prey's frame: its heading ``(dx, dy)`` (a unit axis vector), its coordinate
    ``s`` along the heading [m] and that of the next intersection ahead (or the one it is at)
    [m]; ``node - s`` is the distance to it."""
    along_x = xp.maximum(pvx, -pvx) >= xp.maximum(pvy, -pvy)  # |vx| >= |vy|
    dx = xp.where(along_x, xp.where(pvx >= 0, 1.0, -1.0), 0.0)
    dy = xp.where(along_x, 0.0, xp.where(pvy >= 0, 1.0, -1.0))
    s = ppx * dx + ppy * dy
    node = xp.ceil(s / p.pc_block) * p.pc_block
    return dx, dy, s, node


def road_prey_cols(xp, p, ppx, ppy, pvx, pvy, throttle, turn):
    """One step of the road prey (see the module): new ``(px, py, vx, vy)`` [m, m/s].

    Args:
        throttle, turn: the action, already clipped to [-1, 1].
    """
    dx, dy, s, node = road_frame_cols(xp, p, ppx, ppy, pvx, pvy)
    speed = xp.hypot(pvx, pvy)
    ds = p.dt * speed  # eq. (1): the position moves with the old speed
    new_speed = xp.clip(speed + p.dt * p.pc_accel_max * throttle, ROAD_MIN_SPEED, p.pc_v_max)
    left, right = turn < -1.0 / 3.0, turn > 1.0 / 3.0
    turns = (s + ds >= node) & (left | right) & (speed <= p.pc_v_turn)
    ndx = xp.where(turns, xp.where(left, -dy, dy), dx)  # left of (dx, dy) is (-dy, dx)
    ndy = xp.where(turns, xp.where(left, dx, -dx), dy)
    rest = s + ds - node  # what is left of the step after the intersection [m]
    nodex = xp.where(dx != 0.0, node * dx, ppx)  # the intersection (exactly on both streets)
    nodey = xp.where(dy != 0.0, node * dy, ppy)
    npx = xp.where(turns, nodex + rest * ndx, ppx + ds * dx)
    npy = xp.where(turns, nodey + rest * ndy, ppy + ds * dy)
    new_speed = xp.where(turns, xp.minimum(new_speed, p.pc_v_turn), new_speed)
    edge = p.pc_edge  # the map's last intersections: a street ends there
    out = (npx > edge) | (npx < -edge) | (npy > edge) | (npy < -edge)
    new_speed = xp.where(out, ROAD_MIN_SPEED, new_speed)
    npx, npy = xp.clip(npx, -edge, edge), xp.clip(npy, -edge, edge)
    return npx, npy, new_speed * ndx, new_speed * ndy
