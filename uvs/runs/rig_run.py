"""A run through a rig (docs/rigs.md): the rig's camera and robot, the blind controller, and
the rig's own truth where it gives one (a simulated rig), for evaluation only."""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from uvs.geometry import position_error, rotation_angle_deg
from uvs.layout import FeatureLayout
from uvs.records import Measurement, Move, Outcome
from uvs.rigs.contract import RigError, RigFault, actuators_of
from uvs.rigs.driver import build_rig
from uvs.rigs.guard import Guard
from uvs.rigs.target import outline_of
from uvs.runs.run import RunResult
from uvs.servo import Controller
from uvs.spec.rig import RigSpec, designate
from uvs.vision.extractor import designated_extractor


class RigRun:
    """One servo run through a rig: iterate :meth:`moves`, then read :attr:`result`.

    ``rig``: an object already made (the Python API); else the spec's driver makes it.
    ``dry_run``: every command is computed and reported, none reaches the rig.
    """

    def __init__(self, spec: RigSpec, rig: object | None = None, dry_run: bool = False,
                 on_command=None):
        self.spec = spec
        self.target_image, self.masks = designate(spec)
        self.rig = rig if rig is not None else build_rig(spec.rig.driver, spec.rig.options,
                                                         Path("."))
        self.actuators = actuators_of(self.rig)
        names, count = self.actuators.names, self.actuators.count
        bounds = spec.rig.bounds
        if bounds is not None and len(bounds) != count:
            raise RigError(f"rig.bounds: {len(bounds)} values for the rig's {count} axes "
                           f"({', '.join(names)})")
        cfg = spec.servo_config()
        steps = cfg.steps
        ceiling = np.array([steps.limit_translation if k == "translation"
                            else steps.limit_rotation for k in self.actuators.kinds])
        self.guard = Guard(self.rig, names, ceiling, None if bounds is None else
                           np.asarray(bounds, float), spec.rig.stale.retries,
                           spec.rig.stale.wait, spec.rig.stale.moves, dry_run, on_command)
        self.started = time.perf_counter()
        first = self.guard.grab()  # the contract checked before anything is logged
        if first.shape != self.target_image.shape:
            raise RigError(f"rig.grab: the camera gives {first.shape[1]} x {first.shape[0]} "
                           f"px, the target image (target.image) is "
                           f"{self.target_image.shape[1]} x {self.target_image.shape[0]}")
        self._first: np.ndarray | None = first
        self.features = designated_extractor(self.target_image, self.masks, spec.features,
                                             spec.appearance, spec.perspective_gain)
        self.layout = FeatureLayout.of(spec.appearance, len(self.masks), spec.perspective_gain)
        joints = self.guard.joints if hasattr(self.rig, "joints") else None
        self.controller = Controller(self._measure, self.guard.move, self.actuators, cfg,
                                     layout=self.layout, joints=joints)
        self.truth = hasattr(self.rig, "truth") and hasattr(self.rig, "target_truth")
        self.target2world = self._pose("target_truth") if self.truth else None
        self.start2world = self._pose("truth") if self.truth else None
        self.path_length = 0.0
        self.result: RunResult | None = None
        self._last: Measurement | None = None

    def _pose(self, method: str) -> np.ndarray:
        pose = np.asarray(self.guard.call(method)["cam2world"], float)
        if pose.shape != (4, 4):
            raise RigFault(method, ValueError(f"cam2world of shape {pose.shape}, not (4, 4)"))
        return pose

    def _measure(self) -> Measurement:
        """The first frame (grabbed to check the contract), then a fresh one each call."""
        image = self._first if self._first is not None else self.guard.grab()
        self._first = None
        self._last = self.features.measure(image)
        return self._last

    def target_outlines(self) -> list[np.ndarray]:
        return [outline_of(m) for m in self.masks]

    def moves(self) -> Iterator[Move]:
        """Every move until the run ends; the rig is stopped on every ending."""
        last = None if self.start2world is None else self.start2world[:3, 3].copy()
        try:
            for move in self.controller.run():
                pose = self._pose("truth") if self.truth else None
                if pose is not None and last is not None:
                    self.path_length += float(np.linalg.norm(pose[:3, 3] - last))
                    last = pose[:3, 3].copy()
                yield self._recorded(move, pose)
        finally:
            self.stop_note = self.guard.stop()
        self.result = self.evaluate(self.controller.outcome)

    def _recorded(self, move: Move, pose: np.ndarray | None) -> Move:
        joints = None
        if hasattr(self.rig, "joints"):
            joints = self.guard.joints()
        outlines = tuple(self.features.outlines()) if self.spec.log.annotations else ()
        return dataclasses.replace(
            move, cam2world=pose, target2world=self.target2world, image=self.guard.last_image,
            joints=joints, outlines=outlines, robot_note=self.guard.note,
            fixation=(self._last.fixation_point, self._last.fixation_target)
            if self.spec.servo.fixation and self._last else None)

    def interrupt(self, status: str = "interrupted", reason: str = "interrupted by the user"
                  ) -> RunResult:
        self.stop_note = self.guard.stop()
        c = self.controller
        self.result = self.evaluate(c.outcome_of(status, reason))
        return self.result

    def evaluate(self, outcome: Outcome | None) -> RunResult:
        assert outcome is not None
        nan = float("nan")
        if not self.truth:
            return RunResult(outcome, nan, nan, nan, nan)
        try:
            here = self._pose("truth")
        except RigFault:
            return RunResult(outcome, nan, nan, nan, self.path_length)
        assert self.target2world is not None and self.start2world is not None
        return RunResult(outcome, position_error(here, self.target2world),
                         rotation_angle_deg(here, self.target2world),
                         position_error(self.start2world, self.target2world), self.path_length)

    def overhead(self) -> tuple[float, float, float]:
        """(rig grab s, rig move s, the whole run's wall s so far)."""
        return (self.guard.grab_seconds, self.guard.move_seconds,
                time.perf_counter() - self.started)


def rig_summary(run: RigRun, result: RunResult) -> str:
    """What ``uvs run`` prints of a rig run: the outcome, and pose errors where the rig gave
    its truth."""
    o = result.outcome
    lines = [f"status: {o.status} ({o.reason})", f"moves: {o.moves}"
             + (f" ({o.frames} camera frames)" if o.frames > o.moves else ""),
             f"final |omega|: {o.omega_norm:.3g}" + (f" (best {o.best_norm:.3g} at move "
                                                      f"{o.best_move})"
                                                      if np.isfinite(o.best_norm) else "")]
    if run.truth and np.isfinite(result.position_error):
        lines += [f"position error (the rig's truth): {result.position_error:.4g} "
                  f"({result._relative()})",
                  f"orientation error (the rig's truth): {result.orientation_error:.3g} deg",
                  f"path ratio: {result.path_ratio:.3g}"]
    else:
        lines.append("pose errors: the rig gives no truth()")
    grab, move, wall = run.overhead()
    rig = grab + move
    lines.append(f"time: the rig's grab {grab:.3g} s and move {move:.3g} s, uvs "
                 f"{max(wall - rig, 0):.3g} s ({100 * max(wall - rig, 0) / max(rig, 1e-9):.3g}% "
                 f"of the rig's)")
    return "\n".join(lines)
