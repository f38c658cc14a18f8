import numpy as np

from uvs.geometry import look_at, transform
from uvs.world.camera import Intrinsics, project
from uvs.world.landmarks import Landmark
from uvs.world.render import render

INTR = Intrinsics(640, 480, 800.0)


def test_projection_hand_computed():
    cam = np.eye(4)  # at the origin looking along +z
    pts = np.array([[0, 0, 10], [1, 0, 10], [0, -2, 4], [3, 1, 5]], float)
    uv = project(pts, cam, INTR)
    expected = [[320, 240], [400, 240], [320, 240 - 400], [320 + 480, 240 + 160]]
    np.testing.assert_allclose(uv, expected)


def test_projection_of_moved_camera():
    cam = look_at([0, 0, -10], [0, 0, 0])
    np.testing.assert_allclose(cam[:3, :3], np.eye(3), atol=1e-12)
    uv = project(np.array([[1.0, 0.5, 0.0]]), cam, INTR)
    np.testing.assert_allclose(uv, [[320 + 80, 240 + 40]])


def test_weak_perspective_is_the_far_limit():
    pts = np.array([[-1, -1, 0], [1, -0.5, 0.8], [0.5, 1, -0.6], [-0.8, 0.7, 0.3]], float)
    weak = Intrinsics(640, 480, 800.0, "weak_perspective")
    errors = []
    for dist in (10.0, 100.0, 1000.0, 10000.0):
        cam = look_at([0, 0, -dist], [0, 0, 0])
        f = INTR.focal_length * dist / 10.0  # keep the image size fixed as the camera recedes
        a = project(pts, cam, Intrinsics(640, 480, f))
        b = project(pts, cam, Intrinsics(640, 480, f, weak.projection))
        errors.append(np.abs(a - b).max())
    assert errors[0] > 1.0
    assert all(e2 < e1 / 5 for e1, e2 in zip(errors, errors[1:], strict=False))
    assert errors[-1] < 1e-2


def test_renderer_draws_known_polygon():
    # A square of side 2 at depth 10 covers pixels 240..400 x 160..320 (f = 800).
    lm = Landmark(np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]], float), transform(np.eye(3),
                                                                               [0, 0, 10]))
    img = render([lm], np.eye(4), INTR)
    assert img.shape == (480, 640) and img.dtype == np.uint8
    assert img[240, 320] == 255 and img[165, 245] == 255 and img[315, 395] == 255
    assert img[150, 320] == 0 and img[240, 410] == 0 and img[330, 320] == 0
    area = img.astype(float).sum() / 255
    # exact coverage: the area is right but for the rounding of grey levels to mono8
    assert abs(area - 160 * 160) < 2.0  # 640 edge pixels at 128/255, not 0.5
    assert img[240, 240] == 128  # the edge x = 240 halves pixel column 240


def test_renderer_clips_landmark_behind_camera():
    # Half the square behind the camera: drawn clipped, never inverted.
    # A floor strip at y = 0.5 from z = -0.5 (behind) to z = 10.5: only its far part is seen,
    # below the horizon row 240, reaching the bottom edge; nothing wraps above the horizon.
    lm = Landmark(np.array([[-1, -1], [1, -1], [1, 10], [-1, 10]], float),
                  transform(np.array([[1, 0, 0], [0, 0, -1], [0, 1, 0]], float), [0, 0.5, 0.5]))
    img = render([lm], np.eye(4), INTR)
    assert img[:270].sum() == 0
    assert img[290:].sum() > 0 and img[-1, 320] == 255
    behind = Landmark(lm.vertices, transform(np.eye(3), [0, 0, -5]))
    assert render([behind], np.eye(4), INTR).sum() == 0


def test_coverage_is_exact_for_any_polygon():
    from uvs.world.landmarks import polygon_area
    from uvs.world.render import coverage

    rng = np.random.default_rng(4)
    for _ in range(20):
        angles = np.sort(rng.uniform(0, 2 * np.pi, 7))
        radii = rng.uniform(20, 60, 7)
        uv = np.column_stack([np.cos(angles), np.sin(angles)]) * radii[:, None]
        uv += rng.uniform([100, 100], [500, 380])
        cov, _, _ = coverage(uv, 480, 640)
        assert abs(cov.sum() - abs(polygon_area(uv))) < 1e-9 * abs(polygon_area(uv))
    # a polygon half outside the image: coverage of the visible part only
    cov, r0, c0 = coverage(np.array([[-50.0, 10], [50, 10], [50, 30], [-50, 30]]), 480, 640)
    assert (r0, c0) == (10, 0) and abs(cov.sum() - 50.5 * 20) < 1e-9
