"""PettingZoo's conventions for pursuit_evasion_v0: state / state_space, max_cycles, raw_env."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from gymnasium import spaces  # noqa: E402
from pettingzoo import AECEnv, ParallelEnv  # noqa: E402
from pettingzoo.test import max_cycles_test, state_test  # noqa: E402
from pettingzoo.utils.conversions import parallel_to_aec_wrapper  # noqa: E402
from pettingzoo.utils.wrappers import OrderEnforcingWrapper  # noqa: E402

from uav_chase_env.games import pursuit_evasion_v0 as pe  # noqa: E402
from uav_chase_env.games.parallel import PursuitEvasionParallelEnv  # noqa: E402


# --------------------------------------------------------------------------- state / state_space
@pytest.mark.parametrize("kw", [{}, {"num_chasers": 2}], ids=["default", "two_chasers"])
def test_pettingzoo_state_test(kw):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # state_test's complaints are warnings: none may fire
        state_test(pe.env(**kw), pe.parallel_env(**kw))


def test_the_aec_forms_expose_the_parallel_state_space():
    par = pe.parallel_env(num_chasers=3, backend="numpy")
    assert isinstance(par.state_space, spaces.Box) and par.state_space.dtype == np.float64
    assert par.state_space.shape == (4 + 6 * 3,)
    aec = pe.env(num_chasers=3, backend="numpy")
    assert aec.state_space is aec.unwrapped.state_space
    assert aec.state_space.shape == (22,)
    raw = pe.raw_env(num_chasers=2, backend="numpy")
    assert raw.state_space is raw.env.state_space
    raw.reset(seed=0)
    assert raw.state_space.contains(raw.state())


def _flee(env, rs):
    """Chasers climb away north-east at full offset, the prey runs south-west."""
    return {a: (np.array([1.0, 1.0, 1.0]) if a != "prey_0" else np.array([-1.0, -1.0])) for a in env.agents}


def _random(env, rs):
    return {a: rs.uniform(-1, 1, env.action_space(a).shape) for a in env.agents}


@pytest.mark.parametrize("kw", [
    {"num_chasers": 2},
    {"airframe": "fixed_wing", "prey_dynamics": "road", "num_chasers": 2},
    {"wind_speed": 8.0, "gust_std": 3.0, "init_offset": 40.0, "num_chasers": 2},
    {"airframe": "fixed_wing", "wind_speed": 5.0, "gust_std": 2.0, "init_offset": 30.0},
    {"scenario_options": {"bound": 50.0, "accel_max": 20.0}},  # the prey hits the walls
], ids=["hover", "fixed_wing_road", "hover_wind", "fixed_wing_wind", "small_map"])
@pytest.mark.parametrize("policy", [_random, _flee], ids=["random", "flee"])
def test_state_stays_in_state_space_on_rollouts(kw, policy):
    env = pe.parallel_env(backend="numpy", episode_seconds=15.0, lost_time=100.0, **kw)
    sp = env.state_space
    rs = np.random.default_rng(0)
    for seed in (0, 1):
        env.reset(seed=seed)
        states = [env.state()]
        while env.agents:
            env.step(policy(env, rs))
            states.append(env.state())
        for s in states:
            assert s.dtype == np.float64 and sp.contains(s), (s, sp.low, sp.high)
    prey = np.array(states)[:, :2]
    if "scenario_options" in kw and policy is _flee:
        assert np.abs(prey).max() == kw["scenario_options"]["bound"]  # at the wall: still inside


# --------------------------------------------------------------------------- max_cycles
def test_pettingzoo_max_cycles_test():
    max_cycles_test(pe)


def _rollout(env, seed=3):
    """Every step's (observations, rewards, terminations, truncations) and the state."""
    env.reset(seed=seed)
    rs = np.random.default_rng(seed)
    out = []
    while env.agents:
        obs, rew, term, trunc, _ = env.step(_random(env, rs))
        out.append((obs, rew, term, trunc, env.state()))
    return out


def _same(a, b):
    for (o1, r1, t1, u1, s1), (o2, r2, t2, u2, s2) in zip(a, b, strict=True):
        assert r1 == r2 and t1 == t2 and u1 == u2
        for agent in o1:
            np.testing.assert_array_equal(o1[agent], o2[agent])
        np.testing.assert_array_equal(s1, s2)


@pytest.mark.parametrize("n", [1, 7])
def test_max_cycles_truncates_at_exactly_n_steps(n):
    kw = dict(num_chasers=2, backend="numpy", episode_seconds=3.0, lost_time=100.0)
    full = _rollout(pe.parallel_env(**kw))
    assert len(full) == 30 and all(full[-1][3].values())  # the horizon alone
    capped = _rollout(pe.parallel_env(max_cycles=n, **kw))
    assert len(capped) == n
    for _, _, term, trunc, _ in capped[:-1]:
        assert not any(term.values()) and not any(trunc.values())
    last_term, last_trunc = capped[-1][2], capped[-1][3]
    assert set(last_trunc) == {"chaser_0", "chaser_1", "prey_0"} and all(last_trunc.values())
    assert not any(last_term.values())
    # The same steps up to the cut: only the truncation flags of the last one differ.
    _same([(o, r, t, full[i][3], s) for i, (o, r, t, _, s) in enumerate(capped)], full[:n])
    # AEC form: every agent acts n times.
    aec = pe.env(max_cycles=n, **kw)
    aec.reset(seed=0)
    acted = dict.fromkeys(aec.possible_agents, 0)
    for agent in aec.agent_iter():
        _, _, term, trunc, _ = aec.last()
        if term or trunc:
            assert trunc and not term
            aec.step(None)
        else:
            acted[agent] += 1
            aec.step(aec.action_space(agent).sample())
    assert set(acted.values()) == {n}


def test_max_cycles_none_or_past_the_horizon_changes_nothing():
    kw = dict(num_chasers=2, backend="numpy", episode_seconds=2.0, lost_time=100.0)
    ref = _rollout(pe.parallel_env(**kw))
    assert len(ref) == 20
    _same(_rollout(pe.parallel_env(max_cycles=None, **kw)), ref)
    _same(_rollout(pe.parallel_env(max_cycles=20, **kw)), ref)
    _same(_rollout(pe.parallel_env(max_cycles=500, **kw)), ref)
    # ... and a terminated episode stays terminated (the prey escapes before max_cycles).
    flee = pe.parallel_env(backend="numpy", lost_time=1.0, max_cycles=300)
    flee.reset(seed=0)
    steps = 0
    while flee.agents:
        _, _, term, trunc, _ = flee.step(_flee(flee, None))
        steps += 1
    assert steps < 300 and term["prey_0"] and not trunc["prey_0"]


@pytest.mark.parametrize("bad", [0, -3, 2.5, True, "4", np.float64(4.0)])
@pytest.mark.parametrize("factory", ["parallel_env", "env", "raw_env"])
def test_bad_max_cycles(factory, bad):
    with pytest.raises(ValueError, match="invalid max_cycles="):
        getattr(pe, factory)(max_cycles=bad, backend="numpy")


def test_max_cycles_accepts_numpy_integers():
    env = pe.parallel_env(max_cycles=np.int64(2), backend="numpy")
    assert env.max_cycles == 2 and type(env.max_cycles) is int


# --------------------------------------------------------------------------- raw_env
def test_raw_env_is_the_unwrapped_aec_env():
    raw = pe.raw_env(num_chasers=2, backend="numpy")
    assert isinstance(raw, parallel_to_aec_wrapper) and isinstance(raw, AECEnv)
    assert not isinstance(raw, (ParallelEnv, OrderEnforcingWrapper))
    assert isinstance(raw.env, PursuitEvasionParallelEnv) and raw.possible_agents == raw.env.possible_agents
    wrapped = pe.env(num_chasers=2, backend="numpy")
    assert isinstance(wrapped, OrderEnforcingWrapper) and type(wrapped.env) is type(raw)
    assert isinstance(pe.parallel_env(), PursuitEvasionParallelEnv)
    # raw_env is env() without the wrapper: the same game, step for step.
    for e in (raw, wrapped):
        e.reset(seed=4)
    for _ in range(3 * 5):
        agent = raw.agent_selection
        assert wrapped.agent_selection == agent
        action = np.full(raw.action_space(agent).shape, 0.3, dtype=np.float32)
        raw.step(action)
        wrapped.step(action)
    np.testing.assert_array_equal(raw.state(), wrapped.state())


def test_max_cycles_in_the_batch_and_the_side_views():
    # The batch truncates every game after max_cycles steps (the parallel env's rule, written
    # once there), and the views pass it on: the vector view resets its games in that step.
    from baselines.policies import PaperController
    from uav_chase_env.config import ChaseConfig
    from uav_chase_env.games.policies import EvasivePrey

    kw = dict(backend="numpy", episode_seconds=3.0, lost_time=100.0)
    b = pe.batch(3, max_cycles=4, **kw)
    b.reset(np.arange(3), seed=0)
    ca, pa = b.check_actions(np.zeros((3, 3)), np.zeros((3, 2)))
    for step in range(1, 5):
        _, _, term, trunc = b.step(ca, pa)
        assert not term.any() and trunc.all() == (step == 4) and trunc.any() == (step == 4)
    assert pe.batch(3, **kw).max_cycles is None
    venv = pe.as_chaser_env(EvasivePrey(), num_games=2, max_cycles=6, **kw)
    venv.reset(seed=1)
    for step in range(1, 13):
        _, _, term, trunc, _ = venv.step(np.zeros((2, 3)))
        assert trunc.all() == (step % 6 == 0) and not term.any()
    single = pe.as_prey_env(PaperController(ChaseConfig.from_kwargs("hover")), max_cycles=2, **kw)
    single.reset(seed=2)
    assert single.step(np.zeros(2))[3] is False and single.step(np.zeros(2))[3] is True
    for make in (lambda: pe.batch(2, max_cycles=0, **kw), lambda: pe.parallel_env(max_cycles=-1, **kw),
                 lambda: pe.as_chaser_env(EvasivePrey(), max_cycles=1.5, **kw)):
        with pytest.raises(ValueError, match="invalid max_cycles="):
            make()
