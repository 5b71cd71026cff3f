"""FOV-based reward terms (batch-first) and their weighted sum.

Geometry (paper, Section II): a nadir camera with full cone angle alpha sees the ground disc of
radius ``r = z tan(alpha / 2)`` under the chaser. The paper's cost (11) is
``J = 2 |dx|^2 / (z^2 tan^2(alpha / 2)) = 2 (d / r)^2``: ``J < 1`` means the prey is inside the
circle of radius ``r / sqrt(2)`` (the square inscribed in the footprint), ``J <= 2`` that it is in
view at all.

Terms (each reported raw in ``info["reward_terms"]``; the reward is ``sum_k w_k term_k``):

* ``in_view``: 1 if ``d <= r`` else 0.
* ``fov_cost``: ``-min(J, J_CAP)``, the paper's J capped at 4 (d = sqrt(2) r) so that a lost
  prey does not dominate the return.
* ``altitude``: ``-(z - alt_min) / (alt_max - alt_min)``, in [-1, 0]: image resolution falls
  with altitude, so climbing must buy view.
* ``smoothness``: ``-|a_k - a_{k-1}|^2 / 12``, in [-1, 0] (12 is the largest squared jump in
  ``[-1, 1]^3``).
"""

from __future__ import annotations

J_CAP = 4.0
TERMS = ("in_view", "fov_cost", "altitude", "smoothness")


def fov_cols(xp, cx, cy, cz, px, py, tan_half_fov):
    """Planar distance ``d``, footprint radius ``r`` and the in-view flag, in column form."""
    d = xp.hypot(cx - px, cy - py)
    r = cz * tan_half_fov
    return d, r, d <= r


def term_values_cols(xp, d, r, in_fov, z, a, last_a, alt_min, alt_band) -> tuple:
    """The raw reward terms in column form, a tuple in ``TERMS`` order (``a`` and ``last_a`` are
    3-tuples of columns). A tuple, not a dict, so that it also compiles with Numba."""
    ratio = d / r
    jx, jy, jz = a[0] - last_a[0], a[1] - last_a[1], a[2] - last_a[2]
    return (
        xp.to_float(in_fov),
        -xp.minimum(2.0 * ratio * ratio, J_CAP),
        -(z - alt_min) / alt_band,
        # (x + z) + y: the summation order of the earlier einsum, kept so results are unchanged
        -((jx * jx + jz * jz) + jy * jy) / 12.0,
    )


def terms_cols(xp, d, r, in_fov, z, a, last_a, alt_min, alt_band) -> dict:
    """The raw reward terms in column form, ``{name: column}`` (see :func:`term_values_cols`)."""
    return dict(zip(TERMS, term_values_cols(xp, d, r, in_fov, z, a, last_a, alt_min, alt_band),
                    strict=True))


def combine_values(values: tuple, weights: tuple):
    """Weighted sum of the terms in ``TERMS`` order (columns or scalars, compiled alike); terms
    of weight 0 are skipped, so a NaN there cannot leak into the reward."""
    total = 0.0 * values[0]
    for q in range(len(TERMS)):
        if weights[q] != 0.0:
            total = total + weights[q] * values[q]
    return total
