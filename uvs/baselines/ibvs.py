"""CALIBRATED BASELINE: classical image-based visual servoing (IBVS), as in ViSP and Corke's
Machine Vision Toolbox. It is the one controller in uvs that uses ground truth: the focal
length and the true depth of every point (Corke's ``IBVS`` with ``depth=None``), for the
analytic interaction matrix. It exists to be compared against, never to be mistaken for the
uncalibrated methods.

The control law is the exponential decrease of the error, ``v = -lambda pinv(L) e``, with a
constant gain or ViSP's adaptive gain ``lambda(x) = (l0 - linf) exp(-slope x / (l0 - linf)) +
linf`` of ``x = max |pinv(L) e|``: vpServo evaluates it on the infinity norm of the vector it
then scales, not on the feature error (on the feature error the ViSP tutorial converges in
49 iterations, not ViSP's documented 91).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from uvs.geometry import apply, invert, rotvec_matrix, transform


def interaction_matrix(xy: np.ndarray, depth: np.ndarray) -> np.ndarray:
    """(2N, 6) interaction matrix of N points in normalised image coordinates at ``depth``:
    d(x, y)/dt = L (v, omega) for the camera's velocity in its own frame."""
    rows = []
    for (x, y), z in zip(xy, depth, strict=True):
        rows.append([-1 / z, 0, x / z, x * y, -(1 + x * x), y])
        rows.append([0, -1 / z, y / z, 1 + y * y, -x * y, -x])
    return np.array(rows)


@dataclass(frozen=True)
class Gain:
    """Constant gain, or ViSP's adaptive gain when ``adaptive``."""

    value: float = 0.08
    adaptive: bool = False
    at_zero: float = 4.0
    at_infinity: float = 0.4
    slope: float = 30.0

    def __call__(self, direction: np.ndarray) -> float:
        """The gain for ``direction = pinv(L) e`` (vpServo's ``lambda(e1)``)."""
        error = direction
        if not self.adaptive:
            return self.value
        x = float(np.abs(error).max())
        span = self.at_zero - self.at_infinity
        return span * np.exp(-self.slope * x / span) + self.at_infinity


def control_law(lmat: np.ndarray, error: np.ndarray, gain: Gain) -> np.ndarray:
    """The camera velocity (v, omega) of the exponential decrease of the feature ``error``:
    ``-lambda pinv(L) e``, with ``lambda`` from ``gain`` (constant or adaptive)."""
    direction = np.linalg.pinv(lmat) @ error
    return -gain(direction) * direction


def exponential_map(velocity: np.ndarray, dt: float) -> np.ndarray:
    """``cam_new2cam``: the rigid motion of constant velocity (v, omega) over ``dt`` (SE(3)
    exponential, as ViSP's vpExponentialMap::direct)."""
    v, w = np.asarray(velocity[:3], float) * dt, np.asarray(velocity[3:], float) * dt
    theta = float(np.linalg.norm(w))
    rot = rotvec_matrix(w.tolist())  # scipy's from_rotvec(w).as_matrix(), bit for bit
    if theta < 1e-12:
        return transform(rot, v)
    k = np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
    jac = (np.eye(3) + (1 - np.cos(theta)) / theta ** 2 * k
           + (theta - np.sin(theta)) / theta ** 3 * k @ k)
    return transform(rot, jac @ v)


def saturate(velocity: np.ndarray, limits: np.ndarray) -> np.ndarray:
    """Scale a velocity uniformly so that no component exceeds its limit (ViSP's
    vpRobot::saturateVelocities, which its simulated camera applies: 0.2 m/s, 0.7 rad/s)."""
    ratio = float(np.max(np.abs(velocity) / limits))
    return velocity / ratio if ratio > 1.0 else velocity


VISP_LIMITS = np.array([0.2, 0.2, 0.2, 0.7, 0.7, 0.7])


def delta_motion(velocity: np.ndarray) -> np.ndarray:
    """``cam_new2cam`` of a differential motion, first order then re-orthonormalised (Corke's
    ``SE3.Delta``, as his ``IBVS`` class applies each step)."""
    d = np.asarray(velocity, float)
    m = np.eye(4)
    m[:3, :3] += np.array([[0, -d[5], d[4]], [d[5], 0, -d[3]], [-d[4], d[3], 0]])
    m[:3, 3] = d[:3]
    u, _s, vt = np.linalg.svd(m[:3, :3])
    m[:3, :3] = u @ vt
    return m


def normalised(points_world: np.ndarray, cam2world: np.ndarray) -> tuple[np.ndarray, ...]:
    """Normalised image coordinates (N, 2) and depths (N,) of world points."""
    pc = apply(invert(cam2world), points_world)
    return pc[:, :2] / pc[:, 2:3], pc[:, 2]


@dataclass
class IbvsRun:
    steps: int
    converged: bool
    cam2world: np.ndarray
    errors: list[float]


def simulate(points_world: np.ndarray, cam2world: np.ndarray, desired_xy: np.ndarray,
             gain: Gain, step: Callable[[np.ndarray], np.ndarray],
             done: Callable[[np.ndarray, np.ndarray], bool], max_steps: int = 10000,
             desired_depth: np.ndarray | None = None) -> IbvsRun:
    """Run the IBVS loop with the current interaction matrix (true depths, or the desired
    depths when ``desired_depth`` is given); ``step(v)`` gives the camera motion of one
    iteration and ``done(xy, error)`` says when to stop."""
    pose = cam2world.copy()
    errors = []
    for k in range(max_steps):
        xy, z = normalised(points_world, pose)
        e = (xy - desired_xy).ravel()
        errors.append(float(np.linalg.norm(e)))
        if done(xy, e):
            return IbvsRun(k, True, pose, errors)
        v = control_law(interaction_matrix(xy, z if desired_depth is None else desired_depth),
                        e, gain)
        pose = pose @ step(v)
    return IbvsRun(max_steps, False, pose, errors)
