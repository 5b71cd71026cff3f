"""The shipped pretrained agents load and beat the naive controller on a handful of episodes;
the camera agents act in the env of their recorded kwargs, on both backends."""

from __future__ import annotations

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

from baselines.learned_agents import read_agent, trained_on
from train.agent import load_run

PRETRAINED = Path(__file__).resolve().parents[1] / "train" / "pretrained"
IDS = ["HoverChase-v0", "FixedWingChase-v0"]
#: Agent folders beside the env ids' own, with the env they fly.
ENTRIES = [(env, env) for env in IDS] + [("FixedWingChase-v0-residual-standoff", "FixedWingChase-v0"),
                                         ("FixedWingChase-v0-residual-orbit", "FixedWingChase-v0"),
                                         ("FixedWingChase-v0-residual-standoff-dagger", "FixedWingChase-v0"),
                                         ("HoverChase-v0-residual-kalman", "HoverChase-v0"),
                                         ("HoverChase-v0-residual-kalman-fov-cost", "HoverChase-v0"),
                                         ("HoverChase-v0-residual-kalman-planar", "HoverChase-v0"),
                                         ("HoverChase-v0-residual-kalman-climb", "HoverChase-v0")]
#: Agents of the steerable cameras: folder, env, the env kwargs they were trained with.
CAMERA_ENTRIES = [
    ("FixedWingChase-v0-gimbal", "FixedWingChase-v0", {"camera": "gimbal"}),
    ("FixedWingChase-v0-gimbal-residual-standoff", "FixedWingChase-v0", {"camera": "gimbal"}),
    ("FixedWingChase-v0-gimbal-occlusion-residual-standoff", "FixedWingChase-v0",
     {"camera": "gimbal", "occlusion": True}),
]
ALLOWED = {"model.zip", "vecnormalize.pkl", "config.yml", "eval.json", "README.md"}


def _folder(name: str) -> Path:
    d = PRETRAINED / name
    if not (d / "model.zip").is_file():
        pytest.skip(f"no pretrained agent in {d} yet (train it with the command in docs/training.md)")
    return d


@pytest.mark.parametrize("name,env", ENTRIES)
def test_pretrained_folder_is_small_and_complete(name, env):
    d = _folder(name)
    names = {p.name for p in d.iterdir()}
    assert {"model.zip", "vecnormalize.pkl", "config.yml"} <= names <= ALLOWED
    assert sum(p.stat().st_size for p in d.iterdir()) < 1_500_000
    pol = load_run(d, gym.make("uav_chase_env/" + env))
    assert pol.config["env"] == "uav_chase_env/" + env
    assert "command" in pol.config and pol.config["timesteps_done"] > 0


@pytest.mark.parametrize("name,env", ENTRIES)
def test_pretrained_beats_naive(name, env):
    from baselines.evaluate import evaluate_policies

    d = _folder(name)
    res = evaluate_policies(env, [str(d), "naive"], episodes=4, seed=1000, progress=False)
    learned, naive = res["policies"][f"learned:{name}"], res["policies"]["naive"]
    assert learned["in_view_fraction"] >= naive["in_view_fraction"]
    assert learned["mean_norm_distance"] < naive["mean_norm_distance"]


RESIDUALS = [("FixedWingChase-v0-residual-standoff", "FixedWingChase-v0", "standoff"),
             ("FixedWingChase-v0-residual-orbit", "FixedWingChase-v0", "orbit"),
             ("FixedWingChase-v0-residual-standoff-dagger", "FixedWingChase-v0", "standoff"),
             ("HoverChase-v0-residual-kalman", "HoverChase-v0", "kalman"),
             ("HoverChase-v0-residual-kalman-fov-cost", "HoverChase-v0", "kalman"),
             ("HoverChase-v0-residual-kalman-planar", "HoverChase-v0", "kalman"),
             ("HoverChase-v0-residual-kalman-climb", "HoverChase-v0", "kalman_climb")]


@pytest.mark.parametrize("name,env_id,base", RESIDUALS)
@pytest.mark.parametrize("backend", ["numpy", "numba"])
def test_residual_agent_is_the_composition_and_acts_in_both_backends(name, env_id, base, backend):
    import numpy as np

    from train.residual import ResidualPolicy

    d = _folder(name)
    env = gym.make_vec("uav_chase_env/" + env_id, num_envs=3, vectorization_mode="vector_entry_point",
                       backend=backend)
    assert env.unwrapped.config.backend == backend
    pol = load_run(d, env)
    assert isinstance(pol, ResidualPolicy) and pol.config["hyperparams"]["residual"]["base"] == base
    obs, _ = env.reset(seed=[1000, 1001, 1002])
    start = np.ones(3, dtype=bool)
    for _ in range(20):
        action, _ = pol.predict(obs, episode_start=start)
        assert action.shape == (3, 3) and np.all(np.abs(action) <= 1)
        obs, *_ = env.step(action)
        start[:] = False


@pytest.mark.parametrize("name,env,kwargs", CAMERA_ENTRIES)
def test_camera_agent_config_records_its_env(name, env, kwargs):
    d = _folder(name)
    names = {p.name for p in d.iterdir()}
    assert {"model.zip", "vecnormalize.pkl", "config.yml"} <= names <= ALLOWED
    assert sum(p.stat().st_size for p in d.iterdir()) < 1_500_000
    single = gym.make("uav_chase_env/" + env, **kwargs)
    pol = load_run(d, single)
    assert pol.config["env"] == "uav_chase_env/" + env and pol.config["env_kwargs"] == kwargs
    assert "command" in pol.config and pol.config["timesteps_done"] > 0
    assert trained_on(read_agent(d), env, kwargs)
    from train.residual import ResidualPolicy

    residual = (pol.config.get("hyperparams") or {}).get("residual")
    assert isinstance(pol, ResidualPolicy) == (residual is not None)  # published under its own name
    assert name.endswith("-residual-standoff") == (residual is not None and residual["base"] == "standoff")
    assert pol.model.action_space.shape == single.action_space.shape == (5,)  # the gimbal's action
    assert pol.model.observation_space.shape == single.observation_space.shape
    with pytest.raises(ValueError, match="expects"):  # the nadir env's observation does not fit
        load_run(d, gym.make("uav_chase_env/" + env))


@pytest.mark.parametrize("backend", ["numpy", "numba"])
@pytest.mark.parametrize("name,env,kwargs", CAMERA_ENTRIES)
def test_camera_agent_acts_in_both_backends(name, env, kwargs, backend):
    d = _folder(name)
    venv = gym.make_vec("uav_chase_env/" + env, num_envs=3, vectorization_mode="vector_entry_point",
                        backend=backend, **kwargs)
    assert venv.unwrapped.config.backend == backend
    pol = load_run(d, venv)
    obs, _ = venv.reset(seed=[1000, 1001, 1002])
    start = np.ones(3, dtype=bool)
    for _ in range(20):
        action, _ = pol.predict(obs, episode_start=start)
        assert action.shape == (3, 5) and np.all(np.abs(action) <= 1)
        obs, _, term, trunc, _ = venv.step(action)
        start = term | trunc
    single = gym.make("uav_chase_env/" + env, backend=backend, **kwargs)
    obs, _ = single.reset(seed=1000)
    action, _ = pol.predict(obs)
    assert action.shape == (5,)
    single.step(action)


@pytest.mark.parametrize("name,env,kwargs", CAMERA_ENTRIES)
def test_camera_agent_keeps_the_prey_like_naive(name, env, kwargs):
    """In-view at least naive's, and no more losses, on the agent's own env (its d/r is not
    compared: these agents fly lower than the classical policies, which shrinks the footprint)."""
    from baselines.evaluate import evaluate_policies

    d = _folder(name)
    res = evaluate_policies(env, [str(d), "naive"], episodes=4, seed=1000, env_kwargs=kwargs, progress=False)
    learned, naive = res["policies"][f"learned:{name}"], res["policies"]["naive"]
    assert learned["in_view_fraction"] >= naive["in_view_fraction"]
    assert learned["loss_rate"] <= naive["loss_rate"]
