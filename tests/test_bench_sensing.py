"""``benchmarks/bench_sensing.py`` runs end to end and rejects bad input in one line (timings
are the machine's business, not asserted)."""

import subprocess
import sys
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[1] / "benchmarks" / "bench_sensing.py"


def _run(*args):
    return subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, timeout=120)


def test_prints_a_line_per_configuration_and_size():
    proc = _run("--sizes", "1,3", "--repeats", "1", "--no-numba")
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stdout.splitlines() if "draw_rows" in ln]
    assert len(lines) == 4 and all("ns per row" in ln for ln in lines)
    assert "compiled" not in proc.stdout


def test_bad_sizes_exit_2_with_one_line():
    proc = _run("--sizes", "1,0")
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and proc.stderr.startswith("error:") and "--sizes" in proc.stderr
