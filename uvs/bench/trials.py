"""Monte-Carlo comparison of servo methods from the same seeded start poses (pure computation).

A bench is a list of :class:`Job` (method, noise, start index, start pose); :func:`run_job`
runs one and returns a :class:`Trial`. Jobs carry everything they need (the spec as JSON), so
any executor (a loop, local processes, a Dask cluster) gives identical results.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import asdict, dataclass

import numpy as np

from uvs.baselines.ibvs import Gain
from uvs.bench.intervals import median_interval, wilson
from uvs.errors import UvsError
from uvs.geometry import look_at, position_error, rotation_angle_deg
from uvs.runs.run import AS_SPEC, Run, Start, run_spec
from uvs.servo.config import BASELINE
from uvs.spec.schema import Spec
from uvs.world.camera import project
from uvs.world.landmarks import carry, centroid
from uvs.world.visibility import unseen

METHODS = ("perturbation", "calibration", "broyden", BASELINE)  # what a bench runs, in order
MAX_DRAWS = 10_000  # draws allowed per valid start pose before the region is declared empty


def run_baseline(spec, start: Start = AS_SPEC, gain: Gain | None = None,
                 on_pose: Callable[[np.ndarray, np.ndarray], None] | None = None):
    """CALIBRATED BASELINE on a uvs scene: ``spec`` run with ``servo.method: ibvs`` (see
    :mod:`uvs.baselines.ibvs_servo`) from ``start`` (:class:`~uvs.runs.run.Start`); ``gain``
    overrides ``servo.ibvs``'s. Returns a :class:`~uvs.runs.run.RunResult`;
    ``on_pose(cam2world, target2world)`` after every step."""
    servo = {"method": "ibvs"}
    if gain is not None:
        servo["ibvs"] = spec.servo.ibvs.model_copy(update={"gain": gain.value,
                                                            "adaptive": gain.adaptive})
    spec = spec.model_copy(update={"servo": spec.servo.model_copy(update=servo)})
    run = Run(spec, render=False, start=start)
    for move in run.moves():
        if on_pose is not None and move.move > 0:
            on_pose(run.pose(), run.target2world)
    assert run.result is not None
    return run.result


def random_starts(spec: Spec, count: int, box: float | None = None, aim: float | None = None,
                  roll: float | None = None, rng: int | None = 0) -> list[np.ndarray]:
    """``count`` start poses ``cam2world`` around the spec's target position.

    From ``bench.start_region``: positions uniform in a box (+-half_size per axis) or a shell
    (distance in ``radius``) around the target, or an approach (distance in ``radius`` from
    the target, within ``cone`` degrees of the line from the landmarks through it); the
    camera looks at the landmarks' centroid displaced by up to +-``aim`` per axis, rolled by
    up to +-``roll`` degrees; poses with a landmark behind the camera, seen from its other
    side than at the target, or (bounded field of view) outside the image are redrawn.
    ``box``, ``aim`` and ``roll`` override the
    spec. A region that yields no valid pose in ``MAX_DRAWS`` draws raises :class:`UvsError`.
    """
    region = spec.bench.start_region
    aim = region.aim if aim is None else aim
    roll = region.roll if roll is None else roll
    gen = np.random.default_rng(rng)
    landmarks = spec.landmark_objects()
    centre = centroid(landmarks)
    target = spec.cam2world("target")[:3, 3]
    intr = spec.intrinsics()
    sides = [lm.side(spec.cam2world("target")) for lm in landmarks]

    def propose() -> np.ndarray | None:
        if region.kind == "shell" and box is None:
            d = gen.normal(size=3)
            pos = target + d / np.linalg.norm(d) * gen.uniform(*region.radius)
        elif region.kind == "approach" and box is None:
            d = cone_direction(target - centre, region.cone, gen)
            pos = target + d * gen.uniform(*region.radius)
        else:
            half = region.half_size if box is None else box
            pos = target + gen.uniform(-half, half, 3)
        aim_at = centre + gen.uniform(-aim, aim, 3)
        if np.linalg.norm(aim_at - pos) < 1e-6:
            return None
        pose = look_at(pos, aim_at)
        angle = np.radians(gen.uniform(-roll, roll))
        c, s = np.cos(angle), np.sin(angle)
        pose[:3, :3] = pose[:3, :3] @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
        if unseen(landmarks, pose, intr, spec.camera.field_of_view == "bounded", sides):
            return None
        return pose

    bounded = ", in the image" if spec.camera.field_of_view == "bounded" else ""
    return _draw(count, propose, lambda draws, valid: (
        f"bench.start_region: {draws} draws gave {valid} valid start poses of {count} (each "
        f"needs every landmark in front of the camera{bounded} and seen from the target's "
        f"side); enlarge aim or move the region"))


def cone_direction(axis: np.ndarray, angle: float, gen: np.random.Generator) -> np.ndarray:
    """A unit direction uniform on the cap within ``angle`` degrees of ``axis``."""
    axis = axis / np.linalg.norm(axis)
    z = gen.uniform(np.cos(np.radians(angle)), 1.0)
    phi = gen.uniform(0.0, 2.0 * np.pi)
    u = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    return z * axis + np.sqrt(1.0 - z * z) * (np.cos(phi) * u + np.sin(phi) * v)


def _draw(count: int, propose: Callable[[], np.ndarray | None],
          empty: Callable[[int, int], str]) -> list[np.ndarray]:
    """``count`` accepted proposals (``propose`` returns None for a rejected draw); after
    ``MAX_DRAWS`` draws per valid one, :class:`UvsError` with ``empty(draws, valid)``."""
    out: list[np.ndarray] = []
    draws = 0
    while len(out) < count:
        draws += 1
        if draws > MAX_DRAWS * (len(out) + 1):
            raise UvsError(empty(draws - 1, len(out)))
        item = propose()
        if item is not None:
            out.append(item)
    return out


def random_joint_starts(spec: Spec, count: int, rng: int | None = 0) -> list[np.ndarray]:
    """``count`` start configurations of an arm (``bench.start_region.kind: joints``): each
    joint uniform within +-``joint_half_width`` degrees (or length units) of the target's,
    inside its limits, redrawn where a landmark is behind the camera, seen from its other side
    than at the target, or (bounded field of view) outside the image."""
    chain = spec.robot.chain()
    target = spec.joints("target")
    assert chain is not None and target is not None
    half = np.broadcast_to(np.asarray(spec.bench.start_region.joint_half_width, float),
                           target.shape)
    lo, hi = chain.limits[:, 0], chain.limits[:, 1]
    gen = np.random.default_rng(rng)
    intr = spec.intrinsics()
    bounded = spec.camera.field_of_view == "bounded"
    end2camera = spec.robot.flange2camera()
    fixed = spec.fixed_camera()
    target_landmarks = spec.landmark_objects("target")
    sides = [lm.side(spec.cam2world("target")) for lm in target_landmarks]
    carried = spec.carried_planes()

    def propose() -> np.ndarray | None:
        q = target + gen.uniform(-half, half)
        if np.any(q < lo) or np.any(q > hi):
            return None
        end = chain.forward(q)
        pose = fixed if fixed is not None else end @ end2camera
        if unseen(carry(target_landmarks, carried, end), pose, intr, bounded, sides):
            return None
        return q

    return _draw(count, propose, lambda draws, valid: (
        f"bench.start_region: {draws} draws gave {valid} valid start configurations of "
        f"{count}; narrow joint_half_width"))


@dataclass(frozen=True)
class Trial:
    method: str
    noise: float
    start: int
    status: str
    success: bool
    moves: int
    path_ratio: float
    position_error: float
    orientation_error: float
    steady_position_error: float = float("nan")  # moving targets: median over the last moves
    steady_orientation_error: float = float("nan")
    appearance: str = "affine"  # the uncalibrated methods' omega; ibvs uses image points
    sweep: tuple[tuple[str, str], ...] = ()  # (spec key, value) of a --sweep variant
    frames: int = 0  # camera frames measured after moves (several averaged at rest)
    joints_at_limit: int = -1  # arms: joints at a limit when the run ended (-1: no joints)
    # with --sweep: the largest share of the image's width or height a landmark spans in the
    # target view (how close the target is)
    target_fill: float = float("nan")
    seconds: float = float("nan")  # continuous timing: the robot time the run took

    def row(self) -> dict:
        d = asdict(self)
        d["success"] = int(self.success)
        del d["sweep"]
        if np.isnan(self.seconds):
            del d["seconds"]
        if self.joints_at_limit < 0:
            del d["joints_at_limit"]
        if not self.sweep:
            del d["target_fill"]
        d.update(dict(self.sweep))
        return d

    @property
    def variant(self) -> str:
        """The --sweep values as one label ('' without sweeps)."""
        return ", ".join(f"{k}={v}" for k, v in self.sweep)


@dataclass(frozen=True)
class Job:
    spec_json: str
    method: str
    noise: float
    start: int
    start2world: tuple[tuple[float, ...], ...]
    position_tol: float = 0.01
    moving: bool = False
    log_dir: str = ""  # write this run's MCAP log here (uncalibrated methods)
    sweep: tuple[tuple[str, str], ...] = ()
    start_joints: tuple[float, ...] = ()  # an arm's start configuration (start2world unused)


def with_method(spec: Spec, method: str, **servo) -> Spec:
    """A copy of ``spec`` with another servo method (and other servo keys); a target-motion
    estimate is broyden's, the other methods ignore the target's motion."""
    if method != "broyden":
        servo.setdefault("target_motion", "ignore")
    return spec.model_copy(update={"servo": spec.servo.model_copy(
        update={"method": method, **servo})})


def trial(spec: Spec, method: str, index: int, start: np.ndarray, noise: float = 0.0,
          position_tol: float = 0.01) -> Trial:
    return run_job(Job(spec.model_dump_json(), method, noise, index,
                       tuple(map(tuple, start)), position_tol))


def run_job(job: Job) -> Trial:
    """Run one bench job (any executor calls this)."""
    spec = _spec_of(job.spec_json)
    start = start_of(job)
    if job.moving:
        return _moving(spec, job, start)
    if job.method == "ibvs":
        result = run_baseline(spec, start)
    elif job.log_dir:
        from pathlib import Path

        from uvs.runs.session import logged_run

        tag = "".join(f"-{k.split('.')[-1]}{v}" for k, v in job.sweep)
        tag = "".join(c if c.isalnum() or c in "-_.," else "_" for c in tag)
        path = Path(job.log_dir) / (f"{job.method}{tag}-noise{job.noise:g}-start"
                                    f"{job.start:03d}.mcap")
        result = logged_run(with_method(spec, job.method), spec.model_dump_json(), path,
                            start=start)
    else:
        result = run_spec(with_method(spec, job.method), start=start)
    return Trial(job.method, job.noise, job.start, result.outcome.status,
                 result.success(job.position_tol), result.outcome.moves, result.path_ratio,
                 result.position_error, result.orientation_error,
                 appearance=_appearance(spec, job.method), sweep=job.sweep,
                 frames=result.outcome.frames, joints_at_limit=result.joints_at_limit,
                 target_fill=target_fill(spec) if job.sweep else float("nan"),
                 seconds=float("nan") if result.outcome.seconds is None
                 else result.outcome.seconds)


def start_of(job: Job) -> Start:
    """A job's start: its pose (an arm's joints), its noise level and its noise stream."""
    return Start(np.array(job.start2world),
                 np.array(job.start_joints) if job.start_joints else None, job.noise,
                 job.start)


@functools.lru_cache(maxsize=16)
def _spec_of(spec_json: str) -> Spec:
    """A job's spec, parsed once per process (a bench's jobs share a few specs; parsing one
    took 1 ms of a 9 ms fig3a trial). Runs take it as read-only and copy what they change."""
    return Spec.model_validate_json(spec_json)


def target_fill(spec: Spec) -> float:
    """The largest share of the image's width or height that a landmark's vertices span in
    the target view (evaluation only: ground truth)."""
    intr = spec.intrinsics()
    pose = spec.cam2world("target")
    share = 0.0
    for lm in spec.landmark_objects("target"):
        uv = project(lm.world_vertices(), pose, intr)
        span = uv.max(axis=0) - uv.min(axis=0)
        share = max(share, float(span[0] / intr.width), float(span[1] / intr.height))
    return share


def _moving(spec: Spec, job: Job, start: Start) -> Trial:
    """Track a moving target for ``bench.moving_moves`` moves; the steady-state error is the
    median over the last ``bench.steady_moves``."""
    b = spec.bench
    servo = {"tolerance": 1e-12, "max_moves": b.moving_moves,
             "divergence": spec.servo.divergence.model_copy(update={"cycles": 10**6})}
    errors: list[tuple[float, float]] = []
    if job.method == "ibvs":
        result = run_baseline(spec.model_copy(update={"servo": spec.servo.model_copy(
            update=servo)}), start, on_pose=lambda c, t: errors.append(
                (position_error(c, t), rotation_angle_deg(c, t))))
    else:
        run = Run(with_method(spec, job.method, **servo), render=False, start=start)
        for _move in run.moves():
            errors.append((position_error(run.pose(), run.target2world),
                           rotation_angle_deg(run.pose(), run.target2world)))
        assert run.result is not None
        result = run.result
    tail = np.array(errors[-b.steady_moves:]) if errors else np.full((1, 2), np.nan)
    return Trial(job.method, job.noise, job.start, result.outcome.status,
                 bool(result.outcome.status in ("max_moves", "converged")),
                 result.outcome.moves, result.path_ratio, result.position_error,
                 result.orientation_error, float(np.median(tail[:, 0])),
                 float(np.median(tail[:, 1])), _appearance(spec, job.method), job.sweep,
                 result.outcome.frames)


def _appearance(spec: Spec, method: str) -> str:
    return "points" if method == "ibvs" else spec.appearance


def make_jobs(spec: Spec, methods: list[str], noises: list[float], starts: int,
              moving: bool = False, log_dir: str = "",
              sweep: tuple[tuple[str, str], ...] = ()) -> list[Job]:
    payload = spec.model_dump_json()
    if spec.robot.arm:  # an arm's starts: configurations (bench.start_region.kind: joints)
        configs = random_joint_starts(spec, starts, rng=spec.seed)
        here = tuple(map(tuple, np.eye(4)))
        return [Job(payload, m, n, i, here, 0.01 if n == 0 else 0.02, moving, log_dir, sweep,
                    tuple(float(v) for v in q))
                for n in noises for m in methods for i, q in enumerate(configs)]
    poses = random_starts(spec, starts, rng=spec.seed)
    return [Job(payload, m, n, i, tuple(map(tuple, p)), 0.01 if n == 0 else 0.02, moving,
                log_dir, sweep) for n in noises for m in methods for i, p in enumerate(poses)]


INTERVALS = ("moves", "path_ratio", "position_error", "orientation_error")


def summarise(trials: list[Trial], intervals: bool = True) -> dict[str, float]:
    """The figures of a group of runs; with ``intervals`` also 95% intervals: Wilson's for the
    success rate (``success_low``, ``success_high``) and a seeded bootstrap for each median of
    INTERVALS (``median_moves_low`` ...)."""
    ok = [t for t in trials if t.success]
    n = max(len(trials), 1)
    out = {
        "runs": len(trials),
        "success": len(ok) / n,
        "median_moves": float(np.median([t.moves for t in trials])),
        "median_frames": float(np.median([t.frames for t in trials])),
        "p90_moves": float(np.percentile([t.moves for t in trials], 90)),
        "median_path_ratio": float(np.median([t.path_ratio for t in trials])),
        "median_position_error": float(np.median([t.position_error for t in trials])),
        "median_orientation_error": float(np.median([t.orientation_error for t in trials])),
        "stalled": sum(t.status == "stalled" for t in trials) / n,
        "diverged": sum(t.status == "diverged" for t in trials) / n,
        "lost": sum(t.status == "lost" for t in trials) / n,
        "steady_position_error": float(np.median([t.steady_position_error for t in trials])),
        "steady_orientation_error": float(np.median([t.steady_orientation_error
                                                     for t in trials])),
    }
    if any(np.isfinite(t.seconds) for t in trials):  # continuous timing
        out["median_seconds"] = float(np.median([t.seconds for t in trials]))
    if intervals:
        out["success_low"], out["success_high"] = wilson(len(ok), len(trials))
        for key in INTERVALS:
            low, high = median_interval([getattr(t, key) for t in trials])
            out[f"median_{key}_low"], out[f"median_{key}_high"] = low, high
    return out
