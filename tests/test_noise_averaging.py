"""With measurement noise: precise measurements average frames at rest, sweeps and settling use
them, and a noisy run ends close to its target on a short path."""

import numpy as np
import pytest

from uvs.bench.trials import random_starts, with_method
from uvs.records import Actuators, Measurement
from uvs.runs.run import Run, Start
from uvs.servo import Controller, ServoConfig
from uvs.servo.loop import ServoLoop
from uvs.spec.schema import load_spec


class NoisyPlant:
    """omega = A x + noise: a linear, well-conditioned plant of three axes."""

    def __init__(self, noise: float, seed: int = 0):
        self.rng = np.random.default_rng(seed)
        self.a = np.vstack([np.eye(3), 0.5 * np.eye(3)])
        self.x = np.array([0.8, -0.6, 0.5])
        self.noise, self.calls = noise, 0
        self.fails = lambda call: False  # which calls see no landmark

    def measure(self) -> Measurement:
        self.calls += 1
        if self.fails(self.calls):
            return Measurement(np.zeros(0), ok=False, reason="a frame without the landmark")
        return Measurement(self.a @ self.x + self.rng.normal(0.0, self.noise, 6))

    def actuate(self, cmd: np.ndarray) -> None:
        self.x = self.x + cmd


ACTS = Actuators(names=("a", "b", "c"), kinds=("translation",) * 3)


def _loop(plant: NoisyPlant, **cfg) -> ServoLoop:
    loop = ServoLoop(plant.measure, plant.actuate, ACTS, ServoConfig.of(**cfg))
    loop.begin()
    return loop


def test_frames_at_rest_average_the_noise_down():
    plant = NoisyPlant(0.01)
    loop = _loop(plant, noise_samples=10)
    spread = []
    for _ in range(40):
        list(loop.rest(16))
        spread.append(loop.last.omega)
    # the mean of 16 frames: its noise a quarter of one frame's (within sampling error)
    per_entry = np.std(spread, axis=0, ddof=1)
    assert np.all(per_entry < 0.01 / 4 * 1.5) and np.all(per_entry > 0.01 / 4 / 1.5)
    assert loop.last_frames == 16 and loop.floor() == pytest.approx(loop.noise_norm / 4)
    assert loop.moves == 40 and loop.frames == 40 * 16


def test_a_frame_that_fails_is_left_out_of_the_mean():
    plant = NoisyPlant(0.01)
    loop = _loop(plant, noise_samples=3, lost_grace=5)
    plant.fails = lambda call: call % 5 == 0  # one frame in five shows no landmark
    assert len(list(loop.rest(16))) == 1
    assert loop.last and loop.last_frames == 16 and loop.frames == 16
    first = plant.calls + 1
    plant.fails = lambda call: first < call < first + 16  # all but the rest's first frame fail
    failed, undo = list(loop.rest(16))
    assert np.all(np.isnan(failed.omega)) and undo.kind == "recover"
    assert "(15 of 16 frames at rest)" in failed.note


def test_precise_frames_follow_the_noise_and_the_tolerance():
    quiet = _loop(NoisyPlant(0.0))
    assert quiet.precise_frames() == 1  # nothing to average noise-free
    noisy = _loop(NoisyPlant(1e-3), tolerance=1e-3, frames=64)
    # (2 x noise / tolerance)^2 frames bring the noise of the mean to half the tolerance
    assert 1 < noisy.precise_frames() < 64
    assert _loop(NoisyPlant(0.1), tolerance=1e-3, frames=64).precise_frames() == 64


@pytest.mark.parametrize("method", ["calibration", "broyden"])
def test_a_noisy_plant_settles_near_its_target(method):
    plant = NoisyPlant(0.01, seed=3)
    cfg = ServoConfig.of(method=method, perturbation_translation=0.05, step_translation=0.5,
                      tolerance=1e-4, max_moves=400, frames=64)
    c = Controller(plant.measure, plant.actuate, ACTS, cfg)
    moves = list(c.run())
    assert c.outcome.status == "converged", c.outcome
    # one frame's noise in x is 0.01 / |A column| ~ 0.009; averaged and settled, far below
    assert np.linalg.norm(plant.x) < 0.003
    assert c.outcome.frames > c.outcome.moves  # frames at rest were averaged ...
    assert {m.frames for m in moves if m.note == "settle"} == {64}  # ... for every settle step
    assert any(m.kind == "rest" for m in moves)


def test_noise_free_runs_average_nothing(experiments):
    spec, _ = load_spec(experiments / "fig3a.yaml")
    run = Run(spec, render=False)
    moves = list(run.moves())
    assert all(m.frames == 1 for m in moves) and not any(m.kind == "rest" for m in moves)
    assert run.result.outcome.frames == run.result.outcome.moves


@pytest.mark.slow
def test_noise_costs_a_short_path(experiments):
    # fig3a, points at 0.5 px, 4 seeded starts: close, on a short path, in few moves
    # (benchmarks/servo_methods.py measures this over 200 starts; these 4: paths 1.42-1.64,
    # 47-53 moves)
    spec, _ = load_spec(experiments / "fig3a.yaml")
    starts = random_starts(spec, 4, rng=spec.seed)
    ratios, moves = [], []
    for start in starts:
        run = Run(with_method(spec, "broyden"), render=False, start=Start(start, pixel_noise=0.5))
        list(run.moves())
        result = run.result
        assert result.success(0.02), result.summary()
        ratios.append(result.path_ratio)
        moves.append(result.outcome.moves)
    assert np.median(ratios) < 2.0 and np.median(moves) < 80


@pytest.mark.parametrize("settle_moves, expected", [(None, 16), (8, 8), (3, 3)])
def test_settling_takes_the_timings_own_number_of_averaging_moves(settle_moves, expected):
    # unset, look-then-move settles by 16 averaging moves (what measured best at 2 px); a set
    # number is kept
    plant = NoisyPlant(0.01, seed=3)
    cfg = ServoConfig.of(method="broyden", perturbation_translation=0.05,
                         step_translation=0.5, tolerance=1e-4, max_moves=400, frames=64,
                         settle_moves=settle_moves)
    c = Controller(plant.measure, plant.actuate, ACTS, cfg)
    moves = list(c.run())
    assert c.outcome.status == "converged", c.outcome
    assert f"then {expected} averaging moves" in c.outcome.reason
    assert sum(m.note == "settle" for m in moves) >= expected


@pytest.mark.parametrize("settle_moves, look, in_time", [(None, 16, 8), (5, 5, 5)])
def test_each_timing_resolves_an_unset_number_of_averaging_moves(settle_moves, look, in_time):
    # 16 cost broyden in time more frames for the same success (docs/noise.md): 8 there
    from uvs.servo.continuous import ContinuousController
    from uvs.servo.core import ServoCore

    plant = NoisyPlant(0.01)
    cores = {}
    for timing, kind in (("look_then_move", ServoCore), ("continuous", ContinuousController)):
        cfg = ServoConfig.of(timing=timing, settle_moves=settle_moves)
        cores[timing] = kind(plant.measure, plant.actuate, ACTS, cfg).settle_moves()
    assert cores == {"look_then_move": look, "continuous": in_time}


def test_a_spec_leaves_the_number_of_averaging_moves_to_the_timing(experiments):
    spec, _ = load_spec(experiments / "fig3a.yaml")
    assert spec.servo.settle_moves is None


def test_a_settle_in_time_sweeps_again_when_its_step_sends_the_camera_away(experiments,
                                                                            monkeypatch):
    """fig3a-continuous start 42 at 1 px, perturbation: the first settle estimate's steps walk
    the camera off (|omega| 0.011 -> 4.8, 14.6 units off at the frame budget); a fresh sweep
    in its place converges. Look-then-move keeps none (its stall rule ends such a settle)."""
    from uvs.servo.continuous import ContinuousController
    from uvs.servo.core import ServoCore

    assert ServoCore.SETTLE_RESWEEPS == 0 and ContinuousController.SETTLE_RESWEEPS > 0
    spec, _ = load_spec(experiments / "fig3a-continuous.yaml")
    pose = random_starts(spec, 43, rng=spec.seed)[42]
    spec = with_method(spec, "perturbation")

    def settle_sweeps(resweeps: int) -> tuple[str, int]:
        monkeypatch.setattr(ContinuousController, "SETTLE_RESWEEPS", resweeps)
        run = Run(spec, render=False, start=Start(pose, None, 1.0, 42))
        kinds = [(m.kind, m.note) for m in run.moves()]
        assert run.result is not None
        settling = kinds[kinds.index(("step", "settle")):]
        return run.result.outcome.status, sum(
            1 for a, b in zip(settling, settling[1:], strict=False)
            if a[0] != "calibration" and b[0] == "calibration")

    assert settle_sweeps(0) == ("max_moves", 0)
    status, sweeps = settle_sweeps(2)
    assert status == "converged" and sweeps >= 1
