"""The servo methods, one file each, behind one interface: ``method(loop, fixation)`` yields
every move it commands until the loop's stopping rules end the run.

- ``calibration``: m deliberate moves per iteration, one per axis, then ``-pinv(L) omega``.
- ``perturbation``: the paper's section 3.2. The camera moves continuously at a speed per axis;
  one axis at a time is perturbed, its column estimated from the perturbed moves' effect against
  the unperturbed trajectory, and that axis' speed updated.
- ``broyden``: one calibration sweep, then rank-one secant updates of the whole Jacobian after
  every move (after Jaegersand & Nelson), with small exciting perturbations.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

from uvs.records import Move
from uvs.servo.fixation import Fixation
from uvs.servo.loop import ServoLoop
from uvs.servo.methods.broyden import broyden
from uvs.servo.methods.calibration import calibration
from uvs.servo.methods.perturbation import perturbation

Method = Callable[[ServoLoop, Fixation], Iterator[Move]]

# each of uvs.servo.config.METHODS in look-then-move (uvs.servo.registry: in every timing)
LOOK_THEN_MOVE: dict[str, Method] = {
    "calibration": calibration,
    "perturbation": perturbation,
    "broyden": broyden,
}
