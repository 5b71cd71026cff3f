"""The sensing rows' cost: NumPy's ``sensing.draw_rows`` and, with Numba, the compiled driver.

Usage::

    python benchmarks/bench_sensing.py [--sizes 1,4096] [--repeats 7] [--no-numba]

For each sensing configuration (the default: noise only; and dropout bursts with delay jitter)
and each number of sub-envs ``N``: the time of one NumPy ``draw_rows`` call drawing a block of
``sim.SENSING_BLOCK_ROWS`` rows for ``N`` sub-envs, and per row; with Numba, the compiled
``draw_rows_one`` per row, in blocks of ``sim.COMPILED_BLOCK`` rows (the step kernel's refill).
Best of ``--repeats``. Nothing is asserted: numbers are the machine's.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable

import numpy as np
from timing import best_per_call

from baselines.cli import ArgumentParser, positive_int
from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import numba_kernels, rng, sensing, sim

CONFIGS = {
    "default": {},
    "bursts+jitter": {"dropout_prob": 0.2, "dropout_burst_mean": 1.5, "delay_jitter": 0.3},
}


def _sizes(s: str) -> list[int]:
    """``argparse`` type: comma-separated integers >= 1."""
    return [positive_int(x) for x in s.split(",")]


def _best(run: Callable[[], object], repeats: int) -> float:
    """Seconds per call, best of ``repeats`` timings of enough calls to take ~20 ms."""
    run()
    t0 = time.perf_counter()
    run()
    inner = max(1, int(0.02 / max(time.perf_counter() - t0, 1e-9)))
    return best_per_call(run, repeats, inner)


def _inputs(n: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    keys = rng.episode_keys(np.arange(n, dtype=np.uint64), np.zeros(n, dtype=np.uint64))
    return keys, np.full(n, 40, dtype=np.int64), np.full(n, -1, dtype=np.int64)


def numpy_rows(plan: sensing.SensingPlan, n: int, repeats: int) -> float:
    """Seconds per ``draw_rows`` call of a NumPy block for ``n`` sub-envs."""
    keys, first, carry = _inputs(n)
    return _best(lambda: sensing.draw_rows(plan, keys, first, sim.SENSING_BLOCK_ROWS, carry), repeats)


def compiled_rows(plan: sensing.SensingPlan, n: int, repeats: int) -> float:
    """Seconds per row of the compiled driver, blocks of ``sim.COMPILED_BLOCK`` rows."""
    from uav_chase_env.core.numba_kernels import sensing as compiled

    keys, first, carry = _inputs(n)
    out = np.zeros((n, sim.COMPILED_BLOCK, sensing.BLOCK_COLS))
    cols = compiled.plan_arrays(plan)
    sec = _best(lambda: compiled.draw_blocks(keys, first, carry, out, cols), repeats)
    return sec / (n * sim.COMPILED_BLOCK)


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--sizes", type=_sizes, default=[1, 4096], help="comma-separated sub-env counts")
    p.add_argument("--repeats", type=positive_int, default=7, help="timings per measurement (best kept)")
    p.add_argument("--no-numba", action="store_true", help="skip the compiled driver")
    args = p.parse_args(argv)
    use_numba = not args.no_numba and numba_kernels.available()
    print(f"best of {args.repeats}; NumPy blocks of {sim.SENSING_BLOCK_ROWS} rows"
          + (f", compiled blocks of {sim.COMPILED_BLOCK} rows" if use_numba else ""))
    for name, kwargs in CONFIGS.items():
        plan = sensing.SensingPlan(ChaseConfig.from_kwargs(airframe="hover", **kwargs))
        for n in args.sizes:
            sec = numpy_rows(plan, n, args.repeats)
            line = (f"{name:14s} N = {n:5d}: NumPy draw_rows {sec * 1e6:9.1f} us per block "
                    f"({sec / (n * sim.SENSING_BLOCK_ROWS) * 1e9:7.0f} ns per row)")
            if use_numba:
                line += f"; compiled {compiled_rows(plan, n, args.repeats) * 1e9:5.0f} ns per row"
            print(line)
    return 0


if __name__ == "__main__":
    sys.exit(main())
