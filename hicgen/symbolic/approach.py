"""Joint-space inverse dynamics of the approach phase (seed, 'Approaching phase')."""

from __future__ import annotations


def approach_tau(B, h, qd, q_d, qd_d, qdd_d, q, K_p, K_d):
    """tau = h + B (qdd_d + K_d (qd_d - qd) + K_p (q_d - q)), h = C qdot [+ G]."""
    return h + B @ (qdd_d + K_d * (qd_d - qd) + K_p * (q_d - q))
