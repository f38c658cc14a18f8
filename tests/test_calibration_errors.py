"""The simulator's calibration truths (lens distortion, camera mounting, actuator errors), the
calibrated baseline as a method with its beliefs, and bench sweeps over spec keys."""

from __future__ import annotations

import csv

import cv2
import numpy as np
import pytest
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.geometry import euler_to_matrix, look_at
from uvs.robots.actuation import Actuation
from uvs.robots.free_flyer import FreeFlyer
from uvs.world.camera import Intrinsics, project


def test_distortion_matches_opencv_project_points():
    rng = np.random.default_rng(0)
    coeffs = (-0.2, 0.05, 0.001, -0.002, 0.01)
    intr = Intrinsics(640, 480, 800.0, distortion=coeffs)
    cam = look_at([0.3, -0.2, -6], [0, 0, 0])
    world = rng.uniform(-2, 2, (50, 3)) * [1, 1, 0.2]
    ours = project(world, cam, intr)
    inv = np.linalg.inv(cam)
    rvec, _ = cv2.Rodrigues(inv[:3, :3])
    k = np.array([[800.0, 0, 320], [0, 800.0, 240], [0, 0, 1]])
    ref, _ = cv2.projectPoints(world, rvec, inv[:3, 3], k, np.array(coeffs))
    np.testing.assert_allclose(ours, ref[:, 0, :], atol=1e-9)


def test_distortion_curves_rendered_edges(experiments, tmp_path):
    from uvs.spec.schema import load_spec
    from uvs.world.render import render

    spec, _ = load_spec(experiments / "fig3a.yaml")
    straight = render(spec.landmark_objects(), spec.cam2world("target"), spec.intrinsics())
    bent = spec.model_copy(update={"camera": spec.camera.model_copy(
        update={"distortion": (-0.3, 0, 0, 0, 0)})})
    curved = render(bent.landmark_objects(), bent.cam2world("target"), bent.intrinsics())
    assert np.abs(straight.astype(int) - curved.astype(int)).max() > 100
    assert straight.sum() > curved.sum()  # barrel distortion shrinks the landmark


def test_distortion_that_folds_is_refused(tmp_path):
    p = tmp_path / "fold.yaml"
    p.write_text("name: f\ncamera: {distortion: [-2.0, 0, 0, 0, 0]}\nlandmarks:\n"
                 "  - preset: l_shape\nstart: {position: [0, 0, -6], look_at: [0, 0, 0]}\n"
                 "target: {position: [0, 0, -5], look_at: [0, 0, 0]}\n")
    out = CliRunner().invoke(main, ["validate", str(p)])
    assert out.exit_code == 2 and "camera: distortion: the radial factor folds" in out.output


def test_mount_rotation_turns_the_actuator_frame():
    rot = euler_to_matrix([0, 0, 90])
    flyer = FreeFlyer(np.eye(4), rot)
    flyer.actuate(np.array([1.0, 0, 0, 0, 0, 0]))
    np.testing.assert_allclose(flyer.cam2world[:3, 3], rot @ [1, 0, 0], atol=1e-12)


def test_actuation_scale_noise_and_backlash():
    act = Actuation(2, scale_error=[0.1, -0.2])
    np.testing.assert_allclose(act.execute(np.array([1.0, 1.0])), [1.1, 0.8])
    act = Actuation(1, noise=0.05, rng=3)
    runs = np.array([act.execute(np.array([2.0]))[0] for _ in range(4000)])
    assert abs(runs.mean() - 2.0) < 0.01 and abs(runs.std() - 0.1) < 0.01
    act = Actuation(1, backlash=[0.2])
    first = act.execute(np.array([1.0]))[0]
    assert first == pytest.approx(0.9)  # the drive takes up half the play (it starts centred)
    assert act.execute(np.array([0.5]))[0] == pytest.approx(0.5)  # same direction: all of it
    assert act.execute(np.array([-0.5]))[0] == pytest.approx(-0.3)  # reversing: play lost
    assert act.execute(np.array([-0.1]))[0] == pytest.approx(-0.1)


def test_ibvs_runs_as_a_method_and_says_calibrated(experiments, tmp_path):
    spec = tmp_path / "ibvs.yaml"
    spec.write_text((experiments / "fig3a.yaml").read_text().replace(
        "method: broyden", "method: ibvs"))
    log = tmp_path / "i.mcap"
    out = CliRunner().invoke(main, ["run", str(spec), "--log", str(log)])
    assert out.exit_code == 0 and "CALIBRATED" in out.output and "converged" in out.output
    out = CliRunner().invoke(main, ["replay", str(log), "--out", str(tmp_path / "f")])
    assert out.exit_code == 0 and "CALIBRATED" in out.output
    arm = tmp_path / "arm.yaml"
    arm.write_text((experiments / "fig4.yaml").read_text().replace(
        "method: broyden", "method: ibvs"))
    # on an arm it drives the joints through the arm's kinematic Jacobian (CALIBRATED)
    out = CliRunner().invoke(main, ["run", str(arm), "--no-log"])
    assert out.exit_code == 0 and "CALIBRATED" in out.output and "converged" in out.output


def test_ibvs_beliefs_change_its_result(experiments):
    from uvs.bench.trials import random_starts, run_baseline
    from uvs.runs.run import Start
    from uvs.spec.schema import load_spec

    spec, _ = load_spec(experiments / "fig3a.yaml")
    start = random_starts(spec, 1, rng=1)[0]
    truth = run_baseline(spec, Start(start, pixel_noise=0.0))
    wrong = spec.model_copy(update={"servo": spec.servo.model_copy(update={
        "ibvs": spec.servo.ibvs.model_copy(update={"focal_length": 1200.0})})})
    off = run_baseline(wrong, Start(start, pixel_noise=0.0))
    assert truth.outcome.status == "converged"
    assert off.outcome.moves != truth.outcome.moves or off.position_error != truth.position_error


def test_sweep_runs_every_value_and_refuses_bad_keys(experiments, tmp_path):
    spec = str(experiments / "fig3a.yaml")
    out = CliRunner().invoke(main, ["bench", spec, "--starts", "2", "--methods", "broyden",
                                    "--noise", "0", "--out", str(tmp_path / "b"), "--sweep",
                                    "robot.mount_rotation=[0,0,0];[15,0,0]"])
    assert out.exit_code == 0, out.output
    with open(tmp_path / "b" / "results.csv", encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 4 and {r["robot.mount_rotation"] for r in rows} == {"[0,0,0]",
                                                                            "[15,0,0]"}
    for bad, needle in (("camera.distorton=[0,0,0,0,0]", "did you mean 'distortion'"),
                        ("camera.distortion=[1,2]", "camera.distortion"),
                        ("camera.blur=1;1", "given twice"), ("nonsense", "KEY=V1;V2")):
        out = CliRunner().invoke(main, ["bench", spec, "--starts", "2", "--out",
                                        str(tmp_path / "c"), "--sweep", bad])
        assert out.exit_code == 2 and needle in out.output, (bad, out.output)
        assert not (tmp_path / "c" / "results.csv").exists()
