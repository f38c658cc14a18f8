"""Spec variants for ``uvs bench --sweep KEY=V1;V2;...``: a dotted spec key and YAML flow
values, every combination of several sweeps validated like a spec of its own before any run."""

from __future__ import annotations

import copy
import difflib
import itertools
import json
import typing
from typing import Any

from pydantic import BaseModel

from uvs.errors import SpecError, UvsError
from uvs.spec.file import load_yaml
from uvs.spec.schema import Spec, spec_from_mapping

Sweep = tuple[str, list[Any]]  # a dotted key and its values


class SweepError(UvsError):
    pass


def _fields(model: Any, key: str) -> None:
    """Raise :class:`SweepError` unless ``key`` is a path of the spec schema."""
    node: Any = Spec
    walked: list[str] = []
    for part in key.split("."):
        names = list(node.model_fields) if isinstance(node, type) \
            and issubclass(node, BaseModel) else []
        if part not in names:
            close = difflib.get_close_matches(part, names, n=1, cutoff=0.6)
            where = ".".join(walked) or "the spec"
            raise SweepError(f"--sweep {key}: {where} has no key '{part}'"
                             + (f" (did you mean '{close[0]}'?)" if close else "")
                             + (f"; allowed: {', '.join(names)}" if names else ""))
        walked.append(part)
        node = _model(node.model_fields[part].annotation)


def _model(tp: Any) -> Any:
    for arg in (tp, *typing.get_args(tp)):
        if isinstance(arg, type) and issubclass(arg, BaseModel):
            return arg
    return None


def parse_sweep(text: str) -> Sweep:
    """``KEY=V1;V2;...`` into the key and its values (each a YAML flow value)."""
    if "=" not in text:
        raise SweepError(f"--sweep {text!r}: expected KEY=V1;V2;... (e.g. "
                         f"\"robot.mount_rotation=[0,0,0];[15,0,0]\")")
    key, _, rest = text.partition("=")
    key = key.strip()
    _fields(Spec, key)
    items = [v.strip() for v in rest.split(";")]
    if not rest.strip() or any(not v for v in items):
        raise SweepError(f"--sweep {key}: expected values separated by ';', got {rest!r}")
    values = []
    for item in items:
        try:
            values.append(load_yaml(item, f"--sweep {key}"))
        except SpecError as exc:
            raise SweepError(f"--sweep {key}={item}: {exc.problem}") from None
    if len({json.dumps(v, sort_keys=True) for v in values}) < len(values):
        raise SweepError(f"--sweep {key}: a value is given twice")
    return key, values


def label(value: Any) -> str:
    return json.dumps(value, separators=(",", ":"))


def variants(spec: Spec, sweeps: list[Sweep]) -> list[tuple[tuple[tuple[str, str], ...], Spec]]:
    """Every combination of the sweeps' values applied to ``spec``, validated."""
    keys = [k for k, _ in sweeps]
    if len(set(keys)) < len(keys):
        raise SweepError(f"--sweep: the key {next(k for k in keys if keys.count(k) > 1)} is "
                         f"swept twice")
    base = spec.model_dump(mode="json", exclude_unset=False)
    out = []
    for combo in itertools.product(*(values for _k, values in sweeps)):
        raw = copy.deepcopy(base)
        for key, value in zip(keys, combo, strict=True):
            node = raw
            parts = key.split(".")
            for part in parts[:-1]:
                if not isinstance(node.get(part), dict):
                    node[part] = {}
                node = node[part]
            node[parts[-1]] = value
        labels = tuple((k, label(v)) for k, v in zip(keys, combo, strict=True))
        where = "--sweep " + ", ".join(f"{k}={v}" for k, v in labels)
        try:
            out.append((labels, spec_from_mapping(raw, where)))
        except SpecError as exc:
            raise SweepError(str(exc)) from None
    return out
