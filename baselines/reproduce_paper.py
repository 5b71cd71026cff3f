"""Reproduce Section V of Ariyur & Fregene (ACC 2008): Figs. 2-5 and the reported numbers.

Usage::

    python -m baselines.reproduce_paper --out docs/paper [--seed 0] [--episodes 20]

For each chaser (hover-capable, fixed wing) in the paper's setting (the defaults of the env:
road-grid prey accelerating/braking at 3 m/s^2, 25 m/s top speed, 7.5 m/s turns; noise variance
5 on position and velocity; delay 0.5 s; T = 0.1 s; start altitude 30 m; FOV 120 deg) this runs
the paper's controller (:class:`baselines.PaperController`, gamma = 1) for one 40 s chase with
``--seed`` and writes:

* ``fig2_hover_chase.png`` / ``fig4_fixed_wing_chase.png``: top-down chase over the road map,
  prey (filled) and chaser (unfilled) markers at t = 1, 2, 3, 7, 14, 21, 28 s;
* ``fig3_hover_altitude.png`` / ``fig5_fixed_wing_altitude.png``: altitude against time;
* ``summary.json``: for the figure's chase and over ``--episodes`` seeded chases
  (seeds ``seed .. seed + episodes - 1``): in-view fraction, altitude min/max, mean planar
  distance; plus the measured noise of the eq. (9) FIR acceleration estimate.

The paper's chase does not stop when the quarry is lost, so these runs use ``lost_time=inf``
(the episode always lasts 40 s); nothing else differs from the registered envs. The model is
not tuned to match the paper: this reports what the faithful model gives.
"""

from __future__ import annotations

import json
import math
import os
import sys
from typing import Any

import gymnasium as gym
import numpy as np

import uav_chase_env  # noqa: F401  (registers the ids)
from baselines.cli import ArgumentParser, nonnegative_int, positive_int
from baselines.policies import PaperController
from baselines.policies.estimation import fir_noise_gain, paper_estimate

CHASERS = {
    "hover": ("uav_chase_env/HoverChase-v0", "fig2_hover_chase.png", "fig3_hover_altitude.png"),
    "fixed_wing": (
        "uav_chase_env/FixedWingChase-v0", "fig4_fixed_wing_chase.png", "fig5_fixed_wing_altitude.png"
    ),
}
#: What Section V reports (read off Figs. 3 and 5 and the text).
PAPER_REPORTED = {
    "hover": {"altitude_range_m": [30.0, 30.7], "text": "keeps the quarry in view"},
    "fixed_wing": {"altitude_range_m": [30.0, 32.0], "text": "figure-eights and circles, climbs to ~32 m"},
}
PAPER_SETTING = {"lost_time": math.inf}


def run_chase(env_id: str, seed: int, env_kwargs: dict[str, Any] | None = None) -> dict[str, np.ndarray]:
    """One chase with the paper's controller; per-step ground truth and the controller's estimate."""
    env = gym.make(env_id, **{**PAPER_SETTING, **(env_kwargs or {})})
    policy = PaperController(env)
    obs, info = env.reset(seed=seed)
    rec: dict[str, list] = {k: [] for k in ("t", "chaser", "prey", "prey_vel", "in_fov", "distance",
                                            "fov_radius", "acc_hat", "obs")}
    start = True

    def log(info, obs):
        rec["t"].append(info["time"])
        rec["chaser"].append(info["chaser_pos"])
        rec["prey"].append(info["prey_pos"])
        rec["prey_vel"].append(info["prey_vel"])
        rec["in_fov"].append(info["in_fov"])
        rec["distance"].append(info["distance"])
        rec["fov_radius"].append(info["fov_radius"])
        rec["obs"].append(obs)

    log(info, obs)
    while True:
        action, _ = policy.predict(obs, episode_start=np.array([start]))
        start = False
        rec["acc_hat"].append(policy.last_estimate["acc"][0])
        obs, _, term, trunc, info = env.step(action)
        log(info, obs)
        if term or trunc:
            break
    env.close()
    return {k: np.asarray(v) for k, v in rec.items()}


def chase_stats(rec: dict[str, np.ndarray]) -> dict[str, float]:
    """In-view fraction, altitude range and mean distance of a chase (steps after the reset)."""
    z = rec["chaser"][1:, 2]
    return {
        "in_view_fraction": float(np.mean(rec["in_fov"][1:])),
        "altitude_min_m": float(z.min()),
        "altitude_max_m": float(z.max()),
        "mean_distance_m": float(np.mean(rec["distance"][1:])),
        "mean_norm_distance": float(np.mean(rec["distance"][1:] / rec["fov_radius"][1:])),
        "duration_s": float(rec["t"][-1]),
    }


def fir_noise(dt: float, vel_noise_var: float, seed: int, history_len: int = 8) -> dict[str, float]:
    """Noise of the eq. (9) FIR acceleration estimate at sampling time ``dt``.

    Theory: with independent velocity noise of variance ``s^2`` per axis, (9) is a linear filter
    of the noise with coefficients ``c_1, c_2 - c_1, ..., c_5 - c_4, -c_5`` (divided by T), so the
    estimate's noise std per axis is ``s / T * sqrt(c_1^2 + sum_i (c_{i+1} - c_i)^2 + c_5^2)``:
    it grows as 1/T. Measured: the FIR estimate from the observations of a chase with velocity
    noise minus the estimate from the noise-free observations of the same seeded chase (the prey
    route and the measured velocities do not depend on the chaser, so the difference is the
    filtered noise alone).
    """
    theory = math.sqrt(vel_noise_var * fir_noise_gain()) / dt
    kw = {"dt": dt, "pos_noise_var": 0.0, "history_len": history_len}
    noisy = run_chase("uav_chase_env/HoverChase-v0", seed, {**kw, "vel_noise_var": vel_noise_var})
    clean = run_chase("uav_chase_env/HoverChase-v0", seed, {**kw, "vel_noise_var": 0.0})
    k = min(len(noisy["obs"]), len(clean["obs"]))
    a_noisy = paper_estimate(noisy["obs"][:k], history_len, dt)["acc"]
    a_clean = paper_estimate(clean["obs"][:k], history_len, dt)["acc"]
    return {
        "dt_s": dt,
        "vel_noise_var": vel_noise_var,
        "theory_std_per_axis_mps2": round(theory, 3),
        "measured_std_per_axis_mps2": round(float((a_noisy - a_clean).std(axis=0).mean()), 3),
        "prey_accel_magnitude_mps2": 3.0,
    }


def _round(d: dict[str, Any]) -> dict[str, Any]:
    return {k: (round(v, 4) if isinstance(v, float) else v) for k, v in d.items()}


def reproduce(out: str, seed: int = 0, episodes: int = 20) -> dict[str, Any]:
    """Write the figures and ``summary.json`` into ``out``; return the summary."""
    from uav_chase_env import plotting

    os.makedirs(out, exist_ok=True)
    summary: dict[str, Any] = {
        "setting": {"seed": seed, "episodes": episodes, "lost_time": "inf", "dt": 0.1, "delay": 0.5,
                    "noise_var": 5.0, "controller": "PaperController(gamma=1)"},
        "chasers": {},
    }
    for name, (env_id, fig_xy, fig_z) in CHASERS.items():
        rec = run_chase(env_id, seed)
        road = dict(gym.make(env_id).unwrapped.config.scenario_options)
        label = "hover-capable" if name == "hover" else "fixed-wing"
        plotting.plot_chase(rec["prey"], rec["chaser"], 0.1, os.path.join(out, fig_xy), road=road,
                            title=f"Chase by a {label} UAV (paper's controller, seed {seed})")
        plotting.plot_altitude(rec["t"], rec["chaser"][:, 2], os.path.join(out, fig_z),
                               title=f"Altitude of the {label} UAV",
                               paper_band=tuple(PAPER_REPORTED[name]["altitude_range_m"]))
        many = [chase_stats(run_chase(env_id, s)) for s in range(seed, seed + episodes)]
        agg = {
            "in_view_fraction_mean": float(np.mean([m["in_view_fraction"] for m in many])),
            "in_view_fraction_min": float(np.min([m["in_view_fraction"] for m in many])),
            "episodes_always_in_view": int(sum(m["in_view_fraction"] == 1.0 for m in many)),
            "altitude_min_m": float(np.min([m["altitude_min_m"] for m in many])),
            "altitude_max_m_mean": float(np.mean([m["altitude_max_m"] for m in many])),
            "altitude_max_m_max": float(np.max([m["altitude_max_m"] for m in many])),
            "mean_distance_m": float(np.mean([m["mean_distance_m"] for m in many])),
            "mean_norm_distance": float(np.mean([m["mean_norm_distance"] for m in many])),
        }
        summary["chasers"][name] = {
            "env": env_id,
            "figure_chase": _round(chase_stats(rec)),
            f"over_{episodes}_seeds": _round(agg),
            "paper_reports": PAPER_REPORTED[name],
            "figures": [fig_xy, fig_z],
        }
    summary["fir_acceleration_noise"] = [fir_noise(dt, 5.0, seed) for dt in (0.1, 0.05, 0.02)]
    with open(os.path.join(out, "summary.json"), "w", encoding="utf-8") as fh:
        json.dump(summary, fh, indent=2, sort_keys=True)
        fh.write("\n")
    return summary


def main(argv: list[str] | None = None) -> int:
    parser = ArgumentParser(
        prog="python -m baselines.reproduce_paper", description=__doc__.split("\n")[0]
    )
    parser.add_argument("--out", required=True, help="folder for the PNG figures and summary.json")
    parser.add_argument("--seed", type=nonnegative_int, default=0,
                        help="seed of the figure's chase and first of the seed list")
    parser.add_argument("--episodes", type=positive_int, default=20,
                        help="seeded chases for the statistics (>= 1)")
    args = parser.parse_args(argv)
    try:
        summary = reproduce(args.out, args.seed, args.episodes)
    except (ValueError, OSError, ImportError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(json.dumps(summary["chasers"], indent=2))
    print(json.dumps(summary["fir_acceleration_noise"], indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
