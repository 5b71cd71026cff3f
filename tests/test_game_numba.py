"""The game on the compiled path: the same episodes as on the NumPy path."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")
pytest.importorskip("pettingzoo")

from uav_chase_env.games import pursuit_evasion_v0 as pe  # noqa: E402


@pytest.mark.parametrize("airframe, dyn", [("hover", "free"), ("fixed_wing", "road")])
def test_compiled_game_equals_numpy_game(airframe, dyn):
    envs = [pe.parallel_env(airframe=airframe, prey_dynamics=dyn, num_chasers=2, backend=b)
            for b in ("numpy", "numba")]
    assert envs[1].game.model.numba and not envs[0].game.model.numba
    first = [e.reset(seed=5)[0] for e in envs]
    for a in first[0]:
        np.testing.assert_allclose(first[0][a], first[1][a], atol=1e-5)
    rs = np.random.default_rng(0)
    while envs[0].agents:
        acts = {a: rs.uniform(-1, 1, envs[0].action_space(a).shape) for a in envs[0].agents}
        (o0, r0, t0, _, i0), (o1, r1, t1, _, i1) = (e.step(acts) for e in envs)
        for a in o0:
            np.testing.assert_allclose(o0[a], o1[a], atol=1e-5)
            assert r0[a] == pytest.approx(r1[a], abs=1e-9) and t0[a] == t1[a]
        np.testing.assert_allclose(i0["prey_0"]["prey_pos"], i1["prey_0"]["prey_pos"], atol=1e-9)
    assert not envs[1].agents


def test_compiled_single_env_runs_the_controlled_scenario():
    from uav_chase_env import UAVChaseEnv

    envs = [UAVChaseEnv(scenario="controlled", init_offset=10.0, backend=b) for b in ("numpy", "numba")]
    obs = [e.reset(seed=2)[0] for e in envs]
    np.testing.assert_allclose(obs[0], obs[1], atol=1e-5)
    for _ in range(50):
        outs = [e.step([0.1, 0.2, -0.3]) for e in envs]
        np.testing.assert_allclose(outs[0][0], outs[1][0], atol=1e-5)
        np.testing.assert_allclose(outs[0][4]["prey_pos"], outs[1][4]["prey_pos"], atol=1e-9)
    assert outs[1][4]["prey_pos"][0] > 40.0  # a straight drive at 10 m/s
