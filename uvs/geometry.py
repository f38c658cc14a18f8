"""Poses as plain (4, 4) float64 arrays named by frames (``cam2world``); rotations in plain
floats by scipy's own operations (the same bits, ``tests/test_geometry.py``), so that a run
need not import scipy (0.5-0.6 s of a process, measured by `uvs run`)."""

from __future__ import annotations

import functools
import math

import numpy as np

from uvs.vectors import norm


def transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """Homogeneous (4, 4) transform from a (3, 3) rotation and a (3,) translation."""
    out = np.eye(4)
    out[:3, :3] = rotation
    out[:3, 3] = translation
    return out


def euler_to_matrix(degrees_xyz) -> np.ndarray:
    """(3, 3) rotation from extrinsic XYZ Euler angles in degrees."""
    return _euler(tuple(np.asarray(degrees_xyz, float).tolist())).copy()


@functools.lru_cache(maxsize=1024)
def _euler(degrees_xyz: tuple[float, ...]) -> np.ndarray:
    """The rotation of these angles, once per angles (a spec's poses and landmark planes are
    asked for at every run of a bench), by the operations of scipy's ``Rotation.from_euler(
    "xyz", angles, degrees=True).as_matrix()``: each angle's half-angle quaternion composed
    onto the last from the left, not normalised again."""
    ax, ay, az = np.deg2rad(np.asarray(degrees_xyz, float)).tolist()
    q = (math.sin(ax / 2), 0.0, 0.0, math.cos(ax / 2))
    q = _compose((0.0, math.sin(ay / 2), 0.0, math.cos(ay / 2)), q)
    q = _compose((0.0, 0.0, math.sin(az / 2), math.cos(az / 2)), q)
    return _quaternion_matrix(*q)


def _compose(p: tuple[float, ...], q: tuple[float, ...]) -> tuple[float, float, float, float]:
    """The quaternion product ``p q`` (x, y, z, w), its terms grouped as scipy groups them."""
    px, py, pz, pw = p
    qx, qy, qz, qw = q
    return (pw * qx + qw * px + (py * qz - pz * qy),
            pw * qy + qw * py + (pz * qx - px * qz),
            pw * qz + qw * pz + (px * qy - py * qx),
            pw * qw - (px * qx + py * qy + pz * qz))


def _quaternion_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    """(3, 3) rotation of the quaternion (x, y, z, w), as scipy's ``as_matrix`` computes it."""
    x2, y2, z2, w2 = x * x, y * y, z * z, w * w
    xy, zw, xz, yw, yz, xw = x * y, z * w, x * z, y * w, y * z, x * w
    return np.array([[x2 - y2 - z2 + w2, 2 * (xy - zw), 2 * (xz + yw)],
                     [2 * (xy + zw), -x2 + y2 - z2 + w2, 2 * (yz - xw)],
                     [2 * (xz - yw), 2 * (yz + xw), -x2 - y2 + z2 + w2]])


def look_at(position, target, up=(0.0, -1.0, 0.0)) -> np.ndarray:
    """``cam2world`` for a camera at ``position`` looking at ``target``.

    Camera frame: z along the optical axis, x right, y down in the image; ``up`` is the world
    direction shown as image-up. Raises ValueError for a zero-length view direction or an ``up``
    parallel to it.
    """
    position = np.asarray(position, float)
    z = np.asarray(target, float) - position
    if norm(z) < 1e-12:
        raise ValueError("look_at coincides with the position (zero-length view direction)")
    z /= norm(z)
    up = np.asarray(up, float)
    down = -(up - np.dot(up, z) * z)
    if norm(down) < 1e-9 * max(1.0, norm(up)):
        raise ValueError("up is parallel to the view direction")
    y = down / norm(down)
    return transform(np.column_stack([cross(y.tolist(), z.tolist()), y, z]), position)


def cross(a: list[float], b: list[float]) -> list[float]:
    """a x b of two 3-vectors in plain floats: ``np.cross``'s products and differences, the
    same bits (1 us against 20)."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def invert(a2b: np.ndarray) -> np.ndarray:
    """Inverse of a rigid (4, 4) transform: ``b2a``."""
    r = a2b[:3, :3]
    return transform(r.T, -r.T @ a2b[:3, 3])


def apply(a2b: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Map (N, 3) points from frame a to frame b."""
    return points @ a2b[:3, :3].T + a2b[:3, 3]


def motion(translation, rotation_deg) -> np.ndarray:
    """(4, 4) rigid motion: translation plus a rotation vector given in degrees."""
    rot = rotvec_matrix(np.deg2rad(np.asarray(rotation_deg, float)).tolist())
    return transform(rot, np.asarray(translation, float))


def rotvec_matrix(rotvec: list[float]) -> np.ndarray:
    """(3, 3) rotation of a rotation vector (radians), in plain floats: the same operations as
    scipy's ``Rotation.from_rotvec(v).as_matrix()`` (the half-angle quaternion, its Taylor
    series below 1e-3 rad), so the same bits (tests/test_geometry.py), in 3 us against 31.
    """
    a, b, c = rotvec
    angle = math.sqrt(a * a + b * b + c * c)
    if angle <= 1e-3:
        angle2 = angle * angle
        scale = 0.5 - angle2 / 48 + angle2 * angle2 / 3840
    else:
        scale = math.sin(angle / 2) / angle
    return _quaternion_matrix(scale * a, scale * b, scale * c, math.cos(angle / 2))


def rotation_angle_deg(a2world: np.ndarray, b2world: np.ndarray) -> float:
    """Angle in degrees of the relative rotation between two poses."""
    rel = a2world[:3, :3].T @ b2world[:3, :3]
    cos = np.clip((np.trace(rel) - 1.0) / 2.0, -1.0, 1.0)
    return float(np.degrees(np.arccos(cos)))


def position_error(a2world: np.ndarray, b2world: np.ndarray) -> float:
    """Distance between two poses' origins."""
    return float(np.linalg.norm(a2world[:3, 3] - b2world[:3, 3]))


def quaternion(rotation: np.ndarray) -> list[float]:
    """(x, y, z, w) unit quaternion of a (3, 3) rotation (Shepperd's method), in plain floats.

    scipy's Rotation.from_matrix costs 65 us a call (the log needs one a move); on numpy
    scalars this took 2.8 us, on floats 1.1 us, and plain floats also encode faster.
    """
    (a, b, c), (d, e, f), (g, h, i) = np.asarray(rotation, float).tolist()
    tr = a + e + i
    if tr > 0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q = [(h - f) / s, (c - g) / s, (d - b) / s, s / 4]
    elif a > e and a > i:
        s = 2.0 * math.sqrt(1.0 + a - e - i)
        q = [s / 4, (b + d) / s, (c + g) / s, (h - f) / s]
    elif e > i:
        s = 2.0 * math.sqrt(1.0 + e - a - i)
        q = [(b + d) / s, s / 4, (f + h) / s, (c - g) / s]
    else:
        s = 2.0 * math.sqrt(1.0 + i - a - e)
        q = [(c + g) / s, (f + h) / s, s / 4, (d - b) / s]
    n = math.sqrt(sum(v * v for v in q))
    return [v / n for v in q]
