"""What an arm's kinematics cost: uvs's chain (its placements and axes, evaluated by a Pinocchio
model built from them, with uvs's unit handling) against Pinocchio's own model of the same UR5
URDF and yourdfpy's, and the import time of the URDF readers installed here.

    python benchmarks/kinematics_cost.py [--calls 2000] [--repeats 5]

Prints microseconds per call of forward kinematics (end link pose) and of the 6 x n geometric
Jacobian, medians of ``repeats`` timings of ``calls`` calls at seeded random configurations,
and the import time of each reader (a fresh interpreter each, median of ``repeats``). Readers
not installed are said so (yourdfpy is not a uvs dependency: ``pip install yourdfpy`` to
compare it).
"""

from __future__ import annotations

import argparse
import importlib.metadata
import statistics
import subprocess
import sys
import timeit
from pathlib import Path

import numpy as np

from uvs.robots.urdf import from_urdf


def ur5_urdf() -> Path:
    files = importlib.metadata.files("example-robot-data") or []
    return Path(next(f.locate() for f in files if str(f).endswith("ur5_robot.urdf")))


def per_call(fn, configs, repeats: int) -> float:
    runs = timeit.repeat(lambda: [fn(q) for q in configs], number=1, repeat=repeats)
    return 1e6 * statistics.median(runs) / len(configs)


def import_time(module: str, repeats: int) -> str:
    code = f"import time; t = time.perf_counter(); import {module}; print(time.perf_counter() - t)"
    times = []
    for _ in range(repeats):
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
        if out.returncode:
            return "not installed"
        times.append(float(out.stdout))
    return f"{statistics.median(times):.3f} s"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--calls", type=int, default=2000)
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    import pinocchio as pin

    path = ur5_urdf()
    chain = from_urdf(path, "base_link", "tool0")
    model = pin.buildModelFromUrdf(str(path))
    data = model.createData()
    fid = model.getFrameId("tool0")
    rng = np.random.default_rng(0)
    rad = rng.uniform(-np.pi, np.pi, (args.calls, chain.count))
    deg = list(np.degrees(rad))
    rad = list(rad)

    def pin_fk(q):
        pin.forwardKinematics(model, data, q)
        return pin.updateFramePlacement(model, data, fid).homogeneous

    def pin_jac(q):
        return pin.computeFrameJacobian(model, data, q, fid, pin.LOCAL_WORLD_ALIGNED)

    print(f"UR5 ({path.name}, base_link -> tool0), us per call, medians of {args.repeats} "
          f"x {args.calls} calls")
    print("| kinematics | forward | Jacobian |")
    print("| --- | --- | --- |")
    print(f"| uvs chain (evaluated by Pinocchio) | "
          f"{per_call(chain.forward, deg, args.repeats):.1f} | "
          f"{per_call(chain.jacobian, deg, args.repeats):.1f} |")
    print(f"| Pinocchio {pin.__version__} | {per_call(pin_fk, rad, args.repeats):.1f} | "
          f"{per_call(pin_jac, rad, args.repeats):.1f} |")
    try:
        import yourdfpy
    except ImportError:
        print("| yourdfpy | not installed | |")
    else:
        urdf = yourdfpy.URDF.load(str(path), load_meshes=False, build_scene_graph=True)
        names = [j for j in urdf.actuated_joint_names]

        def yd_fk(q):
            urdf.update_cfg(dict(zip(names, q, strict=True)))
            return urdf.get_transform("tool0", "base_link")

        print(f"| yourdfpy {yourdfpy.__version__} | {per_call(yd_fk, rad, args.repeats):.1f} "
              f"| none (no Jacobian) |")
    for module in ("pinocchio", "yourdfpy", "roboticstoolbox"):
        print(f"import {module}: {import_time(module, args.repeats)}")


if __name__ == "__main__":
    main()
