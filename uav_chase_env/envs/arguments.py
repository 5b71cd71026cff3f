"""Constructor and ``reset`` arguments shared by the single and the vector env, validated."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from uav_chase_env.config import ChaseConfig
from uav_chase_env.core import scenarios


def build_config(config: ChaseConfig | None, airframe: str | None, kwargs: dict[str, Any]) -> ChaseConfig:
    """The env's config from ``config=`` and/or keyword fields, for ``airframe``.

    A registered id passes its ``airframe`` (a keyword ``gym.make`` lets a caller override). A
    ``config`` built for another airframe is refused rather than converted: the airframe also
    sets defaults (the speed limits) that the config already carries, so a silent switch would
    give a chaser that neither id describes.

    Raises:
        ValueError: ``config`` is not a :class:`ChaseConfig`, its airframe contradicts
            ``airframe``, or a field is invalid.
    """
    if config is None:
        return ChaseConfig.from_kwargs(airframe=airframe or "hover", **kwargs)
    if not isinstance(config, ChaseConfig):
        raise ValueError(f"invalid config={config!r}: must be a ChaseConfig (or pass the fields as "
                         "keyword arguments)")
    if airframe is not None and config.airframe != airframe:
        raise ValueError(
            f"invalid config: its airframe={config.airframe!r} contradicts the env's "
            f"airframe={airframe!r}; build it with ChaseConfig.from_kwargs({airframe!r}, ...) or "
            "make the id of that airframe"
        )
    return config.replace(**kwargs) if kwargs else config


def reset_options(options: Any, config: ChaseConfig, known: tuple[str, ...],
                  track: np.ndarray | None) -> tuple[dict[str, Any], np.ndarray | None]:
    """Validate ``reset(options=...)``: the remaining options and the track in force.

    ``track`` is the track of the previous reset (or the config's); an option
    ``prey_trajectory`` replaces it: an explicit request to replay that track in the reset
    sub-envs, whatever the scenario (a vector env may mix replayed and generated tracks).

    Raises:
        ValueError: ``options`` is not a dict (or ``None``), has unknown keys, or its track is
            invalid.
    """
    if options is None:
        options = {}
    if not isinstance(options, Mapping):
        raise ValueError(f"invalid options={options!r}: reset options must be a dict such as "
                         f"{{'prey_trajectory': track}} or None, not {type(options).__name__}")
    options = dict(options)
    unknown = sorted(map(repr, set(options) - set(known)))
    if unknown:
        raise ValueError(f"unknown reset option(s) {', '.join(unknown)}; known: {list(known)}")
    if "prey_trajectory" in options:
        track = scenarios.load_track(options.pop("prey_trajectory"), config.dt,
                                     speed_max=config.replay_speed_max)
    if config.scenario == "replay" and track is None:
        raise ValueError(
            "scenario 'replay' needs a prey_trajectory: pass prey_trajectory=... to the env "
            "or reset(options={'prey_trajectory': ...})"
        )
    return options, track


def waypoint_origin(origin: Any, n: int) -> np.ndarray:
    """``waypoint_to_action``'s ``origin``: a finite planar point ``(2,)``, or ``(n, 2)`` (one per
    sub-env), as an ``(n, 2)`` float64 array.

    Raises:
        ValueError: ``origin`` is not numeric, has another shape, or is not finite.
    """
    try:
        o = np.asarray(origin, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"origin must be a finite planar point (x, y) [m], got {origin!r}") from None
    if o.shape not in ((2,), (n, 2)) or not np.isfinite(o).all():
        want = "(2,)" if n == 1 else f"(2,) or ({n}, 2)"
        why = "NaN or inf" if o.shape in ((2,), (n, 2)) else f"shape {o.shape}"
        raise ValueError(f"origin must be a finite {want} array [m], got {why}")
    return np.broadcast_to(o, (n, 2))


def is_seed_int(s: Any) -> bool:
    """An integer seed: Python's or NumPy's, never a bool (``True`` is an ``int`` to Python)."""
    return isinstance(s, (int, np.integer)) and not isinstance(s, (bool, np.bool_))


def check_seed(seed: Any, name: str = "seed") -> int | None:
    """A seed as the chase envs take it: ``None`` or an integer >= 0 (a NumPy integer too, not
    a bool), as an ``int``.

    Raises:
        ValueError: anything else (a float, a string, a bool, a negative number), naming ``name``.
    """
    if seed is None:
        return None
    if not is_seed_int(seed) or seed < 0:
        raise ValueError(f"invalid {name}={seed!r}: must be None or an integer >= 0")
    return int(seed)


def seed_list(seed: Any, n: int, unit: str = "sub-env") -> list[int | None] | None:
    """The per-unit seeds of a batched reset's ``seed``: ``None`` for ``None``; an integer
    ``s >= 0`` gives ``s, s + 1, ..., s + n - 1``; a list, tuple or 1-D array gives one seed per
    unit (each ``None`` or an integer >= 0).

    Raises:
        ValueError: anything else, a negative seed, or a list of another length than ``n``,
            naming the bad entry.
    """
    if seed is None:
        return None
    if is_seed_int(seed):
        first = check_seed(seed)
        return [first + i for i in range(n)]
    if isinstance(seed, (list, tuple)) or (isinstance(seed, np.ndarray) and seed.ndim == 1):
        if len(seed) != n:
            raise ValueError(f"invalid seed: a list of {len(seed)} seeds for {n} {unit}s")
        return [check_seed(s, f"seed[{i}]") for i, s in enumerate(seed)]
    raise ValueError(f"invalid seed={seed!r}: must be None, an integer >= 0 or a list of {n} such seeds "
                     f"(one per {unit})")
