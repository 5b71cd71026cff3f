"""Lazily evaluated prey tracks equal the whole-episode tracks, bit for bit."""

import numpy as np
import pytest

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import rng, scenarios, sim


def _keys(n, salt=0):
    return rng.episode_keys(np.arange(n, dtype=np.uint64) + np.uint64(salt), np.zeros(n, dtype=np.uint64))


@pytest.mark.parametrize("name", scenarios.LAZY)
@pytest.mark.parametrize("dt", [0.1, 0.03])
@pytest.mark.parametrize("start", ["route_params", "route_start"])  # legs built at reset, or lazily
def test_blocks_equal_whole_track(name, dt, start):
    # The whole tracks are one episode each (the driver's Python-scalar path), the blocks six
    # at once (NumPy columns): the same bits.
    opt = scenarios.validate_options(name, {})
    n_samples, m = 300, 6
    keys = _keys(m, salt=int(dt * 1000))
    whole = np.concatenate([scenarios.exogenous_tracks(name, keys[i : i + 1], n_samples, dt, opt)
                            for i in range(m)])
    params = getattr(scenarios, start)(name, keys, n_samples, dt, opt)
    got = np.full((m, n_samples + 64, 2), np.nan)
    # Uneven blocks, and the sub-envs of a call in a shuffled order.
    first = np.zeros(m, dtype=np.int64)
    for size in [17, 33, 5, 64, 2] * 20:
        rows = np.array([4, 0, 5, 2, 1, 3])
        blk = scenarios.route_block(name, params, rows, first[rows], size, n_samples, dt, opt, keys[rows])
        got[rows[:, None], first[rows, None] + np.arange(size)] = blk
        first += size - 1
        if first.min() >= n_samples:
            break
    np.testing.assert_array_equal(got[:, :n_samples], whole)
    if name == "paper":  # every leg reached is built, in whatever rounds, as at reset
        whole_params = scenarios.route_params(name, keys, n_samples, dt, opt)
        built = int(params["resume"][:, 0].min())
        np.testing.assert_array_equal(params["leg"][:, :built], whole_params["leg"][:, :built])


def test_the_paper_route_needs_the_keys_to_build_its_legs():
    opt = scenarios.validate_options("paper", {})
    keys = _keys(3, salt=2)
    params = scenarios.route_start("paper", keys, 100, 0.1, opt)
    before = {k: v.copy() for k, v in params.items()}
    with pytest.raises(ValueError, match="keys=None"):
        scenarios.route_block("paper", params, np.arange(3), np.zeros(3, dtype=np.int64), 10, 100, 0.1, opt)
    for k, v in params.items():  # nothing half-built
        np.testing.assert_array_equal(v, before[k])
    whole = scenarios.route_params("paper", keys, 100, 0.1, opt)  # all built: no keys needed
    blk = scenarios.route_block("paper", whole, np.arange(3), np.zeros(3, dtype=np.int64), 10, 100, 0.1, opt)
    np.testing.assert_array_equal(blk, scenarios.exogenous_tracks("paper", keys, 100, 0.1, opt)[:, :10])


@pytest.mark.parametrize("scenario", ["paper", "random", "stop_and_go", "replay"])
@pytest.mark.parametrize("n", [1, 3])
def test_state_ring_holds_the_whole_track(scenario, n):
    kw = {"scenario": scenario, "lost_time": float("inf"), "delay_jitter": 0.2, "fov_gated": True,
          "backend": "numpy"}  # the NumPy driver's layout (the compiled one always uses a ring)
    if scenario == "replay":
        kw["prey_trajectory"] = np.cumsum(np.random.default_rng(1).normal(0, 1, (500, 2)), 0)
    cfg = ChaseConfig.from_kwargs(**kw)
    m = sim.Model(cfg)
    st = sim.ChaseState(m, n)
    # Several sub-envs: a ring, not the whole track; one: the whole track at reset.
    assert st.prey.shape[1] == st.W and (st.W < m.L if n > 1 else st.W == m.L)
    keys = _keys(n, salt=7)
    sim.reset(st, m, np.arange(n), keys, cfg.prey_trajectory)
    opt = cfg.scenario_options
    whole = np.stack([scenarios.exogenous_tracks(scenario, keys[i : i + 1], m.L, m.dt, opt)[0]
                      if scenario != "replay" else sim.full_track(st, m, i) for i in range(n)])
    table = np.concatenate([whole, scenarios.velocities_from_positions(whole, m.dt)], -1)
    action = np.zeros((n, 3))
    for _ in range(m.K + 1):  # to the spare step past the horizon (samples up to L - 1)
        end = int(st.prey_end.min())
        for i in range(n):
            e = int(st.prey_end[i])
            samples = np.arange(max(0, e - st.W), min(e, m.L))
            np.testing.assert_array_equal(st.prey[i, samples % st.W], table[i, samples])
        sim.step(st, m, action)
    assert end >= m.L  # the last sample was evaluated too


def test_vector_replay_tables_are_shared_and_forgotten():
    from uav_chase_env.envs import UAVChaseVectorEnv

    tracks = [np.cumsum(np.full((60 + 10 * i, 2), 0.2 * (1.0 + i)), 0) for i in range(5)]
    env = UAVChaseVectorEnv(num_envs=4, scenario="replay", prey_trajectory=tracks[0])
    env.reset(seed=0)
    for track in tracks[1:]:
        _, info = env.reset(options={"prey_trajectory": track})
        np.testing.assert_array_equal(info["prey_pos"], np.broadcast_to(track[0], (4, 2)))
        assert env.state.nbytes() > 0
    # Tables of tracks no sub-env replays any more are dropped (at the next new track): the
    # newest and the one it replaced remain, not one per track ever given.
    assert sum(t is not None for t in env.state.replay_tables) == 2


def test_mixed_replay_and_route_sub_envs():
    from uav_chase_env.envs import UAVChaseVectorEnv

    env = UAVChaseVectorEnv(num_envs=3, autoreset_mode="Disabled", lost_time=float("inf"))
    env.reset(seed=3)
    track = np.cumsum(np.full((500, 2), 0.7), 0)
    env.reset(options={"reset_mask": np.array([False, True, False]), "prey_trajectory": track})
    st, m = env.state, env.model
    assert st.replay_id.tolist()[1] >= 0 and st.replay_id[[0, 2]].tolist() == [-1, -1]
    whole = np.stack([sim.full_track(st, m, i) for i in range(3)])
    np.testing.assert_array_equal(whole[1], scenarios.replay_positions(track, m.P, m.L, m.dt))
    opt = env.config.scenario_options
    own = scenarios.exogenous_tracks("paper", st.key[:1], m.L, m.dt, opt)[0]
    np.testing.assert_array_equal(whole[0], own)
    table = np.concatenate([whole, scenarios.velocities_from_positions(whole, m.dt)], -1)
    for _ in range(120):
        env.step(np.zeros((3, 3), dtype=np.float32))
        for i in range(3):
            e = int(st.prey_end[i])
            samples = np.arange(max(0, e - st.W), min(e, m.L))
            np.testing.assert_array_equal(st.prey[i, samples % st.W], table[i, samples])
