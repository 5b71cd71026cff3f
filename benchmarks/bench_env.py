"""Throughput of the chase envs against Gymnasium's CartPole, measured in one run.

Usage::

    python benchmarks/bench_env.py [--quick] [--json out.json] [--sizes 1,64,1024]
                                   [--backends numpy,numba,numba-threads] [--repeats 3]
                                   [--vector-windows 5]

Timed, after warm-up, with actions pre-sampled from each env's action space (seeded):

* the single env raw (``UAVChaseEnv`` / ``CartPoleEnv`` instances) and through ``gym.make``
  (Gymnasium's default wrappers), resetting when an episode ends;
* the native vector envs (``gym.make_vec(..., vectorization_mode="vector_entry_point")``) at
  N = 1, 64, 1024, 4096, 8192 against ``CartPoleVectorEnv`` at the same N, both with
  Gymnasium's default next-step autoreset;
* each of our configurations once per backend: ``default`` (what users get: ``backend="auto"``
  and the default threads, i.e. the compiled path on every core where Numba imports), ``numpy``
  (the NumPy path), and on request ``numba`` (compiled, one thread) and ``numba-threads``
  (compiled, one thread per core); compiling happens before the warm-up;
* (full runs, or ``--compile-time``) the first use of the compiled path in a new process with
  an empty Numba cache, and again with the cache it left.

Each measurement is the best of a few repeats (the machine is shared; the best is the least
disturbed), and the repeats are interleaved: round after round, every configuration of a table
section (the single envs; the vector envs at one N) runs once in turn, so that CartPole and ours
see the same stretches of time. A vector env's repeat of 100 steps or more is timed as
``--vector-windows`` (default 5) shorter windows, interleaved the same way, so that a
disturbance spoils one short window rather than a whole repeat. The ratio is (our time per
env-step) / (CartPole's time per env-step) at the same setting (the targets, in
``docs/performance.md``: at most 3x for the single env through ``gym.make`` and for the vector
env at N = 4096). The script also reports the state memory per sub-env
(``ChaseState.nbytes() / N``) and the resident-memory growth of building, resetting and
stepping a vector env, per sub-env.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import platform
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.envs.classic_control.cartpole import CartPoleEnv, CartPoleVectorEnv

import uav_chase_env
from uav_chase_env import UAVChaseEnv, backends
from uav_chase_env.core.numba_kernels import PARALLEL_MIN_ENVS

IDS = {"hover": "uav_chase_env/HoverChase-v0", "fixed_wing": "uav_chase_env/FixedWingChase-v0"}
FULL_SIZES = (1, 64, 1024, 4096, 8192)
#: Timed windows per repeat of a vector env (when a repeat has at least 100 steps).
VECTOR_WINDOWS = 5
QUICK_SIZES = (1, 64)


class _OneLineParser(argparse.ArgumentParser):
    """argparse that reports a usage error as one line on stderr (exit status 2)."""

    def error(self, message: str) -> None:  # pragma: no cover - exercised through the CLI
        sys.stderr.write(f"bench_env.py: error: {message}\n")
        raise SystemExit(2)


# --------------------------------------------------------------------------- machine
def machine_info() -> dict[str, Any]:
    """CPU model, cores, Python/NumPy/Gymnasium versions and the BLAS in use."""
    cpu = platform.processor() or "unknown"
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    info: dict[str, Any] = {
        "cpu": cpu,
        "cores": os.cpu_count(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "gymnasium": gym.__version__,
        "uav_chase_env": uav_chase_env.__version__,
        "platform": platform.platform(),
        "OPENBLAS_CORETYPE": os.environ.get("OPENBLAS_CORETYPE"),
    }
    try:  # optional: which BLAS / thread pools NumPy loaded
        from threadpoolctl import threadpool_info

        info["threadpools"] = [
            {k: p.get(k) for k in ("internal_api", "version", "num_threads", "architecture")}
            for p in threadpool_info()
        ]
    except ImportError:
        info["threadpools"] = None
    return info


# --------------------------------------------------------------------------- timing
def time_interleaved(runs: dict[str, Callable[[], None]], repeats: int) -> dict[str, float]:
    """Best seconds of each run over ``repeats`` rounds; every round runs each once, in turn.

    Interleaving puts a slow spell of the shared machine on all the runs of a comparison
    alike, where timing one configuration after the other would put it on whichever happened
    to be running (a ratio's two sides come from the same stretch of time)."""
    best = dict.fromkeys(runs, float("inf"))
    for _ in range(repeats):
        for name, run in runs.items():
            gc.collect()
            t0 = time.perf_counter()
            run()
            best[name] = min(best[name], time.perf_counter() - t0)
    return best


def prepare_single(env: gym.Env, actions: list, warmup: int) -> tuple[Callable[[], None], list[int]]:
    """A run stepping a single env over ``actions``, resetting at episode ends (after reset and
    ``warmup`` steps), and the counter of episode ends seen while timing."""
    env.reset(seed=0)
    step, reset = env.step, env.reset
    ends = [0]

    def run(acts=actions):
        for a in acts:
            _, _, term, trunc, _ = step(a)
            if term or trunc:
                reset()
                ends[0] += 1

    run(actions[:warmup])
    ends[0] = 0
    return run, ends


def prepare_vector(env: gym.vector.VectorEnv, actions: list, warmup: int) -> Callable[[], None]:
    """A run stepping a vector env over ``actions`` (after reset and ``warmup`` batches)."""
    env.reset(seed=0)
    step = env.step

    def run(acts=actions):
        for a in acts:
            step(a)

    run(actions[:warmup])
    return run


def _single_actions(space: gym.Space, n: int, seed: int) -> list:
    space.seed(seed)
    acts = [space.sample() for _ in range(n)]
    # CartPole's Discrete space samples NumPy ints; plain ints are its cheapest input.
    return [int(a) for a in acts] if isinstance(space, gym.spaces.Discrete) else acts


def _vector_actions(space: gym.Space, n_batches: int, seed: int) -> list:
    space.seed(seed)
    return [space.sample() for _ in range(n_batches)]


# --------------------------------------------------------------------------- memory
def _proc_status_bytes(field: str) -> int:
    with open("/proc/self/status", encoding="utf-8") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1]) * 1024
    raise OSError(f"{field} not in /proc/self/status")


def _memory_child(env_id: str, n: int, steps: int, backend: str) -> dict[str, float]:
    """Run in a fresh process: resident and peak memory growth of one ``n``-env vector env."""
    kw = backend_kwargs(backend)
    if backend != "numpy":  # compile (and load the compiler) before the baseline is read
        warm = gym.make_vec(env_id, num_envs=2, vectorization_mode="vector_entry_point", **kw)
        warm.reset(seed=0)
        warm.step(warm.action_space.sample())
        del warm
    gc.collect()
    rss0 = _proc_status_bytes("VmRSS")
    env = gym.make_vec(env_id, num_envs=n, vectorization_mode="vector_entry_point", **kw)
    env.reset(seed=0)
    acts = _vector_actions(env.action_space, 8, seed=1)
    for k in range(steps):
        env.step(acts[k % len(acts)])
    gc.collect()
    rss1 = _proc_status_bytes("VmRSS")
    peak = _proc_status_bytes("VmHWM")
    state = env.unwrapped.state.nbytes()
    return {
        "n": n,
        "state_bytes_per_env": state / n,
        "rss_growth_bytes_per_env": (rss1 - rss0) / n,
        "peak_growth_bytes_per_env": (peak - rss0) / n,
    }


def memory_per_subenv(env_id: str, n: int, steps: int, backend: str = "numpy") -> dict[str, float] | None:
    """State bytes, resident and peak-resident growth per sub-env, measured in a subprocess
    (so that memory freed by earlier measurements cannot hide the growth). ``None`` where
    ``/proc`` is unavailable."""
    if not os.path.exists("/proc/self/status"):
        return None
    cmd = [sys.executable, os.path.abspath(__file__), "--memory-child", f"{env_id},{n},{steps},{backend}"]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


# --------------------------------------------------------------------------- the benchmark
BACKEND_SPECS = ("default", "numpy", "numba", "numba-threads")


def default_backends() -> tuple[str, ...]:
    """What users get (``default``: ``backend="auto"``, default threads), and the NumPy path."""
    return ("default", "numpy")


def backend_kwargs(spec: str) -> dict[str, Any]:
    """Env keyword arguments of a backend spec (``default``: none; ``numba``: one thread;
    ``numba-threads``: one thread per core)."""
    if spec == "default":
        return {}
    if spec == "numba-threads":
        return {"backend": "numba", "threads": os.cpu_count() or 1}
    if spec == "numba":
        return {"backend": "numba", "threads": 1}
    return {"backend": spec}


def _label(name: str, backend: str) -> str:
    if backend == "default":
        cfg = uav_chase_env.ChaseConfig()
        return f"{name} [default: {cfg.resolved_backend} x{cfg.resolved_threads}]"
    if backend == "numpy":
        return f"{name} [numpy]"
    if backend == "numba-threads":
        return f"{name} [numba x{os.cpu_count()}]"
    return f"{name} [numba x1]"


def cold_compile_seconds() -> dict[str, float]:
    """Wall time [s] of a new process's first single env (make, reset, step) and first 64-sub-env
    vector env (reset, step) on the default path: with an empty Numba cache (``cold``, the
    compile a fresh clone pays once), then again with the cache that run left (``cached``)."""
    import tempfile

    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for name in ("cold", "cached"):
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "uav_chase_env.core.numba_kernels.warmup", "--first-use"],
                           env=env, check=True, capture_output=True)
            out[name] = time.perf_counter() - start
    return out


def run_benchmark(quick: bool, sizes: tuple[int, ...], repeats: int, backends: tuple[str, ...] = ("numpy",),
                  vector_windows: int = VECTOR_WINDOWS) -> dict[str, Any]:
    """Time every configuration; returns a JSON-friendly dict of rows."""
    n_single = 600 if quick else 20_000
    warm_single = 100 if quick else 2_000
    rows: list[dict[str, Any]] = []

    def add(name: str, kind: str, n: int, sec_per_step: float, ref_sec_per_step: float | None,
            episode: float | None = None, backend: str | None = None) -> None:
        per_env = sec_per_step / n
        rows.append({
            "backend": backend,
            "mean_episode_steps": episode,
            "name": name,
            "kind": kind,
            "num_envs": n,
            "us_per_env_step": per_env * 1e6,
            "env_steps_per_s": 1.0 / per_env,
            "ratio_vs_cartpole": None if ref_sec_per_step is None else sec_per_step / ref_sec_per_step,
        })

    # Single env: raw and through gym.make, CartPole as the reference of each; all timed in
    # interleaved rounds.
    single: dict[str, tuple[Callable[[], None], list[int], str | None]] = {}

    def add_single(label: str, env: gym.Env, backend: str | None) -> None:
        run, ends = prepare_single(env, _single_actions(env.action_space, n_single, 0), warm_single)
        single[label] = (run, ends, backend)

    add_single("CartPole-v1 raw", CartPoleEnv(), None)
    add_single("CartPole-v1 gym.make", gym.make("CartPole-v1"), None)
    for backend in backends:
        if backend == "numba-threads":  # a single env steps serially whatever `threads` says
            continue
        for airframe, env_id in IDS.items():
            add_single(_label(f"{airframe} raw", backend),
                       UAVChaseEnv(airframe=airframe, **backend_kwargs(backend)), backend)
            add_single(_label(f"{airframe} gym.make", backend),
                       gym.make(env_id, **backend_kwargs(backend)), backend)
    best = time_interleaved({k: v[0] for k, v in single.items()}, repeats)
    for label, (_, ends, backend) in single.items():
        ref = None if backend is None else ("CartPole-v1 raw" if " raw" in label else "CartPole-v1 gym.make")
        add(label, "single", 1, best[label] / n_single,
            None if ref is None else best[ref] / n_single, repeats * n_single / max(ends[0], 1), backend)

    # Vector envs: same N for CartPole's native vector env and ours, interleaved per N.
    for n in sizes:
        n_steps = max(20 if quick else 100, min(2_000, (1_000 if quick else 400_000) // n))
        warm = max(5, n_steps // 10)
        envs: dict[str, tuple[gym.vector.VectorEnv, str | None]] = {
            "CartPoleVectorEnv": (CartPoleVectorEnv(num_envs=n), None)}
        for backend in backends:
            if backend == "numba-threads" and n < PARALLEL_MIN_ENVS:
                continue
            for airframe, env_id in IDS.items():
                envs[_label(f"{airframe} vector", backend)] = (gym.make_vec(
                    env_id, num_envs=n, vectorization_mode="vector_entry_point",
                    **backend_kwargs(backend)), backend)
        # Each repeat's steps are timed as `vector_windows` shorter windows, interleaved like the
        # repeats: a disturbance of the shared machine then spoils one short window of one run
        # instead of a whole repeat, for CartPole and ours alike.
        windows = vector_windows if n_steps >= 100 else 1
        n_window = n_steps // windows
        runs = {label: prepare_vector(env, _cycle(_vector_actions(env.action_space, 64, 0), n_window), warm)
                for label, (env, _) in envs.items()}
        best = time_interleaved(runs, repeats * windows)
        t_cp = best["CartPoleVectorEnv"] / n_window
        for label, (env, backend) in envs.items():
            t = best[label] / n_window
            add(label, "vector", n, t, None if backend is None else t_cp, None, backend)
            env.close()
        del envs, runs
        gc.collect()

    mem_n = max(sizes)
    memory = []
    for backend in backends:
        if backend == "numba-threads":  # the same state as serial numba
            continue
        for airframe, env_id in IDS.items():
            mem = memory_per_subenv(env_id, mem_n, 20 if quick else 200, backend)
            if mem is not None:
                memory.append(dict(mem, airframe=airframe, backend=backend))
    return {"machine": machine_info(), "quick": quick, "repeats": repeats, "vector_windows": vector_windows,
            "backends": list(backends),
            "rows": rows, "memory": memory}


def _cycle(items: list, n: int) -> list:
    return [items[k % len(items)] for k in range(n)]


def format_table(result: dict[str, Any]) -> str:
    """The results as a plain-text table (plus the machine and memory lines)."""
    m = result["machine"]
    pools = m.get("threadpools")
    blas = ", ".join(f"{p['internal_api']} {p['version']} ({p['num_threads']} threads)" for p in pools) \
        if pools else "threadpoolctl not installed"
    cold = result.get("compile")
    compile_line = (f"first use of the compiled path in a new process: {cold['cold']:.1f} s with an empty "
                    f"Numba cache, {cold['cached']:.1f} s cached" if cold else "compile time: not measured")
    lines = [
        compile_line,
        f"machine: {m['cpu']}, {m['cores']} cores; Python {m['python']}, NumPy {m['numpy']}, "
        f"Gymnasium {m['gymnasium']}; BLAS: {blas}; OPENBLAS_CORETYPE={m['OPENBLAS_CORETYPE']}",
        f"mode: {'quick' if result['quick'] else 'full'}, best of {result['repeats']} repeats; a vector "
        f"env's repeat of 100 steps or more is timed as {result.get('vector_windows', 1)} windows",
        "episode: mean episode length [steps] while timing (single envs; each end costs a reset)",
        "",
        f"{'configuration':<32} {'N':>6} {'env-steps/s':>14} {'us/env-step':>12} {'ours/CartPole':>14}"
        f" {'episode':>8}",
        "-" * 91,
    ]
    for r in result["rows"]:
        ratio = "" if r["ratio_vs_cartpole"] is None else f"{r['ratio_vs_cartpole']:.2f}x"
        ep = "" if r["mean_episode_steps"] is None else f"{r['mean_episode_steps']:.0f}"
        lines.append(f"{r['name']:<32} {r['num_envs']:>6} {r['env_steps_per_s']:>14,.0f} "
                     f"{r['us_per_env_step']:>12.3f} {ratio:>14} {ep:>8}")
    lines.append("")
    for mem in result["memory"]:
        lines.append(
            f"memory ({_label(mem['airframe'], mem.get('backend', 'numpy'))}, N={mem['n']}): "
            f"state {mem['state_bytes_per_env'] / 1024:.1f} KiB per sub-env; "
            f"resident growth {mem['rss_growth_bytes_per_env'] / 1024:.1f} KiB, "
            f"peak {mem['peak_growth_bytes_per_env'] / 1024:.1f} KiB per sub-env"
        )
    return "\n".join(lines)


def _parse_sizes(text: str) -> tuple[int, ...]:
    try:
        sizes = tuple(int(s) for s in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--sizes must be comma-separated integers, got {text!r}") from None
    if not sizes or min(sizes) < 1:
        raise argparse.ArgumentTypeError(f"--sizes must be integers >= 1, got {text!r}")
    return sizes


def _parse_backends(text: str) -> tuple[str, ...]:

    names = tuple(t.strip() for t in text.split(",") if t.strip())
    bad = [b for b in names if b not in BACKEND_SPECS]
    if not names or bad:
        raise argparse.ArgumentTypeError(
            f"--backends must be a comma-separated subset of {BACKEND_SPECS}, got {text!r}")
    if any(b.startswith("numba") for b in names) and not backends.numba_available():
        raise argparse.ArgumentTypeError("--backends numba: Numba is not installed (pip install numba)")
    return names


def main(argv: list[str] | None = None) -> int:
    parser = _OneLineParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true", help="few steps, N in {1, 64}: a smoke run")
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON to PATH")
    parser.add_argument("--sizes", type=_parse_sizes, default=None,
                        help="comma-separated vector sizes (default 1,64,1024,4096,8192; quick 1,64)")
    parser.add_argument("--repeats", type=int, default=None, help="repeats per measurement (best kept)")
    parser.add_argument("--vector-windows", type=int, default=VECTOR_WINDOWS,
                        help="timed windows per repeat of a vector env of 100+ steps "
                             f"(default {VECTOR_WINDOWS}; 1: each repeat timed whole)")
    parser.add_argument("--backends", type=_parse_backends, default=None,
                        help=f"comma-separated subset of {','.join(BACKEND_SPECS)} (default "
                             "default,numpy; default is what users get)")
    parser.add_argument("--compile-time", action=argparse.BooleanOptionalAction, default=None,
                        help="measure the cold compile in a fresh process (default: on, off with --quick)")
    parser.add_argument("--memory-child", help=argparse.SUPPRESS)  # internal: ID,N,STEPS,BACKEND
    args = parser.parse_args(argv)
    if args.memory_child:
        env_id, n, steps, backend = args.memory_child.rsplit(",", 3)
        print(json.dumps(_memory_child(env_id, int(n), int(steps), backend)))
        return 0
    sizes = args.sizes or (QUICK_SIZES if args.quick else FULL_SIZES)
    repeats = args.repeats if args.repeats is not None else (1 if args.quick else 3)
    if repeats < 1:
        parser.error("--repeats must be >= 1")
    if not 1 <= args.vector_windows <= 100:
        parser.error("--vector-windows must be between 1 and 100")
    if args.json:
        parent = os.path.dirname(os.path.abspath(args.json))
        if not os.path.isdir(parent):
            parser.error(f"--json: directory {parent!r} does not exist")
    result = run_benchmark(args.quick, sizes, repeats, args.backends or default_backends(),
                           args.vector_windows)
    if args.compile_time if args.compile_time is not None else not args.quick:
        result["compile"] = cold_compile_seconds()
    print(format_table(result))
    if args.json:
        with open(args.json, "w", encoding="utf-8") as fh:
            json.dump(result, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
