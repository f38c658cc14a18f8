"""A redundant arm's secondary task: joint-limit avoidance in the null space of the
*estimated* Jacobian, from the arm's own joint readings and limits (after ViSP's
``vpServo::secondaryTaskJointLimitAvoidance``, in a form of its own).

A joint within ``ZONE`` of its range from a limit is pushed away from it, the harder the
closer, by up to its step limit; the push is projected onto the directions the estimated
Jacobian says leave the image unchanged. The camera has six degrees of freedom, so of ``k``
servoed joints at least ``k - 6`` (with fixation ``k - 4``) are such directions whatever the
estimate's numerical rank.
"""

from __future__ import annotations

import numpy as np

ZONE = 0.2  # fraction of a joint's range, from either limit, where the push starts
RANK_TOL = 1e-6  # singular values below this fraction of the largest count as zero


def limit_push(joints: np.ndarray, limits: np.ndarray, step_limit: np.ndarray) -> np.ndarray:
    """(k,) the wanted joint motion away from nearby limits (zero outside the zone)."""
    lo, hi = limits[:, 0], limits[:, 1]
    span = hi - lo
    finite = np.isfinite(span) & (span > 0)
    span = np.where(finite, span, 1.0)
    low_gap = (joints - lo) / span
    high_gap = (hi - joints) / span
    push = np.zeros_like(joints)
    near_low = finite & (low_gap < ZONE)
    near_high = finite & (high_gap < ZONE)
    push[near_low] = (ZONE - low_gap[near_low]) / ZONE
    push[near_high] -= (ZONE - high_gap[near_high]) / ZONE
    return np.clip(push, -1.0, 1.0) * step_limit


def null_space(jac: np.ndarray, scale: np.ndarray, dof: int) -> np.ndarray:
    """(k, d) orthonormal basis, in axis units normalised by ``scale``, of the directions the
    estimate ``jac`` (rows, k) maps to no image change; at least ``k - dof`` of them."""
    k = jac.shape[1]
    _, sv, vt = np.linalg.svd(jac * scale, full_matrices=True)
    rank = int(np.sum(sv > RANK_TOL * (sv[0] if sv.size else 0.0)))
    rank = min(rank, dof, k)
    return vt[rank:].T


def avoid_limits(jac: np.ndarray, scale: np.ndarray, joints: np.ndarray, limits: np.ndarray,
                 step_limit: np.ndarray, dof: int) -> np.ndarray:
    """(k,) joint motion (axis units) away from the limits that the estimate says the camera
    does not see: the push projected onto the estimated null space."""
    push = limit_push(joints, limits, step_limit)
    if not np.any(push):
        return np.zeros_like(push)
    basis = null_space(jac, scale, dof)
    if basis.shape[1] == 0:
        return np.zeros_like(push)
    return scale * (basis @ (basis.T @ (push / scale)))
