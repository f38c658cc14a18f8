import ast
import importlib
import inspect
import subprocess
import sys
from pathlib import Path

import numpy as np

from uvs.records import Actuators, Measurement
from uvs.runs.run import Run, run_spec
from uvs.servo import Controller, ServoConfig
from uvs.servo.sweep import calibrate
from uvs.spec.schema import load_spec


def numerical_jacobian(run: Run, h: np.ndarray) -> np.ndarray:
    """Central-difference reference d omega / d alpha at the robot's current pose."""
    pose = run.robot.cam2world.copy()
    cols = []
    for j in range(6):
        cmd = np.zeros(6)
        cmd[j] = h[j]
        run.robot.cam2world = pose.copy()
        run.robot.actuate(cmd)
        plus = run.scene.measure(run.robot.cam2world).omega
        run.robot.cam2world = pose.copy()
        run.robot.actuate(-cmd)
        minus = run.scene.measure(run.robot.cam2world).omega
        cols.append((plus - minus) / (2 * h[j]))
    run.robot.cam2world = pose
    return np.column_stack(cols)


def test_calibration_jacobian_matches_finite_differences(experiments):
    spec, _ = load_spec(experiments / "default.yaml")
    run = Run(spec, render=False)
    reference = numerical_jacobian(run, np.array([1e-4] * 3 + [1e-3] * 3))
    c = run.controller
    c.last = run.scene.measure(run.robot.cam2world)
    c.rows = np.arange(c.last.omega.size)
    gen = calibrate(c, 1.0, scale=0.01)  # perturbations of 0.001 units, 0.005 degrees
    try:
        while True:
            next(gen)
    except StopIteration as stop:
        estimate = stop.value
    scale = np.abs(reference).max(axis=0)
    # forward differences along a chain of small moves: within 1% of each column's size
    np.testing.assert_allclose(estimate / scale, reference / scale, atol=0.01)


def test_default_converges(experiments):
    spec, _ = load_spec(experiments / "default.yaml")
    result = run_spec(spec)
    assert result.outcome.status == "converged"
    assert result.position_error <= 0.01 * result.start_distance
    assert result.orientation_error < 1.0
    assert result.outcome.moves <= 80


SERVO_DIR = Path(importlib.import_module("uvs.servo").__file__).parent
# every module of the servo package, the rooms added later included
SERVO_MODULES = sorted(
    ".".join(("uvs", *p.relative_to(SERVO_DIR.parent).with_suffix("").parts))
    .removesuffix(".__init__") for p in SERVO_DIR.rglob("*.py"))


def test_controller_sees_no_ground_truth():
    # Structural: built from a measurement and an actuation function only ...
    params = list(inspect.signature(Controller).parameters)
    # (the layout says where each parameter sits in omega: no ground truth; joints is an arm's
    # own joint readings, which its controller reports)
    assert params == ["measure", "actuate", "actuators", "config", "calibrated_camera", "layout",
                      "joints"]
    # ... and its modules import nothing that knows the world.
    assert len(SERVO_MODULES) >= 14 and "uvs.servo.stopping" in SERVO_MODULES
    for module in SERVO_MODULES:
        tree = ast.parse(inspect.getsource(importlib.import_module(module)))
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        imported |= {a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names}
        allowed = {"__future__", "collections", "collections.abc", "dataclasses", "functools",
                   "math", "numpy", "typing",
                   "uvs.errors", "uvs.records", "uvs.layout", "uvs.ramp", "uvs.vectors",
                   *SERVO_MODULES}
        assert imported <= allowed, (module, imported - allowed)


def test_controller_servos_a_world_it_cannot_see():
    # A made-up plant: omega = A (alpha - alpha*) with a mild nonlinearity. The controller only
    # gets the two functions; every method must still null omega.
    rng = np.random.default_rng(3)
    a = rng.normal(size=(6, 6)) + 3 * np.eye(6)
    state = {"alpha": rng.normal(size=6)}

    def measure():
        x = state["alpha"]
        return Measurement(a @ x + 0.05 * np.sin(x))

    def actuate(cmd):
        state["alpha"] = state["alpha"] + cmd

    acts = Actuators(names=tuple("abcdef"), kinds=("translation",) * 6)
    for method in ("calibration", "broyden", "perturbation"):
        state["alpha"] = rng.normal(size=6)
        cfg = ServoConfig.of(method=method, perturbation_translation=0.01, step_translation=0.5,
                          max_moves=3000)
        c = Controller(measure, actuate, acts, cfg)
        moves = list(c.run())
        assert c.outcome.status == "converged", (method, c.outcome)
        assert moves[-1].move == c.outcome.moves


def test_servo_imports_no_io_libraries():
    code = ("import sys, uvs.servo, uvs.world.sim, uvs.world.render, uvs.vision.affine, "
            "uvs.vision.tracking; "
            "print([m for m in ('mcap', 'matplotlib', 'click', 'yaml') if m in sys.modules])")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
