"""Validate a hyperparameter dict against the algorithm before anything is created.

:func:`check_hyperparams` raises one ``ValueError`` naming the key for: a key that neither the
algorithm's constructor nor :data:`train.hyperparams.META_KEYS` knows; a key ``train.train``
sets itself (``seed``, ``device``, ...); a ``policy`` the algorithm does not have; a
``policy_kwargs`` key its policy's constructor does not take; a value of the wrong type or
outside its range for the common keys (:data:`RULES`); a schedule key (an argument the
constructor types ``float | Schedule``, e.g. ``learning_rate`` and PPO's ``clip_range``) that is
neither a positive number nor ``lin_<x>`` with ``x > 0``.

Both the constructor's and the policy's arguments are read from their signatures, so an
algorithm added to :data:`train.common.ALGOS` is checked without a table of its own.
"""

from __future__ import annotations

import inspect
import math
from typing import Any

from train.common import algo_class
from train.hyperparams import META_KEYS, SCHEDULE_KEYS, build_algo_kwargs, check_supported, linear_schedule

#: Constructor arguments ``train.train`` passes itself (a ``--params`` copy would collide).
RESERVED = {"policy": "the YAML's policy key", "env": "--env", "seed": "--seed", "device": "cpu",
            "verbose": "--verbose", "tensorboard_log": "the run folder's tb/"}

#: ``key: (kind, low, high)`` with kind ``int`` or ``float``; bounds inclusive unless noted by
#: the ``open`` kinds (``float>`` excludes ``low``). ``None`` means unbounded. A key is checked
#: only when the algorithm takes it and it is present; other forms SB3 accepts for it
#: (``ent_coef: auto``, ``train_freq: [1, episode]``) are left to SB3, see :func:`_other_form`.
RULES: dict[str, tuple[str, float | None, float | None]] = {
    "n_steps": ("int", 1, None),
    "batch_size": ("int", 1, None),
    "n_epochs": ("int", 1, None),
    "buffer_size": ("int", 1, None),
    "learning_starts": ("int", 0, None),
    "train_freq": ("int", 1, None),
    "gradient_steps": ("int", -1, None),
    "policy_delay": ("int", 1, None),
    "target_update_interval": ("int", 1, None),
    "gamma": ("float>", 0.0, 1.0),
    "gae_lambda": ("float", 0.0, 1.0),
    "tau": ("float>", 0.0, 1.0),
    "ent_coef": ("float", 0.0, None),
    "vf_coef": ("float", 0.0, None),
    "max_grad_norm": ("float>", 0.0, None),
    "target_kl": ("float>", 0.0, None),
    "target_policy_noise": ("float", 0.0, None),
    "target_noise_clip": ("float", 0.0, None),
}


def _other_form(key: str, value: Any) -> bool:
    """Forms SB3 accepts besides a number: SAC's ``ent_coef: auto[_x]``, ``train_freq`` as a
    ``(n, unit)`` pair, ``target_kl: null``, ``gradient_steps: -1`` (handled by the bounds)."""
    if key == "ent_coef":
        return isinstance(value, str) and value.startswith("auto")
    if key == "train_freq":
        return isinstance(value, (list, tuple)) and len(value) == 2
    return key == "target_kl" and value is None


def constructor_args(cls) -> dict[str, inspect.Parameter]:
    """The public keyword arguments of ``cls.__init__`` (``self``, ``*args``/``**kwargs`` and
    private ones such as SB3's ``_init_setup_model`` left out)."""
    params = inspect.signature(cls.__init__).parameters
    return {n: p for n, p in params.items()
            if n != "self" and not n.startswith("_") and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)}


def schedule_args(cls) -> set[str]:
    """Arguments ``cls`` types ``float | Schedule`` (a ``Callable[[float], float]``)."""
    return {n for n, p in constructor_args(cls).items() if "Callable[[float], float]" in str(p.annotation)}


def parse_schedule(key: str, value: Any):
    """A number, or ``lin_<x>`` (the zoo's linear decay from ``x`` to 0) as a schedule."""
    if isinstance(value, str):
        start = _number(value[4:]) if value.startswith("lin_") else None
        if start is None or not start > 0:
            raise ValueError(f"invalid {key}={value!r}: use a number > 0 or lin_<initial> with initial > 0")
        return linear_schedule(start)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
            or value <= 0:
        raise ValueError(f"invalid {key}={value!r}: use a number > 0 or lin_<initial> with initial > 0")
    return value


def _number(text: str) -> float | None:
    try:
        v = float(text)
    except ValueError:
        return None
    return v if math.isfinite(v) else None


def check_value(key: str, value: Any, rule: tuple[str, float | None, float | None]) -> None:
    """``ValueError`` naming ``key`` unless ``value`` meets ``rule`` ``(kind, low, high)``: kind
    ``"int"``, ``"float"`` or ``"float>"`` (``low`` excluded), bounds otherwise inclusive, ``None``
    for none; a value in another form the algorithm takes (a schedule string) passes."""
    kind, low, high = rule
    if _other_form(key, value):
        return
    if kind == "int":
        ok_type = isinstance(value, int) and not isinstance(value, bool)
        what = "an integer"
    else:
        ok_type = isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)
        what = "a finite number"
    low_ok = low is None or (value > low if kind == "float>" else value >= low) if ok_type else False
    high_ok = high is None or value <= high if ok_type else False
    if not (ok_type and low_ok and high_ok):
        lo = "" if low is None else (f" > {low:g}" if kind == "float>" else f" >= {low:g}")
        hi = "" if high is None else f" <= {high:g}"
        raise ValueError(f"invalid {key}={value!r}: must be {what}{lo}{' and' if lo and hi else ''}{hi}")


def check_counts(hp: dict[str, Any]) -> None:
    """``n_envs`` and ``n_timesteps``, where given, as integers >= 1 in place (ValueError naming
    the key); ``train.train`` and ``train.imitate`` run it before :func:`check_hyperparams`.

    The zoo writes a budget as a float (``1.0e6``, ``!!float 1e6``) or a string (``"1e6"``):
    an integral finite value of either is taken; inf, NaN or a fraction is refused.
    """
    for key in ("n_envs", "n_timesteps"):
        if key not in hp:
            continue
        v = hp[key]
        if key == "n_timesteps" and isinstance(v, (float, str)):
            try:
                f = float(v)
            except ValueError:
                f = math.nan
            if math.isfinite(f) and f.is_integer():
                v = int(f)
        check_value(key, v, ("int", 1, None))  # the message of the algorithm's own counts
        hp[key] = v


def check_hyperparams(algo: str, hp: dict[str, Any]) -> None:
    """Refuse what the algorithm would reject later (or silently misuse); see the module doc.

    Raises:
        ValueError: naming the first offending key and what is wrong with it.
    """
    check_supported(hp)  # zoo-only keys first: their own reason beats "unknown"
    cls = algo_class(algo)
    args = constructor_args(cls)
    for key in hp:
        if key in META_KEYS:
            continue
        if key in RESERVED:
            raise ValueError(f"hyperparameter {key!r} is set by train.train ({RESERVED[key]}), not --params")
        if key not in args:
            valid = sorted((set(args) - set(RESERVED)) | set(META_KEYS))
            raise ValueError(f"unknown hyperparameter {key!r} for {algo}; valid keys are: {', '.join(valid)}")
    missing = sorted(schedule_args(cls) - set(SCHEDULE_KEYS))
    if missing:  # build_algo_kwargs would pass a lin_<x> string through unconverted
        raise ValueError(f"{algo} takes schedules {missing} that train.hyperparams.SCHEDULE_KEYS lacks")
    for key in schedule_args(cls):
        if key in hp and not (key == "clip_range_vf" and hp[key] is None):
            parse_schedule(key, hp[key])
    for key, rule in RULES.items():
        if key in hp and key in args:
            check_value(key, hp[key], rule)
    if algo == "ppo" and isinstance(hp.get("batch_size"), int) and hp["batch_size"] < 2:
        raise ValueError(f"invalid batch_size={hp['batch_size']!r}: PPO needs >= 2 (it normalises "
                         "advantages over a batch)")
    n_steps, n_envs = hp.get("n_steps"), hp.get("n_envs", 1)
    if "n_steps" in args and isinstance(n_steps, int) and isinstance(n_envs, int) and n_steps * n_envs < 2:
        raise ValueError(f"invalid n_steps={n_steps!r} with n_envs={n_envs!r}: a rollout needs at least two "
                         "steps (n_steps * n_envs >= 2)")
    _check_policy(cls, algo, hp)


def _check_policy(cls, algo: str, hp: dict[str, Any]) -> None:
    name = hp.get("policy", "MlpPolicy")
    aliases = getattr(cls, "policy_aliases", {})
    if name not in aliases:
        raise ValueError(f"invalid policy={name!r} for {algo}: one of {', '.join(sorted(aliases))}")
    pk = hp.get("policy_kwargs")
    if pk is None:
        return
    if isinstance(pk, str):  # the zoo's "dict(...)" string, parsed as training will parse it
        pk = build_algo_kwargs({"policy_kwargs": pk})["policy_kwargs"]
    if not isinstance(pk, dict):
        raise ValueError(f"invalid policy_kwargs={pk!r}: must be a mapping")
    policy_cls = aliases[name]
    params = inspect.signature(policy_cls.__init__).parameters
    if any(p.kind == p.VAR_KEYWORD for p in params.values()):
        return  # forwards to a parent: no complete list to check against
    own = {"self", "observation_space", "action_space", "lr_schedule"}
    valid = sorted(set(params) - own)
    for key in pk:
        if key not in valid:
            raise ValueError(f"unknown policy_kwargs key {key!r} for {algo}'s {name}; valid keys are: "
                             f"{', '.join(valid)}")
    arch = pk.get("net_arch")
    layers = list(arch.values()) if isinstance(arch, dict) else [arch]
    for layer in layers:
        if layer is None:
            continue
        if not isinstance(layer, list) or not all(
                isinstance(w, int) and not isinstance(w, bool) and w >= 1 for w in layer):
            raise ValueError(f"invalid policy_kwargs net_arch={arch!r}: a list of layer widths >= 1 "
                             "(or a dict of such lists)")
