"""The speed peer: one step of Corke's calibrated IBVS (machinevision-toolbox-python's
``IBVS.step``: projection, interaction matrix, pseudo-inverse, pose update, no image) on the
RVC3 scene (section 15.2.2: four points of a 0.5 square at z = 3, camera at (1, 1, -3) turned
0.6 rad about z, the default 1000 x 1000 camera with f = 800 px). Prints ms per step, the
median of ``--repeats`` runs of 85 steps (the run's length in RVC3).

Runs in an environment of its own (the toolbox pins its own numpy)::

    python -m venv /tmp/mvtb && /tmp/mvtb/bin/pip install machinevision-toolbox-python==2.4.1
    /tmp/mvtb/bin/python benchmarks/peer_ibvs.py

``benchmarks/move_cost.py --peer /tmp/mvtb/bin/python`` runs it between its own repeats.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
from machinevisiontoolbox import IBVS, CentralCamera, mkgrid
from spatialmath import SE3

STEPS = 85


def once() -> float:
    camera = CentralCamera.Default(pose=SE3.Trans(1, 1, -3) * SE3.Rz(0.6))
    points = mkgrid(2, side=0.5, pose=SE3.Tz(3))
    desired = 200 * np.array([[-1, -1, 1, 1], [-1, 1, 1, -1]]) + np.c_[camera.pp]
    servo = IBVS(camera, P=points, p_d=desired, graphics=False)
    servo.init()
    start = time.perf_counter()
    for k in range(STEPS):
        servo.step(0.1 * k)
    return (time.perf_counter() - start) / STEPS


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    print(f"{1e3 * statistics.median(once() for _ in range(args.repeats)):.4f}")


if __name__ == "__main__":
    main()
