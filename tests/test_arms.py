"""The arms: kinematics against an independent implementation and finite differences, URDF
and DH descriptions, eye-to-hand, joint limits, the redundant arm, and their bad input."""

import importlib.metadata
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from uvs.bench.trials import make_jobs, run_job
from uvs.cli.commands import main
from uvs.log.reader import read_log
from uvs.robots.arm import Arm
from uvs.robots.chain import DHLink, from_dh
from uvs.robots.ready import READY
from uvs.robots.urdf import UrdfError, from_urdf
from uvs.runs.run import run_spec
from uvs.servo.redundancy import avoid_limits, null_space
from uvs.spec.schema import load_spec, parse_spec

ARMS = ("ur5", "panda", "puma560")


def _rotation_vector(rel: np.ndarray) -> np.ndarray:
    return np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]]) / 2


def _configurations(chain, count, seed=0):
    rng = np.random.default_rng(seed)
    lo, hi = chain.limits[:, 0], chain.limits[:, 1]
    return [rng.uniform(lo, hi) for _ in range(count)]


@pytest.mark.parametrize("name", ARMS)
def test_ready_arms_match_robotics_toolbox(name):
    """Forward kinematics and the Jacobian of each ready arm against roboticstoolbox-python's
    DH models at 100 random configurations, to 1e-9. Corke's UR5 has d1 = 0.089459 where
    Universal Robots publish 0.089159 (uvs's); his Panda model adds a hand as its tool, uvs's
    ends at the flange."""
    rtb = pytest.importorskip("roboticstoolbox")
    oracle = {"ur5": rtb.models.DH.UR5, "panda": rtb.models.DH.Panda,
              "puma560": rtb.models.DH.Puma560}[name]()
    if name == "ur5":
        oracle.links[0].d = 0.089159
    oracle.tool = np.eye(4)
    chain = READY[name]()
    assert chain.count == oracle.n
    if name != "ur5":  # Corke's UR5 states no limits
        np.testing.assert_allclose(chain.limits, np.degrees(oracle.qlim.T), atol=1e-9)
    for q in _configurations(chain, 100):
        rad = np.radians(q)
        np.testing.assert_allclose(chain.forward(q), oracle.fkine(rad).A, atol=1e-9)
        np.testing.assert_allclose(chain.jacobian(q), oracle.jacob0(rad), atol=1e-9)


@pytest.mark.parametrize("name", ARMS + ("scorbot",))
def test_jacobian_against_finite_differences(name):
    from uvs.robots.scorbot import CHAIN

    chain = CHAIN if name == "scorbot" else READY[name]()
    for q in _configurations(chain, 10, seed=3):
        jac = chain.jacobian(q)
        h = 1e-6
        num = np.zeros_like(jac)
        for i in range(chain.count):
            dq = np.zeros(chain.count)
            dq[i] = h
            a, b = chain.forward(q + dq), chain.forward(q - dq)
            num[:3, i] = (a[:3, 3] - b[:3, 3]) / (2 * np.radians(h))
            num[3:, i] = _rotation_vector(a[:3, :3] @ b[:3, :3].T) / (2 * np.radians(h))
        np.testing.assert_allclose(jac, num, atol=1e-6 * max(np.abs(jac).max(), 1.0))


def test_scorbot_keeps_its_values():
    """The Scorbot on the one chain gives the values of its former closed-form code."""
    from uvs.robots.scorbot import forward

    np.testing.assert_allclose(forward(np.zeros(5))[:3, 3], [812.0, 0.0, 358.5], atol=1e-9)
    np.testing.assert_allclose(forward([90, 0, 0, 0, 0])[:3, 3], [0, 812, 358.5], atol=1e-9)
    np.testing.assert_allclose(forward([0, 0, -90, 0, 0])[:3, 3], [350, 0, 820.5], atol=1e-9)


def _erd_urdf(name: str) -> Path:
    files = importlib.metadata.files("example-robot-data") or []
    return Path(next(f.locate() for f in files if str(f).endswith(name)))


def test_urdf_chain_matches_pinocchio():
    pin = pytest.importorskip("pinocchio")
    for urdf, base, end in (("ur5_robot.urdf", "base_link", "tool0"),
                            ("panda.urdf", "panda_link0", "panda_hand")):
        path = _erd_urdf(urdf)
        chain = from_urdf(path, base, end)
        model = pin.buildModelFromUrdf(str(path))
        data = model.createData()
        fid, bid = model.getFrameId(end), model.getFrameId(base)
        rng = np.random.default_rng(0)
        for _ in range(20):
            q = rng.uniform(-2.5, 2.5, model.nq)
            q = np.clip(q, model.lowerPositionLimit, model.upperPositionLimit)
            pin.framesForwardKinematics(model, data, q)
            expect = np.linalg.inv(data.oMf[bid].homogeneous) @ data.oMf[fid].homogeneous
            np.testing.assert_allclose(chain.forward(np.degrees(q[:chain.count])), expect,
                                       atol=1e-9)


def _dh_urdf(tmp_path: Path, kind: str = "revolute") -> Path:
    """A URDF written from the UR5's DH table (origins from each link's fixed part)."""
    from scipy.spatial.transform import Rotation

    chain = READY["ur5"]()
    body = ['<robot name="dh_ur5">', '<link name="base"/>']
    for i, joint in enumerate(chain.joints):
        m = joint.placement
        rpy = Rotation.from_matrix(m[:3, :3]).as_euler("xyz")
        body.append(f'<link name="l{i}"/>')
        body.append(f'<joint name="j{i}" type="{kind if i == 0 else "revolute"}">'
                    f'<parent link="{"base" if i == 0 else f"l{i - 1}"}"/><child link="l{i}"/>'
                    f'<origin xyz="{m[0, 3]} {m[1, 3]} {m[2, 3]}" '
                    f'rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/><axis xyz="0 0 1"/>'
                    f'<limit lower="-6.2" upper="6.2" effort="1" velocity="1"/></joint>')
    t = chain.tool
    rpy = Rotation.from_matrix(t[:3, :3]).as_euler("xyz")
    body += ['<link name="flange"/>',
             f'<joint name="fix" type="fixed"><parent link="l5"/><child link="flange"/>'
             f'<origin xyz="{t[0, 3]} {t[1, 3]} {t[2, 3]}" rpy="{rpy[0]} {rpy[1]} {rpy[2]}"/>'
             '</joint>', '</robot>']
    path = tmp_path / "arm.urdf"
    path.write_text("\n".join(body))
    return path


def test_urdf_written_from_a_dh_table_gives_the_same_arm(tmp_path):
    chain = from_urdf(_dh_urdf(tmp_path), "base", "flange")
    ur5 = READY["ur5"]()
    for q in _configurations(ur5, 20):
        q = np.clip(q, -350, 350)
        np.testing.assert_allclose(chain.forward(q), ur5.forward(q), atol=1e-9)
        np.testing.assert_allclose(chain.jacobian(q), ur5.jacobian(q), atol=1e-9)


def test_urdf_refusals(tmp_path):
    with pytest.raises(UrdfError, match="joint 'j0' is of a kind"):
        from_urdf(_dh_urdf(tmp_path, "floating"), "base", "flange")
    path = _dh_urdf(tmp_path)
    with pytest.raises(UrdfError, match="end_link: no link 'hand'"):
        from_urdf(path, "base", "hand")
    with pytest.raises(UrdfError, match="no joint moves"):
        from_urdf(path, "l5", "flange")
    with pytest.raises(UrdfError, match="is not carried"):
        from_urdf(path, "l3", "l1")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot><link></robot>")
    with pytest.raises(UrdfError, match="does not parse"):
        from_urdf(bad, "base", "flange")


def test_dh_prismatic_and_modified_tables():
    """A prismatic joint moves along z by q; a modified table equals the standard one it
    rewrites (a planar two-link arm both ways)."""
    slide = from_dh([DHLink(0.0, 0.0, 0.5, kind="prismatic", limits=(0, 1))])
    np.testing.assert_allclose(slide.forward([0.25])[:3, 3], [0, 0, 0.75])
    std = from_dh([DHLink(1.0, 0.0, 0.0), DHLink(0.5, 0.0, 0.0)])
    mod = from_dh([DHLink(0.0, 0.0, 0.0), DHLink(1.0, 0.0, 0.0)], "modified",
                  tool=np.array([[1, 0, 0, 0.5], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
    for q in ([0, 0], [30, -45], [120, 60]):
        np.testing.assert_allclose(std.forward(q), mod.forward(q), atol=1e-12)


URDF_SPEC = """name: u
landmarks:
  - vertices: [[-0.04, -0.04], [0.048, -0.032], [0.036, 0.044], [-0.028, 0.036]]
    position: [-0.4869, -0.1091, 0.0319]
    rotation: [30, 0, 0]
robot: {model: urdf, urdf: arm.urdf, base_link: base, end_link: flange}
target: {joints: [0, -90, 90, -90, -90, 0]}
start: {joints: [8, -98, 100, -82, -84, 10]}
servo:
  perturbation: {translation: 0.005, rotation: 0.5}
  step_limit: {translation: 0.05, rotation: 5.0}
  method: broyden
"""


def test_a_urdf_arm_servos(tmp_path):
    _dh_urdf(tmp_path)
    spec = tmp_path / "u.yaml"
    spec.write_text(URDF_SPEC)
    result = run_spec(load_spec(spec)[0])
    assert result.outcome.status == "converged" and result.success()


@pytest.mark.parametrize("change, key, words", [
    (("urdf: arm.urdf", "urdf: missing.urdf"), "robot.urdf", "no such file"),
    (("end_link: flange", "end_link: hand"), "robot.end_link", "no link 'hand'"),
    (("base_link: base", "base_link: flange"), "robot.end_link", "no joint moves"),
    (("[0, -90, 90, -90, -90, 0]", "[0, -90, 90, -90, -90]"), "target.joints",
     "6 joint values"),
    (("[8, -98, 100, -82, -84, 10]", "[8, -98, 100, -82, -84, 400]"), "start.joints",
     "outside its limits"),
])
def test_bad_arm_input_exits_2(tmp_path, change, key, words):
    _dh_urdf(tmp_path)
    spec = tmp_path / "u.yaml"
    spec.write_text(URDF_SPEC.replace(*change))
    out = CliRunner().invoke(main, ["validate", str(spec)])
    assert out.exit_code == 2, out.output
    assert f": {key}:" in out.output and words in out.output
    assert "Traceback" not in out.output and len(out.output.strip().splitlines()) == 1


@pytest.mark.parametrize("text, key, words", [
    ("robot: {model: dh, links: [{a: 1, limits: [10, -10]}]}", "robot.links[0].limits",
     "low above high"),
    ("robot: {model: dh, links: [" + ", ".join(["{a: 0.1}"] * 17) + "]}", "robot.links",
     "at most 16"),
    ("robot: {model: ur5}\nlandmarks: [{preset: l_shape, size: 0.1, frame: end}]",
     "landmarks[0].frame", "fixed camera"),
])
def test_bad_robot_specs(text, key, words):
    base = {"robot": text}
    yaml = "name: b\n" + base["robot"] + "\ntarget: {joints: [0, 0, 0, 0, 0, 0]}\n" \
        "start: {joints: [0, 0, 0, 0, 0, 0]}\n"
    if "landmarks" not in text:
        yaml += "landmarks: [{preset: l_shape, size: 0.1, position: [0, 0, 1]}]\n"
    from uvs.errors import SpecError

    with pytest.raises(SpecError) as info:
        parse_spec(yaml, "b.yaml")
    assert info.value.key == key and words in str(info.value)


def test_limits_are_physical():
    chain = READY["panda"]()
    arm = Arm(chain, np.array([0, 0, 0, -90, 0, 90, 160.0]))
    clip = arm.actuate(np.array([0, 0, 0, 0, 0, 0, 20.0]))
    assert clip.clipped and "panda_joint7 limited to 166.0 deg" in clip.reason
    assert arm.joints[6] == pytest.approx(166.00306198325342)
    assert arm.at_limit()[6] and not arm.at_limit()[:6].any()


def test_null_space_push_leaves_the_estimated_image_unchanged():
    """The limit-avoidance motion lies in the estimate's null space: the estimated image
    change it causes is zero, and it moves the joint near its limit away from it."""
    rng = np.random.default_rng(0)
    jac = rng.normal(size=(6, 7))
    scale = np.full(7, 0.5)
    limits = np.array([[-166.0, 166.0]] * 7)
    joints = np.zeros(7)
    joints[2] = 164.0
    push = avoid_limits(jac, scale, joints, limits, np.full(7, 5.0), 6)
    assert np.linalg.norm(jac @ push) < 1e-9 and push[2] < 0
    assert null_space(jac, scale, 6).shape == (7, 1)
    assert not np.any(avoid_limits(jac, scale, np.zeros(7), limits, np.full(7, 5.0), 6))


@pytest.mark.slow
@pytest.mark.parametrize("name", ["ur5", "panda", "puma560", "ur5-eye-to-hand"])
def test_shipped_arm_experiments_converge(experiments, name):
    spec, _ = load_spec(experiments / f"{name}.yaml")
    for method in ("broyden", "ibvs"):
        result = run_spec(spec.model_copy(update={"servo": spec.servo.model_copy(
            update={"method": method})}))
        assert result.outcome.status == "converged" and result.success(), (method, result)


@pytest.mark.slow
def test_no_joint_passes_its_limit_in_a_bench(experiments, tmp_path):
    """Every joint angle in every log of a Panda bench is inside its limits."""
    spec, _ = load_spec(experiments / "panda.yaml")
    chain = spec.robot.chain()
    jobs = make_jobs(spec, ["broyden", "calibration"], [0.0], 4, log_dir=str(tmp_path))
    for job in jobs:
        run_job(job)
    logs = sorted(tmp_path.glob("*.mcap"))
    assert len(logs) == 8
    seen = 0
    for log in logs:
        data = read_log(log)
        for move in data.moves:
            assert np.all(move.joints >= chain.limits[:, 0] - 1e-9)
            assert np.all(move.joints <= chain.limits[:, 1] + 1e-9)
            seen += 1
    assert seen > 100
