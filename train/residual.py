"""Residual policies: a learned correction on top of a classical controller.

With the hyperparameter ``residual: {base: standoff, scale: 0.3}`` (``--params`` or the
``extensions`` section of a hyperparameter file), the action the env receives is

    clip(base(obs) + scale * a, -1, 1)

where ``base`` is a controller of :mod:`baselines.registry` (``standoff``, ``orbit``,
``kalman:accel_noise=2``, ...) and ``a`` in ``[-1, 1]`` is the network's output. A zero network
output flies the controller itself, so training starts from the controller's level instead of
from a random policy; ``scale`` bounds how far the network may move the controller's waypoint
(in action units, where 1 is the full waypoint range). ``scale`` is one number for every action
entry, or a list with one number per entry: ``scale: [0.4, 0.4, 0.0]`` lets the network move the
hover controller's waypoint in the plane but never its altitude set point (entry 2), so the agent
flies at the controller's altitude and its distances compare with the controller's at equal
footprint size.

The same composition is applied in training (:class:`ResidualVecEnv`, wrapping the native
vector adapter, so SB3 sees an ordinary env whose actions are the residuals) and at evaluation
(:class:`ResidualPolicy`, wrapping the loaded model, so ``baselines.evaluate`` and ``train.enjoy``
see an ordinary policy). A residual agent is published under its own name (``residual:<base>``
in its ``config.yml``), never as a plain learned agent.

With ``observe_base: true`` the network also sees what the controller knows: its observation is
the env's, followed by the controller's action for it (``A`` entries, in ``[-1, 1]``) and the
controller's estimate of the prey's current position relative to the chaser (``last_prediction``,
2 entries, in units of the waypoint range ``max_offset`` and clipped to ``[-ESTIMATE_CLIP,
ESTIMATE_CLIP]``). The env's observation is a window of delayed measurements; the controller
carries a filter across the whole episode, so this is information the window does not hold
(Silver et al. 2018, "Residual Policy Learning", feed the base action to the network the same way).
The value estimate of a time-limit truncation bootstraps from the final observation, for which no
controller step is taken (it would advance the controller's filter past the episode's end); its
extra entries repeat those of the step before (a one-step-old approximation of the controller's
view, used only for that bootstrap).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium import spaces
from stable_baselines3.common.vec_env import VecEnvWrapper

#: The hyperparameter key.
KEY = "residual"
#: Largest residual scale: beyond 2 the residual alone spans the action range and the base
#: controller no longer anchors anything.
MAX_SCALE = 2.0
#: Bound of the observed prey estimate, in waypoint ranges (beyond it the controller is far off
#: anyway, and a bounded entry keeps the observation space a bounded box).
ESTIMATE_CLIP = 4.0
#: Entries ``observe_base`` adds beside the controller's action: the prey estimate (x, y).
ESTIMATE_DIM = 2


def _parse_scale(scale: Any) -> float | list[float]:
    """``scale`` checked: a number in ``(0, MAX_SCALE]``, or a non-empty list of numbers in
    ``[0, MAX_SCALE]``, one per action entry, not all zero."""
    def number(x: Any) -> bool:
        return not isinstance(x, bool) and isinstance(x, (int, float)) and math.isfinite(x)

    if number(scale) and 0 < scale <= MAX_SCALE:
        return float(scale)
    if (isinstance(scale, (list, tuple)) and scale and all(number(x) and 0 <= x <= MAX_SCALE for x in scale)
            and any(x > 0 for x in scale)):
        return [float(x) for x in scale]
    raise ValueError(f"invalid residual scale={scale!r}: must be a number in (0, {MAX_SCALE}] or a list "
                     f"of numbers in [0, {MAX_SCALE}], one per action entry, not all zero")


def scale_vector(scale: float | list[float], action_dim: int) -> np.ndarray:
    """``scale`` as an ``(action_dim,)`` float64 array.

    Raises:
        ValueError: if a per-entry ``scale`` list does not have ``action_dim`` entries.
    """
    if isinstance(scale, (list, tuple, np.ndarray)):
        if len(scale) != action_dim:
            raise ValueError(f"invalid residual scale={list(scale)!r}: it has {len(scale)} entries and "
                             f"the env's action has {action_dim}")
        return np.asarray(scale, dtype=np.float64)
    return np.full(action_dim, float(scale))


def parse_residual(value: Any) -> dict[str, Any] | None:
    """The checked ``residual`` setting, ``{"base": spec, "scale": float or list of floats,
    "observe_base": bool}``, or ``None``.

    Args:
        value: ``None`` (no residual) or a mapping with ``base`` (a classical controller spec of
            :mod:`baselines.registry`, not a learned run), ``scale`` (``0 < scale <= 2``, or one
            number in ``[0, 2]`` per action entry, not all zero) and optionally ``observe_base``
            (bool, default False: see the module docstring).

    Raises:
        ValueError: naming ``residual`` and the bad entry.
    """
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise ValueError(f"invalid residual={value!r}: must be a mapping {{base: NAME, scale: X}}")
    unknown = sorted(set(value) - {"base", "scale", "observe_base"})
    if unknown:
        raise ValueError(f"invalid residual: unknown key(s) {unknown}; it takes base, scale and observe_base")
    from baselines.registry import POLICIES, is_run_path

    base = value.get("base")
    if not isinstance(base, str) or is_run_path(base) or base.partition(":")[0] not in POLICIES:
        raise ValueError(f"invalid residual base={base!r}: must be a classical controller "
                         f"({', '.join(POLICIES)}, optionally NAME:key=value)")
    scale = _parse_scale(value.get("scale"))
    observe = value.get("observe_base", False)
    if not isinstance(observe, bool):
        raise ValueError(f"invalid residual observe_base={observe!r}: must be true or false")
    return {"base": base, "scale": scale, "observe_base": observe}


def extra_obs_dim(observe_base: bool, action_dim: int) -> int:
    """Entries the network's observation has beyond the env's."""
    return action_dim + ESTIMATE_DIM if observe_base else 0


def compose(base_action: np.ndarray, residual: np.ndarray, scale: float | np.ndarray) -> np.ndarray:
    """The env action: the controller's action moved by ``scale`` times the residual, clipped
    (``scale``: a number, or one per action entry)."""
    return np.clip(base_action + scale * np.asarray(residual, dtype=np.float64), -1.0, 1.0)


def controller_view(pol, actions: np.ndarray) -> np.ndarray:
    """The ``observe_base`` entries ``(N, A + 2)`` of controller ``pol`` right after it returned
    ``actions``: those actions and its prey estimate in waypoint ranges, clipped."""
    est = np.clip(pol.last_prediction / pol.cp.max_offset, -ESTIMATE_CLIP, ESTIMATE_CLIP)
    return np.concatenate([actions, est], axis=1)


def with_view(obs: np.ndarray, pol, actions: np.ndarray) -> np.ndarray:
    """The network's input with ``observe_base``: observations ``(N, D)`` followed by
    :func:`controller_view`, in the observations' dtype."""
    return np.concatenate([obs, controller_view(pol, actions).astype(obs.dtype)], axis=1)


def observed_space(space: spaces.Box, action_space: spaces.Box) -> spaces.Box:
    """The network's observation space with ``observe_base``: ``space`` and the extra entries."""
    low = np.concatenate([space.low, action_space.low, np.full(ESTIMATE_DIM, -ESTIMATE_CLIP)])
    high = np.concatenate([space.high, action_space.high, np.full(ESTIMATE_DIM, ESTIMATE_CLIP)])
    return spaces.Box(low.astype(space.dtype), high.astype(space.dtype), dtype=space.dtype)


class ResidualVecEnv(VecEnvWrapper):
    """SB3 vector env whose actions are residuals added to a controller's actions.

    The controller sees the raw observations (this wrapper sits below ``VecNormalize``). For a
    native adapter with an env mix there is one controller per setting, each built from its own
    setting's configuration (a controller reads the delay and noise it compensates from it).
    The controllers act once per step, on the observation the step returns (or the reset's).

    Args:
        venv: a :class:`train.vec_adapter.ChaseVecEnv` (or any SB3 ``VecEnv`` of chase envs).
        base: controller spec of :mod:`baselines.registry`.
        scale: residual scale, a number or one per action entry (see :func:`parse_residual`).
        observe_base: append the controller's action and prey estimate to the observations
            (see the module docstring).

    Raises:
        ValueError: if a per-entry ``scale`` does not match the action's length.
    """

    def __init__(self, venv, base: str, scale: float | list[float], observe_base: bool = False) -> None:
        from baselines.registry import make_policy

        self.scale = scale_vector(scale, int(venv.action_space.shape[0]))  # before any state is built
        space = observed_space(venv.observation_space, venv.action_space) if observe_base else None
        super().__init__(venv, observation_space=space)
        subs = getattr(venv, "venvs", None)
        if subs is None:
            self._parts = [(make_policy(base, venv), slice(0, venv.num_envs))]
        else:
            self._parts = [(make_policy(base, v), sl) for v, sl in zip(subs, venv.slices, strict=True)]
        self.observe_base = bool(observe_base)
        self._base: np.ndarray | None = None  # the controllers' actions for the last observations
        self._view: np.ndarray | None = None  # and what the network sees of them

    def _act(self, obs: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """Run the controllers on ``obs``; returns the network's observations."""
        acts, seen = [], []
        for pol, sl in self._parts:
            act = pol.predict(obs[sl], episode_start=starts[sl])[0]
            acts.append(act)
            if self.observe_base:
                seen.append(with_view(obs[sl], pol, act))
        self._base = np.concatenate(acts)
        if not self.observe_base:
            return obs
        out = np.concatenate(seen)
        self._view = out[:, obs.shape[1]:]
        return out

    def reset(self):
        obs = self.venv.reset()
        return self._act(obs, np.ones(self.num_envs, dtype=bool))

    def step_async(self, actions: np.ndarray) -> None:
        self.venv.step_async(compose(self._base, actions, self.scale).astype(np.float32))

    def step_wait(self):
        obs, rew, done, infos = self.venv.step_wait()
        before = self._view
        # Where done, obs is the autoreset observation: a new episode starts there.
        out = self._act(obs, np.asarray(done, dtype=bool).copy())
        if self.observe_base:
            for i in np.flatnonzero(done):
                final = infos[i].get("terminal_observation")
                if final is not None:  # the bootstrap's view: the step before's (module docstring)
                    infos[i]["terminal_observation"] = np.concatenate([final, before[i].astype(final.dtype)])
        return out, rew, done, infos


class ResidualPolicy:
    """A loaded residual model as an SB3-style policy on raw observations.

    ``predict`` returns ``compose(base.predict(obs), model_action, scale)``, the model seeing
    the controller's view too with ``observe_base``; ``episode_start`` resets the controller's
    estimator where it is True (as for the controller alone).

    Args:
        learned: the :class:`train.agent.LearnedPolicy` of the residual network.
        base: the controller, built for the env the policy acts in.
        scale: residual scale, a number or one per action entry.
        observe_base: whether the network observes the controller (see the module docstring).

    Raises:
        ValueError: if a per-entry ``scale`` does not match the model's action length.
    """

    def __init__(self, learned, base, scale: float | list[float], observe_base: bool = False) -> None:
        self.scale = scale_vector(scale, int(learned.model.action_space.shape[0]))
        self.learned = learned
        self.base = base
        self.observe_base = bool(observe_base)
        self.config = learned.config
        self.run_dir = learned.run_dir
        # The env's observation size (the network's less the controller's view).
        self.obs_dim = learned.obs_dim - extra_obs_dim(self.observe_base,
                                                       int(learned.model.action_space.shape[0]))
        self.recurrent = learned.recurrent
        self.model = learned.model
        self.name = learned.name

    def reset(self, n: int | None = None) -> None:
        """Forget the controller's estimator state (called by ``baselines.evaluate``)."""
        if hasattr(self.base, "reset"):
            self.base.reset(n)

    def predict(self, obs, state=None, episode_start=None, deterministic: bool = True):
        """SB3-style ``(action, state)`` for raw ``(D,)`` or ``(N, D)`` observations."""
        x = np.asarray(obs, dtype=np.float64)
        base, _ = self.base.predict(x, episode_start=episode_start)
        seen = x
        if self.observe_base:
            seen = with_view(np.atleast_2d(x), self.base, np.atleast_2d(base))
            seen = seen[0] if x.ndim == 1 else seen
        res, state = self.learned.predict(seen, state=state, episode_start=episode_start,
                                          deterministic=deterministic)
        return compose(base, res, self.scale).astype(np.float32), state

    def __repr__(self) -> str:
        scale = self.scale[0] if np.all(self.scale == self.scale[0]) else self.scale.tolist()
        return f"ResidualPolicy({self.name!r}, base={self.base!r}, scale={scale})"


def wrap_loaded(policy, env, config: Mapping[str, Any]):
    """``policy`` itself, or a :class:`ResidualPolicy` if ``config`` records a residual.

    Args:
        policy: the loaded :class:`train.agent.LearnedPolicy`.
        env: the env the policy will act in; without one the controller is built from the run's
            own env id and env kwargs.
        config: the run's ``config.yml``.
    """
    setting = parse_residual((config.get("hyperparams") or {}).get(KEY))
    if setting is None:
        return policy
    from baselines.registry import make_policy

    if env is None:
        import gymnasium as gym

        env = gym.make(config["env"], **dict(config.get("env_kwargs") or {})).unwrapped.config
    return ResidualPolicy(policy, make_policy(setting["base"], env), setting["scale"],
                          setting["observe_base"])
