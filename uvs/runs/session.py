"""A logged run: the simulator, the controller and the MCAP log wired together."""

from __future__ import annotations

import signal
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager, nullcontext
from pathlib import Path

from uvs import __version__
from uvs.log import RunLog, utc_stamp
from uvs.records import Move
from uvs.rigs.target import label_png
from uvs.robots.arm import Arm
from uvs.runs.run import AS_SPEC, Run, RunResult, Start
from uvs.spec.schema import Spec
from uvs.vision.texture import TextureFeatures


class Interrupts:
    """SIGINT and SIGTERM for a logged run: while the run computes (noise sampling, a long
    render, a move) a signal interrupts it at once as a KeyboardInterrupt; while a record is
    written, or the file finished, it is held and ends the run right after (a signal in the
    middle of a record would leave a corrupt one)."""

    def __init__(self) -> None:
        self.requested = False
        self.armed = False

    def install(self) -> Interrupts:
        for sig in (signal.SIGINT, signal.SIGTERM):
            try:
                signal.signal(sig, self._handler)
            except ValueError:  # not the main thread (e.g. inside a test runner's thread)
                pass
        return self

    def _handler(self, signum, frame) -> None:  # noqa: ARG002
        self.requested = True
        if self.armed:
            self.armed = False
            raise KeyboardInterrupt

    @contextmanager
    def computing(self) -> Iterator[None]:
        """Signals interrupt at once inside this block."""
        if self.requested:
            raise KeyboardInterrupt
        self.armed = True
        try:
            yield
        finally:
            self.armed = False


def default_log_path(spec: Spec) -> Path:
    return Path(spec.log.dir) / f"{spec.name}-{utc_stamp()}.mcap"


def result_metadata(result: RunResult) -> dict[str, str]:
    o = result.outcome
    return {"status": o.status, "reason": o.reason, "moves": str(o.moves),
            "omega_norm": f"{o.omega_norm:.6g}", "best_omega_norm": f"{o.best_norm:.6g}",
            "best_move": str(o.best_move), "frames": str(o.frames),
            "position_error": f"{result.position_error:.6g}",
            "orientation_error_deg": f"{result.orientation_error:.6g}",
            "start_distance": f"{result.start_distance:.6g}",
            "path_length": f"{result.path_length:.6g}",
            **({} if o.seconds is None else {"robot_seconds": f"{o.seconds:.6g}"})}


def drive(moves: Iterator[Move], log: RunLog, interrupts: Interrupts | None,
          on_move: Callable[[Move], None] | None) -> None:
    """Write every move of ``moves`` to ``log``, stopping early when a signal was held."""
    computing = interrupts.computing if interrupts is not None else nullcontext
    while True:
        with computing():
            move = next(moves, None)
        if move is None:
            break
        log.write(move)
        if on_move is not None:
            on_move(move)
        if interrupts is not None and interrupts.requested:
            break


def logged_run(spec: Spec, spec_text: str, path: Path, command_line: str = "",
               on_move: Callable[[Move], None] | None = None,
               interrupts: Interrupts | None = None, live=None,
               start: Start = AS_SPEC) -> RunResult:
    """Run ``spec`` writing every move to ``path``.

    ``interrupts`` (the CLI's SIGINT and SIGTERM) interrupt the computation at once and wait
    for a record being written; a KeyboardInterrupt is handled too. Either ends the run with
    status ``interrupted`` and a finished, readable file. ``start`` overrides the spec's start
    and noise (:class:`~uvs.runs.run.Start`, a bench's start). ``live`` (a
    :class:`uvs.log.live.LiveServer`) gets every message the log gets.
    """
    run = Run(spec, render=True, start=start)
    meta = {"uvs_version": __version__, "spec_name": spec.name, "seed": str(spec.seed),
            "method": spec.servo.method,
            "calibrated": "true: the CALIBRATED baseline" if spec.servo.method == "ibvs"
            else "false", "appearance": spec.appearance,
            "perspective_gain": repr(spec.perspective_gain),
            "robot": spec.robot.model,
            "command_line": command_line,
            "wall_clock_start": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}
    joint_names: tuple[str, ...] = ()
    links = None
    if isinstance(run.robot, Arm):
        joint_names = run.robot.chain.names
        links = run.robot.link_points  # joint origins, end link and camera: a stick drawing
    log = RunLog(path, spec_text, meta, spec.servo.method, run.robot.actuators.names,
                 spec.layout().labels(), joint_names, links, live, spec.log.annotations,
                 run.robot.limits if isinstance(run.robot, Arm) else None)
    result: RunResult | None = None
    try:
        scene = run.scene
        target_image = run.target_image()
        log.write_scene([lm.world_vertices() for lm in scene.landmarks], target_image,
                        scene.target_points if scene.contours is None else None,
                        None if scene.contours is None else scene.contours.target_outlines)
        if isinstance(scene.contours, TextureFeatures):  # what replay --verify aligns with
            log.attach("target_labels.png", "image/png", label_png(scene.contours.masks))
        drive(run.moves(), log, interrupts, on_move)
        result = run.result if run.result is not None else run.interrupt()
    except KeyboardInterrupt:
        result = run.interrupt()
    finally:
        if result is None:  # an unexpected error: still finish the file
            result = run.interrupt("stopped by an error")
        log.close(result_metadata(result), result.outcome.moves)
    return result
