"""The paper's prey estimator: FIR acceleration, eq. (9), and prediction over the delay, eq. (10).

Both are pure, batch-first functions of measurement arrays, so they can be tested exactly.

Eq. (9) (Ariyur & Fregene, ACC 2008): the acceleration is a weighted average of the ``m = 5``
most recent finite differences of the measured velocity,

    a_hat = (1/T) sum_{i=1..m} c_i (v_meas(j-i+1) - v_meas(j-i)),   c = (17, 8, 4, 2, 1) / 32,

``j`` the newest measurement. The weights sum to 1, so for a velocity that changes linearly every
difference equals ``T a`` and the estimate is exactly ``a``. We divide each difference by the
actual time between its two captures (from the observation's ages) instead of by ``T``: this is
eq. (9) when measurements are one step apart, and stays exact for a linearly changing velocity
when dropouts or delay jitter make the spacing uneven. With fewer than ``m`` usable differences
the available weights are renormalised to sum to 1.

Eq. (10): with the acceleration held constant, the double integrator of eq. (1),
``x(k+1) = x(k) + T v(k)``, ``v(k+1) = v(k) + T a``, propagates a measurement ``n`` steps old to
now as ``(x, v)(k) = A^n (x, v)(k-n) + sum_{i=0}^{n-1} A^i b a`` with ``A = [[I, T I], [0, I]]``,
``b = (0, T I)``. Since ``A^i b = (i T^2, T)``, the sum is ``(T^2 n(n-1)/2, n T)``:

    x(k) = x_meas + n T v_meas + T^2 a n (n - 1) / 2,    v(k) = v_meas + n T a.

(The printed index ``m`` in (10) stands for the delay ``n``.) Written with the measurement's age
``tau = n T`` this is ``x = x_meas + tau v_meas + a tau (tau - T) / 2``; we use each measurement's
actual age from the observation, which also covers jitter and a newest-valid measurement that is
older than the nominal delay (dropouts). For a noise-free prey with constant acceleration the
prediction is exact.
"""

from __future__ import annotations

import numpy as np

from uav_chase_env.core import observation

#: Paper's FIR weights c_1..c_5 of eq. (9), newest difference first.
FIR_WEIGHTS = np.array([17.0, 8.0, 4.0, 2.0, 1.0]) / 32.0


def fir_taps(weights: np.ndarray = FIR_WEIGHTS) -> np.ndarray:
    """Eq. (9) as a filter of the velocity samples: ``T a_hat = sum_k h_k v_meas(j - k)``.

    Each sample enters two neighbouring differences with opposite signs, so
    ``h = (c_1, c_2 - c_1, ..., c_m - c_{m-1}, -c_m)`` (``m + 1`` taps, summing to 0: a constant
    velocity gives no acceleration).
    """
    c = np.asarray(weights, dtype=np.float64)
    return np.r_[c[0], c[1:] - c[:-1], -c[-1]]


def fir_noise_gain(weights: np.ndarray = FIR_WEIGHTS) -> float:
    """Variance amplification ``G = sum_k h_k^2`` of eq. (9) (dimensionless).

    With independent velocity noise of variance ``s^2`` per axis and sample, the estimate's
    noise has variance ``G s^2 / T^2`` per axis: its standard deviation grows as ``1 / T``.
    """
    return float(np.sum(fir_taps(weights) ** 2))


def measurement_slots(obs: np.ndarray, history_len: int) -> dict[str, np.ndarray]:
    """Split observations ``(N, D)`` into the measurement slot arrays (newest delivery first).

    Returns:
        dict with ``pos`` ``(N, H, 2)`` (prey position relative to the chaser's current planar
        position), ``vel`` ``(N, H, 2)``, ``valid`` ``(N, H)`` bool and ``age`` ``(N, H)`` [s].
    """
    s = observation.slot_view(np.asarray(obs, dtype=np.float64), history_len)
    o = observation
    return {"pos": s[..., o.REL_X : o.REL_Y + 1], "vel": s[..., o.MEAS_VX : o.MEAS_VY + 1],
            "valid": s[..., o.MEAS_VALID] > 0.5, "age": s[..., o.MEAS_AGE]}


def sort_by_capture(age: np.ndarray, valid: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Order of the slots from the newest capture to the oldest, valid ones first.

    Measurements with the same capture step as a newer-delivered one (possible with delay jitter)
    are dropped from the order's valid part, so consecutive valid entries never share a capture
    time and their difference quotient is defined.

    Args:
        age: ``(N, H)`` slot ages [s].
        valid: ``(N, H)`` validity.
        dt: sampling time T [s].

    Returns:
        ``order`` ``(N, H)`` slot indices and ``ok`` ``(N, H)``: whether ``order[:, j]`` is a
        usable (valid, distinct-capture) measurement.
    """
    n, h = age.shape
    if valid.all() and (age[:, 1:] - age[:, :-1] > 0.5 * dt).all():
        # Common case (no dropout, no jitter): already newest capture first, all distinct.
        return np.broadcast_to(np.arange(h), (n, h)), valid
    steps = np.rint(age / dt).astype(np.int64)
    key = np.where(valid, steps, np.iinfo(np.int64).max // 4)
    order = np.argsort(key, axis=1, kind="stable")
    k_sorted = np.take_along_axis(key, order, axis=1)
    v_sorted = np.take_along_axis(valid, order, axis=1)
    dup = np.zeros((n, h), dtype=bool)
    dup[:, 1:] = k_sorted[:, 1:] == k_sorted[:, :-1]
    ok = v_sorted & ~dup
    # Move duplicates behind the usable ones (stable, so capture order is kept).
    reorder = np.argsort(~ok, axis=1, kind="stable")
    return np.take_along_axis(order, reorder, axis=1), np.take_along_axis(ok, reorder, axis=1)


def gather_slots(
    slots: dict[str, np.ndarray], order: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``pos`` ``(N, H, 2)``, ``vel`` ``(N, H, 2)`` and ``age`` ``(N, H)`` of ``slots`` in ``order``."""
    n, h = order.shape
    if (order == np.arange(h)).all():
        return slots["pos"], slots["vel"], slots["age"]  # nothing to reorder
    rows = np.arange(n)[:, None]
    return slots["pos"][rows, order], slots["vel"][rows, order], slots["age"][rows, order]


def fir_acceleration(
    vel: np.ndarray, age: np.ndarray, ok: np.ndarray, weights: np.ndarray = FIR_WEIGHTS
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (9): weighted average of velocity difference quotients, newest first.

    Args:
        vel: ``(N, M, 2)`` measured velocities ordered newest capture first.
        age: ``(N, M)`` their ages [s] (increasing along the axis where ``ok``).
        ok: ``(N, M)`` usable flags; usable entries must come first (see :func:`sort_by_capture`).
        weights: the FIR weights ``c`` (length ``m``; uses up to ``m + 1`` measurements).

    Returns:
        ``a_hat`` ``(N, 2)`` and ``has`` ``(N,)``: False where fewer than two usable measurements
        exist (``a_hat`` is 0 there; the caller decides what to hold).
    """
    m = min(len(weights), vel.shape[1] - 1)
    if m < 1:
        return np.zeros((vel.shape[0], 2)), np.zeros(vel.shape[0], dtype=bool)
    gap = age[:, 1 : m + 1] - age[:, :m]  # time between consecutive captures [s], > 0 where used
    use = ok[:, : m + 1]
    pair = use[:, :m] & use[:, 1 : m + 1]
    safe_gap = np.where(pair, gap, 1.0)
    quot = (vel[:, :m] - vel[:, 1 : m + 1]) / safe_gap[..., None]
    w = np.where(pair, weights[None, :m], 0.0)
    wsum = w.sum(axis=1)
    has = wsum > 0
    a = np.einsum("nm,nmd->nd", w, quot) / np.where(has, wsum, 1.0)[:, None]
    return a, has


def predict_over_delay(
    pos: np.ndarray, vel: np.ndarray, acc: np.ndarray, age: np.ndarray, dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (10): propagate a measurement of age ``age`` to now with ``acc`` held constant.

    ``x = pos + age vel + acc age (age - T) / 2``, ``v = vel + age acc`` (the discrete double
    integrator of eq. (1) over ``n = age / T`` steps).

    Args:
        pos, vel, acc: ``(N, 2)``.
        age: ``(N,)`` [s].
        dt: sampling time T [s].

    Returns:
        Current position and velocity estimates, each ``(N, 2)``.
    """
    tau = age[:, None]
    return pos + tau * vel + acc * (tau * (tau - dt) / 2.0), vel + tau * acc


def paper_estimate(
    obs: np.ndarray, history_len: int, dt: float, acc_fallback: np.ndarray | None = None
) -> dict[str, np.ndarray]:
    """The paper's current-state estimate from observations ``(N, D)``: eq. (9) then eq. (10).

    Args:
        obs: ``(N, D)`` observations.
        history_len: H.
        dt: sampling time T [s].
        acc_fallback: ``(N, 2)`` acceleration to use where eq. (9) has fewer than two usable
            measurements (the caller's previous estimate); zeros if ``None``.

    Returns:
        dict with ``pos`` ``(N, 2)`` (current prey position relative to the chaser), ``vel``,
        ``acc`` ``(N, 2)``, ``has_meas`` ``(N,)`` (any usable slot; where False ``pos``/``vel``
        are meaningless and the caller must propagate its own estimate) and ``has_acc``.
    """
    s = measurement_slots(obs, history_len)
    order, ok = sort_by_capture(s["age"], s["valid"], dt)
    pos, vel, age = gather_slots(s, order)
    acc, has_acc = fir_acceleration(vel, age, ok)
    if acc_fallback is not None:
        acc = np.where(has_acc[:, None], acc, acc_fallback)
    p, v = predict_over_delay(pos[:, 0], vel[:, 0], acc, age[:, 0], dt)
    return {"pos": p, "vel": v, "acc": acc, "has_meas": ok[:, 0], "has_acc": has_acc}


def tracked_estimate(
    obs: np.ndarray,
    history_len: int,
    dt: float,
    pos: np.ndarray,
    vel: np.ndarray,
    acc: np.ndarray,
    start: np.ndarray,
    shift: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The paper's estimate carried through dropouts: one step of the controllers' tracker.

    Where the observation holds a usable measurement, :func:`paper_estimate` (eqs. 9-10, with
    ``acc`` held where eq. (9) has too few measurements). Elsewhere the previous estimate
    ``(pos, vel, acc)`` is propagated with the double integrator, ``x += T v``, ``v += T a``,
    and moved into the chaser's new frame (``- shift``, the chaser's planar displacement); at an
    episode ``start`` there is nothing to propagate and the previous values are kept.

    Returns:
        The new ``pos``, ``vel``, ``acc``, each ``(N, 2)``.
    """
    prop_pos = np.where(start[:, None], pos, pos + dt * vel - shift)
    prop_vel = np.where(start[:, None], vel, vel + dt * acc)
    est = paper_estimate(obs, history_len, dt, acc_fallback=acc)
    has = est["has_meas"][:, None]
    return np.where(has, est["pos"], prop_pos), np.where(has, est["vel"], prop_vel), est["acc"]
