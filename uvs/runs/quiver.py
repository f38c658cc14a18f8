"""Jacobian movement fields (the paper's Figure 6) and the weak-perspective pose ambiguity.

Over a grid of camera positions at several depths, the camera is placed fixating the landmarks
(or with the target's orientation), the full Jacobian is estimated by calibration moves along
every axis exactly as the ``calibration`` servo method does, and the commanded movement
``-pinv(L) omega`` is recorded, in the world frame.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace

import numpy as np

from uvs.geometry import invert, look_at, transform
from uvs.robots.free_flyer import FreeFlyer
from uvs.runs.run import make_scene
from uvs.servo.loop import ServoLoop
from uvs.servo.sweep import calibrate
from uvs.spec.schema import Spec
from uvs.world.landmarks import Landmark, centroid
from uvs.world.sim import Scene

S_PLANE = np.diag([1.0, 1.0, -1.0])


def ambiguous_pose(cam2world: np.ndarray, landmark: Landmark) -> np.ndarray:
    """The camera pose that sees ``landmark`` exactly as ``cam2world`` does under weak
    perspective (the other side of the viewing cone): in the frame of the landmark's plane,
    centred on its vertex centroid, ``R' = S R S_c`` and ``t' = S t - 2 z_ref R' e3`` with
    ``S = diag(1, 1, -1)`` reflecting through the plane, ``S_c`` the same in the camera and
    ``z_ref`` the centroid's depth. Plane points map to ``(x, y, 2 z_ref - z)`` in the camera:
    the same weak-perspective image, a different perspective one. For a camera looking at the
    centroid, the mirror camera lies on the viewing direction reflected about the normal.
    """
    centre = landmark.world_vertices().mean(axis=0)
    plane = transform(landmark.plane2world[:3, :3], centre)
    cam2plane = invert(plane) @ cam2world
    r, t = cam2plane[:3, :3], cam2plane[:3, 3]
    z_ref = -(r.T @ t)[2]
    r2 = S_PLANE @ r @ S_PLANE
    t2 = S_PLANE @ t - 2.0 * z_ref * r2[:, 2]
    return plane @ transform(r2, t2)


@dataclass(frozen=True)
class FieldSpec:
    depths: tuple[float, ...] = (-5.0, -10.0, -15.0)
    grid: int = 21
    extent: float = 10.0  # the grid spans +-extent around the target in x and y
    orientation: str = "fixate"  # fixate | target


@dataclass
class Field:
    """The movement field: every array indexed [depth, row (y), column (x)]."""

    spec: FieldSpec
    positions: np.ndarray  # (D, G, G, 3) camera position (world)
    movement: np.ndarray  # (D, G, G, 3) commanded translation (world)
    omega_norm: np.ndarray  # (D, G, G)
    condition: np.ndarray  # (D, G, G) condition number of L
    away: np.ndarray  # (D, G, G) bool: the movement points away from the target
    target: np.ndarray  # (3,)
    ambiguous: np.ndarray  # (n_landmarks, 3) weak-perspective mirror viewpoints of the target

    def away_fraction(self) -> np.ndarray:
        """(D,) share of grid positions per depth commanding a move away from the target."""
        valid = np.isfinite(self.movement).all(axis=-1)
        return np.array([(self.away[d] & valid[d]).sum() / max(valid[d].sum(), 1)
                         for d in range(len(self.spec.depths))])


@dataclass(frozen=True)
class Sample:
    index: tuple[int, int, int]
    cam2world: np.ndarray
    omega: np.ndarray
    jacobian: np.ndarray
    movement: np.ndarray  # (3,) world
    image: np.ndarray | None = None


def depth_problem(spec: Spec, depths: Iterable[float]) -> str | None:
    """Why a panel depth cannot be used, or None: the grid's centre at each depth (the target's
    x and y) must be on the target's side of every landmark's plane, not in or behind it."""
    target = spec.cam2world("target")
    for z in depths:
        pose = target.copy()
        pose[2, 3] = z
        for i, lm in enumerate(spec.landmark_objects()):
            if lm.side(pose) != lm.side(target):
                return (f"z = {z:g} is in or behind the plane of landmark {i} (the target at "
                        f"z = {target[2, 3]:g} is in front of it)")
    return None


def grid_poses(spec: Spec, field: FieldSpec) -> list[tuple[tuple[int, int, int], np.ndarray]]:
    target = spec.cam2world("target")
    centre = centroid(spec.landmark_objects())
    xs = np.linspace(-field.extent, field.extent, field.grid) + target[0, 3]
    ys = np.linspace(-field.extent, field.extent, field.grid) + target[1, 3]
    out = []
    for d, z in enumerate(field.depths):
        for i, y in enumerate(ys):
            for j, x in enumerate(xs):
                pos = np.array([x, y, z])
                if field.orientation == "target":
                    pose = transform(target[:3, :3], pos)
                else:
                    try:
                        pose = look_at(pos, centre)
                    except ValueError:
                        pose = transform(target[:3, :3], pos)
                out.append(((d, i, j), pose))
    return out


def sample_at(spec: Spec, scene: Scene, index, pose: np.ndarray,
              keep_image: bool = False) -> Sample:
    """Estimate L at ``pose`` by calibration moves, as the servo does, and the movement."""
    flyer = FreeFlyer(pose)
    if scene.contours is not None:
        scene.contours.reset()  # each grid pose is a fresh view: searched for afresh
    base = spec.servo_config()
    config = replace(base, method="calibration", fixation=False,
                     noise=replace(base.noise, samples=1),
                     steps=replace(base.steps, adaptive=False))
    layout = spec.layout()
    controller = ServoLoop(lambda: scene.measure(flyer.cam2world), flyer.actuate,
                           flyer.actuators, config, layout)
    first = scene.measure(flyer.cam2world)
    nan3 = np.full(3, np.nan)
    if not first:
        return Sample(index, pose, layout.missing(), layout.missing(flyer.actuators.count), nan3)
    image = scene.last_image if keep_image else None
    controller.last = first
    controller.rows = layout.servoed_rows(fixation=False)
    sweep = calibrate(controller, 1.0)
    try:
        while True:
            next(sweep)
    except StopIteration as stop:
        jac = stop.value
    except Exception:  # noqa: BLE001 - a landmark lost during the sweep: no movement here
        return Sample(index, pose, first.omega, np.full((first.omega.size, 6), np.nan), nan3,
                      image)
    step = controller.solve(jac)
    movement = flyer.cam2world[:3, :3] @ step[:3]
    return Sample(index, pose, controller.last.omega, jac, movement, image)


def _chunk(args) -> list[Sample]:
    spec_json, projection, items, keep_images = args
    spec = Spec.model_validate_json(spec_json)
    scene = make_scene(spec, projection=projection)
    return [sample_at(spec, scene, index, pose, keep_images) for index, pose in items]


def compute_field(spec: Spec, field: FieldSpec, projection: str | None = None, jobs: int = 1,
                  keep_images: bool = False,
                  progress: Callable[[int], None] | None = None) -> tuple[Field, list[Sample]]:
    """The movement field over the grid (``jobs`` processes); also the raw samples."""
    poses = grid_poses(spec, field)
    chunks = [poses[k:k + field.grid] for k in range(0, len(poses), field.grid)]
    payload = spec.model_dump_json()
    args = [(payload, projection, chunk, keep_images) for chunk in chunks]
    samples: list[Sample] = []
    results: Iterable[list[Sample]]
    if jobs > 1:
        from uvs.runs.workers import quiet_worker, stop_pool

        pool = ProcessPoolExecutor(jobs, initializer=quiet_worker)
        results = pool.map(_chunk, args)
    else:
        pool = None
        results = map(_chunk, args)
    try:
        for part in results:
            samples.extend(part)
            if progress is not None:
                progress(len(part))
    except BaseException:  # Ctrl-C, SIGTERM: drop the queued rows at once
        if pool is not None:
            stop_pool(pool)
        raise
    if pool is not None:
        pool.shutdown()
    return assemble(spec, field, samples), samples


def assemble(spec: Spec, field: FieldSpec, samples: list[Sample]) -> Field:
    shape = (len(field.depths), field.grid, field.grid)
    positions = np.zeros(shape + (3,))
    movement = np.full(shape + (3,), np.nan)
    omega_norm = np.full(shape, np.nan)
    condition = np.full(shape, np.nan)
    for s in samples:
        positions[s.index] = s.cam2world[:3, 3]
        movement[s.index] = s.movement
        omega_norm[s.index] = np.linalg.norm(s.omega)
        if np.all(np.isfinite(s.jacobian)):
            condition[s.index] = np.linalg.cond(s.jacobian)
    target2world = spec.cam2world("target")
    target = target2world[:3, 3]
    to_target = target - positions
    with np.errstate(invalid="ignore", divide="ignore"):
        cos = (movement * to_target).sum(-1) / (np.linalg.norm(movement, axis=-1)
                                                * np.linalg.norm(to_target, axis=-1))
    away = np.nan_to_num(cos, nan=1.0) < 0.0
    ambiguous = np.array([ambiguous_pose(target2world, lm)[:3, 3]
                          for lm in spec.landmark_objects()])
    return Field(field, positions, movement, omega_norm, condition, away, target, ambiguous)


def shares_table(result: Field, field: FieldSpec) -> str:
    """Markdown: the share of positions commanding a movement away from the target per depth,
    and each landmark's ambiguous viewpoint (``uvs quiver --report``)."""
    rows = ["| camera z | positions | commanding a movement away from the target |",
            "| --- | --- | --- |"]
    rows += [f"| {depth:g} | {field.grid * field.grid} | {100 * share:.1f}% |"
             for depth, share in zip(field.depths, result.away_fraction(), strict=True)]
    rows += [f"\nLandmark {i}'s weak-perspective ambiguous viewpoint: ({amb[0]:.2f}, "
             f"{amb[1]:.2f}, {amb[2]:.2f})." for i, amb in enumerate(result.ambiguous)]
    return "\n".join(rows)


def save_data(f: Field, path: str) -> None:
    """The field as NPZ (arrays) or CSV (one row per grid position), by the file suffix."""
    if path.endswith(".npz"):
        np.savez(path, positions=f.positions, movement=f.movement, omega_norm=f.omega_norm,
                 condition=f.condition, away=f.away, target=f.target, ambiguous=f.ambiguous,
                 depths=np.array(f.spec.depths), grid=f.spec.grid, extent=f.spec.extent)
        return
    rows = ["depth_index,row,col,x,y,z,dx,dy,dz,omega_norm,condition,away"]
    for idx in np.ndindex(f.omega_norm.shape):
        p, m = f.positions[idx], f.movement[idx]
        rows.append(",".join([str(i) for i in idx] + [f"{v:.9g}" for v in (*p, *m)]
                             + [f"{f.omega_norm[idx]:.9g}", f"{f.condition[idx]:.9g}",
                                str(int(f.away[idx]))]))
    with open(path, "w", encoding="utf-8") as fh:
        fh.write("\n".join(rows) + "\n")


def load_data(path: str) -> dict[str, np.ndarray]:
    """Read back :func:`save_data` output (NPZ or CSV) as arrays."""
    if path.endswith(".npz"):
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    table = np.genfromtxt(path, delimiter=",", names=True)
    return {name: table[name] for name in table.dtype.names or ()}

