"""Property-based hostile input: specs generated from the spec schema (every leaf key, with
values that are non-finite, extreme, of the wrong type or plausible) and option values for
``uvs bench`` and ``uvs quiver``. Whatever comes, uvs exits 0 or 2, never with a traceback,
a refused spec writes no log, and a refusal is quick. Seeded (derandomized) and short."""

from __future__ import annotations

import copy
import types
import typing
from pathlib import Path
from typing import Annotated, Any
from unittest import mock

import yaml
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from pydantic import BaseModel

from uvs.cli.commands import main
from uvs.spec.schema import Spec

BASE: dict[str, Any] = {
    "name": "p",
    "landmarks": [{"vertices": [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]],
                   "rotation": [30, 0, 0]}],
    "start": {"position": [1, 1, -12], "look_at": [0, 0, 0]},
    "target": {"position": [0, 0, -10], "look_at": [0, 0, 0]},
    "servo": {"method": "broyden", "max_moves": 15, "settle_moves": 5},
}


def _leaves(model: type[BaseModel], prefix: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every leaf key path of the spec schema (list items as index 0)."""
    out = []
    for name, f in model.model_fields.items():
        path = prefix + (name,)
        tp = f.annotation
        while True:
            origin = typing.get_origin(tp)
            if origin is Annotated:
                tp = typing.get_args(tp)[0]
            elif origin in (typing.Union, types.UnionType):
                tp = next(a for a in typing.get_args(tp) if a is not type(None))
            elif origin is list:
                path += (0,)
                tp = typing.get_args(tp)[0]
            else:
                break
        if isinstance(tp, type) and issubclass(tp, BaseModel):
            out += _leaves(tp, path)
        else:
            out.append(path)
    return out


LEAVES = _leaves(Spec)
NUMBERS = st.one_of(
    st.sampled_from([float("nan"), float("inf"), -float("inf"), 0, -1, 1e308, -1e308, 2**64,
                     1e-320, 10**30]),
    st.floats(allow_nan=True, allow_infinity=True), st.integers(-10**6, 10**6))
VALUES = st.one_of(
    NUMBERS, st.lists(NUMBERS, max_size=6), st.lists(st.lists(NUMBERS, max_size=3), max_size=5),
    st.text(max_size=12), st.none(), st.booleans(), st.dictionaries(st.text(max_size=5),
                                                                     NUMBERS, max_size=2))


def _set(doc: dict[str, Any], path: tuple[Any, ...], value: Any) -> None:
    node: Any = doc
    for key, nxt in zip(path[:-1], path[1:], strict=True):
        if isinstance(key, int):
            while len(node) <= key:
                node.append({})
            node = node[key]
            continue
        if not isinstance(node.get(key), (dict, list)):
            node[key] = [] if isinstance(nxt, int) else {}
        node = node[key]
    last = path[-1]
    if isinstance(last, int):
        while len(node) <= last:
            node.append(None)
    node[last] = value


def _cheap(doc: dict[str, Any]) -> bool:
    """A spec small enough to run here (the property is about refusals, not long runs)."""
    cam, servo = doc.get("camera", {}), doc.get("servo", {})
    res = cam.get("resolution", [640, 480])
    try:
        pixels = float(res[0]) * float(res[1])
        return (pixels <= 640 * 480 and float(servo.get("max_moves", 15)) <= 30
                and float(servo.get("noise_samples", 3)) <= 5
                and float(servo.get("settle_moves", 5)) <= 10
                and doc.get("robot", {}).get("model", "free_flyer") == "free_flyer")
    except (TypeError, ValueError, IndexError, KeyError):
        return False


def _exits_cleanly(args: list[str]) -> tuple[int, str]:
    out = CliRunner().invoke(main, args)
    assert out.exit_code in (0, 2), (args, out.output, out.exception)
    if out.exit_code == 2:
        assert isinstance(out.exception, SystemExit), (args, out.exception)
    assert "Traceback" not in out.output, out.output
    return out.exit_code, out.output


@settings(max_examples=150, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.lists(st.tuples(st.sampled_from(LEAVES), VALUES), min_size=1, max_size=3))
def test_generated_specs_exit_0_or_2_and_refusals_write_no_log(tmp_path_factory, changes):
    tmp = tmp_path_factory.mktemp("spec")
    doc = copy.deepcopy(BASE)
    for path, value in changes:
        _set(doc, path, value)
    spec = tmp / "s.yaml"
    spec.write_text(yaml.safe_dump(doc, allow_unicode=True))
    with mock.patch("uvs.runs.run.Run.__init__", side_effect=AssertionError("ran")):
        code, _ = _exits_cleanly(["validate", str(spec)])  # a refusal comes before any run
    if code == 2:
        log = tmp / "x.mcap"
        assert _exits_cleanly(["run", str(spec), "--log", str(log)])[0] == 2
        assert not log.exists() and not (tmp / "logs").exists()
    elif _cheap(doc):
        _exits_cleanly(["run", str(spec), "--no-log"])


OPTION_TEXT = st.one_of(
    st.sampled_from(["", ",", ",,", "nan", "inf", "-inf", "1e308", "-1", "0,0", "x", "0",
                     "0.5", "-5,-10", "1e-320", " ", "0,nan"]),
    st.lists(NUMBERS, max_size=4).map(lambda xs: ",".join(str(x) for x in xs)),
    st.text(max_size=8))


@settings(max_examples=60, derandomize=True, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])
@given(st.sampled_from(["--noise", "--methods", "--starts", "--depths", "--extent", "--grid"]),
       OPTION_TEXT)
def test_generated_options_exit_0_or_2(tmp_path_factory, option, text):
    tmp = tmp_path_factory.mktemp("opt")
    spec = tmp / "s.yaml"
    spec.write_text(yaml.safe_dump(BASE))
    if option in ("--noise", "--methods", "--starts"):
        args = {"--noise": "0", "--methods": "broyden", "--starts": "1"}
        args[option] = text
        flat = [x for kv in args.items() for x in kv]
        _exits_cleanly(["bench", str(spec), "--out", str(tmp / "b"), *flat])
    else:
        args = {"--depths": "-8", "--extent": "1", "--grid": "2"}
        args[option] = text
        flat = [x for kv in args.items() for x in kv]
        _exits_cleanly(["quiver", str(spec), "--out", str(tmp / "q.png"), "--jobs", "1", *flat])
    assert not (Path(tmp) / "logs").exists()
