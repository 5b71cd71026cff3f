"""The native batched vector env: all sub-envs stepped by the same functions as the single env."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import chaser, observation, reward, rng, sim
from uav_chase_env.envs import arguments


class UAVChaseVectorEnv(VectorEnv):
    """``num_envs`` chases stepped together with batched NumPy (``uav_chase_env.core.sim``).

    Sub-env ``i`` reproduces a single :class:`~uav_chase_env.envs.UAVChaseEnv` seeded with
    ``seed + i`` (or ``seed[i]`` when a list is given), episode after episode, across autoresets:
    each sub-env owns a Gymnasium-seeded generator that draws its base key, and an episode's
    randomness is a counter-based function of (base key, episode index), so resetting any subset
    of sub-envs is one batched call with no Python loop over them.

    Args:
        num_envs: number of sub-envs N.
        render_mode: ``None`` or ``"rgb_array"`` (:meth:`render`: a frame per sub-env).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` (Gymnasium's default: the step after an
            episode ends returns the reset observation with reward 0), ``SAME_STEP`` (the ending
            step returns the reset observation; the last one is in ``info["final_obs"]`` and the
            last info in ``info["final_info"]``) or ``DISABLED`` (reset with
            ``reset(options={"reset_mask": mask})``).
        max_episode_steps: truncate after this many steps (``gym.make_vec`` passes the
            registered 400); never beyond ``episode_seconds``.
        config: a :class:`ChaseConfig`; or the same keyword arguments as the single env.

    Spaces, ``info`` keys and cameras as in the single env (``camera="gimbal"``: actions
    ``(N, 5)``); ``buildings`` is ``(N, K, 5)``, sub-env ``i``'s boxes at ``[i]``.
    ``info`` holds the single env's keys as ``(N, ...)`` arrays (with Gymnasium's ``_key``
    masks, all True). ``reset(options={"prey_trajectory": track})`` replays ``track`` in the
    reset sub-envs and in their later autoresets, whatever the scenario. Arguments,
    options and actions are validated as in the single env (a config of the other airframe is refused; options
    must be a dict; actions must be real numbers).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int = 1,
        render_mode: str | None = None,
        autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
        max_episode_steps: int | None = None,
        config: ChaseConfig | None = None,
        airframe: str | None = None,
        **kwargs: Any,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"invalid num_envs={num_envs!r}: must be an integer >= 1")
        try:
            autoreset_mode = AutoresetMode(autoreset_mode)
        except ValueError:
            raise ValueError(
                f"invalid autoreset_mode={autoreset_mode!r}: one of {[m.value for m in AutoresetMode]}"
            ) from None
        if max_episode_steps is not None and (
            isinstance(max_episode_steps, bool) or not isinstance(max_episode_steps, (int, np.integer))
            or max_episode_steps < 1
        ):
            raise ValueError(f"invalid max_episode_steps={max_episode_steps!r}: must be an integer >= 1")
        config = arguments.build_config(config, airframe, kwargs)
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"invalid render_mode={render_mode!r}: must be 'rgb_array' or None")
        self.config = config
        self.num_envs = int(num_envs)
        self.render_mode = render_mode
        self.autoreset_mode = autoreset_mode
        self.metadata = dict(self.metadata, autoreset_mode=autoreset_mode,
                             render_fps=int(round(1.0 / config.dt)))
        self.max_episode_steps = max_episode_steps
        self._model = sim.Model(config)
        self._state = sim.ChaseState(self._model, self.num_envs)
        m = self._model
        self.single_observation_space = spaces.Box(m.obs_low, m.obs_high, dtype=np.float32)
        self.single_action_space = spaces.Box(-1.0, 1.0, shape=(m.act_dim,), dtype=np.float32)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._base_keys: np.ndarray | None = None
        self._episode = np.zeros(self.num_envs, dtype=np.uint64)
        # Each sub-env's replayed track (None: its scenario's route), kept for its autoresets.
        self._tracks: list[np.ndarray | None] = [config.prey_trajectory] * self.num_envs
        self._autoreset = np.zeros(self.num_envs, dtype=bool)
        self._ended = np.zeros(self.num_envs, dtype=bool)  # DISABLED: ended, not yet reset
        self._obs = np.empty((self.num_envs, m.obs_dim), dtype=np.float32)
        self._masks = np.ones(self.num_envs, dtype=bool)
        self._renderers: dict[int, Any] = {}  # sub-env -> its ChaseRenderer, made on first render
        self._started = False

    # ------------------------------------------------------------------ seeding
    def _seed(self, seed: int | list[int | None] | None) -> None:
        n = self.num_envs
        seeds = arguments.seed_list(seed, n) or [None] * n
        # One generator per sub-env, seeded as a single env's would be: sub-env i is a single
        # env reset with seeds[i]. Only on (re)seeding, never on the hot path.
        gens = [seeding.np_random(s)[0] for s in seeds]
        self._np_random, self._np_random_seed = seeding.np_random(seeds[0])
        self._base_keys = np.array([rng.base_key_from_generator(g) for g in gens], dtype=np.uint64)
        self._episode[:] = 0

    # ------------------------------------------------------------------ gym API
    def reset(self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None):
        given = isinstance(options, Mapping) and "prey_trajectory" in options  # (any mapping, as checked)
        # Without the option each reset sub-env keeps its own track (any one of them stands for
        # them in the check that the replay scenario has one).
        known = next((t for t in self._tracks if t is not None), None)
        options, track = arguments.reset_options(options, self.config, ("prey_trajectory", "reset_mask"),
                                                 known)
        mask = options.pop("reset_mask", None)
        if mask is not None:
            mask = np.asarray(mask)
            if mask.shape != (self.num_envs,) or mask.dtype != bool:
                raise ValueError(f"reset_mask must be a bool array of shape ({self.num_envs},)")
            if seed is not None:
                raise ValueError("reset_mask cannot be combined with a seed")
            if not self._started:
                raise ValueError("the first reset must reset all sub-envs (no reset_mask)")
            idx = np.flatnonzero(mask)
        else:
            idx = np.arange(self.num_envs)
        if seed is not None or self._base_keys is None:
            self._seed(seed)
        else:
            self._episode[idx] += np.uint64(1)
        if given:
            for i in idx.tolist():
                self._tracks[i] = track
        self._reset_subset(idx)
        self._autoreset[idx] = False
        self._ended[idx] = False
        self._started = True
        sim.observe(self._state, self._model, out=self._obs)
        info = self._add_masks(sim.reset_info(self._state, self._model))
        return self._obs.copy(), info

    def _reset_subset(self, idx: np.ndarray) -> None:
        """New episodes for sub-envs ``idx``, each with its own track (one reset per track)."""
        keys = rng.episode_keys(self._base_keys[idx], self._episode[idx])
        groups: dict[int, list[int]] = {}
        for pos, i in enumerate(idx.tolist()):
            groups.setdefault(id(self._tracks[i]), []).append(pos)
        for positions in groups.values():
            sub = idx[positions]
            sim.reset(self._state, self._model, sub, keys[positions], self._tracks[int(sub[0])])
        if self.max_episode_steps is not None:
            self._state.ep_len[idx] = np.minimum(self._state.ep_len[idx], self.max_episode_steps)
        self._reset_renderers(idx)

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        a = sim.check_action(actions, self.num_envs, batched=True, compiled=self._model.numba,
                             dim=self._model.act_dim)
        st, m = self._state, self._model
        if self.autoreset_mode == AutoresetMode.DISABLED and self._ended.any():
            bad = np.flatnonzero(self._ended).tolist()
            raise RuntimeError(f"sub-envs {bad} have ended (terminated or truncated): reset them first "
                               "(reset(options={'reset_mask': mask}))")
        mode = self.autoreset_mode
        if m.numba and mode == AutoresetMode.NEXT_STEP:
            # The step and the resets of the sub-envs that ended last step, in the compiled driver.
            pending = self._autoreset
            rew, term, trunc, info, self._autoreset = sim.step_autoreset(
                st, m, a, pending, self._base_keys, self._episode)
            self._reset_renderers(pending)
            return sim.observe(st, m), rew, term, trunc, self._add_masks(info)
        if m.numba and mode == AutoresetMode.SAME_STEP:
            return self._step_same_compiled(a)
        rew, term, trunc, info = sim.step(st, m, a)
        if not m.numba:  # the reference's info arrays alias the state: copy before editing
            info = _copy_info(info)
        if mode == AutoresetMode.NEXT_STEP:
            pending = self._autoreset
            if pending.any():
                idx = np.flatnonzero(pending)
                self._episode[idx] += np.uint64(1)
                self._reset_subset(idx)
                _overwrite(info, sim.reset_info(st, m, idx), idx)
                rew[idx] = 0.0
                term[idx] = False
                trunc[idx] = False
            self._autoreset = term | trunc
            obs = sim.observe(st, m)
            info = self._add_masks(info)
        elif mode == AutoresetMode.SAME_STEP:
            done = term | trunc
            obs = sim.observe(st, m)
            if done.any():
                idx = np.flatnonzero(done)
                final_obs = np.full(self.num_envs, None, dtype=object)
                for i in idx:  # object array of the finished sub-envs' last observations
                    final_obs[i] = obs[i].copy()
                final_info = self._add_masks(_copy_info(info), done.copy())
                self._episode[idx] += np.uint64(1)
                self._reset_subset(idx)
                _overwrite(info, sim.reset_info(st, m, idx), idx)
                obs[idx] = sim.observe(st, m, out=self._obs)[idx]
                info = self._add_masks(info)
                info["final_obs"], info["_final_obs"] = final_obs, done.copy()
                info["final_info"], info["_final_info"] = final_info, done.copy()
            else:
                info = self._add_masks(info)
        else:  # DISABLED: the sub-envs that ended wait for a reset
            self._ended |= term | trunc
            obs = sim.observe(st, m)
            info = self._add_masks(info)
        return obs, rew, term, trunc, info

    def same_step_blocks(self, actions) -> tuple[np.ndarray, ...]:
        """A ``SAME_STEP`` step of the compiled backend as arrays, without the info dicts (what
        :meth:`step` returns is built from these; the SB3 adapter reads them directly).

        Returns:
            ``(obs, reward, terminated, truncated, fout, bout, ffin, bfin, final_obs)``: the
            observations (the reset ones for the sub-envs that ended), the step's reward and
            flags (as :meth:`step` returns them), the info blocks (``core.observation.F`` /
            ``B`` columns; the reset info in the ended sub-envs' rows), the step's own blocks
            (every sub-env's info of the step) and the ended sub-envs' last observations (in
            their rows; the other rows undefined).
        """
        if not self._started:
            raise RuntimeError("call reset() before step()")
        m = self._model
        if not (m.numba and self.autoreset_mode == AutoresetMode.SAME_STEP):
            raise ValueError("same_step_blocks needs backend='numba' and autoreset_mode=SAME_STEP")
        return self._same_blocks(sim.check_action(actions, self.num_envs, batched=True, compiled=True,
                                                  dim=m.act_dim))

    def _same_blocks(self, a: np.ndarray) -> tuple[np.ndarray, ...]:
        """:meth:`same_step_blocks` of checked actions ``a``."""
        st, m = self._state, self._model
        fout, bout, done, ffin, bfin, final_obs = sim.step_same_step(
            st, m, a, self._base_keys, self._episode)
        self._reset_renderers(done)
        F, B = observation.F, observation.B
        return (sim.observe(st, m), ffin[:, F["reward"]], bfin[:, B["terminated"]], bfin[:, B["truncated"]],
                fout, bout, ffin, bfin, final_obs)

    def _step_same_compiled(self, a: np.ndarray):
        """:meth:`step` in ``SAME_STEP`` on the compiled backend (checked actions ``a``): the
        compiled driver steps every sub-env and resets those that ended."""
        obs, rew, term, trunc, fout, bout, ffin, bfin, final_obs = self._same_blocks(a)
        done = term | trunc
        info = self._add_masks(observation.info_dict(fout, bout, reward.TERMS))
        if done.any():
            ended = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(done).tolist():
                ended[i] = final_obs[i]
            info["final_obs"], info["_final_obs"] = ended, done.copy()
            info["final_info"] = self._add_masks(observation.info_dict(ffin, bfin, reward.TERMS), done.copy())
            info["_final_info"] = done.copy()
        return obs, rew, term, trunc, info

    def _add_masks(self, info: dict[str, Any], masks: np.ndarray | None = None) -> dict[str, Any]:
        """Gymnasium's ``_key`` masks, added in place: ``masks`` (every sub-env has every key by
        default; a ``final_info`` has its keys where an episode ended, as Gymnasium's vector envs
        mark them)."""
        masks = self._masks if masks is None else masks
        terms = info["reward_terms"]
        info.update([("_" + key, masks) for key in info])
        terms.update([("_" + key, masks) for key in terms])
        return info

    # ------------------------------------------------------------------ waypoints
    def action_to_waypoint(self, actions) -> np.ndarray:
        """World waypoints ``(N, 3)`` that ``actions`` ``(N, 3)`` command now."""
        a = sim.check_action(actions, self.num_envs, batched=True, dim=self._model.act_dim)
        return chaser.action_to_waypoint(a[:, :3], self._state.chaser_pos[:, :2], self._model.params)

    def waypoint_to_action(self, waypoints, origin=None) -> np.ndarray:
        """Actions ``(N, 3)`` float32 commanding world waypoints ``(N, 3)`` (see the single env)."""
        wp = np.asarray(waypoints, dtype=np.float64)
        if wp.shape != (self.num_envs, 3) or not np.isfinite(wp).all():
            raise ValueError(f"waypoints must be a finite ({self.num_envs}, 3) array, got {wp.shape}")
        n = self.num_envs
        o = self._state.chaser_pos[:, :2] if origin is None else arguments.waypoint_origin(origin, n)
        return chaser.waypoint_to_action(wp, o, self._model.params).astype(np.float32)

    @property
    def backend(self) -> str:
        """The path that steps this vector env: ``"numba"`` (compiled) or ``"numpy"``
        (``config.backend`` resolved, see ``uav_chase_env.backends``)."""
        return self._model.backend

    @property
    def model(self) -> sim.Model:
        return self._model

    @property
    def buildings(self) -> np.ndarray:
        """The sub-envs' buildings ``(N, K, 5)`` ``[x_min, y_min, x_max, y_max, height]`` [m]."""
        from uav_chase_env.core.buildings import boxes

        return boxes(self._model.footprints, self._state.heights)

    @property
    def state(self) -> sim.ChaseState:
        return self._state

    def render(self) -> tuple[np.ndarray, ...] | None:
        """A frame per sub-env (``rgb_array``: a tuple of ``num_envs`` ``(H, W, 3)`` uint8 frames,
        as Gymnasium's vector envs return them), each sub-env drawn as the single env draws it.

        An optional attribute ``policy_prediction`` is drawn as in the single env: ``(N, 2)``
        chaser-relative predicted prey positions, one per sub-env, or any other shape the single
        env takes (``(2,)``, ``(k, 2)``), drawn for sub-env 0.
        """
        if self.render_mode is None:
            return None
        if not self._started:
            raise RuntimeError("call reset() before render()")
        obs = sim.observe(self._state, self._model)
        pred = getattr(self, "policy_prediction", None)
        preds: list = [None] * self.num_envs
        if pred is not None:
            pred = np.asarray(pred, dtype=np.float64)
            if pred.shape == (self.num_envs, 2):
                preds = list(pred)
            else:
                preds[0] = pred
        return tuple(self._render_one(i, obs[i], preds[i]) for i in range(self.num_envs))

    def _render_one(self, i: int, obs: np.ndarray, pred: np.ndarray | None) -> np.ndarray:
        """Sub-env ``i``'s frame (``obs``: its observation; ``pred``: its prediction or None)."""
        from uav_chase_env.rendering.frame import state_frame

        renderer = self._renderers.get(i)
        if renderer is None:
            from uav_chase_env.rendering import ChaseRenderer

            renderer = self._renderers[i] = ChaseRenderer(self.config, self.render_mode)
        return renderer.render(state_frame(self._state, self._model, i, obs, pred))

    def _reset_renderers(self, which: np.ndarray) -> None:
        """Forget the trails of the sub-envs ``which`` marks (a bool mask, or indices): their
        episodes start again. Nothing to do before the first frame."""
        if not self._renderers:
            return
        for i in np.flatnonzero(which) if which.dtype == bool else which:
            renderer = self._renderers.get(int(i))
            if renderer is not None:
                renderer.reset()

    def close_extras(self, **kwargs: Any) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers = {}

    def __getstate__(self) -> dict[str, Any]:
        d = self.__dict__.copy()
        d["_renderers"] = {}
        return d


def _copy_info(info: dict[str, Any]) -> dict[str, Any]:
    out = {k: (v.copy() if isinstance(v, np.ndarray) else v) for k, v in info.items() if k != "reward_terms"}
    out["reward_terms"] = {k: v.copy() for k, v in info["reward_terms"].items()}
    return out


def _overwrite(info: dict[str, Any], part: dict[str, Any], idx: np.ndarray) -> None:
    """Write the reset info of sub-envs ``idx`` into the batch info, in place (its arrays are
    this step's own: copies of the reference's, or the compiled backend's fresh blocks)."""
    for k, v in part.items():
        if k == "reward_terms":
            for name, arr in v.items():
                info["reward_terms"][name][idx] = arr
        else:
            info[k][idx] = v
