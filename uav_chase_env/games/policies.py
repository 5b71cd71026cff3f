"""Policies for one side of the game, batched over games: scripted prey and adapters.

A game policy maps the batch's observations of its side to actions. What the single-agent
views (``games.views``) accept as the fixed side:

* a scripted policy with ``act_game(batch, obs, episode_start)``: it may read the game's true
  state (:class:`StraightPrey`, :class:`EvasivePrey`, which replays the ``evasive`` scenario)
  or only its observation (:class:`FleePrey`);
* anything with SB3's ``predict(obs, state, episode_start, deterministic)``: a saved SB3 model,
  or a classical controller of ``baselines.policies`` (built from the game's ``config``); a
  model sees as many leading observation entries as its ``observation_space`` holds (a
  single-env chaser policy sees its chase observation without the teammates);
* a plain callable ``obs -> actions``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from uav_chase_env.core import scenarios
from uav_chase_env.core.ops import NUMPY
from uav_chase_env.games.prey_view import OWN, PER_CHASER


class StraightPrey:
    """The prey drives straight on at its start speed (zero acceleration): the single env's
    ``controlled`` scenario."""

    name = "straight"

    def act_game(self, batch, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        del obs, episode_start
        return np.zeros((batch.G, 2))


class EvasivePrey:
    """The ``evasive`` scenario as a prey policy: its acceleration (``core.scenarios``) from
    the true state, against the nearest chaser, divided by the prey's ``accel_max``.

    With one chaser and the same limits (``accel_max``, ``v_max``, ``cruise_speed``) the game
    replays the single env's ``evasive`` scenario with ``heading_random=False`` seeded alike.

    Args:
        options: ``evasive`` scenario options (defaults: ``scenarios.SCENARIO_DEFAULTS``).
    """

    name = "evasive"

    def __init__(self, **options: Any) -> None:
        opt = scenarios.validate_options("evasive", options)
        self.prm = scenarios.evasive_params(opt)

    def act_game(self, batch, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        del obs, episode_start
        st, k = batch.state, batch.k
        prey = batch.prey_state()
        ch = batch.chaser_states()[..., :2]  # (G, k, 2)
        near = np.argmin(np.hypot(ch[..., 0] - prey[:, None, 0], ch[..., 1] - prey[:, None, 1]), axis=1)
        c = ch[np.arange(batch.G), near]
        rows = np.arange(batch.G) * k
        weave = st.weave[rows]
        ax, ay = scenarios.evasive_accel_cols(NUMPY, prey[:, 0], prey[:, 1], prey[:, 2], prey[:, 3], c[:, 0],
                                              c[:, 1], st.t[rows] * batch.cfg.dt, weave[:, 0], weave[:, 1],
                                              self.prm)
        return np.stack([ax, ay], -1) / batch.model.params.pc_accel_max


class FleePrey:
    """A reactive prey from its own observation (``games.prey_view``): full acceleration
    straight away from the nearest chaser as it perceives it. For ``"free"`` dynamics."""

    name = "flee"

    def act_game(self, batch, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        del episode_start
        k = batch.k
        rel = obs[:, OWN:OWN + PER_CHASER * k].reshape(batch.G, k, PER_CHASER)[..., :2].astype(np.float64)
        dist = np.hypot(rel[..., 0], rel[..., 1])
        near = rel[np.arange(batch.G), np.argmin(dist, axis=1)]
        norm = np.maximum(np.hypot(near[:, 0], near[:, 1]), 1e-6)
        return -near / norm[:, None]


class BatchPolicy:
    """Any supported policy (see the module) as ``act(batch, obs, episode_start)``."""

    def __init__(self, policy: Any) -> None:
        if not (hasattr(policy, "act_game") or hasattr(policy, "predict") or callable(policy)):
            raise ValueError(f"invalid policy {policy!r}: expected a scripted game policy (act_game), "
                             "an object with predict(...) (an SB3 model, a classical controller) or "
                             "a callable obs -> actions")
        self.policy = policy
        space = getattr(policy, "observation_space", None)
        dim = getattr(policy, "obs_dim", None)
        if dim is None and getattr(space, "shape", None):
            dim = int(space.shape[0])
        self.dim = dim  # leading observation entries the policy reads (None: all)

    def act(self, batch, obs: np.ndarray, episode_start: np.ndarray) -> np.ndarray:
        p = self.policy
        if hasattr(p, "act_game"):
            return np.asarray(p.act_game(batch, obs, episode_start), dtype=np.float64)
        view = obs if self.dim is None else obs[:, : self.dim]
        if hasattr(p, "predict"):
            action, _ = p.predict(view, state=None, episode_start=episode_start, deterministic=True)
            return np.asarray(action, dtype=np.float64)
        return np.asarray(p(view), dtype=np.float64)
