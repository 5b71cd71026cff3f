"""Shared fixtures: headless rendering, quiet plotting, and the env ids."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("MPLBACKEND", "Agg")

import pytest  # noqa: E402

import uav_chase_env  # noqa: E402,F401  (registers the ids)

HOVER = "uav_chase_env/HoverChase-v0"
FIXED = "uav_chase_env/FixedWingChase-v0"
IDS = (HOVER, FIXED)


def one_line_error(capsys) -> str:
    """What a CLI wrote to stderr, after checking it is the one ``error:`` line (no traceback)."""
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err, err
    return err


@pytest.fixture(params=IDS, ids=["hover", "fixed_wing"])
def env_id(request):
    return request.param
