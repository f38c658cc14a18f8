"""Rigs that misbehave on purpose, built on the example rig of docs/rigs.md (a driver file
for tests/test_rigs.py: ``rig_doubles.py:make``)."""

import importlib.util
from pathlib import Path

import numpy as np

_spec = importlib.util.spec_from_file_location(
    "flat_rig", Path(__file__).resolve().parents[1] / "docs" / "examples" / "flat_rig.py")
flat_rig = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(flat_rig)

CALLS: list[tuple[str, object]] = []  # every call a rig got, in this process


class Double(flat_rig.FlatRig):
    def __init__(self, mode="", after=0, **options):
        super().__init__(**options)
        self.mode, self.after, self.moved = mode, after, 0
        CALLS.clear()

    def grab(self):
        CALLS.append(("grab", None))
        if self.mode == "grab_float":
            return super().grab().astype(float)
        if self.mode == "interrupt" and self.moved >= self.after:
            raise KeyboardInterrupt
        return super().grab()

    def move(self, command):
        CALLS.append(("move", np.array(command, float)))
        self.moved += 1
        if self.mode == "raise_move" and self.moved > self.after:
            raise RuntimeError("the arm's controller faulted")
        if self.mode == "stale":
            return  # the command is taken and nothing moves
        super().move(command)

    def stop(self):
        CALLS.append(("stop", None))


class NoGrab:
    axes = ("a",)
    kinds = ("translation",)

    def move(self, command):
        pass


class BadKinds(Double):
    kinds = ("translation",) * 3 + ("revolute",) * 3


class ShortKinds(Double):
    kinds = ("translation",) * 3


def make(**options):
    return Double(**options)


class NoReset(Double):
    reset = None  # type: ignore[assignment]


def no_reset(**options):
    return NoReset(**options)


def no_grab(**options):
    return NoGrab()


def bad_kinds(**options):
    return BadKinds()


def short_kinds(**options):
    return ShortKinds()


def raises(**options):
    raise OSError("no camera on /dev/video0")
