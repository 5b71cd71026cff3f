"""Critic warm-up: for the first env steps of a run only the value function trains.

With the hyperparameter ``critic_warmup: STEPS`` (``--params`` or the ``extensions`` section of
a hyperparameter file) an on-policy actor-critic run (``ppo``, ``a2c``, ``recurrent_ppo``)
freezes the actor's parameters (``log_std``, the action head, the policy MLP and, for
RecurrentPPO, the actor's LSTM) for every update whose rollout ends at or before ``STEPS``
timesteps; the critic trains as usual. Frozen parameters get no gradient, and the optimiser
(Adam or RMSprop) skips parameters without one, so the policy stays exactly where it started.

Why: a policy that starts at a good level (a residual on a classical controller, a fine-tuned
agent) is moved by the first updates along advantages of a critic that has not yet learned the
returns, and drops below where it started before the critic is any good. Warming the critic up
first lets the policy's first steps follow a useful advantage.

The decision is taken from ``model.num_timesteps`` before every update, so a resumed run (whose
timestep count is restored) continues the warm-up where it stopped, or not at all once past it.
"""

from __future__ import annotations

from typing import Any

from stable_baselines3.common.callbacks import BaseCallback

#: The hyperparameter key.
KEY = "critic_warmup"
#: Algorithms with one actor-critic policy trained by one optimiser, where freezing the actor is
#: well defined.
ALGOS = ("ppo", "a2c", "recurrent_ppo")
#: Parameter name prefixes of the actor and of the critic in SB3's (and sb3-contrib's recurrent)
#: actor-critic policies.
ACTOR_PREFIXES = ("log_std", "action_net.", "mlp_extractor.policy_net.", "pi_features_extractor.",
                  "lstm_actor.")
CRITIC_PREFIXES = ("value_net.", "mlp_extractor.value_net.", "vf_features_extractor.", "lstm_critic.",
                   "critic.")


def parse_warmup(value: Any, algo: str, n_timesteps: int | None = None) -> int:
    """The checked ``critic_warmup`` setting in timesteps (0: no warm-up).

    Args:
        value: ``None``, or a whole number of timesteps ``>= 0`` (``1.0e6`` is read as 1000000).
        algo: the run's algorithm; a warm-up needs one of :data:`ALGOS`.
        n_timesteps: the run's target; when given, the warm-up must end before it (else the
            actor would never train).

    Raises:
        ValueError: naming ``critic_warmup`` and what is wrong.
    """
    if value is None:
        return 0
    ok = not isinstance(value, bool) and isinstance(value, (int, float)) and float(value).is_integer() \
        and value >= 0
    if not ok:
        raise ValueError(f"invalid {KEY}={value!r}: must be a whole number of timesteps >= 0")
    steps = int(value)
    if steps and algo not in ALGOS:
        raise ValueError(f"invalid {KEY}={value!r} for {algo}: a critic warm-up needs an on-policy "
                         f"actor-critic algorithm ({', '.join(ALGOS)})")
    if steps and n_timesteps is not None and steps >= n_timesteps:
        raise ValueError(f"invalid {KEY}={steps}: must be below the run's {n_timesteps} timesteps, "
                         "or the policy never trains")
    return steps


def actor_parameters(policy) -> list:
    """The actor's parameters of an SB3 actor-critic ``policy``.

    Raises:
        ValueError: a parameter that is neither the actor's nor the critic's (a shared features
            extractor with weights): freezing it would freeze the critic too.
    """
    actor, shared = [], []
    for name, param in policy.named_parameters():
        if name.startswith(ACTOR_PREFIXES):
            actor.append(param)
        elif not name.startswith(CRITIC_PREFIXES):
            shared.append(name)
    if shared:
        raise ValueError(f"{KEY} needs separate actor and critic networks; the policy shares "
                         f"{', '.join(shared)} (use share_features_extractor=False)")
    return actor


class CriticWarmup(BaseCallback):
    """Freeze the actor for every update whose rollout ends at or before ``steps`` timesteps.

    Args:
        steps: warm-up length in env timesteps (``> 0``).
    """

    def __init__(self, steps: int, verbose: int = 0) -> None:
        super().__init__(verbose)
        self.steps = int(steps)
        self._params: list = []
        self.frozen = False

    def _on_training_start(self) -> None:
        self._params = actor_parameters(self.model.policy)

    def _on_rollout_end(self) -> None:
        # SB3 calls this right before `train()`: the update that follows uses this rollout.
        self._set(self.model.num_timesteps <= self.steps)
        self.logger.record("train/actor_frozen", float(self.frozen))

    def _on_step(self) -> bool:
        return True

    def _on_training_end(self) -> None:
        self._set(False)  # a saved or further used model is an ordinary one

    def _set(self, frozen: bool) -> None:
        if frozen == self.frozen:
            return
        for p in self._params:
            p.requires_grad_(not frozen)
            p.grad = None  # no stale gradient for the optimiser to apply
        self.frozen = frozen
        if self.verbose:
            print(f"{KEY}: actor {'frozen' if frozen else 'trainable'} at {self.model.num_timesteps} steps")
