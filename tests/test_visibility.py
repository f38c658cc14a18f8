"""The view-keeping step (uvs.servo.visibility): the prediction of the landmarks' image
extents from omega, the shortening and bending of a move, and closed-loop runs at close range
that lose the landmark without it."""

import numpy as np
import pytest

from uvs.bench.trials import with_method
from uvs.layout import FeatureLayout
from uvs.runs.run import run_spec
from uvs.servo.visibility import Band, Extents, keep_in_view, reach
from uvs.spec.schema import load_spec, with_appearance
from uvs.spec.variants import parse_sweep, variants
from uvs.vision.projective import appearance_of

WIDTH, HEIGHT = 640, 480


def affine_view(target, matrix, shift):
    centre = target.mean(axis=0)
    return (target - centre) @ np.asarray(matrix).T + centre + shift


@pytest.mark.parametrize("appearance", ["affine", "projective"])
def test_point_motion_is_the_image_motion_of_a_change_of_omega(appearance):
    """Exact for an affine change (the prediction is linear in omega), to first order for the
    projective layout (whose first six rows are the affine part at the centre)."""
    rng = np.random.default_rng(3)
    target = rng.uniform(100, 400, (5, 2))
    now = affine_view(target, [[1.1, 0.2], [-0.1, 0.9]], [30.0, -20.0])
    layout = FeatureLayout.of(appearance, 1)
    omega = appearance_of(target, now, WIDTH, appearance)
    extents = Extents([now], omega, layout, WIDTH)
    position, motion = extents.position, extents.motion(np.eye(omega.size))
    np.testing.assert_allclose(position, now.reshape(-1))
    # a small affine change of the current view, about its centre, and a shift
    step = affine_view(now, [[1.01, -0.02], [0.015, 0.99]], [2.0, 1.5])
    change = appearance_of(target, step, WIDTH, appearance) - omega
    predicted = position + motion @ change
    tol = 1e-9 if appearance == "affine" else 1e-6
    np.testing.assert_allclose(predicted, step.reshape(-1), atol=tol * WIDTH)


def test_reach_is_where_the_first_point_meets_the_band():
    band = Band.of((WIDTH, HEIGHT), 10.0)
    position = np.array([600.0, 240.0, 100.0, 240.0])  # two points: x, y interleaved
    # x of the first point may grow by 629.5 - 600 = 29.5 px
    assert reach(position, np.array([59.0, 0.0, 59.0, 0.0]), band) == pytest.approx(0.5)
    assert reach(position, np.array([-10.0, 5.0, -10.0, 5.0]), band) == 1.0
    # a point already outside the band may come back but not go further out
    outside = np.array([635.0, 240.0])
    assert reach(outside, np.array([1.0, 0.0]), band) == 0.0
    assert reach(outside, np.array([-50.0, 0.0]), band) == 1.0


def test_keep_in_view_leaves_a_move_inside_the_band_as_it_is():
    band = Band.of((WIDTH, HEIGHT), 10.0)
    gain = np.array([[10.0, 0.0], [0.0, 10.0]])  # one point; actuator 0 moves x, 1 moves y
    command = np.array([1.0, -2.0])
    assert keep_in_view(command, gain, np.array([320.0, 240.0]), band, np.ones(2)) is command


def test_keep_in_view_bends_along_the_border():
    """A move towards the right border and down: x stops at the band, y goes on in full."""
    band = Band.of((WIDTH, HEIGHT), 10.0)
    gain = np.array([[10.0, 0.0], [0.0, 10.0]])
    at = np.array([600.0, 200.0])
    kept = keep_in_view(np.array([5.0, 8.0]), gain, at, band, np.ones(2))
    np.testing.assert_allclose(at + gain @ kept, [WIDTH - 0.5 - 10.0, 280.0])
    # coupled axes: actuator 0 moves the point along x and y, actuator 1 along y. Shortened,
    # (5, 3) stops where x meets the band (0.59 of it); bent, the rest of actuator 1's motion
    # goes on, actuator 0's (which would push x out) does not
    gain = np.array([[10.0, 0.0], [10.0, 10.0]])
    kept = keep_in_view(np.array([5.0, 3.0]), gain, at, band, np.ones(2))
    first = (WIDTH - 10.5 - 600.0) / 50.0
    np.testing.assert_allclose(kept, [5.0 * first, 3.0])
    np.testing.assert_allclose(at + gain @ kept, [WIDTH - 10.5, 200.0 + 80.0 * first
                                                  + 30.0 * (1.0 - first)])


def test_the_band_widens_to_the_target_view():
    """A target view nearer the border than the margin: the servo may still go there."""
    band = Band.of((WIDTH, HEIGHT), 20.0, [np.array([[5.0, 100.0], [300.0, 470.0]])])
    np.testing.assert_allclose(band.low, [5.0, 19.5])
    np.testing.assert_allclose(band.high, [WIDTH - 20.5, 470.0])


def close_range(**keys):
    spec, _ = load_spec("experiments/close-range.yaml")
    if keys:
        spec = variants(spec, [parse_sweep(f"{k}={v}") for k, v in keys.items()])[0][1]
    return spec


@pytest.mark.slow
@pytest.mark.parametrize("features", ["points", "contours"])
def test_close_range_keeps_the_landmark_in_view(features):
    """From the spec's start the approach loses the landmark over the border without the
    view-keeping step; with it the run converges."""
    without = run_spec(close_range(features=features, **{"servo.visibility.enabled": "false"}))
    assert without.outcome.status == "lost", without.summary()
    assert "outside the image" in without.outcome.reason
    kept = run_spec(close_range(features=features))
    assert kept.outcome.status == "converged", kept.summary()
    assert kept.success(), kept.summary()


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rvc3", "visp-4pts"])
@pytest.mark.parametrize("appearance", ["affine", "projective"])
def test_perturbation_keeps_the_peer_scenes_in_a_bounded_view(experiments, name, appearance):
    spec, _ = load_spec(experiments / f"{name}.yaml")
    spec = variants(with_appearance(spec, appearance),
                    [parse_sweep("camera.field_of_view=bounded")])[0][1]
    result = run_spec(with_method(spec, "perturbation", tolerance=1e-3))
    assert result.outcome.status == "converged", result.summary()
    if appearance == "projective":
        assert result.success(), result.summary()
