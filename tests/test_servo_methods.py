"""Closed-loop regressions of the three methods on the paper's Figure 3 scene."""

import numpy as np
import pytest

from uvs.bench.trials import with_method
from uvs.records import Actuators, Measurement
from uvs.runs.run import Run, run_spec
from uvs.servo import Controller, ServoConfig
from uvs.spec.schema import load_spec, with_appearance

# method -> most moves allowed (measured: 35/195/14 on fig3a, 33/111/22 on fig3b)
BUDGET = {"calibration": 60, "perturbation": 400, "broyden": 40}


@pytest.mark.parametrize("name", ["fig3a", "fig3b"])
@pytest.mark.parametrize("method", sorted(BUDGET))
def test_fig3_converges(experiments, name, method):
    spec, _ = load_spec(experiments / f"{name}.yaml")
    result = run_spec(with_method(spec, method))
    assert result.outcome.status == "converged", result.summary()
    assert result.success(), result.summary()
    assert result.outcome.moves <= BUDGET[method]


@pytest.mark.parametrize("method", sorted(BUDGET))
def test_fixation_holds_the_fixation_point(experiments, method):
    spec, _ = load_spec(experiments / "fig3b.yaml")
    run = Run(with_method(spec, method), render=False)
    width = spec.camera.resolution[0]
    moves = list(run.moves())
    assert run.result.outcome.status == "converged"
    # Before every servo move (once fixation has had its first moves) the landmarks' centroid
    # is within 3 px of where it is in the target image.
    errors = []
    for before, move in zip(moves, moves[1:], strict=False):
        if move.move > 10 and move.kind != "fixation" and before.kind == "fixation":
            e = np.array([before.omega[4::6].mean(), before.omega[5::6].mean()]) * width
            errors.append(np.linalg.norm(e))
    assert errors and max(errors) < 3.0, max(errors)


def test_fixation_gives_fewer_rotations_to_servo(experiments):
    spec, _ = load_spec(experiments / "fig3b.yaml")
    run = Run(spec, render=False)
    moves = list(run.moves())
    assert run.controller.axes == (0, 1, 2, 5)
    assert all(m.jacobian.shape[1] == 4 for m in moves if m.jacobian is not None)


def test_perturbation_column_matches_finite_differences():
    """The perturbation method's L_j, from moves at speed, against a central difference."""
    rng = np.random.default_rng(5)
    a = rng.normal(size=(6, 3))
    q = rng.normal(size=(6, 3, 3)) * 0.2  # a quadratic plant: curvature along the trajectory
    state = {"x": np.array([0.5, -0.3, 0.2])}

    def f(x):
        return a @ x + np.einsum("ijk,j,k->i", q, x, x)

    def jac(x):
        return a + np.einsum("ijk,k->ij", q, x) + np.einsum("ijk,j->ik", q, x)

    acts = Actuators(names=("a", "b", "c"), kinds=("translation",) * 3)
    cfg = ServoConfig.of(method="perturbation", perturbation_translation=1e-3,
                         step_translation=0.05, initial_motion="none", max_moves=12)
    c = Controller(lambda: Measurement(f(state["x"])),
                   lambda cmd: state.__setitem__("x", state["x"] + cmd), acts, cfg)
    moves = list(c.run())[1:]  # without the start record
    # Second cycle, axis 0: moves[9] reference, [10] plus, [11] minus, at speed 0.05 per move.
    ref_move, plus, minus = moves[9], moves[10], moves[11]
    assert np.abs(ref_move.command).max() > 0.02  # the trajectory is moving
    est = minus.jacobian[:, 0]
    x_at = state["x"] - minus.command  # the pose after the plus move
    ref = jac(x_at)[:, 0]
    np.testing.assert_allclose(est, ref, atol=0.02 * np.abs(ref).max())
    # The paper's literal comparison with the previous unperturbed move is off by the
    # trajectory's curvature, which is what the interpolation removes.
    delta = plus.command[0] - ref_move.command[0]
    naive = ((plus.omega - ref_move.omega) - (ref_move.omega - moves[8].omega)) / delta
    assert np.abs(naive - ref).max() > 0.1 * np.abs(ref).max()


def test_perturbation_reference_moves_refine_the_estimate_along_the_trajectory():
    """After each reference move the estimate reproduces the change seen along the speeds it
    moved at (a secant correction), so columns do not grow as old as a cycle."""
    rng = np.random.default_rng(7)
    a = rng.normal(size=(6, 3))
    q = rng.normal(size=(6, 3, 3)) * 0.2
    state = {"x": np.array([0.5, -0.3, 0.2])}

    def f(x):
        return a @ x + np.einsum("ijk,j,k->i", q, x, x)

    acts = Actuators(names=("a", "b", "c"), kinds=("translation",) * 3)
    cfg = ServoConfig.of(method="perturbation", perturbation_translation=1e-3,
                         step_translation=0.05, initial_motion="none", max_moves=30)
    c = Controller(lambda: Measurement(f(state["x"])),
                   lambda cmd: state.__setitem__("x", state["x"] + cmd), acts, cfg)
    moves = list(c.run())
    refs = [i for i, m in enumerate(moves) if m.note == "reference" and np.any(m.command)]
    assert len(refs) >= 5
    for i in refs:
        m, before = moves[i], moves[i - 1]
        assert m.updated_column == -1
        np.testing.assert_allclose(m.jacobian @ m.command, m.omega - before.omega,
                                   atol=1e-12 * np.abs(m.omega).max())


@pytest.mark.slow
@pytest.mark.parametrize("name", ["rvc3", "visp-4pts"])
def test_perturbation_converges_on_the_peer_scenes(experiments, name):
    """The paper's method from each peer scene's own start to 1e-8 (with projective
    appearance, which removes the single square's ambiguity): on rvc3 it used to drive past
    the landmark (lost at move 61), on visp-4pts to creep along the valley of two nearly
    parallel columns (|omega| 6e-5 after 1,000 moves)."""
    spec, _ = load_spec(experiments / f"{name}.yaml")
    spec = with_method(with_appearance(spec, "projective"), "perturbation", tolerance=1e-8)
    result = run_spec(spec)
    assert result.outcome.status == "converged", result.summary()
    assert result.outcome.moves <= 450
    assert result.position_error < 1e-6 * result.start_distance
    assert result.orientation_error < 1e-3


def test_divergence_ends_with_a_reason():
    # A plant that drifts away by half its error every move, faster than the step limit lets
    # any estimate pull it back.
    state = {"x": np.ones(2)}

    def actuate(cmd):
        state["x"] = 1.5 * state["x"] + cmd

    acts = Actuators(names=("a", "b"), kinds=("translation",) * 2)
    for method in ("calibration", "broyden", "perturbation"):
        state["x"] = np.ones(2)
        cfg = ServoConfig.of(method=method, perturbation_translation=0.01, step_translation=0.05,
                          divergence_factor=5.0, max_moves=500)
        c = Controller(lambda: Measurement(np.concatenate([state["x"], np.zeros(4)])), actuate,
                       acts, cfg)
        list(c.run())
        assert c.outcome.status == "diverged", method
        assert "exceeds 5 x its initial" in c.outcome.reason


def test_a_motion_that_changes_nothing_stalls():
    # The appearance does not depend on the motion at all: no cycle ever improves, nothing grows.
    acts = Actuators(names=("a",), kinds=("translation",))
    cfg = ServoConfig.of(method="calibration", divergence_cycles=4, max_moves=500)
    c = Controller(lambda: Measurement(np.full(6, 0.1)), lambda cmd: None, acts, cfg)
    list(c.run())
    assert c.outcome.status == "stalled" and "no improvement" in c.outcome.reason
    assert "condition number" in c.outcome.reason
    assert c.outcome.best_norm == pytest.approx(np.linalg.norm(np.full(6, 0.1)))


def test_slowly_rising_error_is_a_divergence():
    # |omega| creeps up by 2% a move, whatever the command: below the divergence factor for
    # a long time, but rising over the last cycles, which is a divergence, not a stall.
    state = {"k": 0}

    def measure():
        return Measurement(np.full(6, 0.1) * 1.02 ** state["k"])

    def actuate(cmd):
        state["k"] += 1

    acts = Actuators(names=("a",), kinds=("translation",))
    cfg = ServoConfig.of(method="calibration", divergence_cycles=5, divergence_factor=1e6,
                      max_moves=500)
    c = Controller(measure, actuate, acts, cfg)
    list(c.run())
    assert c.outcome.status == "diverged" and "rising" in c.outcome.reason


@pytest.mark.slow
@pytest.mark.parametrize("name", ["fig3a", "fig3b", "fig3-two-landmarks"])
@pytest.mark.parametrize("method", ["calibration", "perturbation", "broyden"])
def test_no_precision_floor(experiments, name, method):
    spec, _ = load_spec(experiments / f"{name}.yaml")
    spec = with_method(spec, method, tolerance=1e-8)
    result = run_spec(spec)
    assert result.outcome.status == "converged", result.summary()
    assert result.outcome.omega_norm < 1e-8
    assert result.position_error < 1e-4 * result.start_distance
    assert result.orientation_error < 0.01


def test_a_tolerance_below_what_can_be_measured_stalls(experiments):
    # One fronto-parallel landmark under weak perspective, near its target: tilting the camera
    # changes omega only to second order (a near-singular Jacobian), and a tolerance of 1e-17
    # is below the rounding of omega itself. The run cannot get there and says so, with the
    # best |omega| it reached, instead of calling it a divergence.
    spec, _ = load_spec(experiments / "fig3a.yaml")
    camera = spec.camera.model_copy(update={"projection": "weak_perspective"})
    landmark = spec.landmarks[0].model_copy(update={"rotation": (0.0, 0.0, 0.0)})
    start = spec.start.model_copy(update={"position": (0.05, -0.05, -10.1),
                                          "look_at": (0.0, 0.0, 0.0)})
    spec = spec.model_copy(update={"landmarks": [landmark], "start": start, "camera": camera})
    spec = with_method(spec, "calibration", tolerance=1e-17)
    result = run_spec(spec)
    assert result.outcome.status == "stalled", result.summary()
    assert "condition number" in result.outcome.reason
    assert result.outcome.best_norm <= result.outcome.omega_norm and result.outcome.best_move > 0


def test_lost_landmark_ends_as_lost(experiments):
    # Bounded field of view and a start from which the landmark leaves the image.
    spec, _ = load_spec(experiments / "fig3a.yaml")
    camera = spec.camera.model_copy(update={"field_of_view": "bounded"})
    start = spec.start.model_copy(update={"position": (0.0, 0.0, -2.5), "look_at": (3.5, 0, 0)})
    spec = spec.model_copy(update={"camera": camera, "start": start})
    result = run_spec(spec)
    assert result.outcome.status == "lost"
    assert "landmark 0" in result.outcome.reason and "image" in result.outcome.reason


def test_two_landmarks_use_all_rows(experiments):
    spec, _ = load_spec(experiments / "fig3-two-landmarks.yaml")
    run = Run(spec, render=False)
    moves = list(run.moves())
    assert moves[-1].omega.size == 12 and moves[-1].jacobian.shape == (12, 6)
    assert run.result.outcome.status == "converged" and run.result.success()


def test_one_registry_names_the_methods_and_runs_each_in_both_timings():
    from uvs.servo.config import CHOICES, METHODS
    from uvs.servo.continuous import ContinuousController
    from uvs.servo.controller import Controller
    from uvs.servo.methods import LOOK_THEN_MOVE
    from uvs.servo.registry import CONTINUOUS, controller_class

    assert tuple(LOOK_THEN_MOVE) == tuple(CONTINUOUS) == METHODS
    assert set(CHOICES["method"]) == set(METHODS) | {"ibvs"}
    for method in METHODS:
        assert controller_class(method, "look_then_move") is Controller
        assert issubclass(controller_class(method, "continuous"), ContinuousController)
    with pytest.raises(ValueError, match="ibvs"):
        controller_class("ibvs", "continuous")
