"""Pieces shared by the eval and train sweeps: outcomes, JSON files, env-kwarg checks, errors."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from train.sweeps.grid import canonical

FAILURES = "failures.json"


@dataclass
class SweepOutcome:
    """What a sweep did.

    Attributes:
        out_dir: the sweep folder.
        ran: ids of the cells / trials computed by this invocation.
        skipped: ids found finished (with a matching spec) and not recomputed.
        failed: id -> one-line error of each cell / trial that failed in this invocation.
        tables: the CSV files written (``results.csv``; ``trials.csv`` and ``summary.csv``).
        heatmaps: the heatmap images written.
    """

    out_dir: Path
    ran: list[str] = field(default_factory=list)
    skipped: list[str] = field(default_factory=list)
    failed: dict[str, str] = field(default_factory=dict)
    tables: list[Path] = field(default_factory=list)
    heatmaps: list[Path] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """True when nothing failed."""
        return not self.failed


def write_json(path: Path, data: Any) -> None:
    """Write ``data`` as JSON atomically (a crash never leaves half a file that looks finished)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True, default=str) + "\n")
    tmp.replace(path)


def read_json(path: Path) -> Any | None:
    """The JSON content of ``path``, or ``None`` if it is missing or unreadable."""
    try:
        return json.loads(path.read_text())
    except (OSError, ValueError):
        return None


def same_spec(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    """Whether two specs are equal (compared as canonical JSON, so 5 and 5.0 differ)."""
    return canonical(dict(a)) == canonical(dict(b))


def one_line(exc: BaseException) -> str:
    """``Type: message`` of an exception on one line (Ray task errors unwrapped to their cause)."""
    cause = getattr(exc, "cause", None)
    if isinstance(cause, BaseException):
        exc = cause
    msg = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {msg}" if msg else type(exc).__name__


def write_failures(out_dir: Path, failures: Sequence[Mapping[str, Any]]) -> Path:
    """``failures.json``: the failures of the latest invocation (an empty list when none)."""
    path = out_dir / FAILURES
    write_json(path, {"written": time.strftime("%Y-%m-%dT%H:%M:%S"), "failures": list(failures)})
    return path


def config_fields() -> set[str]:
    """Names of the env configuration fields (``ChaseConfig``), ``airframe`` excluded."""
    from uav_chase_env.config import ChaseConfig

    return {f.name for f in dataclasses.fields(ChaseConfig)} - {"airframe"}


def check_env_keys(keys: Sequence[str], what: str) -> None:
    """ValueError naming the first key that is not an env configuration field."""
    names = config_fields()
    for k in keys:
        if k == "airframe":
            raise ValueError(f"{what} {k!r}: the airframe is set by the env id; pick the id instead")
        if k not in names:
            raise ValueError(f"{what} {k!r} is not an env configuration field; valid fields are: "
                             f"{', '.join(sorted(names))}")
