"""Cameras and buildings: the NumPy and the compiled backends run the same model.

Every camera x occlusion x airframe: episodes of both backends agree (the floats to rounding,
the flags exactly), and the compiled path refuses none of them."""

import math

import numpy as np
import pytest

from uav_chase_env import backends
from uav_chase_env.envs import UAVChaseEnv, UAVChaseVectorEnv

pytest.importorskip("numba")

CASES = [(cam, occ, air) for cam in ("nadir", "body", "gimbal") for occ in (False, True)
         for air in ("hover", "fixed_wing")]
FLOAT_KEYS = ("chaser_pos", "prey_pos", "distance", "fov_radius", "camera_dir")
BOOL_KEYS = ("in_fov", "line_of_sight_clear", "visible", "measurement_valid")


def _kw(cam, occ, air):
    kw = {"camera": cam, "occlusion": occ, "airframe": air, "lost_time": math.inf, "fov_gated": True}
    if occ:
        kw["building_height_range"] = (20.0, 40.0)  # tall: the line of sight is often blocked
    return kw


def _pursuit(obs, n_act, g):
    """Toward a point 30 m north-east of the newest measurement (a slanted line of sight, which
    buildings can block) with the gimbal at the measurement, plus noise."""
    a = np.zeros(n_act)
    a[:2] = (obs[8:10] + 30.0) / 50.0
    if n_act == 5:
        a[3:] = obs[8:10] / 50.0
    return np.clip(a + 0.3 * g.standard_normal(n_act), -1, 1)


def _single_episode(backend, kw, actions=None, seed=3, steps=80):
    """An episode: its rows and buildings, and the actions it took (pursuit from the
    observations, or ``actions`` replayed: the same inputs for both backends)."""
    env = UAVChaseEnv(backend=backend, **kw)
    obs, info = env.reset(seed=seed)
    rows, taken = [(obs, 0.0, info)], []
    g = np.random.default_rng(seed)
    for k in range(steps):
        a = _pursuit(obs, env.action_space.shape[0], g) if actions is None else actions[k]
        obs, rew, _, _, info = env.step(a)
        rows.append((obs, rew, info))
        taken.append(a)
    return rows, env.unwrapped.buildings, taken, env.unwrapped.config


@pytest.mark.parametrize("cam, occ, air", CASES)
def test_backends_agree_for_every_camera_occlusion_and_airframe(cam, occ, air):
    kw = _kw(cam, occ, air)
    ref, b_ref, actions, cfg = _single_episode("numpy", kw)
    assert backends.compiled_unsupported(cfg) is None
    got, b_got, _, _ = _single_episode("numba", kw, actions)
    np.testing.assert_array_equal(b_ref, b_got)  # the same draws
    hidden = seen = 0
    for (o1, r1, i1), (o2, r2, i2) in zip(ref, got, strict=True):
        np.testing.assert_allclose(o2, o1, rtol=1e-5, atol=1e-5)  # float32 observations
        assert r2 == pytest.approx(r1, rel=1e-9, abs=1e-9)
        for k in FLOAT_KEYS:
            np.testing.assert_allclose(i2[k], i1[k], rtol=1e-9, atol=1e-9, err_msg=k)
        for k in BOOL_KEYS:
            assert i2[k] == i1[k], k
        hidden += not i1["line_of_sight_clear"]
        seen += i1["visible"]
    assert seen > 0
    if occ:
        assert hidden > 0  # buildings blocked the line of sight in this episode


@pytest.mark.parametrize("cam", ["body", "gimbal"])
def test_backends_agree_in_the_vector_env_with_buildings(cam):
    kw = _kw(cam, True, "hover")
    out = {}
    for backend in ("numpy", "numba"):
        env = UAVChaseVectorEnv(4, backend=backend, lost_time=1.0, **{k: v for k, v in kw.items()
                                                                       if k != "lost_time"})
        obs, _ = env.reset(seed=11)
        rec = [obs]
        for a in np.random.default_rng(5).uniform(-1, 1, (60, 4, env.single_action_space.shape[0])):
            obs, rew, term, trunc, info = env.step(a)
            rec.append((obs, rew, term, info["visible"], info["camera_dir"]))
        out[backend] = rec
    for a, b in zip(out["numpy"][1:], out["numba"][1:], strict=True):
        np.testing.assert_allclose(b[0], a[0], rtol=1e-5, atol=1e-5)
        np.testing.assert_allclose(b[1], a[1], rtol=1e-9, atol=1e-9)
        np.testing.assert_array_equal(b[2], a[2])
        np.testing.assert_array_equal(b[3], a[3])
        np.testing.assert_allclose(b[4], a[4], rtol=1e-9, atol=1e-9)
