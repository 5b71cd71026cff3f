"""The numbers ``docs/cameras.md`` quotes, computed from the model: buildings of the default road
grid, the body camera's tilt in the fixed wing's tightest turn, and the cost of a step per
camera.

    PYTHONPATH=. python scripts/camera_facts.py [--steps 2000]

Prints a markdown table. Step costs are wall-clock on the machine that runs it (zero action,
the default compiled backend with one thread, best of seven interleaved runs; a single env and
a vector env of ``--vector`` sub-envs), so they vary with the machine and its load.
"""

from __future__ import annotations

import argparse
import math
import sys
import time

import numpy as np

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import buildings, camera, sim
from uav_chase_env.core.ops import NUMPY
from uav_chase_env.envs import UAVChaseEnv, UAVChaseVectorEnv

#: Configurations whose step cost is measured.
COST_CASES = (
    ("nadir (default)", {}),
    ("body", {"camera": "body"}),
    ("gimbal", {"camera": "gimbal"}),
    ("nadir + occlusion", {"occlusion": True}),
    ("gimbal + occlusion", {"camera": "gimbal", "occlusion": True}),
)


def grid_facts() -> dict[str, float]:
    """Count and size of the default config's buildings."""
    cfg = ChaseConfig(occlusion=True)
    model = sim.Model(cfg)
    fp = model.footprints
    return {
        "buildings": fp.shape[0],
        "setback_m": buildings.grid_setback(cfg.scenario_options),
        "width_m": float(fp[0, 2] - fp[0, 0]),
        "east_extent_m": float(fp[:, 2].max()),
        "height_low_m": cfg.building_height_range[0],
        "height_high_m": cfg.building_height_range[1],
    }


def tightest_turn_tilt() -> dict[str, float]:
    """The fixed wing's tightest coordinated turn (speed_min, lateral accel_max): its bank angle
    and the body camera's tilt over one step of it."""
    cfg = ChaseConfig.from_kwargs(airframe="fixed_wing")
    v, rate = cfg.speed_min, cfg.accel_max / cfg.speed_min
    v0 = (v, 0.0, 0.0)
    v1 = (v * math.cos(rate * cfg.dt), v * math.sin(rate * cfg.dt), 0.0)
    b = camera.body_boresight_cols(NUMPY, *(a - o for a, o in zip(v1, v0, strict=True)), cfg.dt)
    return {"bank_deg": math.degrees(math.atan(v * rate / camera.G)),
            "tilt_deg": math.degrees(math.acos(-float(b[2]))), "radius_m": v / rate}


def step_costs_us(cases, steps: int, n_vector: int, rounds: int = 7) -> list[tuple[float, float]]:
    """Wall-clock cost [us] of one single-env step and of one step of a vector env of
    ``n_vector`` sub-envs per case: the best of ``rounds`` runs (``steps`` single-env steps,
    ``steps // 20`` vector steps), the cases interleaved round by round so that the machine's
    load falls on all of them alike."""
    singles = [UAVChaseEnv(lost_time=math.inf, threads=1, **kw) for _, kw in cases]
    vectors = [UAVChaseVectorEnv(n_vector, lost_time=math.inf, threads=1, **kw) for _, kw in cases]
    best = [[math.inf, math.inf] for _ in cases]
    v_steps = max(steps // 20, 1)
    for _ in range(rounds):
        for j, (env, venv) in enumerate(zip(singles, vectors, strict=True)):
            env.reset(seed=0)
            a = np.zeros(env.action_space.shape[0])
            t0 = time.perf_counter()
            for _ in range(steps):
                if env.step(a)[3]:
                    env.reset()
            best[j][0] = min(best[j][0], (time.perf_counter() - t0) / steps * 1e6)
            venv.reset(seed=0)
            va = np.zeros(venv.action_space.shape)
            t0 = time.perf_counter()
            for _ in range(v_steps):
                venv.step(va)
            best[j][1] = min(best[j][1], (time.perf_counter() - t0) / v_steps * 1e6)
    return [tuple(b) for b in best]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=1000, help="single-env steps per timing run")
    parser.add_argument("--vector", type=int, default=4096, help="sub-envs of the timed vector env")
    args = parser.parse_args(argv)
    if args.steps < 1 or args.vector < 1:
        print("error: --steps and --vector must be >= 1", file=sys.stderr)
        return 2
    g = grid_facts()
    t = tightest_turn_tilt()
    print("| quantity | value |\n|---|---|")
    print(f"| buildings of the default road grid (40 s episodes) | {g['buildings']} |")
    print(f"| setback from the street centre lines | {g['setback_m']:.1f} m |")
    print(f"| building footprint | {g['width_m']:.1f} m x {g['width_m']:.1f} m |")
    print(f"| eastmost building edge | {g['east_extent_m']:.0f} m |")
    print(f"| default heights | uniform {g['height_low_m']:.0f} to {g['height_high_m']:.0f} m |")
    print(f"| fixed wing's tightest turn: radius, bank | {t['radius_m']:.1f} m, {t['bank_deg']:.2f} deg |")
    print(f"| body camera's tilt over one step of it | {t['tilt_deg']:.2f} deg |")
    costs = step_costs_us(COST_CASES, args.steps, args.vector)
    for (name, _), (single, vector) in zip(COST_CASES, costs, strict=True):
        print(f"| step, {name}: single env / vector env of {args.vector} | {single:.1f} us / "
              f"{vector / 1e3:.2f} ms |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
