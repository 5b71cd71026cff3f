"""Typed, frozen, validated configuration of a chase.

Every keyword argument of ``gymnasium.make("uav_chase_env/HoverChase-v0", **kwargs)`` is a field of
:class:`ChaseConfig`. Defaults are the paper's Section V values (Ariyur & Fregene, ACC 2008) where
the paper gives one, and documented choices where it does not (``dt``, ``delay``, the road map,
initial states, the reward). Unknown keys and invalid values raise :class:`ConfigError` naming the
field: a ``ValueError`` that is also a ``TypeError``, so wrappers that probe optional constructor
keywords and catch Python's ``TypeError`` for an unexpected keyword (torchrl's ``GymEnv`` tries
``frameskip=``) fall back cleanly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np

from uav_chase_env import backends
from uav_chase_env.backends import BACKENDS
from uav_chase_env.core.reward import TERMS as REWARD_TERMS  # (a leaf module: pure functions)

AIRFRAMES = ("hover", "fixed_wing")
SCENARIOS = ("paper", "random", "stop_and_go", "evasive", "replay", "controlled")
CAMERAS = ("nadir", "body", "gimbal")


class ConfigError(ValueError, TypeError):
    """A bad configuration field: unknown (as Python's ``TypeError`` for a keyword) or invalid."""


def _unexpected(keys: list[str]) -> str:
    """Python's wording for unknown keywords, once per key (probing callers match on it)."""
    return "; ".join(f"got an unexpected keyword argument {k!r}" for k in keys)


class FrozenMap(Mapping):
    """A read-only, picklable mapping (``types.MappingProxyType`` cannot be pickled)."""

    __slots__ = ("_d",)

    def __init__(self, data: Mapping[str, Any] | None = None) -> None:
        object.__setattr__(self, "_d", dict(data or {}))

    def __getitem__(self, key: str) -> Any:
        return self._d[key]

    def __iter__(self):
        return iter(self._d)

    def __len__(self) -> int:
        return len(self._d)

    def __repr__(self) -> str:
        return f"FrozenMap({self._d!r})"

    def __reduce__(self):
        return (FrozenMap, (self._d,))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("FrozenMap is read-only")


#: Largest magnitude of a finite float field: far beyond any physical setting, and small enough
#: that the model's products of a few of them stay finite (1e308 gave NaN altitudes and winds).
MAGNITUDE_CAP = 1e12

#: Default reward weights. ``in_view`` (+1 per step the prey is inside the footprint) is the
#: quantity users care about; ``fov_cost`` (the paper's J, capped) shapes the policy toward the
#: centre of the footprint so it keeps margin against the delay; ``altitude`` prefers low flight
#: (image resolution falls with altitude, and the paper keeps z near its start); ``smoothness``
#: penalises jumps of the waypoint command that a real autopilot would not enjoy.
DEFAULT_REWARD_WEIGHTS: Mapping[str, float] = FrozenMap(
    {"in_view": 1.0, "fov_cost": 0.25, "altitude": 0.1, "smoothness": 0.05}
)

_AIRFRAME_DEFAULTS: dict[str, dict[str, float]] = {
    # Paper, Section V: hover-capable 0..25 m/s, fixed wing 25..40 m/s, both 10 m/s^2.
    "hover": {"speed_min": 0.0, "speed_max": 25.0},
    "fixed_wing": {"speed_min": 25.0, "speed_max": 40.0},
}

_EPS = 1e-9

#: Most steps one episode may have (``episode_seconds / dt``), checked before anything is
#: allocated: buffers grow with the horizon, and a typo such as ``dt=1e-7`` would otherwise ask
#: for gigabytes.
EPISODE_STEPS_CAP = 100_000

#: Most bytes the state of one sub-env may hold (see :meth:`ChaseConfig.state_bytes`): the
#: prey track ring grows with ``(delay + delay_jitter) / dt`` and ``episode_seconds / dt``,
#: the measurement ring and observation with ``history_len``. The step caps alone keep the
#: track well below it (tests/test_config.py); what it stops is a huge ``history_len``, alone or
#: on top of a long delay and horizon.
STATE_BYTES_CAP = 16 * 2**20


def _frozen_mapping(value: Mapping[str, Any] | None) -> Mapping[str, Any]:
    return FrozenMap(value)


@dataclass(frozen=True, eq=False)
class ChaseConfig:
    """Configuration of one chase (all units SI: m, s, m/s, m/s^2; angles in degrees).

    Attributes:
        airframe: ``"hover"`` (eq. (2) per axis) or ``"fixed_wing"`` (loitering autopilot).
        dt: sampling time T [s]. The paper leaves it open; 0.1 s.
        delay: sensing delay n T [s]; must be a whole multiple of ``dt``, at most
            ``EPISODE_STEPS_CAP`` steps. The paper leaves it open.
        delay_jitter: extra random delay, uniform on {0, dt, ..., delay_jitter} [s] per measurement
            (a whole multiple of ``dt``, at most ``EPISODE_STEPS_CAP`` steps).
        episode_seconds: chase length [s] (the paper's chase is about 40 s); at most
            ``EPISODE_STEPS_CAP`` steps of ``dt``, and the whole state of a sub-env at most
            ``STATE_BYTES_CAP`` (:meth:`state_bytes`), both checked before anything is allocated.
        pos_noise_var: variance of the position measurement noise nu_1 [m^2] (paper: 5).
        vel_noise_var: variance of the velocity measurement noise nu_2 [m^2/s^2] (paper: 5).
        dropout_prob: per-step probability that a measurement dropout burst starts.
        dropout_burst_mean: mean length of a dropout burst [s] (geometric in steps, >= dt).
        fov_gated: if True, no measurement is produced when the prey was not visible at capture
            time: outside the camera's cone or, with ``occlusion``, behind a building (a camera
            cannot see what it does not look at).
        fov_deg: full cone angle alpha of the camera [deg] (paper: 120).
        camera: ``"nadir"`` (the paper's stabilised downward cone), ``"body"`` (fixed to the
            airframe: tilts with the thrust/lift vector) or ``"gimbal"`` (a steerable pan/tilt
            gimbal; the action grows to 5 entries). See ``uav_chase_env.core.camera``.
        gimbal_tilt_max: the gimbal's pointing limit [deg from nadir], in (0, 90).
        gimbal_rate_max: the gimbal's slew-rate limit per axis [deg/s], > 0.
        max_range: the camera's slant range [m], > 0 (inf: unlimited).
        occlusion: if True, buildings in the road grid's blocks hide the prey (``"paper"``
            scenario; other scenarios have none). See ``uav_chase_env.core.buildings``.
        building_height_range: ``(low, high)`` of the per-episode uniform building heights [m].
        speed_min: minimum horizontal airspeed [m/s] (0 hover, 25 fixed wing).
        speed_max: maximum horizontal speed [m/s] (25 hover, 40 fixed wing).
        accel_max: acceleration limit [m/s^2] (paper: 10).
        climb_rate_max: vertical speed limit [m/s] (not in the paper; generous 5 m/s).
        tau_x: position-loop time constant [s] (paper: 0.25).
        tau_v: velocity-loop time constant [s] (paper: 0.5).
        tau_psi: fixed-wing heading-loop time constant [s] (not in the paper; = tau_v).
        alt_min, alt_max: altitude band [m] (paper: 25 to 50).
        alt_start: start altitude [m] (paper: 30).
        max_offset: planar waypoint offset at |action| = 1 [m].
        history_len: number H of past measurement slots in the observation (>= 6 for the FIR).
        scenario: prey motion: ``paper``, ``random``, ``stop_and_go``, ``evasive``, ``replay``,
            ``controlled`` (the prey is an agent: ``uav_chase_env.games``).
        scenario_options: options of the scenario (see ``uav_chase_env.core.scenarios``).
        prey_trajectory: recorded ``(K, 2)`` track or CSV path; only with ``scenario="replay"``
            (any other scenario refuses it, so a config never silently replays a track).
        replay_speed_max: fastest plausible prey [m/s]: a replayed track whose consecutive
            samples imply a higher speed (a jump, a unit error) is refused, naming the sample.
        init_offset: chaser start offset from the prey, uniform in a disc of this radius [m].
        init_heading_range: chaser start heading offset from the prey's, uniform +- [deg], <= 180.
        init_speed_range: chaser start speed offset from the prey's, uniform +- [m/s].
        wind_speed: mean wind [m/s], random direction per episode; drifts the chaser.
        gust_std: standard deviation of gusts around the mean wind [m/s].
        lost_time: episode terminates when the prey is out of view this long [s].
        reward_weights: weights of the reward terms ``in_view``, ``fov_cost``, ``altitude``,
            ``smoothness`` (missing terms keep their default weight).
        obs_pos_bound: relative positions in the observation are clipped to +- this [m].
        obs_vel_bound: velocities in the observation are clipped to +- this [m/s].
        obs_age_cap: ages in the observation are clipped to this [s].
        backend: ``"auto"`` (default: the compiled path where Numba imports, NumPy otherwise),
            ``"numba"`` (compiled kernels; an error where Numba is missing) or ``"numpy"``. The
            two agree within the tolerances of ``docs/performance.md``; the resolved one is
            :attr:`resolved_backend` (``env.unwrapped.backend``).
        threads: threads the compiled path may use to step a vector env of 256 or more
            sub-envs (Numba's thread pool, at most ``NUMBA_NUM_THREADS``); ``None`` (default):
            the cores this process may use (:attr:`resolved_threads`). Results do not depend
            on it; 1 steps serially. Like PyTorch's, Numba's OpenMP pool does not survive
            ``fork``: start worker processes before stepping a threaded env (SB3's
            ``SubprocVecEnv`` and Ray start fresh processes).
    """

    airframe: str = "hover"
    dt: float = 0.1
    delay: float = 0.5
    delay_jitter: float = 0.0
    episode_seconds: float = 40.0
    pos_noise_var: float = 5.0
    vel_noise_var: float = 5.0
    dropout_prob: float = 0.0
    dropout_burst_mean: float = 0.1
    fov_gated: bool = False
    fov_deg: float = 120.0
    camera: str = "nadir"
    gimbal_tilt_max: float = 80.0
    gimbal_rate_max: float = 90.0
    max_range: float = math.inf
    occlusion: bool = False
    building_height_range: tuple[float, float] = (8.0, 30.0)
    speed_min: float = 0.0
    speed_max: float = 25.0
    accel_max: float = 10.0
    climb_rate_max: float = 5.0
    tau_x: float = 0.25
    tau_v: float = 0.5
    tau_psi: float = 0.5
    alt_min: float = 25.0
    alt_max: float = 50.0
    alt_start: float = 30.0
    max_offset: float = 50.0
    history_len: int = 8
    scenario: str = "paper"
    scenario_options: Mapping[str, Any] = field(default_factory=dict)
    prey_trajectory: Any = None
    replay_speed_max: float = 60.0
    init_offset: float = 0.0
    init_heading_range: float = 0.0
    init_speed_range: float = 0.0
    wind_speed: float = 0.0
    gust_std: float = 0.0
    lost_time: float = 3.0
    reward_weights: Mapping[str, float] = field(default_factory=dict)
    obs_pos_bound: float = 1000.0
    obs_vel_bound: float = 100.0
    obs_age_cap: float = 10.0
    backend: str = "auto"
    threads: int | None = None

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_kwargs(cls, airframe: str = "hover", **kwargs: Any) -> ChaseConfig:
        """Build a config for ``airframe`` from keyword arguments, rejecting unknown keys.

        Airframe-dependent defaults (speed limits) are applied before ``kwargs``.
        """
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(kwargs) - names)
        if unknown:
            # The parenthesis is Python's own wording for an unknown keyword, which callers that
            # probe optional keywords (torchrl's frameskip=) match on to drop just that one.
            raise ConfigError(
                f"unknown configuration field(s) {', '.join(map(repr, unknown))}; "
                f"valid fields are: {', '.join(sorted(names))} "
                f"({_unexpected(unknown)})"
            )
        if airframe not in AIRFRAMES:
            raise ConfigError(f"airframe must be one of {AIRFRAMES}, got {airframe!r}")
        values: dict[str, Any] = dict(_AIRFRAME_DEFAULTS[airframe])
        values.update(kwargs)
        return cls(airframe=airframe, **values)

    def replace(self, **changes: Any) -> ChaseConfig:
        """A copy with ``changes`` applied (validated; unknown keys rejected)."""
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(set(changes) - names)
        if unknown:
            raise ConfigError(f"unknown configuration field(s) {', '.join(map(repr, unknown))} "
                              f"({_unexpected(unknown)})")
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict[str, Any]:
        """Plain, YAML/JSON-friendly dict of the fields (a replay array becomes a list)."""
        out: dict[str, Any] = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if isinstance(v, Mapping):
                v = dict(v)
            elif isinstance(v, np.ndarray):
                v = v.tolist()
            elif isinstance(v, tuple):
                v = list(v)
            out[f.name] = v
        return out

    # ------------------------------------------------------------------ validation
    def __post_init__(self) -> None:
        def bad(name: str, why: str) -> ConfigError:
            return ConfigError(f"invalid {name}={getattr(self, name)!r}: {why}")

        floats = [
            f.name for f in dataclasses.fields(self) if f.type in ("float", float)
        ]
        for name in floats:
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
                if isinstance(v, str) and v.strip().lower().lstrip("+-") in ("inf", "infinity"):
                    # What a command line's "inf" becomes: YAML spells infinity ".inf".
                    raise bad(name, "must be a number, not a string (in YAML and on the command "
                                    "line infinity is .inf)")
                raise bad(name, "must be a number")
            v = float(v)
            if math.isnan(v) or (math.isinf(v) and name not in ("lost_time", "max_range")):
                raise bad(name, "must be finite")
            if math.isfinite(v) and abs(v) > MAGNITUDE_CAP:
                raise bad(name, f"must be at most {MAGNITUDE_CAP:g} in magnitude (the model's squares "
                                "and sums of larger values overflow)")
            object.__setattr__(self, name, v)
        for name in ("fov_gated", "occlusion"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                raise bad(name, "must be True or False")
            object.__setattr__(self, name, bool(getattr(self, name)))
        if isinstance(self.history_len, bool) or not isinstance(
            self.history_len, (int, np.integer)
        ):
            raise bad("history_len", "must be an integer")
        object.__setattr__(self, "history_len", int(self.history_len))

        if self.airframe not in AIRFRAMES:
            raise bad("airframe", f"must be one of {AIRFRAMES}")
        if self.scenario not in SCENARIOS:
            raise bad("scenario", f"must be one of {SCENARIOS}")
        if self.backend not in BACKENDS:
            raise bad("backend", f"must be one of {BACKENDS}")
        self._validate_camera(bad)
        threads = self.threads
        if threads is not None:
            if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
                raise bad("threads", "must be an integer >= 1 (or None for the machine's cores)")
            object.__setattr__(self, "threads", int(self.threads))
            if self.threads > 1 and self.backend == "numpy":
                raise bad("threads", "more than one thread needs the compiled path "
                                     "(backend='auto' or 'numba')")
        if self.dt <= 0:
            raise bad("dt", "must be > 0")
        # Caps before any integer step count is formed: a float ratio may overflow to inf.
        if self.episode_seconds / self.dt > EPISODE_STEPS_CAP + 0.5:
            raise bad("dt", f"episode_seconds / dt = {self.episode_seconds / self.dt:.4g} steps per "
                            f"episode; at most {EPISODE_STEPS_CAP} (raise dt or lower "
                            f"episode_seconds={self.episode_seconds})")
        for name in ("delay", "delay_jitter"):
            v = getattr(self, name)
            if v < 0:
                raise bad(name, "must be >= 0")
            steps = v / self.dt
            if steps > EPISODE_STEPS_CAP + 0.5:
                raise bad(name, f"{name} / dt = {steps:.4g} steps; at most {EPISODE_STEPS_CAP}")
            if abs(steps - round(steps)) > 1e-6:
                raise bad(name, f"must be a whole multiple of dt={self.dt}")
        if self.episode_seconds < self.dt:
            raise bad("episode_seconds", "must be at least one step (dt)")
        for name in ("pos_noise_var", "vel_noise_var"):
            if getattr(self, name) < 0:
                raise bad(name, "a variance must be >= 0")
        if not 0.0 <= self.dropout_prob <= 1.0:
            raise bad("dropout_prob", "must be a probability in [0, 1]")
        if self.dropout_burst_mean < self.dt - _EPS:
            raise bad("dropout_burst_mean", f"must be >= dt={self.dt} (one step)")
        if not 0.0 < self.fov_deg < 180.0:
            raise bad("fov_deg", "must be in (0, 180) degrees")
        if self.speed_min < 0:
            raise bad("speed_min", "must be >= 0")
        if self.speed_max <= 0:
            raise bad("speed_max", "must be > 0")
        if self.speed_min > self.speed_max:
            raise bad("speed_min", f"must be <= speed_max={self.speed_max}")
        if self.airframe == "fixed_wing" and self.speed_min <= 0:
            raise bad("speed_min", "a fixed-wing chaser needs a positive minimum airspeed")
        for name in ("accel_max", "climb_rate_max", "tau_x", "tau_v", "tau_psi", "max_offset"):
            if getattr(self, name) <= 0:
                raise bad(name, "must be > 0")
        # Explicit Euler of eq. (2) is stable only if the eigenvalues of E are inside the unit
        # circle. Jury's conditions on lambda^2 - tr lambda + det (docs/model.md): det < 1, i.e.
        # T < tau_x; p(1) = T^2/(tau_x tau_v) > 0 always; and p(-1) = 4 - 2 T/tau_v +
        # T^2/(tau_x tau_v) > 0, which binds only when the pair is real (tau_x >= 4 tau_v).
        if self.dt >= self.tau_x:
            raise bad("dt", f"must be < tau_x={self.tau_x} for eq. (2) to be stable")
        if 4.0 - 2.0 * self.dt / self.tau_v + self.dt**2 / (self.tau_x * self.tau_v) <= 0.0:
            raise bad("dt", f"makes eq. (2) unstable with tau_x={self.tau_x}, tau_v={self.tau_v} (an "
                      "eigenvalue below -1: need 4 - 2 dt/tau_v + dt^2/(tau_x tau_v) > 0)")
        if not 0 < self.alt_min < self.alt_max:
            raise bad("alt_min", f"need 0 < alt_min < alt_max={self.alt_max}")
        if not self.alt_min <= self.alt_start <= self.alt_max:
            raise bad("alt_start", f"must lie in [alt_min, alt_max]=[{self.alt_min}, {self.alt_max}]")
        if self.history_len < 6:
            raise bad("history_len", "must be >= 6 (the paper's FIR needs 6 measurements)")
        for name in ("init_offset", "init_heading_range", "init_speed_range", "wind_speed",
                     "gust_std"):
            if getattr(self, name) < 0:
                raise bad(name, "must be >= 0")
        if self.init_heading_range > 180.0:
            raise bad("init_heading_range", "must be <= 180 deg (+-180 already covers every heading)")
        if self.lost_time <= 0:
            raise bad("lost_time", "must be > 0 (use inf to never terminate)")
        # (a zero observation bound would give Box entries with low == high)
        for name in ("obs_pos_bound", "obs_vel_bound", "obs_age_cap", "replay_speed_max"):
            if getattr(self, name) <= 0:
                raise bad(name, "must be > 0")
        if self.state_bytes() > STATE_BYTES_CAP:
            raise ValueError(
                f"invalid delay={self.delay!r}, delay_jitter={self.delay_jitter!r}, "
                f"history_len={self.history_len!r}, episode_seconds={self.episode_seconds!r}, "
                f"dt={self.dt!r}: a sub-env's state would take {self.state_bytes() / 2**20:.1f} MiB, "
                f"more than the cap of {STATE_BYTES_CAP / 2**20:.0f} MiB"
            )

        if not isinstance(self.scenario_options, Mapping):
            raise bad("scenario_options", "must be a mapping of option names to values")
        object.__setattr__(self, "scenario_options", _frozen_mapping(self.scenario_options))
        if not isinstance(self.reward_weights, Mapping):
            raise bad("reward_weights", "must be a mapping of reward term names to weights")
        unknown_terms = sorted(set(self.reward_weights) - set(REWARD_TERMS))
        if unknown_terms:
            raise bad("reward_weights", f"unknown reward term(s) {unknown_terms}; "
                                        f"terms are {REWARD_TERMS}")
        weights = dict(DEFAULT_REWARD_WEIGHTS)
        for k, w in self.reward_weights.items():
            if isinstance(w, (bool, np.bool_)) or not isinstance(w, (int, float, np.integer, np.floating)) \
                    or not math.isfinite(w):
                raise bad("reward_weights", f"weight of {k!r} must be a finite number")
            weights[k] = float(w)
        object.__setattr__(self, "reward_weights", FrozenMap(weights))

        # Scenario options and the replay track are validated by their owners (imported here
        # lazily to keep this module free of simulation code).
        from uav_chase_env.core import scenarios

        opts = scenarios.validate_options(self.scenario, self.scenario_options)
        object.__setattr__(self, "scenario_options", FrozenMap(opts))
        if self.prey_trajectory is not None:
            if self.scenario != "replay":
                raise ValueError(
                    f"invalid prey_trajectory with scenario={self.scenario!r}: a recorded track "
                    "is replayed only with scenario='replay' (pass it, or drop prey_trajectory)"
                )
            track = scenarios.load_track(self.prey_trajectory, self.dt, field="prey_trajectory",
                                         speed_max=self.replay_speed_max)
            object.__setattr__(self, "prey_trajectory", track)
        # scenario='replay' without a track is allowed if every reset brings one.
        # Last, when every field is valid: which path runs it (raises for an explicit
        # backend="numba" that cannot).
        unsupported = None if self.backend == "numpy" else backends.compiled_unsupported(self)
        backend = backends.resolve_backend(self.backend, unsupported)
        object.__setattr__(self, "_resolved_backend", backend)

    def _validate_camera(self, bad) -> None:
        """The camera and occlusion fields."""
        if self.camera not in CAMERAS:
            raise bad("camera", f"must be one of {CAMERAS}")
        if not 0.0 < self.gimbal_tilt_max < 90.0:
            raise bad("gimbal_tilt_max", "must be in (0, 90) degrees from nadir")
        if self.gimbal_rate_max <= 0:
            raise bad("gimbal_rate_max", "must be > 0 deg/s")
        if self.max_range <= 0:
            raise bad("max_range", "must be > 0 m (inf: unlimited)")
        try:
            lo, hi = (float(v) for v in self.building_height_range)
        except (TypeError, ValueError):
            raise bad("building_height_range", "must be a (low, high) pair of heights in m") from None
        if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
            raise bad("building_height_range", "need 0 < low <= high, finite [m]")
        object.__setattr__(self, "building_height_range", (lo, hi))

    # ------------------------------------------------------------------ derived constants
    @property
    def resolved_backend(self) -> str:
        """``"numba"`` or ``"numpy"``: the path that runs this config (``backend`` resolved)."""
        return self._resolved_backend

    @cached_property
    def resolved_threads(self) -> int:
        """Threads of the compiled path: ``threads``, or the machine's cores if ``None``
        (1 on the NumPy path)."""
        if self.resolved_backend != "numba":
            return 1
        return self.threads if self.threads is not None else backends.default_threads()

    def state_bytes(self) -> int:
        """Upper bound of the bytes one sub-env's state holds [B] (capped by ``STATE_BYTES_CAP``).

        Computed from float step counts, so that it is defined before the integer ones are. The
        single env keeps the whole prey track (positions, velocities, FOV flags: 33 B a sample)
        of ``n_samples`` samples; wind adds 16 B a step; the measurement ring,
        its copy and the observation scratch grow with ``history_len`` (at most 200 B a slot);
        4 KiB covers the fixed-size rest (sensing block, scalars).
        """
        steps = self.episode_seconds / self.dt
        samples = self.history_len + (self.delay + self.delay_jitter) / self.dt + steps + 3
        wind = 16 * (steps + 1) if (self.wind_speed > 0 or self.gust_std > 0) else 0
        return int(math.ceil(33 * samples + wind + 200 * self.history_len + 4096))

    @cached_property
    def n_delay(self) -> int:
        """Delay in steps, n = delay / dt."""
        return round(self.delay / self.dt)

    @cached_property
    def n_jitter(self) -> int:
        """Maximum extra delay in steps."""
        return round(self.delay_jitter / self.dt)

    @cached_property
    def n_steps(self) -> int:
        """Horizon in steps."""
        return max(1, round(self.episode_seconds / self.dt))

    @cached_property
    def n_lost(self) -> float:
        """Consecutive out-of-view steps that end the episode."""
        steps = self.lost_time / self.dt  # (inf also for a finite lost_time whose ratio overflows)
        return math.inf if math.isinf(steps) else max(1, math.ceil(steps - 1e-9))

    @cached_property
    def n_preroll(self) -> int:
        """Prey samples before t=0, so the first observation already has H measurements."""
        return self.history_len - 1 + self.n_delay + self.n_jitter

    @cached_property
    def n_samples(self) -> int:
        """Prey samples of an episode: the pre-roll, t = 0 .. n_steps, and one spare beyond the
        horizon (a vector env steps a finished sub-env once, its result discarded, before
        resetting it, which keeps the hot path mask-free) plus the sample after it."""
        return self.n_preroll + self.n_steps + 3

    @cached_property
    def tan_half_fov(self) -> float:
        """tan(alpha / 2): the footprint radius is z * tan(alpha / 2)."""
        return math.tan(math.radians(self.fov_deg) / 2.0)

    @cached_property
    def burst_leave_prob(self) -> float:
        """Per-step probability that a dropout burst ends (geometric, mean in steps)."""
        return min(1.0, self.dt / self.dropout_burst_mean)
