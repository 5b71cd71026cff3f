"""ChaseConfig: defaults from the paper, validation naming the field, unknown keys."""

import dataclasses
import math

import gymnasium as gym
import numpy as np
import pytest

from uav_chase_env.config import ChaseConfig

from .conftest import FIXED, HOVER


def test_defaults_are_the_papers():
    h = ChaseConfig.from_kwargs("hover")
    f = ChaseConfig.from_kwargs("fixed_wing")
    assert (h.speed_min, h.speed_max) == (0.0, 25.0)
    assert (f.speed_min, f.speed_max) == (25.0, 40.0)
    for c in (h, f):
        assert (c.accel_max, c.tau_x, c.tau_v) == (10.0, 0.25, 0.5)
        assert (c.alt_min, c.alt_max, c.alt_start, c.fov_deg) == (25.0, 50.0, 30.0, 120.0)
        assert (c.pos_noise_var, c.vel_noise_var) == (5.0, 5.0)
        assert (c.dt, c.delay, c.n_delay, c.n_steps) == (0.1, 0.5, 5, 400)
        assert math.isclose(c.tan_half_fov, math.tan(math.radians(60)))


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"delay": 0.55}, "delay"),
        ({"delay": -0.1}, "delay"),
        ({"delay_jitter": 0.05}, "delay_jitter"),
        ({"fov_deg": 0.0}, "fov_deg"),
        ({"fov_deg": 180.0}, "fov_deg"),
        ({"speed_min": 30.0}, "speed_min"),
        ({"pos_noise_var": -1.0}, "pos_noise_var"),
        ({"vel_noise_var": -0.5}, "vel_noise_var"),
        ({"dt": 0.0}, "dt"),
        ({"dt": 0.3}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"dropout_prob": 1.5}, "dropout_prob"),
        ({"dropout_burst_mean": 0.01}, "dropout_burst_mean"),
        ({"alt_start": 60.0}, "alt_start"),
        ({"alt_min": 60.0}, "alt_min"),
        ({"history_len": 4}, "history_len"),
        ({"history_len": 6.5}, "history_len"),
        ({"scenario": "nope"}, "scenario"),
        ({"scenario_options": {"bogus": 1}}, "scenario_options"),
        ({"scenario_options": {"v_turn": -1.0}}, "scenario_options"),
        ({"reward_weights": {"nope": 1.0}}, "reward_weights"),
        ({"reward_weights": {"in_view": float("inf")}}, "reward_weights"),
        ({"accel_max": "fast"}, "accel_max"),
        ({"fov_gated": "yes"}, "fov_gated"),
        ({"lost_time": 0.0}, "lost_time"),
        ({"init_heading_range": 181.0}, "init_heading_range"),
        ({"reward_weights": {"in_view": True}}, "reward_weights"),
        ({"prey_trajectory": [[0, 0], [1, 1]]}, "prey_trajectory"),
        ({"obs_age_cap": 0.0}, "obs_age_cap"),
        ({"alt_max": 1e308}, "alt_max"),  # finite, but its squares overflow
        ({"wind_speed": 1e13}, "wind_speed"),
        ({"lost_time": 1e308}, "lost_time"),
        # T < tau_x, yet an eigenvalue of E below -1 (tau_x >= 4 tau_v: a real pair; docs/model.md)
        ({"tau_x": 5.0, "tau_v": 0.5, "dt": 2.0, "delay": 2.0, "lost_time": 4.0, "dropout_burst_mean": 2.0},
         "dt=2.0: makes eq. \\(2\\) unstable"),
    ],
)
def test_invalid_values_name_the_field(kwargs, field):
    with pytest.raises(ValueError, match=field):
        ChaseConfig.from_kwargs("hover", **kwargs)
    with pytest.raises(ValueError, match=field):
        gym.make(HOVER, **kwargs)


def test_unknown_key_rejected_by_make_and_config():
    with pytest.raises(ValueError, match="unknown configuration field.*'speed_maxx'"):
        gym.make(FIXED, speed_maxx=30)
    cfg = ChaseConfig.from_kwargs("hover")
    with pytest.raises(ValueError, match="nope"):
        cfg.replace(nope=1)


def test_fixed_wing_needs_positive_min_speed():
    with pytest.raises(ValueError, match="speed_min"):
        ChaseConfig.from_kwargs("fixed_wing", speed_min=0.0)


def test_config_is_frozen_and_round_trips():
    cfg = ChaseConfig.from_kwargs("fixed_wing", delay=1.0, scenario="random",
                                  scenario_options={"v_max": 15.0})
    with pytest.raises(dataclasses.FrozenInstanceError):
        cfg.delay = 0.2  # type: ignore[misc]
    d = cfg.to_dict()
    again = ChaseConfig(**d)
    assert again.to_dict() == d
    assert d["scenario_options"]["v_max"] == 15.0 and d["scenario_options"]["n_components"] == 4


def test_numpy_scalars_are_numbers_in_reward_weights():
    weights = {"in_view": np.float32(0.5), "altitude": np.int64(0)}
    cfg = ChaseConfig.from_kwargs("hover", reward_weights=weights)
    assert cfg.reward_weights["in_view"] == 0.5 and type(cfg.reward_weights["in_view"]) is float
    assert cfg.reward_weights["altitude"] == 0.0


def test_reward_weights_merge_with_defaults():
    cfg = ChaseConfig.from_kwargs("hover", reward_weights={"altitude": 0.0})
    assert cfg.reward_weights["altitude"] == 0.0 and cfg.reward_weights["in_view"] == 1.0


def test_numpy_numbers_accepted():
    cfg = ChaseConfig.from_kwargs("hover", delay=np.float32(1.0), history_len=np.int64(10))
    assert cfg.n_delay == 10 and cfg.history_len == 10


@pytest.mark.parametrize("kwargs, fields", [
    ({"dt": 1e-7}, ("dt", "episode_seconds")),
    ({"dt": 1e-320}, ("dt", "episode_seconds")),  # the step count overflows a float
    ({"episode_seconds": 1e9}, ("dt", "episode_seconds")),
    ({"delay": 1e5}, ("delay",)),
    ({"delay_jitter": 1e5}, ("delay_jitter",)),
    ({"history_len": 10**6}, ("history_len",)),
    ({"history_len": 60_000, "delay": 5_000.0, "episode_seconds": 5_000.0}, ("history_len", "delay")),
])
def test_buffer_sizes_are_capped_before_anything_is_allocated(kwargs, fields):
    import tracemalloc

    tracemalloc.start()
    try:
        with pytest.raises(ValueError) as err:
            gym.make(HOVER, **kwargs)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert all(f in str(err.value) for f in fields), err.value
    assert peak < 8 * 2**20  # refused up front: nothing sized by the request was allocated


def test_state_bytes_bounds_the_state_it_caps():
    from uav_chase_env.config import EPISODE_STEPS_CAP, STATE_BYTES_CAP
    from uav_chase_env.core import sim

    for kw in ({}, {"delay": 2.0, "delay_jitter": 0.5, "history_len": 40, "wind_speed": 3.0},
               {"dt": 0.01, "scenario": "evasive"}):
        cfg = ChaseConfig.from_kwargs("hover", backend="numpy", **kw)  # the larger layout
        used = sim.ChaseState(sim.Model(cfg), 1).nbytes()
        assert used <= cfg.state_bytes() < 3 * used
        compiled = ChaseConfig.from_kwargs("hover", backend="numba", **kw)
        assert sim.ChaseState(sim.Model(compiled), 1).nbytes() <= compiled.state_bytes()
    # The step caps alone stay well inside the byte cap: it only stops a huge history.
    longest = ChaseConfig.from_kwargs("hover", dt=0.01, episode_seconds=EPISODE_STEPS_CAP * 0.01,
                                      delay=EPISODE_STEPS_CAP * 0.01, wind_speed=1.0)
    assert longest.n_steps == EPISODE_STEPS_CAP and longest.state_bytes() < STATE_BYTES_CAP / 2
    assert ChaseConfig.from_kwargs("hover", history_len=50_000).state_bytes() < STATE_BYTES_CAP


def test_prey_trajectory_needs_the_replay_scenario():
    track = np.stack([np.linspace(0.0, 30.0, 40), np.zeros(40)], 1)
    for scenario in ("paper", "random", "evasive"):
        with pytest.raises(ValueError, match=f"prey_trajectory.*scenario='{scenario}'"):
            ChaseConfig.from_kwargs("hover", scenario=scenario, prey_trajectory=track)
    assert ChaseConfig.from_kwargs("hover", scenario="replay", prey_trajectory=track).scenario == "replay"


@pytest.mark.parametrize("value", [0.0, -5.0, float("nan"), "fast"])
def test_replay_speed_max_is_validated(value):
    with pytest.raises(ValueError, match="replay_speed_max"):
        ChaseConfig.from_kwargs("hover", replay_speed_max=value)


def test_the_limits_page_quotes_the_code():
    from pathlib import Path

    from uav_chase_env.config import EPISODE_STEPS_CAP, STATE_BYTES_CAP

    text = (Path(__file__).parents[1] / "docs" / "limits.md").read_text()
    assert f"`EPISODE_STEPS_CAP` = {EPISODE_STEPS_CAP} steps" in text
    assert f"`STATE_BYTES_CAP` = {STATE_BYTES_CAP // 2**20} MiB" in text
    assert f"(default {ChaseConfig().replay_speed_max:g} m/s)" in text
    from uav_chase_env.core.scenarios import MIN_TRACK_LEN

    assert f"At least {MIN_TRACK_LEN} finite" in text


@pytest.mark.parametrize("text", ["inf", "-inf", "Infinity"])
def test_infinity_as_a_string_gets_told_how_to_write_it(text):
    with pytest.raises(ValueError, match=r"lost_time=.*\.inf"):
        ChaseConfig(lost_time=text)
    with pytest.raises(ValueError, match="must be a number$"):
        ChaseConfig(lost_time="soon")


def test_every_reward_term_has_a_default_weight_and_a_weight_in_params():
    from uav_chase_env.config import DEFAULT_REWARD_WEIGHTS, REWARD_TERMS
    from uav_chase_env.core import params

    assert set(DEFAULT_REWARD_WEIGHTS) == set(REWARD_TERMS)
    cfg = ChaseConfig.from_kwargs(reward_weights={"smoothness": 0.5, "in_view": 2.0})
    p = params.from_config(cfg)
    assert p.weights == tuple(cfg.reward_weights[name] for name in REWARD_TERMS)
    assert p.weights[REWARD_TERMS.index("smoothness")] == 0.5
    assert params.as_record(p).dtype["weights"].shape == (len(REWARD_TERMS),)
