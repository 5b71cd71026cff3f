"""A batch-first constant-acceleration Kalman filter for delayed, jittered, missing measurements.

Model (per planar axis; both axes share one covariance because the noise is isotropic): the
prey's discrete double integrator of eq. (1) with the acceleration as a random walk,

    x(k+1) = x(k) + T v(k),   v(k+1) = v(k) + T a(k),   a(k+1) = rho a(k) + w(k),
    w ~ N(0, q T),  q = accel_noise^2,

with ``rho = 1`` (constant acceleration, the default) or, optionally, ``rho = exp(-T/accel_tau)``
(Singer's manoeuvre model: the acceleration decays toward 0 with time constant ``accel_tau``,
which bounds the extrapolation through long dropouts),

measured as eq. (8): ``z = (x, v)(c) + nu``, ``nu ~ N(0, diag(pos_noise_var, vel_noise_var))``
(the env's public noise levels), captured at step ``c`` and delivered ``n`` (+ jitter) steps
later.

Delay handling. The filter is kept at the *settled* time ``s = k - n - n_jitter``: every
measurement captured at or before ``s`` has arrived by step ``k`` (the delay never exceeds
``n + n_jitter`` steps). Each step the filter advances one step and incorporates the measurements
captured at ``s``, so every measurement is used exactly once and in capture order, whatever the
jitter. (A measurement delivered ``history_len`` or more steps before its capture settles, which
happens only with ``n_jitter >= history_len``, has left the observation's window by then: the
filter keeps each slot that leaves the window, for the ``n_jitter - history_len + 1`` steps it
may still be needed.) The estimate of *now* is a copy advanced from ``s`` that also
incorporates the newer, not-yet-settled measurements (only with jitter), then predicted to
``k`` with the model (no measurement), which is eq. (10) with the filtered acceleration.
Dropouts and FOV-gated misses simply mean no update. Without jitter no measurement waits:
``s`` is the capture time of the newest one.

Frame. Observation positions are relative to the chaser's *current* position, which moves. The
filter runs in a frame fixed at the episode start: its origin offset ``O`` is the chaser's
planar position in that frame, advanced by the exact displacement between observations
(:func:`baselines.policies.base.chaser_displacement`).
"""

from __future__ import annotations

import numpy as np

from baselines.policies import estimation
from baselines.policies.base import check_number
from uav_chase_env.config import ChaseConfig

_R_FLOOR = 1e-6  # keeps the innovation covariance invertible for noise-free sensing


#: The capture step of an empty kept slot (no settled time ever equals it).
_NO_CAPTURE = np.iinfo(np.int64).min


class DelayedKalmanFilter:
    """Constant-acceleration Kalman filter over ``N`` sub-envs (see the module docstring).

    Args:
        cfg: the env configuration (``dt``, delay, jitter, noise variances, ``history_len``).
        accel_noise: ``sqrt(q)``, the acceleration random-walk intensity [m/s^2/sqrt(s)].
        init_pos_std, init_vel_std, init_acc_std: prior standard deviations at an episode start
            (before the first measurement) [m, m/s, m/s^2].
        accel_tau: ``None`` (constant acceleration) or the Singer acceleration time constant [s].
    """

    def __init__(
        self,
        cfg: ChaseConfig,
        accel_noise: float = 5.0,
        init_pos_std: float = 100.0,
        init_vel_std: float = 30.0,
        init_acc_std: float = 3.0,
        accel_tau: float | None = None,
    ) -> None:
        accel_noise = check_number("accel_noise", accel_noise, strict=True)
        init_pos_std = check_number("init_pos_std", init_pos_std, strict=True)
        init_vel_std = check_number("init_vel_std", init_vel_std, strict=True)
        init_acc_std = check_number("init_acc_std", init_acc_std, strict=True)
        T = cfg.dt
        self.dt = T
        self.rho = 1.0 if accel_tau is None else float(
            np.exp(-T / check_number("accel_tau", accel_tau, strict=True)))
        self.H = cfg.history_len
        self.n = cfg.n_delay
        self.n_jit = cfg.n_jitter
        # Slots kept after they leave the observation's window (see the module docstring).
        self.n_kept = max(0, self.n_jit - self.H + 1)
        self.F = np.array([[1.0, T, 0.0], [0.0, 1.0, T], [0.0, 0.0, self.rho]])
        self.Q = np.diag([0.0, 0.0, accel_noise**2 * T])
        self.R = np.diag([max(cfg.pos_noise_var, _R_FLOOR), max(cfg.vel_noise_var, _R_FLOOR)])
        self.P0 = np.diag([init_pos_std**2, init_vel_std**2, init_acc_std**2])
        self.allocate(0)

    # ------------------------------------------------------------------ state
    def allocate(self, n: int) -> None:
        self.X = np.zeros((n, 3, 2))  # (pos, vel, acc) x (x, y), frame fixed at episode start
        self.P = np.zeros((n, 3, 3))
        self.s = np.zeros(n, dtype=np.int64)  # settled capture step of X, P
        self.t = np.zeros(n, dtype=np.int64)  # steps since the episode start
        self.origin = np.zeros((n, 2))  # chaser planar position in the episode frame
        # Slots that left the window, newest first: capture step, validity, (pos, vel) x axes.
        self.kept_cap = np.full((n, self.n_kept), _NO_CAPTURE, dtype=np.int64)
        self.kept_valid = np.zeros((n, self.n_kept), dtype=bool)
        self.kept_z = np.zeros((n, self.n_kept, 2, 2))

    def start(self, idx: np.ndarray) -> None:
        """Begin episodes for sub-envs ``idx`` (the first observation comes with :meth:`step`)."""
        self.X[idx] = 0.0
        self.P[idx] = self.P0
        self.t[idx] = 0
        self.origin[idx] = 0.0
        self.s[idx] = np.iinfo(np.int64).min  # set from the first observation
        self.kept_cap[idx] = _NO_CAPTURE
        self.kept_valid[idx] = False

    # ------------------------------------------------------------------ filter steps
    def _predict(self, X: np.ndarray, P: np.ndarray, i: np.ndarray) -> None:
        """One model step for sub-envs ``i`` (all of them if ``i`` is ``None``)."""
        if i is None:
            X[:, 0] += self.dt * X[:, 1]  # x += T v (old v), then v += T a: eq. (1)
            X[:, 1] += self.dt * X[:, 2]
            if self.rho != 1.0:
                X[:, 2] *= self.rho
            P[:] = self.F @ P @ self.F.T + self.Q
        else:
            X[i] = self.F @ X[i]
            P[i] = self.F @ P[i] @ self.F.T + self.Q

    def _update(self, X: np.ndarray, P: np.ndarray, i: np.ndarray, z: np.ndarray) -> None:
        """Measurement update of sub-envs ``i`` with ``z`` ``(M, 2, 2)`` = (pos, vel) x axes."""
        Pi = P[i]
        PHt = Pi[:, :, :2]  # P H^T with H = [[1, 0, 0], [0, 1, 0]]
        S = Pi[:, :2, :2] + self.R
        K = PHt @ np.linalg.inv(S)
        X[i] = X[i] + K @ (z - X[i][:, :2, :])
        Pn = Pi - K @ Pi[:, :2, :]
        P[i] = 0.5 * (Pn + np.swapaxes(Pn, 1, 2))

    def _incorporate(self, X, P, s, cap, valid, z, i) -> None:
        """Update sub-envs ``i`` with every valid slot captured at their time ``s[i]``."""
        m = valid[i] & (cap[i] == s[i, None])  # (M, H)
        count = m.sum(axis=1)
        if count.max(initial=0) <= 1:  # the usual case: one batched update
            one = count == 1
            if one.any():
                j = i[one]
                self._update(X, P, j, z[j, m[one].argmax(axis=1)])
            return
        for h in range(cap.shape[1]):  # several measurements of one capture (delay jitter)
            if m[:, h].any():
                j = i[m[:, h]]
                self._update(X, P, j, z[j, h])

    def step(self, obs: np.ndarray, start: np.ndarray, shift: np.ndarray) -> dict[str, np.ndarray]:
        """Advance all sub-envs to the current observation and estimate the prey now.

        Args:
            obs: ``(N, D)`` observations.
            start: ``(N,)`` True where :meth:`start` was just called for this observation.
            shift: ``(N, 2)`` chaser displacement since the previous observation.

        Returns:
            dict with ``pos`` ``(N, 2)`` relative to the chaser, ``vel``, ``acc`` ``(N, 2)`` of
            the prey now, and ``pos_var`` ``(N,)`` (settled position variance per axis).
        """
        cont = ~start
        self.t[cont] += 1
        self.origin[cont] += shift[cont]
        s_slots = estimation.measurement_slots(obs, self.H)
        valid = s_slots["valid"]
        cap = self.t[:, None] - np.rint(s_slots["age"] / self.dt).astype(np.int64)
        z = np.empty(valid.shape + (2, 2))
        z[..., 0, :] = s_slots["pos"] + self.origin[:, None, :]
        z[..., 1, :] = s_slots["vel"]
        settled = self.t - self.n - self.n_jit
        window = (cap[:, -1], valid[:, -1], z[:, -1])  # the oldest slot, gone from the next window
        if self.n_kept:  # the slots kept from earlier windows follow the window's, older still
            cap = np.concatenate([cap, self.kept_cap], axis=1)
            valid = np.concatenate([valid, self.kept_valid], axis=1)
            z = np.concatenate([z, self.kept_z], axis=1)
        if start.any():
            # Start just before the oldest capture in view (or at the settled time if none).
            first = np.where(valid, cap, np.iinfo(np.int64).max).min(axis=1)
            self.s[start] = np.minimum(first[start] - 1, settled[start])
        every = np.arange(self.X.shape[0])
        while True:
            behind = self.s < settled
            if not behind.any():
                break
            i = every if behind.all() else np.flatnonzero(behind)
            self._predict(self.X, self.P, None if behind.all() else i)
            self.s[i] += 1
            self._incorporate(self.X, self.P, self.s, cap, valid, z, i)
        X = self.X
        if self.n_jit:
            X, P, s = self.X.copy(), self.P.copy(), self.s.copy()
            for _ in range(self.n_jit):
                self._predict(X, P, None)
                s += 1
                self._incorporate(X, P, s, cap, valid, z, every)
        if self.n_kept:
            for kept, new in zip((self.kept_cap, self.kept_valid, self.kept_z), window, strict=True):
                kept[:, 1:] = kept[:, :-1].copy()
                kept[:, 0] = new
        steps = self.t - self.s - self.n_jit  # from the filter's time to now (n without jitter)
        if self.rho == 1.0:  # eq. (10) with the filtered acceleration
            pos, vel = estimation.predict_over_delay(X[:, 0], X[:, 1], X[:, 2], steps * self.dt, self.dt)
            acc = X[:, 2].copy()
        else:
            Xp = X.copy()
            for _ in range(int(steps.max(initial=0))):
                m = steps > 0
                Xp[m] = self.F @ Xp[m]
                steps = steps - 1
            pos, vel, acc = Xp[:, 0], Xp[:, 1], Xp[:, 2]
        return {"pos": pos - self.origin, "vel": vel, "acc": acc, "pos_var": self.P[:, 0, 0].copy()}
