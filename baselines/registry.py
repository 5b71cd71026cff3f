"""Policy specifications: names of the classical controllers and paths of learned runs.

A spec is one of

* a controller name, ``paper``, ``naive``, ``kalman``, ``kalman_climb``, ``orbit`` or
  ``standoff``, optionally with keyword arguments, ``NAME:key=value[,key=value...]`` (values
  parsed as YAML, ``yaml_value``), e.g. ``paper:gamma=5`` or ``kalman:accel_noise=2``;
* the path of a trained agent (anything with a path separator, or an existing path): a
  ``train.train`` run directory, an rl-baselines3-zoo run folder ``logs/<algo>/<env>_<N>/`` (or a
  model zip in it), or a bare SB3 ``model.zip`` (raw observations: a warning says so), loaded
  by the first registered run loader that accepts it and named ``learned:<name>``.

Run loaders. This package does not know how learned runs are stored: packages that write runs
register a loader with :func:`register_loader`. The project's ``train`` package registers
``train.agent.load_agent`` when it is imported, and declares the same registration as an entry
point of the group :data:`LOADER_GROUP` (``pyproject.toml``), which this module loads the first
time it meets a run directory. So ``baselines`` never imports ``train``: ``train`` depends on
``baselines``, not the other way round.
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from importlib import metadata
from typing import Any

import yaml

from baselines.policies import (
    KalmanClimbController,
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
    "kalman_climb": KalmanClimbController,
    "orbit": OrbitController,
    "standoff": StandoffController,
}


#: Entry-point group of run-loader plugins: each entry point is a callable, called without
#: arguments, that registers its loaders with :func:`register_loader`.
LOADER_GROUP = "uav_chase_env.run_loaders"

#: ``(predicate, loader)`` pairs in registration order.
_LOADERS: list[tuple[Callable[[str], bool], Callable[[str, Any], Any]]] = []
#: Entry points of :data:`LOADER_GROUP` that failed to load, as ``"value (error)"`` strings.
_PLUGIN_ERRORS: list[str] = []
_plugins_loaded = False


def register_loader(predicate: Callable[[str], bool], loader: Callable[[str, Any], Any]) -> None:
    """Register ``loader`` for the run directories ``predicate`` accepts.

    Registering the same pair again does nothing, so a plugin may register on import and again
    when its entry point is called.

    Args:
        predicate: ``predicate(run_dir) -> bool``: whether ``loader`` reads this directory.
        loader: ``loader(run_dir, env) -> policy`` with SB3's ``predict``; raises
            ``ValueError`` for a missing or corrupt run.

    Raises:
        ValueError: if ``predicate`` or ``loader`` is not callable.
    """
    for name, fn in (("predicate", predicate), ("loader", loader)):
        if not callable(fn):
            raise ValueError(f"invalid {name}={fn!r}: must be callable")
    if (predicate, loader) not in _LOADERS:
        _LOADERS.append((predicate, loader))


def _load_plugins() -> None:
    """Call the entry points of :data:`LOADER_GROUP` once (they register their loaders)."""
    global _plugins_loaded
    if _plugins_loaded:
        return
    _plugins_loaded = True
    for ep in metadata.entry_points(group=LOADER_GROUP):
        try:
            hook = ep.load()
        except (ImportError, AttributeError) as exc:  # its package, a dependency or the hook is missing
            _PLUGIN_ERRORS.append(f"{ep.value} ({exc})")
            continue
        hook()


def _load_run(spec: str, env: Any) -> Any:
    """The policy of the run directory ``spec``, from the first registered loader accepting it."""
    _load_plugins()
    if not _LOADERS:
        why = f"; entry points that failed: {', '.join(_PLUGIN_ERRORS)}" if _PLUGIN_ERRORS else ""
        raise ValueError(
            f"policy {spec!r}: no loader for learned runs is registered{why}. Learned runs need "
            "the project's `train` package and its extra (pip install -e '.[train]'; it "
            f"registers through the entry-point group {LOADER_GROUP!r})"
        )
    for predicate, loader in _LOADERS:
        if predicate(spec):
            try:
                return loader(spec, env)
            except ImportError as exc:
                raise ValueError(
                    f"policy {spec!r}: cannot load learned runs ({exc}); install the train extra "
                    "(pip install -e '.[train]')"
                ) from None
    raise ValueError(
        f"policy {spec!r}: no registered run loader reads this directory (a run folder of "
        "train.train holds config.yml and model.zip)"
    )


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


class _ValueLoader(yaml.SafeLoader):
    """PyYAML's safe loader, reading exponent floats without a dot or a signed exponent
    (``5e-2``, ``1e6``, ``2.5E3``) as numbers, as YAML 1.2 does; YAML 1.1 reads them as
    strings, so ``dt=5e-2`` on a command line would be refused as "not a number"."""


_ValueLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float",
    re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
    list("-+0123456789."))


def yaml_value(raw: str) -> Any:
    """One command-line value as YAML (scalars and flow collections: ``true``, ``1e-3``,
    ``[1, 2]``, ``{a: 1}``), exponent floats included (:class:`_ValueLoader`)."""
    return yaml.load(raw, Loader=_ValueLoader)  # noqa: S506 (a SafeLoader subclass)


def parse_assignments(items: list[str] | str, what: str) -> dict[str, Any]:
    """``["key=value", ...]`` (or ``"k=v,k=v"``) -> dict, values through :func:`yaml_value`.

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
            out[key] = yaml_value(raw) if raw.strip() else None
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
        if not os.path.exists(spec):
            raise ValueError(f"policy {spec!r}: no such run directory or model file")
        return _load_run(spec, env)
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
