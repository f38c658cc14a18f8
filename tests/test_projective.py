"""Projective appearance: the eight homography parameters against a homography computed
independently from the true poses and the plane, against the affine six to first order, and
their finite-difference Jacobian against the affine one."""

import numpy as np
import pytest
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.geometry import motion
from uvs.spec.schema import load_spec
from uvs.vision.affine import affine_from_points, invariants
from uvs.vision.projective import (
    PERSPECTIVE_GAIN,
    homography_from_invariants,
    homography_from_points,
    normalise,
    projective_invariants,
)
from uvs.world.camera import project

WIDTH = 1000.0


def plane_homography(spec, target2world, cam2world) -> np.ndarray:
    """Pixel homography target view -> current view induced by the landmark's plane:
    K (R + t n^T / d) K^-1, from the poses and the plane alone (no image points)."""
    intr = spec.intrinsics()
    f, (cx, cy) = intr.focal_length, intr.principal_point
    k = np.array([[f, 0, cx], [0, f, cy], [0, 0, 1.0]])
    lm = spec.landmark_objects()[0]
    rt, ct = target2world[:3, :3], target2world[:3, 3]
    rc, cc = cam2world[:3, :3], cam2world[:3, 3]
    n_t = rt.T @ lm.normal
    d_t = float(n_t @ (rt.T @ (lm.plane2world[:3, 3] - ct)))
    rel = rc.T @ rt + np.outer(rc.T @ (ct - cc), n_t) / d_t
    return k @ rel @ np.linalg.inv(k)


@pytest.fixture
def rvc3(experiments):
    spec, _ = load_spec(experiments / "rvc3.yaml")
    return spec.model_copy(update={"appearance": "projective"})


def test_fitted_homography_is_the_plane_homography(rvc3):
    target = rvc3.cam2world("target")
    world = rvc3.landmark_objects()[0].world_vertices()
    intr = rvc3.intrinsics()
    uv_t = project(world, target, intr)
    rng = np.random.default_rng(1)
    for _ in range(20):
        cam = target @ motion(rng.uniform(-0.3, 0.3, 3), rng.uniform(-10, 10, 3))
        fitted = homography_from_points(uv_t, project(world, cam, intr), intr.width)
        truth = normalise(plane_homography(rvc3, target, cam), uv_t.mean(axis=0), intr.width)
        np.testing.assert_allclose(fitted.matrix, truth, atol=1e-9)
        om = projective_invariants(fitted, PERSPECTIVE_GAIN)
        back = homography_from_invariants(om, fitted.centre, intr.width, fitted.spread,
                                          PERSPECTIVE_GAIN)
        np.testing.assert_allclose(back.matrix, fitted.matrix, atol=1e-12)
    zero = projective_invariants(homography_from_points(uv_t, uv_t, intr.width),
                                 PERSPECTIVE_GAIN)
    np.testing.assert_allclose(zero, 0, atol=1e-12)


def test_first_six_are_the_affine_invariants_to_first_order(rvc3):
    """div, curl, def1, def2 agree to second order; tx, ty are the image of the target
    centroid (the homography at the centroid), not the mean of the current vertices: they
    differ at first order, by a few percent of their own size."""
    target = rvc3.cam2world("target")
    world = rvc3.landmark_objects()[0].world_vertices()
    intr = rvc3.intrinsics()
    uv_t = project(world, target, intr)
    direction = np.array([0.3, -0.2, 0.4]), np.array([4.0, -3.0, 2.0])
    gaps = []
    for eps in (0.04, 0.02, 0.01):
        cam = target @ motion(eps * direction[0], eps * direction[1])
        uv = project(world, cam, intr)
        proj = projective_invariants(homography_from_points(uv_t, uv, intr.width),
                                     PERSPECTIVE_GAIN)
        aff = invariants(affine_from_points(uv_t, uv), intr.width)
        gaps.append(np.abs(proj[:4] - aff[:4]).max())
        assert np.abs(proj[:4]).max() > 100 * gaps[-1]
        assert np.abs(proj[4:6] - aff[4:6]).max() < 0.1 * np.abs(aff[4:6]).max()
    assert gaps[0] / gaps[1] > 3.5 and gaps[1] / gaps[2] > 3.5  # second order: /4 per halving


def _jacobian(spec, sizes) -> np.ndarray:
    """Central finite differences of omega over the six camera axes at the target."""
    from uvs.runs.run import make_scene

    scene = make_scene(spec)
    target = spec.cam2world("target")
    cols = []
    for axis, size in enumerate(sizes):
        step = np.zeros(6)
        step[axis] = size
        plus = scene.measure(target @ motion(step[:3], step[3:])).omega
        minus = scene.measure(target @ motion(-step[:3], -step[3:])).omega
        cols.append((plus - minus) / 2)
    return np.column_stack(cols)


def test_projective_jacobian_is_better_conditioned_on_a_fronto_parallel_square(rvc3):
    sizes = [rvc3.servo.perturbation.translation] * 3 + [rvc3.servo.perturbation.rotation] * 3
    affine = _jacobian(rvc3.model_copy(update={"appearance": "affine"}), sizes)
    proj = _jacobian(rvc3, sizes)
    assert proj.shape == (8, 6) and affine.shape == (6, 6)
    c_aff, c_proj = np.linalg.cond(affine), np.linalg.cond(proj)
    assert c_proj < c_aff / 5, (c_aff, c_proj)  # the issue measured 165 against 16
    # div, curl, def1, def2 rows are the affine Jacobian's; tx, ty within a few percent
    np.testing.assert_allclose(proj[:4], affine[:4], atol=1e-3 * np.abs(affine).max())
    np.testing.assert_allclose(proj[4:6], affine[4:6], atol=0.1 * np.abs(affine[4:6]).max())


def test_projective_rotation_moves_px_py_and_derivative_matches(rvc3):
    """px, py respond to a rotation about the image axes (the perspective the affine six do
    not see); the analytic derivative of p from the plane homography matches."""
    target = rvc3.cam2world("target")
    world = rvc3.landmark_objects()[0].world_vertices()
    intr = rvc3.intrinsics()
    uv_t = project(world, target, intr)
    centre = uv_t.mean(axis=0)
    h = 1e-4
    for axis in range(3):
        rot = np.zeros(3)
        rot[axis] = np.degrees(h)
        cam_p, cam_m = target @ motion(np.zeros(3), rot), target @ motion(np.zeros(3), -rot)
        fd = (projective_invariants(homography_from_points(uv_t, project(world, cam_p, intr),
                                                           intr.width), PERSPECTIVE_GAIN)
              - projective_invariants(homography_from_points(uv_t, project(world, cam_m, intr),
                                                             intr.width), PERSPECTIVE_GAIN)
              ) / (2 * h)
        an = (normalise(plane_homography(rvc3, target, cam_p), centre, intr.width)
              - normalise(plane_homography(rvc3, target, cam_m), centre, intr.width)) / (2 * h)
        spread = homography_from_points(uv_t, uv_t, intr.width).spread
        np.testing.assert_allclose(fd[6:], PERSPECTIVE_GAIN * spread * an[2, :2], rtol=1e-5,
                                   atol=1e-8)
        if axis < 2:
            assert abs(fd[6 + (1 - axis)]) > 0.1  # tilting moves the perspective row


def test_projective_needs_four_vertices(tmp_path):
    p = tmp_path / "tri.yaml"
    p.write_text("name: tri\nappearance: projective\nlandmarks:\n"
                 "  - vertices: [[0, 0], [1, 0], [0, 1]]\n"
                 "start: {position: [0, 0, -6], look_at: [0.3, 0.3, 0]}\n"
                 "target: {position: [0, 0, -5], look_at: [0.3, 0.3, 0]}\n")
    out = CliRunner().invoke(main, ["validate", str(p)])
    assert out.exit_code == 2 and "landmarks[0].vertices" in out.output
    assert "at least 4 vertices" in out.output


def test_projective_run_logs_eight_labels_and_verifies(experiments, tmp_path):
    from uvs.log import read_log
    from uvs.runs.verify import verify_log

    text = (experiments / "rvc3.yaml").read_text() + "appearance: projective\n"
    spec = tmp_path / "p.yaml"
    spec.write_text(text.replace("tolerance: 1.0e-3", "tolerance: 1.0e-8"))
    log = tmp_path / "p.mcap"
    out = CliRunner().invoke(main, ["run", str(spec), "--log", str(log)])
    assert out.exit_code == 0 and "status: converged" in out.output, out.output
    data = read_log(log)
    assert data.labels == ["L0." + n for n in
                           ("div", "curl", "def1", "def2", "tx", "ty", "px", "py")]
    assert data.moves[-1].jacobian.shape == (8, 6)
    assert len([m for m in data.moves if m.move > 0]) <= 40
    report = verify_log(data)
    assert "largest |omega| difference 0" in report, report


def test_the_perspective_gain_travels_with_the_spec_and_the_log(experiments, tmp_path):
    # px, py scale with the spec's perspective_gain; the log's metadata says it and --verify
    # measures with it (no module global defines a measurement)
    from uvs.log import read_log
    from uvs.runs.run import make_scene
    from uvs.runs.verify import verify_log

    text = (experiments / "rvc3.yaml").read_text() + "appearance: projective\n"
    base, _ = load_spec(_write(tmp_path / "a.yaml", text))
    half, _ = load_spec(_write(tmp_path / "b.yaml", text + "perspective_gain: 1.25\n"))
    assert half.layout().gain == 1.25 and base.layout().gain == PERSPECTIVE_GAIN
    start = base.cam2world("start")
    full = make_scene(base).measure(start).omega
    part = make_scene(half).measure(start).omega
    np.testing.assert_allclose(part[:6], full[:6], atol=1e-12)
    np.testing.assert_allclose(part[6:], full[6:] / 2, rtol=1e-9)
    log = tmp_path / "b.mcap"
    out = CliRunner().invoke(main, ["run", str(tmp_path / "b.yaml"), "--log", str(log)])
    assert out.exit_code == 0, out.output
    data = read_log(log)
    assert data.run["perspective_gain"] == "1.25"
    assert "largest |omega| difference 0" in verify_log(data)
    out = CliRunner().invoke(main, ["validate", _write(tmp_path / "c.yaml", (
        experiments / "rvc3.yaml").read_text() + "perspective_gain: 2\n")])
    assert out.exit_code == 2 and "perspective_gain" in out.output


def _write(path, text: str) -> str:
    path.write_text(text)
    return str(path)


def test_contour_homography_alignment_recovers_a_perspective_warp():
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import contour_accuracy

    rng = np.random.default_rng(3)
    for preset in ("l_shape", "pie270", "irregular"):
        err, _ = contour_accuracy.run_projective(preset, 10, 0.0, 0.0, rng)
        assert np.all(np.isfinite(err)) and np.median(err) < 0.05 and err.max() < 0.3, err
        err, _ = contour_accuracy.run_projective(preset, 5, 1.0, 20.0, rng)
        assert np.all(np.isfinite(err)) and np.median(err) < 0.3, err


@pytest.mark.slow
def test_projective_contours_servo(experiments, tmp_path):
    from uvs.log import read_log
    from uvs.runs.verify import verify_log

    text = (experiments / "fig3a-contours.yaml").read_text() + "appearance: projective\n"
    spec = tmp_path / "c.yaml"
    spec.write_text(text)
    log = tmp_path / "c.mcap"
    out = CliRunner().invoke(main, ["run", str(spec), "--log", str(log)])
    assert out.exit_code == 0 and "status: converged" in out.output, out.output
    data = read_log(log)
    assert data.labels[-2:] == ["L0.px", "L0.py"]
    assert "recomputed from recorded images" in verify_log(data)


@pytest.mark.parametrize("command", [
    ["bench", "--starts", "2", "--methods", "broyden", "--noise", "0"],
    ["quiver", "--grid", "2", "--depths", "-5"]])
def test_projective_override_refused_with_a_scene_on_every_path(experiments, tmp_path, command):
    # a realistic scene's contours are tracked with affine appearance only: the --appearance
    # override is checked like the spec's own key (it was a traceback in servo/sweep.py)
    out = ["--out", str(tmp_path / ("o" if command[0] == "bench" else "o.png"))]
    res = CliRunner().invoke(main, [command[0], str(experiments / "fig3a-realistic.yaml"),
                                    *command[1:], "--appearance", "projective", *out])
    assert res.exit_code == 2, res.output
    assert "--appearance: scene:" in res.output and "appearance: affine" in res.output
    assert "Traceback" not in res.output and not (tmp_path / "o").exists()
