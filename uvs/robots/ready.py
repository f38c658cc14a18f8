"""Ready arms from their published DH tables (lengths in metres, angles and limits in degrees).

- ``puma560``: the Unimation Puma 560 as Corke's Robotics Toolbox states it (standard DH, the
  shoulder height 0.67183 m folded into the first link), with its joint limits;
- ``ur5``: Universal Robots' UR5 (standard DH, the manufacturer's table), +-360 deg per joint;
- ``panda``: the Franka Emika Panda (modified DH, Franka's table, the flange 0.107 m out along
  the last axis), 7 joints, Franka's joint limits.

The Scorbot ER-VII (millimetres) is in :mod:`uvs.robots.scorbot`.
"""

from __future__ import annotations

from uvs.robots.chain import Chain, DHLink, from_dh

PANDA_LIMIT = 166.00306198325342  # 2.8973 rad


def puma560() -> Chain:
    rows = ((0.0, 90.0, 0.67183, (-160, 160)), (0.4318, 0.0, 0.0, (-45, 225)),
            (0.0203, -90.0, 0.15005, (-225, 45)), (0.0, 90.0, 0.4318, (-110, 170)),
            (0.0, -90.0, 0.0, (-100, 100)), (0.0, 0.0, 0.0, (-266, 266)))
    return from_dh([DHLink(a, alpha, d, limits=lim, name=f"q{i + 1}")
                    for i, (a, alpha, d, lim) in enumerate(rows)])


def ur5() -> Chain:
    names = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
    rows = ((0.0, 90.0, 0.089159), (-0.425, 0.0, 0.0), (-0.39225, 0.0, 0.0),
            (0.0, 90.0, 0.10915), (0.0, -90.0, 0.09465), (0.0, 0.0, 0.0823))
    return from_dh([DHLink(a, alpha, d, limits=(-360.0, 360.0), name=name)
                    for (a, alpha, d), name in zip(rows, names, strict=True)])


def panda() -> Chain:
    rows = ((0.0, 0.0, 0.333, (-PANDA_LIMIT, PANDA_LIMIT)),
            (0.0, -90.0, 0.0, (-101.00100012566152, 101.00100012566152)),
            (0.0, 90.0, 0.316, (-PANDA_LIMIT, PANDA_LIMIT)),
            (0.0825, 90.0, 0.0, (-176.00117550828628, -3.9992454100131463)),
            (-0.0825, -90.0, 0.384, (-PANDA_LIMIT, PANDA_LIMIT)),
            (0.0, 90.0, 0.0, (-1.0026761414789407, 215.0024126228414)),
            (0.088, 90.0, 0.107, (-PANDA_LIMIT, PANDA_LIMIT)))
    return from_dh([DHLink(a, alpha, d, limits=lim, name=f"panda_joint{i + 1}")
                    for i, (a, alpha, d, lim) in enumerate(rows)], convention="modified")


READY = {"puma560": puma560, "ur5": ur5, "panda": panda}
