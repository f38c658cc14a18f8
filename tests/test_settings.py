"""The table of which timing honours which setting (uvs.spec.settings, docs/settings.md), walked:
every spec key is in it, each key a timing does not honour is refused naming it, each key it
honours reaches the settings that timing's controller reads, and the page is the table."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import re
from pathlib import Path
from types import SimpleNamespace

import pytest
import yaml
from click.testing import CliRunner
from pydantic import BaseModel

import uvs.servo.continuous
import uvs.servo.perturbed_motion
import uvs.servo.swept_motion
from uvs.cli.commands import main
from uvs.errors import SpecError
from uvs.servo.limits import StepLimits
from uvs.spec.robot import RobotSpec
from uvs.spec.schema import ServoSpec, servo_config_of, spec_from_mapping
from uvs.spec.settings import SETTINGS, markdown_table, refusal

ROOT = Path(__file__).resolve().parents[1]
SERVO = ROOT / "uvs" / "servo"

# a valid value other than the default for each key (with what it needs beside it)
ALTERED = {
    "servo.method": "perturbation", "servo.perturbation.translation": 0.2,
    "servo.perturbation.rotation": 1.0, "servo.step_limit.translation": 0.5,
    "servo.step_limit.rotation": 2.0, "servo.step_limit.adaptive": True,
    "servo.step_limit.grow": 2.0, "servo.step_limit.shrink": 0.25,
    "servo.step_limit.change_high": 0.2, "servo.step_limit.change_low": 0.01,
    "servo.step_limit.range": 5.0, "servo.tolerance": 1e-4, "servo.max_moves": 50,
    "servo.initial_motion": "none", "servo.fixation": True, "servo.fixation_mode": "computed",
    "servo.fixation_tolerance": 0.01, "servo.lost_grace": 2, "servo.joint_limits": "off",
    "servo.target_motion": "estimate", "servo.timing.mode": "continuous",
    "servo.timing.rate": 60.0, "servo.timing.latency": 1, "servo.timing.exposure": 0.005,
    "servo.latency_compensation": False, "servo.visibility.enabled": True,
    "servo.visibility.margin": 20.0, "servo.weighting": "noise", "servo.damping": "frame",
    "servo.noise_samples": 5, "servo.settle_moves": 4, "servo.frames": 32, "servo.gain": 0.5,
    "servo.excitation": 0.5, "servo.min_perturbation": 0.1, "servo.divergence.cycles": 10,
    "servo.divergence.factor": 50.0, "servo.ibvs.focal_length": 500.0,
    "servo.ibvs.principal_point": [100.0, 100.0], "servo.ibvs.depth": "target",
    "servo.ibvs.gain": 0.1, "servo.ibvs.adaptive": True,
    "robot.dynamics.max_velocity": [1, 1, 1, 10, 10, 10],
    "robot.dynamics.max_acceleration": [5, 5, 5, 50, 50, 50], "features": "contours",
}
BESIDE = {"servo.target_motion": {"servo.method": "broyden"}}
# chosen by the runner (uvs.runs.run), not read by a controller
RUNNER = {"servo.method", "servo.timing.mode"}
SOURCES = {
    "look_then_move": [p for p in SERVO.rglob("*.py")
                       if p.stem not in ("continuous", "perturbed_motion", "swept_motion")],
    # the controllers in time and the core they stand on (its sweep, settling, secant, means)
    "continuous": [Path(m.__file__) for m in (uvs.servo.continuous, uvs.servo.perturbed_motion,
                                              uvs.servo.swept_motion, uvs.servo.core,
                                              uvs.servo.sweep, uvs.servo.settle,
                                              uvs.servo.estimate, uvs.servo.averaging,
                                              uvs.servo.noise, uvs.servo.progress)],
}


def _leaves(model: type[BaseModel], prefix: str) -> set[str]:
    out = set()
    for name, field in model.model_fields.items():
        kind = field.annotation
        if isinstance(kind, type) and issubclass(kind, BaseModel):
            out |= _leaves(kind, f"{prefix}{name}.")
        else:
            out.add(prefix + name)
    return out


def _set(raw: dict, key: str, value) -> dict:
    raw = copy.deepcopy(raw)
    *parents, last = key.split(".")
    node = raw
    for part in parents:
        node = node.setdefault(part, {})
    node[last] = value
    return raw


def _raw(name: str) -> dict:
    return yaml.safe_load((ROOT / "experiments" / name).read_text())


def _with(raw: dict, key: str) -> dict:
    for k, v in BESIDE.get(key, {}).items():
        raw = _set(raw, k, v)
    return _set(raw, key, ALTERED[key])


def _read_in(timing: str) -> str:
    text = "\n".join(p.read_text() for p in SOURCES[timing])
    if timing == "continuous":  # it builds StepLimits for sizes and limits, never adapts them
        text += inspect.getsource(StepLimits.__init__)
    return text


def _fields(key: str) -> set[str]:
    """The ServoConfig fields a servo key sets."""
    if key.startswith("robot.dynamics."):
        return {key.rsplit(".", 1)[1]}
    raw = {}
    for k, v in BESIDE.get(key, {}).items():
        raw = _set(raw, k.removeprefix("servo."), v)
    base = servo_config_of(ServoSpec.model_validate(raw), "none", False)
    section = ServoSpec.model_validate(_set(raw, key.removeprefix("servo."), ALTERED[key]))
    altered = servo_config_of(section, section.weighting if section.weighting != "auto"
                              else "none", bool(section.visibility.enabled))
    a, b = _leaves_of(dataclasses.asdict(base)), _leaves_of(dataclasses.asdict(altered))
    return {name for name in a if a[name] != b[name]}


def _leaves_of(config: dict) -> dict:
    """A nested ServoConfig's settings by their own names (a section's fields unnested)."""
    out = {}
    for name, value in config.items():
        out.update(_leaves_of(value) if isinstance(value, dict) else {name: value})
    return out


def test_every_key_is_in_the_table_once():
    keys = [s.key for s in SETTINGS]
    assert len(keys) == len(set(keys))
    expected = {f"servo.{k}" for k in _leaves(ServoSpec, "")} | \
        {f"robot.dynamics.{k}" for k in ("max_velocity", "max_acceleration")} | {"features"}
    assert set(keys) == expected
    assert set(ALTERED) == expected


@pytest.mark.parametrize("timing,base", [("look_then_move", "fig3a.yaml"),
                                         ("continuous", "fig3a-continuous.yaml")])
def test_a_key_its_timing_does_not_honour_is_refused_naming_it(timing, base):
    raw = _raw(base)
    spec_from_mapping(raw, base)  # the shipped spec itself loads
    refused = [s for s in SETTINGS if not getattr(s, timing)]
    assert refused
    for s in refused:
        if s.key == "servo.joint_limits":  # off is what continuous does; avoid on an arm is not
            spec_from_mapping(_with(raw, s.key), base)
            arm = SimpleNamespace(servo=ServoSpec(timing={"mode": "continuous"}),
                                  robot=RobotSpec(model="scorbot_er7"), features="points")
            defaults = SimpleNamespace(servo=ServoSpec(), robot=RobotSpec(), features="points")
            assert refusal(arm, defaults)[0] == s.key
            continue
        with pytest.raises(SpecError) as err:
            spec_from_mapping(_with(raw, s.key), base)
        assert err.value.key == s.key, (s.key, str(err.value))
        assert timing in str(err.value)


@pytest.mark.parametrize("timing", ["look_then_move", "continuous"])
def test_a_key_its_timing_honours_reaches_what_its_controller_reads(timing):
    source = _read_in(timing)
    for s in SETTINGS:
        if s.key in RUNNER or s.key == "features" or s.key.startswith("servo.ibvs."):
            continue
        fields = _fields(s.key)
        assert fields, s.key
        read = {f for f in fields if re.search(rf"\.{f}\b", source)}
        if getattr(s, timing):
            assert read, f"{s.key} is honoured in {timing}, but its code reads none of {fields}"
        else:
            assert not read, f"{s.key} is read in {timing} ({read}): update the table"


def test_a_key_honoured_in_its_timing_loads():
    for timing, base in (("look_then_move", "fig3a.yaml"), ("continuous",
                                                             "fig3a-continuous.yaml")):
        raw = _raw(base)
        for s in SETTINGS:
            if getattr(s, timing) and s.key not in ("servo.timing.mode", "servo.method",
                                                    "servo.ibvs.principal_point"):
                spec_from_mapping(_with(raw, s.key), base)


def test_the_cli_refuses_with_status_2_naming_the_key(tmp_path):
    raw = _set(_raw("fig3a-continuous.yaml"), "servo.lost_grace", 2)
    path = tmp_path / "spec.yaml"
    path.write_text(yaml.safe_dump(raw))
    result = CliRunner().invoke(main, ["validate", str(path)])
    assert result.exit_code == 2
    assert "servo.lost_grace" in result.output and "Traceback" not in result.output


def test_the_api_refuses_a_servo_block_alone():
    from uvs import load_servo

    with pytest.raises(SpecError) as err:
        load_servo({"timing": {"mode": "continuous"}, "lost_grace": 2})
    assert err.value.key == "servo.lost_grace"
    assert load_servo({"timing": {"mode": "continuous"}}).timing.mode == "continuous"


def test_the_page_is_the_table():
    page = (ROOT / "docs" / "settings.md").read_text()
    assert markdown_table() in page, "python -m uvs.spec.settings prints the page's table"


def test_contours_and_textures_keep_their_landmarks_in_view_whatever_the_field_of_view():
    raw = _raw("fig3a-contours.yaml")
    assert raw["camera"]["field_of_view"] == "unbounded"
    assert spec_from_mapping(raw, "c").servo_config().view.enabled
    assert not spec_from_mapping(_set(raw, "servo.visibility.enabled", False),
                                 "c").servo_config().view.enabled
    points = _raw("fig3a.yaml")
    assert not spec_from_mapping(points, "p").servo_config().view.enabled
    assert spec_from_mapping(_set(points, "camera.field_of_view", "bounded"),
                             "p").servo_config().view.enabled
    assert not spec_from_mapping(_raw("fig3a-continuous.yaml"), "t").servo_config().view.enabled
