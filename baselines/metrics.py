"""Tracking metrics of evaluation episodes: per-episode rows and their aggregate.

Definitions (every per-step quantity is read from the ``info`` returned by ``step``, i.e. the
state after each of the episode's steps; the reset state is not counted):

* **in-view fraction** of an episode: fraction of its steps with the prey visible,
  ``info["visible"]`` (in the camera's cone and, with buildings, in line of sight; envs
  without it: ``info["in_fov"]``). Out-of-view spells below count steps without visibility.
  Aggregate: the mean over episodes, with a 95 % confidence interval from the normal
  approximation, ``mean +- 1.96 s / sqrt(n)`` (``s`` the sample standard deviation over the
  ``n`` episodes; clipped to [0, 1]; ``null`` for a single episode).
* **normalised distance**: ``info["distance"] / info["fov_radius"]`` (planar distance over the
  footprint radius ``z tan(alpha/2)``; for a tilted camera, ``tan`` of the off-axis angle over
  ``tan(alpha/2)``; <= 1 means in the cone). Per episode its mean and 95th
  percentile over the steps; aggregate: the mean of the episode means, and the 95th percentile
  over all steps of all episodes pooled.
* **in-view horizon fraction**: in-view steps over the episode's *horizon* (the env's
  ``max_episode_steps``, or the scripted length of a replayed track if shorter); the steps after
  a loss of track count as out of view. The in-view fraction above is taken over the steps the
  episode lasted, so an episode lost early and in view until then scores high there; this one
  does not flatter early losses. Aggregate: mean over episodes with its 95 % interval (clipped
  to [0, 1]).
* **loss of track**: the episode terminated, i.e. the prey stayed out of view for
  ``lost_time``. ``loss_rate`` is the fraction of episodes that did.
* **time to loss** [s]: ``steps x dt`` of a lost episode (the time of the termination), the
  horizon ``x dt`` of an episode never lost. Aggregate: mean with its 95 % interval (clipped to
  [0, max horizon x dt]).
* **planar distance** [m]: ``info["distance"]``, the chaser-prey distance in the ground plane.
  Its mean beside the mean d/r shows an altitude advantage (d/r also falls when a policy just
  flies higher). Aggregate: the mean of the episode means, with its 95 % interval (clipped at 0).
* **reacquisition time**: the duration (steps x dt) of an out-of-view spell that ended back in
  view within the episode (a spell still running at the episode end is not a reacquisition).
  Per episode the mean over its spells; aggregate the mean over all spells of all episodes.
  ``null`` when there is none.
* **altitude**: chaser altitude ``info["chaser_pos"][2]``; mean over steps (aggregate: mean of
  episode means) and maximum (aggregate: maximum over episodes).
* **return**: sum of the rewards of the episode; aggregate: mean.

Floats are rounded to 6 decimals (:func:`clean`) so the JSON is stable and compact; NaN becomes
``None`` (JSON ``null``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: z-value of the two-sided 95 % normal interval.
Z95 = 1.959963984540054
DECIMALS = 6


@dataclass
class EpisodeData:
    """Per-step records of one finished episode (arrays of length ``steps``).

    ``horizon``: the steps the episode would have lasted had it not been lost (``None``: the
    steps it lasted); ``planar_distance`` [m] per step (``None``: not recorded, its metric is
    ``None``); ``prey_speed`` [m/s] per step and ``measurement_valid`` (whether the step's
    delivered measurement was valid; ``info["measurement_valid"]``) per step (``None``: not
    recorded; :mod:`baselines.losses` reads them).
    """

    seed: int
    in_fov: np.ndarray
    norm_distance: np.ndarray
    altitude: np.ndarray
    reward: np.ndarray
    terminated: bool
    dt: float
    horizon: int | None = None
    planar_distance: np.ndarray | None = None
    prey_speed: np.ndarray | None = None
    measurement_valid: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.horizon is not None and self.horizon < self.steps:
            raise ValueError(f"invalid horizon={self.horizon!r}: shorter than the episode's "
                             f"{self.steps} steps")

    @property
    def steps(self) -> int:
        return int(self.in_fov.shape[0])

    @property
    def full_horizon(self) -> int:
        """The horizon in steps (the episode's length when ``horizon`` is not given)."""
        return self.steps if self.horizon is None else int(self.horizon)

    @property
    def in_view_horizon_fraction(self) -> float:
        """In-view steps over the horizon (steps after a loss count as out of view)."""
        return float(np.count_nonzero(self.in_fov)) / max(self.full_horizon, 1)

    @property
    def time_to_loss(self) -> float:
        """Time of the termination [s] if lost, else the horizon [s]."""
        return (self.steps if self.terminated else self.full_horizon) * self.dt

    @property
    def mean_planar_distance(self) -> float | None:
        """Mean planar chaser-prey distance [m] over the steps, ``None`` if not recorded."""
        return None if self.planar_distance is None else float(np.mean(self.planar_distance))


def clean(x: float | None) -> float | None:
    """A JSON-safe float: rounded to :data:`DECIMALS`, NaN/inf -> ``None``."""
    if x is None:
        return None
    x = float(x)
    if not math.isfinite(x):
        return None
    return round(x, DECIMALS) + 0.0  # + 0.0 turns -0.0 into 0.0


def reacquisition_spells(in_fov: np.ndarray, dt: float) -> np.ndarray:
    """Durations [s] of the out-of-view spells that ended back in view."""
    out = ~np.asarray(in_fov, dtype=bool)
    if out.size == 0:
        return np.zeros(0)
    padded = np.concatenate([[False], out, [False]]).astype(np.int8)
    edges = np.diff(padded)
    begins = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1)  # first in-view step after the spell (or len)
    closed = ends < out.size  # ended back in view inside the episode
    return (ends[closed] - begins[closed]) * dt


def episode_row(ep: EpisodeData) -> dict:
    """The per-episode JSON row of ``ep`` (see the module docstring)."""
    spells = reacquisition_spells(ep.in_fov, ep.dt)
    return {
        "seed": int(ep.seed),
        "steps": ep.steps,
        "terminated": bool(ep.terminated),
        "in_view_fraction": clean(np.mean(ep.in_fov)),
        "mean_norm_distance": clean(np.mean(ep.norm_distance)),
        "p95_norm_distance": clean(np.percentile(ep.norm_distance, 95)),
        "reacquisitions": int(spells.size),
        "mean_reacquisition_time": clean(spells.mean()) if spells.size else None,
        "mean_altitude": clean(np.mean(ep.altitude)),
        "max_altitude": clean(np.max(ep.altitude)),
        "return": clean(np.sum(ep.reward)),
        "horizon": ep.full_horizon,
        "in_view_horizon_fraction": clean(ep.in_view_horizon_fraction),
        "time_to_loss": clean(ep.time_to_loss),
        "mean_planar_distance": clean(ep.mean_planar_distance),
    }


def mean_ci95(values: np.ndarray) -> tuple[float, float | None]:
    """Mean and the half-width of its normal-approximation 95 % interval (``None`` if n < 2)."""
    v = np.asarray(values, dtype=np.float64)
    mean = float(v.mean())
    if v.size < 2:
        return mean, None
    return mean, float(Z95 * v.std(ddof=1) / math.sqrt(v.size))


def ci95_interval(values: np.ndarray, low: float = -math.inf,
                  high: float = math.inf) -> tuple[float, list[float | None] | None]:
    """Mean of ``values`` and its 95 % interval ``[low, high]``-clipped (``None`` if n < 2)."""
    m, half = mean_ci95(values)
    if half is None:
        return m, None
    return m, [clean(max(m - half, low)), clean(min(m + half, high))]


def summarize(episodes: list[EpisodeData]) -> dict:
    """Aggregate metrics of a policy over ``episodes`` plus the per-episode rows.

    Returns:
        dict with ``in_view_fraction``, ``in_view_ci95`` ([low, high] or ``None``),
        ``mean_norm_distance``, ``p95_norm_distance``, ``loss_rate``,
        ``mean_reacquisition_time``, ``reacquisitions``, ``mean_altitude``, ``max_altitude``,
        ``mean_return``, ``in_view_horizon_fraction`` and ``in_view_horizon_ci95``,
        ``mean_time_to_loss`` [s] and ``time_to_loss_ci95``, ``mean_planar_distance`` [m] and
        ``planar_distance_ci95`` (``None`` when an episode did not record it),
        ``n_episodes`` and ``episodes`` (rows of :func:`episode_row`).
    """
    if not episodes:
        raise ValueError("no episodes to summarize")
    rows = [episode_row(ep) for ep in episodes]
    m, ivf_ci = ci95_interval(np.array([np.mean(ep.in_fov) for ep in episodes]), 0.0, 1.0)
    ivh, ivh_ci = ci95_interval(np.array([ep.in_view_horizon_fraction for ep in episodes]), 0.0, 1.0)
    ttl, ttl_ci = ci95_interval(np.array([ep.time_to_loss for ep in episodes]), 0.0,
                                max(ep.full_horizon * ep.dt for ep in episodes))
    dists = [ep.mean_planar_distance for ep in episodes]
    if any(d is None for d in dists):
        dist, dist_ci = None, None
    else:
        dist, dist_ci = ci95_interval(np.array(dists), 0.0)
    spells = np.concatenate([reacquisition_spells(ep.in_fov, ep.dt) for ep in episodes])
    pooled = np.concatenate([ep.norm_distance for ep in episodes])
    return {
        "n_episodes": len(episodes),
        "in_view_fraction": clean(m),
        "in_view_ci95": ivf_ci,
        "mean_norm_distance": clean(np.mean([np.mean(ep.norm_distance) for ep in episodes])),
        "p95_norm_distance": clean(np.percentile(pooled, 95)),
        "loss_rate": clean(np.mean([ep.terminated for ep in episodes])),
        "reacquisitions": int(spells.size),
        "mean_reacquisition_time": clean(spells.mean()) if spells.size else None,
        "mean_altitude": clean(np.mean([np.mean(ep.altitude) for ep in episodes])),
        "max_altitude": clean(np.max([np.max(ep.altitude) for ep in episodes])),
        "mean_return": clean(np.mean([np.sum(ep.reward) for ep in episodes])),
        "in_view_horizon_fraction": clean(ivh),
        "in_view_horizon_ci95": ivh_ci,
        "mean_time_to_loss": clean(ttl),
        "time_to_loss_ci95": ttl_ci,
        "mean_planar_distance": clean(dist),
        "planar_distance_ci95": dist_ci,
        "episodes": rows,
    }
