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
