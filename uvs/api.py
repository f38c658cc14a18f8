"""The public Python face of uvs: ``import uvs`` and call these (docs/api.md).

Units everywhere: spec length units for translations, degrees for rotations and revolute
joints. Bad arguments raise :class:`uvs.UvsError` (or its :class:`uvs.SpecError`) naming the
argument or key, as the command line does.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from uvs.errors import SpecError, UvsError
from uvs.layout import FeatureLayout
from uvs.records import Actuators, Measurement, Move, Outcome
from uvs.servo.config import METHODS, ServoConfig

__all__ = ["Actuators", "Measurement", "Move", "Outcome", "ServoConfig", "SpecError",
           "Tracker", "UvsError", "actuators", "controller", "load_servo", "load_spec",
           "omega", "read_log", "run", "run_rig", "tracker"]



def load_spec(path: str | Path):
    """A spec file, validated: a :class:`uvs.spec.schema.Spec` (uvs's simulator) or a
    :class:`uvs.spec.rig.RigSpec` (one with ``rig.driver``). :class:`SpecError` names the file,
    the key path and the problem."""
    from uvs.spec.rig import load_any

    return load_any(path)[0]


def load_servo(servo: Mapping[str, Any] | str | Path | None = None, appearance: str = "affine",
               view: bool = False) -> ServoConfig:
    """The controller's settings from a ``servo:`` block alone: a mapping (as the YAML's), or a
    YAML file holding one (at its top, or under ``servo:``). ``view``: keep the landmarks in the
    image (``servo.visibility`` unset). :class:`SpecError` names the key."""
    from types import SimpleNamespace

    from uvs.spec.file import load_yaml, read_text
    from uvs.spec.robot import RobotSpec
    from uvs.spec.schema import (
        ServoSpec,
        check_timing,
        resolved_weighting,
        servo_config_of,
        validated,
    )

    where = "servo"
    raw: Any = {} if servo is None else servo
    if isinstance(servo, (str, Path)):
        where = str(servo)
        raw = load_yaml(read_text(servo), where)
        if isinstance(raw, dict) and "servo" in raw:
            raw = raw["servo"]
    raw = dict(raw) if isinstance(raw, Mapping) else raw
    if not isinstance(raw, dict):
        raise SpecError(where, "servo", "a mapping of servo keys (method, step_limit, ...)")
    section = validated(ServoSpec, raw, where, "servo")
    check_timing(SimpleNamespace(servo=section, robot=RobotSpec(), features="points"), where)
    if appearance not in ("affine", "projective"):
        raise UvsError(f"appearance: affine or projective, got {appearance!r}")
    enabled = section.visibility.enabled
    return servo_config_of(section, resolved_weighting(section, appearance),
                           view if enabled is None else enabled)


def actuators(names: Sequence[str], kinds: Sequence[str], optical_axis: int | None = None,
              fixation_axes: Sequence[int] | None = None,
              limits: Sequence[Sequence[float]] | None = None) -> Actuators:
    """Checked :class:`Actuators`: one kind (translation | rotation) per name."""
    names, kinds = tuple(names), tuple(kinds)
    if not names or not all(isinstance(n, str) for n in names):
        raise UvsError("names: one string per axis")
    Actuators(names, kinds)  # the kinds checked (UvsError naming them)
    count = len(names)
    for name, value in (("optical_axis", optical_axis),):
        if value is not None and not 0 <= int(value) < count:
            raise UvsError(f"{name}: an axis index in 0..{count - 1}, got {value}")
    if fixation_axes is not None and (len(fixation_axes) < 2 or
                                      not all(0 <= int(a) < count for a in fixation_axes)):
        raise UvsError(f"fixation_axes: two or more axis indices in 0..{count - 1}")
    lim = None
    if limits is not None:
        arr = np.asarray(limits, float)
        if arr.shape != (count, 2) or np.any(arr[:, 0] >= arr[:, 1]):
            raise UvsError(f"limits: ({count}, 2) (low, high) pairs with low < high")
        lim = tuple((float(a), float(b)) for a, b in arr)
    return Actuators(names, kinds, optical_axis,
                     None if fixation_axes is None else tuple(int(a) for a in fixation_axes),
                     lim)


def controller(measure: Callable[[], Measurement], actuate: Callable[[np.ndarray], object],
               axes: Actuators, config: ServoConfig | None = None,
               landmarks: int | None = None, appearance: str = "affine",
               joints: Callable[[], np.ndarray] | None = None):
    """The blind controller on your own measurement and actuation functions.

    ``measure()`` returns a fresh :class:`Measurement` of the current frame on every call (a
    falsy one, with its reason, when a landmark cannot be measured); ``actuate(command)``
    moves the axes by ``command`` (relative, in the axes' own frame and units) and returns once
    the move is done. Iterate ``.run()`` for the :class:`Move` records; then ``.outcome``.
    """
    from uvs.servo import Controller

    config = config or ServoConfig()
    if config.method not in METHODS:
        raise UvsError(f"config.method: {config.method!r} is not one of "
                       f"{', '.join(METHODS)} (ibvs is the calibrated baseline: uvs run)")
    if config.timing.mode != "look_then_move":
        raise UvsError("config.timing.mode: the Python controller runs look_then_move")
    if not isinstance(axes, Actuators):
        raise UvsError("axes: an Actuators (uvs.actuators(names, kinds))")
    axes = actuators(axes.names, axes.kinds, axes.optical_axis, axes.fixation_axes,
                     axes.limits)
    if not callable(measure) or not callable(actuate):
        raise UvsError("measure and actuate: callables")
    layout = None if landmarks is None else FeatureLayout.of(appearance, landmarks)
    return Controller(measure, actuate, axes, config, layout=layout, joints=joints)


class Tracker:
    """Landmarks designated in a target image, tracked from frame to frame:
    :meth:`measure` gives the :class:`Measurement` (omega, fixation point, extents) of a
    frame, each from where the landmarks were in the one before."""

    def __init__(self, target_image: np.ndarray, masks: Sequence[np.ndarray]):
        from uvs.rigs.contract import grey_of
        from uvs.vision.extractor import designated_extractor

        target = grey_of(target_image, "target_image")
        if not len(masks) or any(np.asarray(m).shape != target.shape for m in masks):
            raise UvsError("masks: one boolean array of the target image's shape per landmark")
        if any(not np.asarray(m).any() for m in masks):
            raise UvsError("masks: a mask marks no pixel")
        self.shape = target.shape
        self._features = designated_extractor(target, [np.asarray(m, bool) for m in masks])

    def measure(self, image: np.ndarray) -> Measurement:
        from uvs.rigs.contract import grey_of

        current = grey_of(image, "image")
        if current.shape != self.shape:
            raise UvsError(f"image: {current.shape}, the target image {self.shape}")
        return self._features.measure(current)

    def outlines(self) -> list[np.ndarray]:
        """Each landmark's outline as last measured, px."""
        return self._features.outlines()


def tracker(target_image: np.ndarray, masks: Sequence[np.ndarray]) -> Tracker:
    """A :class:`Tracker` of the landmarks ``masks`` designate (one boolean array of the target
    image per landmark; affine appearance): what a rig run measures with."""
    return Tracker(target_image, masks)


def omega(target_image: np.ndarray, image: np.ndarray,
          masks: Sequence[np.ndarray]) -> Measurement:
    """omega of every landmark between two grey uint8 images (one frame: the landmarks are
    searched for in the whole of ``image``; use :func:`tracker` for a sequence)."""
    return Tracker(target_image, masks).measure(image)


def run(spec: str | Path, log: str | Path | None = None):
    """Run a spec file (simulated or a rig's) to the end; a
    :class:`uvs.runs.run.RunResult` (``.outcome``, pose errors against the truth)."""
    from uvs.runs.run import run_spec
    from uvs.runs.session import logged_run
    from uvs.spec.rig import RigSpec, load_any

    loaded, text = load_any(spec)
    if isinstance(loaded, RigSpec):
        return run_rig(None, spec, log)
    if log is None:
        return run_spec(loaded)
    return logged_run(loaded, text, Path(log))


def run_rig(rig: object | None, spec: str | Path, log: str | Path | None = None,
            dry_run: bool = False):
    """Servo ``rig`` (any object keeping the rig contract, docs/rigs.md; None: the spec's
    driver makes it) with a rig spec's target and servo settings. The rig is stopped on every
    ending; a rig's error is raised again as :class:`uvs.rigs.contract.RigFault`."""
    from uvs.runs.rig_run import RigRun
    from uvs.runs.rig_session import logged_rig_run
    from uvs.spec.rig import load_rig_spec

    loaded, text = load_rig_spec(spec)
    job = RigRun(loaded, rig=rig, dry_run=dry_run)
    if log is not None:
        return logged_rig_run(job, text, Path(log))
    for _ in job.moves():
        pass
    return job.result


def read_log(path: str | Path, keep_images: bool = True):
    """A run log as :class:`uvs.log.reader.LogData`: the same :class:`Move` records."""
    from uvs.log import read_log as read

    return read(path, keep_images)
