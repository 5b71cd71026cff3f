"""Sweep grids: ``key=v1,v2`` parsing, cartesian cells, stable cell ids, search ranges.

A grid item ``delay=0,0.5,1.0`` maps a key to a list of values; each value is parsed on its own
as a YAML scalar (``0.5`` -> float, ``5`` -> int, ``true`` -> bool, ``paper`` -> str), so the
values reach the env exactly as ``--env-kwargs`` would pass them. Items are split on commas that
are not inside brackets or braces, so ``scenario_options={a: 1, b: 2},{a: 3}`` gives two values.

The cells of a grid are its cartesian product in the order given (first key slowest), and a
cell's id is a filesystem-safe slug of its sorted ``key=value`` pairs, e.g.
``delay=0.5__pos_noise_var=5``: readable, and the same for the same cell in every run, which is
what lets a rerun find the results it already has.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
import re
from collections.abc import Mapping, Sequence
from typing import Any

import yaml

_SAFE = re.compile(r"[^A-Za-z0-9._=+-]")
_MAX_ID = 120


def split_values(text: str) -> list[str]:
    """Split ``text`` on top-level commas (commas inside ``[]``, ``{}`` or ``()`` are kept)."""
    parts, depth, cur = [], 0, []
    for ch in text:
        if ch in "[{(":
            depth += 1
        elif ch in "]})":
            depth -= 1
        if ch == "," and depth == 0:
            parts.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    parts.append("".join(cur))
    return parts


def parse_value(raw: str, what: str) -> Any:
    """One value as a YAML scalar / flow collection (ValueError naming ``what`` if it cannot be)."""
    raw = raw.strip()
    if raw == "":
        raise ValueError(f"{what}: empty value")
    try:
        return yaml.safe_load(raw)
    except yaml.YAMLError:
        raise ValueError(f"{what}: cannot parse the value {raw!r}") from None


def parse_grid(items: Sequence[str] | None) -> dict[str, list[Any]]:
    """``["delay=0,0.5", "fov_gated=true,false"]`` -> ``{"delay": [0, 0.5], "fov_gated": [True, False]}``.

    Keys keep the order given. Raises ``ValueError`` for a missing ``=``, an empty key or value,
    a key given twice, or a value listed twice for the same key.
    """
    grid: dict[str, list[Any]] = {}
    for item in items or ():
        key, sep, raw = item.partition("=")
        key = key.strip()
        if not sep or not key or not raw.strip():
            raise ValueError(f"invalid grid item {item!r}: expected key=v1,v2,...")
        if key in grid:
            raise ValueError(f"grid key {key!r} is given twice")
        values = [parse_value(v, f"grid item {item!r}") for v in split_values(raw)]
        seen: list[str] = []
        for v in values:
            tag = canonical(v)
            if tag in seen:
                raise ValueError(f"grid item {item!r}: value {format_value(v)} is listed twice")
            seen.append(tag)
        grid[key] = values
    return grid


def cells(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """The cartesian product of ``grid`` as dicts, first key slowest (``[{}]`` for an empty grid)."""
    keys = list(grid)
    return [dict(zip(keys, combo, strict=True)) for combo in itertools.product(*(grid[k] for k in keys))]


def canonical(value: Any) -> str:
    """A canonical JSON text of ``value`` (sorted keys) for comparisons and hashes."""
    return json.dumps(value, sort_keys=True, default=str)


def format_value(value: Any) -> str:
    """How a value appears in ids, tables and titles: ``0.5``, ``5``, ``true``, ``paper``, ``{a: 1}``."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float) and math.isfinite(value):
        return repr(value)
    if value is None:
        return "null"
    if isinstance(value, (int, float, str)):
        return str(value)
    return yaml.safe_dump(value, default_flow_style=True, sort_keys=True).strip()


def cell_id(cell: Mapping[str, Any]) -> str:
    """Stable, filesystem-safe id of a cell: ``key=value`` pairs, sorted by key, joined by ``__``.

    Characters outside ``[A-Za-z0-9._=+-]`` become ``_``; when that changed anything (so two
    cells could collide) or the id is long, an 8-hex-digit hash of the exact values is appended.
    The empty cell is ``default``.
    """
    if not cell:
        return "default"
    raw = "__".join(f"{k}={format_value(cell[k])}" for k in sorted(cell))
    slug = _SAFE.sub("_", raw)
    if slug != raw or len(slug) > _MAX_ID:
        digest = hashlib.sha1(canonical(dict(cell)).encode()).hexdigest()[:8]
        slug = f"{slug[:_MAX_ID]}__{digest}"
    return slug


def parse_int_list(text: str, what: str, low: int | None = 0) -> list[int]:
    """``"0,1,2"`` -> ``[0, 1, 2]`` (ValueError naming ``what`` for anything else, a value below
    ``low`` (seeds are >= 0) or duplicates)."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        try:
            out.append(int(part))
        except ValueError:
            raise ValueError(f"{what}: {part!r} is not an integer (expected e.g. 0,1,2)") from None
        if low is not None and out[-1] < low:
            raise ValueError(f"{what}: {part} must be >= {low}")
    if len(set(out)) != len(out):
        raise ValueError(f"{what}: {text!r} lists a value twice")
    return out


# --------------------------------------------------------------------------- search ranges
_RANGE_KINDS = ("loguniform", "uniform", "int", "logint")


def is_range(raw: str) -> bool:
    """True for a range spec such as ``loguniform:1e-4:1e-3`` (rather than a value list)."""
    return raw.split(":", 1)[0].strip() in _RANGE_KINDS


def parse_range(item: str) -> tuple[str, tuple[str, float, float]]:
    """``learning_rate=loguniform:1e-4:1e-3`` -> ``("learning_rate", ("loguniform", 1e-4, 1e-3))``.

    Kinds: ``uniform:lo:hi`` and ``loguniform:lo:hi`` (floats), ``int:lo:hi`` and
    ``logint:lo:hi`` (integers, both ends included).
    """
    key, sep, raw = item.partition("=")
    key = key.strip()
    parts = raw.split(":")
    if not sep or not key or len(parts) != 3 or parts[0].strip() not in _RANGE_KINDS:
        raise ValueError(f"invalid range {item!r}: expected key=KIND:LOW:HIGH with KIND in "
                         f"{', '.join(_RANGE_KINDS)}")
    kind = parts[0].strip()
    try:
        lo, hi = float(parts[1]), float(parts[2])
    except ValueError:
        raise ValueError(f"invalid range {item!r}: LOW and HIGH must be numbers") from None
    if not (math.isfinite(lo) and math.isfinite(hi)) or lo >= hi:
        raise ValueError(f"invalid range {item!r}: need finite LOW < HIGH")
    if kind.startswith("log") and lo <= 0:
        raise ValueError(f"invalid range {item!r}: a log range needs LOW > 0")
    if kind in ("int", "logint") and (lo != int(lo) or hi != int(hi)):
        raise ValueError(f"invalid range {item!r}: an int range needs integer bounds")
    return key, (kind, lo, hi)
