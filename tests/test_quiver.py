import numpy as np
import pytest
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.runs.quiver import (
    FieldSpec,
    ambiguous_pose,
    compute_field,
    grid_poses,
    load_data,
    make_scene,
    sample_at,
)
from uvs.spec.schema import load_spec
from uvs.world.camera import Intrinsics, project


def test_ambiguous_viewpoint_has_the_same_weak_perspective_image(experiments):
    spec, _ = load_spec(experiments / "fig6a.yaml")
    lm = spec.landmark_objects()[0]
    pose = spec.cam2world("target")
    mirror = ambiguous_pose(pose, lm)
    weak = Intrinsics(640, 480, 800.0, "weak_perspective")
    full = Intrinsics(640, 480, 800.0, "perspective")
    a = project(lm.world_vertices(), pose, weak)
    b = project(lm.world_vertices(), mirror, weak)
    np.testing.assert_allclose(a, b, atol=1e-9)
    c = project(lm.world_vertices(), pose, full)
    d = project(lm.world_vertices(), mirror, full)
    assert np.abs(c - d).max() > 1.0
    # for a camera looking at the centroid, the mirror camera sits on the viewing direction
    # reflected about the plane normal
    from uvs.geometry import look_at

    centre = lm.world_vertices().mean(axis=0)
    pose = look_at(pose[:3, 3], centre)
    n = lm.normal
    v = pose[:3, 3] - centre
    np.testing.assert_allclose(ambiguous_pose(pose, lm)[:3, 3] - centre, 2 * (v @ n) * n - v,
                               atol=1e-9)


def test_zero_at_the_target_and_towards_it_nearby(experiments):
    spec, _ = load_spec(experiments / "fig6a.yaml")
    scene = make_scene(spec)
    target = spec.cam2world("target")
    s = sample_at(spec, scene, (0, 0, 0), target)
    # at the target only the calibration sweep's own offset remains to undo
    assert np.linalg.norm(s.movement) < 0.35
    near = FieldSpec(depths=(-10.5, -9.5), grid=3, extent=0.6, orientation="target")
    for index, pose in grid_poses(spec, near):
        s = sample_at(spec, scene, index, pose)
        to_target = target[:3, 3] - pose[:3, 3]
        cos = s.movement @ to_target / (np.linalg.norm(s.movement) * np.linalg.norm(to_target))
        assert cos > 0.8, (index, cos)


def test_second_landmark_removes_the_away_region(experiments):
    coarse = FieldSpec(depths=(-10.0,), grid=11, extent=10.0)
    fa, _ = compute_field(load_spec(experiments / "fig6a.yaml")[0], coarse)
    fb, _ = compute_field(load_spec(experiments / "fig6b.yaml")[0], coarse)
    assert fa.away_fraction()[0] > 0.03
    assert fb.away_fraction()[0] < fa.away_fraction()[0] / 3
    # the bad positions cluster around the ambiguous viewpoint
    dist = np.linalg.norm(fa.positions[0, ..., :2] - fa.ambiguous[0, :2], axis=-1)
    assert dist[fa.away[0]].mean() < 0.6 * dist.mean()


@pytest.mark.parametrize("suffix", ["csv", "npz"])
def test_data_round_trip_and_log_replay(experiments, tmp_path, suffix):
    data = tmp_path / f"f.{suffix}"
    log = tmp_path / "f.mcap"
    args = ["quiver", str(experiments / "fig6a.yaml"), "--depths", "-10", "--grid", "5",
            "--jobs", "1", "--out", str(tmp_path / "q.png"), "--data", str(data)]
    if suffix == "npz":
        args += ["--log", str(log)]
    out = CliRunner().invoke(main, args)
    assert out.exit_code == 0, out.output
    assert "% of 25 positions" in out.output and (tmp_path / "q.png").stat().st_size > 5000
    table = load_data(str(data))
    field, _ = compute_field(load_spec(experiments / "fig6a.yaml")[0],
                             FieldSpec((-10.0,), 5, 10.0))
    if suffix == "npz":
        np.testing.assert_allclose(table["movement"], field.movement)
        out = CliRunner().invoke(main, ["replay", str(log), "--out", str(tmp_path / "re")])
        assert out.exit_code == 0, out.output
        printed = [line for line in out.output.splitlines() if line.startswith("z = -10")]
        assert printed and f"{100 * field.away_fraction()[0]:.1f}%" in printed[0]
        assert (tmp_path / "re" / "quiver.png").stat().st_size > 5000
    else:
        np.testing.assert_allclose(table["dx"], field.movement[..., 0].ravel(), rtol=1e-8)


def test_quiver_rejects_the_arm(experiments):
    out = CliRunner().invoke(main, ["quiver", str(experiments / "fig4.yaml")])
    assert out.exit_code == 2 and "robot.model" in out.output


def test_quiver_away_measures_at_its_gain_through_the_spec(monkeypatch):
    # tools/reports.py runs benchmark scripts in its own process: a gain the script once set
    # in a module global made the projective quiver reports measured after it in CI differ
    # (6.3% away); the gain is the spec's perspective_gain now, and no global holds one
    import sys
    from pathlib import Path

    from uvs.vision import projective

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
    import quiver_away

    def fail(spec, *_args, **_kwargs):
        assert spec.perspective_gain == 1.0 and spec.layout().gain == 1.0
        raise RuntimeError("no field")

    kept = projective.PERSPECTIVE_GAIN
    monkeypatch.setattr(quiver_away, "compute_field", fail)
    monkeypatch.setattr(sys, "argv", ["quiver_away.py", "--gain", "1"])
    with pytest.raises(RuntimeError, match="no field"):
        quiver_away.main()
    assert projective.PERSPECTIVE_GAIN == kept == 2.5
