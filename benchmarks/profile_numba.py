"""Where a step of the compiled backend (``backend="numba"``) spends its time.

Usage::

    python benchmarks/profile_numba.py [--n 4096] [--repeats 5] [--threads 2]

For each airframe, after warm-up, best of ``--repeats``:

* the vector env's step (``gym.make_vec``, next-step autoreset, actions sampled from its action
  space) split into the time inside the compiled kernels (step and resets) and the rest
  (action checks, info dicts, reset info, Python);
* the step kernel alone per env-step, with no episode ending (``lost_time=inf``), the sensing
  and prey refills included, serially and with ``--threads`` threads;
* one sub-env reset, in batches of 54 (the fixed wing's autoresets per step at N = 4096 with
  random actions), and the same resets as a vector step's autoresets (54 sub-envs marked for the
  vector env's next-step autoreset each step, scattered, against none marked);
* a reset and its parts (the route's parameters and first prey samples, the pre-roll sensing
  rows) as compiled loops, and the vector step on one thread with random actions against one
  with ``lost_time=inf`` (few resets), the fastest 40-step window of 30, interleaved;
* the parts of the step kernel as separate compiled loops over all sub-envs, per airframe: a
  sensing row (four Box-Muller normals; drawn as the step kernel does, a block of rows at a
  time, and given per row), the observation, the chaser, FOV and reward arithmetic.

Nothing is asserted: numbers are the machine's. Needs Numba (the ``fast`` extra).
"""

from __future__ import annotations

import sys
import time

import gymnasium as gym
import numba
import numpy as np
from timing import best_per_call

import uav_chase_env  # noqa: F401  (registers the ids)
from baselines.cli import ArgumentParser, positive_int
from uav_chase_env.core import rng
from uav_chase_env.core.numba_kernels import ops
from uav_chase_env.core.numba_kernels import routes as compiled_routes
from uav_chase_env.core.numba_kernels import sensing as compiled_sensing
from uav_chase_env.core.numba_kernels import sim as compiled_sim

IDS = {"hover": "uav_chase_env/HoverChase-v0", "fixed_wing": "uav_chase_env/FixedWingChase-v0"}


def _random_action_env(env_id: str, n: int, threads: int, **kwargs) -> tuple[gym.vector.VectorEnv, list]:
    """A compiled vector env after reset and 64 warm-up steps, and those 64 seeded actions."""
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend="numba",
                       threads=threads, **kwargs)
    env.reset(seed=0)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(64)]
    for a in actions:
        env.step(a)
    return env, actions


def vector_step_split(env_id: str, n: int, threads: int, repeats: int) -> tuple[float, float]:
    """Seconds per batched step: total, and inside the compiled kernels."""
    inside = [0.0]
    pick = compiled_sim.first_use  # what the driver calls to get each kernel

    def timed_pick(kernel):
        kernel = pick(kernel)

        def call(*a):
            t0 = time.perf_counter()
            out = kernel(*a)
            inside[0] += time.perf_counter() - t0
            return out
        return call

    env, actions = _random_action_env(env_id, n, threads)
    compiled_sim.first_use = timed_pick
    try:
        best = (float("inf"), 0.0)
        for _ in range(repeats):
            inside[0] = 0.0
            t0 = time.perf_counter()
            for k in range(128):
                env.step(actions[k % 64])
            total = (time.perf_counter() - t0) / 128
            if total < best[0]:
                best = (total, inside[0] / 128)
    finally:
        compiled_sim.first_use = pick
    return best


def step_kernel(env_id: str, n: int, threads: int, repeats: int) -> float:
    """Seconds per env-step of the step kernel, no episode ending."""
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend="numba",
                       threads=threads, lost_time=float("inf"))
    env.reset(seed=0)
    st, m = env.unwrapped.state, env.unwrapped.model
    a = np.random.default_rng(0).uniform(-0.2, 0.2, (n, 3))
    for _ in range(40):
        compiled_sim.step_arrays(st, m, a)
    # 64 steps per timing: two sensing blocks and prey blocks, always before the episode ends.
    return best_per_call(lambda: compiled_sim.step_arrays(st, m, a), repeats, 64) / n


def reset_in_step_cost(env_id: str, n: int, repeats: int, batch: int = 54) -> float:
    """Seconds per sub-env autoreset in a vector step (one thread: the reset kernel's call
    beside the step kernel's): a step with ``batch`` scattered sub-envs marked for the next-step
    autoreset, less one with none marked, over ``batch`` (a marked sub-env is reset instead of
    stepped, so this is a reset's cost less a step's)."""
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend="numba",
                       threads=1, lost_time=float("inf"))
    env.reset(seed=0)
    st, m = env.unwrapped.state, env.unwrapped.model
    a = np.random.default_rng(0).uniform(-0.2, 0.2, (n, 3))
    base, episode = np.arange(n, dtype=np.uint64), np.zeros(n, dtype=np.uint64)
    g = np.random.default_rng(1)
    k = min(batch, n)

    def steps(count: int):
        marks = [np.zeros(n, dtype=bool) for _ in range(16)]  # a new scatter each step
        for mk in marks:
            mk[g.choice(n, count, replace=False)] = True
        return lambda: [compiled_sim.step_arrays(st, m, a, (mk, base, episode)) for mk in marks]

    runs = {0: steps(0), k: steps(k)}
    for run in runs.values():
        run()
    per_step = {c: best_per_call(run, repeats, 4) / 16 for c, run in runs.items()}
    return (per_step[k] - per_step[0]) / k


def reset_cost(env_id: str, n: int, repeats: int, batch: int = 54) -> float:
    """Seconds per sub-env reset, in batches of ``batch``."""
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend="numba")
    env.reset(seed=0)
    st, m = env.unwrapped.state, env.unwrapped.model
    batch = min(batch, n)
    idx = np.arange(batch) * (n // batch)
    keys = rng.episode_keys(np.arange(batch, dtype=np.uint64) + np.uint64(5), np.ones(batch, dtype=np.uint64))
    compiled_sim.reset(st, m, idx, keys, None)
    return best_per_call(lambda: compiled_sim.reset(st, m, idx, keys, None), repeats, 20) / batch


# The loops below are not cached: Numba's cache would not see changes to the kernel code they
# inline (see numba_kernels.cache), and they compile in seconds.
@numba.njit
def _observations(head, low, high, rec, *arrays):
    S = compiled_sim.Arrays(*compiled_sim.borrowed(arrays))
    p = rec[0]
    for i in range(S.istate.shape[0]):
        compiled_sim._observe_one(i, S, p, head, low, high)


@numba.njit
def _dynamics(cpos, cvel, a, rec, heights, out, fw):
    p = rec[0]
    for i in range(cpos.shape[0]):
        o = compiled_sim._advance(ops, p, 0, 400, (a[i, 0], a[i, 1], a[i, 2]), (0.0, 0.0, 0.0),
                                  (cpos[i, 0], cpos[i, 1], cpos[i, 2]), (cvel[i, 0], cvel[i, 1], cvel[i, 2]),
                                  (fw[i, 0], fw[i, 1], fw[i, 2], fw[i, 3]),
                                  (cpos[i, 0], cpos[i, 1], 0.0, 0.0),
                                  (cpos[i, 0], cpos[i, 1], 0.0, 0.0), (0.0, 0.0), (0.0, 0.0), 0, (0.0, 0.0),
                                  (0.0, 0.0, 0.0, 0.0), (0.0, 0.0), heights[i])
        out[i] = o.vel[0] + o.reward


@numba.njit
def _reset_parts(which, reps, stride, rec, lay, tables, R, sopt, plan, low, high, scratch, arrays):
    S = compiled_sim.Arrays(*compiled_sim.borrowed(arrays))
    p, g = rec[0], lay[0]
    prey_scratch, noise_scratch, pre = scratch[0][0], scratch[1][0], scratch[2][0]
    acc = 0
    for r in range(reps):
        for i in range(0, S.istate.shape[0], stride):
            k = compiled_sim.episode_key(np.uint64(i), np.uint64(r + 1))
            if which == 3:  # the pre-roll sensing rows
                acc += compiled_sensing.draw_rows_one(k, 0, p.H, -1, pre, 0, noise_scratch, plan)
            else:  # the route's parameters, and with which == 2 its first prey samples
                compiled_routes.params_one(g.code, k, i, R, sopt, g.n_route, p.dt)
                if which == 2:
                    compiled_sim._fill_prey_one(i, k, 0, g.first_fill, S, tables, R, sopt, g, p.dt,
                                                prey_scratch)
    return acc


def reset_parts(env_id: str, n: int, repeats: int, stride: int = 64) -> dict[str, float]:
    """Seconds per reset of a sub-env (every ``stride``-th of ``n``, as a compiled loop), and of
    its parts: the route's parameters, those and the first prey samples, the pre-roll sensing
    rows."""
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend="numba")
    env.reset(seed=0)
    st, m = env.unwrapped.state, env.unwrapped.model
    cm = compiled_sim.compiled(m, st)
    args = (cm.rec, cm.lay, compiled_sim.cm_tables(st), cm.route(st), cm.sopt, cm.plan,
            m.obs_low64, m.obs_high64, cm.scratch, compiled_sim.state_arrays(st))
    names = ("whole reset", "route parameters", "route parameters + first prey samples",
             "pre-roll sensing rows")
    idx = np.arange(0, n, stride)

    def whole(reps: int) -> None:  # the reset kernel on those sub-envs (one kernel call each)
        for r in range(reps):
            compiled_sim.reset(st, m, idx, (idx + r + 1).astype(np.uint64), None)

    out = {}
    for which, name in enumerate(names):
        run = whole if which == 0 else (lambda reps, w=which: _reset_parts(w, reps, stride, *args))
        run(1)
        out[name] = best_per_call(lambda f=run: f(20), repeats, 1) / (20 * idx.shape[0])
    return out


def resets_share(env_id: str, n: int, windows: int = 30, steps: int = 40) -> tuple[float, float]:
    """Seconds per env-step of the vector env on one thread with random actions, with the 3 s
    loss rule and with ``lost_time=inf`` (few resets): the fastest of ``windows`` runs of
    ``steps`` steps, the two interleaved."""
    runs = [_random_action_env(env_id, n, 1, **kw) for kw in ({}, {"lost_time": float("inf")})]
    best = [float("inf")] * 2
    for w in range(windows):
        for j, (env, actions) in enumerate(runs):
            t0 = time.perf_counter()
            for k in range(steps):
                env.step(actions[(w * steps + k) % 64])
            best[j] = min(best[j], (time.perf_counter() - t0) / (steps * n))
    return best[0], best[1]


def parts(n: int, repeats: int, env_id: str = IDS["hover"]) -> dict[str, float]:
    """Seconds per sub-env (per row for the sensing) of the step's parts, each as its own
    compiled loop (the fixed wing's airspeed 30 m/s, random headings)."""
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", backend="numba")
    env.reset(seed=0)
    st, m = env.unwrapped.state, env.unwrapped.model
    cm = compiled_sim.compiled(m, st)
    rows = np.zeros((n, st.block, 6))
    first_row, carry = np.full(n, 100, dtype=np.int64), np.full(n, -1, dtype=np.int64)
    g = np.random.default_rng(0)
    a = g.uniform(-1, 1, (n, 3))
    heading = g.uniform(-np.pi, np.pi, n)
    fw = np.stack([np.full(n, 30.0), heading, np.cos(heading), np.sin(heading)], 1)
    out = np.zeros(n)
    calls = {
        "sensing row (4 normals), in blocks": lambda: compiled_sensing.draw_blocks(
            st.key, first_row, carry, rows, cm.plan),
        "observation": lambda: _observations(st.head, m.obs_low64, m.obs_high64, cm.rec,
                                             *compiled_sim.state_arrays(st)),
        "chaser + FOV + reward (core.step.advance)": lambda: _dynamics(st.chaser_pos, st.chaser_vel, a,
                                                                        cm.rec, st.heights, out, fw),
    }
    for run in calls.values():
        run()
    per = {"sensing row (4 normals), in blocks": n * st.block}  # per row; the others per sub-env
    return {name: best_per_call(run, repeats, 20) / per.get(name, n) for name, run in calls.items()}


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--n", type=positive_int, default=4096, help="sub-envs")
    p.add_argument("--repeats", type=positive_int, default=5, help="repeats per measurement (best kept)")
    p.add_argument("--threads", type=positive_int, default=2, help="threads of the threaded rows")
    args = p.parse_args(argv)
    n, reps = args.n, args.repeats
    print(f"N = {n}, best of {reps}; threaded rows: {args.threads} threads")
    for airframe, env_id in IDS.items():
        for threads in sorted({1, args.threads}):
            total, inside = vector_step_split(env_id, n, threads, reps)
            print(f"{airframe:10s} vector step, {threads} thread(s): {total * 1e3:.3f} ms "
                  f"({total / n * 1e9:.0f} ns/env-step): kernels {inside * 1e3:.3f} ms, "
                  f"the rest {(total - inside) * 1e3:.3f} ms")
        for threads in sorted({1, args.threads}):
            print(f"{airframe:10s} step kernel alone, {threads} thread(s), no resets: "
                  f"{step_kernel(env_id, n, threads, reps) * 1e9:.0f} ns/env-step")
        print(f"{airframe:10s} reset: {reset_cost(env_id, n, reps) * 1e6:.2f} us per sub-env "
              f"(batches of 54), {reset_in_step_cost(env_id, n, reps) * 1e6:.2f} us as autoresets in a step "
              f"(54 a step, 1 thread)")
        for name, sec in reset_parts(env_id, n, reps).items():
            print(f"{airframe:10s} reset, compiled loop: {name}: {sec * 1e6:.2f} us")
        with_resets, few = resets_share(env_id, n)
        print(f"{airframe:10s} vector step, 1 thread, fastest 40-step window of 30: {with_resets * 1e9:.0f} "
              f"ns/env-step with random actions, {few * 1e9:.0f} with lost_time=inf")
    for airframe, env_id in IDS.items():
        for name, sec in parts(n, reps, env_id).items():
            unit = "row" if name.startswith("sensing") else "sub-env"
            print(f"{airframe:10s} part of the step kernel, serial: {name}: {sec * 1e9:.0f} ns per {unit}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
