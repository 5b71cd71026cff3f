"""A hash of seeded episodes per configuration: what "the same episodes bit for bit" is checked with.

Usage::

    python benchmarks/digest_episodes.py [--backend numba|numpy] [--steps 700]

Runs each configuration below as a 24-sub-env vector env through both autoreset modes
(seeded reset, seeded uniform actions) and as a single env (seeded action space, resets at
episode ends), hashes the observations, rewards and termination flags, and prints one SHA-256
prefix per configuration. Run it at two commits: equal lines mean equal episodes, bit for bit,
on this machine (another machine's C library may round differently).
"""

from __future__ import annotations

import hashlib

import gymnasium as gym
import numpy as np

import uav_chase_env  # noqa: F401  (registers the ids)
from baselines.cli import ArgumentParser, positive_int

HOVER, FIXED_WING = "uav_chase_env/HoverChase-v0", "uav_chase_env/FixedWingChase-v0"
CONFIGS = {
    "hover": (HOVER, {}),
    "fixed_wing-gimbal-occlusion-wind": (FIXED_WING, {"camera": "gimbal", "occlusion": True,
                                                      "wind_speed": 3.0}),
    "hover-evasive-dropout-noise": (HOVER, {"scenario": "evasive", "dropout_prob": 0.2,
                                            "pos_noise_var": 20.0}),
    "fixed_wing-stop_and_go-delay": (FIXED_WING, {"scenario": "stop_and_go", "delay": 1.0}),
    "hover-random": (HOVER, {"scenario": "random"}),
    "hover-random-9-components": (HOVER, {"scenario": "random",
                                          "scenario_options": {"n_components": 9, "bandwidth": 0.35}}),
    "fixed_wing-paper-3-rows": (FIXED_WING, {"scenario_options": {
        "block": 37.3, "n_rows": 3, "max_east_blocks": 2, "max_vertical_blocks": 3, "v_turn": 6.0,
        "v_max": 18.0, "accel": 2.5}}),
    "hover-paper-1-row": (HOVER, {"scenario_options": {"n_rows": 1, "max_east_blocks": 1}}),
    "fixed_wing-stop_and_go-no-stops": (FIXED_WING, {"scenario": "stop_and_go", "scenario_options": {
        "stop_time": (0.0, 0.0), "heading_random": False}}),
    "hover-40s": (HOVER, {"lost_time": float("inf")}),
    "fixed_wing-stop_and_go-40s": (FIXED_WING, {"scenario": "stop_and_go", "lost_time": float("inf")}),
}
N_ENVS = 24


def digest(env_id: str, kwargs: dict, backend: str, steps: int) -> str:
    """SHA-256 prefix of one configuration's episodes (vector env in both modes, single env)."""
    h = hashlib.sha256()
    for mode in (gym.vector.AutoresetMode.NEXT_STEP, gym.vector.AutoresetMode.SAME_STEP):
        env = gym.make_vec(env_id, num_envs=N_ENVS, vectorization_mode="vector_entry_point",
                           autoreset_mode=mode, backend=backend, **kwargs)
        env.reset(seed=3)
        g = np.random.default_rng(0)
        for _ in range(steps):
            action = g.uniform(-1, 1, (N_ENVS,) + env.single_action_space.shape).astype(np.float32)
            obs, rew, term, _, _ = env.step(action)
            h.update(obs.tobytes())
            h.update(rew.tobytes())
            h.update(term.tobytes())
        env.close()
    env = gym.make(env_id, backend=backend, **kwargs)
    env.reset(seed=5)
    env.action_space.seed(0)
    for _ in range(steps):
        obs, rew, term, trunc, _ = env.step(env.action_space.sample())
        h.update(obs.tobytes())
        h.update(np.float64(rew).tobytes())
        if term or trunc:
            env.reset()
    env.close()
    return h.hexdigest()[:16]


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="digest_episodes.py", description=__doc__.splitlines()[0])
    p.add_argument("--backend", choices=("numba", "numpy"), default="numba")
    p.add_argument("--steps", type=positive_int, default=700, help="steps per env and mode")
    args = p.parse_args(argv)
    for name, (env_id, kwargs) in CONFIGS.items():
        print(f"{name:36s} {digest(env_id, kwargs, args.backend, args.steps)}", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
