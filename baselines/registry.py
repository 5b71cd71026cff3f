"""Policy specifications: names of the classical controllers and paths of learned runs.

A spec is one of

* a controller name, ``paper``, ``naive``, ``kalman``, ``orbit`` or ``standoff``, optionally with keyword
  arguments, ``NAME:key=value[,key=value...]`` (values parsed with ``yaml.safe_load``), e.g.
  ``paper:gamma=5`` or ``kalman:accel_noise=2``;
* the path of a Stable-Baselines3 run directory (anything with a path separator, or an existing
  path), loaded with ``train.agent.load_run(run_dir, env)`` and named ``learned:<directory>``.
"""

from __future__ import annotations

import os
from typing import Any

import yaml

from baselines.policies import (
    KalmanController,
    NaiveController,
    OrbitController,
    PaperController,
    StandoffController,
)

POLICIES: dict[str, type] = {
    "paper": PaperController,
    "naive": NaiveController,
    "kalman": KalmanController,
    "orbit": OrbitController,
    "standoff": StandoffController,
}


def is_run_path(spec: str) -> bool:
    """Whether ``spec`` names a run directory rather than a controller: it has a path separator,
    or it exists and is not a controller's name (a folder ``paper`` is ``./paper``)."""
    if os.sep in spec or (os.altsep is not None and os.altsep in spec):
        return True
    return spec.partition(":")[0] not in POLICIES and os.path.exists(spec)


def policy_label(spec: str) -> str:
    """Name of the policy of ``spec`` in tables and JSON."""
    if is_run_path(spec):
        return "learned:" + os.path.basename(os.path.normpath(spec))
    return spec


def parse_assignments(items: list[str] | str, what: str) -> dict[str, Any]:
    """``["key=value", ...]`` (or ``"k=v,k=v"``) -> dict, values through ``yaml.safe_load``.

    Raises:
        ValueError: on an item without ``=``, an empty key, or an unparsable value.
    """
    if isinstance(items, str):
        items = [p for p in items.split(",") if p]
    out: dict[str, Any] = {}
    for item in items:
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"bad {what} {item!r}: expected key=value")
        try:
            out[key] = yaml.safe_load(raw) if raw.strip() else None
        except yaml.YAMLError as exc:
            first = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
            raise ValueError(f"bad {what} {item!r}: cannot parse the value ({first})") from None
    return out


def make_policy(spec: str, env: Any) -> Any:
    """Build the policy of ``spec`` for ``env`` (see the module docstring).

    Args:
        spec: controller name (with optional ``:key=value,...``) or run directory.
        env: the env it will act in (single or vector).

    Returns:
        An object with ``predict(obs, state=None, episode_start=None, deterministic=True)``.

    Raises:
        ValueError: unknown controller, bad keyword arguments, or a missing/corrupt run (the
            message says which).
    """
    if not isinstance(spec, str) or not spec:
        raise ValueError(f"invalid policy spec {spec!r}: expected a name or a run directory")
    if is_run_path(spec):
        if not os.path.isdir(spec):
            raise ValueError(f"policy {spec!r}: no such run directory")
        try:
            from train import agent
        except ImportError as exc:
            raise ValueError(f"policy {spec!r}: cannot load learned runs ({exc})") from None
        return agent.load_run(spec, env)
    name, _, args = spec.partition(":")
    cls = POLICIES.get(name)
    if cls is None:
        raise ValueError(
            f"unknown policy {name!r}: choose from {', '.join(POLICIES)} or give the path of an "
            "SB3 run directory"
        )
    kwargs = parse_assignments(args, f"argument of policy {name!r}") if args else {}
    try:
        return cls(env, **kwargs)
    except TypeError as exc:
        raise ValueError(f"policy {spec!r}: {exc}") from None
