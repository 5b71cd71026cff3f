"""Compile every kernel of the compiled path ahead of use (or load it from Numba's disk cache).

``python -m uav_chase_env.core.numba_kernels.warmup`` runs each entry point once with the
argument types the envs use: single envs, vector envs with next-step autoresets, and a vector
env large enough for the threaded variants. ``scripts/setup.sh`` runs it, so that the first
``gym.make`` of a timed run never compiles. ``--first-use`` runs only what a new user's first
single env and first small vector env need (what ``benchmarks/bench_env.py`` times cold).
"""

from __future__ import annotations

import argparse
import sys
import time

import gymnasium as gym
import numpy as np

import uav_chase_env  # noqa: F401  (registers the ids)
from uav_chase_env.core.numba_kernels import PARALLEL_MIN_ENVS

HOVER = "uav_chase_env/HoverChase-v0"


def first_use() -> None:
    """A single env's make + reset + step, then a 64-sub-env vector env's reset + step."""
    env = gym.make(HOVER, backend="numba")
    env.reset(seed=0)
    env.step(env.action_space.sample())
    vec = gym.make_vec(HOVER, num_envs=64, vectorization_mode="vector_entry_point", backend="numba")
    vec.reset(seed=0)
    vec.step(vec.action_space.sample())


def everything() -> None:
    """:func:`first_use`, then autoresets and the threaded kernels."""
    first_use()
    for n, threads in ((8, 1), (PARALLEL_MIN_ENVS, 2)):
        vec = gym.make_vec(HOVER, num_envs=n, vectorization_mode="vector_entry_point", backend="numba",
                           threads=threads, episode_seconds=0.3)
        vec.reset(seed=0)
        actions = np.zeros((n, 3), dtype=np.float32)
        for _ in range(5):  # episodes end after 3 steps: autoresets inside the step kernel
            vec.step(actions)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--first-use", action="store_true", help="only a first single env and vector env")
    args = p.parse_args(argv)
    start = time.perf_counter()
    (first_use if args.first_use else everything)()
    print(f"compiled kernels ready in {time.perf_counter() - start:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
