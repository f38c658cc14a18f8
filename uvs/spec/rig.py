"""Specs that name a rig (``rig.driver``): the world is the rig's, the target view an image.

A rig spec has ``name``, ``seed``, ``rig`` (driver, options, bounds, stale-frame rule),
``target`` (``image`` and ``landmarks``: a label image or polygons in pixels), ``features``,
``appearance``, ``servo`` and ``log``; no ``camera``, ``robot``, ``landmarks`` or ``start``
(the image size comes from ``grab()``). Paths are relative to the spec file.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import Field, model_validator

from uvs.errors import SpecError, UvsError
from uvs.layout import PERSPECTIVE_GAIN
from uvs.rigs.driver import source_path, split
from uvs.rigs.target import polygon_masks, read_grey, read_labels
from uvs.servo.config import ServoConfig
from uvs.spec.file import load_yaml, read_text
from uvs.spec.schema import (
    LogSpec,
    ServoSpec,
    Spec,
    check_timing,
    resolved_weighting,
    servo_config_of,
    spec_from_mapping,
    validated,
)
from uvs.spec.types import Strict

Path_ = Annotated[str, Field(min_length=1, max_length=1024, pattern=r"^[^\x00]*$")]
Pixel = Annotated[float, Field(ge=-1e5, le=1e5)]


class StaleSpec(Strict):
    """A frame identical to the one before a move is grabbed again ``retries`` times, ``wait``
    seconds apart; ``moves`` moves in a row that leave it so end the run ``stale`` (0 retries:
    no check)."""

    retries: Annotated[int, Field(ge=0, le=1000)] = 5
    wait: Annotated[float, Field(ge=0, le=10)] = 0.05
    moves: Annotated[int, Field(ge=1, le=1000)] = 3


class RigSection(Strict):
    driver: Annotated[str, Field(min_length=3, max_length=1024, pattern=r"^[^\x00]*:[^:]+$")]
    options: dict[str, Any] = {}
    # the most each axis may move from the start in total (its units or degrees); none: no
    # bound beyond the rig's own
    bounds: Annotated[list[Annotated[float, Field(gt=0, le=1e6)]],
                      Field(min_length=1, max_length=64)] | None = None
    stale: StaleSpec = StaleSpec()


class RigBenchSpec(Strict):
    """``uvs bench`` of a rig: the starts to ``reset(start)`` to, or none (the rig's own
    ``starts(count, seed)``)."""

    starts: Annotated[list[Annotated[list[float], Field(min_length=1, max_length=64)]],
                      Field(min_length=1, max_length=100_000)] | None = None


class RigTargetSpec(Strict):
    image: Path_
    # a label image (0 nothing, k landmark k) or one polygon of (x, y) pixels per landmark
    landmarks: Path_ | Annotated[list[Annotated[list[tuple[Pixel, Pixel]],
                                                Field(min_length=3, max_length=10_000)]],
                                 Field(min_length=1, max_length=64)]


class RigSpec(Strict):
    name: Annotated[str, Field(pattern=r"^[A-Za-z0-9_.-]+$", max_length=100)]
    seed: Annotated[int, Field(ge=0, le=2**32 - 1)] = 0
    rig: RigSection
    target: RigTargetSpec
    features: Literal["contours", "texture"] = "contours"
    appearance: Literal["affine", "projective"] = "affine"
    perspective_gain: Annotated[float, Field(gt=0, le=100)] = PERSPECTIVE_GAIN  # as a Spec's
    servo: ServoSpec = ServoSpec()
    log: LogSpec = LogSpec()
    bench: RigBenchSpec = RigBenchSpec()

    @model_validator(mode="after")
    def _what_a_rig_runs(self) -> RigSpec:
        s = self.servo
        if self.appearance == "projective" and self.features != "texture":
            raise ValueError("appearance: projective through a rig needs features: texture (the "
                             "homography by direct alignment); contours are tracked affine")
        if self.appearance != "projective" and self.perspective_gain != PERSPECTIVE_GAIN:
            raise ValueError("perspective_gain: scales projective appearance's px, py: affine "
                             "appearance has none")
        if s.method == "ibvs":
            raise ValueError("servo.method: ibvs is the calibrated baseline, which needs the "
                             "simulator's depths; a rig runs calibration, perturbation or "
                             "broyden")
        if s.timing.mode != "look_then_move":
            raise ValueError("servo.timing.mode: a rig runs look_then_move (move, then grab); "
                             "continuous timing through a rig is not supported yet")
        if s.step_limit.adaptive:
            raise ValueError("servo.step_limit.adaptive: adaptive limits grow past the spec's "
                             "step limit, which a rig's guard never lets through")
        if s.target_motion != "ignore":
            raise ValueError("servo.target_motion: a rig's target does not move in uvs's "
                             "model; use ignore")
        p, lim = s.perturbation, s.step_limit
        if p.translation > lim.translation or p.rotation > lim.rotation:
            raise ValueError("servo.perturbation: larger than servo.step_limit, which the "
                             "rig's guard would cut")
        return self

    def servo_config(self) -> ServoConfig:
        # contours are measured only inside the image: the view-keeping step is on unless the
        # spec turns it off
        visibility = self.servo.visibility.enabled
        return servo_config_of(self.servo, resolved_weighting(self.servo, self.appearance),
                               True if visibility is None else visibility)


def is_rig_spec(raw: Any) -> bool:
    return isinstance(raw, dict) and "rig" in raw


def rig_spec_from_mapping(raw: Any, path: str, check_target: bool = True) -> RigSpec:
    """Validate a rig spec (parsed YAML); ``target``: check that the target image and its
    designations load (``check_target`` off for ``uvs capture``, which writes them)."""
    spec = validated(RigSpec, raw, path)
    check_timing(spec, path)
    base = Path(path).parent
    try:
        split(spec.rig.driver)
    except UvsError as exc:
        raise SpecError(path, "rig.driver", str(exc).removeprefix("rig.driver: ")) from None
    file = source_path(spec.rig.driver, base)
    if file is not None and not file.is_file():
        raise SpecError(path, "rig.driver", f"{file} is not a file")
    if file is not None:
        source, factory = split(spec.rig.driver)
        spec = spec.model_copy(update={"rig": spec.rig.model_copy(update={
            "driver": f"{file.resolve()}:{factory}"})})
    target = spec.target
    image = _resolve(base, target.image)
    landmarks = target.landmarks if isinstance(target.landmarks, list) \
        else str(_resolve(base, target.landmarks))
    spec = spec.model_copy(update={"target": target.model_copy(update={
        "image": str(image), "landmarks": landmarks})})
    if check_target:
        designate(spec, path)  # that the images load and the designations make sense
    return spec


def designate(spec: RigSpec, path: str = "<spec>"):
    """The target image (grey) and each landmark's mask in it; :class:`SpecError` naming the
    key when they cannot be read or make no sense."""
    try:
        image = read_grey(Path(spec.target.image), "target.image")
        marks = spec.target.landmarks
        if isinstance(marks, list):
            masks = polygon_masks(marks, image.shape, "target.landmarks")
        else:
            masks = read_labels(Path(marks), image.shape, "target.landmarks")
    except UvsError as exc:
        key, _, problem = str(exc).partition(": ")
        raise SpecError(path, key, problem) from None
    return image, masks


def _resolve(base: Path, name: str) -> Path:
    p = Path(name)
    return (p if p.is_absolute() else base / p).resolve()


def load_rig_spec(path: str | Path, target: bool = True) -> tuple[RigSpec, str]:
    """Read and validate a rig spec file; the spec and its verbatim text."""
    text = read_text(path)
    raw = load_yaml(text, str(path))
    if not is_rig_spec(raw):
        raise SpecError(str(path), "rig", "missing: not a rig spec (rig.driver names one)")
    return rig_spec_from_mapping(raw, str(path), target), text


def load_any(path: str | Path) -> tuple[Spec | RigSpec, str]:
    """A simulated spec or a rig spec (one with a ``rig`` section), and its text."""
    text = read_text(path)
    raw = load_yaml(text, str(path))
    if is_rig_spec(raw):
        return rig_spec_from_mapping(raw, str(path)), text
    return spec_from_mapping(raw, str(path)), text
