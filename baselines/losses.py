"""When the policies lose the prey, and what the prey was doing then.

Usage::

    python -m baselines.losses --env FixedWingChase-v0 --policy orbit standoff paper [RUN_DIR ...] \\
        --episodes N --seed S [--env-kwargs key=value ...] [--slow 8.0] [--window 2.0] \\
        [--valid-window 5.0] [--bound] [--json PATH]

An episode is lost when the prey stays out of view for ``lost_time``. Its **onset** is the first
step of that last out-of-view spell: where the loss began. Every policy runs the same seeded
episodes as in ``baselines.evaluate`` (:func:`baselines.evaluate.policy_episodes`). Per policy:

* ``loss_rate``: the fraction of episodes lost;
* ``onset_time`` [s]: mean time of the onset over the lost episodes, with its 95 % interval;
* ``prey_speed_at_onset`` [m/s]: mean prey speed at the onset, beside ``prey_speed_mean`` [m/s],
  the mean over every step of the lost episodes up to their onsets;
* ``onset_at_slow``: the share of lost episodes whose onset is within ``--window`` s of a
  moment the prey drives slower than ``--slow`` m/s (the default, 8 m/s, is just above the road
  grid's turning speed of 7.5 m/s: there a slow-down is a turn);
* ``slowdowns_before_onset``: the mean number of slow-downs (spells below ``--slow``) that began
  more than ``--window`` s before the onset: on the road grid, the turns the chaser came through
  before the one where it lost the prey;
* ``valid_before_onset``: the mean share of valid measurements (no dropout, and with
  ``fov_gated`` the prey in view at capture) delivered in the ``--valid-window`` s before the
  onset, beside ``valid_share``, the share over every step of every episode: a loss that
  follows a burst of dropouts shows as the first well below the second.

With ``--bound`` the same is reported for the episodes of ``baselines.bounds``' oracle (the
planner that knows the prey's whole future; a reference, not a policy), as the row ``bound``.

Ground truth (the prey's true speed, from ``info["prey_vel"]``) is used to describe the
episodes only; no policy sees it. Bad input exits with status 2 and one ``error: ...`` line.
"""

from __future__ import annotations

import json
import sys
from typing import Any

import numpy as np

from baselines.cli import (
    ArgumentParser,
    check_output_file,
    nonnegative_int,
    one_line_errors,
    positive_float,
    positive_int,
)
from baselines.evaluate import episode_seeds, policy_episodes, resolve_env_id, run_header
from baselines.metrics import EpisodeData, ci95_interval, clean
from baselines.registry import parse_assignments

#: Default slow-down threshold [m/s]: above the road grid's turning speed (7.5 m/s).
SLOW = 8.0
#: Default window [s] around the first slow-down.
WINDOW = 2.0
#: Default window [s] before the onset over which the valid measurements are counted.
VALID_WINDOW = 5.0


def onset(ep: EpisodeData) -> int | None:
    """Step index of the first step of a lost episode's last out-of-view spell, ``None`` for an
    episode not lost (or one that ends in view)."""
    if not ep.terminated or ep.steps == 0 or ep.in_fov[-1]:
        return None
    seen = np.flatnonzero(ep.in_fov)
    return int(seen[-1]) + 1 if seen.size else 0


def slow_starts(speed: np.ndarray, slow: float) -> np.ndarray:
    """Step indices where a spell of ``speed < slow`` begins."""
    below = np.asarray(speed) < slow
    return np.flatnonzero(below & ~np.concatenate([[False], below[:-1]]))


def summarize_losses(episodes: list[EpisodeData], slow: float = SLOW, window: float = WINDOW,
                     valid_window: float = VALID_WINDOW) -> dict:
    """The per-policy summary of the module docstring (``None`` where no episode is lost, and
    for the measurement shares of episodes that did not record ``measurement_valid``)."""
    if any(ep.prey_speed is None for ep in episodes):
        raise ValueError("the episodes carry no prey speed (run them with baselines.evaluate.run_episodes)")
    with_valid = bool(episodes) and all(ep.measurement_valid is not None for ep in episodes)
    onsets, at_onset, before, at_slow, passed, valid_before = [], [], [], [], [], []
    for ep in episodes:
        k = onset(ep)
        if k is None:
            continue
        w = int(round(window / ep.dt))
        onsets.append(k * ep.dt)
        at_onset.append(ep.prey_speed[min(k, ep.steps - 1)])
        before.append(np.mean(ep.prey_speed[:max(k, 1)]))
        at_slow.append(bool(np.any(ep.prey_speed[max(k - w, 0):k + w + 1] < slow)))
        passed.append(int(np.count_nonzero(slow_starts(ep.prey_speed, slow) < k - w)))
        if with_valid and k > 0:  # (an episode lost from its first step has no window)
            valid_before.append(np.mean(ep.measurement_valid[max(k - int(round(valid_window / ep.dt)), 0):k]))
    valid_share = (clean(np.mean(np.concatenate([ep.measurement_valid for ep in episodes])))
                   if with_valid else None)
    lost = len(onsets)
    if not lost:
        return {"episodes": len(episodes), "loss_rate": 0.0, "onset_time": None, "onset_time_ci95": None,
                "prey_speed_at_onset": None, "prey_speed_mean": None, "onset_at_slow": None,
                "slowdowns_before_onset": None, "valid_before_onset": None, "valid_share": valid_share}
    mean_onset, onset_ci = ci95_interval(np.array(onsets))
    return {
        "episodes": len(episodes),
        "loss_rate": clean(lost / len(episodes)),
        "onset_time": clean(mean_onset),
        "onset_time_ci95": onset_ci,
        "prey_speed_at_onset": clean(np.mean(at_onset)),
        "prey_speed_mean": clean(np.mean(before)),
        "onset_at_slow": clean(np.mean(at_slow)),
        "slowdowns_before_onset": clean(np.mean(passed)),
        "valid_before_onset": clean(np.mean(valid_before)) if valid_before else None,
        "valid_share": valid_share,
    }


def study(env_id: str, policy_specs: list[str], episodes: int, seed: int,
          env_kwargs: dict[str, Any] | None = None, slow: float = SLOW, window: float = WINDOW,
          bound: bool = False, valid_window: float = VALID_WINDOW) -> dict:
    """``{header..., "slow", "window", "valid_window", "policies": {label: summary}}``
    (JSON-serialisable);
    with ``bound`` the oracle's episodes too, under ``baselines.bounds.BOUND_LABEL``."""
    full_id = resolve_env_id(env_id)
    env_kwargs = dict(env_kwargs or {})
    if bound:  # before the policies' episodes, which a setting the oracle cannot fly would waste
        from baselines.bounds import check_oracle_setting

        check_oracle_setting(full_id, env_kwargs)
    out = {label: summarize_losses(eps, slow, window, valid_window)
           for label, eps, _ in policy_episodes(full_id, policy_specs, episodes, seed, env_kwargs)}
    if bound:
        from baselines.bounds import BOUND_LABEL, oracle_episodes

        oracle = oracle_episodes(full_id, episodes, seed, env_kwargs)[0]
        out[BOUND_LABEL] = summarize_losses(oracle, slow, window, valid_window)
    return {**run_header(full_id, env_kwargs, episodes, seed, episode_seeds(seed, episodes)),
            "slow": slow, "window": window, "valid_window": valid_window, "policies": out}


def format_table(result: dict) -> str:
    def f(x, spec=".2f"):
        return "-" if x is None else format(x, spec)

    lines = [f"{result['env']}: {result['episodes']} episodes from seed {result['seed']}; a slow-down: "
             f"the prey below {result['slow']:g} m/s; onset at one: within {result['window']:g} s of it; "
             f"valid measurements before the onset: in the {result['valid_window']:g} s before it",
             "",
             "| policy | loss rate | onset [s] | prey speed at onset [m/s] | prey speed before [m/s] "
             "| onset at a slow-down | slow-downs before it | valid before onset | valid overall |",
             "|---|---|---|---|---|---|---|---|---|"]
    for label, r in result["policies"].items():
        lines.append(f"| {label} | {f(r['loss_rate'])} | {f(r['onset_time'], '.1f')} | "
                     f"{f(r['prey_speed_at_onset'], '.1f')} | {f(r['prey_speed_mean'], '.1f')} | "
                     f"{f(r['onset_at_slow'])} | {f(r['slowdowns_before_onset'])} | "
                     f"{f(r['valid_before_onset'])} | {f(r['valid_share'])} |")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(prog="python -m baselines.losses", description=__doc__.split("\n")[0])
    p.add_argument("--env", required=True)
    p.add_argument("--policy", "--policies", nargs="+", required=True, dest="policies",
                   help="controller names or run folders")
    p.add_argument("--episodes", type=positive_int, default=50)
    p.add_argument("--seed", type=nonnegative_int, default=1000)
    p.add_argument("--env-kwargs", nargs="*", default=[], metavar="KEY=VALUE")
    p.add_argument("--slow", type=positive_float, default=SLOW, help="slow-down threshold [m/s]")
    p.add_argument("--window", type=positive_float, default=WINDOW, help="window around it [s]")
    p.add_argument("--valid-window", type=positive_float, default=VALID_WINDOW,
                   help="window before the onset over which valid measurements are counted [s]")
    p.add_argument("--bound", action="store_true", help="add the oracle's episodes (baselines.bounds)")
    p.add_argument("--json", help="also write the result here")
    args = p.parse_args(argv)

    def run() -> int:
        if args.json:
            check_output_file(args.json, "--json")
        res = study(args.env, args.policies, args.episodes, args.seed,
                    parse_assignments(args.env_kwargs, "--env-kwargs entry"),
                    args.slow, args.window, args.bound, args.valid_window)
        print(format_table(res))
        if args.json:
            with open(args.json, "w", encoding="utf-8") as fh:
                json.dump(res, fh, indent=2, sort_keys=True, allow_nan=False)
                fh.write("\n")
        return 0

    return one_line_errors(run)


if __name__ == "__main__":
    sys.exit(main())
