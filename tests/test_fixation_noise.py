"""Fixation under measurement noise: its 2 x 2 estimate is not corrected from moves whose
predicted effect the noise would hide, so a noisy run keeps its landmarks centred."""

import numpy as np

from uvs.bench.trials import random_starts, with_method
from uvs.layout import FeatureLayout
from uvs.runs.run import Run, Start
from uvs.servo.fixation import Fixation
from uvs.spec.schema import load_spec


class _Loop:  # what Fixation.error_noise reads of a controller
    def __init__(self, noise: np.ndarray, landmarks: int):
        self.noise, self.noise_norm = noise, float(np.linalg.norm(noise))
        self.layout = FeatureLayout.of("affine", landmarks)


def test_the_fixation_error_noise_is_that_of_a_mean_over_the_landmarks():
    per_entry = np.tile([0.1, 0.1, 0.1, 0.1, 0.3, 0.4], 4)  # tx 0.3 and ty 0.4 per landmark
    noise = Fixation.error_noise(_Loop(per_entry, 4))
    # the mean of four independent entries: std / 2 in each of tx, ty
    assert np.isclose(noise, np.hypot(0.3 / 2, 0.4 / 2))
    assert Fixation.error_noise(_Loop(np.zeros(24), 4)) == 0.0


def test_a_noisy_fixated_run_ends_with_its_landmark_centred(experiments):
    """fig3b at 2 px, a start whose run, with the estimate corrected from every fixation move,
    ended 'converged' 77 px off centre and 5.3 degrees off the target (at 2fdbdd9)."""
    spec, _ = load_spec(experiments / "fig3b.yaml")
    pose = random_starts(spec, 19, rng=spec.seed)[18]
    run = Run(with_method(spec, "broyden"), render=False, start=Start(pose, None, 2.0, 18))
    moves = list(run.moves())
    assert run.result.outcome.status == "converged", run.result.summary()
    last = moves[-1].omega
    off = np.hypot(last[4::6].mean(), last[5::6].mean()) * spec.camera.resolution[0]
    assert off < 10.0, off
    assert run.result.orientation_error < 1.0, run.result.summary()


def test_under_noise_a_step_corrects_fixation_columns_with_the_jacobian():
    """broyden's joint update: after a move with servo and fixation parts the estimate
    [jac | fixation columns] reproduces the move's change (the secant condition), so a stale
    fixation column's error is not put into the servo Jacobian alone."""
    from types import SimpleNamespace

    from uvs.records import Measurement
    from uvs.servo.estimate import Secant
    from uvs.servo.methods.broyden import joint_updater

    rng = np.random.default_rng(3)
    servo_true, fix_true = rng.normal(size=(6, 4)), rng.normal(size=(6, 2))
    jac = servo_true.copy()
    fix = SimpleNamespace(columns=fix_true + rng.normal(size=(6, 2)) * 0.5)  # stale
    truth = np.hstack([servo_true, fix_true])
    error_before = np.linalg.norm(np.hstack([jac, fix.columns]) - truth)
    loop = SimpleNamespace(rows=np.arange(6), noise_norm=1e-3)
    step, fix_part, before = rng.normal(size=4), rng.normal(size=2), rng.normal(size=6)
    after = before + servo_true @ step + fix_true @ fix_part
    update = joint_updater(loop, Secant(np.ones(6)), jac, fix.columns, step, fix_part, before)
    assert update(Measurement(omega=after)) == -1
    both = np.hstack([jac, fix.columns])
    np.testing.assert_allclose(both @ np.concatenate([step, fix_part]), after - before,
                               atol=1e-12)
    # a secant update of a linear plant is a projection: the whole estimate nearer the truth
    assert np.linalg.norm(both - truth) < error_before


def test_a_noisy_fixated_run_does_not_run_off_on_a_stale_fixation_column(experiments):
    """fig3b at 0.5 px, a start that diverged 5.8 units from the target when the fixation
    columns of the start's probe stayed in every step's update (at 5920148)."""
    spec, _ = load_spec(experiments / "fig3b.yaml")
    pose = random_starts(spec, 52, rng=spec.seed)[51]
    run = Run(with_method(spec, "broyden"), render=False, start=Start(pose, None, 0.5, 51))
    for _ in run.moves():
        pass
    assert run.result.outcome.status == "converged", run.result.summary()
    assert run.result.success(0.02), run.result.summary()
