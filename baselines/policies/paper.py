"""The paper's controller (Ariyur & Fregene, ACC 2008, Section IV) as a policy."""

from __future__ import annotations

from typing import Any

import numpy as np

from baselines.policies.base import AltitudeLaw, ChasePolicy, own_altitude, tracking_waypoint
from baselines.policies.tracker import PreyTracker


class PaperController(ChasePolicy):
    """FIR predictor, tracking law (7) and altitude law (12) of the paper.

    Each step:

    1. eq. (9): the acceleration ``a_hat`` from the FIR ``c = (17, 8, 4, 2, 1)/32`` on the
       measured velocities (:func:`baselines.policies.estimation.fir_acceleration`; where fewer
       than two measurements are usable the previous estimate is held);
    2. eq. (10): the newest valid measurement propagated over its actual age with ``a_hat`` held
       constant (:func:`~baselines.policies.estimation.predict_over_delay`), the estimate of the
       prey's current position and velocity;
    3. the corrected law (7), ``x_ref = x_p + tau_x v_p + tau_x tau_v a_p``
       (:func:`~baselines.policies.base.tracking_waypoint`; derivation in ``docs/model.md``,
       "Tracking law (7), derived": the printed (7) is garbled), on the estimates;
    4. the altitude law (12) on the ESTIMATED planar error with gain ``gamma``
       (:class:`~baselines.policies.base.AltitudeLaw`).

    When no measurement is valid in the whole observation window (a long dropout, or a
    FOV-gated sensor that lost the prey) the previous estimate is propagated with the same double
    integrator, ``x += T v``, ``v += T a_hat``, and moved into the chaser's new frame.

    Args:
        env: the env it will act in (single or vector, wrapped or not) or its ``ChaseConfig``.
        gamma: altitude-law gain (paper: 1).
    """

    name = "paper"

    def __init__(self, env: Any, gamma: float = 1.0) -> None:
        super().__init__(env)
        cfg = self.config
        self.tau_x, self.tau_v = cfg.tau_x, cfg.tau_v
        self.altitude = AltitudeLaw(cfg, gamma)
        self.tracker = PreyTracker(cfg, "paper")  # eqs. (9)-(10), carried through dropouts

    @property
    def gamma(self) -> float:
        return self.altitude.gamma

    def _allocate(self, n: int) -> None:
        self.tracker.allocate(n)
        self.altitude.allocate(n)

    def _start(self, idx: np.ndarray, obs: np.ndarray) -> None:
        self.tracker.start(idx, obs)
        self.altitude.start(idx, own_altitude(obs))

    def _control(self, obs, start, shift):
        est = self.tracker.step(obs, start, shift)
        self.last_estimate = est  # (the tracker's copies, the caller's to keep)
        wp = np.empty((obs.shape[0], 3))
        wp[:, :2] = tracking_waypoint(est["pos"], est["vel"], est["acc"], self.tau_x, self.tau_v)
        # Planar error: estimated prey position minus the chaser's (0 in this frame).
        wp[:, 2] = self.altitude.step(est["pos"], own_altitude(obs))
        return wp, est["pos"]
