"""What stands between the blind controller and a rig: nothing beyond the step limits or the
rig's bounds ever reaches it, a stale camera ends the run, and the rig's own errors end it with
the method named.

The controller already limits its steps; the guard applies the ceiling again, per axis, to
every command before the rig sees it (a command past it is scaled down whole and noted), and
refuses a command that would take an axis further from where the run started than
``rig.bounds`` allows (the run ends ``out_of_bounds`` before that move). After a move the next
frame should differ from the one before it: an identical frame is waited for ``stale.wait``
seconds and grabbed again, ``stale.retries`` times; when ``stale.moves`` moves in a row leave
the frame as it was (a small move may leave a noise-free camera's pixels as they were, so one
is not enough), the run ends ``stale``.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

from uvs.rigs.contract import RigFault, grey_of
from uvs.servo.stopping import Stop


class Guard:
    """The rig as the controller drives it: ``grab``, ``move``, ``joints``, ``stop``."""

    def __init__(self, rig: object, names: tuple[str, ...], ceiling: np.ndarray,
                 bounds: np.ndarray | None = None, retries: int = 5, wait: float = 0.05,
                 unchanged: int = 3,
                 dry_run: bool = False,
                 on_command: Callable[[np.ndarray, str], None] | None = None):
        self.rig, self.names = rig, names
        self.ceiling = np.asarray(ceiling, float)
        self.bounds = None if bounds is None else np.asarray(bounds, float)
        self.retries, self.wait, self.dry_run = retries, wait, dry_run
        self.unchanged = unchanged  # moves in a row that leave the frame as it was: stale
        self._same = 0
        self.on_command = on_command
        self.total = np.zeros(len(names))  # commanded displacement from the start, per axis
        self.moves = 0
        self.note = ""  # what the guard did to the last command
        self.last_image: np.ndarray | None = None  # the last frame, grey, as measured
        self._previous: bytes | None = None
        self._moved = False
        self.stopped = False
        self.grab_seconds = self.move_seconds = 0.0  # the rig's own time, for overhead

    def call(self, method: str, *args):
        """``rig.method(*args)``; any exception it raises becomes a :class:`RigFault`."""
        try:
            return getattr(self.rig, method)(*args)
        except Stop:
            raise
        except Exception as exc:
            raise RigFault(method, exc) from exc

    def grab(self) -> np.ndarray:
        """A fresh grey frame; after a move, one that differs from the frame before it."""
        for attempt in range(self.retries + 1):
            started = time.perf_counter()
            raw = self.call("grab")
            self.grab_seconds += time.perf_counter() - started
            try:
                image = grey_of(raw)
            except Exception as exc:
                raise RigFault("grab", exc) from exc
            key = image.tobytes()
            same = self._moved and key == self._previous
            if not same or attempt == self.retries:
                break
            time.sleep(self.wait)
        if self._moved:
            self._same = self._same + 1 if same else 0
            if self.retries and self._same >= self.unchanged:
                raise Stop("stale", f"{self._same} moves in a row (to move {self.moves}) left "
                           f"the camera's frame as it was, each grabbed {self.retries + 1} "
                           f"times over {self.retries * self.wait:.3g} s: a stale camera, or "
                           f"a rig that does not move")
        self._previous, self._moved = key, False
        self.last_image = image
        return image

    def move(self, command: np.ndarray) -> None:
        """The command within the ceiling and the bounds, to the rig (never in a dry run)."""
        command = np.array(command, float).reshape(-1)
        self.note = ""
        over = np.abs(command) / np.where(self.ceiling > 0, self.ceiling, np.inf)
        if np.any(over > 1.0 + 1e-12):
            worst = int(np.argmax(over))
            command = command / float(over.max())
            self.note = (f"guard: command scaled by {1 / float(over.max()):.3g} to the step "
                         f"limit of axis {self.names[worst]}")
        if self.bounds is not None:
            after = self.total + command
            past = np.abs(after) > self.bounds + 1e-12
            if np.any(past):
                j = int(np.argmax(past))
                raise Stop("out_of_bounds", f"move {self.moves + 1} refused: axis "
                           f"{self.names[j]} would be {after[j]:.4g} from the start, past "
                           f"rig.bounds {self.bounds[j]:.4g}")
        if self.on_command is not None:
            self.on_command(command, self.note)
        self.moves += 1
        self.total += command
        if self.dry_run or not np.any(command):
            return  # a zero move (a rest) need not change the frame
        started = time.perf_counter()
        self.call("move", command.copy())
        self.move_seconds += time.perf_counter() - started
        self._moved = True

    def joints(self) -> np.ndarray:
        return np.asarray(self.call("joints"), float).reshape(-1)

    def stop(self) -> str:
        """``rig.stop()`` where the rig has it, once; what it raised, or ''."""
        if self.stopped or not hasattr(self.rig, "stop"):
            self.stopped = True
            return ""
        self.stopped = True
        try:
            self.rig.stop()
        except Exception as exc:
            return f"rig.stop() raised {type(exc).__name__}: {exc}"
        return ""

    def close(self) -> str:
        if not hasattr(self.rig, "close"):
            return ""
        try:
            self.rig.close()
        except Exception as exc:
            return f"rig.close() raised {type(exc).__name__}: {exc}"
        return ""
