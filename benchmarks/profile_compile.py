"""Where the compiled path's first use spends its compile time.

Usage::

    python benchmarks/profile_compile.py [--top 15]

Runs what ``benchmarks/bench_env.py`` times cold (a single env's make, reset and step, then a
64-sub-env vector env's reset and step: ``numba_kernels.warmup.first_use``) in a fresh process
with an empty Numba cache, and prints the compile time of each compiled function, inclusive of
the functions it compiles on the way (its callees), longest first. Numbers are the machine's.
On two cores or more the run starts the helper of ``numba_kernels.split_compile``, whose
compiles happen in its own process and are not listed (what the process loads from its work
is not compiled here); ``--one-process`` compiles everything in the one process instead.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

from baselines.cli import ArgumentParser, positive_int
from uav_chase_env.core.numba_kernels import split_compile

_CHILD = """
import sys, time
from numba.core import event
from uav_chase_env.core.numba_kernels import warmup
with event.install_recorder("numba:compile") as rec:
    start = time.perf_counter()
    warmup.first_use()
    total = time.perf_counter() - start
open_at, spans = {}, {}
for ts, e in rec.buffer:
    d = e.data["dispatcher"]
    key = (id(d), str(e.data["args"]))
    if e.is_start:
        open_at[key] = ts
    else:
        name = d.py_func.__module__.rsplit(".", 1)[-1] + "." + d.py_func.__qualname__
        spans[name] = spans.get(name, 0.0) + ts - open_at.pop(key)
print(f"first use: {total:.1f} s, {len(spans)} compiled functions")
for name, sec in sorted(spans.items(), key=lambda kv: -kv[1])[:int(sys.argv[1])]:
    print(f"{sec:7.2f} s  {name}")
# The kernels' own compile by Numba pass (those compiled in this process; callees' compiles
# fall in the pass that reached them, mostly type inference).
from uav_chase_env.core.numba_kernels import sim
for kernel in (sim._step_chunks, sim._reset_chunks):
    for cres in kernel.overloads.values():
        times = getattr(cres, "metadata", None) or {}
        for passes in times.get("pipeline_times", {}).values():
            top = sorted(((t.init + t.run + t.finalize, k.split("_", 1)[1]) for k, t in passes.items()),
                         reverse=True)[:3]
            print(f"{kernel.__name__} by pass: " + ", ".join(f"{name} {sec:.2f} s" for sec, name in top))
"""


def main(argv: list[str] | None = None) -> int:
    p = ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--top", type=positive_int, default=15, help="functions to list")
    p.add_argument("--one-process", action="store_true", help="no helper process (compile it all here)")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        env[split_compile.ENV_VAR] = "0" if args.one_process else "1"
        out = subprocess.run([sys.executable, "-c", _CHILD, str(args.top)], env=env, capture_output=True,
                             text=True, check=False)
    if out.returncode != 0:
        print(f"error: the compile run failed: {out.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
        return 1
    print(out.stdout, end="")
    return 0


if __name__ == "__main__":
    sys.exit(main())
