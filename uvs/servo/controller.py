"""The paper's servo loop end to end (figure 2): measure, fixate, estimate and move, settle.

A :class:`Controller` is the :class:`~uvs.servo.loop.ServoLoop` of one run with its fixation
and its method (:mod:`uvs.servo.methods`); :meth:`Controller.run` yields every move until the
run ends, then :attr:`Controller.outcome` says how. Blind by construction: it is built from a
measurement function, an actuation function, the actuators' names and kinds, the settings and
the layout of omega.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np

from uvs.layout import FeatureLayout
from uvs.records import Actuators, Measurement, Move
from uvs.servo.config import ServoConfig
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop
from uvs.servo.methods import LOOK_THEN_MOVE
from uvs.servo.settle import settle
from uvs.servo.stopping import Settle, Stop


class Controller(ServoLoop):
    """Runs one servo method to the end, yielding a :class:`~uvs.records.Move` per motion."""

    def __init__(self, measure: Callable[[], Measurement],
                 actuate: Callable[[np.ndarray], object],
                 actuators: Actuators, config: ServoConfig,
                 calibrated_camera: tuple[float, float, float] | None = None,
                 layout: FeatureLayout | None = None,
                 joints: Callable[[], np.ndarray] | None = None):
        super().__init__(measure, actuate, actuators, config, layout, joints)
        fix = actuators.fixation_axes if config.fixation else None
        if config.fixation and fix is None:
            raise ValueError("fixation requested but the robot names no fixation axes")
        # Two fixation axes are used as given; with more candidates the best-conditioned pair
        # is chosen from measured image motion at the start (Fixation.choose_axes).
        self.fixation = Fixation(tuple(fix) if fix else (), calibrated_camera)
        self.set_fixation_axes(self.fixation.candidates[:2])
        self.method = LOOK_THEN_MOVE[config.method]

    def run(self) -> Iterator[Move]:
        """Yield every move until the run ends; then :attr:`outcome` says how.

        The first record (move 0, kind ``start``) is the initial measurement, before any motion.
        """
        try:
            first = self.begin()
            yield self.record(np.zeros(self.actuators.count), "start", None, first.omega,
                              None, "")
            if self.norm() < self.tolerance:  # before any deliberate move
                raise Stop("converged", f"the start is already within tolerance: |omega| = "
                           f"{self.norm():.3g} < {self.tolerance:.3g}; no move made")
            if len(self.fixation.candidates) > 2:
                yield from self.fixation.choose_axes(self)
            yield from self.fixation.fixate(self)
            try:
                yield from self.method(self, self.fixation)
            except Settle as reached:
                yield from settle(self, self.fixation, reached.reason)
        except Stop as stop:
            self.end(stop.status, stop.reason, stop.norm)
