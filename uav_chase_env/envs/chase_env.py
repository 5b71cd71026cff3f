"""The single chase environment (a thin shell over ``uav_chase_env.core.sim`` with N = 1)."""

from __future__ import annotations

import copy
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import chaser, observation, rng, sim
from uav_chase_env.envs import arguments


class UAVChaseEnv(gym.Env):
    r"""A UAV tracks a ground vehicle from delayed, noisy measurements (Ariyur & Fregene, ACC 2008).

    ## Description

    A chaser (hover-capable rotary wing, or fixed wing with a minimum airspeed) carries a
    camera with full cone angle alpha: by default the paper's nadir camera, which sees the
    ground disc of radius ``z tan(alpha/2)``; ``camera="body"`` fixes it to the airframe,
    ``camera="gimbal"`` makes it steerable, and ``occlusion=True`` puts buildings that hide the
    prey in the road grid (docs/cameras.md).
    The prey (ground vehicle, eq. (1)) drives a scenario: by default a random route over a
    MOUT-like road grid, always accelerating or braking at 3 m/s^2, 25 m/s top speed, 7.5 m/s
    through turns. The chaser only receives the prey's position and velocity as they were
    ``delay`` seconds ago, with Gaussian noise (eq. (8)), and its only command is a waypoint
    for its closed inner loop (eq. (2) for the hover chaser; a coordinated-turn autopilot for the
    fixed wing, see ``uav_chase_env.core.chaser``). Keep the prey in view.

    ## Action space

    ``Box(-1, 1, (3,), float32)``, a waypoint:

    | index | meaning | mapping |
    |---|---|---|
    | 0 | planar x offset from the chaser's current position | ``max_offset * a[0]`` m (default 50 m) |
    | 1 | planar y offset | ``max_offset * a[1]`` m |
    | 2 | altitude set point | ``alt_min + (a[2] + 1) / 2 * (alt_max - alt_min)`` m |

    With ``camera="gimbal"`` the action is ``Box(-1, 1, (5,))``: entries 3-4 are the gimbal's
    pointing set point, a ground offset ``max_offset * a[3:5]`` m from the point beneath the
    chaser, which the gimbal turns toward within ``gimbal_tilt_max`` and ``gimbal_rate_max``.

    Finite out-of-range actions are clipped to [-1, 1]; NaN, inf, a wrong shape or a dtype that
    is not real numbers (bool, complex, strings, objects) raise ``ValueError`` before any state
    changes. ``env.unwrapped.waypoint_to_action(wp)`` and
    ``env.unwrapped.action_to_waypoint(a)`` convert between actions and world waypoints.

    ## Observation space

    Flat ``Box(float32)`` of size ``8 + 6 H + C`` (H = ``history_len``, default 8 -> 56; C the
    camera's entries: 0 nadir, 3 body, 4 gimbal), finite bounds, translation invariant:

    | index | name | meaning | unit |
    |---|---|---|---|
    | 0-2 | chaser_vel | chaser velocity | m/s |
    | 3 | altitude | chaser altitude | m |
    | 4-6 | last_action | the previous action | - |
    | 7 | time_since_valid | age of the newest valid measurement (capped) | s |
    | 8+6i, 9+6i | meas_rel_x/y[i] | measured prey position minus chaser position | m |
    | 10+6i, 11+6i | meas_vx/vy[i] | measured prey velocity | m/s |
    | 12+6i | meas_valid[i] | 1 if slot i holds a measurement | - |
    | 13+6i | meas_age[i] | time since slot i was captured | s |
    | E..E+2 | camera_dir_x/y/z (``camera="body"``) | world-frame unit boresight | - |
    | E, E+1 | gimbal_pan, gimbal_tilt (gimbal) | azimuth from +x, angle from nadir | rad |
    | E+2, E+3 | gimbal_pan_rate, gimbal_tilt_rate (gimbal) | rates over the last step | rad/s |

    ``E = 8 + 6 H``; ``uav_chase_env.core.observation.obs_names`` lists the entries.

    Slot ``i`` is the measurement delivered ``i`` steps ago (newest first). A missing one
    (dropout, FOV-gated miss) has valid = 0 and zero values, never NaN. The history is enough to
    run the paper's FIR predictor, so classical and learned policies see the same information.
    Ground truth is never in the observation, only in ``info``.

    ## Rewards

    ``sum_k w_k term_k`` over named terms reported raw in ``info["reward_terms"]``: ``in_view``
    (1 if the prey is visible: in the camera's cone and, with buildings, in line of sight),
    ``fov_cost`` (the paper's J = 2 (d/r)^2, capped at
    4, negated), ``altitude`` (-(z - alt_min)/(alt_max - alt_min)) and ``smoothness``
    (-|a_k - a_{k-1}|^2 / 12). Default weights 1, 0.25, 0.1, 0.05 (``reward_weights=``); the
    reasons are in ``uav_chase_env.config``.

    ## Starting state

    The prey starts its route (the first ``n_preroll`` samples already driven so the first
    observation holds ``H`` measurements); the chaser starts above it at ``alt_start`` (30 m)
    with its velocity, optionally offset (``init_offset``, ``init_heading_range``,
    ``init_speed_range``).

    ## Episode end

    Terminated when the prey has not been visible for ``lost_time`` (3 s). Truncated at
    ``episode_seconds`` (40 s; registered ``max_episode_steps=400`` at dt = 0.1 s: pass
    ``max_episode_steps`` to ``gym.make`` too if you change ``dt`` or the horizon) or at the end
    of a replayed track.

    ## Info (every step)

    ``chaser_pos`` (3,), ``chaser_vel`` (3,), ``prey_pos`` (2,), ``prey_vel`` (2,), ``in_fov``
    (bool: inside the camera's cone), ``fov_radius`` and ``distance`` [m] (the footprint
    radius and the planar distance; for a tilted camera the cone's radius at the prey's depth
    and the prey's distance from the boresight axis), ``measurement_valid`` (bool),
    ``reward_terms`` (dict), ``waypoint`` (3,), ``time`` [s], ``camera_dir`` (3,) (world-frame
    unit boresight), ``line_of_sight_clear`` (bool: no building between camera and prey),
    ``visible`` (bool: ``in_fov`` and the line of sight clear). ``env.unwrapped.buildings``
    is the episode's ``(K, 5)`` boxes ``[x_min, y_min, x_max, y_max, height]``.

    ## Arguments

    ``gym.make("uav_chase_env/HoverChase-v0", **kwargs)``: every field of
    :class:`uav_chase_env.config.ChaseConfig` (``dt``, ``delay``, ``pos_noise_var``,
    ``vel_noise_var``, ``scenario``, ``scenario_options``, ``dropout_prob``, ``fov_gated``, ...)
    or ``config=ChaseConfig(...)``; ``render_mode`` in ``{None, "rgb_array", "human"}``. Unknown
    keys and invalid values raise ``ValueError`` naming the field. The id sets the airframe (its
    registered ``airframe`` keyword, which ``gym.make`` lets a caller override like any registered
    keyword); a ``config`` of the other airframe is refused (``ValueError``), never converted;
    build it with ``ChaseConfig.from_kwargs("fixed_wing", ...)`` for ``FixedWingChase-v0``. Limits that
    protect memory, checked before anything is allocated: at most
    ``uav_chase_env.config.EPISODE_STEPS_CAP`` steps per episode (``episode_seconds / dt``), as
    many steps of ``delay`` and of ``delay_jitter``, and a per-sub-env state of at most
    ``STATE_BYTES_CAP`` (``ChaseConfig.state_bytes``); see docs/limits.md.

    ``reset(options=...)`` takes a dict (or ``None``; anything else, and unknown keys, raise
    ``ValueError``) with ``prey_trajectory`` (a ``(K, 2)`` array or CSV path), which stays in
    force for later resets until another one is given, whatever the scenario (an explicit
    request for those resets). The field ``prey_trajectory`` instead needs
    ``scenario="replay"``: with any other scenario the config is refused, naming both fields,
    as the track would silently replace the scenario. A track whose consecutive samples imply
    a speed above ``replay_speed_max`` (default 60 m/s) is refused, naming the samples.

    ``backend="numba"`` (with the ``fast`` extra) steps the same model through compiled kernels
    (``uav_chase_env.core.numba_kernels``): same episodes up to floating-point rounding of a few
    transcendental functions, several times faster; ``threads=k`` lets a vector env of 256 or
    more sub-envs use k of Numba's threads (results do not depend on it).

    ## Version history

    * v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        render_mode: str | None = None,
        config: ChaseConfig | None = None,
        airframe: str | None = None,
        **kwargs: Any,
    ) -> None:
        config = arguments.build_config(config, airframe, kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(
                f"invalid render_mode={render_mode!r}: must be one of {self.metadata['render_modes']} or None"
            )
        self.config = config
        self.render_mode = render_mode
        self.metadata = dict(self.metadata, render_fps=int(round(1.0 / config.dt)))
        self._model = sim.Model(config)
        self._state = sim.ChaseState(self._model, 1)
        self._zero = np.zeros(1, dtype=np.int64)
        low, high = self._model.obs_low, self._model.obs_high
        self.observation_space = spaces.Box(low, high, dtype=np.float32)
        self.action_space = spaces.Box(-1.0, 1.0, shape=(self._model.act_dim,), dtype=np.float32)
        self._base_key: np.uint64 | None = None
        self._episode = 0
        self._track = config.prey_trajectory
        self._needs_reset = True
        self._renderer = None

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        # The seed rule of the vector env and the game (a NumPy integer too, never a bool), checked
        # with the options before anything changes.
        seed = arguments.check_seed(seed)
        _, track = arguments.reset_options(options, self.config, ("prey_trajectory",), self._track)
        super().reset(seed=seed)
        if seed is not None or self._base_key is None:
            self._base_key = rng.base_key_from_generator(self.np_random)
            self._episode = 0
        else:
            self._episode += 1
        self._track = track
        key = rng.episode_keys(np.array([self._base_key]), np.array([self._episode]))
        sim.reset(self._state, self._model, self._zero, key, track)
        self._needs_reset = False
        if self._renderer is not None:
            self._renderer.reset()
        info = observation.info_at(sim.reset_info(self._state, self._model), 0)
        obs = sim.observe(self._state, self._model)[0]
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action):
        if self._needs_reset:
            raise RuntimeError("the episode is over (or never started): call reset() before step()")
        a = sim.check_action_single(action, self._model.act_dim)
        rew, terminated, truncated, info = sim.step_single(self._state, self._model, a)
        self._needs_reset = terminated or truncated
        obs = sim.observe(self._state, self._model)[0]
        if self.render_mode == "human":
            self.render()
        return obs, rew, terminated, truncated, info

    def render(self):
        if self.render_mode is None:
            gym.logger.warn(
                "render() called without a render_mode; pass render_mode='rgb_array' or 'human'"
            )
            return None
        if self._base_key is None:
            raise gym.error.ResetNeeded("call reset() before render()")
        if self._renderer is None:
            from uav_chase_env.rendering import ChaseRenderer

            self._renderer = ChaseRenderer(self.config, self.render_mode)
            self._renderer.reset()
        return self._renderer.render(self._frame())

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    # ------------------------------------------------------------------ waypoints
    def action_to_waypoint(self, action) -> np.ndarray:
        """World waypoint ``(3,)`` [m] that ``action`` commands from the current state."""
        a = sim.check_action(action, 1, batched=False, dim=self._model.act_dim)
        return chaser.action_to_waypoint(a[:, :3], self._state.chaser_pos[:, :2], self._model.params)[0]

    def waypoint_to_action(self, waypoint_xyz, origin=None) -> np.ndarray:
        """Action ``(3,)`` float32 that commands world waypoint ``waypoint_xyz`` [m].

        Args:
            waypoint_xyz: ``(3,)`` world waypoint (x, y, altitude).
            origin: planar point the offset is measured from; defaults to the chaser's current
                position. Controllers working in the chaser-centred frame of the observation
                pass ``origin=(0, 0)`` with a relative waypoint.
        """
        wp = np.asarray(waypoint_xyz, dtype=np.float64)
        if wp.shape != (3,) or not np.isfinite(wp).all():
            raise ValueError(f"waypoint_xyz must be a finite (3,) array, got shape {wp.shape}")
        o = self._state.chaser_pos[:, :2] if origin is None else arguments.waypoint_origin(origin, 1)
        return chaser.waypoint_to_action(wp[None], o, self._model.params)[0].astype(np.float32)

    # ------------------------------------------------------------------ introspection
    @property
    def backend(self) -> str:
        """The path that steps this env: ``"numba"`` (compiled) or ``"numpy"``
        (``config.backend`` resolved, see ``uav_chase_env.backends``)."""
        return self._model.backend

    @property
    def model(self) -> sim.Model:
        """Derived constants (sizes, time constants) of this env's configuration."""
        return self._model

    @property
    def state(self) -> sim.ChaseState:
        """The (N = 1) simulator state; read-only use, for tools such as the renderer."""
        return self._state

    @property
    def buildings(self) -> np.ndarray:
        """The episode's buildings ``(K, 5)`` ``[x_min, y_min, x_max, y_max, height]`` [m] (K = 0
        without ``occlusion`` or outside the road grid)."""
        from uav_chase_env.core.buildings import boxes

        return boxes(self._model.footprints, self._state.heights[0])

    def prey_track(self) -> np.ndarray:
        """The prey's planar positions over this episode ``(K+1, 2)`` (ground truth)."""
        m = self._model
        return sim.full_track(self._state, m, 0)[m.P : m.P + int(self._state.ep_len[0]) + 1]

    def _frame(self) -> dict[str, Any]:
        """What a renderer needs to draw the current step (all positions in world metres).

        ``prediction`` is built from the optional attribute ``policy_prediction``: a caller
        (evaluator, enjoy script) may set it to the policy's predicted prey position(s)
        *relative to the chaser*, ``(2,)`` or ``(k, 2)``, or ``None``; it is drawn in world
        coordinates (chaser planar position added). Non-finite rows are dropped.
        """
        from uav_chase_env.rendering.frame import state_frame

        obs = sim.observe(self._state, self._model)[0]
        return state_frame(self._state, self._model, 0, obs, getattr(self, "policy_prediction", None))

    # ------------------------------------------------------------------ copying
    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_renderer"] = None  # the viewer (pygame surfaces, a window) is never pickled
        return d

    def __deepcopy__(self, memo):
        cls = self.__class__
        new = cls.__new__(cls)
        memo[id(self)] = new
        for k, v in self.__dict__.items():
            setattr(new, k, None if k == "_renderer" else copy.deepcopy(v, memo))
        return new
