"""The plain-float shortcuts of the hot path give numpy's and scipy's own bits."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from uvs.geometry import euler_to_matrix, motion, rotvec_matrix
from uvs.vectors import mean_rows, norm
from uvs.vision.affine import fixation_point


@pytest.mark.parametrize("size", [0.0, 1e-7, 1e-4, 9e-4, 1e-3, 1.1e-3, 0.05, 1.0, 3.0, 7.0])
def test_rotvec_matrix_is_scipys_bit_for_bit(size):
    rng = np.random.default_rng(int(size * 1e7) % 2**32)
    for _ in range(500):
        v = rng.normal(size=3)
        v = v / np.linalg.norm(v) * size * rng.uniform(0.5, 1.5)
        np.testing.assert_array_equal(rotvec_matrix(v.tolist()),
                                      Rotation.from_rotvec(v).as_matrix())


def test_euler_to_matrix_is_scipys_bit_for_bit():
    """Every bit, signed zeros too (``tobytes``), over random, whole-degree and special angles;
    a run imports no scipy for it."""
    rng = np.random.default_rng(7)
    special = [0.0, -0.0, 30.0, 45.0, 90.0, -90.0, 180.0, -180.0, 270.0, 360.0, 1e-9]
    angles = [rng.uniform(-400, 400, 3) for _ in range(4000)] \
        + [np.round(rng.uniform(-180, 180, 3)) for _ in range(2000)] \
        + [np.array(rng.choice(special, 3)) for _ in range(1000)]
    for a in angles:
        want = Rotation.from_euler("xyz", a, degrees=True).as_matrix()
        assert euler_to_matrix(a).tobytes() == want.tobytes(), a


def test_motion_rotates_by_degrees():
    m = motion([1.0, 2.0, 3.0], [0.0, 0.0, 90.0])
    np.testing.assert_allclose(m[:3, :3] @ [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(m[:3, 3], [1.0, 2.0, 3.0])


def test_norm_and_mean_rows_are_numpys_bit_for_bit():
    rng = np.random.default_rng(3)
    for n in range(1, 30):
        v = rng.normal(size=n) * 10.0 ** rng.uniform(-8, 8)
        assert norm(v) == np.linalg.norm(v)
        assert norm(v[::2]) == np.linalg.norm(v[::2])  # a strided view
        a = rng.normal(size=(n, 2)) * 10.0 ** rng.uniform(-3, 3)
        np.testing.assert_array_equal(mean_rows(a), a.mean(axis=0))
        centroids = list(a[: n % 4 + 1])
        np.testing.assert_array_equal(fixation_point(centroids), np.mean(centroids, axis=0))
    assert np.isnan(norm(np.array([1.0, np.nan])))  # a lost landmark's omega


def test_cross_and_look_at_are_numpys_bit_for_bit():
    from uvs.geometry import cross, look_at

    rng = np.random.default_rng(5)
    for _ in range(2000):
        a, b = rng.normal(size=3) * 100, rng.normal(size=3)
        np.testing.assert_array_equal(cross(a.tolist(), b.tolist()), np.cross(a, b))
        pos, at = rng.normal(size=3) * 50, rng.normal(size=3)
        z = (at - pos) / np.linalg.norm(at - pos)
        up = np.array([0.0, -1.0, 0.0])
        down = -(up - np.dot(up, z) * z)
        y = down / np.linalg.norm(down)
        np.testing.assert_array_equal(look_at(pos, at)[:3, :3],
                                      np.column_stack([np.cross(y, z), y, z]))


def test_euler_to_matrix_is_scipys_and_a_fresh_array():
    from uvs.geometry import euler_to_matrix

    m = euler_to_matrix([10.0, -20.0, 30.0])
    np.testing.assert_array_equal(
        m, Rotation.from_euler("xyz", [10.0, -20.0, 30.0], degrees=True).as_matrix())
    m[0, 0] = 99.0  # the caller's copy: the next call is not changed by it
    assert euler_to_matrix((10, -20, 30))[0, 0] != 99.0
