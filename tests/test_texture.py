"""Textured landmarks (features: texture): direct alignment against known homographies, its
honest failures, textured rendering, a servo run, and the spec's refusals."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.layout import PERSPECTIVE_GAIN
from uvs.log import read_log
from uvs.vision.projective import Homography, normalise, projective_invariants
from uvs.vision.texture import TextureFeatures

ROOT = Path(__file__).resolve().parents[1]
SRC = np.array([[220, 140], [420, 140], [420, 340], [220, 340]], np.float32)


def _poster(seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    image = cv2.GaussianBlur(rng.normal(size=(480, 640)), (0, 0), 4)
    image += 0.5 * cv2.GaussianBlur(rng.normal(size=(480, 640)), (0, 0), 2.5)
    return cv2.normalize(image, None, 20, 235, cv2.NORM_MINMAX).astype(np.uint8)


def _mask() -> np.ndarray:
    mask = np.zeros((480, 640), bool)
    mask[140:340, 220:420] = True
    return mask


def _truth(hom: np.ndarray, mask: np.ndarray, appearance: str) -> np.ndarray:
    ys, xs = np.nonzero(mask)
    c = np.array([xs.mean(), ys.mean()])
    spread = float(np.sqrt(((xs - c[0]) ** 2 + (ys - c[1]) ** 2).mean())) / 640
    full = projective_invariants(Homography(normalise(hom, c, 640), c, 640.0, spread),
                                 PERSPECTIVE_GAIN)
    return full if appearance == "projective" else full[:6]


@pytest.mark.parametrize("appearance", ["affine", "projective"])
def test_alignment_recovers_known_maps_through_a_change_of_light(appearance):
    """Within 2e-4 in the affine six and 5e-4 in px, py (the test's own cubic warp of the
    poster and ECC's bilinear one leave a bias of that size; more iterations do not move it)."""
    rng = np.random.default_rng(1)
    poster, mask = _poster(), _mask()
    features = TextureFeatures(poster, [mask], 640, appearance)
    for _ in range(6):
        dst = SRC + rng.normal(0, 5, SRC.shape).astype(np.float32)
        if appearance == "affine":  # an affine map: three corners fix it
            hom = np.vstack([cv2.getAffineTransform(SRC[:3], dst[:3]), [0, 0, 1]])
        else:
            hom = cv2.getPerspectiveTransform(SRC, dst)
        image = cv2.warpPerspective(poster, hom, (640, 480), flags=cv2.INTER_CUBIC)
        image = np.clip(0.75 * image.astype(float) + 30, 0, 255).astype(np.uint8)
        features.reset()
        m = features.measure(image)
        assert m, m.reason
        error = np.abs(m.omega - _truth(hom, mask, appearance))
        assert error[:6].max() < 2e-4 and error[6:].max(initial=0) < 5e-4, error
        assert features.correlations[0] > 0.95


def test_alignment_fails_honestly_off_the_image_and_on_another_picture():
    poster, mask = _poster(), _mask()
    features = TextureFeatures(poster, [mask], 640)
    shifted = np.roll(poster, 300, axis=1)
    shifted[:, :300] = 0
    m = features.measure(np.roll(poster, -250, axis=1))
    assert not m and "landmark 0" in m.reason
    features.reset()
    other = features.measure(_poster(seed=7))
    assert not other and ("correlation" in other.reason or "failed" in other.reason)


def test_a_patch_without_texture_is_refused():
    from uvs.errors import TargetViewError

    flat = np.full((100, 100), 120, np.uint8)
    mask = np.zeros((100, 100), bool)
    mask[20:80, 20:80] = True
    with pytest.raises(TargetViewError, match="no texture"):
        TextureFeatures(flat, [mask], 100)


def test_the_textured_fig3a_converges_and_verifies(tmp_path):
    log = tmp_path / "tex.mcap"
    result = CliRunner().invoke(main, ["run", str(ROOT / "experiments/fig3a-texture.yaml"),
                                       "--log", str(log)])
    assert result.exit_code == 0 and "status: converged" in result.output, result.output
    share = float(result.output.split("% of the start-target distance")[0].split("(")[-1])
    assert share < 1.0
    data = read_log(log)
    assert data.target_labels is not None and "correlation" in data.moves[-1].features_note
    replay = CliRunner().invoke(main, ["replay", str(log), "--verify", "--out",
                                       str(tmp_path / "fig")])
    assert "aligned as in the run; largest |omega| difference 0" in replay.output, \
        replay.output


def _spec(tmp_path: Path, **changes) -> Path:
    spec = yaml.safe_load((ROOT / "experiments/fig3a-texture.yaml").read_text())
    spec["landmarks"][0]["texture"] = str(ROOT / "experiments/textures/poster.png")
    for key, value in changes.items():
        if key == "texture":
            spec["landmarks"][0]["texture"] = value
        else:
            spec[key] = value
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.parametrize("changes, words", [
    ({"texture": "missing.png"}, "landmarks[0].texture: cannot read"),
    ({"texture": "tiny.png"}, "landmarks[0].texture: "),
    ({"texture": None}, "features: texture aligns on the landmarks' textures"),
])
def test_bad_textures_exit_2_naming_the_key(tmp_path, changes, words):
    cv2.imwrite(str(tmp_path / "tiny.png"), np.zeros((4, 4), np.uint8))
    path = _spec(tmp_path, **changes)
    result = CliRunner().invoke(main, ["validate", str(path)])
    assert result.exit_code == 2 and words in result.output, result.output


def test_a_drifting_exposure_brightens_the_poster_and_the_servo_holds(tmp_path):
    # scene.exposure with textured landmarks: each frame's grey levels scaled by the gain
    # (1 + drift x moves / 100, and the flicker); correlation is blind to it
    from uvs.runs.run import Run
    from uvs.spec.schema import load_spec

    spec, _ = load_spec(_spec(tmp_path, scene={"exposure": {"drift": 1.0}}))
    run = Run(spec, render=False)
    scene, pose = run.scene, spec.cam2world("target")
    mask = scene.contours.masks[0]
    first = scene.camera_image(pose)[mask].mean()
    for _ in range(30):
        scene.tick()
    later = scene.camera_image(pose)[mask].mean()
    assert later == pytest.approx(1.3 * first, rel=0.02)
    result = CliRunner().invoke(main, ["run", str(_spec(tmp_path, scene={
        "exposure": {"drift": -0.9, "flicker": 0.05}})), "--no-log"])
    assert result.exit_code == 0 and "status: converged" in result.output, result.output


def test_visps_photometric_scene_converges_from_visps_start():
    # experiments/photometric.yaml: ViSP's example's plane, camera and start (cMo = (0, 0,
    # 1.2), theta-u (15, -5, 20) deg) in uvs's terms, the target view 1 m in front
    import numpy as np
    from scipy.spatial.transform import Rotation

    from uvs.geometry import invert
    from uvs.runs.run import run_spec
    from uvs.spec.schema import load_spec

    spec, _ = load_spec(ROOT / "experiments/photometric.yaml")
    c_m_o = np.eye(4)
    c_m_o[:3, :3] = Rotation.from_rotvec(np.radians([15, -5, 20])).as_matrix()
    c_m_o[:3, 3] = [0, 0, 1.2]
    np.testing.assert_allclose(invert(spec.cam2world("start")), c_m_o, atol=1e-5)
    result = run_spec(spec)
    assert result.outcome.status == "converged"
    assert result.position_error < 0.01 * result.start_distance
    assert result.orientation_error < 1.0


def test_a_poster_over_a_textured_background_converges_and_verifies(tmp_path):
    # experiments/fig3a-texture-backdrop.yaml: the patch's surroundings are a photograph-like
    # backdrop, composed behind the poster (world.scene_render.compose)
    from uvs.runs.run import Run
    from uvs.spec.schema import load_spec

    path = ROOT / "experiments/fig3a-texture-backdrop.yaml"
    spec, _ = load_spec(path)
    scene = Run(spec, render=False).scene
    image = scene.camera_image(spec.cam2world("target"))
    outside = ~scene.contours.masks[0]
    assert image[outside].std() > 20  # texture around the patch, not black
    log = tmp_path / "b.mcap"
    result = CliRunner().invoke(main, ["run", str(path), "--log", str(log)])
    assert result.exit_code == 0 and "status: converged" in result.output, result.output
    replay = CliRunner().invoke(main, ["replay", str(log), "--verify", "--out",
                                       str(tmp_path / "fig")])
    assert "largest |omega| difference 0" in replay.output, replay.output
