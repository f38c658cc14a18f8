import textwrap
from pathlib import Path

import pytest
from click.testing import CliRunner
from pydantic import ValidationError

from uvs.cli.commands import main
from uvs.errors import SpecError
from uvs.spec.schema import load_spec, parse_spec

VALID = textwrap.dedent("""
    name: t
    landmarks:
      - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9]]
        rotation: [30, 0, 0]
    target: {position: [0, 0, -10], look_at: [0, 0, 0]}
    start: {position: [2, 1, -14], rotation: [0, -5, 0]}
""")


def test_valid_spec_loads(experiments):
    spec, text = load_spec(experiments / "default.yaml")
    assert spec.name == "default" and spec.camera.resolution == (640, 480)
    assert "landmarks" in text
    spec = parse_spec(VALID)
    assert spec.servo.method == "calibration" and spec.seed == 0
    with pytest.raises(ValidationError):  # frozen
        spec.seed = 3  # type: ignore[misc]


BAD = [
    ("servo:\n  methd: broyden\n", "servo.methd", "did you mean 'method'"),
    ("camera:\n  focal_length: -5\n", "camera.focal_length", "greater than 0"),
    ("camera:\n  focal_length: abc\n", "camera.focal_length", "valid number"),
    ("camera:\n  projection: fisheye\n", "camera.projection", "perspective"),
    ("servo:\n  max_moves: 1.5\n", "servo.max_moves", "integer"),
    ("servo:\n  visibility: {margin: -1}\n", "servo.visibility.margin", "greater than or equal"),
    ("servo:\n  visibility: {margin: 240}\n", "servo.visibility.margin", "below half the image"),
    ("bench:\n  start_region: {kind: approach, cone: 95}\n", "bench.start_region.cone",
     "less than or equal to 90"),
]


@pytest.mark.parametrize("extra, key, words", BAD)
def test_bad_values_name_the_key(extra, key, words, tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text(VALID + extra)
    _expect_exit_2(path, key, words)


@pytest.mark.parametrize("replace, key, words", [
    ("[[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9]]", "landmarks[0].vertices", "at least 3"),
    ("[[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9]]", "landmarks[0].vertices", "collinear"),
    ("look_at: [0, 0, 0]", "target", "zero-length"),
    ("position: [2, 1, -14]", "start", "behind the camera"),
    ("name: t", "name", "Field required"),
])
def test_bad_structures_name_the_key(replace, key, words, tmp_path):
    new = {"at least 3": "[[0, 0], [1, 1]]", "collinear": "[[0, 0], [1, 1], [2, 2]]",
           "zero-length": "look_at: [0, 0, -10]", "behind the camera": "position: [0, 0, 5]",
           "Field required": "seed: 1"}[words]
    path = tmp_path / "bad.yaml"
    path.write_text(VALID.replace(replace, new))
    _expect_exit_2(path, key, words)


def test_not_yaml_and_missing_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("name: [unclosed\n")
    _expect_exit_2(path, "", "not valid YAML")
    _expect_exit_2(tmp_path / "nope.yaml", "", "cannot read")


def test_spec_error_carries_parts():
    with pytest.raises(SpecError) as info:
        parse_spec(VALID + "seed: -1\n", "x.yaml")
    assert info.value.path == "x.yaml" and info.value.key == "seed"


def _expect_exit_2(path, key, words):
    for command in ("validate", "run"):
        result = CliRunner().invoke(main, [command, str(path)])
        assert result.exit_code == 2, result.output
        assert str(path) in result.output
        assert f": {key}:" in result.output if key else True
        assert words in result.output
        assert "Traceback" not in result.output
        assert len(result.output.strip().splitlines()) == 1


def test_the_documented_ranges_table_is_the_schema_output():
    from uvs.spec.ranges import ranges_table

    page = (Path(__file__).resolve().parents[1] / "docs/specs.md").read_text()
    assert ranges_table() in page, "docs/specs.md: refresh the table with `uvs schema --ranges`"
