"""The README's results table carries exactly the numbers of ``docs/results/``."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SETTINGS = ["default", "delay", "noise", "dropout", "fov_gated", "combined", "lost_time_inf",
            "stop_and_go"]  # README row order


def _results_rows() -> dict[tuple[str, str], tuple[str, str, str]]:
    """``(setting, policy) -> (in-view, mean d/r, loss rate)`` as printed in the results table."""
    lines = (ROOT / "docs/results/learned_vs_classical_HoverChase-v0.md").read_text().splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    cols = [header.index(name) for name in ("in-view", "mean d/r", "loss rate")]  # by name
    out = {}
    for line in lines[2:]:
        cells = [c.strip() for c in line.strip("|").split("|")]
        policy = re.sub(r"\*\*|\s*\(.*\)", "", cells[1])
        policy = "learned" if policy.startswith("learned:") else policy
        out[cells[0], policy] = tuple(cells[c] for c in cols)
    return out


def test_readme_hover_table_matches_docs_results():
    readme = (ROOT / "README.md").read_text()
    anchor = "| HoverChase-v0 | learned (PPO)"
    assert anchor in readme, "the README's front page carries the hover results table"
    lines = readme[readme.index(anchor):].splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")][1:]
    policies = ["learned" if h.startswith("learned") else h for h in header]
    rows = lines[2:2 + len(SETTINGS)]
    want = _results_rows()
    for setting, line in zip(SETTINGS, rows, strict=True):
        cells = [c.strip().replace("*", "") for c in line.strip("|").split("|")][1:]
        for policy, cell in zip(policies, cells, strict=True):
            got = tuple(v.strip() for v in cell.split("/"))
            assert got == want[setting, policy], (setting, policy)
