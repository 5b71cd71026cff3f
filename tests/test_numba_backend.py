"""The compiled backend: same episodes as the NumPy reference up to rounding, exact within itself.

(Exactness of the compiled vector env against SyncVectorEnv of compiled single envs, across
autoresets, is in ``test_vector_env.py``, parametrised over both backends.)
"""

import copy
import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

from uav_chase_env import ChaseConfig
from uav_chase_env.core import numba_kernels, reward

from .conftest import FIXED, HOVER

pytest.importorskip("numba")

TRACK = np.cumsum(np.random.default_rng(3).normal(0.0, 1.0, (300, 2)), axis=0)

#: The agreement bound between the drivers (docs/performance.md, "Agreement between the
#: drivers"): identical done and validity flags, states and rewards within RTOL relative plus
#: ATOL, observations within float32 rounding of that.
RTOL = ATOL = 1e-9

SCENARIOS = {
    "paper": {},
    "random": {"scenario": "random"},
    "stop_and_go": {"scenario": "stop_and_go"},
    "evasive": {"scenario": "evasive"},
    "replay": {"scenario": "replay", "prey_trajectory": TRACK},
}
#: Each sensing option (and the realism options) meets every scenario once per airframe.
SENSING = [
    {},
    {"dropout_prob": 0.1, "dropout_burst_mean": 0.5},
    {"delay_jitter": 0.2, "delay": 1.0},
    {"fov_gated": True, "pos_noise_var": 20.0, "vel_noise_var": 20.0},
    {"wind_speed": 3.0, "gust_std": 1.0, "init_offset": 10.0, "init_heading_range": 30.0,
     "init_speed_range": 3.0},
]
CASES, IDS = [], []
for _env, _name in ((HOVER, "hover"), (FIXED, "fw")):
    for _k, (_scen, _kw) in enumerate(SCENARIOS.items()):
        _j = (_k + (_name == "fw")) % len(SENSING)
        CASES.append((_env, {**_kw, **SENSING[_j]}))
        IDS.append(f"{_name}-{_scen}-sensing{_j}")
CASES.append((HOVER, {"scenario": "random", "dropout_prob": 0.1, "dropout_burst_mean": 0.5, "fov_gated": True,
                      "delay_jitter": 0.2}))
IDS.append("hover-random-all-sensing")
CASES.append((FIXED, {"scenario": "stop_and_go", "lost_time": float("inf")}))
IDS.append("fw-stop_and_go-never-lost")


def _rollout(env_id, kwargs, backend, n=3, steps=300):
    vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend=backend,
                       **kwargs)
    actions = np.random.default_rng(1).uniform(-1.2, 1.2, (steps, n, 3))
    obs, _ = vec.reset(seed=11)
    out = {"obs": [obs], "reward": [], "done": [], "valid": [], "in_fov": [], "distance": [], "prey": [],
           "chaser": [], "vel": [], "terms": []}
    for a in actions:
        obs, rew, term, trunc, info = vec.step(a)
        out["obs"].append(obs)
        out["reward"].append(rew)
        out["done"].append(term | trunc)
        out["valid"].append(info["measurement_valid"])
        out["in_fov"].append(info["in_fov"])
        out["distance"].append(info["distance"])
        out["prey"].append(info["prey_pos"])
        out["chaser"].append(info["chaser_pos"])
        out["vel"].append(info["chaser_vel"])
        out["terms"].append([info["reward_terms"][t] for t in reward.TERMS])
    return {k: np.array(v) for k, v in out.items()}


@pytest.mark.parametrize("env_id, kwargs", CASES, ids=IDS)
def test_agrees_with_the_numpy_reference(env_id, kwargs):
    ref = _rollout(env_id, kwargs, "numpy")
    fast = _rollout(env_id, kwargs, "numba")
    assert ref["done"].sum() >= 1 or kwargs.get("lost_time") == float("inf")  # autoresets ran
    for flags in ("done", "valid", "in_fov"):  # same episodes, autoresets and measurements
        np.testing.assert_array_equal(fast[flags], ref[flags], err_msg=flags)
    for key in ("prey", "chaser", "vel", "distance", "reward", "terms"):
        np.testing.assert_allclose(fast[key], ref[key], rtol=RTOL, atol=ATOL, err_msg=key)
    np.testing.assert_allclose(fast["obs"], ref["obs"], rtol=1e-6, atol=1e-6)  # float32 entries


def test_an_evasive_prey_that_stops_under_the_chaser_agrees_too():
    """Tracked closely (the paper controller), the evasive prey brakes to a stop and then flees
    with the chaser right behind it: a tie in the side it flees to, which rounding used to
    break differently in each backend (seed 1019 parted by 0.14 m)."""
    from baselines.registry import make_policy

    for seed in (1005, 1019):
        tracks = {}
        for backend in ("numpy", "numba"):
            env = gym.make(HOVER, scenario="evasive", backend=backend)
            policy, (obs, _) = make_policy("paper", env), env.reset(seed=seed)
            tracks[backend] = []
            for _ in range(250):
                obs, _, term, trunc, info = env.step(policy.predict(obs, deterministic=True)[0])
                tracks[backend].append(np.r_[info["prey_pos"], info["prey_vel"], info["chaser_pos"]])
                if term or trunc:
                    break
        np.testing.assert_allclose(tracks["numba"], tracks["numpy"], rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("how", ["pickle", "deepcopy"])
def test_copies_continue_identically(how):
    env = gym.make(FIXED, backend="numba", dropout_prob=0.1)
    env.reset(seed=3)
    for _ in range(40):
        env.step(env.action_space.sample())
    twin = pickle.loads(pickle.dumps(env)) if how == "pickle" else copy.deepcopy(env)
    a = np.random.default_rng(0).uniform(-1, 1, (60, 3)).astype(np.float32)
    for x in a:
        r1, r2 = env.step(x), twin.step(x)
        np.testing.assert_array_equal(r1[0], r2[0])
        assert r1[1:4] == r2[1:4]
        if r1[2] or r1[3]:
            break


def test_unpickled_vector_env_continues_identically():
    # The copy's route arrays (the road route's leg table, the legs built so far) are the
    # kernels' own, unconverted.
    vec = gym.make_vec(HOVER, num_envs=4, vectorization_mode="vector_entry_point", backend="numba")
    vec.reset(seed=5)
    actions = np.random.default_rng(2).uniform(-1, 1, (90, 4, 3))
    for a in actions[:30]:
        vec.step(a)
    twin = pickle.loads(pickle.dumps(vec))
    assert twin.unwrapped.state.route["resume"][:, 0].max() > 0  # some legs were built
    for a in actions[30:]:
        r1, r2 = vec.step(a), twin.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        np.testing.assert_array_equal(r1[4]["prey_pos"], r2[4]["prey_pos"])


@pytest.mark.parametrize("env_id", [HOVER, FIXED])
def test_passes_the_gymnasium_checker(env_id):
    env = gym.make(env_id, backend="numba", scenario="random").unwrapped
    check_env(env, skip_render_check=True)


def test_single_env_info_types_match_the_reference():
    infos = []
    for backend in ("numpy", "numba"):
        env = gym.make(HOVER, backend=backend)
        env.reset(seed=0)
        out = env.step(np.zeros(3, dtype=np.float32))
        infos.append(out)
    (o1, r1, te1, tr1, i1), (o2, r2, te2, tr2, i2) = infos
    assert type(r1) is type(r2) and type(te1) is type(te2) and type(tr1) is type(tr2)
    assert i1.keys() == i2.keys()
    for k in i1:
        assert type(i1[k]) is type(i2[k]), k
        if isinstance(i1[k], np.ndarray):
            assert i1[k].shape == i2[k].shape and i1[k].dtype == i2[k].dtype, k
    assert i1["reward_terms"].keys() == i2["reward_terms"].keys()


def test_unknown_backend_is_rejected():
    with pytest.raises(ValueError, match="backend"):
        ChaseConfig(backend="cuda")


@pytest.mark.parametrize("kwargs", [{}, {"airframe": "fixed_wing", "scenario": "evasive", "fov_gated": True,
                                         "wind_speed": 1.0, "lost_time": float("inf")}])
def test_constants_cross_into_compiled_code_unchanged(kwargs):
    import numba

    from uav_chase_env.core import params, sim

    model = sim.Model(ChaseConfig.from_kwargs(**dict(kwargs, backend="numba")))
    p = model.params
    rec = params.as_record(p)
    assert rec.dtype.names == params.Params._fields
    assert [tuple(v) if isinstance(v, np.ndarray) else v for v in rec[0].tolist()] == list(p)

    @numba.njit
    def read(r):  # compiled code reads the record by field name
        q = r[0]
        return q.dt, q.H, q.fixed_wing, q.n_lost, q.ev_cruise_speed, q.weights[0], q.weights[3]

    assert read(rec) == (p.dt, p.H, p.fixed_wing, p.n_lost, p.ev_cruise_speed, p.weights[0], p.weights[3])


@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next", "same"])
@pytest.mark.parametrize("env_id", [HOVER, FIXED])
def test_threads_do_not_change_results(env_id, mode):
    # 300 sub-envs: enough for the threaded kernels (numba_kernels.PARALLEL_MIN_ENVS).
    n = numba_kernels.PARALLEL_MIN_ENVS + 44
    runs = []
    for threads in (1, 2):
        vec = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point",
                           backend="numba", threads=threads, lost_time=0.5,
                           episode_seconds=2.0, autoreset_mode=mode)
        obs, _ = vec.reset(seed=5)
        out = [obs]
        rng = np.random.default_rng(2)
        ended = 0
        for _ in range(60):
            obs, rew, term, trunc, info = vec.step(rng.uniform(-1, 1, (n, 3)))
            out += [obs, rew, term, trunc, info["prey_pos"]]
            if "final_obs" in info:
                out += [np.stack(info["final_obs"][info["_final_obs"]]), info["final_info"]["distance"]]
            ended += int((term | trunc).sum())
        runs.append(out)
        assert ended >= 2 * n  # all sub-envs reset together: threaded resets ran
    for a, b in zip(*runs, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("kwargs, msg", [
    ({"threads": 0}, "invalid threads=0"),
    ({"threads": 1.5}, "invalid threads=1.5"),
    ({"threads": 2, "backend": "numpy"}, "needs the compiled path"),
])
def test_bad_threads_are_rejected(kwargs, msg):
    with pytest.raises(ValueError, match=msg):
        ChaseConfig(**kwargs)


def test_compiled_float_modulo_is_numpys_bit_for_bit():
    import numba

    from uav_chase_env.core.numba_kernels import ops

    mod = numba.njit(lambda a, b: ops.mod(a, b))
    b = 2 * np.pi
    rng = np.random.default_rng(4)
    a = np.concatenate([rng.uniform(-3 * b, 3 * b, 20_000), rng.uniform(-1e-12, 1e-12, 1000),
                        [0.0, -0.0, b, -b, 2 * b, -2 * b, np.nextafter(b, 0), np.nextafter(-b, 0),
                         np.nextafter(2 * b, 0), -1e-300, 1e-300, np.inf, -np.inf, np.nan]])
    got = np.array([mod(x, b) for x in a.tolist()])
    with np.errstate(invalid="ignore"):  # inf % b is NaN
        want = np.mod(a, b)
    np.testing.assert_array_equal(got.view(np.int64)[~np.isnan(want)], want.view(np.int64)[~np.isnan(want)])
    assert np.isnan(got[np.isnan(want)]).all()
    for bb in (-b, 0.7):  # the fallback for other divisors
        assert mod(1.3, bb) == 1.3 % bb


def test_compiled_episode_keys_are_the_reference_keys():
    import numba

    from uav_chase_env.core import rng
    from uav_chase_env.core.numba_kernels.rng import episode_key

    @numba.njit
    def keys_of(base, ep, out):
        for i in range(base.shape[0]):
            out[i] = episode_key(base[i], ep[i])

    g = np.random.default_rng(9)
    base = g.integers(0, 2**63, 500, dtype=np.int64).astype(np.uint64)
    ep = g.integers(0, 2**40, 500, dtype=np.int64).astype(np.uint64)
    got = np.empty(500, dtype=np.uint64)
    keys_of(base, ep, got)
    np.testing.assert_array_equal(got, rng.episode_keys(base, ep))


def test_replayed_tracks_can_change_between_resets():
    """Sub-envs replaying different tracks at once (a reset option with a reset mask), through
    the compiled kernels, equal single compiled envs given the same tracks."""
    t1 = np.stack([np.linspace(0, 100, 200), np.linspace(0, 20, 200)], 1)
    t2 = np.stack([np.linspace(0, -60, 150), np.sin(np.linspace(0, 6, 150)) * 10], 1)
    vec = gym.make_vec(HOVER, num_envs=3, vectorization_mode="vector_entry_point", backend="numba",
                       scenario="replay", prey_trajectory=t1)
    vec.reset(seed=4)
    singles = [gym.make(HOVER, backend="numba", scenario="replay", prey_trajectory=t1) for _ in range(3)]
    for i, s in enumerate(singles):
        s.reset(seed=4 + i)
    a = np.random.default_rng(3).uniform(-1, 1, (40, 3, 3))
    for k in range(20):
        out = vec.step(a[k])
        for i, s in enumerate(singles):
            np.testing.assert_array_equal(out[0][i], s.step(a[k, i])[0])
    # sub-env 1 starts a new episode on another track; the others keep replaying t1
    obs, info = vec.reset(options={"prey_trajectory": t2, "reset_mask": np.array([False, True, False])})
    o1, _ = singles[1].reset(options={"prey_trajectory": t2})
    np.testing.assert_array_equal(obs[1], o1)
    np.testing.assert_allclose(info["prey_pos"][1], t2[0])
    for k in range(20, 40):
        out = vec.step(a[k])
        for i, s in enumerate(singles):
            np.testing.assert_array_equal(out[0][i], s.step(a[k, i])[0])


@pytest.mark.parametrize("kwargs", [
    {"scenario": "replay", "prey_trajectory": TRACK[:90], "wind_speed": 2.0},
    {"airframe": "fixed_wing", "scenario": "paper", "dropout_prob": 0.3, "fov_gated": True},
], ids=["replay-wind", "fw-gated"])
@pytest.mark.parametrize("mode", [AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP], ids=["next", "same"])
def test_autoreset_inside_the_step_kernel_matches_single_envs(kwargs, mode):
    """The vector env resets the sub-envs that ended inside the step kernel (next step:
    instead of stepping them; same step: right after their last step): with a horizon cap,
    wind drawn after the kernel and a replayed track, it still equals single compiled envs
    under Gymnasium's autoreset of that mode."""
    n, cap = 4, 37
    kwargs = dict(kwargs, backend="numba")
    vec = gym.make_vec(HOVER, num_envs=n, vectorization_mode="vector_entry_point",
                       max_episode_steps=cap, autoreset_mode=mode, **kwargs)
    sync = gym.vector.SyncVectorEnv([lambda: gym.make(HOVER, max_episode_steps=cap, **kwargs)
                                     for _ in range(n)], autoreset_mode=mode)
    np.testing.assert_array_equal(vec.reset(seed=21)[0], sync.reset(seed=21)[0])
    actions = np.random.default_rng(4).uniform(-1, 1, (130, n, 3)).astype(np.float32)
    resets = 0
    for a in actions:
        r1, r2 = vec.step(a), sync.step(a)
        for x, y in zip(r1[:4], r2[:4], strict=True):
            np.testing.assert_array_equal(x, y)
        for key in ("chaser_pos", "prey_pos", "time", "waypoint", "measurement_valid"):
            np.testing.assert_array_equal(r1[4][key], r2[4][key])
        if mode == AutoresetMode.SAME_STEP:
            done = r1[2] | r1[3]
            assert ("final_obs" in r1[4]) == ("final_obs" in r2[4]) == done.any()
            for i in np.flatnonzero(done):
                np.testing.assert_array_equal(r1[4]["final_obs"][i], r2[4]["final_obs"][i])
                for key in ("chaser_pos", "time", "in_fov", "measurement_valid"):
                    np.testing.assert_array_equal(r1[4]["final_info"][key][i], r2[4]["final_info"][key][i])
                assert r1[4]["final_info"]["reward_terms"]["in_view"][i] == \
                    r2[4]["final_info"]["reward_terms"]["in_view"][i]
        resets += int((r1[4]["time"] == 0).sum())
    assert resets >= 2 * n  # every sub-env went through autoresets


def test_same_step_blocks_needs_the_compiled_same_step_env():
    for kwargs in ({"backend": "numpy", "autoreset_mode": AutoresetMode.SAME_STEP},
                   {"backend": "numba", "autoreset_mode": AutoresetMode.NEXT_STEP}):
        vec = gym.make_vec(HOVER, num_envs=2, vectorization_mode="vector_entry_point", **kwargs)
        vec.reset(seed=0)
        with pytest.raises(ValueError, match="same_step_blocks needs backend='numba' and autoreset_mode"):
            vec.unwrapped.same_step_blocks(np.zeros((2, 3), np.float32))


def test_every_env_hands_the_kernel_the_same_record_dtypes():
    # Numba types an array of a dtype object it has not seen before on a slow path, at every
    # call: a second env with equal but new record dtypes paid ~3 us per step.
    from uav_chase_env.core.numba_kernels import sim as compiled_sim

    envs = [gym.make(HOVER).unwrapped, gym.make(HOVER, delay=1.0).unwrapped, gym.make(FIXED).unwrapped]
    recs = []
    for e in envs:
        e.reset(seed=0)
        cm = compiled_sim.compiled(e._model, e._state)
        recs.append((cm.rec.dtype, cm.lay.dtype))
    for rec, lay in recs[1:]:
        assert rec is recs[0][0] and lay is recs[0][1]
