"""Command-line plumbing shared by the project's tools (evaluate, reproduce, sweeps, training).

Every CLI exits non-zero with ONE readable line on stderr for bad input, never a usage dump or a
traceback: :class:`ArgumentParser` makes argparse's own errors follow that rule.
"""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

EXIT_BAD_INPUT = 2


class ArgumentParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line (``error: PROG: ...``), exit 2."""

    def error(self, message: str):  # argparse's hook
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message}\n")


def _number(s: str, cast, ok, need: str):
    """``cast(s)`` if ``ok`` of it, else an ``argparse.ArgumentTypeError`` saying ``need``."""
    try:
        v = cast(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not {'an integer' if cast is int else 'a number'}") \
            from None
    if not ok(v):
        raise argparse.ArgumentTypeError(f"{s!r} must be {need}")
    return v


def positive_int(s: str) -> int:
    """``argparse`` type: an integer >= 1."""
    return _number(s, int, lambda v: v >= 1, ">= 1")


def nonnegative_int(s: str) -> int:
    """``argparse`` type: an integer >= 0 (seeds, frequencies where 0 means never)."""
    return _number(s, int, lambda v: v >= 0, ">= 0")


def positive_float(s: str) -> float:
    """``argparse`` type: a finite number > 0."""
    return _number(s, float, lambda v: math.isfinite(v) and v > 0, "a finite number > 0")


def check_output_file(path: str | os.PathLike, what: str) -> None:
    """``ValueError`` unless a file can be written at ``path``: not a folder, in an existing
    folder this process may write in. Called before the work whose result the file will hold,
    so a typo in the path never throws that work away."""
    p = Path(path)
    if p.is_dir():
        raise ValueError(f"{what} {path}: is a folder, expected a file name")
    parent = p.parent  # Path("x.md").parent is Path("."), which exists
    if not parent.is_dir():
        raise ValueError(f"{what} {path}: the folder {parent} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise ValueError(f"{what} {path}: not writable")


def check_output_dir(path: str | os.PathLike, what: str) -> None:
    """``ValueError`` unless ``path`` is a folder or can be created as one (with its parents):
    nothing on the way may be a file. Creates nothing; :func:`make_output_dir` does."""
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise ValueError(f"{what} {path}: is a file, not a folder")
    existing = p
    while not existing.exists():  # the deepest existing ancestor ("." or "/" at worst)
        existing = existing.parent
    if not existing.is_dir():
        raise ValueError(f"{what} {path}: {existing} is a file, not a folder")
    if not os.access(existing, os.W_OK | os.X_OK):
        raise ValueError(f"{what} {path}: cannot create folders in {existing} (not writable)")


def make_output_dir(path: str | os.PathLike, what: str) -> Path:
    """``mkdir -p path``, an ``OSError`` (which need not name the path) as a ``ValueError`` that does."""
    p = Path(path)
    try:
        p.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{what} {path}: cannot create the folder ({exc.strerror or exc})") from None
    return p


def one_line_errors(body, errors: tuple = (ValueError, TypeError, OSError)) -> int:
    """Run ``body()`` (a CLI's work, returning its exit status) so that bad input ends in one
    ``error:`` line and status 2, and Ctrl-C in one line and status 130, never a traceback."""
    import sys

    try:
        return body()
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except errors as exc:
        msg = " ".join(str(exc).split()) or type(exc).__name__
        print(f"error: {msg}", file=sys.stderr)
        return EXIT_BAD_INPUT
