import numpy as np
import pytest

from uvs.vision.affine import Affine, affine_from_invariants, affine_from_points, invariants

WIDTH = 640.0


def test_zero_at_identity():
    pts = np.random.default_rng(0).normal(size=(7, 2)) * 50
    omega = invariants(affine_from_points(pts, pts), WIDTH)
    np.testing.assert_allclose(omega, 0.0, atol=1e-12)


@pytest.mark.parametrize("omega", [
    [0.2, 0.0, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.1, 0.0, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.15, 0.0, 0.0, 0.0],
    [0.0, 0.0, 0.0, -0.12, 0.0, 0.0],
    [0.0, 0.0, 0.0, 0.0, 0.05, -0.03],
    [-0.3, 0.2, 0.1, 0.05, 0.02, 0.01],
])
def test_recovers_known_invariants_from_points(omega):
    rng = np.random.default_rng(1)
    target = rng.normal(size=(6, 2)) * 40 + [320, 240]
    aff = affine_from_invariants(np.array(omega), WIDTH)
    current = (target - target.mean(0)) @ aff.matrix.T + target.mean(0) + aff.translation
    np.testing.assert_allclose(invariants(affine_from_points(target, current), WIDTH), omega,
                               atol=1e-10)


def test_pure_scale_and_rotation_meaning():
    # scale s: div = 2(s - 1); rotation by theta: curl = 2 sin(theta)
    s, th = 1.1, 0.2
    m = s * np.eye(2)
    assert invariants(Affine(m, np.zeros(2)), WIDTH)[0] == pytest.approx(2 * (s - 1))
    r = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    om = invariants(Affine(r, np.zeros(2)), WIDTH)
    assert om[1] == pytest.approx(2 * np.sin(th))
    assert om[2] == pytest.approx(0) and om[3] == pytest.approx(0)


def test_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(50):
        omega = rng.uniform(-0.5, 0.5, 6)
        np.testing.assert_allclose(invariants(affine_from_invariants(omega, WIDTH), WIDTH), omega,
                                   atol=1e-12)
