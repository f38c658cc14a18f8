"""Servoing in time (servo.timing: continuous): frames at a rate, delivered late, a velocity per
frame under the robot's limits; the time in every record and log message."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from uvs.bench.trials import make_jobs, run_job, with_method
from uvs.cli.commands import main
from uvs.log import read_log
from uvs.records import Measurement
from uvs.runs.run import Run, run_spec
from uvs.runs.session import logged_run
from uvs.runs.timed import TimedWorld
from uvs.servo.continuous import Motion, pulse
from uvs.servo.perturbed_motion import PerturbedController
from uvs.servo.swept_motion import SweptController
from uvs.spec.schema import load_spec


@pytest.fixture
def continuous(experiments):
    return load_spec(experiments / "fig3a-continuous.yaml")


def test_the_controller_knows_the_motion_it_made():
    # its own velocity ramps, integrated exactly between any two times
    motion = Motion(1, 0.1, np.array([1.0]), np.array([2.0]))
    for wanted in (1.0, 1.0, 1.0, 0.0):
        motion.commit(motion.shape(np.array([wanted])))
    # ramps 0 -> 0.2 -> 0.4 -> 0.6 -> 0.4 (acceleration 2 a second, 0.1 s periods)
    assert motion.between(0.0, 0.4)[0] == pytest.approx(0.01 + 0.03 + 0.05 + 0.05)
    assert motion.between(0.05, 0.15)[0] == pytest.approx(0.0075 + 0.0125)
    assert motion.between(-1.0, 0.0)[0] == 0.0 and motion.between(0.4, 9.0)[0] == 0.0
    for goal, accel, vmax in ((0.1, 2.0, 1.0), (0.5, 2.0, 0.3), (0.1, np.inf, np.inf)):
        ends = pulse(goal, accel, vmax, 1 / 30)
        starts = [0.0] + ends[:-1]
        assert sum((a + b) / 2 / 30 for a, b in zip(starts, ends, strict=True)) == \
            pytest.approx(goal)
        assert ends[-1] == 0.0 and max(ends) <= vmax + 1e-12
        assert max(abs(b - a) for a, b in zip(starts, ends, strict=True)) <= accel / 30 + 1e-12


def test_a_frame_is_delivered_latency_frames_after_its_exposure():
    poses = []
    state = {"x": 0.0}

    def advance(d, seconds):
        state["x"] += float(d[0])

    def capture():
        poses.append(state["x"])
        return Measurement(omega=np.array([state["x"]]))

    world = TimedWorld(advance, capture, 1, rate=10, latency=2, exposure=0.1)
    seen = [world.measure().omega[0]]
    for _ in range(5):
        world.actuate(np.array([1.0]))  # 1 a second, reached by the first period's end
        seen.append(world.measure().omega[0])
    # exposed at the exposure's middle (0.05 s before a period's end), delivered two frames
    # later: 0.0125 into the first ramp (0.05 of it at its end), then 0.1 a period
    assert seen[:3] == [0.0, 0.0, 0.0]
    assert seen[3:] == pytest.approx([0.0125, 0.1, 0.2])
    assert world.time == pytest.approx(0.5)


def test_fig3a_in_time_converges_and_says_how_long_it_took(continuous):
    spec, _ = continuous
    run = Run(spec, render=False)
    times = [m.time for m in run.moves()]
    result = run.result
    assert result.outcome.status == "converged" and result.success(0.01, 1.0), result.summary()
    rate = spec.servo.timing.rate
    assert result.outcome.seconds == pytest.approx(result.outcome.frames / rate)
    assert times == pytest.approx([k / rate for k in range(len(times))])
    assert "robot time: " in result.summary()


def test_latency_with_and_without_compensation(continuous):
    spec, _ = continuous
    for latency in (0, 5):
        for compensate in (True, False):
            tuned = with_method(spec, "broyden", latency_compensation=compensate,
                                timing=spec.servo.timing.model_copy(update={"latency": latency}))
            result = run_spec(tuned)
            assert result.success(0.01, 1.0), (latency, compensate, result.summary())


def test_the_log_carries_the_simulated_time(continuous, tmp_path):
    spec, text = continuous
    spec = with_method(spec, "broyden", max_moves=60)  # a part of the run is enough
    logged_run(spec, text, tmp_path / "c.mcap")
    data = read_log(tmp_path / "c.mcap", keep_images=False)
    rate = spec.servo.timing.rate
    assert [m.time for m in data.moves] == pytest.approx([m.move / rate for m in data.moves])
    assert data.result["robot_seconds"] == f"{60 / rate:.6g}"
    from uvs.plots.figures import errors  # what uvs replay draws

    assert "robot time (s)" in errors(data, tmp_path / "f", "svg").read_text()


def test_a_moving_target_is_followed_in_time(experiments):
    spec, _ = load_spec(experiments / "fig3a-moving-continuous.yaml")
    errors = {}
    for motion in ("estimate", "ignore"):
        moving = with_method(spec, "broyden", target_motion=motion)
        (trial,) = [run_job(j) for j in make_jobs(moving, ["broyden"], [0.0], 1, moving=True)]
        errors[motion] = trial.steady_position_error
    # the first start: 1.1e-7 behind estimating the target's motion, 0.085 ignoring it
    assert errors["estimate"] < 1e-4 and errors["ignore"] > 0.03, errors


@pytest.mark.parametrize("change, key", [
    ("rate: 30", "rate: 0"), ("rate: 30", "rate: 20000"), ("latency: 2", "latency: -1"),
    ("exposure: 0.01", "exposure: 0.05"),
    ("method: broyden", "method: ibvs"),
    ("max_velocity: [2, 2, 2, 30, 30, 30]", "max_velocity: [2, 2, 0, 30, 30, 30]"),
    ("max_acceleration: [4, 4, 4, 60, 60, 60]", "max_acceleration: [4, 4, 4]")])
def test_bad_timing_exits_2_naming_the_key(experiments, tmp_path, change, key):
    text = (experiments / "fig3a-continuous.yaml").read_text()
    assert change in text
    (tmp_path / "c.yaml").write_text(text.replace(change, key))
    out = CliRunner().invoke(main, ["validate", str(tmp_path / "c.yaml")])
    assert out.exit_code == 2 and "Traceback" not in out.output, out.output
    name = key.split(":")[0]
    path = {"rate": "servo.timing", "latency": "servo.timing", "exposure": "servo.timing",
            "method": "servo", "max_velocity": "robot.dynamics",
            "max_acceleration": "robot"}[name]
    assert path in out.output and (name in out.output or "timing.mode" in out.output), \
        out.output


@pytest.mark.parametrize("method", ["perturbation", "calibration"])
def test_the_estimates_in_time_find_a_linear_plants_columns(continuous, method):
    # a linear plant, omega = L x, seen through the timed world (2 frames late, 10 ms
    # exposure): every column fitted from a perturbation, or measured by a sweep's pulse, is
    # L's, and the run converges
    spec, _ = continuous
    spec = with_method(spec, method)
    timing, dyn = spec.servo.timing, spec.robot.dynamics
    true = np.random.default_rng(5).normal(size=(6, 6)) * [0.2, 0.2, 0.2, 0.02, 0.02, 0.02]
    state = {"x": np.array([1.0, -0.5, 0.8, 5.0, -4.0, 3.0])}

    def advance(d, seconds):
        state["x"] = state["x"] + d

    world = TimedWorld(advance, lambda: Measurement(omega=true @ state["x"]), 6, timing.rate,
                       timing.latency, timing.exposure, np.asarray(dyn.max_velocity, float),
                       np.asarray(dyn.max_acceleration, float))
    kind = PerturbedController if method == "perturbation" else SweptController
    controller = kind(world.measure, world.actuate, Run(spec, render=False).robot.actuators,
                      spec.servo_config(), spec.layout())
    moves = list(controller.run())
    assert controller.outcome is not None and controller.outcome.status == "converged"
    if method == "perturbation":
        fitted = [m for m in moves if m.kind == "frame" and m.updated_column is not None]
        assert sorted({m.updated_column for m in fitted}) == list(range(6))
        for m in fitted:
            j = m.updated_column
            assert np.allclose(m.jacobian[:, j], true[:, j], rtol=1e-6, atol=1e-9), j
    else:
        sweeps = [i for i, m in enumerate(moves[1:]) if m.kind == "frame" and
                  moves[i].kind == "calibration"]  # the first frame after each sweep
        assert len(sweeps) >= 3
        for i in sweeps:
            assert np.allclose(moves[i + 1].jacobian, true, rtol=1e-6, atol=1e-9)
    assert np.linalg.norm(true @ state["x"]) < 2 * spec.servo.tolerance


@pytest.mark.parametrize("method", ["perturbation", "calibration"])
def test_fig3a_and_fig3b_in_time_by_the_other_methods(experiments, method):
    for name in ("fig3a-continuous", "fig3b-continuous"):
        spec, _ = load_spec(experiments / f"{name}.yaml")
        trials = [run_job(j) for j in make_jobs(spec, [method], [0.0], 1)]
        assert all(t.success for t in trials), [(t.status, t.position_error) for t in trials]
        assert all(t.seconds > 3 for t in trials)  # slower than broyden, never instant


def test_servoing_in_time_settles_at_the_noise_floor(continuous):
    # 0.5 px: the sweeps average frames at rest, and once |omega| is at the single-frame
    # noise floor the camera comes to rest and settles by averaged steps, as look-then-move
    spec, _ = continuous
    (trial,) = [run_job(j) for j in make_jobs(spec, ["broyden"], [0.5], 1)]
    assert trial.success and trial.status == "converged", (trial.status, trial.position_error)
    assert trial.frames > 500  # frames averaged at rest


def test_every_method_in_time_holds_under_noise(continuous):
    # 0.5 px: calibration's sweeps keep full-size pulses sized by the estimate and the estimate
    # near the floor; the perturbed motion's perturbations stand out of the noise (before, both
    # spent the 3,000 frames at |omega| far above the floor, or diverged). Two starts each.
    spec, _ = continuous
    for method in ("calibration", "perturbation"):
        trials = [run_job(j) for j in make_jobs(spec, [method], [0.5], 2)]
        assert all(t.success and t.status == "converged" for t in trials), \
            [(method, t.status, t.position_error) for t in trials]
        assert all(t.frames < spec.servo.max_moves for t in trials)
    # broyden at 1 px from a start where its first estimate, damped and never updated (the
    # secant window was shorter than the noise allows), left it at |omega| 0.14 for 2,491
    # frames: the noisy rules re-sweep, hold the window open and shrink the correction
    trial = run_job(make_jobs(spec, ["broyden"], [1.0], 9)[8])
    assert trial.success and trial.status == "converged", (trial.status, trial.position_error)


def test_noisy_sweeps_in_time_size_each_pulse_by_the_estimate(continuous):
    # with noise and an estimate a pulse's change stands NOISE_MARGIN times out of the noise of
    # a column from two means of SWEEP_FRAMES frames, within the perturbation size and half a
    # step limit; noise-free, or with no estimate, it is the size asked for
    from uvs.servo.continuous import SWEEP_FRAMES
    from uvs.servo.noise import NOISE_MARGIN

    spec, _ = continuous
    run = Run(with_method(spec, "calibration"), render=False)
    ctl = run.controller
    assert isinstance(ctl, SweptController)
    ctl.jacobian = None
    assert ctl.deliberate(3, -0.5, None) == -0.5
    ctl.jacobian = np.ones((6, 6)) * 1e-3
    assert ctl.deliberate(3, -0.5, ctl.jacobian[:, 3]) == -0.5  # noise-free
    ctl.noise_norm = 0.01
    column = ctl.jacobian[:, 3]
    wanted = NOISE_MARGIN * 0.01 * np.sqrt(2 / SWEEP_FRAMES) / np.linalg.norm(column)
    size = ctl.deliberate(3, -0.5, column)
    assert size == pytest.approx(-min(wanted, 0.5 * ctl.step_limit[3]))
    assert ctl.deliberate(3, 0.5, column * 1e6) == 0.5  # never below the size asked for
    assert ctl.sweep_frames(1.0) == SWEEP_FRAMES
