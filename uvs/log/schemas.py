"""What a run log holds: topics, their JSON schemas and the encoding of each payload."""

from __future__ import annotations

from typing import Any

import numpy as np
import orjson
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage

from uvs.geometry import quaternion

SIM_STEP_NS = 100_000_000  # simulated time per move: 0.1 s
# Moves per chunk at most. A chunk is written on a background thread while the next moves run,
# so a killed run loses at most the last 2 * FLUSH_EVERY moves: the chunk in flight and those
# after it (the next flush waits for the one in flight).
FLUSH_EVERY = 10


def obj(props: dict[str, Any]) -> dict[str, Any]:
    return {"type": "object", "properties": props}


NUM = {"type": "number"}
STR = {"type": "string"}
INT = {"type": "integer"}
TIME = obj({"sec": INT, "nsec": INT})
VEC3 = obj({"x": NUM, "y": NUM, "z": NUM})
QUAT = obj({"x": NUM, "y": NUM, "z": NUM, "w": NUM})
POSE = obj({"position": VEC3, "orientation": QUAT})
COLOR = obj({"r": NUM, "g": NUM, "b": NUM, "a": NUM})
ARR = {"type": "array", "items": NUM}
POINT2 = obj({"x": NUM, "y": NUM})

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.PoseInFrame": obj({"timestamp": TIME, "frame_id": STR, "pose": POSE}),
    "foxglove.FrameTransform": obj({"timestamp": TIME, "parent_frame_id": STR,
                                     "child_frame_id": STR, "translation": VEC3,
                                     "rotation": QUAT}),
    "foxglove.Log": obj({"timestamp": TIME, "level": INT, "message": STR, "name": STR,
                          "file": STR, "line": INT}),
    "uvs.ImagePoints": obj({"timestamp": TIME, "points": {"type": "array", "items": {
        "type": "array", "items": ARR}}}),
    # null where a landmark was lost
    "uvs.Omega": obj({"timestamp": TIME, "move": INT, "labels": {"type": "array",
                                                                     "items": STR},
                       "omega": {"type": "array", "items": {"type": ["number", "null"]}},
                       "norm": {"type": ["number", "null"]}, "features": STR,
                       "frames": INT}),
    "uvs.Jacobian": obj({"timestamp": TIME, "move": INT, "method": STR, "rows": INT,
                          "cols": INT, "data": ARR, "axes": {"type": "array", "items": STR},
                          "updated_column": {"type": ["string", "null"]}}),
    "uvs.Joints": obj({"timestamp": TIME, "move": INT, "names": {"type": "array",
                                                                    "items": STR},
                        "position": ARR, "target": ARR, "links": {"type": "array", "items": ARR},
                        "target_links": {"type": "array", "items": ARR}, "clipped": STR,
                        # each joint's [low, high] limit (null: none), and eye-to-hand the end
                        # link, which carries the landmarks, and its target
                        "limits": {"type": "array", "items": {
                            "type": "array", "items": {"type": ["number", "null"]}}},
                        "end_pose": POSE, "target_end_pose": POSE}),
    # what the servo sees drawn over the camera image (a subset of Foxglove's published schema)
    "foxglove.ImageAnnotations": obj({
        "circles": {"type": "array", "items": obj({"timestamp": TIME, "position": POINT2,
                                                   "diameter": NUM, "thickness": NUM,
                                                   "fill_color": COLOR,
                                                   "outline_color": COLOR})},
        "points": {"type": "array", "items": obj({"timestamp": TIME, "type": INT,
                                                  "points": {"type": "array",
                                                             "items": POINT2},
                                                  "outline_color": COLOR,
                                                  "outline_colors": {"type": "array",
                                                                     "items": COLOR},
                                                  "fill_color": COLOR, "thickness": NUM})},
        "texts": {"type": "array", "items": obj({"timestamp": TIME, "position": POINT2,
                                                 "text": STR, "font_size": NUM,
                                                 "text_color": COLOR,
                                                 "background_color": COLOR})}}),
    "uvs.Command": obj({"timestamp": TIME, "move": INT, "kind": STR, "command": ARR,
                         "axes": {"type": "array", "items": STR},
                         "axis": {"type": ["string", "null"]}, "step_limit": ARR,
                         "note": STR}),
}
TOPICS = {
    "/camera/pose": "foxglove.PoseInFrame", "/camera/target_pose": "foxglove.PoseInFrame",
    "/tf": "foxglove.FrameTransform", "/log": "foxglove.Log",
    "/servo/omega": "uvs.Omega", "/servo/jacobian": "uvs.Jacobian",
    "/servo/command": "uvs.Command", "/camera/target_points": "uvs.ImagePoints",
    "/robot/joints": "uvs.Joints", "/camera/annotations": "foxglove.ImageAnnotations",
}
IMAGE_TOPICS = ("/camera/image", "/camera/target_image")
SCENE_TOPIC = "/landmarks"  # foxglove.SceneUpdate, protobuf: built with the published message
LOG_LEVEL = {"info": 2, "warning": 3, "error": 4}


def encode_json(payload: dict[str, Any]) -> bytes:
    """Compact JSON by orjson: 20x faster than the json module on these float arrays (18 -> 0.9
    us for a Jacobian message), shortest round-trip floats, NaN and infinity as null."""
    return orjson.dumps(payload, option=orjson.OPT_SERIALIZE_NUMPY)


def stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def pose_payload(cam2world: np.ndarray) -> dict[str, Any]:
    q = quaternion(cam2world[:3, :3])
    x, y, z = cam2world[:3, 3].tolist()
    return {"position": {"x": x, "y": y, "z": z},
            "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}}


def pose_matrix(pose: dict[str, Any]) -> np.ndarray:
    from scipy.spatial.transform import Rotation  # for reading logs only

    p, o = pose["position"], pose["orientation"]
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat([o["x"], o["y"], o["z"], o["w"]]).as_matrix()
    out[:3, 3] = [p["x"], p["y"], p["z"]]
    return out


def floats(a: np.ndarray | None) -> list[float]:
    return [] if a is None else np.asarray(a, float).ravel().tolist()


def _varint(n: int) -> bytes:
    out = bytearray()
    while True:
        byte, n = n & 0x7F, n >> 7
        out.append(byte | (0x80 if n else 0))
        if not n:
            return bytes(out)


def raw_image_parts(image: np.ndarray, ns: int) -> tuple[bytes, bytes, memoryview]:
    """A serialised foxglove.RawImage (mono8) in three parts, the last the pixels themselves
    (not copied). Every field but the pixels is serialised by the protobuf library; the pixels
    follow as field 6 (length-delimited), which protobuf parses as the same message."""
    msg = RawImage(frame_id="camera", width=image.shape[1], height=image.shape[0],
                   encoding="mono8", step=image.shape[1])
    msg.timestamp.FromNanoseconds(ns)
    pixels = np.ascontiguousarray(image, np.uint8)
    return msg.SerializeToString(), b"\x32" + _varint(pixels.nbytes), pixels.data.cast("B")


def raw_image(image: np.ndarray, ns: int) -> bytes:
    """A serialised foxglove.RawImage (mono8): one copy of the pixels."""
    return b"".join(raw_image_parts(image, ns))


MEASURED = {"r": 0.1, "g": 0.9, "b": 0.2, "a": 1.0}  # what the servo sees now: green
TARGET = {"r": 1.0, "g": 0.25, "b": 0.2, "a": 1.0}  # where the target view has it: red
FIXATION = {"r": 1.0, "g": 0.85, "b": 0.1, "a": 1.0}
CLEAR = {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.0}
LABEL_BACK = {"r": 0.0, "g": 0.0, "b": 0.0, "a": 0.6}
POINTS, LINE_LOOP, LINE_LIST = 1, 2, 4  # foxglove.PointsAnnotationType


def _xy(points: np.ndarray) -> list[dict[str, float]]:
    """uvs pixel positions (pixel centres at integers) as Foxglove's image coordinates (the
    top-left corner of the top-left pixel at 0)."""
    return [{"x": x + 0.5, "y": y + 0.5} for x, y in np.asarray(points, float).tolist()]


def image_annotations(ns: int, points: list[np.ndarray], target_points: list[np.ndarray],
                outlines: list[np.ndarray], target_outlines: list[np.ndarray],
                fixation: tuple[np.ndarray, np.ndarray] | None = None) -> dict[str, Any]:
    """A ``foxglove.ImageAnnotations`` payload of one camera image: the measured image points
    (green) and the target view's (red) with a line from each to its target, or the outline
    of each tracked region and of the target view's; the fixation point and its target (when
    fixating); a label per landmark."""
    ts = stamp(ns)
    shapes: list[dict[str, Any]] = []
    texts: list[dict[str, Any]] = []
    circles: list[dict[str, Any]] = []

    def shape(kind: int, pts: np.ndarray, colour: dict[str, float], width: float) -> None:
        shapes.append({"timestamp": ts, "type": kind, "points": _xy(pts),
                       "outline_color": colour, "outline_colors": [], "fill_color": CLEAR,
                       "thickness": width})

    for t in target_outlines:
        shape(LINE_LOOP, t, TARGET, 1.0)
    for i, o in enumerate(outlines):
        shape(LINE_LOOP, o, MEASURED, 1.5)
        texts.append(_label(ts, i, o))
    for i, (p, t) in enumerate(zip(points, target_points, strict=False)):
        shape(POINTS, t, TARGET, 5.0)
        shape(POINTS, p, MEASURED, 5.0)
        shape(LINE_LIST, np.stack([p, t], axis=1).reshape(-1, 2), MEASURED, 1.0)
        texts.append(_label(ts, i, p))
    if fixation is not None:
        for where, colour in zip(fixation, (FIXATION, TARGET), strict=True):
            x, y = (float(v) + 0.5 for v in where)
            circles.append({"timestamp": ts, "position": {"x": x, "y": y}, "diameter": 9.0,
                            "thickness": 2.0, "fill_color": CLEAR, "outline_color": colour})
    return {"circles": circles, "points": shapes, "texts": texts}


def _label(ts: dict[str, int], i: int, pts: np.ndarray) -> dict[str, Any]:
    x, y = np.asarray(pts, float).mean(axis=0) + 0.5
    return {"timestamp": ts, "position": {"x": float(x), "y": float(y)}, "text": f"L{i}",
            "font_size": 12.0, "text_color": MEASURED, "background_color": LABEL_BACK}


def scene_update(polygons: list[np.ndarray], ns: int = 0) -> bytes:
    """The landmarks as a ``foxglove.SceneUpdate`` (protobuf), one closed line per polygon in
    frame ``world``: built with Foxglove's published message class, so every field the schema
    requires is present (a hand-written JSON version lacked ``metadata`` and others)."""
    from foxglove_schemas_protobuf.LinePrimitive_pb2 import LinePrimitive
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    update = SceneUpdate()
    entity = update.entities.add(id="landmarks", frame_id="world", frame_locked=False)
    entity.timestamp.FromNanoseconds(ns)
    for poly in polygons:
        line = entity.lines.add(type=LinePrimitive.LINE_LOOP, thickness=2.0,
                                scale_invariant=True)
        line.pose.orientation.w = 1.0
        line.color.r, line.color.g, line.color.b, line.color.a = 0.1, 0.6, 1.0, 1.0
        for x, y, z in np.asarray(poly, float).tolist():
            line.points.add(x=x, y=y, z=z)
    return update.SerializeToString()


def scene_polygons(data: bytes) -> list[np.ndarray]:
    """The polygons of a ``/landmarks`` message written by :func:`scene_update`."""
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    update = SceneUpdate()
    update.ParseFromString(data)
    return [np.array([[p.x, p.y, p.z] for p in line.points], float)
            for ent in update.entities for line in ent.lines]
