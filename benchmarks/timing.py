"""The timing loop the benchmark scripts share (each is run as a script, so this directory is on
their import path)."""

from __future__ import annotations

import time
from collections.abc import Callable


def best_per_call(run: Callable[[], object], repeats: int, inner: int) -> float:
    """Seconds per call of ``run``: the best of ``repeats`` timings of ``inner`` calls each (the
    machine is shared; the best timing is the least disturbed)."""
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            run()
        best = min(best, (time.perf_counter() - t0) / inner)
    return best
