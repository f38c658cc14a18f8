from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.robots.scorbot import (
    CHAIN,
    JOINT_LIMITS,
    forward,
    inverse,
    scorbot,
    tool_coordinates,
)
from uvs.runs.run import Run, run_spec
from uvs.servo import Controller
from uvs.spec.schema import load_spec


def test_forward_kinematics_by_hand():
    np.testing.assert_allclose(forward(np.zeros(5))[:3, 3], [812.0, 0.0, 358.5], atol=1e-9)
    # the tool axis points forward at zero; turning the base by 90 deg swings the arm to +y
    np.testing.assert_allclose(forward(np.zeros(5))[:3, 2], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(forward([90, 0, 0, 0, 0])[:3, 3], [0, 812, 358.5], atol=1e-9)
    # elbow at -90 (forearm up under these signs): forearm and tool straight up from x = 350
    tip = forward([0, 0, -90, 0, 0])[:3, 3]
    np.testing.assert_allclose(tip, [350.0, 0, 358.5 + 250.0 + 212.0], atol=1e-9)


def test_tool_jacobian_against_finite_differences():
    rng = np.random.default_rng(0)
    for _ in range(10):
        q = rng.uniform(JOINT_LIMITS[:, 0], JOINT_LIMITS[:, 1])
        jac = CHAIN.jacobian(q)
        h = 1e-6  # degrees
        num = np.zeros((6, 5))
        for i in range(5):
            dq = np.zeros(5)
            dq[i] = h
            a, b = forward(q + dq), forward(q - dq)
            num[:3, i] = (a[:3, 3] - b[:3, 3]) / (2 * np.radians(h))
            rel = a[:3, :3] @ b[:3, :3].T  # small rotation: its axis-angle vector
            num[3:, i] = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0],
                                   rel[1, 0] - rel[0, 1]]) / 2 / (2 * np.radians(h))
        np.testing.assert_allclose(jac, num, atol=1e-4 * np.abs(jac).max())


def test_inverse_kinematics_round_trip():
    rng = np.random.default_rng(1)
    done = 0
    while done < 200:
        # elbow-up configurations with the tip in front of the base: the closed form's domain
        q = rng.uniform([-150, -125, 1, -125, -170], [150, 30, 125, 125, 170])
        t = forward(q)
        if t[:3, 3] @ np.array([np.cos(np.radians(q[0])), np.sin(np.radians(q[0])), 0]) <= 0:
            continue
        back = inverse(tool_coordinates(t))
        assert back is not None
        np.testing.assert_allclose(forward(back), t, atol=1e-6)
        done += 1


def test_unreachable_and_limited_commands_are_clipped_and_reported():
    arm = scorbot([0, -72, 101, 36, 0], control="cartesian")
    before = tool_coordinates(forward(arm.joints))
    clip = arm.actuate(np.array([2000.0, 0, 0, 0, 0]))  # far out of reach
    assert clip.clipped and "out of reach" in clip.reason
    after = tool_coordinates(forward(arm.joints))
    assert after[0] > before[0] and inverse(after) is not None  # it went as far as it could
    arm = scorbot([150, -72, 101, 36, 0], control="joint")
    clip = arm.actuate(np.array([20.0, 0, 0, 0, 0]))
    assert clip.clipped and "base limited to 155.0" in clip.reason
    assert arm.joints[0] == 155.0


def test_one_controller_for_both_robots(experiments):
    flyer = Run(load_spec(experiments / "fig3a.yaml")[0], render=False)
    arm = Run(load_spec(experiments / "fig4.yaml")[0], render=False)
    assert type(flyer.controller) is type(arm.controller) is Controller
    # the servo package never imports a robot: it sees actuator names and kinds only
    servo = Path(Controller.__module__.replace(".", "/")).parent
    for source in (Path(__file__).parents[1] / servo).rglob("*.py"):
        assert "robots" not in source.read_text(), source


@pytest.mark.parametrize("name", ["fig4", "fig4-cartesian"])
def test_fig4_converges(experiments, name):
    spec, _ = load_spec(experiments / f"{name}.yaml")
    result = run_spec(spec)
    assert result.outcome.status == "converged", result.summary()
    assert result.success(), result.summary()
    assert result.outcome.moves <= 80


@pytest.mark.parametrize("old, new, key, words", [
    ("joints: [0, -72.12, 101.29, 35.83, 0]", "joints: [0, 50, 101.29, 35.83, 0]",
     "target.joints", "outside its limits"),
    ("joints: [0, -72.12, 101.29, 35.83, 0]", "tool: [2000, 0, 300, -60, 0]",
     "target.tool", "robot.control: cartesian"),
    ("joints: [3, -116, 53, 119.1, 25]", "position: [0, 0, 0]\n  look_at: [1, 0, 0]",
     "start", "joints"),
])
def test_bad_arm_poses(experiments, tmp_path, old, new, key, words):
    text = (experiments / "fig4.yaml").read_text().replace(old, new)
    (tmp_path / "bad.yaml").write_text(text)
    out = CliRunner().invoke(main, ["validate", str(tmp_path / "bad.yaml")])
    assert out.exit_code == 2 and f": {key}:" in out.output and words in out.output


def test_cartesian_tool_pose_reachability(experiments, tmp_path):
    text = (experiments / "fig4-cartesian.yaml").read_text().replace(
        "joints: [0, -72.12, 101.29, 35.83, 0]", "tool: [2000, 0, 300, -60, 0]")
    (tmp_path / "far.yaml").write_text(text)
    out = CliRunner().invoke(main, ["validate", str(tmp_path / "far.yaml")])
    assert out.exit_code == 2 and "target.tool: out of the arm's reach" in out.output


def test_arm_log_and_replay(experiments, tmp_path):
    out = CliRunner().invoke(main, ["run", str(experiments / "fig5b.yaml"), "--log",
                                    str(tmp_path / "arm.mcap")])
    assert out.exit_code == 0, out.output
    from uvs.log import read_log

    data = read_log(tmp_path / "arm.mcap")
    assert data.counts["/robot/joints"] == data.counts["/servo/omega"]
    last = data.moves[-1]
    assert np.abs(last.joints - last.target_joints).max() < 0.5
    out = CliRunner().invoke(main, ["replay", str(tmp_path / "arm.mcap"), "--out",
                                    str(tmp_path / "fig")])
    assert out.exit_code == 0 and (tmp_path / "fig" / "joint_errors.png").stat().st_size > 5000
