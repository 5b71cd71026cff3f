"""The pursuit-evasion game (uav_chase_env.games): API, seeding, rules, the prey model, bad input."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pettingzoo")

from pettingzoo.test import api_test, parallel_api_test, parallel_seed_test, seed_test  # noqa: E402

from uav_chase_env import UAVChaseEnv  # noqa: E402
from uav_chase_env.config import ChaseConfig  # noqa: E402
from uav_chase_env.core import params  # noqa: E402
from uav_chase_env.core.ops import NUMPY  # noqa: E402
from uav_chase_env.core.prey import controlled_prey_cols  # noqa: E402
from uav_chase_env.games import pursuit_evasion_v0 as pe  # noqa: E402
from uav_chase_env.games.policies import EvasivePrey  # noqa: E402

AIRFRAMES = ("hover", "fixed_wing")

# PettingZoo's API test warns that the agents' spaces differ: they do, by design (chasers vs prey).
pytestmark = pytest.mark.filterwarnings("ignore::UserWarning:pettingzoo.test.api_test")


def _game(**kw):
    return pe.parallel_env(backend="numpy", **kw)


@pytest.mark.parametrize("airframe", AIRFRAMES)
@pytest.mark.parametrize("dyn", pe.PREY_DYNAMICS)
@pytest.mark.parametrize("k", [1, 2])
def test_parallel_api_and_seed(airframe, dyn, k):
    parallel_api_test(_game(airframe=airframe, prey_dynamics=dyn, num_chasers=k), num_cycles=60)
    parallel_seed_test(lambda: _game(airframe=airframe, prey_dynamics=dyn, num_chasers=k), num_cycles=60)


def test_aec_refuses_a_bad_action_at_its_own_turn_and_changes_nothing():
    env, twin = pe.env(num_chasers=2, backend="numpy"), pe.env(num_chasers=2, backend="numpy")
    env.reset(seed=0)
    twin.reset(seed=0)
    for bad in (np.full(3, np.nan), np.zeros(2)):
        with pytest.raises(ValueError, match="chaser_0"):
            env.step(bad)
        assert env.agent_selection == "chaser_0"
    for _ in range(3):  # then the same turns as a game that never saw the bad actions
        for e in (env, twin):
            for agent, action in (("chaser_0", [0.2, 0.1, 0.0]), ("chaser_1", [0.0, -0.3, 0.1]),
                                  ("prey_0", [0.5, 0.5])):
                assert e.agent_selection == agent
                e.step(np.asarray(action, dtype=np.float32))
        for agent in env.agents:
            np.testing.assert_array_equal(env.observe(agent), twin.observe(agent))
    env.step(np.zeros(3))
    env.step(np.zeros(3))
    with pytest.raises(ValueError, match="prey_0"):
        env.step(np.zeros(3))  # the prey's action has two entries
    assert env.agent_selection == "prey_0"


@pytest.mark.parametrize("airframe", AIRFRAMES)
@pytest.mark.parametrize("dyn", pe.PREY_DYNAMICS)
@pytest.mark.parametrize("k", [1, 2])
def test_aec_api_and_seed(airframe, dyn, k):
    api_test(pe.env(airframe=airframe, prey_dynamics=dyn, num_chasers=k, backend="numpy"), num_cycles=30)
    seed_test(lambda: pe.env(airframe=airframe, prey_dynamics=dyn, num_chasers=k, backend="numpy"),
              num_cycles=30)


def _rollout(env, seed, steps, rs_seed=0):
    obs, _ = env.reset(seed=seed)
    rs = np.random.default_rng(rs_seed)
    out = [obs]
    for _ in range(steps):
        acts = {a: rs.uniform(-1, 1, env.action_space(a).shape) for a in env.agents}
        obs, rew, term, trunc, info = env.step(acts)
        out.append((obs, rew, info))
        if not env.agents:
            break
    return out


def test_agents_spaces_and_teammates():
    env = _game(num_chasers=2, init_offset=20.0)
    obs, _ = env.reset(seed=1)
    assert env.agents == ["chaser_0", "chaser_1", "prey_0"]
    d = env.game.model.obs_dim
    assert obs["chaser_0"].shape == (d + 6,) and obs["prey_0"].shape == (4 + 12,)
    assert env.action_space("prey_0").shape == (2,) and env.action_space("chaser_1").shape == (3,)
    # Teammate entries: chaser 1's true position relative to chaser 0, undelayed.
    st = env.game.state
    np.testing.assert_allclose(obs["chaser_0"][d : d + 3], st.chaser_pos[1] - st.chaser_pos[0], rtol=1e-6)
    np.testing.assert_allclose(obs["chaser_1"][d : d + 3], st.chaser_pos[0] - st.chaser_pos[1], rtol=1e-6)
    # The two chasers have their own keys: different start offsets and sensing noise.
    assert not np.array_equal(st.chaser_pos[0], st.chaser_pos[1])
    assert not np.array_equal(st.ring[:, 0, 0], st.ring[:, 0, 1])  # measured prey x (same prey)


def test_prey_copies_stay_identical():
    env = _game(num_chasers=2)
    env.reset(seed=4)
    rs = np.random.default_rng(1)
    st = env.game.state
    for _ in range(150):
        env.step({a: rs.uniform(-1, 1, env.action_space(a).shape) for a in env.agents})
        assert np.array_equal(st.prey[0], st.prey[1])
        if not env.agents:
            break


def test_zero_sum_in_view_and_any_chaser_rule():
    env = _game(num_chasers=1)
    env.reset(seed=2)
    rs = np.random.default_rng(3)
    seen = set()
    while env.agents:
        _, rew, _, _, info = env.step({a: rs.uniform(-1, 1, env.action_space(a).shape) for a in env.agents})
        in_view = info["chaser_0"]["reward_terms"]["in_view"]
        assert in_view + rew["prey_0"] == 0.0  # zero-sum on the in-view term
        seen.add(in_view)
    assert seen == {0.0, 1.0}
    env2 = _game(num_chasers=2)
    env2.reset(seed=2)
    while env2.agents:
        acts = {a: rs.uniform(-1, 1, env2.action_space(a).shape) for a in env2.agents}
        _, rew, _, _, info = env2.step(acts)
        any_in = info["chaser_0"]["in_fov"] or info["chaser_1"]["in_fov"]
        assert rew["prey_0"] == (-1.0 if any_in else 0.0)


def test_episode_end_is_the_prey_win_after_lost_time():
    env = _game(num_chasers=2, lost_time=1.0)
    env.reset(seed=0)
    steps, lost = 0, 0
    while env.agents:
        # Both chasers climb away east, the prey accelerates west: it escapes.
        acts = {"chaser_0": [1, 0, 1], "chaser_1": [1, 0, 1], "prey_0": [-1, 0]}
        _, _, term, trunc, info = env.step(acts)
        steps += 1
        lost = 0 if info["prey_0"]["in_view"] else lost + 1
    assert term["prey_0"] and term["chaser_0"] and not trunc["prey_0"]
    assert lost == env.game.model.n_lost  # no chaser saw it for lost_time, then it ended
    assert steps < env.config.n_steps


def test_truncation_at_the_horizon():
    env = _game(episode_seconds=2.0, lost_time=100.0)
    out = _rollout(env, 0, 100)
    assert len(out) - 1 == 20 and not env.agents


def test_single_env_equals_game_with_scripted_prey():
    """The game with its prey replaying the evasive scenario is the single env's chase."""
    from baselines.policies import PaperController

    ev = {"heading_random": False, "brake_radius": 1.0}
    single = UAVChaseEnv(backend="numpy", scenario="evasive", scenario_options=ev, init_offset=30.0)
    game = _game(init_offset=30.0, scenario_options={"accel_max": 4.0, "v_max": 20.0, "cruise_speed": 12.0,
                                                     "bound": 1e5})
    prey = EvasivePrey(brake_radius=1.0)
    pol_s, pol_g = PaperController(single.config), PaperController(single.config)
    obs_s, _ = single.reset(seed=11)
    obs_g, _ = game.reset(seed=11)
    np.testing.assert_array_equal(obs_s, obs_g["chaser_0"])
    moved = 0.0
    for _ in range(400):
        obs_s, r_s, te_s, tr_s, info_s = single.step(pol_s.predict(obs_s)[0])
        acts = {"chaser_0": pol_g.predict(obs_g["chaser_0"])[0],
                "prey_0": prey.act_game(game.game, None, None)[0]}
        obs_g, r_g, te_g, tr_g, info_g = game.step(acts)
        np.testing.assert_allclose(info_g["chaser_0"]["prey_pos"], info_s["prey_pos"], atol=1e-9)
        np.testing.assert_allclose(info_g["chaser_0"]["chaser_pos"], info_s["chaser_pos"], atol=1e-9)
        np.testing.assert_allclose(obs_g["chaser_0"], obs_s, atol=1e-4)
        assert r_g["chaser_0"] == pytest.approx(r_s, abs=1e-9)
        assert (te_g["chaser_0"], tr_g["chaser_0"]) == (te_s, tr_s)
        moved = max(moved, float(np.hypot(*info_s["prey_pos"])))
        if te_s or tr_s:
            break
    assert moved > 100.0  # the prey really drove (a route, not a stop under the chaser)


def test_straight_prey_is_the_single_env_controlled_scenario():
    single = UAVChaseEnv(backend="numpy", scenario="controlled")
    game = _game()
    obs_s, _ = single.reset(seed=5)
    obs_g, _ = game.reset(seed=5)
    for _ in range(50):
        obs_s, *_ = single.step([0.3, -0.2, 0.1])
        obs_g, *_ = game.step({"chaser_0": [0.3, -0.2, 0.1], "prey_0": [0.0, 0.0]})
        np.testing.assert_array_equal(obs_s, obs_g["chaser_0"])


def test_controlled_prey_limits_and_walls():
    cfg = ChaseConfig(scenario="controlled", scenario_options={"bound": 100.0})
    p = params.from_config(cfg)
    rs = np.random.default_rng(0)
    n = 2000
    px, py = rs.uniform(-100, 100, n), rs.uniform(-100, 100, n)
    vx, vy = rs.uniform(-25, 25, n), rs.uniform(-25, 25, n)
    s0 = np.hypot(vx, vy)
    k = np.where(s0 > 25, 25 / s0, 1.0)
    vx, vy = vx * k, vy * k
    ux, uy = rs.uniform(-1, 1, n), rs.uniform(-1, 1, n)
    nx, ny, nvx, nvy = controlled_prey_cols(NUMPY, p, px, py, vx, vy, ux, uy)
    assert (np.hypot(nvx, nvy) <= 25.0 + 1e-9).all()  # speed limit
    free = (np.abs(nx) < 100) & (np.abs(ny) < 100) & (np.hypot(vx + p.dt * 3 * ux, vy + p.dt * 3 * uy) < 25)
    acc = np.hypot(nvx - vx, nvy - vy) / p.dt
    assert (acc[free] <= 3.0 + 1e-9).all() and acc[free].max() > 2.9  # |a| <= 3 m/s^2, reached
    assert (np.abs(nx) <= 100).all() and (np.abs(ny) <= 100).all()  # inside the map
    wall = nx >= 100
    assert wall.any() and (nvx[wall] <= 0).all()  # no motion into the wall


def test_road_prey_stays_on_roads_and_turns_slowly():
    env = _game(prey_dynamics="road", lost_time=1000.0, scenario_options={"bound": 70.0, "block": 20.0})
    block, v_turn, edge = 20.0, 7.5, 60.0  # the outermost streets at +-60 m
    env.reset(seed=0)
    rs = np.random.default_rng(0)
    turns, prev_heading, dists, speed = 0, (1.0, 0.0), [], 10.0
    while env.agents:
        # Random turn requests; the throttle keeps the speed around v_turn (some turns are
        # taken, some refused).
        throttle = rs.uniform(-1, 0.2) if speed > 6.0 else rs.uniform(-0.2, 1)
        acts = {"chaser_0": [0, 0, 0], "prey_0": [throttle, rs.uniform(-1, 1)]}
        obs, *_, info = env.step(acts)
        (x, y), v = info["prey_0"]["prey_pos"], info["prey_0"]["prey_vel"]
        on_x_street = abs(y / block - round(y / block)) < 1e-9
        on_y_street = abs(x / block - round(x / block)) < 1e-9
        assert on_x_street or on_y_street  # never off a road
        assert abs(x) <= edge and abs(y) <= edge
        speed = float(np.hypot(*v))
        assert 0.0 < speed <= 25.0 + 1e-9
        heading = (float(np.sign(np.round(v[0], 12))), float(np.sign(np.round(v[1], 12))))
        assert 0 in heading  # along a street
        if heading != prev_heading:
            turns += 1
            assert speed <= v_turn + 1e-9  # through turns at v_turn at most
        prev_heading = heading
        dists.append(obs["prey_0"][-1])
    assert turns >= 3
    assert 0.0 <= min(dists) and max(dists) <= block


def test_road_prey_brakes_to_turn():
    """At 25 m/s a right turn is refused (it goes straight); braked below v_turn it turns."""
    env = _game(prey_dynamics="road", lost_time=1000.0)
    env.reset(seed=0)
    for _ in range(60):  # full throttle, asking to turn right: too fast, straight on along +x
        _, *_, info = env.step({"chaser_0": [0, 0, 0], "prey_0": [1.0, 1.0]})
    assert abs(info["prey_0"]["prey_pos"][1]) < 1e-9 and info["prey_0"]["prey_vel"][0] > 20.0
    for _ in range(200):  # brake below v_turn, still asking right: it turns south (right of +x)
        speed = np.hypot(*info["prey_0"]["prey_vel"])
        _, *_, info = env.step({"chaser_0": [0, 0, 0], "prey_0": [-1.0 if speed > 7.0 else 0.0, 1.0]})
        if info["prey_0"]["prey_vel"][1] != 0.0:
            break
    assert info["prey_0"]["prey_vel"][1] < 0.0 and abs(info["prey_0"]["prey_vel"][0]) < 1e-12
    x, y = info["prey_0"]["prey_pos"]
    assert x % 50.0 == 0.0 and x > 100.0  # turned at an intersection, down a north-south street


def test_bad_input():
    with pytest.raises(ValueError, match="num_chasers"):
        pe.parallel_env(num_chasers=0)
    with pytest.raises(ValueError, match="prey_dynamics"):
        pe.parallel_env(prey_dynamics="flying")
    with pytest.raises(ValueError, match="scenario"):
        pe.parallel_env(scenario="paper")
    with pytest.raises(ValueError, match="prey_sensing_noise_var"):
        pe.parallel_env(prey_sensing_noise_var=-1.0)
    with pytest.raises(ValueError, match="road"):
        pe.parallel_env(scenario_options={"road": True})
    with pytest.raises(ValueError, match="dt"):
        pe.parallel_env(dt=-0.1)
    env = _game(num_chasers=2)
    env.reset(seed=0)
    before = env.state().copy()
    good = {"chaser_0": [0, 0, 0], "chaser_1": [0, 0, 0], "prey_0": [0, 0]}
    for agent, bad in (("chaser_1", [0, 0]), ("prey_0", [0, 0, 0]), ("prey_0", [np.nan, 0]),
                       ("chaser_0", ["a", "b", "c"])):
        with pytest.raises(ValueError, match=agent):
            env.step({**good, agent: bad})
    with pytest.raises(ValueError, match="missing"):
        env.step({"chaser_0": [0, 0, 0], "prey_0": [0, 0]})
    np.testing.assert_array_equal(env.state(), before)  # nothing half-changed
    env.step(good)


# --------------------------------------------------------------------------- single-agent views
def test_chaser_view_with_straight_prey_is_the_single_env():
    from gymnasium.utils.env_checker import check_env

    from uav_chase_env.games.policies import StraightPrey

    view = pe.as_chaser_env(StraightPrey(), backend="numpy", init_offset=15.0)
    check_env(view, skip_render_check=True)
    single = UAVChaseEnv(backend="numpy", scenario="controlled", init_offset=15.0)
    for seed in (3, None):  # a seeded episode, then the next one of the same seeding
        obs_v, _ = view.reset(seed=seed)
        obs_s, _ = single.reset(seed=seed)
        np.testing.assert_array_equal(obs_v, obs_s)
        rs = np.random.default_rng(0)
        done = False
        while not done:
            a = rs.uniform(-1, 1, 3)
            obs_v, r_v, te_v, tr_v, _ = view.step(a)
            obs_s, r_s, te_s, tr_s, _ = single.step(a)
            np.testing.assert_array_equal(obs_v, obs_s)
            assert (r_v, te_v, tr_v) == (r_s, te_s, tr_s)
            done = te_s or tr_s
    with pytest.raises(RuntimeError):
        view.step(np.zeros(3))


def test_prey_view_against_the_paper_controller():
    from gymnasium.utils.env_checker import check_env

    from baselines.policies import PaperController

    cfg = ChaseConfig.from_kwargs("hover")
    env = pe.as_prey_env(PaperController(cfg), backend="numpy")
    check_env(env, skip_render_check=True)
    env.reset(seed=0)
    total, steps, in_view = 0.0, 0, 0
    done = False
    while not done:
        _, r, te, tr, info = env.step(np.array([0.0, 0.0]))
        total += r
        steps += 1
        in_view += info["in_view"]
        assert r == (-1.0 if info["in_view"] else 0.0)
        done = te or tr
    assert total == -in_view and in_view > 0.5 * steps  # the paper's controller follows a straight drive


def test_vector_views_autoreset_and_match_the_single_views():
    from uav_chase_env.games.policies import EvasivePrey

    venv = pe.as_chaser_env(EvasivePrey(), num_games=3, num_chasers=2, backend="numpy", episode_seconds=3.0)
    assert venv.num_envs == 6 and venv.observation_space.shape[0] == 6
    obs, _ = venv.reset(seed=10)
    rs = np.random.default_rng(0)
    ended = False
    for _ in range(35):
        obs, rew, term, trunc, infos = venv.step(rs.uniform(-1, 1, (6, 3)))
        assert rew.shape == (6,) and obs.shape == venv.observation_space.shape
        if (term | trunc).any():
            ended = True
            assert infos["_final_obs"].tolist() == (term | trunc).tolist()
            assert (venv.batch.state.t[np.repeat(term | trunc, 1)] == 0).all()  # reset in the step
    assert ended
    # Game g of a vector view seeded s is the single view seeded s + g.
    from baselines.policies import PaperController

    cfg = ChaseConfig.from_kwargs("hover")
    vp = pe.as_prey_env([PaperController(cfg)], num_games=2, backend="numpy")
    sp = pe.as_prey_env(PaperController(cfg), backend="numpy")
    ov, _ = vp.reset(seed=20)
    os_, _ = sp.reset(seed=21)
    np.testing.assert_array_equal(ov[1], os_)
    for _ in range(30):
        a = rs.uniform(-1, 1, (2, 2))
        ov, rv, *_ = vp.step(a)
        os_, rs_, *_ = sp.step(a[1])
        np.testing.assert_array_equal(ov[1], os_)
        assert rv[1] == rs_


def test_view_bad_input():
    from uav_chase_env.games.policies import StraightPrey

    cfg = ChaseConfig.from_kwargs("hover")
    from baselines.policies import PaperController

    with pytest.raises(ValueError, match="chaser_policies"):
        pe.as_prey_env([PaperController(cfg)], num_chasers=2, num_games=1, backend="numpy")
    with pytest.raises(ValueError, match="num_chasers"):
        pe.as_chaser_env(StraightPrey(), num_chasers=2, backend="numpy")
    with pytest.raises(ValueError, match="policy"):
        pe.as_chaser_env(42, backend="numpy")
    env = pe.as_chaser_env(StraightPrey(), backend="numpy")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(2))


def test_docs_table_is_the_script_output():
    import runpy
    from pathlib import Path

    root = Path(__file__).resolve().parents[1]
    script = runpy.run_path(str(root / "scripts" / "game_numbers.py"))
    table = script["table"](20, "numpy")
    assert table in (root / "docs" / "game.md").read_text()


def test_prey_sensing_delay_and_noise():
    delay = 0.5
    env = _game(num_chasers=2, init_offset=30.0, prey_sensing_delay=delay, prey_sensing_noise_var=0.0)
    n = int(round(delay / env.config.dt))
    obs, infos = env.reset(seed=3)
    history = [[infos[c]["chaser_pos"].copy() for c in env.chasers]]
    rs = np.random.default_rng(0)
    for t in range(30):
        obs, _, _, _, infos = env.step({a: rs.uniform(-1, 1, env.action_space(a).shape) for a in env.agents})
        history.append([infos[c]["chaser_pos"].copy() for c in env.chasers])
        prey = infos["prey_0"]["prey_pos"]
        seen = history[max(0, t + 1 - n)]
        for j in range(2):
            got = obs["prey_0"][4 + 6 * j : 7 + 6 * j]
            want = [seen[j][0] - prey[0], seen[j][1] - prey[1], seen[j][2]]
            np.testing.assert_allclose(got, want, atol=1e-3)  # n steps late, exactly without noise
    noisy = _game(prey_sensing_noise_var=5.0, init_offset=30.0)
    quiet = _game(prey_sensing_noise_var=0.0, init_offset=30.0)
    errs = []
    for e in (noisy, quiet):
        e.reset(seed=8)
    for _ in range(200):
        acts = {"chaser_0": [0.2, 0.1, 0.0], "prey_0": [0.0, 0.0]}
        errs.append(noisy.step(acts)[0]["prey_0"][4:7] - quiet.step(acts)[0]["prey_0"][4:7])
        if not noisy.agents:
            break
    assert np.std(errs) == pytest.approx(np.sqrt(5.0), rel=0.15)


def test_game_goes_on_while_one_chaser_sees_the_prey():
    from baselines.policies import PaperController

    env = _game(num_chasers=2, lost_time=1.0, episode_seconds=10.0)
    pol = PaperController(env.config)
    obs, _ = env.reset(seed=1)
    d = env.game.model.obs_dim
    lost_1 = 0
    while env.agents:
        acts = {"chaser_0": pol.predict(obs["chaser_0"][:d])[0], "chaser_1": [1, 0, 1], "prey_0": [0, 0]}
        obs, _, term, trunc, info = env.step(acts)
        lost_1 = 0 if info["chaser_1"]["in_fov"] else lost_1 + 1
    assert lost_1 > env.game.model.n_lost  # chaser 1 lost it long ago ...
    assert trunc["prey_0"] and not term["prey_0"]  # ... but chaser 0 kept it: the horizon ended it


def test_road_prey_stops_at_the_map_edge():
    env = _game(prey_dynamics="road", lost_time=1000.0, scenario_options={"bound": 70.0, "block": 20.0})
    env.reset(seed=0)
    for _ in range(100):  # full throttle, straight on east: the street ends at x = 60 m
        _, *_, info = env.step({"chaser_0": [0, 0, 0], "prey_0": [1.0, 0.0]})
        assert info["prey_0"]["prey_pos"][0] <= 60.0
    assert info["prey_0"]["prey_pos"][0] == 60.0 and np.hypot(*info["prey_0"]["prey_vel"]) < 0.1
    for t in range(100):  # it waits there until it turns left (north), then drives straight on
        _, *_, info = env.step({"chaser_0": [0, 0, 0], "prey_0": [0.5, -1.0 if 10 <= t < 12 else 0.0]})
        if t < 10:
            assert info["prey_0"]["prey_pos"].tolist() == [60.0, 0.0]
    assert info["prey_0"]["prey_pos"][0] == 60.0 and info["prey_0"]["prey_pos"][1] > 20.0


def test_rgb_array_render():
    pytest.importorskip("pygame")
    env = _game(render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    env.step({"chaser_0": [1, 0, 0], "prey_0": [1, 0]})
    frame = env.render()
    assert frame.shape == (400, 640, 3) and frame.dtype == np.uint8 and not np.array_equal(first, frame)
    env.close()
    with pytest.raises(ValueError, match="render_mode"):
        _game(render_mode="video")


def test_batch_refuses_to_step_an_ended_game():
    b = pe.batch(2, backend="numpy", episode_seconds=0.5)
    ca, pa = b.check_actions(np.zeros((2, 3)), np.zeros((2, 2)))
    with pytest.raises(RuntimeError, match="reset"):
        b.step(ca, pa)
    b.reset(np.arange(2), seed=0)
    for _ in range(5):
        _, _, term, trunc = b.step(ca, pa)
    assert trunc.all()
    with pytest.raises(RuntimeError, match=r"games \[0, 1\]"):
        b.step(ca, pa)
    b.reset(np.array([0, 1]))
    b.step(ca, pa)
    with pytest.raises(ValueError, match="prey action"):
        b.check_actions(np.zeros((2, 3)), np.zeros((2, 3)))


# --------------------------------------------------------------------------- audit: bad input
def test_game_refuses_the_gimbal_camera():
    # The gimbal's action has 5 entries, the game's chasers 3: refused before anything runs.
    for make in (lambda: pe.parallel_env(camera="gimbal"), lambda: pe.batch(2, camera="gimbal"),
                 lambda: pe.as_chaser_env(EvasivePrey(), camera="gimbal", backend="numpy")):
        with pytest.raises(ValueError, match="camera='gimbal'"):
            make()
    assert pe.parallel_env(camera="body", backend="numpy").action_space("chaser_0").shape == (3,)


class _RandomPrey:
    """A stateful fixed prey: every call draws from its own generator."""

    def __init__(self) -> None:
        self.rng = np.random.default_rng(0)

    def __call__(self, obs):
        return self.rng.uniform(-1, 1, (len(obs), 2))


@pytest.mark.parametrize("side", ["prey", "chaser"])
def test_a_rejected_view_step_leaves_no_trace(side):
    from baselines.policies import PaperController

    def make():
        if side == "prey":
            return pe.as_prey_env(PaperController(ChaseConfig.from_kwargs("hover")), backend="numpy")
        return pe.as_chaser_env(_RandomPrey(), backend="numpy")

    env, twin = make(), make()
    n = env.action_space.shape[0]
    rs = np.random.default_rng(1)
    outs = [e.reset(seed=3)[0] for e in (env, twin)]
    for i in range(15):
        if i == 5:  # the bad action: refused before the fixed side acts
            with pytest.raises(ValueError, match=f"invalid {side} action"):
                env.step([np.nan] + [0.0] * (n - 1))
        a = rs.uniform(-1, 1, n)
        outs = [e.step(a) for e in (env, twin)]
        np.testing.assert_array_equal(outs[0][0], outs[1][0])
        assert outs[0][1:4] == outs[1][1:4]


def test_game_argument_caps():
    from uav_chase_env.games.batch import MAX_CHASERS

    for kw, field in ((dict(prey_sensing_delay=1e300), "prey_sensing_delay"),
                      (dict(prey_sensing_delay=1e9), "prey_sensing_delay"),
                      (dict(scenario_options="x"), "scenario_options"),
                      (dict(num_chasers=10**9), "num_chasers"),
                      (dict(num_chasers=MAX_CHASERS + 1), "num_chasers")):
        with pytest.raises(ValueError, match=f"invalid {field}="):
            pe.parallel_env(backend="numpy", **kw)
        with pytest.raises(ValueError, match=f"invalid {field}="):
            pe.batch(2, backend="numpy", **kw)
    assert pe.batch(1, backend="numpy", num_chasers=MAX_CHASERS).k == MAX_CHASERS


def test_game_seeds_are_the_single_envs():
    env, twin = _game(), _game()
    env.reset(seed=4)
    before = env.state().copy()
    for bad in (1.5, "5", True, np.bool_(True), np.float64(2.7), -1, np.zeros((2, 1), int)):
        with pytest.raises(ValueError, match="invalid seed="):
            env.reset(seed=bad)
    np.testing.assert_array_equal(env.state(), before)  # nothing changed
    np.testing.assert_array_equal(env.reset(seed=np.int64(7))[0]["prey_0"], twin.reset(seed=7)[0]["prey_0"])
    b = pe.batch(2, backend="numpy")
    with pytest.raises(ValueError, match=r"invalid seed\[1\]=2.5"):
        b.reset(np.arange(2), [1, 2.5])
    b.reset(np.arange(2), np.array([5, 9]))  # one seed per game, as the vector env takes them
    obs = b.chaser_obs()
    b.reset(np.arange(2), [5, 9])
    np.testing.assert_array_equal(b.chaser_obs(), obs)
    from uav_chase_env.games.policies import StraightPrey

    side = pe.as_chaser_env(StraightPrey(), backend="numpy")
    with pytest.raises(ValueError, match="invalid seed="):
        side.reset(seed=1.5)
    np.testing.assert_array_equal(side.reset(seed=np.int64(7))[0], twin.reset(seed=7)[0]["chaser_0"])


def test_batch_reset_checks_games_before_any_change():
    b = pe.batch(3, backend="numpy")
    b.reset(np.arange(3), seed=0)
    b.step(*b.check_actions(np.zeros((3, 3)), np.zeros((3, 2))))
    keys, t, obs = b._base_keys.copy(), b.state.t.copy(), b.chaser_obs()
    for bad in (np.array([5]), [-1], [1.5], [True], [[0]], [1, 1], 0):
        with pytest.raises(ValueError, match="invalid games="):
            b.reset(bad, seed=0)
    np.testing.assert_array_equal(b._base_keys, keys)  # not re-seeded
    np.testing.assert_array_equal(b.state.t, t)
    np.testing.assert_array_equal(b.chaser_obs(), obs)
    b.reset([2])  # a list of indices is fine
    assert b.state.t.tolist() == [1, 1, 0]
