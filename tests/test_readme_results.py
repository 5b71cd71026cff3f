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


def test_readme_game_table_and_claims_match_the_study():
    import json

    readme = (ROOT / "README.md").read_text()
    anchor = "| fixed wing, free prey |"
    assert anchor in readme, "the README's front page carries the game's matrix"
    study = json.loads((ROOT / "docs/results/game_fixed_wing_free.json").read_text())
    iv = study["in_view"]
    lines = readme[readme.index(anchor):].splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")][1:]
    preys = ["learned" if h == "learned prey" else h for h in header]
    rows = lines[2:2 + len(study["chasers"])]
    for chaser, line in zip(study["chasers"], rows, strict=True):
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[0] in (chaser, f"{chaser} chaser")
        assert cells[1:] == [f"{iv[chaser][p]['mean']:.3f}" for p in preys], chaser
    drop = iv["paper"]["straight"]["mean"] - iv["paper"]["learned"]["mean"]
    assert f"takes {drop:.3f} off the paper controller" in readme
    held = iv["learned"]["learned"]["mean"]
    assert f"the learned chaser holds {held:.3f} against it" in readme
    assert iv["paper"]["learned"]["mean"] < held < iv["orbit"]["learned"]["mean"]  # above paper, below orbit
    assert iv["kalman"]["learned"]["mean"] < held
    hover = json.loads((ROOT / "docs/results/game_hover_free.json").read_text())["in_view"]
    assert all(f"{cell['mean']:.3f}" == "1.000" for row in hover.values() for cell in row.values())
