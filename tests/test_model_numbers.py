"""``scripts/model_numbers.py`` prints the figures of ``docs/model.md``, and the page quotes them."""

from __future__ import annotations

import contextlib
import io
import math
import runpy
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "scripts" / "model_numbers.py"
MODEL_MD = ROOT / "docs" / "model.md"


@pytest.fixture(scope="module")
def script():
    return runpy.run_path(str(SCRIPT))


@pytest.fixture(scope="module")
def output(script):
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert script["main"]() == 0
    return buf.getvalue()


def test_error_matrix_is_the_closed_loop_of_law_7_and_eq_2(script):
    # One step of eq. (2) toward the derived waypoint x_ref = x_p + tau_x v_p (a_p = 0) must move
    # the error (dx, dv) exactly by the printed matrix.
    from uav_chase_env.config import ChaseConfig
    from uav_chase_env.core import chaser, params

    cfg = ChaseConfig.from_kwargs("hover", accel_max=1e9, speed_max=1e9)
    p = params.from_config(cfg)
    xp, vp = np.array([3.0, -2.0]), np.array([4.0, 1.0])
    dx, dv = np.array([1.5, -0.5]), np.array([0.3, 0.2])
    pos, vel = np.r_[xp + dx, 30.0][None], np.r_[vp + dv, 0.0][None]
    wp = np.r_[xp + cfg.tau_x * vp, 30.0][None]
    new_pos, new_vel = chaser.hover_step(pos, vel, wp, None, p)
    e = script["error_matrix"](cfg.dt, cfg.tau_x, cfg.tau_v)
    want = e @ np.stack([dx, dv])
    np.testing.assert_allclose(new_pos[0, :2] - (xp + cfg.dt * vp), want[0], atol=1e-12)
    np.testing.assert_allclose(new_vel[0, :2] - vp, want[1], atol=1e-12)


def test_the_stability_condition_is_exact_only_for_a_complex_pair(script):
    radius = script["spectral_radius"]
    tv = 0.5
    for tx in (0.25, 1.0, 1.9):  # tau_x < 4 tau_v: stable iff T < tau_x
        assert radius(script["error_matrix"](0.99 * tx, tx, tv)) < 1.0
        assert radius(script["error_matrix"](1.01 * tx, tx, tv)) > 1.0
    assert radius(script["error_matrix"](2.0, 5.0, tv)) > 1.0  # T < tau_x, yet unstable


def test_the_printed_figures(output):
    for line in ("|lambda| = sqrt(1 - T/tau_v + T^2/(tau_x tau_v)) = 0.9381",
                 "G = sum h^2 = 392/1024 = 0.3828",
                 "T = 0.1 s: std of a_hat 13.83 m/s^2",
                 "minimum turn radius v_min^2/a_max = 62.5 m",
                 "footprint radius at z = 30 m: 51.96 m",
                 "(v_min + v_t)^2/a_max = 105.6 m"):
        assert line in output
    assert f"{math.sqrt(1 - 0.1 / 0.5 + 0.01 / 0.125):.4f}" == "0.9381"


def test_model_md_carries_the_printed_parameter_table(output):
    table = output[output.index("| field |"):].strip().splitlines()
    page = MODEL_MD.read_text()
    missing = [row for row in table if row not in page]
    assert missing == []
