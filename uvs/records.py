"""The record types threaded from controller to log to plots."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Measurement:
    """What the camera tells the controller after a move: all it ever sees.

    ``omega`` is the (6n,) appearance vector ((8n,) with projective appearance);
    ``fixation_point`` the (2,) image position (px) of the mean landmark centroid and
    ``fixation_target`` its position in the target image. ``ok`` is False when a landmark
    could not be measured, with ``reason`` saying which and why.
    """

    omega: np.ndarray
    fixation_point: np.ndarray = field(default_factory=lambda: np.zeros(2))
    fixation_target: np.ndarray = field(default_factory=lambda: np.zeros(2))
    ok: bool = True
    reason: str = ""
    points: tuple[np.ndarray, ...] = ()  # (N_i, 2) measured image points per landmark, px
    # what the camera's borders ask of the servo (uvs.servo.visibility): each landmark's
    # (K_i, 2) image extent (its points, or its region's bounding box corners), the same of
    # the target view, and the image's (width, height), px
    extents: tuple[np.ndarray, ...] = ()
    target_extents: tuple[np.ndarray, ...] = ()
    image_size: tuple[int, int] = (0, 0)

    def __bool__(self) -> bool:
        return self.ok


@dataclass(frozen=True)
class Actuators:
    """What a robot tells the controller about its actuators: names and units, no kinematics.

    ``kinds`` is ``translation`` or ``rotation`` per actuator (which perturbation size and step
    limit of the spec applies); ``optical_axis`` the actuator that moves mainly along the optical
    axis, if the robot has one; ``fixation_axes`` the two actuators that move the image mainly
    along x and y, used for fixation, or more candidates of which the controller picks the pair
    whose measured image motion is best conditioned; ``limits`` the joint limits of an arm
    under joint control (a real arm's controller knows them, and reads its joints).
    """

    names: tuple[str, ...]
    kinds: tuple[str, ...]
    optical_axis: int | None = None
    fixation_axes: tuple[int, ...] | None = None  # two, or candidates to choose a pair from
    # an arm under joint control: each joint's (low, high) limit, which its controller knows
    limits: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self) -> None:
        from uvs.errors import UvsError

        if len(self.kinds) != len(self.names):
            raise UvsError(f"Actuators.kinds: {len(self.kinds)} kinds for {len(self.names)} "
                           f"names")
        bad = [k for k in self.kinds if k not in ("translation", "rotation")]
        if bad:
            raise UvsError(f"Actuators.kinds: {bad[0]!r} is not translation or rotation (a "
                           f"revolute joint is a rotation, in degrees)")

    @property
    def count(self) -> int:
        return len(self.names)


@dataclass(frozen=True)
class Move:
    """One commanded robot motion and what followed: the controller's record of a move.

    The runner adds ground truth (``cam2world``, ``joints``) and the ``image`` for the log with
    :func:`dataclasses.replace`; the controller itself never fills them.
    """

    move: int  # 1-based count of commanded motions
    kind: str  # initial | calibration | perturbation | step | fixation
    command: np.ndarray  # (m,) actuator command of this move
    omega: np.ndarray  # (6n,) or (8n,) appearance after the move
    step_limit: np.ndarray  # (m,) limits in force
    axis: int | None = None  # perturbed or calibrated actuator
    jacobian: np.ndarray | None = None  # (6n or 8n, k) current estimate
    jacobian_axes: tuple[int, ...] = ()  # actuator of each Jacobian column
    updated_column: int | None = None  # actuator whose column changed this move (-1: all)
    note: str = ""
    cam2world: np.ndarray | None = None
    target2world: np.ndarray | None = None  # the camera's target (a camera that moves)
    # eye-to-hand: the end link, which carries the landmarks, and its target
    end2world: np.ndarray | None = None
    target_end2world: np.ndarray | None = None
    joints: np.ndarray | None = None
    image: np.ndarray | None = None
    points: tuple[np.ndarray, ...] = ()  # measured image points per landmark (features: points)
    # (K_i, 2) outline of each landmark's region as the contour extractor took it in the image
    # of this move, px: for drawing (omega comes from the region's moments, not this polygon)
    outlines: tuple[np.ndarray, ...] = ()
    # when fixating: the measured fixation point and its target image position, (2,) px each
    fixation: tuple[np.ndarray, np.ndarray] | None = None
    target_joints: np.ndarray | None = None
    robot_note: str = ""  # what the robot controller did to the command (clipped, out of reach)
    features_note: str = ""  # what the image features chose (thresholds, with a scene)
    frames: int = 1  # camera frames averaged at rest for ``omega`` (several: a precise measurement)
    # continuous timing: the simulated time (s from the start) at which the frame of ``omega``
    # was delivered and the robot was where ``cam2world`` says; None: look-then-move (the log
    # gives a move 0.1 s)
    time: float | None = None
    # what the controller had measured when it made this record (its points, extents and
    # fixation point; omega weighted where the controller weighs it): what evaluation and the
    # log read, so that they never reach into the controller. Not logged as such.
    measurement: Measurement | None = None

    @property
    def omega_norm(self) -> float:
        return float(np.linalg.norm(self.omega))


@dataclass(frozen=True)
class Outcome:
    """How a servo run ended."""

    status: str  # converged | stalled | max_moves | diverged | lost | interrupted
    reason: str
    moves: int
    omega_norm: float
    best_norm: float = float("nan")  # the smallest |omega| seen ...
    best_move: int = 0  # ... and the move that reached it
    frames: int = 0  # camera frames measured after moves (more than moves when averaging)
    seconds: float | None = None  # continuous timing: the robot time the run took
