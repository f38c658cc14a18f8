"""Weighting by noise (servo.weighting: noise): rows of omega noisier than the typical row are
brought down to its noise in every step, norm and update; noise-free runs are unchanged and
records carry omega as measured."""

import numpy as np
import pytest

from uvs.records import Actuators, Measurement
from uvs.runs.run import Run
from uvs.servo import Controller, ServoConfig
from uvs.servo.loop import ServoLoop
from uvs.servo.noise import row_weights
from uvs.spec.schema import load_spec

ACTS = Actuators(names=("a", "b", "c"), kinds=("translation",) * 3)


class Plant:
    """omega = A x + noise, the last row ``loud`` times noisier than the others."""

    def __init__(self, noise: float, loud: float, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.a = np.vstack([np.eye(3), 0.5 * np.eye(3)])
        self.x = np.array([0.8, -0.6, 0.5])
        self.std = noise * np.r_[np.ones(5), loud]
        self.raw = np.zeros(6)

    def measure(self) -> Measurement:
        self.raw = self.a @ self.x + self.rng.normal(0.0, 1.0, 6) * self.std
        return Measurement(self.raw.copy())

    def actuate(self, cmd: np.ndarray) -> None:
        self.x = self.x + cmd


def test_rows_noisier_than_the_median_are_brought_down_to_it():
    std = np.array([0.01, 0.01, 0.01, 0.001, 0.03, 0.02])
    assert row_weights(std, np.arange(6)) == pytest.approx([1, 1, 1, 1, 1 / 3, 1 / 2])
    # only the servoed rows are weighed, against their own median (0.02 here)
    assert row_weights(std, np.array([0, 4, 5])) == pytest.approx([1, 1, 1, 1, 2 / 3, 1])
    assert np.array_equal(row_weights(np.zeros(6), np.arange(6)), np.ones(6))


def test_the_loop_sees_weighted_rows_and_records_them_as_measured():
    plant = Plant(0.01, loud=10.0)
    loop = ServoLoop(plant.measure, plant.actuate, ACTS,
                     ServoConfig.of(weighting="noise", noise_samples=40))
    loop.begin()
    assert loop.weights is not None
    assert loop.weights[:5] == pytest.approx(np.ones(5), abs=0.35)
    assert 0.05 < loop.weights[5] < 0.15  # a tenth, as sampled from 40 frames
    # the noise floor is the weighted rows': the loud row no longer dominates it
    assert loop.noise_norm < 0.5 * np.linalg.norm(plant.std)
    record = next(loop.rest(1))
    few = Plant(0.01, loud=10.0)
    calls = []
    counted = ServoLoop(lambda: calls.append(1) or few.measure(), few.actuate, ACTS,
                        ServoConfig.of(weighting="noise", noise_samples=3))
    counted.begin()  # three frames show noise; each row's is then measured from thirty
    assert len(calls) == 30
    assert np.allclose(record.omega, plant.raw)
    assert np.allclose(loop.last.omega, plant.raw * loop.weights)


def _settled_error(weighting: str, seed: int) -> float:
    plant = Plant(0.01, loud=20.0, seed=seed)
    cfg = ServoConfig.of(method="broyden", weighting=weighting, perturbation_translation=0.05,
                      step_translation=0.5, tolerance=1e-4, max_moves=400, frames=64,
                      noise_samples=10)
    c = Controller(plant.measure, plant.actuate, ACTS, cfg)
    list(c.run())
    assert c.outcome.status == "converged", c.outcome
    return float(np.linalg.norm(plant.x))


def test_a_loud_row_weighs_what_it_is_worth():
    # one row 20 times noisier than the rest: as measured it pulls the settled state off by
    # its noise (errors 0.0011-0.0152 over these seeds, median 0.0044); weighted, 0.0004-0.0017
    plain = [_settled_error("none", seed) for seed in range(6)]
    weighted = [_settled_error("noise", seed) for seed in range(6)]
    assert max(weighted) < 0.003 and np.median(weighted) < 0.5 * np.median(plain)


def test_noise_free_runs_are_unchanged_by_weighting(experiments):
    spec, _ = load_spec(experiments / "fig3a.yaml")
    weighted = spec.model_copy(update={"servo": spec.servo.model_copy(
        update={"weighting": "noise"})})
    one, two = list(Run(spec, render=False).moves()), list(Run(weighted, render=False).moves())
    assert len(one) == len(two)
    for a, b in zip(one, two, strict=True):
        assert np.array_equal(a.omega, b.omega) and np.array_equal(a.command, b.command)
