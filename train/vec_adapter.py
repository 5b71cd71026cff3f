"""A thin Stable-Baselines3 ``VecEnv`` over the project's batched :class:`UAVChaseVectorEnv`.

SB3 does not accept a Gymnasium ``VectorEnv``; this adapter gives it the SB3 API while the
physics of all sub-envs stays one batched call. On the compiled backend that call is one kernel
that steps every sub-env and resets those that ended (``UAVChaseVectorEnv.same_step_blocks``),
and the adapter reads its arrays with no info dicts built. What SB3 needs per step is a list
of info dicts: ``terminal_observation`` and ``TimeLimit.truncated`` (to bootstrap truncated
episodes) for the sub-envs that ended, nothing for the others. Building that list is the only
O(N) Python in the step, so it carries only those keys plus the optional ``info_keys`` (the
evaluation env asks for ``in_fov`` and the normalised distance).

:func:`make_vec_env` builds the adapter (``kind="native"``) or, as the fallback, SB3's
``DummyVecEnv`` / ``SubprocVecEnv`` over single envs seeded the same way (sub-env ``i``:
``seed + i``). The native adapter can also split its sub-envs over several env settings
(``mix``), each its own batched vector env, for one policy robust to all of them.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv

import uav_chase_env  # noqa: F401  (registers the ids)
from train.common import importable_id, resolve_env_id
from uav_chase_env import MAX_EPISODE_STEPS
from uav_chase_env.core import observation, reward
from uav_chase_env.envs.vector_env import UAVChaseVectorEnv

VEC_KINDS = ("native", "dummy", "subproc")
#: Info entries the adapter can copy per sub-env; ``norm_distance`` is distance / fov_radius.
INFO_KEYS = ("in_fov", "distance", "fov_radius", "norm_distance")


class ChaseVecEnv(VecEnv):
    """SB3 ``VecEnv`` stepping a native :class:`UAVChaseVectorEnv` in ``SAME_STEP`` autoreset.

    Args:
        env_id: ``HoverChase-v0`` / ``FixedWingChase-v0`` (with or without the namespace).
        num_envs: number of sub-envs.
        env_kwargs: config fields passed to the env.
        info_keys: per-step info entries to copy into every sub-env's info dict (see
            ``INFO_KEYS``); empty for training (fastest).
        fixed_seeds: if given, every ``reset()`` reseeds the sub-envs with these seeds, so each
            evaluation replays exactly the same episodes.
        render_mode: ``None`` or ``"rgb_array"`` (``get_images``: a frame per sub-env; ``render``:
            SB3's tiling of them, as for ``DummyVecEnv``).

    Attributes:
        reset_infos: each sub-env's info from its last reset or autoreset, as ``DummyVecEnv``
            keeps it (the single env's reset info).
        step_seconds: wall time spent in ``step_wait`` (the env side of training), for
            ``benchmarks/bench_ppo.py``.
        step_calls: number of ``step_wait`` calls.
    """

    def __init__(
        self,
        env_id: str,
        num_envs: int,
        env_kwargs: dict[str, Any] | None = None,
        info_keys: Sequence[str] = (),
        fixed_seeds: Sequence[int] | None = None,
        render_mode: str | None = None,
        max_episode_steps: int = MAX_EPISODE_STEPS,
        mix: Sequence[dict[str, Any]] | None = None,
    ) -> None:
        full_id, _ = resolve_env_id(env_id)
        bad = sorted(set(info_keys) - set(INFO_KEYS))
        if bad:
            raise ValueError(f"unknown info key(s) {bad}; known: {list(INFO_KEYS)}")
        if fixed_seeds is not None and len(fixed_seeds) != num_envs:
            raise ValueError(f"fixed_seeds has {len(fixed_seeds)} seeds for {num_envs} sub-envs")
        groups = mix_groups(env_kwargs, mix)
        if len(groups) > num_envs:
            raise ValueError(f"{len(groups)} env settings need at least as many sub-envs, got {num_envs}")
        counts = split_counts(num_envs, len(groups))
        # ``max_episode_steps`` among the env kwargs (as gym.make takes it, so the dummy kinds
        # too) is the time limit of that setting's sub-envs.
        self.venvs = [
            gym.make_vec(full_id, num_envs=c, vectorization_mode="vector_entry_point",
                         autoreset_mode=AutoresetMode.SAME_STEP,
                         **{"max_episode_steps": max_episode_steps, **kw}, render_mode=render_mode)
            for c, kw in zip(counts, groups, strict=True)
        ]
        self.venv = self.venvs[0]
        starts = np.cumsum([0, *counts])
        self.slices = [slice(int(a), int(b)) for a, b in zip(starts[:-1], starts[1:], strict=True)]
        self.groups = groups
        spaces_ = {v.single_observation_space.shape for v in self.venvs}
        if len(spaces_) != 1:
            raise ValueError(f"the env settings of the mix give different observation shapes "
                             f"{sorted(spaces_)}")
        self.env_id = full_id
        self.render_mode = render_mode
        self.info_keys = tuple(info_keys)
        self.fixed_seeds = None if fixed_seeds is None else [int(s) for s in fixed_seeds]
        self.step_seconds = 0.0
        self.step_calls = 0
        self._actions: np.ndarray | None = None
        super().__init__(num_envs, self.venv.single_observation_space, self.venv.single_action_space)

    # ------------------------------------------------------------------ core API
    def reset(self):
        seeds: list[int | None] | None = self.fixed_seeds
        if seeds is None and any(s is not None for s in self._seeds):
            seeds = list(self._seeds)
        options = self._group_options()
        parts = [v.reset(seed=None if seeds is None else seeds[sl], options=opt)
                 for v, sl, opt in zip(self.venvs, self.slices, options, strict=True)]
        self._reset_seeds()
        self._reset_options()
        # Each sub-env's reset info, as DummyVecEnv keeps it (updated at every autoreset).
        self.reset_infos = [observation.info_at(info, i)
                            for venv, (_, info) in zip(self.venvs, parts, strict=True)
                            for i in range(venv.num_envs)]
        return parts[0][0] if len(parts) == 1 else np.concatenate([o for o, _ in parts])

    def _group_options(self) -> list[dict[str, Any] | None]:
        """Each group's reset options from ``set_options`` (SB3 keeps one dict per sub-env): the
        vector env takes one dict for all its sub-envs, so a group's sub-envs must agree."""
        out = []
        for g, sl in enumerate(self.slices):
            opts = self._options[sl]
            if not all(_same_options(o, opts[0]) for o in opts[1:]):
                raise ValueError(f"set_options: the sub-envs {sl.start}..{sl.stop - 1} share one batched "
                                 f"env (setting {g} of the mix) and take the same reset options")
            out.append(dict(opts[0]) if opts[0] else None)
        return out

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        t0 = time.perf_counter()
        infos: list[dict[str, Any]] = [{} for _ in range(self.num_envs)]
        if len(self.venvs) == 1:
            obs, rew, done = self._step_group(self.venv, self._actions, infos, 0)
        else:
            parts = [self._step_group(v, self._actions[sl], infos, sl.start)
                     for v, sl in zip(self.venvs, self.slices, strict=True)]
            obs, rew, done = (np.concatenate(x) for x in zip(*parts, strict=True))
        self.step_seconds += time.perf_counter() - t0
        self.step_calls += 1
        return obs, rew, done, infos

    def _step_group(self, venv, actions, infos: list[dict[str, Any]], offset: int):
        native = venv.unwrapped  # (the game's side envs step through their own step)
        if isinstance(native, UAVChaseVectorEnv) and native.backend == "numba":  # the compiled step
            obs, rew, term, trunc, fout, bout, ffin, bfin, final_obs = native.same_step_blocks(actions)
            info = None
            if self.info_keys:  # the info dicts only when asked for
                info = observation.info_dict(fout, bout, reward.TERMS)
                if (term | trunc).any():
                    info["final_info"] = observation.info_dict(ffin, bfin, reward.TERMS)
        else:
            obs, rew, term, trunc, info = venv.step(actions)
            final_obs = info.get("final_obs")
        done = term | trunc
        n = done.shape[0]
        if self.info_keys:
            self._copy_info(infos, info, range(n), offset)
        if done.any():
            idx = np.flatnonzero(done).tolist()
            if self.info_keys:  # the ending step's values, not those of the reset
                self._copy_info(infos, info["final_info"], idx, offset)
            # The new episodes' reset infos: a step's info rows of the sub-envs that ended.
            resets = observation.info_dict(fout, bout, reward.TERMS) if info is None else info
            for i in idx:
                d = infos[offset + i]
                d["terminal_observation"] = final_obs[i]
                d["TimeLimit.truncated"] = bool(trunc[i] and not term[i])
                self.reset_infos[offset + i] = observation.info_at(resets, i)
        return obs, rew.astype(np.float32), done

    def _copy_info(self, infos: list[dict[str, Any]], info: dict[str, Any], idx, offset: int) -> None:
        """Copy the ``info_keys`` entries of sub-envs ``idx`` from the batch ``info``."""
        for key in self.info_keys:
            if key == "norm_distance":
                vals = (info["distance"] / info["fov_radius"]).tolist()
            else:
                vals = info[key].tolist()
            for i in idx:
                infos[offset + i][key] = vals[i]

    def close(self) -> None:
        for v in self.venvs:
            v.close()

    def get_images(self) -> list[np.ndarray | None]:
        """A frame per sub-env (``None`` each without a render mode); SB3's ``render`` tiles them."""
        if self.render_mode is None:
            return [None] * self.num_envs
        return [frame for v in self.venvs for frame in v.render()]

    # ------------------------------------------------------------------ attribute access
    # The sub-envs of a mix's setting share one batched object: an attribute or a method of
    # sub-env i is that of the vector env of i's setting (one call per setting asked for).
    def _groups_of(self, indices) -> list[tuple[int, int]]:
        """``(index, group)`` of each requested sub-env."""
        starts = [sl.start for sl in self.slices]
        return [(i, int(np.searchsorted(starts, i, side="right")) - 1) for i in self._get_indices(indices)]

    def get_attr(self, attr_name: str, indices=None) -> list[Any]:
        if attr_name == "render_mode":
            return [self.render_mode for _ in self._get_indices(indices)]
        return [getattr(self.venvs[g], attr_name) for _, g in self._groups_of(indices)]

    def set_attr(self, attr_name: str, value: Any, indices=None) -> None:
        """Set ``attr_name`` on the vector env of each requested sub-env's setting (so on every
        sub-env of those settings: they share it)."""
        for g in sorted({g for _, g in self._groups_of(indices)}):
            setattr(self.venvs[g], attr_name, value)

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list[Any]:
        """Call ``method_name`` once on the vector env of each setting asked for; each requested
        sub-env gets its setting's result."""
        pairs = self._groups_of(indices)
        results = {g: getattr(self.venvs[g], method_name)(*method_args, **method_kwargs)
                   for g in sorted({g for _, g in pairs})}
        return [results[g] for _, g in pairs]

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._get_indices(indices)]


def _same_options(a: dict[str, Any], b: dict[str, Any]) -> bool:
    """Two reset-option dicts hold the same values (arrays compared by value)."""
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def mix_groups(env_kwargs: dict[str, Any] | None,
               mix: Sequence[dict[str, Any]] | None) -> list[dict[str, Any]]:
    """The env kwargs of each setting of a mix: ``env_kwargs`` updated by each entry of ``mix``.

    Raises:
        ValueError: ``mix`` is neither ``None`` nor a list of mappings (an empty list is one
            setting, as ``None`` is).
    """
    base = dict(env_kwargs or {})
    # The type first: a number or a string from ``--params env_mix=...`` must not pass as "no mix"
    # (0) or fail later as "not iterable" (5).
    if mix is not None and (not isinstance(mix, (list, tuple)) or not all(isinstance(m, dict) for m in mix)):
        raise ValueError(f"env_mix must be a list of mappings of env kwargs (or null), got {mix!r}")
    if not mix:
        return [base]
    return [{**base, **m} for m in mix]


def split_counts(n: int, groups: int) -> list[int]:
    """``n`` sub-envs split as evenly as possible over ``groups`` settings (the first get the extra)."""
    return [n // groups + (1 if g < n % groups else 0) for g in range(groups)]


def _make_single(full_id: str, env_kwargs: dict[str, Any], render_mode: str | None) -> gym.Env:
    # "module:id": Gymnasium imports the package first, so a spawned worker (which never imported
    # it) finds the id registered.
    return gym.make(importable_id(full_id), render_mode=render_mode, **env_kwargs)


def _single_env_fn(full_id: str, env_kwargs: dict[str, Any], render_mode: str | None):
    # A partial of a module-level function pickles by reference, so spawn/forkserver workers
    # can rebuild it; a closure would be pickled by value without its imports.
    return functools.partial(_make_single, full_id, dict(env_kwargs), render_mode)


def make_vec_env(
    env_id: str,
    n_envs: int,
    seed: int | Sequence[int] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    kind: str = "native",
    info_keys: Sequence[str] = (),
    fixed_seeds: Sequence[int] | None = None,
    render_mode: str | None = None,
    mix: Sequence[dict[str, Any]] | None = None,
) -> VecEnv:
    """An SB3 ``VecEnv`` of ``n_envs`` chases; sub-env ``i`` seeded ``seed + i`` at the next reset.

    Args:
        kind: ``native`` (:class:`ChaseVecEnv`, the default and fast), ``dummy`` or ``subproc``
            (SB3's wrappers over single envs; the fallback).
        seed: base seed, or one seed per sub-env.
        fixed_seeds: native only; reseed with these on every reset (evaluation).
        mix: native only; a list of env-kwarg updates: the sub-envs are split evenly over these
            settings (domain randomisation over delays, noise levels, ...), in order.
    """
    if kind not in VEC_KINDS:
        raise ValueError(f"unknown vec env kind {kind!r}; choose one of {', '.join(VEC_KINDS)}")
    if isinstance(n_envs, bool) or not isinstance(n_envs, int) or n_envs < 1:
        raise ValueError(f"invalid n_envs={n_envs!r}: must be an integer >= 1")
    env_kwargs = dict(env_kwargs or {})
    full_id, _ = resolve_env_id(env_id)
    if kind == "native":
        venv: VecEnv = ChaseVecEnv(full_id, n_envs, env_kwargs, info_keys, fixed_seeds, render_mode, mix=mix)
    else:
        if fixed_seeds is not None or mix:
            raise ValueError("fixed_seeds and env mixes need the native vec env")
        fns = [_single_env_fn(full_id, env_kwargs, render_mode) for _ in range(n_envs)]
        venv = DummyVecEnv(fns) if kind == "dummy" else SubprocVecEnv(fns, start_method="spawn")
    if seed is not None:
        if isinstance(seed, (int, np.integer)):
            venv.seed(int(seed))
        else:
            seeds = [int(s) for s in seed]
            if len(seeds) != n_envs:
                raise ValueError(f"{len(seeds)} seeds for {n_envs} sub-envs")
            venv._seeds = seeds
    return venv
