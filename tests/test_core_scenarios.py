"""Prey scenarios: the paper's road grid, limits, replay fidelity and malformed tracks."""

import math

import gymnasium as gym
import numpy as np
import pytest

from uav_chase_env.core import rng, scenarios

from .conftest import HOVER

DT = 0.1


def _keys(n=16):
    return rng.episode_keys(np.arange(n, dtype=np.uint64), np.zeros(n, dtype=np.uint64))


def _kin(pos):
    vel = scenarios.velocities_from_positions(pos, DT)
    acc = np.diff(vel[:, :-1], axis=1) / DT
    return vel, acc


def test_paper_route_profile():
    opt = scenarios.validate_options("paper", {})
    pos = scenarios.exogenous_tracks("paper", _keys(), 450, DT, opt)
    vel, acc = _kin(pos)
    speed = np.hypot(*np.moveaxis(vel[:, :-1], -1, 0))
    amag = np.hypot(*np.moveaxis(acc, -1, 0))
    # Always accelerating or braking at 3 m/s^2 (on arcs: centripetal 7.5^2/18.75 = 3).
    assert np.median(amag) == pytest.approx(3.0, abs=0.05)
    assert amag.max() < 3.0 * 1.2
    assert speed.min() >= 7.5 - 0.2 and speed.max() <= 25.0 + 1e-6
    # Moves left to right on the grid, within the rows.
    assert (pos[:, -1, 0] > pos[:, 0, 0] + 100).all()
    assert pos[..., 1].min() >= -19.0 and pos[..., 1].max() <= 200.0 + 19.0
    # At turns it slows to 7.5 m/s: speed minima recur.
    assert (speed < 8.0).sum(axis=1).min() > 5


@pytest.mark.parametrize("name", ["random", "stop_and_go"])
def test_other_scenarios_respect_limits(name):
    opt = scenarios.validate_options(name, {})
    pos = scenarios.exogenous_tracks(name, _keys(), 420, DT, opt)
    vel, acc = _kin(pos)
    speed = np.hypot(*np.moveaxis(vel[:, :-1], -1, 0))
    amag = np.hypot(*np.moveaxis(acc, -1, 0))
    assert speed.max() <= opt["v_max"] + 1e-6
    a_lim = opt.get("accel_max", opt.get("accel"))
    assert amag.max() <= a_lim * 1.05
    if name == "stop_and_go":
        assert (speed < 1e-6).any()  # it does stop


def test_tracks_depend_only_on_their_key():
    opt = scenarios.validate_options("paper", {})
    k = _keys(6)
    a = scenarios.exogenous_tracks("paper", k, 300, DT, opt)
    b = scenarios.exogenous_tracks("paper", k[[4, 1]], 300, DT, opt)
    np.testing.assert_array_equal(a[[4, 1]], b)
    assert not np.allclose(a[0], a[1])


def test_replay_follows_track_exactly(tmp_path):
    t = np.arange(120) * DT
    track = np.stack([5 * t + 0.3 * t**2, 20 * np.sin(0.2 * t)], 1)
    for source in (track, _csv(tmp_path, track)):
        env = gym.make(HOVER, pos_noise_var=0.0, vel_noise_var=0.0)
        _, info = env.reset(seed=1, options={"prey_trajectory": source})
        np.testing.assert_allclose(info["prey_pos"], track[0], atol=1e-9)
        for k in range(1, len(track)):
            _, _, term, trunc, info = env.step(np.zeros(3, np.float32))
            np.testing.assert_allclose(info["prey_pos"], track[k], atol=1e-9)
            np.testing.assert_allclose(
                info["prey_vel"], (track[min(k + 1, len(track) - 1)] - track[k]) / DT
                if k < len(track) - 1 else (track[-1] - track[-2]) / DT, atol=1e-9)
            if term:
                break
        assert trunc and not term and k == len(track) - 1


def _csv(tmp_path, track, header=True):
    p = tmp_path / "track.csv"
    lines = (["x,y"] if header else []) + [f"{x},{y}" for x, y in track]
    p.write_text("\n".join(lines))
    return str(p)


def test_replay_keyword_and_reset_option():
    track = np.stack([np.linspace(0, 60, 50), np.zeros(50)], 1)
    env = gym.make(HOVER, scenario="replay", prey_trajectory=track)
    _, info = env.reset(seed=0)
    assert np.allclose(info["prey_pos"], track[0])
    with pytest.raises(ValueError, match="prey_trajectory"):
        gym.make(HOVER, scenario="replay").reset(seed=0)


@pytest.mark.parametrize(
    "bad, why",
    [
        (np.zeros((10, 3)), "shape"),
        (np.zeros(10), "shape"),
        (np.zeros((2, 2)), "too short"),
        (np.array([[0.0, 0.0], [1.0, np.nan], [2.0, 0.0]]), "non-finite"),
        ([["a", "b"], ["c", "d"], ["e", "f"]], "numeric"),
        ("/nonexistent/track.csv", "no such file"),
    ],
)
def test_malformed_tracks_raise(bad, why):
    env = gym.make(HOVER)
    env.reset(seed=0)
    before = env.unwrapped.state.chaser_pos.copy()
    with pytest.raises(ValueError, match=why):
        env.reset(options={"prey_trajectory": bad})
    np.testing.assert_array_equal(before, env.unwrapped.state.chaser_pos)


def test_malformed_csv_files(tmp_path):
    p = tmp_path / "bad.csv"
    p.write_text("x,y\n1,2\n3,four\n5,6\n")
    with pytest.raises(ValueError, match="line 2 is not numeric"):
        scenarios.load_track(str(p), DT)
    p.write_text("1,2,3\n4,5,6\n7,8,9\n")
    with pytest.raises(ValueError, match="2 columns"):
        scenarios.load_track(str(p), DT)
    p.write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(ValueError, match="prey_trajectory"):
        scenarios.load_track(str(p), DT)


def test_evasive_prey_reacts_to_chaser():
    opt = scenarios.validate_options("evasive", {})
    pos = np.zeros((3, 2))
    vel = np.array([[10.0, 0.0]] * 3)
    chaser_xy = np.array([[1.0, 1.0], [-30.0, 5.0], [500.0, 500.0]])  # under it, near, far
    a = scenarios.evasive_accel(pos, vel, chaser_xy, 0.0, np.zeros((3, 2)), opt)
    assert a[0, 0] < -3.0  # brakes under the UAV
    assert a[1, 1] < 0.0 and a[1, 0] > 0.0  # chaser is behind-left: turns right, speeds up
    assert np.hypot(*a[2]) <= opt["accel_max"] * 0.7  # cruising: gentle


def test_random_heading_option():
    opt = scenarios.validate_options("stop_and_go", {"heading_random": False})
    pos = scenarios.exogenous_tracks("stop_and_go", _keys(4), 300, DT, opt)
    assert np.abs(pos[..., 1]).max() == 0.0
    assert math.isclose(pos[0, 0, 0], 0.0)


def test_tracks_with_impossible_speeds_are_refused():
    track = np.stack([np.linspace(0.0, 30.0, 40), np.zeros(40)], 1)  # 7.7 m/s
    jump = track.copy()
    jump[17:] += [5000.0, 0.0]  # a 5 km jump between samples 16 and 17
    with pytest.raises(ValueError, match="samples 16 and 17 imply 5.*replay_speed_max=60"):
        scenarios.load_track(jump, DT, speed_max=60.0)
    with pytest.raises(ValueError, match="prey_trajectory: samples 16 and 17"):
        gym.make(HOVER, scenario="replay", prey_trajectory=jump)
    env = gym.make(HOVER, scenario="replay", prey_trajectory=track)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="samples 16 and 17"):
        env.reset(options={"prey_trajectory": jump})
    assert env.reset(seed=0)[1]["prey_pos"].tolist() == track[0].tolist()  # the old track holds
    slow = gym.make(HOVER, scenario="replay", replay_speed_max=5.0)
    with pytest.raises(ValueError, match="replay_speed_max=5"):
        slow.reset(seed=0, options={"prey_trajectory": track})
    with pytest.raises(ValueError, match="samples 0 and 1"):
        gym.make(HOVER, scenario="replay", prey_trajectory=track, replay_speed_max=5.0)
