"""The Kalman controller's ``blind_climb`` time, chosen on training seeds.

    PYTHONPATH=. python scripts/blind_climb.py [--episodes 200] [--seed 0] [--times 0.1 0.2 ...]

``kalman:blind_climb=T`` climbs to the top of the altitude band while the newest valid
measurement is older than the delay plus ``T`` s (``baselines.policies.kalman``). For each
``T`` (and the Kalman controller without it, ``-``) this prints, under the dropouts and in
``combined`` (``train.compare``'s settings), the in-view fraction, the loss rate, the mean
d/r, the planar distance [m], the altitude [m] and the return under the env's default reward,
on seeds ``seed .. seed + episodes - 1`` (by default 0-199: training seeds, not the evaluation
ones), then the ``T`` of the highest mean return over the two settings, which is the
``kalman_climb`` controller's default. In the settings where the sensing never goes blind
(default, delay, noise, FOV gating, the 40 s chase, the stop-and-go prey) ``T`` changes nothing.
"""

from __future__ import annotations

import sys

from baselines.cli import ArgumentParser, nonnegative_int, one_line_errors, positive_float, positive_int
from baselines.evaluate import evaluate_policies
from train.compare import SETTINGS

BLIND_SETTINGS = ("dropout", "combined")
TIMES = (0.1, 0.2, 0.3, 0.5, 1.0, 1.5)


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", default="HoverChase-v0")
    p.add_argument("--episodes", type=positive_int, default=200)
    p.add_argument("--seed", type=nonnegative_int, default=0)
    p.add_argument("--times", type=positive_float, nargs="+", default=list(TIMES), help="T values [s]")
    args = p.parse_args(argv)

    def run() -> int:
        specs = ["kalman"] + [f"kalman:blind_climb={t:g}" for t in args.times]
        res = {s: evaluate_policies(args.env, specs, args.episodes, args.seed, SETTINGS[s], progress=False)
               for s in BLIND_SETTINGS}
        print(f"{args.env}, {args.episodes} episodes from seed {args.seed}\n")
        print("| setting | T [s] | in-view | loss rate | mean d/r | mean d [m] | mean z [m] | return |")
        print("|---|---|---|---|---|---|---|---|")
        for s in BLIND_SETTINGS:
            for spec, t in zip(specs, [None, *args.times], strict=True):
                r = res[s]["policies"][spec]
                print(f"| {s} | {'-' if t is None else f'{t:g}'} | {r['in_view_fraction']:.4f} | "
                      f"{r['loss_rate']:.3f} | {r['mean_norm_distance']:.4f} | "
                      f"{r['mean_planar_distance']:.2f} | {r['mean_altitude']:.2f} | "
                      f"{r['mean_return']:.1f} |")
        mean_return = {t: sum(res[s]["policies"][f"kalman:blind_climb={t:g}"]["mean_return"]
                              for s in BLIND_SETTINGS) / len(BLIND_SETTINGS) for t in args.times}
        best = max(args.times, key=lambda t: (mean_return[t], -t))
        print(f"\nhighest mean return over {' and '.join(BLIND_SETTINGS)}: T = {best:g} s "
              f"({mean_return[best]:.1f})")
        return 0

    return one_line_errors(run)


if __name__ == "__main__":
    sys.exit(main())
