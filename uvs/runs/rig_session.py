"""A logged rig run: the rig, the controller and the MCAP log wired together. Every ending
(converged, a failure, the rig's error, Ctrl-C) stops the rig first and finishes the log."""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

from uvs import __version__
from uvs.log import RunLog
from uvs.records import Move
from uvs.rigs.contract import RigFault
from uvs.rigs.target import label_png
from uvs.runs.rig_run import RigRun
from uvs.runs.run import RunResult
from uvs.runs.session import Interrupts, drive, result_metadata


def rig_metadata(run: RigRun, command_line: str) -> dict[str, str]:
    spec = run.spec
    return {"uvs_version": __version__, "spec_name": spec.name, "seed": str(spec.seed),
            "method": spec.servo.method, "calibrated": "false", "appearance": spec.appearance,
            "perspective_gain": repr(spec.perspective_gain), "features": spec.features,
            "robot": f"rig {spec.rig.driver}", "rig": spec.rig.driver,
            "rig_truth": "true" if run.truth else "false",
            "dry_run": "true" if run.guard.dry_run else "false",
            "command_line": command_line,
            "wall_clock_start": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())}


def logged_rig_run(run: RigRun, spec_text: str, path: Path, command_line: str = "",
                   on_move: Callable[[Move], None] | None = None,
                   interrupts: Interrupts | None = None, live=None) -> RunResult:
    """Run ``run`` writing every move to ``path``; a :class:`RigFault` is raised again after
    the rig is stopped and the log finished (status ``rig_error``)."""
    spec = run.spec
    limits = run.actuators.limits
    log = RunLog(path, spec_text, rig_metadata(run, command_line), spec.servo.method,
                 run.actuators.names, run.layout.labels(),
                 run.actuators.names if hasattr(run.rig, "joints") else (), None, live,
                 spec.log.annotations, None if limits is None else np.asarray(limits, float))
    result: RunResult | None = None
    try:
        log.write_scene([], run.target_image, None, run.target_outlines())
        log.attach("target_labels.png", "image/png", label_png(run.masks))
        drive(run.moves(), log, interrupts, on_move)
        result = run.result if run.result is not None else run.interrupt()
    except KeyboardInterrupt:
        result = run.interrupt()
    except RigFault as fault:
        result = run.interrupt("rig_error", str(fault))
        raise
    finally:
        if result is None:
            result = run.interrupt("interrupted", "stopped by an error")
        log.close(result_metadata(result), result.outcome.moves)
    return result
