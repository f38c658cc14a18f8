"""``calibration``: calibrate every axis by deliberate moves, step by ``-pinv(L) omega``, repeat."""

from __future__ import annotations

from collections.abc import Iterator

from uvs.records import Move
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop
from uvs.servo.noise import NOISE_MARGIN
from uvs.servo.sweep import calibrate, error_scale


def calibration(c: ServoLoop, fix: Fixation) -> Iterator[Move]:
    """Calibrate every axis, step, repeat; near the noise floor the last estimate is kept:
    a sweep whose moves must stand out of the noise would carry the camera away again.

    Noise-free, the sweep's moves shrink with the remaining error (full-size moves leave a
    floor near |omega| = 1e-4: the step must undo the sweep's own excursion with a Jacobian
    whose error grows with the move). With measured noise they stay full size: a column's
    precision grows with its move (measured on fig3a, 200 starts at 0.5 px, at commit 3844577,
    before frames were averaged at rest: scaled sweeps 96% success, full-size 100%)."""
    sign = 1.0
    jac = None
    while True:
        yield from fix.fixate(c)
        if jac is None or c.noise_norm == 0 or c.norm() > NOISE_MARGIN * c.noise_norm:
            scale = error_scale(c) if c.noise_norm == 0 else 1.0
            jac = yield from calibrate(c, sign, scale, c.precise_frames())
            sign = -sign
        cmd, _fix_part = fix.step_command(c, c.limit(c.solve(jac)), jac)
        yield from c.move(c.in_view(cmd, jac, fix.columns), "step")
        c.end_cycle()
