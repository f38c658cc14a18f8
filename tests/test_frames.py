"""The camera's frames made cheaply: a clean image kept while the camera rests, grey noise drawn
only where the features read (the rest when the frame is looked at), the target view's mean of
frames, and windowed contour extraction that finds what the whole image holds."""

from __future__ import annotations

import numpy as np
import pytest

from uvs.geometry import transform
from uvs.runs.run import make_scene
from uvs.spec.schema import load_spec
from uvs.vision.contours import extract_regions, regions_in
from uvs.vision.tracking import median_u8
from uvs.world.render import degrade, render


def _realistic(experiments, **camera):
    spec, _ = load_spec(experiments / "fig3a-realistic.yaml")
    if camera:
        spec = spec.model_copy(update={"camera": spec.camera.model_copy(update=camera)})
    return spec


def _sharp(experiments, at: str):
    """fig3a-realistic with grey noise 8 and no blur: its scene and the pose named ``at``."""
    spec = _realistic(experiments, grey_noise=8.0, blur=0.0)
    return make_scene(spec), spec.cam2world(at)


def test_a_camera_at_rest_makes_its_clean_image_once(experiments):
    spec = _realistic(experiments)
    scene = make_scene(spec)
    pose = spec.cam2world("start")
    made = scene.frames.made
    frames = [scene.camera_image(pose).astype(float) for _ in range(6)]
    assert scene.frames.made == made + 1
    assert np.std(frames[0] - frames[1]) > 2.0  # each frame has its own noise
    moved = pose @ transform(np.eye(3), [0.01, 0.0, 0.0])
    scene.camera_image(moved)
    assert scene.frames.made == made + 2


def test_noise_is_drawn_where_the_features_read_and_the_rest_when_looked_at(experiments):
    scene, pose = _sharp(experiments, "start")
    assert scene.measure(pose)
    window = scene.contours.window()
    assert window is not None
    clean = scene.frames.clean(pose)
    frame = scene.frames.frame(pose, window)
    rx, ry = clean.region[:2]
    x0, y0, x1, y1 = window
    assert rx + 40 < x0 and ry + 40 < y0  # the region's corner lies outside the window

    def residual(y: slice, x: slice) -> np.ndarray:
        return frame[y, x].astype(float) - clean.image[y.start - ry:y.stop - ry,
                                                       x.start - rx:x.stop - rx]

    inside = residual(slice(y0, y1), slice(x0, x1))
    assert 7.0 < inside.std() < 9.0
    # another frame draws new noise in the window and none in the corner (not drawn yet)
    corner, window_pixels = frame[ry:ry + 40, rx:rx + 40].copy(), frame[y0:y1, x0:x1].copy()
    frame = scene.frames.frame(pose, window)
    assert np.array_equal(frame[ry:ry + 40, rx:rx + 40], corner)
    assert not np.array_equal(frame[y0:y1, x0:x1], window_pixels)
    inside = residual(slice(y0, y1), slice(x0, x1))
    assert 7.0 < inside.std() < 9.0
    kept = frame[y0:y1, x0:x1].copy()
    scene.frames.complete()
    assert 7.0 < residual(slice(ry, ry + 40), slice(rx, rx + 40)).std() < 9.0
    assert np.array_equal(frame[y0:y1, x0:x1], kept)  # what was measured stays
    # beyond the clean region the canvas is the background's grey, as a whole frame has it
    beyond = np.ones(frame.shape, bool)
    beyond[ry:ry + clean.image.shape[0], rx:rx + clean.image.shape[1]] = False
    assert beyond.any()
    whole = scene.frames.frame(pose)
    assert np.array_equal(frame[beyond], whole[beyond])
    assert np.ptp(frame[beyond]) == 0


def test_a_window_reaching_past_the_composed_region_reads_the_plain_fill(experiments):
    # the tracker's window may reach past the region composed for a pose (the landmark moved):
    # there the frame is the backdrop's plain grey, as a whole frame has it, whatever the
    # reused canvas held before
    scene, pose = _sharp(experiments, "start")
    clean = scene.frames.clean(pose)
    rx0, ry0, rx1, ry1 = clean.region
    h, w = scene.frames.shape
    assert rx0 > 10 and ry0 > 10  # room beyond the region on the canvas
    whole = scene.frames.frame(pose).copy()
    scene.frames._canvas[:] = 7  # what an earlier frame might have left
    window = (rx0 - 10, ry0 - 10, rx0 + 50, ry0 + 50)
    frame = scene.frames.frame(pose, window)
    beyond = np.zeros((h, w), bool)
    beyond[window[1]:window[3], window[0]:window[2]] = True
    beyond[ry0:ry1, rx0:rx1] = False
    assert beyond.sum() == 60 * 60 - 50 * 50
    assert np.array_equal(frame[beyond], whole[beyond])


def test_measurements_do_not_depend_on_looking_at_the_frames(experiments):
    spec = _realistic(experiments)
    poses = [spec.cam2world("start") @ transform(np.eye(3), [0.05 * k, 0.0, 0.0])
             for k in (0, 0, 0, 1, 1, 2)]
    omegas = []
    for look in (False, True):
        scene = make_scene(spec)
        out = []
        for pose in poses:
            meas = scene.measure(pose)
            if look:
                assert scene.last_image is not None and scene.last_image.shape == (480, 640)
            out.append(meas.omega)
        omegas.append(np.array(out))
    assert np.array_equal(omegas[0], omegas[1])


def test_a_looked_at_frame_stays_as_it_was_when_more_frames_are_made(experiments):
    # the frames share one canvas; what the log or a quiver keeps of a frame is its own
    scene, pose = _sharp(experiments, "start")
    scene.measure(pose)
    kept = scene.last_image
    before = kept.copy()
    for k in range(3):
        scene.measure(pose @ transform(np.eye(3), [0.02 * k, 0.0, 0.0]))
    assert np.array_equal(kept, before)
    assert not np.array_equal(scene.last_image, before)


def test_a_looked_at_frame_is_noisy_everywhere_the_camera_sees(experiments):
    scene, pose = _sharp(experiments, "start")
    scene.measure(pose)
    scene.measure(pose)  # tracked: noise only in the window until looked at
    image = scene.last_image.astype(float)
    again = scene.frame(scene.camera_image(pose)).astype(float)
    corner = (image - again)[:60, :60]  # far from the landmark's window
    assert 9.0 < corner.std() < 13.5  # two frames' independent noise: 8 * sqrt(2)


def test_the_target_views_mean_has_the_noise_of_a_mean(experiments):
    scene, pose = _sharp(experiments, "target")
    clean = scene.frames.clean(pose)
    x0, y0, x1, y1 = clean.region
    one = scene.frames.mean(pose, 1)[y0:y1, x0:x1].astype(float)
    mean = scene.frames.mean(pose, 64)[y0:y1, x0:x1].astype(float)
    assert 7.0 < np.std(one - clean.image) < 9.0
    assert 0.8 < np.std(mean - clean.image) < 1.35  # 8 / sqrt(64), and rounding


def test_plain_frames_are_the_render_blurred_bit_for_bit(experiments):
    spec, _ = load_spec(experiments / "fig3a-contours.yaml")
    spec = spec.model_copy(update={"camera": spec.camera.model_copy(update={"blur": 0.8})})
    scene = make_scene(spec)
    pose = spec.cam2world("start")
    expected = degrade(render(scene.landmarks, pose, scene.canvas), 0.8)
    assert np.array_equal(scene.camera_image(pose), expected)
    assert scene.frames.frame(pose) is scene.frames.frame(pose)  # nothing drawn: shared


@pytest.mark.parametrize("seed", range(5))
def test_windowed_regions_are_the_whole_images(seed, experiments):
    spec, _ = load_spec(experiments / "fig3b-contours.yaml")
    scene = make_scene(spec)
    rng = np.random.default_rng(seed)
    pose = spec.cam2world("target") @ transform(np.eye(3), rng.uniform(-0.3, 0.3, 3))
    image = scene.camera_image(pose)
    count = len(scene.landmarks)
    whole = extract_regions(image, count, None)
    ys, xs = np.nonzero(image >= 128)
    around = (int(xs.min()) - 10, int(ys.min()) - 10, int(xs.max()) + 11, int(ys.max()) + 11)
    windowed = regions_in(image, count, None, around)
    assert windowed is not None and len(windowed) == len(whole)
    for a, b in zip(whole, windowed, strict=True):
        assert a.box == b.box and np.array_equal(a.moments.mu, b.moments.mu)
    cut = (around[0] + 30, around[1], around[2], around[3])  # through a region
    assert regions_in(image, count, None, cut) is None
    assert regions_in(image, count, None, (0, 0, 5, 5)) is None  # nothing there


def test_the_median_of_mono8_values_is_numpys():
    rng = np.random.default_rng(4)
    for n in (1, 2, 3, 10, 11, 1000, 1001):
        for _ in range(20):
            values = rng.integers(0, 256, n, dtype=np.uint8) if rng.random() < 0.5 \
                else rng.integers(100, 103, n, dtype=np.uint8)
            assert median_u8(values) == float(np.median(values.astype(float)))


def test_labels_and_boxes_are_cv2s_with_statistics():
    import cv2

    from uvs.vision.contours import box_of, label

    rng = np.random.default_rng(2)
    # small masks are labelled as uint16, the 600 x 520 one as int32 (its labels might not
    # fit), then made uint16 when they do
    for shape in [(120, 150)] * 9 + [(520, 600)]:
        noise = (rng.random(shape) * 255).astype(np.uint8)
        mask = (cv2.GaussianBlur(noise, (0, 0), rng.uniform(1, 4)) > 128).astype(np.uint8)
        n, labels_cv, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
        labels, areas = label(mask)
        assert np.array_equal(labels, labels_cv)
        assert np.array_equal(areas, stats[:, cv2.CC_STAT_AREA])
        for i in range(1, n):
            assert box_of(labels, i) == tuple(stats[i, :4])
    # more components than uint16 holds: isolated pixels, 90,000 of them
    mask = np.zeros((600, 600), np.uint8)
    mask[::2, ::2] = 1
    n, labels_cv, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    labels, areas = label(mask)
    assert n == 90_001 and labels.dtype == np.int32
    assert np.array_equal(labels, labels_cv)
    assert np.array_equal(areas, stats[:, cv2.CC_STAT_AREA])
