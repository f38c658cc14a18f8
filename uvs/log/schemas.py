"""What a run log holds: topics, their JSON schemas and the encoding of each payload."""

from __future__ import annotations

from typing import Any

import numpy as np
import orjson
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from scipy.spatial.transform import Rotation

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
                        "target_links": {"type": "array", "items": ARR}, "clipped": STR}),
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
    "/robot/joints": "uvs.Joints",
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


def raw_image(image: np.ndarray, ns: int) -> bytes:
    """A serialised foxglove.RawImage (mono8). Every field but the pixels is serialised by the
    protobuf library; the pixels are appended as field 6 (length-delimited), which protobuf
    parses as the same message: one copy of the 300 kB instead of three (measured 52 -> 20 us
    of a move's logging)."""
    msg = RawImage(frame_id="camera", width=image.shape[1], height=image.shape[0],
                   encoding="mono8", step=image.shape[1])
    msg.timestamp.FromNanoseconds(ns)
    pixels = np.ascontiguousarray(image, np.uint8)
    return b"".join((msg.SerializeToString(), b"\x32", _varint(pixels.nbytes),
                     pixels.data.cast("B")))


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
