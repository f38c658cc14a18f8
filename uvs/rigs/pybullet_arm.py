"""A rig whose world uvs did not write: a KUKA LBR iiwa loaded from PyBullet's own URDF, moved
by PyBullet's joint position control and physics, seen by PyBullet's CPU renderer
(TinyRenderer: no GPU or GL), over a board of planar landmarks lit by PyBullet's light.

Driver: ``uvs.rigs.pybullet_arm:make`` (``pip install 'uvs[sim]'``). Eye-in-hand (``mount:
hand``): the camera on the wrist looks at the board on the floor. Eye-to-hand (``mount:
world``): a camera fixed in the world looks at the board, which the arm's flange carries. A
move sets joint targets and steps the physics until the joints settle (or ``settle_steps``
run out), so a move is not exact; the rig's truth is PyBullet's link pose.

Axes: the arm's joints (``joints``, by default six of the seven: joint 3 is held, so that
the servo has six axes for six degrees of freedom), in degrees. The controller gets only the
images, the joint readings and the joint limits.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

# Landmarks on the board, in board coordinates (m): irregular, affinely asymmetric polygons,
# triangulated as fans of a convex piece each (the L as two quadrilaterals)
PENTAGON = [[(-0.040, -0.040), (0.048, -0.032), (0.036, 0.044), (-0.028, 0.036),
             (-0.044, 0.008)]]
ELL = [[(0.0, 0.0), (0.075, 0.0), (0.075, 0.022), (0.0, 0.022)],
       [(0.0, 0.022), (0.024, 0.022), (0.024, 0.060), (0.0, 0.060)]]
# (pieces, turn in degrees, offset on the board): turned so that no edge runs along the image
# rows or columns, where the renderer's unsmoothed edges would move a whole row at once
LANDMARKS = ((PENTAGON, 17.0, (-0.045, 0.03)), (ELL, -23.0, (0.015, -0.045)))
# each landmark's outline before its turn and offset (the pieces' union), for evaluation
OUTLINES = (PENTAGON[0], [(0.0, 0.0), (0.075, 0.0), (0.075, 0.022), (0.024, 0.022),
                          (0.024, 0.060), (0.0, 0.060)])
LIFT = 0.0085  # the landmarks' height above the board's frame (just above its top face)


def placed(points, turn: float, offset) -> list[tuple[float, float]]:
    """Board-plane points turned by ``turn`` degrees, then moved by ``offset``."""
    cos, sin = np.cos(np.radians(turn)), np.sin(np.radians(turn))
    return [(cos * x - sin * y + offset[0], sin * x + cos * y + offset[1]) for x, y in points]


def board_outlines() -> list[list[tuple[float, float]]]:
    """Each landmark's outline on the board (m, the board's frame)."""
    return [placed(outline, turn, offset)
            for outline, (_pieces, turn, offset) in zip(OUTLINES, LANDMARKS, strict=True)]
BOARD = (0.32, 0.26)  # half extents, m
HAND_START = (0.0, 50.0, 0.0, -70.0, 0.0, 60.0, 0.0)  # degrees: the camera over the board
HAND_TARGET = (0.0, 40.0, 0.0, -80.0, 0.0, 60.0, 0.0)


def _rotation(quaternion: Sequence[float]) -> np.ndarray:
    x, y, z, w = quaternion
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def _quaternion(rotation: np.ndarray) -> tuple[float, float, float, float]:
    from scipy.spatial.transform import Rotation

    x, y, z, w = Rotation.from_matrix(rotation).as_quat()
    return float(x), float(y), float(z), float(w)


class PyBulletArm:
    """The rig (see the module's docstring); every option is a keyword of :func:`make`."""

    kinds: tuple[str, ...]

    def __init__(self, mount: str = "hand", start: Sequence[float] | None = None,
                 target: Sequence[float] | None = None,
                 joints: Sequence[int] = (0, 1, 3, 4, 5, 6),
                 size: Sequence[int] = (640, 480), fov: float = 50.0,
                 board: Sequence[float] = (0.62, 0.0, 0.0),
                 light: Sequence[float] = (0.4, 0.3, 1.0),
                 shadow: bool = False, supersample: int = 2, settle_steps: int = 480,
                 tolerance: float = 2e-4,
                 camera: Sequence[float] = (1.05, 0.0, 0.32)):
        import pybullet as pb
        import pybullet_data

        if mount not in ("hand", "world"):
            raise ValueError(f"mount: hand or world, got {mount!r}")
        self.pb, self.mount = pb, mount
        self.client = pb.connect(pb.DIRECT)
        pb.setAdditionalSearchPath(pybullet_data.getDataPath(), physicsClientId=self.client)
        pb.setGravity(0, 0, -9.81, physicsClientId=self.client)
        self.arm = pb.loadURDF("kuka_iiwa/model.urdf", useFixedBase=True,
                               physicsClientId=self.client)
        self.flange = pb.getNumJoints(self.arm, physicsClientId=self.client) - 1
        self.joint_ids = tuple(int(j) for j in joints)
        self.axes = tuple(pb.getJointInfo(self.arm, j, physicsClientId=self.client)[1].decode()
                          for j in self.joint_ids)
        self.kinds = ("rotation",) * len(self.joint_ids)  # revolute joints, in degrees
        info = [pb.getJointInfo(self.arm, j, physicsClientId=self.client)
                for j in self.joint_ids]
        self.limits = tuple((float(np.degrees(i[8])), float(np.degrees(i[9]))) for i in info)
        self.size, self.fov, self.light, self.shadow = tuple(size), fov, list(light), shadow
        self.settle_steps, self.tolerance = settle_steps, tolerance
        # the renderer does not smooth its edges: ``supersample`` x ``supersample`` samples a
        # pixel, averaged (the cost grows with their number)
        self.supersample = int(supersample)
        floor = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[1.5, 1.5, 0.001],
                                     rgbaColor=[0.55, 0.5, 0.45, 1], physicsClientId=self.client)
        pb.createMultiBody(0, -1, floor, basePosition=[0, 0, -0.002],
                           physicsClientId=self.client)
        self.board2world = np.eye(4)
        self.board2world[:3, 3] = board
        self.bodies = self._board()
        self.start_deg = np.array(HAND_START if start is None else start, float)
        self.target_deg = np.array(HAND_TARGET if target is None else target, float)
        # eye-to-hand: the board on the flange, 8 cm out along its z and 6 cm in front of the
        # wrist, facing along the flange's -x (towards +x of the world at the target)
        self._carry = np.eye(4)
        self._carry[:3, :3] = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
        self._carry[:3, 3] = (-0.06, 0.0, 0.08)
        self.fixed = np.eye(4)
        self.all_deg = self.target_deg.copy()
        self._teleport(self.target_deg)
        if mount == "world":  # the fixed camera looks at the board's centre at the target
            self.fixed = self._look_at(np.asarray(camera, float), self.servoed()[:3, 3])
        self._target_pose = self.servoed()
        self.reset(self.start_deg)

    # -- the world --------------------------------------------------------------------------
    def _board(self) -> list[int]:
        """The board and its landmarks as visual bodies; returns [board, landmark 1, ...]."""
        pb, c = self.pb, self.client
        board = pb.createVisualShape(pb.GEOM_BOX, halfExtents=[*BOARD, 0.004],
                                     rgbaColor=[0.12, 0.12, 0.14, 1], physicsClientId=c)
        bodies = [pb.createMultiBody(0, -1, board, physicsClientId=c)]
        for pieces, turn, offset in LANDMARKS:
            verts: list[list[float]] = []
            idx: list[int] = []
            normals: list[list[float]] = []
            for piece in pieces:
                base = len(verts)
                verts += [[x, y, 0.0] for x, y in placed(piece, turn, offset)]
                normals += [[0.0, 0.0, 1.0]] * len(piece)
                for i in range(1, len(piece) - 1):
                    idx += [base, base + i, base + i + 1]
            shape = pb.createVisualShape(pb.GEOM_MESH, vertices=verts, indices=idx,
                                         normals=normals, rgbaColor=[0.92, 0.88, 0.8, 1],
                                         physicsClientId=c)
            bodies.append(pb.createMultiBody(0, -1, shape, physicsClientId=c))
        return bodies

    def _place_board(self) -> None:
        """The board where it is: on the floor, or on the flange (eye-to-hand)."""
        pose = self.board2world if self.mount == "hand" else self._flange() @ self._carry
        lift = [0.0, 0.0, 0.004, 0.0]  # the board's top face; the landmarks just above it
        for k, body in enumerate(self.bodies):
            at = pose @ (np.array([0, 0, 0, 1.0]) + (lift if k == 0 else [0, 0, LIFT, 0]))
            self.pb.resetBasePositionAndOrientation(body, at[:3].tolist(),
                                                    _quaternion(pose[:3, :3]),
                                                    physicsClientId=self.client)

    def _flange(self) -> np.ndarray:
        state = self.pb.getLinkState(self.arm, self.flange, computeForwardKinematics=True,
                                     physicsClientId=self.client)
        pose = np.eye(4)
        pose[:3, :3], pose[:3, 3] = _rotation(state[5]), state[4]
        return pose

    @staticmethod
    def _look_at(eye: np.ndarray, at: np.ndarray) -> np.ndarray:
        z = (at - eye) / np.linalg.norm(at - eye)
        x = np.cross(z, [0.0, 0.0, 1.0])
        x /= np.linalg.norm(x)
        pose = np.eye(4)
        pose[:3, :3] = np.c_[x, np.cross(z, x), z]
        pose[:3, 3] = eye
        return pose

    def cam2world(self) -> np.ndarray:
        """The camera (x right, y down, z forward): 3 cm along the flange's z on the wrist, or
        fixed in the world."""
        if self.mount == "world":
            return self.fixed.copy()
        offset = np.eye(4)
        offset[2, 3] = 0.03
        return self._flange() @ offset

    def _joints_rad(self) -> np.ndarray:
        states = self.pb.getJointStates(self.arm, self.joint_ids, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    # -- the contract -----------------------------------------------------------------------
    def reset(self, start: Sequence[float] | np.ndarray) -> None:
        """Every joint (all seven, degrees) where ``start`` says, at rest."""
        pb = self.pb
        self.all_deg = np.array(start, float)
        for j, v in enumerate(np.radians(self.all_deg)):
            pb.resetJointState(self.arm, j, v, 0.0, physicsClientId=self.client)
        self.goal = np.radians(self.all_deg)[list(self.joint_ids)]
        pb.setJointMotorControlArray(self.arm, list(range(len(self.all_deg))),
                                     pb.POSITION_CONTROL,
                                     targetPositions=np.radians(self.all_deg).tolist(),
                                     forces=[300.0] * len(self.all_deg),
                                     physicsClientId=self.client)
        self._place_board()

    def grab(self) -> np.ndarray:
        pb = self.pb
        cam = self.cam2world()
        eye, z, y = cam[:3, 3], cam[:3, 2], cam[:3, 1]
        view = pb.computeViewMatrix(eye.tolist(), (eye + z).tolist(), (-y).tolist(),
                                    physicsClientId=self.client)
        k = self.supersample
        w, h = self.size[0] * k, self.size[1] * k
        proj = pb.computeProjectionMatrixFOV(self.fov, w / h, 0.02, 5.0,
                                             physicsClientId=self.client)
        out = pb.getCameraImage(w, h, view, proj, renderer=pb.ER_TINY_RENDERER,
                                lightDirection=self.light, shadow=int(self.shadow),
                                physicsClientId=self.client)
        self._segmentation = np.asarray(out[4]).reshape(h, w)[k // 2::k, k // 2::k]
        bgr: np.ndarray = np.ascontiguousarray(
            np.asarray(out[2], np.uint8).reshape(h, w, 4)[..., 2::-1])
        if k > 1:
            import cv2

            bgr = cv2.resize(bgr, tuple(self.size), interpolation=cv2.INTER_AREA)
        return bgr

    def move(self, command: np.ndarray) -> None:
        """Joint targets moved by ``command`` (degrees); the physics steps until they settle."""
        pb = self.pb
        ids = list(self.joint_ids)
        low, high = np.radians(np.array(self.limits)).T
        # relative to the joints' set points, as an arm's controller takes a relative move (the
        # readings sag under gravity by the controller's steady error)
        goal = np.clip(self.goal + np.radians(np.asarray(command, float)), low, high)
        self.goal = goal
        pb.setJointMotorControlArray(self.arm, ids, pb.POSITION_CONTROL,
                                     targetPositions=goal.tolist(), forces=[300.0] * len(ids),
                                     physicsClientId=self.client)
        for _ in range(self.settle_steps):
            pb.stepSimulation(physicsClientId=self.client)
            states = pb.getJointStates(self.arm, ids, physicsClientId=self.client)
            if max(abs(s[1]) for s in states) < 1e-4 and max(
                    abs(s[0] - g) for s, g in zip(states, goal, strict=True)) < self.tolerance:
                break
        self._place_board()

    def joints(self) -> np.ndarray:
        return np.degrees(self._joints_rad())

    def stop(self) -> None:
        """Hold where the arm is."""
        ids = list(self.joint_ids)
        self.goal = self._joints_rad()
        self.pb.setJointMotorControlArray(self.arm, ids, self.pb.POSITION_CONTROL,
                                          targetPositions=self.goal.tolist(),
                                          forces=[300.0] * len(ids),
                                          physicsClientId=self.client)

    def close(self) -> None:
        if self.pb.isConnected(self.client):
            self.pb.disconnect(self.client)

    # -- simulated rigs only: for evaluation and the target images ---------------------------
    def servoed(self) -> np.ndarray:
        """The pose uvs evaluates: the camera's (eye-in-hand) or the board's (eye-to-hand)."""
        return self.cam2world() if self.mount == "hand" else self._flange() @ self._carry

    def landmark_outlines(self) -> list[np.ndarray]:
        """(K, 3) world outline of each landmark where the board lies (eye-in-hand), for
        evaluation only."""
        return [(self.board2world @ np.array([[x, y, LIFT, 1.0] for x, y in outline]).T).T[:, :3]
                for outline in board_outlines()]

    def truth(self) -> dict[str, np.ndarray]:
        return {"cam2world": self.servoed()}

    def target_truth(self) -> dict[str, np.ndarray]:
        return {"cam2world": self._target_pose.copy()}

    def _teleport(self, degrees: np.ndarray) -> None:
        for j, v in enumerate(np.radians(degrees)):
            self.pb.resetJointState(self.arm, j, v, 0.0, physicsClientId=self.client)
        self._place_board()

    def starts(self, count: int, seed: int = 0, half_width: float = 6.0) -> list[np.ndarray]:
        """``count`` seeded start configurations (all seven joints, degrees) for ``uvs bench``:
        each servoed joint uniform within +-``half_width`` of the target's, redrawn until both
        landmarks are seen whole, more than 20 px inside the image."""
        rng = np.random.default_rng(seed)
        here = np.array(self.all_deg)
        here[list(self.joint_ids)] = self.joints()
        out: list[np.ndarray] = []
        while len(out) < count:
            q = self.target_deg.copy()
            q[list(self.joint_ids)] += rng.uniform(-half_width, half_width, len(self.joint_ids))
            self._teleport(q)
            self.grab()
            seg = self._segmentation
            h, w = seg.shape
            whole = True
            for body in self.bodies[1:]:
                ys, xs = np.nonzero(seg == body)
                if len(xs) < 200 or xs.min() < 20 or ys.min() < 20 or xs.max() > w - 21 \
                        or ys.max() > h - 21:
                    whole = False
            if whole:
                out.append(q)
        self._teleport(here)
        return out

    def target_view(self) -> tuple[np.ndarray, np.ndarray]:
        """The image at the target and its label image (from PyBullet's segmentation)."""
        here = np.array(self.all_deg)
        here[list(self.joint_ids)] = self.joints()
        self._teleport(self.target_deg)
        image = self.grab()
        labels = np.zeros(self._segmentation.shape, np.uint8)
        for k, body in enumerate(self.bodies[1:], start=1):
            labels[self._segmentation == body] = k
        self._teleport(here)
        return image, labels


def make(**options) -> PyBulletArm:
    """The PyBullet arm rig (options: see :class:`PyBulletArm`)."""
    return PyBulletArm(**options)
