import numpy as np
import pytest
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.geometry import transform
from uvs.runs.run import run_spec
from uvs.spec.schema import load_spec
from uvs.vision.contours import extract_regions
from uvs.vision.moments import affine_from_moments, image_moments, polygon_moments
from uvs.world.camera import Intrinsics
from uvs.world.landmarks import PRESETS, Landmark, preset_vertices
from uvs.world.render import degrade, render

INTR = Intrinsics(640, 480, 100.0)


def draw(vertices_px, blur=0.0, noise=0.0, rng=None):
    lm = Landmark((vertices_px - INTR.principal_point) / INTR.focal_length,
                  transform(np.eye(3), [0.0, 0.0, 1.0]))
    return degrade(render([lm], np.eye(4), INTR), blur, noise, rng)


def test_pixel_moments_match_exact_polygon_moments():
    v = preset_vertices("irregular", 120.0) + [300.3, 250.7]
    m_img = image_moments(draw(v) / 255.0)
    m_poly = polygon_moments(v)
    assert m_img.area == pytest.approx(m_poly.area, rel=1e-3)
    np.testing.assert_allclose(m_img.centroid, m_poly.centroid, atol=2e-3)
    scale = np.abs(m_poly.mu).max()
    np.testing.assert_allclose(m_img.mu / scale, m_poly.mu / scale, atol=2e-3)


@pytest.mark.parametrize("preset", sorted(PRESETS))
@pytest.mark.parametrize("degraded", [False, True])
def test_recovers_random_warps(preset, degraded):
    rng = np.random.default_rng(11)
    errors = []
    for _ in range(12):
        radius = rng.uniform(40, 80)
        base = preset_vertices(preset, 1.0)
        base = base / np.linalg.norm(base, axis=1).max() * radius
        s, th, sh = rng.uniform(0.6, 1.5), rng.uniform(-np.pi, np.pi), rng.uniform(-0.3, 0.3)
        a = s * np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]]) @ [[1, sh], [0, 1]]
        src = base + [320, 240]
        dst = base @ a.T + [330, 235]
        blur, noise = (1.0, 20.0) if degraded else (0.0, 0.0)
        r1 = extract_regions(draw(src, blur, noise, rng), 1)[0]
        r2 = extract_regions(draw(dst, blur, noise, rng), 1)[0]
        est = affine_from_moments(r1.moments, r2.moments)
        assert est, est.reason
        mapped = (src - r1.moments.centroid) @ est.matrix.T + r2.moments.centroid
        errors.append(np.linalg.norm(mapped - dst, axis=1).mean())
    # the bounds: median 0.6 px (1 px degraded), nothing gross over 5 px
    assert np.median(errors) < (1.0 if degraded else 0.6)
    assert max(errors) < 5.0


@pytest.mark.parametrize("shape", [
    [[0, 0], [50, 0], [10, 40]],  # every triangle
    [[0, 0], [40, 0], [60, 30], [20, 30]],  # every parallelogram
    np.column_stack([np.cos(np.linspace(0, 2 * np.pi, 60, endpoint=False)),
                     np.sin(np.linspace(0, 2 * np.pi, 60, endpoint=False))]) * [40, 25],  # ellipse
    np.column_stack([np.cos(np.arange(5) * 2 * np.pi / 5),
                     np.sin(np.arange(5) * 2 * np.pi / 5)]) * 40 @ [[1, 0.3], [0, 0.7]],  # pentagon
    [[0, 0], [30, -10], [60, 0], [60, 30], [30, 40], [0, 30]],  # centrally symmetric hexagon
])
def test_symmetric_shapes_are_ambiguous_not_wrong(shape):
    v = np.asarray(shape, float) + [320, 240]
    m1 = image_moments(draw(v) / 255.0)
    a = np.array([[1.1, 0.2], [-0.1, 0.9]])
    m2 = image_moments(draw((v - v.mean(0)) @ a.T + v.mean(0)) / 255.0)
    est = affine_from_moments(m1, m2)
    assert not est and "ambiguous" in est.reason


def test_validate_warns_about_symmetric_landmarks(tmp_path, experiments):
    text = (experiments / "fig3a-contours.yaml").read_text().replace(
        "[[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]",
        "[[-1, -1], [1, -1], [1, 1], [-1, 1]]")
    (tmp_path / "sq.yaml").write_text(text)
    out = CliRunner().invoke(main, ["validate", str(tmp_path / "sq.yaml")])
    assert out.exit_code == 0
    assert "landmarks[0]: affinely symmetric" in out.output
    out = CliRunner().invoke(main, ["validate", str(experiments / "fig3a-contours.yaml")])
    assert "warning" not in out.output


def test_presets_load_with_size(tmp_path, experiments):
    text = (experiments / "fig3a-contours.yaml").read_text().replace(
        "  - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]",
        "  - preset: l_shape\n    size: 2.5")
    (tmp_path / "l.yaml").write_text(text)
    spec, _ = load_spec(tmp_path / "l.yaml")
    v = spec.landmark_objects()[0].vertices
    assert np.ptp(v, axis=0).max() == pytest.approx(2.5)
    assert not spec.warnings()


@pytest.mark.parametrize("name", ["fig3a-contours", "fig3b-contours"])
def test_contour_runs_converge(experiments, name):
    spec, _ = load_spec(experiments / f"{name}.yaml")
    result = run_spec(spec)
    assert result.outcome.status == "converged", result.summary()
    assert result.success(), result.summary()
    assert result.outcome.moves <= 40


def test_bounded_field_of_view_loses_the_landmark(experiments):
    spec, _ = load_spec(experiments / "fig3b-contours.yaml")
    servo = spec.servo.model_copy(update={"fixation": False})
    start = spec.start.model_copy(update={"position": (0.0, 0.0, -3.0), "look_at": (2.5, 0, 0)})
    spec = spec.model_copy(update={"servo": servo, "start": start})
    result = run_spec(spec)
    assert result.outcome.status == "lost", result.summary()
    assert "landmark 0" in result.outcome.reason


def test_lost_grace_undoes_the_move_and_goes_on():
    from uvs.records import Actuators, Measurement
    from uvs.servo import Controller, ServoConfig

    state = {"x": np.array([1.0])}

    def measure():  # the landmark leaves the view beyond x = 1.05
        if state["x"][0] > 1.05:
            return Measurement(np.zeros(0), ok=False, reason="landmark 0 is partly outside")
        return Measurement(np.concatenate([state["x"], np.zeros(5)]))

    def actuate(cmd):
        state["x"] = state["x"] + cmd

    acts = Actuators(names=("a",), kinds=("translation",))
    for grace, status in ((1, "converged"), (0, "lost")):
        state["x"] = np.array([1.0])
        c = Controller(measure, actuate, acts,
                       ServoConfig.of(method="calibration", lost_grace=grace, step_translation=0.5,
                                   noise_samples=1))
        moves = list(c.run())
        assert c.outcome.status == status, (grace, c.outcome)
        if grace:
            assert moves[2].kind == "recover" and "undo" in moves[2].note


def test_replay_verify_recomputes_contour_omega(experiments, tmp_path):
    log = tmp_path / "c.mcap"
    out = CliRunner().invoke(main, ["run", str(experiments / "fig3a-contours.yaml"), "--log",
                                    str(log)])
    assert out.exit_code == 0, out.output
    out = CliRunner().invoke(main, ["replay", str(log), "--verify", "--out", str(tmp_path)])
    assert out.exit_code == 0, out.output
    line = next(x for x in out.output.splitlines() if x.startswith("verify:"))
    assert "recomputed from recorded images" in line
    assert float(line.rsplit(" ", 1)[1]) < 1e-9
