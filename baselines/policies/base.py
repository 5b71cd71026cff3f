"""Common machinery of the classical controllers: configuration, batching, SB3's ``predict``.

Every controller is built from the env it will act in (single or vector env, wrapped or not, an
SB3 ``VecEnv``, or a :class:`~uav_chase_env.config.ChaseConfig`) and reads only the public
configuration from it (``dt``, delay, time constants, FOV, limits); at run time it sees the
observation alone. It works in the chaser-centred frame of the observation: it computes a
waypoint relative to the chaser's current planar position and turns it into an action with the
env's own mapping, :func:`uav_chase_env.core.chaser.waypoint_to_action` with ``origin = (0, 0)``.

Interface (the same as Stable-Baselines3's, so evaluation treats classical and learned policies
alike): ``predict(obs, state=None, episode_start=None, deterministic=True) -> (action, state)``
for a single observation ``(D,)`` or a batch ``(N, D)``. Internally everything is batch-first.
Per-env estimator state lives in the controller and is reset where ``episode_start[i]`` is True;
``episode_start=None`` means "episode start" on the first call after construction or
:meth:`ChasePolicy.reset` (or when the batch size changes) and "continuing" afterwards. The
returned ``state`` is passed through unchanged (``None`` for these controllers, like SB3's
non-recurrent policies). After each call ``last_prediction`` holds the ``(N, 2)`` estimated
current prey position relative to the chaser (what a renderer may draw).

Gimbal. When the env's action space has shape ``(5,)`` (or its configuration says
``camera="gimbal"``), actions get two more entries: the gimbal's pointing set point, a ground
offset from the point beneath the chaser scaled by ``max_offset`` like the waypoint, aimed at
``last_prediction`` and clipped to [-1, 1] (:func:`pointing_action`). Entries 0-2 are the same
as on a ``(3,)`` space, and a ``(3,)`` space (a body-fixed camera) gets exactly the 3-entry
action it always got: a body camera cannot be pointed, so the policies ignore it.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import chaser, observation, params


def config_of(env: Any) -> ChaseConfig:
    """The :class:`ChaseConfig` of ``env``.

    Accepts a ``ChaseConfig``, a single or vector uav_chase_env environment (wrapped or not, via
    ``env.unwrapped.config``) or a Stable-Baselines3 ``VecEnv`` of them (via ``get_attr``).

    Raises:
        ValueError: if no chase configuration can be found.
    """
    if isinstance(env, ChaseConfig):
        return env
    cfg = getattr(getattr(env, "unwrapped", None), "config", None)
    if not isinstance(cfg, ChaseConfig) and hasattr(env, "get_attr"):
        try:
            cfg = env.get_attr("config", indices=[0])[0]
        except Exception:  # noqa: BLE001 - any failure means "not a chase env"
            cfg = None
    if not isinstance(cfg, ChaseConfig):
        raise ValueError(
            f"cannot build a controller from {type(env).__name__}: expected a uav_chase_env "
            "environment (single or vector, wrapped or not) or a ChaseConfig"
        )
    return cfg


#: Action sizes the controllers can emit: the waypoint, or the waypoint and the gimbal set point.
WAYPOINT_ACTION, GIMBAL_ACTION = 3, 5


def action_size(env: Any, cfg: ChaseConfig) -> int:
    """Number of action entries the controllers emit for ``env``: 3, or 5 with a gimbal.

    5 when ``cfg.camera == "gimbal"`` or the env's (single) action space has shape ``(5,)``;
    3 when it has shape ``(3,)`` or there is no action space to read (a bare ``ChaseConfig``).

    Raises:
        ValueError: if the action space has another shape.
    """
    if getattr(cfg, "camera", None) == "gimbal":
        return GIMBAL_ACTION
    space = getattr(env, "single_action_space", None)  # a vector env's is per sub-env
    if space is None:
        space = getattr(env, "action_space", None)
    shape = getattr(space, "shape", None)
    if not shape:
        return WAYPOINT_ACTION
    if len(shape) != 1 or shape[0] not in (WAYPOINT_ACTION, GIMBAL_ACTION):
        raise ValueError(
            f"unsupported action space of shape {tuple(shape)}: the classical controllers emit "
            "(3,) waypoint actions or (5,) waypoint + gimbal actions"
        )
    return int(shape[0])


def pointing_action(target: np.ndarray, max_offset: float) -> np.ndarray:
    """Gimbal entries ``(N, 2)`` in [-1, 1] aiming at ``target`` ``(N, 2)``, a planar offset [m]
    from the point beneath the chaser (the env scales them by ``max_offset`` like the waypoint)."""
    return np.clip(target / max_offset, -1.0, 1.0)


def require_fixed_wing(cfg: ChaseConfig, name: str) -> None:
    """``ValueError`` unless ``cfg`` has a minimum airspeed (the loitering controllers need one).

    Args:
        cfg: the env configuration.
        name: the controller's name, for the message.
    """
    if cfg.speed_min <= 0:
        raise ValueError(
            f"the {name} policy needs a fixed-wing airframe (speed_min > 0); "
            f"this env has airframe={cfg.airframe!r}, speed_min={cfg.speed_min}"
        )


def covering_altitude(cfg: ChaseConfig, reach: Any) -> Any:
    """The altitude [m] whose footprint radius ``z tan(alpha/2)`` is ``reach`` [m] (a number or
    an array), clipped to the altitude band."""
    return np.clip(reach / cfg.tan_half_fov, cfg.alt_min, cfg.alt_max)


def check_number(name: str, value: Any, low: float = 0.0, strict: bool = False) -> float:
    """``value`` as a float, or ``ValueError`` naming ``name`` if it is not a finite number
    ``>= low`` (``> low`` when ``strict``)."""
    ok = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, bool)
    v = float(value) if ok else float("nan")
    if not np.isfinite(v) or v < low or (strict and v == low):
        raise ValueError(
            f"invalid {name}={value!r}: must be a finite number {'>' if strict else '>='} {low:g}"
        )
    return v


def own_velocity(obs: np.ndarray) -> np.ndarray:
    """The chaser's planar velocity ``(N, 2)`` [m/s] from observations ``(N, D)``."""
    return obs[:, observation.VEL : observation.VEL + 2]


def own_altitude(obs: np.ndarray) -> np.ndarray:
    """The chaser's altitude ``(N,)`` [m] from observations ``(N, D)``."""
    return obs[:, observation.ALT]


def chaser_displacement(
    prev_obs: np.ndarray, obs: np.ndarray, history_len: int, dt: float, pos_bound: float
) -> np.ndarray:
    """Planar chaser displacement ``(N, 2)`` between two consecutive observations.

    Slot ``i`` of the previous observation is slot ``i + 1`` of the current one (the same
    delivered measurement), and both are measured prey positions minus the chaser position of
    their time, so their difference is the chaser's displacement exactly (wind included). Where
    no measurement is valid in both, fall back to dead reckoning ``T v_chaser(previous)``.
    """
    a = observation.slot_view(prev_obs, history_len)[:, :-1]
    b = observation.slot_view(obs, history_len)[:, 1:]
    lim = 0.999 * pos_bound  # clipped relative positions do not tell the displacement
    valid, rel = observation.MEAS_VALID, slice(observation.REL_X, observation.REL_Y + 1)
    both = (
        (a[..., valid] > 0.5) & (b[..., valid] > 0.5)
        & (np.abs(a[..., rel]) < lim).all(-1) & (np.abs(b[..., rel]) < lim).all(-1)
    )
    cnt = both.sum(axis=1)
    diff = np.where(both[..., None], a[..., rel] - b[..., rel], 0.0).sum(axis=1)
    dead = dt * own_velocity(prev_obs)
    return np.where((cnt > 0)[:, None], diff / np.maximum(cnt, 1)[:, None], dead)


def tracking_waypoint(
    pos: np.ndarray, vel: np.ndarray, acc: np.ndarray, tau_x: float, tau_v: float
) -> np.ndarray:
    """The corrected tracking law (7): ``x_ref = x_p + tau_x v_p + tau_x tau_v a_p``.

    Derivation. With ``dx = x_c - x_p``, ``dv = v_c - v_p``, subtract eq. (1) from eq. (2) and
    substitute ``x_c = dx + x_p``, ``v_c = dv + v_p``:

        dv(k+1) = -(T/(tau_x tau_v)) dx + (1 - T/tau_v) dv
                  - (T/(tau_x tau_v)) x_p - (T/tau_v) v_p - T a_p + (T/(tau_x tau_v)) x_ref,

    which is the paper's eq. (6). The prey terms cancel iff
    ``(T/(tau_x tau_v)) x_ref = (T/(tau_x tau_v)) x_p + (T/tau_v) v_p + T a_p``, i.e. iff
    ``x_ref = x_p + tau_x v_p + tau_x tau_v a_p``. Substituting it into (6) leaves
    ``dx(k+1) = dx + T dv``, ``dv(k+1) = -(T/(tau_x tau_v)) dx + (1 - T/tau_v) dv``: exponential
    tracking (``docs/model.md``, "Tracking law (7), derived" and "Closed-loop error and its
    eigenvalues"). The printed (7) keeps the coefficients of (6) on ``x_p`` and ``v_p`` and does
    not cancel them; this is the derived law.
    """
    return pos + tau_x * vel + (tau_x * tau_v) * acc


class ChasePolicy:
    """Base class: SB3-style ``predict`` over a batch-first control step.

    Subclasses implement :meth:`_start` (reset the per-env state of the sub-envs ``idx``) and
    :meth:`_control` (return the relative waypoints ``(N, 3)`` and the prediction ``(N, 2)``).

    Args:
        env: the env the controller will act in (or its ``ChaseConfig``), see :func:`config_of`.

    Attributes:
        config: the env's configuration.
        action_dim: entries per action, 3 (waypoint) or 5 (waypoint + gimbal set point), see
            :func:`action_size`.
        last_prediction: ``(N, 2)`` estimated current prey position relative to the chaser after
            the last ``predict`` (``None`` before the first call).
        last_estimate: dict of the last estimate of the prey now, ``pos`` (relative to the
            chaser), ``vel``, ``acc``, each ``(N, 2)``, for controllers that estimate them
            (``None`` otherwise or before the first call).
    """

    #: Name used in tables and JSON.
    name = "base"

    def __init__(self, env: Any) -> None:
        cfg = config_of(env)
        self.config = cfg
        self.dt = cfg.dt
        self.history_len = cfg.history_len
        self.obs_dim = observation.obs_size(cfg.history_len, cfg.camera)
        self.cp = params.from_config(cfg)
        self.action_dim = action_size(env, cfg)
        self.last_prediction: np.ndarray | None = None
        self.last_estimate: dict[str, np.ndarray] | None = None
        self.n_envs: int | None = None
        self._fresh = True
        self._prev_obs: np.ndarray | None = None

    # ------------------------------------------------------------------ public API
    def reset(self, n_envs: int | None = None) -> None:
        """Forget all per-env state; the next ``predict`` starts new episodes everywhere.

        Args:
            n_envs: batch size to prepare for (default: keep the current one, if any).
        """
        if n_envs is not None:
            if isinstance(n_envs, bool) or not isinstance(n_envs, (int, np.integer)) or n_envs < 1:
                raise ValueError(f"invalid n_envs={n_envs!r}: must be an integer >= 1")
            self.n_envs = int(n_envs)
            self._allocate(self.n_envs)
        self._fresh = True
        self._prev_obs = None
        self.last_prediction = None
        self.last_estimate = None

    def predict(
        self,
        observation: Any,
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[np.ndarray, Any]:
        """Actions for one observation ``(D,)`` or a batch ``(N, D)`` (SB3's signature).

        Args:
            observation: observation(s) of the env the controller was built for.
            state: passed through (these controllers keep their state internally).
            episode_start: ``(N,)`` flags, True where a new episode starts with this
                observation; ``None`` = start on the first call after construction/``reset``.
            deterministic: ignored (the controllers are deterministic).

        Returns:
            ``(action, state)``: action ``(A,)`` or ``(N, A)`` float32 in [-1, 1], ``A`` =
            :attr:`action_dim` (3, or 5 with the gimbal's set point at the prediction).

        Raises:
            ValueError: on an observation of the wrong size or with non-finite values, or
                ``episode_start`` of the wrong length.
        """
        obs = np.asarray(observation, dtype=np.float64)
        single = obs.ndim == 1
        if single:
            obs = obs[None]
        if obs.ndim != 2 or obs.shape[1] != self.obs_dim:
            raise ValueError(
                f"observation has shape {np.shape(observation)}, expected ({self.obs_dim},) or "
                f"(N, {self.obs_dim}) for history_len={self.history_len}"
            )
        if not np.isfinite(obs).all():
            raise ValueError("observation contains NaN or inf")
        n = obs.shape[0]
        if self.n_envs != n:
            self.reset(n)
        if episode_start is None:
            start = np.full(n, self._fresh)
        else:
            start = np.asarray(episode_start, dtype=bool).reshape(-1)
            if start.shape != (n,):
                raise ValueError(f"episode_start has {start.size} entries for {n} observations")
            start = start | self._fresh
        prev = self._prev_obs
        if prev is None:
            start = np.ones(n, dtype=bool)
            shift = np.zeros((n, 2))
        else:
            shift = chaser_displacement(prev, obs, self.history_len, self.dt, self.config.obs_pos_bound)
            shift[start] = 0.0
        idx = np.flatnonzero(start)
        if idx.size:
            self._start(idx, obs[idx])
        wp, pred = self._control(obs, start, shift)
        self._fresh = False
        self._prev_obs = obs.copy()
        self.last_prediction = pred
        action = chaser.waypoint_to_action(wp, np.zeros((n, 2)), self.cp)
        if self.action_dim == GIMBAL_ACTION:
            action = np.concatenate([action, pointing_action(pred, self.cp.max_offset)], axis=1)
        action = action.astype(np.float32)
        return (action[0] if single else action), state

    # ------------------------------------------------------------------ subclass hooks
    def _allocate(self, n: int) -> None:
        """Allocate per-env state arrays for ``n`` envs."""
        raise NotImplementedError

    def _start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        """Reset the state of sub-envs ``idx`` whose first observations are ``obs``."""
        raise NotImplementedError

    def _control(
        self, obs: np.ndarray, start: np.ndarray, shift: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Waypoints ``(N, 3)`` relative to the chaser (planar) / absolute (altitude), and the
        estimated current prey position ``(N, 2)`` relative to the chaser.

        Args:
            obs: ``(N, D)`` observations (float64).
            start: ``(N,)`` True where this observation starts an episode.
            shift: ``(N, 2)`` chaser planar displacement since the previous call (0 at starts).
        """
        raise NotImplementedError

    def __repr__(self) -> str:
        return f"{type(self).__name__}(airframe={self.config.airframe!r}, dt={self.dt})"


class AltitudeLaw:
    """The paper's altitude law, eqs. (11)-(12), integrated per env.

    Gradient descent on ``J = 2 |dx|^2 / (z^2 tan^2(alpha/2))`` gives
    ``dz/dt = gamma 4 |dx|^2 / (z^3 tan^2(alpha/2))``; ``dx`` is the controller's ESTIMATED
    planar error (it never knows the truth) and ``z`` the measured altitude (observation entry 3).
    The set point starts at the altitude observed at the episode start and integrates
    ``z_ref += T dz/dt`` each step (including the first), clipped to the altitude band. The rate
    is never negative, so the law never commands a descent (the paper: chases are short).

    Args:
        cfg: the env configuration (``fov_deg``, ``dt``, band).
        gamma: the gain [m^2/s] (paper: 1; with |dx| in m and z in m, dz/dt is in m/s).
    """

    def __init__(self, cfg: ChaseConfig, gamma: float = 1.0) -> None:
        self.gamma = check_number("gamma", gamma)
        self.dt = cfg.dt
        self.tan_sq = cfg.tan_half_fov**2
        self.lo, self.hi = cfg.alt_min, cfg.alt_max
        self.z_ref = np.zeros(0)

    def allocate(self, n: int) -> None:
        self.z_ref = np.zeros(n)

    def start(self, idx: np.ndarray, altitude: np.ndarray) -> None:
        self.z_ref[idx] = np.clip(altitude, self.lo, self.hi)

    def rate(self, dx: np.ndarray, z: np.ndarray) -> np.ndarray:
        """``dz/dt`` of eq. (12) for planar errors ``dx`` ``(N, 2)`` at altitudes ``z`` ``(N,)``."""
        d2 = np.einsum("nd,nd->n", dx, dx)
        return self.gamma * 4.0 * d2 / (np.maximum(z, 1e-6) ** 3 * self.tan_sq)

    def step(self, dx: np.ndarray, z: np.ndarray) -> np.ndarray:
        """Advance the set points one step and return them ``(N,)``."""
        self.z_ref = np.minimum(self.z_ref + self.dt * self.rate(dx, z), self.hi)
        return self.z_ref.copy()
