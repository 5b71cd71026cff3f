"""Record reference episodes of the default nadir camera into ``tests/data/golden_nadir.npz``.

The file pins the default sensor's trajectories bit for bit: ``tests/test_env_camera.py``
replays the same cases and compares every recorded array exactly, so a change to the camera,
line-of-sight or observation code that moves the default ``camera="nadir"`` episodes fails.
Re-record only when a change of the default model is intended::

    PYTHONPATH=. python scripts/record_golden.py [--out tests/data/golden_nadir.npz]

Both backends are recorded (keys ``"numpy/..."`` and ``"numba/..."``): each is bit-for-bit
reproducible with itself, and they agree with each other only to rounding.

Each case is a config, a seed and a step count; actions come from a pursuit of the newest
measurement plus seeded noise, so the episodes keep the prey in view most of the time and
exercise gating, dropouts, the fixed wing, the evasive prey and the vector env.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from uav_chase_env.envs import UAVChaseEnv, UAVChaseVectorEnv

#: (name, config keyword arguments, seed, steps).
CASES: tuple[tuple[str, dict, int, int], ...] = (
    ("hover_paper", {}, 3, 150),
    ("fixed_wing_paper", {"airframe": "fixed_wing"}, 5, 150),
    ("hover_gated", {"fov_gated": True, "dropout_prob": 0.05, "dropout_burst_mean": 0.3,
                     "delay_jitter": 0.2}, 7, 120),
    ("hover_evasive_wind", {"scenario": "evasive", "wind_speed": 3.0, "gust_std": 1.0}, 11, 120),
    ("fixed_wing_random", {"airframe": "fixed_wing", "scenario": "random", "init_offset": 20.0}, 13, 120),
)

#: Sub-envs of the vector case (its ``i``-th sub-env is the single env seeded ``seed + i``).
VECTOR_ENVS = 3

#: Info keys recorded per step (besides reward, termination, observation).
INFO_KEYS = ("chaser_pos", "prey_pos", "in_fov", "fov_radius", "distance", "measurement_valid")


def pursuit(obs: np.ndarray, max_offset: float, noise: np.ndarray) -> np.ndarray:
    """Fly toward the newest measurement slot (chaser-relative, entries 8-9), plus noise."""
    a = np.zeros(obs.shape[:-1] + (3,))
    a[..., :2] = obs[..., 8:10] / max_offset + noise[..., :2]
    a[..., 2] = noise[..., 2]
    return np.clip(a, -1.0, 1.0)


def run_single(kwargs: dict, seed: int, steps: int) -> dict[str, np.ndarray]:
    """One single-env episode (cut at ``steps`` or its end): per-step arrays."""
    env = UAVChaseEnv(**kwargs)
    gen = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    rec: dict[str, list] = {k: [info[k]] for k in INFO_KEYS}
    rec.update(obs=[obs], reward=[0.0], terminated=[False])
    for _ in range(steps):
        action = pursuit(obs, env.config.max_offset, 0.3 * gen.standard_normal(3))
        obs, rew, term, trunc, info = env.step(action)
        for k in INFO_KEYS:
            rec[k].append(info[k])
        rec["obs"].append(obs)
        rec["reward"].append(rew)
        rec["terminated"].append(term)
        if term or trunc:
            break
    return {k: np.asarray(v) for k, v in rec.items()}


def run_vector(kwargs: dict, seed: int, steps: int) -> dict[str, np.ndarray]:
    """A vector env of ``VECTOR_ENVS`` sub-envs (autoreset), per-step ``(steps + 1, N, ...)``."""
    env = UAVChaseVectorEnv(VECTOR_ENVS, **kwargs)
    gen = np.random.default_rng(seed)
    obs, info = env.reset(seed=seed)
    rec: dict[str, list] = {k: [info[k].copy()] for k in INFO_KEYS}
    rec.update(obs=[obs], reward=[np.zeros(VECTOR_ENVS)], terminated=[np.zeros(VECTOR_ENVS, bool)])
    for _ in range(steps):
        action = pursuit(obs, env.config.max_offset, 0.3 * gen.standard_normal((VECTOR_ENVS, 3)))
        obs, rew, term, trunc, info = env.step(action)
        for k in INFO_KEYS:
            rec[k].append(info[k].copy())
        rec["obs"].append(obs)
        rec["reward"].append(rew)
        rec["terminated"].append(term)
    return {k: np.asarray(v) for k, v in rec.items()}


#: The backends recorded.
BACKENDS = ("numpy", "numba")


def record(backends: tuple[str, ...] = BACKENDS) -> dict[str, np.ndarray]:
    """Every case's arrays, keyed ``"<backend>/<case>/<array>"`` (single env) and
    ``"<backend>/vector/<array>"``."""
    out: dict[str, np.ndarray] = {}
    for backend in backends:
        for name, kwargs, seed, steps in CASES:
            for k, v in run_single(dict(kwargs, backend=backend), seed, steps).items():
                out[f"{backend}/{name}/{k}"] = v
        for k, v in run_vector({"backend": backend}, 17, 120).items():
            out[f"{backend}/vector/{k}"] = v
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default="tests/data/golden_nadir.npz", help="output .npz path")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(out, **record())
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
