"""Sensing: the delay of eq. (8), noise statistics, dropouts, jitter, FOV gating; the NumPy rows' values."""

import hashlib

import gymnasium as gym
import numpy as np
import pytest

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import observation, rng, sensing

from .conftest import HOVER


def _slots(obs, env):
    return observation.slot_view(obs, env.unwrapped.model.H)


def _run(env, steps, seed=0, action=None):
    obs, info = env.reset(seed=seed)
    out = [(obs, info)]
    for _ in range(steps):
        a = np.zeros(3, np.float32) if action is None else action(obs, info)
        obs, _, term, trunc, info = env.step(a)
        out.append((obs, info))
        if term or trunc:
            break
    return out


def _follow(obs, info):
    # chase the newest measurement (keeps the prey in view for these tests)
    s = obs[8:10] / 50.0
    return np.array([s[0], s[1], -0.6], np.float32)


def test_noise_free_measurement_is_the_delayed_truth():
    env = gym.make(HOVER, pos_noise_var=0.0, vel_noise_var=0.0, delay=0.7)
    n = 7
    hist = _run(env, 60, action=_follow)
    for k in range(n + 4, len(hist)):
        obs, info = hist[k]
        s = _slots(obs, env)
        past = hist[k - n][1]
        np.testing.assert_allclose(s[0, :2] + info["chaser_pos"][:2], past["prey_pos"], atol=1e-4)
        np.testing.assert_allclose(s[0, 2:4], past["prey_vel"], atol=1e-5)
        np.testing.assert_allclose(s[:, 5], 0.7 + 0.1 * np.arange(8), atol=1e-6)
        assert s[:, 4].all()
        # older slots are older deliveries
        older = hist[k - n - 3][1]["prey_pos"]
        np.testing.assert_allclose(s[3, :2] + info["chaser_pos"][:2], older, atol=1e-4)


def test_noise_variance_matches_config():
    env = gym.make(HOVER, pos_noise_var=5.0, vel_noise_var=2.0, delay=0.0)
    errs_p, errs_v = [], []
    for seed in range(4):
        hist = _run(env, 150, seed=seed, action=_follow)
        for obs, info in hist[1:]:
            s = _slots(obs, env)
            errs_p.append(s[0, :2] + info["chaser_pos"][:2] - info["prey_pos"])
            errs_v.append(s[0, 2:4] - info["prey_vel"])
    ep, ev = np.array(errs_p), np.array(errs_v)
    assert np.abs(ep.mean(0)).max() < 0.25
    assert ep.var(0) == pytest.approx([5.0, 5.0], rel=0.12)
    assert ev.var(0) == pytest.approx([2.0, 2.0], rel=0.12)


def test_dropout_bursts_and_invalid_slots_are_zero_not_nan():
    p, burst = 0.05, 0.5
    env = gym.make(HOVER, dropout_prob=p, dropout_burst_mean=burst, lost_time=1e9)
    flags = []
    for seed in range(6):
        for obs, info in _run(env, 399, seed=seed, action=_follow)[1:]:
            s = _slots(obs, env)
            assert np.isfinite(obs).all()
            assert (s[s[:, 4] == 0][:, :4] == 0).all()
            assert info["measurement_valid"] == bool(s[0, 4])
            flags.append(info["measurement_valid"])
    miss = 1 - np.mean(flags)
    # Bursts start w.p. p on each step and last a geometric number of steps (mean 5): the
    # missing fraction is 1 - (1-p)^5-ish (merged bursts) ~ 0.2; runs of misses are long.
    assert 0.12 < miss < 0.32
    runs = np.diff(np.flatnonzero(np.diff(np.r_[1, np.array(flags, int), 1]) != 0))[::2]
    assert np.mean(runs) > 3.0


def test_time_since_valid_grows_through_dropouts():
    env = gym.make(HOVER, dropout_prob=0.2, dropout_burst_mean=1.0, lost_time=1e9)
    hist = _run(env, 200, seed=3, action=_follow)
    for (o0, _), (o1, i1) in zip(hist[:-1], hist[1:], strict=True):
        if not i1["measurement_valid"]:
            assert o1[7] == pytest.approx(min(o0[7] + 0.1, 10.0), abs=1e-5)
        else:
            assert o1[7] == pytest.approx(0.5, abs=1e-5)


def test_delay_jitter_ages():
    env = gym.make(HOVER, delay=0.3, delay_jitter=0.4)
    ages = []
    for obs, _ in _run(env, 100, action=_follow)[1:]:
        s = _slots(obs, env)
        ages.append(s[0, 5])
        extra = s[:, 5] - 0.1 * np.arange(8)  # delay + jitter of each slot
        assert ((extra >= 0.3 - 1e-6) & (extra <= 0.7 + 1e-6)).all()
    assert len(set(np.round(ages, 3))) == 5  # 0.3, 0.4, ..., 0.7 all occur


def test_fov_gating_hides_unseen_prey():
    # Hover in place with a moving prey: once the prey leaves the footprint, measurements
    # captured after that are missing; without gating they keep coming.
    for gated in (True, False):
        env = gym.make(HOVER, fov_gated=gated, delay=0.5, lost_time=1e9)
        obs, info = env.reset(seed=0)
        hold = env.unwrapped.waypoint_to_action(np.r_[info["chaser_pos"][:2], 30.0])
        seen = []
        for _ in range(120):
            obs, _, _, _, info = env.step(hold)
            seen.append((info["in_fov"], info["measurement_valid"]))
        in_fov = np.array([s[0] for s in seen])
        valid = np.array([s[1] for s in seen])
        assert in_fov[:10].all() and not in_fov.all()
        if gated:
            # delivery at step k was captured at k-5: valid iff in view then
            np.testing.assert_array_equal(valid[5:], in_fov[:-5])
        else:
            assert valid.all()


# Digests of sensing.draw_rows / draw_sensing as the published results drew them (16 episodes,
# a 32-row block from rows 0, 5, 10, ... with a running burst on every third; 70 whole rows).
# The noise enters rounded to 1e-9: NumPy's log1p and cos are SIMD code chosen by the CPU
# (AVX-512 or AVX2), whose results differ in the last bits; the dropouts and jitters are exact.
PINNED = {
    "default": ({}, "edd959f44a4e44c4", "a29c5e37009b1ad1"),
    "bursts-jitter": ({"dropout_prob": 0.2, "dropout_burst_mean": 1.5, "delay_jitter": 0.3},
                      "fe8ae4ff1840451c", "e375739b23535cde"),
    "dropout-one-step": ({"dropout_prob": 0.1, "dropout_burst_mean": 0.1, "pos_noise_var": 4.0,
                          "vel_noise_var": 0.25}, "3464703b6c06983e", "649ecde087b83f11"),
    "fixed-wing": ({"dropout_prob": 0.05, "delay_jitter": 0.2}, "4c0fbfa5fc4ea621", "9f4cbe5a9f8d7148"),
}


def _rounded(noise):
    """The noise to 1e-9, with -0.0 as 0.0 (a CPU's last bits must not reach the digest)."""
    return np.round(noise, 9) + 0.0


def _digest(*arrays):
    h = hashlib.sha256()
    for a in arrays:
        a = np.ascontiguousarray(a)
        h.update(str(a.dtype).encode() + str(a.shape).encode() + a.tobytes())
    return h.hexdigest()[:16]


@pytest.mark.parametrize("name", PINNED)
def test_numpy_rows_are_the_published_ones(name):
    kwargs, block_digest, whole_digest = PINNED[name]
    cfg = ChaseConfig.from_kwargs(airframe="fixed_wing" if name == "fixed-wing" else "hover", **kwargs)
    keys = rng.episode_keys(np.arange(16, dtype=np.uint64) * np.uint64(7919), np.arange(16, dtype=np.uint64))
    first = np.arange(16, dtype=np.int64) * 5
    carry = np.full(16, -1, dtype=np.int64)
    carry[::3] = first[::3] + 2
    out, new_carry = sensing.draw_rows(sensing.SensingPlan(cfg), keys, first, 32, carry)
    assert _digest(_rounded(out[sensing.NOISE]), out[sensing.DROP:], new_carry) == block_digest
    whole = sensing.draw_sensing(keys, 70, cfg)
    assert _digest(_rounded(whole["noise"]), whole["drop"], whole["jit"]) == whole_digest
    if name == "default":
        assert out[0, 0, :2].tolist() == pytest.approx([0.4535319230736405, -0.32661044083308566], rel=1e-14)


def test_a_burst_of_a_stay_probability_next_to_one_is_capped_not_overflowed():
    """A burst length is 1 + floor(log(1 - u) / log_stay): with log_stay = -1e-25 it would pass
    int64's range and wrap; it is capped at LONGEST_BURST steps (longer than any episode)."""
    from uav_chase_env.core.ops import NUMPY

    keys = np.arange(64, dtype=np.uint64)
    rows = np.zeros(64, dtype=np.int64)
    end = sensing.burst_end_cols(NUMPY, keys, rows, np.uint64(1), np.uint64(2), 1.0, True, -1e-25)
    assert (end >= 1).all() and (end <= 1 + sensing.LONGEST_BURST).all()
    assert (end == 1 + sensing.LONGEST_BURST).any()
    usual = sensing.burst_end_cols(NUMPY, keys, rows, np.uint64(1), np.uint64(2), 1.0, True, np.log(0.8))
    assert 1 <= usual.min() and usual.max() < 100  # ordinary bursts untouched by the cap
