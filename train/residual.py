"""Residual policies: a learned correction on top of a classical controller.

With the hyperparameter ``residual: {base: standoff, scale: 0.3}`` (``--params`` or the
``extensions`` section of a hyperparameter file), the action the env receives is

    clip(base(obs) + scale * a, -1, 1)

where ``base`` is a controller of :mod:`baselines.registry` (``standoff``, ``orbit``,
``kalman:accel_noise=2``, ...) and ``a`` in ``[-1, 1]`` is the network's output. A zero network
output flies the controller itself, so training starts from the controller's level instead of
from a random policy; ``scale`` bounds how far the network may move the controller's waypoint
(in action units, where 1 is the full waypoint range).

The same composition is applied in training (:class:`ResidualVecEnv`, wrapping the native
vector adapter, so SB3 sees an ordinary env whose actions are the residuals) and at evaluation
(:class:`ResidualPolicy`, wrapping the loaded model, so ``baselines.evaluate`` and ``train.enjoy``
see an ordinary policy). A residual agent is published under its own name (``residual:<base>``
in its ``config.yml``), never as a plain learned agent.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from stable_baselines3.common.vec_env import VecEnvWrapper

#: The hyperparameter key.
KEY = "residual"
#: Largest residual scale: beyond 2 the residual alone spans the action range and the base
#: controller no longer anchors anything.
MAX_SCALE = 2.0


def parse_residual(value: Any) -> dict[str, Any] | None:
    """The checked ``residual`` setting, ``{"base": spec, "scale": float}``, or ``None``.

    Args:
        value: ``None`` (no residual) or a mapping with ``base`` (a classical controller spec of
            :mod:`baselines.registry`, not a learned run) and ``scale`` (``0 < scale <= 2``).

    Raises:
        ValueError: naming ``residual`` and the bad entry.
    """
    if value is None:
        return None
    if not isinstance(value, Mapping):
        raise ValueError(f"invalid residual={value!r}: must be a mapping {{base: NAME, scale: X}}")
    unknown = sorted(set(value) - {"base", "scale"})
    if unknown:
        raise ValueError(f"invalid residual: unknown key(s) {unknown}; it takes base and scale")
    from baselines.registry import POLICIES, is_run_path

    base = value.get("base")
    if not isinstance(base, str) or is_run_path(base) or base.partition(":")[0] not in POLICIES:
        raise ValueError(f"invalid residual base={base!r}: must be a classical controller "
                         f"({', '.join(POLICIES)}, optionally NAME:key=value)")
    scale = value.get("scale")
    if isinstance(scale, bool) or not isinstance(scale, (int, float)) or not 0 < scale <= MAX_SCALE:
        raise ValueError(f"invalid residual scale={scale!r}: must be a number in (0, {MAX_SCALE}]")
    return {"base": base, "scale": float(scale)}


def compose(base_action: np.ndarray, residual: np.ndarray, scale: float) -> np.ndarray:
    """The env action: the controller's action moved by ``scale`` times the residual, clipped."""
    return np.clip(base_action + scale * np.asarray(residual, dtype=np.float64), -1.0, 1.0)


class ResidualVecEnv(VecEnvWrapper):
    """SB3 vector env whose actions are residuals added to a controller's actions.

    The controller sees the raw observations (this wrapper sits below ``VecNormalize``). For a
    native adapter with an env mix there is one controller per setting, each built from its own
    setting's configuration (a controller reads the delay and noise it compensates from it).

    Args:
        venv: a :class:`train.vec_adapter.ChaseVecEnv` (or any SB3 ``VecEnv`` of chase envs).
        base: controller spec of :mod:`baselines.registry`.
        scale: residual scale (see :func:`parse_residual`).
    """

    def __init__(self, venv, base: str, scale: float) -> None:
        from baselines.registry import make_policy

        super().__init__(venv)
        subs = getattr(venv, "venvs", None)
        if subs is None:
            self._parts = [(make_policy(base, venv), slice(0, venv.num_envs))]
        else:
            self._parts = [(make_policy(base, v), sl) for v, sl in zip(subs, venv.slices, strict=True)]
        self.scale = float(scale)
        self._obs: np.ndarray | None = None
        self._starts = np.ones(venv.num_envs, dtype=bool)

    def base_actions(self, obs: np.ndarray, starts: np.ndarray) -> np.ndarray:
        """The controllers' actions ``(N, A)`` for raw observations ``obs``."""
        return np.concatenate([pol.predict(obs[sl], episode_start=starts[sl])[0]
                               for pol, sl in self._parts])

    def reset(self):
        self._obs = self.venv.reset()
        self._starts[:] = True
        return self._obs

    def step_async(self, actions: np.ndarray) -> None:
        base = self.base_actions(self._obs, self._starts)
        self.venv.step_async(compose(base, actions, self.scale).astype(np.float32))

    def step_wait(self):
        obs, rew, done, infos = self.venv.step_wait()
        self._obs = obs  # the autoreset observation where done: a new episode starts there
        self._starts = np.asarray(done, dtype=bool).copy()
        return obs, rew, done, infos


class ResidualPolicy:
    """A loaded residual model as an SB3-style policy on raw observations.

    ``predict`` returns ``compose(base.predict(obs), model_action, scale)``; ``episode_start``
    resets the controller's estimator where it is True (as for the controller alone).

    Args:
        learned: the :class:`train.agent.LearnedPolicy` of the residual network.
        base: the controller, built for the env the policy acts in.
        scale: residual scale.
    """

    def __init__(self, learned, base, scale: float) -> None:
        self.learned = learned
        self.base = base
        self.scale = float(scale)
        self.config = learned.config
        self.run_dir = learned.run_dir
        self.obs_dim = learned.obs_dim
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
        res, state = self.learned.predict(x, state=state, episode_start=episode_start,
                                          deterministic=deterministic)
        base, _ = self.base.predict(x, episode_start=episode_start)
        return compose(base, res, self.scale).astype(np.float32), state

    def __repr__(self) -> str:
        return f"ResidualPolicy({self.name!r}, base={self.base!r}, scale={self.scale})"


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
    return ResidualPolicy(policy, make_policy(setting["base"], env), setting["scale"])
