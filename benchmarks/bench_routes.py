"""Cost of the exogenous prey routes: env steps per second of each route scenario, resets included.

Usage::

    python benchmarks/bench_routes.py [--backend numpy|numba] [--steps 2000] [--vec-steps 60]
                                      [--num-envs 4096]

For each exogenous scenario (paper, random, stop_and_go): the single env (``gym.make``, one
reset every ``lost_time``-free 400-step episode, so each reset evaluates a whole track) and the
vector env (``num_envs`` sub-envs, lazy prey blocks; the time of its first reset of every
sub-env, then its steps), both with zero actions; the best of three repeats (the machine may
be shared), on the NumPy or the compiled backend.
"""

from __future__ import annotations

import time

import gymnasium as gym
import numpy as np

import uav_chase_env  # noqa: F401  (registers the envs)
from baselines.cli import ArgumentParser, positive_int

HOVER = "uav_chase_env/HoverChase-v0"
SCENARIOS = ("paper", "random", "stop_and_go")


def _single(scenario: str, steps: int, backend: str) -> float:
    env = gym.make(HOVER, scenario=scenario, lost_time=float("inf"), backend=backend)
    a = np.zeros(3, dtype=np.float32)
    best = float("inf")
    for rep in range(3):
        env.reset(seed=rep)
        t0 = time.perf_counter()
        for _ in range(steps):
            _, _, term, trunc, _ = env.step(a)
            if term or trunc:
                env.reset()
        best = min(best, time.perf_counter() - t0)
    return steps / best


def _vector(scenario: str, n: int, steps: int, backend: str) -> tuple[float, float]:
    env = gym.make_vec(HOVER, num_envs=n, vectorization_mode="vector_entry_point", scenario=scenario,
                       lost_time=float("inf"), backend=backend)
    a = np.zeros((n, 3), dtype=np.float32)
    best_reset = best_step = float("inf")
    for rep in range(3):
        t0 = time.perf_counter()
        env.reset(seed=rep)
        t1 = time.perf_counter()
        for _ in range(steps):
            env.step(a)
        t2 = time.perf_counter()
        best_reset, best_step = min(best_reset, t1 - t0), min(best_step, t2 - t1)
    return best_reset, n * steps / best_step


def main() -> None:
    ap = ArgumentParser(prog="bench_routes.py", description=__doc__.splitlines()[0])
    ap.add_argument("--backend", choices=("numpy", "numba"), default="numpy")
    ap.add_argument("--steps", type=positive_int, default=2000)
    ap.add_argument("--vec-steps", type=positive_int, default=60)
    ap.add_argument("--num-envs", type=positive_int, default=4096)
    args = ap.parse_args()
    print(f"{'scenario':<12} {'single steps/s':>15} {'vec reset [ms]':>15} {'vec env-steps/s':>16}")
    for s in SCENARIOS:
        _single(s, 10, args.backend)  # compile (numba) before timing
        single = _single(s, args.steps, args.backend)
        reset, vec = _vector(s, args.num_envs, args.vec_steps, args.backend)
        print(f"{s:<12} {single:>15,.0f} {1e3 * reset:>15.1f} {vec:>16,.0f}", flush=True)


if __name__ == "__main__":
    main()
