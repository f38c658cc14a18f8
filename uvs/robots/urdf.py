"""A chain from a URDF file, read with Pinocchio (the robotics field's rigid-body library).

Pinocchio parses the file and folds fixed joints into the links' frames; uvs takes the joints
on the path from ``base_link`` to ``end_link`` into its own :class:`~uvs.robots.chain.Chain`
(one kinematic chain for every arm). Revolute, continuous and prismatic joints are taken, with
their limits; any other kind (floating, planar, ...) is refused.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from uvs.geometry import invert
from uvs.robots.chain import MAX_JOINTS, Chain, Joint

AXES = {"X": (1.0, 0.0, 0.0), "Y": (0.0, 1.0, 0.0), "Z": (0.0, 0.0, 1.0)}


class UrdfError(ValueError):
    """The URDF cannot give the chain asked for (the message says why)."""


def _joint(model, j: int) -> tuple[str, np.ndarray, bool]:
    """(kind, axis in the joint frame, unbounded) of Pinocchio joint ``j``."""
    jm = model.joints[j]
    short = jm.shortname().removeprefix("JointModel")
    name = model.names[j]
    for prefix, kind, unbounded in (("RUB", "revolute", True), ("R", "revolute", False),
                                    ("P", "prismatic", False)):
        rest = short.removeprefix(prefix)
        if short.startswith(prefix) and rest in AXES:
            return kind, np.array(AXES[rest]), unbounded
    unaligned = {"RevoluteUnaligned": ("revolute", False),
                 "RevoluteUnboundedUnaligned": ("revolute", True),
                 "PrismaticUnaligned": ("prismatic", False)}
    if short in unaligned:
        kind, unbounded = unaligned[short]
        axis = np.asarray(jm.extract().axis, float).ravel()
        return kind, axis / np.linalg.norm(axis), unbounded
    raise UrdfError(f"joint '{name}' is of a kind uvs does not drive ({short}): revolute, "
                    f"continuous, prismatic and fixed joints only")


def from_urdf(path: str | Path, base_link: str, end_link: str) -> Chain:
    """The serial chain from ``base_link`` to ``end_link`` of a URDF (lengths in metres)."""
    import pinocchio as pin

    try:
        model = pin.buildModelFromUrdf(str(path))
    except Exception as exc:  # Pinocchio raises ValueError or RuntimeError with the reason
        reason = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise UrdfError(f"does not parse as a URDF: {reason[:200]}") from None
    for key, name in (("base_link", base_link), ("end_link", end_link)):
        if not model.existFrame(name):
            links = [f.name for f in model.frames if f.type == pin.FrameType.BODY]
            raise UrdfError(f"{key}: no link '{name}' in the URDF (links: "
                            f"{', '.join(links[:20])})")
    base = model.frames[model.getFrameId(base_link)]
    end = model.frames[model.getFrameId(end_link)]
    path_ids = []
    j = end.parentJoint
    while j != base.parentJoint:
        if j == 0:
            raise UrdfError(f"end_link: '{end_link}' is not carried by a joint chain from "
                            f"base_link '{base_link}'")
        path_ids.append(j)
        j = model.parents[j]
    path_ids.reverse()
    if not path_ids:
        raise UrdfError(f"end_link: no joint moves '{end_link}' relative to '{base_link}'")
    if len(path_ids) > MAX_JOINTS:
        raise UrdfError(f"{len(path_ids)} joints from '{base_link}' to '{end_link}': at most "
                        f"{MAX_JOINTS}")
    joints = []
    for k, j in enumerate(path_ids):
        kind, axis, unbounded = _joint(model, j)
        placement = model.jointPlacements[j].homogeneous
        if k == 0:
            placement = invert(base.placement.homogeneous) @ placement
        iq = model.idx_qs[j]
        lo, hi = float(model.lowerPositionLimit[iq]), float(model.upperPositionLimit[iq])
        if unbounded or not (np.isfinite(lo) and np.isfinite(hi)) or max(abs(lo), abs(hi)) > 1e6:
            lo, hi = -np.inf, np.inf
        elif kind == "revolute":
            lo, hi = float(np.degrees(lo)), float(np.degrees(hi))
        if lo > hi:
            raise UrdfError(f"joint '{model.names[j]}': lower limit above upper")
        joints.append(Joint(model.names[j], kind, placement, axis, (lo, hi)))
    return Chain(tuple(joints), np.array(end.placement.homogeneous))
