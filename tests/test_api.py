"""The public Python face (docs/api.md): every example of the page runs, and bad arguments get
UvsError naming them."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import uvs

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "api.md"
EXAMPLES = re.findall(r"```python\n(.*?)```", PAGE.read_text(), re.S)


def test_the_page_has_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("index", range(len(EXAMPLES)))
def test_every_example_of_the_api_page_runs(index, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(ROOT)  # the examples name the checkout's files; they write to temp dirs
    monkeypatch.setenv("TMPDIR", str(tmp_path))
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    exec(compile(EXAMPLES[index], f"docs/api.md example {index + 1}", "exec"), {})
    assert capsys.readouterr().out.strip()  # each prints what it shows


def test_the_face_is_lazy_and_lists_its_names():
    import subprocess
    import sys

    code = ("import sys, uvs; heavy = [m for m in ('mcap', 'matplotlib', 'click', 'yaml', "
            "'cv2', 'uvs.api') if m in sys.modules]; print(heavy)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "[]", out
    assert set(uvs.api.__all__) <= set(dir(uvs))
    with pytest.raises(AttributeError):
        uvs.no_such_thing  # noqa: B018


def test_bad_arguments_raise_uvs_error_naming_them():
    with pytest.raises(uvs.UvsError, match="ServoConfig.method: 'broydn'"):
        uvs.ServoConfig(method="broydn")
    with pytest.raises(uvs.UvsError, match="'revolute' is not translation or rotation"):
        uvs.actuators(("a", "b"), ("translation", "revolute"))
    with pytest.raises(uvs.UvsError, match="3 kinds for 6"):
        uvs.Actuators(("a",) * 6, ("rotation",) * 3)
    with pytest.raises(uvs.SpecError, match="servo.step_limit.rotation"):
        uvs.load_servo({"step_limit": {"rotation": -1}})
    with pytest.raises(uvs.SpecError, match="servo.nonsense"):
        uvs.load_servo({"nonsense": 1})
    axes = uvs.actuators(("x",), ("translation",))
    with pytest.raises(uvs.UvsError, match="ibvs is the calibrated baseline"):
        uvs.controller(lambda: None, lambda c: None, axes, uvs.ServoConfig(method="ibvs"))
    with pytest.raises(uvs.UvsError, match="masks"):
        uvs.omega(np.zeros((20, 20), np.uint8), np.zeros((20, 20), np.uint8), [])
    with pytest.raises(uvs.UvsError, match="dtype float64"):
        uvs.omega(np.zeros((20, 20)), np.zeros((20, 20), np.uint8), [np.ones((20, 20), bool)])


def test_a_servo_block_loads_from_a_file_alone(tmp_path):
    path = tmp_path / "servo.yaml"
    path.write_text("servo:\n  method: perturbation\n  tolerance: 0.002\n")
    config = uvs.load_servo(path)
    assert config.method == "perturbation" and config.stopping.tolerance == 0.002
