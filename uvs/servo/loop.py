"""The move loop: command a motion, measure, refine, record, and the rules that end a run.

A :class:`ServoLoop` is built from a measurement function (returns a
:class:`~uvs.records.Measurement`), an actuation function (takes an actuator command), the
robot's actuator description, the servo settings and the layout of omega. Nothing else reaches
it: no pose, depth, landmark geometry or kinematics. Every commanded motion goes through
:meth:`ServoLoop.move`, which yields one :class:`~uvs.records.Move` record and applies the
stopping rules; the methods (:mod:`uvs.servo.methods`) decide what to command.
"""

from __future__ import annotations

from collections.abc import Callable, Generator

import numpy as np

from uvs.layout import FeatureLayout
from uvs.records import Actuators, Measurement, Move
from uvs.servo import noise
from uvs.servo.averaging import mean_of_frames
from uvs.servo.config import ServoConfig
from uvs.servo.core import MoveGen, ServoCore, Update
from uvs.servo.redundancy import avoid_limits
from uvs.servo.stopping import StallRule, Stop, check_end, limiting
from uvs.servo.visibility import Band, Clearance, Extents, keep_in_view, reach

# a trajectory nearing the landmarks speeds up in the image: its coasting is checked with
# this much more motion than the last move made
COAST_MARGIN = 1.5


class ServoLoop(ServoCore):
    """Moves, measurements and records of one run, and the state every method shares."""

    def __init__(self, measure: Callable[[], Measurement],
                 actuate: Callable[[np.ndarray], object],
                 actuators: Actuators, config: ServoConfig,
                 layout: FeatureLayout | None = None,
                 joints: Callable[[], np.ndarray] | None = None):
        super().__init__(measure, actuate, actuators, config, layout)
        self._joints = joints  # an arm's joint readings (what its controller reports)
        self.joint_limits = None if actuators.limits is None \
            else np.asarray(actuators.limits, float)
        self._stall = StallRule(config.stopping)
        self._lost = 0
        self.recovered = False  # the last move lost a landmark and was undone
        self.band: Band | None = None  # the image's inner band, when keeping landmarks in view
        # how far the landmarks landed from their predicted image positions on the last move
        # checked, relative to the predicted motion: the next predictions are doubted by as
        # much, in any direction
        self.view_doubt = 0.0
        self._expected: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None
        self.estimated_sizes = np.zeros(0)  # the landmarks' image sizes when last calibrated
        self._view_note = ""  # what keeping the view did to the next move, for its record
        self._extents_of: tuple[Measurement, Extents] | None = None
        self._clearance_of: tuple[Measurement, Clearance] | None = None

    # -- the start -----------------------------------------------------------------------
    def begin(self) -> Measurement:
        """The first measurement, the noise floor at rest, the servoed rows."""
        first = self._measure()
        if not first:
            raise Stop("lost", f"before the first move: {first.reason}")
        self.last = first
        if self.layout is None:
            self.layout = FeatureLayout.affine_for(first.omega.size)
        self.measure_noise(first)
        if self.config.view.enabled and first.extents and first.image_size[0] > 0:
            self.band = Band.of(first.image_size, self.config.view.margin,
                                first.target_extents)
            self.note_estimate()
        self.omega0 = max(self.norm(), 1e-12)
        self.best_norm, self.best_move = self.norm(), 0
        self.set_fixation_axes(self.fixation_axes)
        return first

    def set_fixation_axes(self, axes: tuple[int, ...]) -> None:
        """Which actuators fixation drives; the rest are servoed, on the rows fixation leaves."""
        self.fixation_axes = tuple(axes)
        self.axes = tuple(j for j in range(self.actuators.count) if j not in self.fixation_axes)
        if self.layout is not None:
            self.rows = self.layout.servoed_rows(bool(self.fixation_axes))

    def measure_noise(self, first: Measurement) -> None:
        """Measurement noise from repeated measurements at rest (no move is made).

        Sets :attr:`noise` (per entry of omega), :attr:`noise_norm` and :attr:`tolerance`, the
        larger of the spec's tolerance and twice the noise norm, so that a noisy run can end
        converged at its noise floor. Weighting by noise, with noise measured, takes
        WEIGHING_SAMPLES in all and sets :attr:`weights`.
        """
        cfg = self.config
        assert self.layout is not None
        start = noise.noise_start(first, self._sample, cfg.noise.samples, cfg.stopping.tolerance,
                                  cfg.noise.weighting, self.layout.servoed_rows(cfg.fixation))
        try:  # no move is made: measured where the camera is
            next(start)
            raise AssertionError("a look-then-move noise sample moved")
        except StopIteration as done:
            floor, weights = done.value
        self.take_noise(floor, weights)

    def _sample(self) -> Generator[Move, None, Measurement]:
        """A measurement where the camera is, no move made (a noise sample)."""
        return self._measure()
        yield  # a generator that makes no move

    # -- moving: the protocol (uvs.servo.core) in look-then-move ----------------------------
    def displace(self, command: np.ndarray, kind: str, axis: int | None = None,
                 update: Update | None = None, frames: int = 1, note: str = "") -> MoveGen:
        """One blocking move and its measurement (:meth:`move`)."""
        return self.move(command, kind, axis, update, note, frames)

    def at_rest(self, frames: int) -> MoveGen:
        """A zero move averaging ``frames`` (:meth:`rest`)."""
        return self.rest(frames)

    def clock(self) -> float:
        """Moves made: the target's own motion term is per move."""
        return float(self.moves)

    def move(self, command: np.ndarray, kind: str, axis: int | None = None,
             update: Update | None = None, note: str = "", frames: int = 1) -> MoveGen:
        """Command one motion, measure, let ``update`` refine the estimate, yield the record.

        ``update`` returns the actuator whose Jacobian column it changed (-1 for all), or None.
        ``frames`` > 1 averages that many frames taken at rest after the motion.
        """
        cfg = self.config
        if self.moves >= cfg.stopping.max_moves:
            raise Stop("max_moves", f"move budget of {cfg.stopping.max_moves} spent at |omega| = "
                       f"{self.norm():.3g}")
        command = np.asarray(command, float)
        note = "; ".join(n for n in (note, self._view_note) if n)
        self._view_note = ""
        self._actuate(command)
        self.moves += 1
        meas = mean_of_frames(self._measure, frames, self._count_frame)
        self.recovered = False
        if not meas:
            return (yield from self._recover(command, kind, axis, meas))
        self._lost = 0
        self._judge_view(command, meas)
        self.last_frames = frames
        if not np.isfinite(meas.omega).all():
            yield self.record(command, kind, axis, meas.omega, None, "omega not finite")
            raise Stop("diverged", f"move {self.moves}: omega is not finite")
        updated = update(meas) if update is not None else None
        self.last = meas
        norm = self.norm()
        self.seen(norm)
        yield self.record(command, kind, axis, meas.omega, updated, note, frames)
        check_end(self, norm)
        return meas

    def rest(self, frames: int) -> MoveGen:
        """A precise measurement where the camera is: a zero move averaging ``frames``."""
        return self.move(np.zeros(self.actuators.count), "rest", frames=frames,
                         note=f"{frames} frames averaged at rest")

    def _count_frame(self) -> None:
        self.frames += 1

    def _recover(self, command: np.ndarray, kind: str, axis: int | None,
                 meas: Measurement) -> MoveGen:
        """A landmark could not be measured: within the grace, undo the move and carry on
        from where the landmarks were seen; beyond it, the run ends lost."""
        nan = np.full_like(self.last.omega, np.nan)
        yield self.record(command, kind, axis, nan, None, meas.reason)
        self._lost += 1
        stopping = self.config.stopping
        if self._lost > stopping.lost_grace or self.moves >= stopping.max_moves:
            raise Stop("lost", f"move {self.moves}: {meas.reason}")
        self._actuate(-command)
        self.moves += 1
        back = self._measure()
        yield self.record(-command, "recover", axis, back.omega if back else nan, None,
                          f"undo: {meas.reason}")
        if not back:
            raise Stop("lost", f"move {self.moves}: {back.reason} (undo failed)")
        self.last, self.recovered, self.last_frames = back, True, 1
        return back

    @property
    def stalled_cycles(self) -> int:
        """Cycles since the last new best |omega|."""
        return self._stall.stalled

    def end_cycle(self) -> None:
        """The stall rule at the end of each cycle of the method (:class:`StallRule`)."""
        self._stall.end_cycle(self)

    def limiting(self) -> str:
        """What limits the precision here, as far as the controller can tell."""
        return limiting(self)

    # -- keeping the landmarks in view --------------------------------------------------
    def _extents(self) -> Extents | None:
        """The landmarks' extents of :attr:`last`, with what predicts their motion (once per
        measurement); None where the view is not kept."""
        last = self.last
        if self.band is None or not last.extents or self.layout is None:
            return None
        cached = self._extents_of
        if cached is None or cached[0] is not last:
            cached = self._extents_of = (last, Extents(last.extents, last.omega, self.layout,
                                                       float(last.image_size[0])))
        return cached[1]

    def _clearance(self) -> Clearance | None:
        """The cheap first look at :attr:`last`'s extents (once per measurement)."""
        last = self.last
        if self.band is None or not last.extents or self.layout is None:
            return None
        cached = self._clearance_of
        if cached is None or cached[0] is not last:
            cached = self._clearance_of = (last, Clearance(last.extents, last.omega,
                                                           self.layout.block, self.band))
        return cached[1]

    def note_estimate(self) -> None:
        """A fresh estimate: the landmarks' image sizes now, against which their growth is
        measured (:meth:`staleness`)."""
        clear = self._clearance()
        if clear is not None:
            self.estimated_sizes = clear.sizes

    def staleness(self) -> float:
        """How many times larger a landmark looks than when the estimate was made, less one
        (at least 0): the image motion a translation causes grows with it (it goes with the
        inverse depth), so predictions from an older estimate may fall short by as much.
        0 where the view is not kept."""
        clear = self._clearance()
        if clear is None or clear.sizes.shape != self.estimated_sizes.shape \
                or not clear.sizes.size:
            return 0.0
        return float(max(np.max(clear.sizes / np.maximum(self.estimated_sizes, 1e-9)) - 1.0,
                         0.0))

    def in_view(self, command: np.ndarray, jac: np.ndarray | None,
                     fixing: np.ndarray | None = None) -> np.ndarray:
        """``command`` shortened or bent so that no landmark is predicted to leave the image's
        inner band (:mod:`uvs.servo.visibility`), from ``jac`` (rows, servoed axes) and, with
        fixation, ``fixing`` (rows, 2): omega's change per fixation axis. Unchanged (the same
        array) where nothing comes near the border or the view is not kept."""
        clear = self._clearance() if jac is not None else None
        if clear is None or self.band is None or jac is None:
            return command
        predict = np.zeros((self.last.omega.size, self.actuators.count))
        predict[:, list(self.axes)] = jac
        if fixing is not None and self.fixation_axes:
            predict[:, list(self.fixation_axes)] = fixing
        doubt = max(self.view_doubt, self.staleness())
        change = predict @ command
        if clear.clear(change, float(self.last.image_size[0]), doubt):
            return command  # far from every border: nothing to predict in full
        ext = self._extents()
        assert ext is not None
        rate = ext.motion(change)
        kept = command
        if reach(ext.position, rate, self.band, doubt) < 1.0:
            gain = ext.motion(predict)  # (2N, m): only where the move must change
            kept = keep_in_view(command, gain, ext.position, self.band, self.perturbation,
                                doubt=doubt)
            rate = gain @ kept
            size = float(np.linalg.norm(kept / self.perturbation))
            whole = float(np.linalg.norm(command / self.perturbation))
            self._view_note = (f"kept in view: {size / whole:.0%} of the move"
                               if whole > 0 else "kept in view")
        self._expected = (kept.copy(), ext.position, rate)
        return kept

    def _judge_view(self, command: np.ndarray, meas: Measurement) -> None:
        """After a checked move: :attr:`view_doubt` from how far the extents landed from
        their prediction (the estimate goes stale as the camera nears the landmarks)."""
        expected, self._expected = self._expected, None
        if expected is None or not meas.extents or not np.array_equal(command, expected[0]):
            return
        _sent, position, predicted = expected
        now = np.concatenate(meas.extents).reshape(-1)
        if now.shape != position.shape:
            return
        missed = float(np.linalg.norm(now - position - predicted))
        foreseen = float(np.linalg.norm(predicted))
        if foreseen > 1.0:  # px: smaller predictions say nothing against the noise
            self.view_doubt = float(min(missed / foreseen, 10.0))

    def coasts_in_view(self, before: Measurement, moves: float) -> bool:
        """Whether ``moves`` more moves like the last one (from ``before`` to :attr:`last`)
        keep every landmark's extent in the image's inner band, by the extents' own measured
        motion (no estimate needed: a trajectory that moves at constant speeds). True where
        the view is not kept."""
        now, then = self.last.extents, before.extents
        if self.band is None or not now or len(now) != len(then):
            return True
        low, high = self.band.low.tolist(), self.band.high.tolist()
        ahead = COAST_MARGIN * moves
        for a, b in zip(now, then, strict=True):
            if a.shape != b.shape:
                return True
            for p, p0 in zip(a.tolist(), b.tolist(), strict=True):
                for k in (0, 1):  # outside the band, or further out where it already is
                    went = p[k] + ahead * (p[k] - p0[k])
                    if (went > high[k] and went > p[k]) or (went < low[k] and went < p[k]):
                        return False
        return True

    def deliberate(self, axis: int, delta: float, column: np.ndarray | None) -> float:
        """A deliberate move of ``axis`` by ``delta`` that keeps the landmarks in view: as
        asked, else the other way, else the way that goes further, as far as it stays in
        (at least a quarter of it: a column needs a move to measure). Unchanged without an
        estimate of the axis' ``column`` (rows,)."""
        clear = self._clearance()
        if clear is None or self.band is None or column is None or not np.any(column):
            return delta
        if clear.clear(column * delta, float(self.last.image_size[0]), 0.0):
            return delta
        ext = self._extents()
        assert ext is not None
        rate = ext.motion(column * delta)
        ahead = reach(ext.position, rate, self.band)
        if ahead >= 1.0:
            return delta
        back = reach(ext.position, -rate, self.band)
        if back >= 1.0 or back > ahead:
            kept = -delta * max(min(back, 1.0), 0.25)
        else:
            kept = delta * max(ahead, 0.25)
        self._view_note = f"kept in view: deliberate move {kept / delta:+.0%} of the one asked"
        return kept

    # -- shared pieces of the methods ----------------------------------------------------
    def ahead(self, jac: np.ndarray, drift: np.ndarray) -> np.ndarray:
        """The servoed axes' motion that cancels omega's change ``drift`` (the target's own
        motion in one move): ``-pinv(L) drift`` on the servoed rows, damped as :meth:`solve`."""
        scale = self.perturbation[list(self.axes)]
        return noise.solve(jac[self.rows], drift[self.rows], scale, self.noise_norm)

    def solve(self, jac: np.ndarray, damping: float | None = None,
              shrink: bool = False) -> np.ndarray:
        """The damped step (:meth:`ServoCore.solve`); on a redundant arm with ``joint_limits:
        avoid`` plus the motion away from nearby joint limits in the estimate's null space."""
        step = super().solve(jac, damping, shrink)
        limits = self.joint_limits
        if self.config.joint_limits == "avoid" and limits is not None \
                and self._joints is not None:
            axes = list(self.axes)
            scale = self.perturbation[axes]
            step = step + avoid_limits(jac[self.rows], scale, self._joints()[axes],
                                       limits[axes],
                                       self.step_limit[axes], 6 - len(self.fixation_axes))
        return step
