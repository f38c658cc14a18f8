"""The rig contract: what uvs asks of a camera and a robot, and the checks of what they give.

Required:

- ``axes``: the command axes' names (a sequence of strings);
- ``kinds``: per axis ``"translation"`` (spec length units) or ``"rotation"`` (degrees; a
  revolute joint is a rotation);
- ``grab() -> numpy.ndarray``: the camera's current image, ``uint8``, ``(H, W)`` grey or
  ``(H, W, 3)`` BGR, taken after the last move has finished;
- ``move(command)``: a relative move of the axes by ``command`` (a float array, one value per
  axis), returning once the move is done.

Optional, used where present: ``joints()`` and ``limits`` (readings and ``(low, high)`` per axis,
for joint-limit avoidance), ``optical_axis`` and ``fixation_axes`` (axis indices, as
:class:`~uvs.records.Actuators` has them), ``stop()`` (called on every ending), ``close()``,
``reset(start)`` (``uvs bench``), and on simulated rigs ``truth()`` and ``target_truth()``
(``{"cam2world": (4, 4)}``, for evaluation only: the controller never reads them).
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import cv2
import numpy as np

from uvs.errors import UvsError
from uvs.records import Actuators

KINDS = ("translation", "rotation")
REQUIRED = ("axes", "kinds", "grab", "move")


@runtime_checkable
class Rig(Protocol):
    """The least a rig has (see the module's docstring for the optional parts)."""

    axes: Any
    kinds: Any

    def grab(self) -> np.ndarray: ...

    def move(self, command: np.ndarray) -> object: ...


class RigError(UvsError):
    """A rig that breaks the contract, found before a run starts (exit 2): names where."""


class RigFault(Exception):
    """The rig raised during a run: ends the run (exit 1) with ``method`` named."""

    def __init__(self, method: str, error: BaseException):
        self.method, self.error = method, error
        super().__init__(f"rig.{method}() raised {type(error).__name__}: {error}")


def actuators_of(rig: object, where: str = "rig") -> Actuators:
    """The rig's axes as the controller knows them; :class:`RigError` naming what is wrong."""
    missing = [name for name in REQUIRED if not hasattr(rig, name)]
    if missing:
        raise RigError(f"{where}: the object ({type(rig).__name__}) has no "
                       f"{', '.join(missing)}: a rig needs axes, kinds, grab() and move()")
    for name in ("grab", "move"):
        if not callable(getattr(rig, name)):
            raise RigError(f"{where}.{name}: not callable")
    axes = _strings(getattr(rig, "axes"), f"{where}.axes")  # noqa: B009 - any object
    kinds = _strings(getattr(rig, "kinds"), f"{where}.kinds")  # noqa: B009
    if not axes:
        raise RigError(f"{where}.axes: no axis")
    if len(kinds) != len(axes):
        raise RigError(f"{where}.kinds: {len(kinds)} kinds for {len(axes)} axes")
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        raise RigError(f"{where}.kinds: {bad[0]!r} is not translation or rotation (a revolute "
                       f"joint is a rotation, in degrees)")
    if len(set(axes)) != len(axes):
        raise RigError(f"{where}.axes: names repeat ({', '.join(axes)})")
    count = len(axes)
    optical = _index(getattr(rig, "optical_axis", None), count, f"{where}.optical_axis")
    fixation = getattr(rig, "fixation_axes", None)
    if fixation is not None:
        fixation = tuple(_index(a, count, f"{where}.fixation_axes") for a in fixation)
        if len(fixation) < 2:
            raise RigError(f"{where}.fixation_axes: at least two axes")
    return Actuators(tuple(axes), tuple(kinds), optical, fixation,
                     limits_of(rig, count, where))


def limits_of(rig: object, count: int, where: str = "rig") -> tuple[tuple[float, float], ...] \
        | None:
    """The rig's joint limits, ``(low, high)`` per axis, or None."""
    limits = getattr(rig, "limits", None)
    if limits is None:
        return None
    try:
        arr = np.asarray(limits, float)
    except (TypeError, ValueError):
        raise RigError(f"{where}.limits: not numbers") from None
    if arr.shape != (count, 2) or np.isnan(arr).any() or np.any(arr[:, 0] >= arr[:, 1]):
        raise RigError(f"{where}.limits: must be ({count}, 2) (low, high) pairs with low < high,"
                       f" got shape {arr.shape}")
    return tuple((float(lo), float(hi)) for lo, hi in arr)


def _strings(value: object, where: str) -> list[str]:
    if isinstance(value, str) or not hasattr(value, "__len__"):
        raise RigError(f"{where}: a sequence of strings, got {type(value).__name__}")
    out = list(value)  # type: ignore[call-overload]
    if not all(isinstance(v, str) for v in out):
        raise RigError(f"{where}: a sequence of strings")
    return out


def _index(value: object, count: int, where: str) -> int | None:
    if value is None:
        return None
    if not isinstance(value, (int, np.integer)) or not 0 <= int(value) < count:
        raise RigError(f"{where}: an axis index in 0..{count - 1}, got {value!r}")
    return int(value)


def grey_of(image: object, method: str = "rig.grab") -> np.ndarray:
    """The grey image of what ``grab()`` returned; :class:`RigError` for anything but uint8
    ``(H, W)`` or ``(H, W, 3)`` BGR."""
    if not isinstance(image, np.ndarray):
        raise RigError(f"{method}() returned {type(image).__name__}, not a numpy array")
    if image.dtype != np.uint8:
        raise RigError(f"{method}() returned dtype {image.dtype}, not uint8")
    if image.ndim == 3 and image.shape[2] == 3:
        return cv2.cvtColor(image, cv2.COLOR_BGR2GRAY)
    if image.ndim != 2 or min(image.shape) < 8:
        raise RigError(f"{method}() returned shape {image.shape}: (H, W) grey or (H, W, 3) "
                       f"BGR of at least 8 x 8 pixels")
    return image


def command_array(command: np.ndarray, count: int) -> np.ndarray:
    """A command as the rig gets it: a fresh float array of ``count`` values."""
    out = np.array(command, dtype=float, copy=True).reshape(-1)
    assert out.size == count
    return out
