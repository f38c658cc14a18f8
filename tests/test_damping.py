"""servo.damping: a step damped by one frame's noise (frame) or by the noise of the measurement
it is computed from, settling shrinking each direction by its signal-to-noise ratio
(measured); noise-free runs are unchanged."""

import numpy as np
import pytest

from uvs.bench.trials import random_starts, trial
from uvs.runs.run import Run
from uvs.servo.noise import solve
from uvs.spec.schema import load_spec

JAC = np.diag([1.0, 0.01])  # the second direction: a move barely changes omega
ONES = np.ones(2)


def test_a_weak_direction_measured_above_the_noise_is_corrected_in_full_when_shrunk():
    omega = np.array([0.5, 0.5])  # both components five times the noise of 0.1
    pinv = -np.linalg.pinv(JAC) @ omega
    damped, shrunk = solve(JAC, omega, ONES, 0.1), solve(JAC, omega, ONES, 0.1, shrink=True)
    # Tikhonov by the noise moves the weak direction by 1% of what it takes
    assert damped[1] == pytest.approx(pinv[1] * 0.01 ** 2 / (0.01 ** 2 + 0.1 ** 2))
    # shrinking by the signal-to-noise ratio: 0.25 / (0.25 + 0.01 / 2) of it
    assert shrunk == pytest.approx(pinv * 0.25 / 0.255)


def test_a_direction_within_the_noise_is_hardly_corrected_when_shrunk():
    omega = np.array([0.5, 0.01])  # the weak direction's component a tenth of the noise
    shrunk = solve(JAC, omega, ONES, 0.1, shrink=True)
    assert shrunk[1] == pytest.approx(-1.0 * 0.01 ** 2 / (0.01 ** 2 + 0.005))
    assert abs(shrunk[1]) < 0.02 * abs(np.linalg.pinv(JAC)[1, 1] * omega[1])


def test_noise_free_the_step_is_the_pseudo_inverse_either_way():
    omega = np.array([0.3, -0.2])
    pinv = -np.linalg.pinv(JAC) @ omega
    assert np.array_equal(solve(JAC, omega, ONES, 0.0), pinv)
    assert np.array_equal(solve(JAC, omega, ONES, 0.0, shrink=True), pinv)


def _damped(spec, damping: str):
    return spec.model_copy(update={"servo": spec.servo.model_copy(update={"damping": damping})})


def test_noise_free_runs_are_unchanged_by_damping(experiments):
    spec, _ = load_spec(experiments / "fig3a.yaml")
    assert spec.servo_config().noise.damping == "measured"  # the default look-then-move
    one = list(Run(spec, render=False).moves())
    two = list(Run(_damped(spec, "frame"), render=False).moves())
    assert len(one) == len(two)
    for a, b in zip(one, two, strict=True):
        assert np.array_equal(a.omega, b.omega) and np.array_equal(a.command, b.command)


def test_the_ambiguity_valley_at_two_pixels_is_left_with_measured_damping(experiments):
    # fig3a's bench start 3 at 2 px: every move's effect is within one frame's noise, so steps
    # damped by it barely move and the run stalls 2.6 units away (docs/noise.md)
    spec, _ = load_spec(experiments / "fig3a.yaml")
    start = random_starts(spec, 4, rng=spec.seed)[3]
    frame = trial(_damped(spec, "frame"), "broyden", 3, start, noise=2.0, position_tol=0.02)
    measured = trial(spec, "broyden", 3, start, noise=2.0, position_tol=0.02)
    assert frame.status == "stalled" and frame.position_error > 1.0
    assert measured.success and measured.moves < frame.moves


def test_auto_damping_is_the_same_from_a_spec_and_from_the_api():
    # a spec resolves auto by its timing (uvs.spec.schema.damping_of); a ServoConfig built
    # directly (the API) leaves it to the controller of that timing: both must agree
    from uvs.servo.config import ServoConfig
    from uvs.servo.continuous import ContinuousController
    from uvs.servo.loop import ServoLoop
    from uvs.spec.schema import ServoSpec, damping_of

    assert ServoConfig().noise.damping == "auto"
    for mode, kind in (("look_then_move", ServoLoop), ("continuous", ContinuousController)):
        assert damping_of(ServoSpec(timing={"mode": mode})) == kind.AUTO_DAMPING
    assert (ServoLoop.AUTO_DAMPING, ContinuousController.AUTO_DAMPING) == ("measured", "frame")
