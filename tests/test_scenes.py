"""Scenes that look like a camera's: background, light, distractors, exposure, and contour
features that track their landmarks through them or fail with a reason."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from uvs.geometry import transform
from uvs.runs.run import make_scene
from uvs.spec.schema import load_spec
from uvs.vision.tracking import TrackedContours
from uvs.world.camera import Intrinsics
from uvs.world.landmarks import Landmark, preset_vertices
from uvs.world.scene_render import Camera, Look

INTR = Intrinsics(640, 480, 100.0)


def _landmark(centre_px, scale_px=60.0, preset="irregular") -> Landmark:
    v = preset_vertices(preset, 1.0)
    v = v / np.linalg.norm(v, axis=1).max() * scale_px + centre_px
    return Landmark((v - INTR.principal_point) / INTR.focal_length,
                    transform(np.eye(3), [0.0, 0.0, 1.0]))


def test_scene_is_off_by_default_and_each_part_shows(experiments):
    spec, _ = load_spec(experiments / "fig3a-contours.yaml")
    assert not spec.scene.active and make_scene(spec).camera is None
    real, _ = load_spec(experiments / "fig3a-realistic.yaml")
    scene = make_scene(real)
    img = scene.frame(scene.camera_image(real.cam2world("target")))  # the camera's own frame
    corner = img[:100, :100].astype(float)
    assert corner.std() > 5 and 30 < corner.mean() < 120  # textured background, shaded
    assert len(scene.camera.distractors) == 3
    later = scene.camera.frame(scene.landmarks, real.cam2world("target"), scene.canvas,
                               gain=1.0 + 0.2 * 300 / 100)
    assert later.astype(float).mean() > 1.3 * scene.camera.frame(
        scene.landmarks, real.cam2world("target"), scene.canvas, gain=1.0).mean()


def test_light_shades_by_orientation_and_side():
    from uvs.world.scene_render import shade

    light = (np.array([0.0, 0.0, -1.0]), 0.3)
    cam = np.eye(4)
    cam[:3, 3] = [0, 0, -5]
    facing = shade(np.array([0.0, 0.0, -1.0]), cam, np.zeros(3), light)
    tilted = shade(np.array([0.0, np.sin(1.0), -np.cos(1.0)]), cam, np.zeros(3), light)
    assert facing == pytest.approx(1.0) and tilted == pytest.approx(0.3 + 0.7 * np.cos(1.0))
    behind = (np.array([0.0, 0.0, 1.0]), 0.3)  # the light on the side the camera does not see
    assert shade(np.array([0.0, 0.0, -1.0]), cam, np.zeros(3), behind) == pytest.approx(0.3)


def test_tracking_through_texture_light_and_exposure():
    look = Look(level=100.0, contrast=0.3, light=(np.array([0.0, -0.7071, -0.7071]), 0.3),
                albedo=(1.0,), seed=2)
    lm1, lm2 = _landmark([300.0, 230.0]), _landmark([330.0, 250.0], 66.0)
    cam = Camera(look, [lm1], np.eye(4), INTR)
    tracker = TrackedContours(cam.frame([lm1], np.eye(4), INTR, gain=1.0),
                              cam.designations([lm1], np.eye(4), INTR), 640)
    meas = tracker.measure(cam.frame([lm2], np.eye(4), INTR, gain=1.25))
    assert meas, meas.reason
    div = meas.omega[0]
    assert div == pytest.approx(2 * (66.0 / 60.0 - 1), abs=0.02)
    assert "threshold" in tracker.note


def test_a_landmark_that_cannot_be_told_apart_fails_with_its_reason():
    look = Look(albedo=(1.0, 1.0), level=20.0, seed=0)
    lm, twin = _landmark([200.0, 240.0], 50.0), _landmark([450.0, 240.0], 50.0)
    cam = Camera(look, [lm], np.eye(4), INTR)
    frame = cam.frame([lm, twin], np.eye(4), INTR, gain=1.0)  # an identical second shape
    alone = Camera(Look(albedo=(1.0,), level=20.0, seed=0), [lm], np.eye(4), INTR)
    tracker = TrackedContours(alone.frame([lm], np.eye(4), INTR, gain=1.0),
                              alone.designations([lm], np.eye(4), INTR), 640)
    meas = tracker.measure(frame)
    assert not meas and "cannot be told apart" in meas.reason


@pytest.mark.slow
def test_realistic_fig3a_servos(experiments):
    from uvs.runs.run import run_spec

    spec, _ = load_spec(experiments / "fig3a-realistic.yaml")
    # fewer frames averaged than the shipped spec (target view 64 instead of 256, at most 8 at
    # rest instead of 64): 362 camera frames instead of 1,901, a sixth of the time, and the
    # same scene, noise and tracker (the shipped spec's own run is in docs/scenes.md)
    spec = spec.model_copy(update={
        "camera": spec.camera.model_copy(update={"target_frames": 64}),
        "servo": spec.servo.model_copy(update={"frames": 8})})
    result = run_spec(spec)
    assert result.outcome.status == "converged", result.outcome
    assert result.success(0.02, 1.0)


def test_a_target_view_that_cannot_be_recorded_exits_2(tmp_path):
    from click.testing import CliRunner

    from uvs.cli.commands import main

    spec = tmp_path / "dark.yaml"
    spec.write_text("name: dark\nfeatures: contours\nlandmarks:\n  - preset: irregular\n"
                    "    albedo: 0.0\nstart: {position: [0.5, 0, -9], look_at: [0, 0, 0]}\n"
                    "target: {position: [0, 0, -8], look_at: [0, 0, 0]}\n"
                    "scene: {background: {level: 0}, distractors: 1}\n")
    out = CliRunner().invoke(main, ["run", str(spec), "--log", str(tmp_path / "d.mcap")])
    assert out.exit_code == 2 and isinstance(out.exception, SystemExit), out.output
    assert "landmark 0" in out.output


def test_verify_measures_a_realistic_log_with_the_tracker_the_run_used(experiments, tmp_path):
    # the plain extractor sees the textured backdrop, not the landmark: --verify used it for
    # every contour log and ended "the target image shows 0 landmark region(s)"
    import yaml
    from click.testing import CliRunner

    from uvs.cli.commands import main

    raw = yaml.safe_load((experiments / "fig3a-realistic.yaml").read_text())
    raw["camera"].update(grey_noise=0, blur=0, field_of_view="bounded")
    raw["scene"]["exposure"]["flicker"] = 0
    raw["servo"]["max_moves"] = 5
    spec = tmp_path / "quiet.yaml"
    spec.write_text(yaml.safe_dump(raw))
    log = tmp_path / "q.mcap"
    assert CliRunner().invoke(main, ["run", str(spec), "--log", str(log)]).exit_code == 0
    out = CliRunner().invoke(main, ["replay", str(log), "--verify", "--out",
                                    str(tmp_path / "fig")])
    assert out.exit_code == 0, out.output
    line = next(s for s in out.output.splitlines() if s.startswith("verify:"))
    assert "6 moves recomputed from recorded images, tracked as in the run" in line, line
    # what is left is the tracker's own frame-to-frame variation (its windows' thresholds)
    assert float(line.rsplit(" ", 1)[1]) < 1e-3, line


def _touching(lm: Landmark, grey_albedo: float, overlap_px: float, depth: float = 1.0):
    """A frame with ``lm`` and a triangle of its own size whose tip overlaps the landmark's
    first vertex by ``overlap_px``, of albedo ``grey_albedo`` (at ``depth``: nearer than the
    landmark's 1 hides it); and a camera for the landmark alone."""
    uv = lm.vertices * INTR.focal_length + INTR.principal_point
    centre = uv.mean(axis=0)
    out = (uv[0] - centre) / np.linalg.norm(uv[0] - centre)
    side = np.array([-out[1], out[0]])
    tip = uv[0] - overlap_px * out
    tri = np.array([tip, tip + 70 * out + 30 * side, tip + 70 * out - 30 * side])
    other = Landmark((tri - INTR.principal_point) / INTR.focal_length * depth,
                     transform(np.eye(3), [0.0, 0.0, depth]))
    both = Camera(Look(albedo=(1.0, grey_albedo), level=20.0, seed=0), [lm], np.eye(4), INTR)
    alone = Camera(Look(albedo=(1.0,), level=20.0, seed=0), [lm], np.eye(4), INTR)
    return both.frame([lm, other], np.eye(4), INTR, gain=1.0), alone


@pytest.mark.parametrize("albedo", [1.0, 0.8])  # the same grey as the landmark, and darker
def test_a_region_touching_the_landmark_is_split_off(albedo):
    lm = _landmark([300.0, 230.0])
    frame, alone = _touching(lm, albedo, 2.0)
    tracker = TrackedContours(alone.frame([lm], np.eye(4), INTR, gain=1.0),
                              alone.designations([lm], np.eye(4), INTR), 640)
    for search in ("whole image", "tracked"):  # the first frame, then from its region
        meas = tracker.measure(frame)
        assert meas, f"{search}: {meas.reason}"
        # the landmark has not moved: omega is the identity's, up to the few pixels at the tip
        assert np.abs(meas.omega).max() < 0.01, (search, meas.omega)
    assert "band" in tracker.note


def test_a_region_of_another_grey_touching_the_landmark_is_cut_off():
    lm = _landmark([300.0, 230.0])
    frame, alone = _touching(lm, 1.2, 12.0)  # overlaps a wide stretch: no neck to split
    tracker = TrackedContours(alone.frame([lm], np.eye(4), INTR, gain=1.0),
                              alone.designations([lm], np.eye(4), INTR), 640)
    meas = tracker.measure(frame)
    assert meas, meas.reason
    assert np.abs(meas.omega).max() < 0.02, meas.omega


def test_another_shape_whose_signature_passes_is_refused_by_its_shape():
    """The landmark is not in the frame; a cousin (one vertex 40% further out) is. Its moment
    signature is within the bound, but mapped by the estimate the landmark's shape misses
    part of it."""
    lm = _landmark([300.0, 230.0])
    v = lm.vertices.copy()
    v[1] = v.mean(axis=0) + (v[1] - v.mean(axis=0)) * 1.4
    cousin = Landmark(v + [0.5, 0.3], transform(np.eye(3), [0.0, 0.0, 1.0]))
    look = Look(albedo=(1.0,), level=20.0, seed=0)
    alone = Camera(look, [lm], np.eye(4), INTR)
    tracker = TrackedContours(alone.frame([lm], np.eye(4), INTR, gain=1.0),
                              alone.designations([lm], np.eye(4), INTR), 640)
    meas = tracker.measure(Camera(look, [cousin], np.eye(4), INTR).frame(
        [cousin], np.eye(4), INTR, gain=1.0))
    assert not meas and "does not have its shape" in meas.reason, meas.reason


def test_logged_outlines_lie_on_the_true_polygon_over_a_photograph(experiments, tmp_path):
    # the replay figure re-extracted outlines from the images with a threshold, which saw
    # the photograph's texture as specks; now it draws the outlines the tracker took, logged
    # on /camera/annotations
    import matplotlib.cbook as cbook
    import yaml

    from uvs.log import read_log
    from uvs.plots.figures import contour_views
    from uvs.runs.session import logged_run
    from uvs.spec.schema import parse_spec
    from uvs.world.camera import project

    raw = yaml.safe_load((experiments / "fig3a-realistic.yaml").read_text())
    raw["camera"].update(grey_noise=0, blur=0)
    raw["scene"]["exposure"]["flicker"] = 0
    with cbook.get_sample_data("grace_hopper.jpg") as photo:
        raw["scene"]["background"]["image"] = photo.name
    raw["servo"]["max_moves"] = 8
    text = yaml.safe_dump(raw)
    spec = parse_spec(text, str(tmp_path / "photo.yaml"))
    log = tmp_path / "photo.mcap"
    logged_run(spec, text, log)
    data = read_log(log)
    intr, landmark = spec.intrinsics(), spec.landmark_objects()[0]
    accepted = [m for m in data.moves if np.all(np.isfinite(m.omega)) and m.omega.size]
    assert len(accepted) >= 8 and all(m.outlines for m in accepted)
    for m in accepted:
        truth = project(landmark.world_vertices(), m.cam2world, intr).astype(np.float32)
        for x, y in m.outlines[0]:
            assert abs(cv2.pointPolygonTest(truth.reshape(-1, 1, 2), (x, y), True)) <= 1.0, \
                (m.move, x, y)
    views, title = contour_views(data)
    assert title == "landmark contours (as tracked)"
    assert [name for name, _o, _c in views] == ["target", "start", "final"]
    assert views[1][1][0] is accepted[0].outlines[0] or \
        np.array_equal(views[1][1][0], accepted[0].outlines[0])
