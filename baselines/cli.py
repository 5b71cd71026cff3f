"""Command-line plumbing shared by the project's tools (evaluate, reproduce, sweeps, training).

Every CLI exits non-zero with ONE readable line on stderr for bad input, never a usage dump or a
traceback: :class:`ArgumentParser` makes argparse's own errors follow that rule.
"""

from __future__ import annotations

import argparse
import math

EXIT_BAD_INPUT = 2


class ArgumentParser(argparse.ArgumentParser):
    """``argparse.ArgumentParser`` whose errors are one line (``error: PROG: ...``), exit 2."""

    def error(self, message: str):  # argparse's hook
        self.exit(EXIT_BAD_INPUT, f"error: {self.prog}: {message}\n")


def positive_int(s: str) -> int:
    """``argparse`` type: an integer >= 1."""
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not an integer") from None
    if v < 1:
        raise argparse.ArgumentTypeError(f"{s!r} must be >= 1")
    return v


def nonnegative_int(s: str) -> int:
    """``argparse`` type: an integer >= 0 (seeds, frequencies where 0 means never)."""
    try:
        v = int(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not an integer") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"{s!r} must be >= 0")
    return v


def positive_float(s: str) -> float:
    """``argparse`` type: a finite number > 0."""
    try:
        v = float(s)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{s!r} is not a number") from None
    if not math.isfinite(v) or v <= 0:
        raise argparse.ArgumentTypeError(f"{s!r} must be a finite number > 0")
    return v
