"""Print every number that ``docs/model.md`` quotes, computed from the project's own code.

Usage::

    python scripts/model_numbers.py

The constants come from the defaults of :class:`uav_chase_env.config.ChaseConfig` and of the
``paper`` scenario, the FIR gain from :mod:`baselines.policies.estimation`; nothing here is a
measured figure, so the output is the same on every machine.
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

# Run from a checkout: make the repo's top-level packages (``baselines``) importable even when
# only ``uav_chase_env`` is installed.
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from baselines.policies.estimation import FIR_WEIGHTS, fir_noise_gain, fir_taps  # noqa: E402
from uav_chase_env.config import DEFAULT_REWARD_WEIGHTS, ChaseConfig  # noqa: E402
from uav_chase_env.core import observation, reward, scenarios  # noqa: E402

#: Where each default comes from: the paper's Section V ("paper") or a choice of this project
#: ("ours", the paper leaves it open), with a remark for the table.
PROVENANCE = {
    "dt": ("ours", "sampling time T; not given in the paper"),
    "delay": ("ours", "n T; the paper only says the delay is a whole number of steps"),
    "pos_noise_var": ("paper", "variance of nu_1"),
    "vel_noise_var": ("paper", "variance of nu_2"),
    "fov_deg": ("paper", "full cone angle alpha of the nadir camera"),
    "speed_min": ("paper", "fixed wing 25, hover 0"),
    "speed_max": ("paper", "fixed wing 40, hover 25"),
    "accel_max": ("paper", "both airframes"),
    "tau_x": ("paper", "position-loop time constant of eq. (2)"),
    "tau_v": ("paper", "velocity-loop time constant of eq. (2)"),
    "tau_psi": ("ours", "fixed-wing heading loop (= tau_v)"),
    "climb_rate_max": ("ours", "vertical speed limit"),
    "alt_min": ("paper", "altitude band"),
    "alt_max": ("paper", "altitude band"),
    "alt_start": ("paper", "start altitude of the chases"),
    "episode_seconds": ("paper", "the chases of Figs. 2-5 last about 40 s"),
    "max_offset": ("ours", "planar waypoint offset at an action of 1"),
    "history_len": ("ours", "measurement slots H in the observation (the FIR needs 6)"),
    "lost_time": ("ours", "out of view this long ends the episode (the paper's chase never ends)"),
    "delay_jitter": ("ours", "off by default"),
    "dropout_prob": ("ours", "off by default"),
    "fov_gated": ("ours", "off by default"),
    "init_offset": ("ours", "chaser starts above the prey"),
}
SCENARIO_PROVENANCE = {
    "accel": ("paper", "prey acceleration and braking on straights, centripetal acceleration in turns"),
    "v_max": ("paper", "prey top speed"),
    "v_turn": ("paper", "prey speed through turns"),
    "block": ("ours", "street spacing of the road grid"),
    "n_rows": ("ours", "east-west streets"),
    "max_east_blocks": ("ours", "longest east leg, in blocks"),
    "max_vertical_blocks": ("ours", "longest north/south leg, in blocks"),
}


def error_matrix(dt: float, tau_x: float, tau_v: float) -> np.ndarray:
    """The closed-loop planar error recursion ``(dx, dv)(k+1) = E (dx, dv)(k)`` under law (7)."""
    return np.array([[1.0, dt], [-dt / (tau_x * tau_v), 1.0 - dt / tau_v]])


def spectral_radius(m: np.ndarray) -> float:
    return float(max(abs(np.linalg.eigvals(m))))


def closed_loop(cfg: ChaseConfig) -> list[str]:
    T, tx, tv = cfg.dt, cfg.tau_x, cfg.tau_v
    lam = np.linalg.eigvals(error_matrix(T, tx, tv))
    mod = math.sqrt(1.0 - T / tv + T * T / (tx * tv))
    steps = -1.0 / math.log(mod)
    # tau_x >= 4 tau_v gives a real pair, where T < tau_x alone no longer decides stability.
    tx_bad, T_bad = 10.0 * tv, 4.0 * tv
    return [
        f"## closed loop: law (7) on the true state, T = {T:g} s, tau_x = {tx:g} s, tau_v = {tv:g} s",
        f"error matrix E = [[1, T], [-T/(tau_x tau_v), 1 - T/tau_v]] = {error_matrix(T, tx, tv).tolist()}",
        f"eigenvalues {lam[0]:.4f}, {lam[1]:.4f}"
        f"  (trace {2 - T / tv:g}, det {1 - T / tv + T * T / (tx * tv):g})",
        f"|lambda| = sqrt(1 - T/tau_v + T^2/(tau_x tau_v)) = {mod:.4f}  (numpy: {abs(lam[0]):.4f})",
        f"error envelope shrinks by {100 * (1 - mod):.1f} % a step,"
        f" by 1/e in {steps:.1f} steps = {steps * T:.2f} s",
        f"complex pair for every T when tau_x < 4 tau_v = {4 * tv:g} s: then stable iff T < tau_x = {tx:g} s",
        f"real pair example: tau_x = {tx_bad:g} s, tau_v = {tv:g} s, T = {T_bad:g} s < tau_x:"
        f" spectral radius {spectral_radius(error_matrix(T_bad, tx_bad, tv)):.3f}",
        f"law (7) weights: tau_x = {tx:g} s on v_p, tau_x tau_v = {tx * tv:g} s^2 on a_p",
        f"printed (7) at these constants: T/(tau_x tau_v) = {T / (tx * tv):g} 1/s on x_p,"
        f" T/tau_v = {T / tv:g} on v_p",
    ]


def fir(cfg: ChaseConfig) -> list[str]:
    c32 = ", ".join(f"{v:g}" for v in FIR_WEIGHTS * 32)
    h32 = ", ".join(f"{v:g}" for v in fir_taps() * 32)
    g = fir_noise_gain()
    s2 = cfg.vel_noise_var
    lines = [
        "## FIR acceleration, eq. (9)",
        f"c = ({c32}) / 32, sum {FIR_WEIGHTS.sum():g}",
        f"taps on v_meas(j), ..., v_meas(j-5): h = ({h32}) / 32, sum {fir_taps().sum():g}",
        f"variance gain G = sum h^2 = {g * 1024:g}/1024 = {g:.4f}; std gain sqrt(G) = {math.sqrt(g):.4f}",
        f"one plain difference (c = 1): G = {fir_noise_gain(np.array([1.0])):g}",
        # difference i spans captures i-1 and i steps before the newest: its centre is i - 1/2
        f"mean age of the differences behind the newest measurement: "
        f"{float(np.sum(FIR_WEIGHTS * (np.arange(1, 6) - 0.5))):.4f} steps",
    ]
    for dt in (0.1, 0.05, 0.02):
        std = math.sqrt(g * s2) / dt
        lines.append(f"velocity noise variance {s2:g}, T = {dt:g} s: std of a_hat {std:.2f} m/s^2 per axis; "
                     f"in the waypoint (x tau_x tau_v) {std * cfg.tau_x * cfg.tau_v:.2f} m")
    accel = scenarios.SCENARIO_DEFAULTS["paper"]["accel"]
    lines.append(f"prey acceleration magnitude (paper scenario): {accel:g} m/s^2")
    return lines


def prediction(cfg: ChaseConfig) -> list[str]:
    n, T = cfg.n_delay, cfg.dt
    return [
        "## prediction over the delay, eq. (10)",
        f"n = delay / T = {n}: x = x_meas + {n * T:g} v_meas + {T * T * n * (n - 1) / 2:g} a_hat,"
        f" v = v_meas + {n * T:g} a_hat",
    ]


def altitude(cfg: ChaseConfig, gamma: float = 1.0, d: float = 5.0) -> list[str]:
    z = cfg.alt_start
    rate = gamma * 4.0 * d * d / (z**3 * cfg.tan_half_fov**2)
    return [
        "## altitude law, eqs. (11)-(12)",
        f"gamma = {gamma:g}, |dx| = {d:g} m, z = {z:g} m: dz/dt = {rate:.5f} m/s, "
        f"{rate * cfg.episode_seconds:.3f} m over {cfg.episode_seconds:g} s",
    ]


def geometry(hover: ChaseConfig, fw: ChaseConfig) -> list[str]:
    tan = hover.tan_half_fov
    opt = scenarios.SCENARIO_DEFAULTS["paper"]
    v_t = opt["v_turn"]
    r_turn = fw.speed_min**2 / fw.accel_max
    r_circle = (fw.speed_min + v_t) ** 2 / fw.accel_max
    lines = ["## camera footprint and turns", f"tan(alpha/2) = {tan:.4f}"]
    for z in (hover.alt_min, hover.alt_start, hover.alt_max):
        lines.append(f"footprint radius at z = {z:g} m: {z * tan:.2f} m"
                     f" (J < 1 inside {z * tan / math.sqrt(2):.2f} m)")
    lines += [
        f"fov_cost cap J = {reward.J_CAP:g}: d = {math.sqrt(reward.J_CAP / 2):.4f} r",
        f"fixed wing: minimum turn radius v_min^2/a_max = {r_turn:g} m"
        f" (at v_max: {fw.speed_max**2 / fw.accel_max:g} m)",
        f"fixed wing: footprint reaches {r_turn:g} m at z = {r_turn / tan:.1f} m",
        f"circle around a prey at v_t = {v_t:g} m/s: radius >= (v_min + v_t)^2/a_max = {r_circle:.1f} m;"
        f" footprint reaches it at z = {r_circle / tan:.1f} m"
        f" (ceiling {fw.alt_max:g} m: {fw.alt_max * tan:.1f} m)",
        f"prey turn radius v_turn^2/accel = {v_t**2 / opt['accel']:g} m",
    ]
    return lines


def timeline(cfg: ChaseConfig) -> list[str]:
    return [
        "## time line and sizes",
        f"delay n = {cfg.n_delay} steps; pre-roll P = H - 1 + n + n_jitter = {cfg.n_preroll} samples",
        f"observation size 8 + 6 H = {observation.obs_size(cfg.history_len)}",
        f"lost after {cfg.n_lost} consecutive out-of-view steps; horizon {cfg.n_steps} steps",
    ]


def parameters(hover: ChaseConfig, fw: ChaseConfig) -> list[str]:
    lines = ["## parameters (Markdown)", "", "| field | hover | fixed wing | source | remark |",
             "|---|---|---|---|---|"]
    for name, (src, remark) in PROVENANCE.items():
        a, b = getattr(hover, name), getattr(fw, name)
        lines.append(f"| `{name}` | {a:g} | {b:g} | {src} | {remark} |" if not isinstance(a, bool)
                     else f"| `{name}` | {a} | {b} | {src} | {remark} |")
    opt = scenarios.SCENARIO_DEFAULTS["paper"]
    for name, (src, remark) in SCENARIO_PROVENANCE.items():
        lines.append(f"| `scenario_options['{name}']` | {opt[name]:g} | {opt[name]:g} | {src} | {remark} |")
    w = ", ".join(f"{k} {v:g}" for k, v in DEFAULT_REWARD_WEIGHTS.items())
    lines.append(f"| `reward_weights` | {w} | same | ours | the paper has no reward |")
    lines.append("| `gamma` (PaperController) | 1 | 1 | paper | eq. (12) is printed without a gain |")
    return lines


def main() -> int:
    hover = ChaseConfig.from_kwargs("hover")
    fw = ChaseConfig.from_kwargs("fixed_wing")
    blocks = (closed_loop(hover), fir(hover), prediction(hover), altitude(hover), geometry(hover, fw),
              timeline(hover), parameters(hover, fw))
    for block in blocks:
        print("\n".join(block), end="\n\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
