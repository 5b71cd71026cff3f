"""The frame dict the envs hand to the renderer, and the helpers that build parts of it.

A frame describes one step of one (sub-)env, every position in world metres:

| key | value |
|---|---|
| ``t`` | time since reset [s] |
| ``step`` | steps since reset |
| ``chaser_pos``, ``chaser_vel`` | ``(3,)`` chaser position (x, y, altitude) and velocity |
| ``prey_pos`` | ``(2,)`` true prey position |
| ``prey_track`` | ``(K+1, 2)`` true prey positions of the whole episode (index = step) |
| ``measurements`` | ``(k, 2)`` the valid measured prey positions in the observation, newest first |
| ``measurement_ages`` | ``(k,)`` their ages [s] |
| ``fov_radius`` | radius of the camera footprint on the ground [m] |
| ``in_fov`` | whether the prey is inside the footprint |
| ``waypoint`` | ``(3,)`` the commanded waypoint |
| ``prediction`` | ``(k, 2)`` the policy's predicted prey position(s) or ``None`` |
| ``camera_dir`` | ``(3,)`` the camera's world-frame unit boresight |
| ``fov_deg`` | the camera's full cone angle [deg] |
| ``visible`` | whether the prey is in the cone and in line of sight |
| ``line_of_sight_clear`` | whether no building stands between the camera and the prey |
| ``buildings`` | ``(K, 5)`` boxes ``[x_min, y_min, x_max, y_max, height]`` [m] |

Only ``chaser_pos``, ``prey_pos``, ``fov_radius`` and ``in_fov`` are required by
:class:`~uav_chase_env.rendering.ChaseRenderer`; the others are drawn when present.
"""

from __future__ import annotations

from typing import Any

import numpy as np

REQUIRED_KEYS = ("chaser_pos", "prey_pos", "fov_radius", "in_fov")


def state_frame(state, model, i: int, obs: np.ndarray, prediction: Any = None) -> dict[str, Any]:
    """The frame of sub-env ``i`` of a simulator state (``core.sim``): ``obs`` is its
    observation, ``prediction`` a chaser-relative prediction as :func:`world_prediction`
    takes it (what the single and the vector env draw alike)."""
    from uav_chase_env.core import observation, sim

    step = int(state.t[i])
    k = model.P + step
    slots = observation.slot_view(obs, model.H)
    valid = slots[:, observation.MEAS_VALID] > 0
    rel = slice(observation.REL_X, observation.REL_Y + 1)
    return {
        "t": float(step * model.dt),
        "step": step,
        "chaser_pos": state.chaser_pos[i].copy(),
        "chaser_vel": state.chaser_vel[i].copy(),
        "prey_pos": state.prey_pos[i, k % state.W].copy(),
        "prey_track": sim.full_track(state, model, i)[model.P: model.P + int(state.ep_len[i]) + 1],
        "measurements": slots[:, rel][valid] + state.chaser_pos[i, :2],
        "measurement_ages": slots[:, observation.MEAS_AGE][valid].astype(np.float64),
        "fov_radius": float(state.chaser_pos[i, 2] * model.tan),
        "in_fov": bool(state.in_fov_hist[i, k % state.W]),
        "waypoint": state.waypoint[i].copy(),
        "prediction": world_prediction(prediction, state.chaser_pos[i]),
        **camera_frame(state, model, i),
    }


def camera_frame(state, model, i: int) -> dict[str, Any]:
    """The camera's frame entries of sub-env ``i`` of a simulator state (``core.sim``).

    ``in_fov`` is the cone test alone (the FOV ring of the state records visibility)."""
    from uav_chase_env.core import buildings
    from uav_chase_env.core.camera import sight_cols
    from uav_chase_env.core.ops import SCALAR

    px, py = state.prey[i, (model.P + int(state.t[i])) % state.W, :2].tolist()
    cx, cy, cz = state.chaser_pos[i].tolist()
    _, _, inside, clear, visible = sight_cols(SCALAR, model.params, state.camera_dir[i].tolist(), cx, cy, cz,
                                              px, py, state.heights[i].tolist())
    return {
        "camera_dir": state.camera_dir[i].copy(),
        "fov_deg": model.cfg.fov_deg,
        "in_fov": bool(inside),
        "visible": bool(visible),
        "line_of_sight_clear": bool(clear),
        "buildings": buildings.boxes(model.footprints, state.heights[i]),
    }


def world_prediction(relative: Any, chaser_pos: np.ndarray) -> np.ndarray | None:
    """World positions ``(k, 2)`` of a chaser-relative prediction, or ``None``.

    Args:
        relative: ``None``, or the policy's predicted prey position(s) relative to the chaser's
            planar position, ``(2,)`` or ``(k, 2)`` [m] (what ``env.unwrapped.policy_prediction``
            holds when an evaluator sets it).
        chaser_pos: ``(2,)`` or ``(3,)`` chaser position [m].

    Returns:
        ``relative + chaser_pos[:2]`` with non-finite rows dropped (``None`` if none is left).

    Raises:
        ValueError: if ``relative`` is not numeric or not of shape ``(2,)`` / ``(k, 2)``.
    """
    if relative is None:
        return None
    try:
        rel = np.asarray(relative, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"policy_prediction must be None or a numeric (2,) / (k, 2) array, got {type(relative).__name__}"
        ) from None
    if rel.shape == (2,):
        rel = rel[None]
    if rel.ndim != 2 or rel.shape[1] != 2:
        raise ValueError(f"policy_prediction must have shape (2,) or (k, 2), got {rel.shape}")
    rel = rel[np.isfinite(rel).all(axis=1)]
    if rel.shape[0] == 0:
        return None
    return rel + np.asarray(chaser_pos, dtype=np.float64)[:2]


def check_frame(frame: dict[str, Any]) -> None:
    """Raise ``ValueError`` naming the first required key missing from ``frame``."""
    if not isinstance(frame, dict):
        raise ValueError(f"frame must be a dict, got {type(frame).__name__}")
    missing = [k for k in REQUIRED_KEYS if k not in frame]
    if missing:
        raise ValueError(f"frame is missing key(s) {missing}; required: {list(REQUIRED_KEYS)}")
