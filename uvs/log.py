"""MCAP run logs that open in Foxglove: the only module that imports mcap.

Topics (one message per move; sequence = move number; log_time = publish_time = simulated time,
``SIM_STEP_NS`` per move): ``/camera/image`` (foxglove.RawImage, protobuf), ``/camera/pose`` and
``/camera/target_pose`` (foxglove.PoseInFrame), ``/tf`` (foxglove.FrameTransform world ->
camera), ``/servo/omega``, ``/servo/jacobian``, ``/servo/command`` (uvs.* JSON), ``/landmarks``
(foxglove.SceneUpdate, once), ``/camera/target_image`` and ``/camera/target_points`` (once),
``/log`` (foxglove.Log).
Metadata ``uvs.run`` and ``uvs.result``; the spec verbatim as attachment ``spec.yaml``.
"""

from __future__ import annotations

import io
import json
import time
from concurrent.futures import Future, ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import orjson
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader
from mcap.writer import CompressionType, Writer
from mcap_protobuf.schema import build_file_descriptor_set
from scipy.spatial.transform import Rotation

from uvs.errors import UvsError
from uvs.geometry import quaternion
from uvs.records import Move

SIM_STEP_NS = 100_000_000  # simulated time per move: 0.1 s
FLUSH_EVERY = 10  # moves per chunk at most: a killed run loses at most the last 10


def _obj(props: dict[str, Any]) -> dict[str, Any]:
    return {"type": "object", "properties": props}


_NUM = {"type": "number"}
_STR = {"type": "string"}
_INT = {"type": "integer"}
_TIME = _obj({"sec": _INT, "nsec": _INT})
_VEC3 = _obj({"x": _NUM, "y": _NUM, "z": _NUM})
_QUAT = _obj({"x": _NUM, "y": _NUM, "z": _NUM, "w": _NUM})
_POSE = _obj({"position": _VEC3, "orientation": _QUAT})
_COLOR = _obj({"r": _NUM, "g": _NUM, "b": _NUM, "a": _NUM})
_ARR = {"type": "array", "items": _NUM}

SCHEMAS: dict[str, dict[str, Any]] = {
    "foxglove.PoseInFrame": _obj({"timestamp": _TIME, "frame_id": _STR, "pose": _POSE}),
    "foxglove.FrameTransform": _obj({"timestamp": _TIME, "parent_frame_id": _STR,
                                     "child_frame_id": _STR, "translation": _VEC3,
                                     "rotation": _QUAT}),
    "foxglove.Log": _obj({"timestamp": _TIME, "level": _INT, "message": _STR, "name": _STR,
                          "file": _STR, "line": _INT}),
    "foxglove.SceneUpdate": _obj({
        "deletions": {"type": "array", "items": _obj({})},
        "entities": {"type": "array", "items": _obj({
            "timestamp": _TIME, "frame_id": _STR, "id": _STR, "lifetime": _TIME,
            "frame_locked": {"type": "boolean"},
            "lines": {"type": "array", "items": _obj({
                "type": _INT, "pose": _POSE, "thickness": _NUM,
                "scale_invariant": {"type": "boolean"},
                "points": {"type": "array", "items": _VEC3}, "color": _COLOR,
            })},
        })},
    }),
    "uvs.ImagePoints": _obj({"timestamp": _TIME, "points": {"type": "array", "items": {
        "type": "array", "items": _ARR}}}),
    # null where a landmark was lost
    "uvs.Omega": _obj({"timestamp": _TIME, "move": _INT, "labels": {"type": "array",
                                                                     "items": _STR},
                       "omega": {"type": "array", "items": {"type": ["number", "null"]}},
                       "norm": {"type": ["number", "null"]}}),
    "uvs.Jacobian": _obj({"timestamp": _TIME, "move": _INT, "method": _STR, "rows": _INT,
                          "cols": _INT, "data": _ARR, "axes": {"type": "array", "items": _STR},
                          "updated_column": {"type": ["string", "null"]}}),
    "uvs.Joints": _obj({"timestamp": _TIME, "move": _INT, "names": {"type": "array",
                                                                    "items": _STR},
                        "position": _ARR, "target": _ARR, "links": {"type": "array", "items": _ARR},
                        "target_links": {"type": "array", "items": _ARR}, "clipped": _STR}),
    "uvs.Command": _obj({"timestamp": _TIME, "move": _INT, "kind": _STR, "command": _ARR,
                         "axes": {"type": "array", "items": _STR},
                         "axis": {"type": ["string", "null"]}, "step_limit": _ARR,
                         "note": _STR}),
}
TOPICS = {
    "/camera/pose": "foxglove.PoseInFrame", "/camera/target_pose": "foxglove.PoseInFrame",
    "/tf": "foxglove.FrameTransform", "/log": "foxglove.Log", "/landmarks": "foxglove.SceneUpdate",
    "/servo/omega": "uvs.Omega", "/servo/jacobian": "uvs.Jacobian",
    "/servo/command": "uvs.Command", "/camera/target_points": "uvs.ImagePoints",
    "/robot/joints": "uvs.Joints",
}
IMAGE_TOPICS = ("/camera/image", "/camera/target_image")
LOG_LEVEL = {"info": 2, "warning": 3, "error": 4}


def _dumps(payload: dict[str, Any]) -> bytes:
    """Compact JSON by orjson: 20x faster than the json module on these float arrays (18 -> 0.9
    us for a Jacobian message), shortest round-trip floats, NaN and infinity as null."""
    return orjson.dumps(payload, option=orjson.OPT_SERIALIZE_NUMPY)


def _stamp(ns: int) -> dict[str, int]:
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _pose(cam2world: np.ndarray) -> dict[str, Any]:
    q = quaternion(cam2world[:3, :3])
    x, y, z = cam2world[:3, 3].tolist()
    return {"position": {"x": x, "y": y, "z": z},
            "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}}


def _matrix(pose: dict[str, Any]) -> np.ndarray:
    p, o = pose["position"], pose["orientation"]
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat([o["x"], o["y"], o["z"], o["w"]]).as_matrix()
    out[:3, 3] = [p["x"], p["y"], p["z"]]
    return out


def _floats(a: np.ndarray | None) -> list[float]:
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


def _open(path: Path, meta: dict[str, str],
          chunk_size: int = 1024 * 1024) -> tuple[Any, Writer, int]:
    """The file, a started zstd Writer and the id of the foxglove.RawImage schema.

    Chunk CRCs off: crc32 of a 300 kB image cost 115 us, the largest single cost of logging a
    move (benchmarks/move_cost.py); MCAP reads a zero CRC as "not computed".
    ``chunk_size`` is a ceiling: a run log cuts its chunks by explicit flushes.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    stream = open(path, "wb")  # noqa: SIM115 - closed by the log's close()
    writer = Writer(stream, compression=CompressionType.ZSTD, chunk_size=chunk_size,
                    enable_crcs=False)
    writer.start(profile="", library=f"uvs {meta.get('uvs_version', '')}")
    image_schema = writer.register_schema(
        "foxglove.RawImage", "protobuf", build_file_descriptor_set(RawImage).SerializeToString())
    return stream, writer, image_schema


def _add_meta_and_spec(writer: Writer, name: str, meta: dict[str, str], spec_text: str) -> None:
    writer.add_metadata(name, meta)
    writer.add_attachment(0, 0, "spec.yaml", "application/yaml", spec_text.encode("utf-8"))


class RunLog:
    """Writes one run to an MCAP file; call :meth:`close` at the end (also after an error)."""

    def __init__(self, path: str | Path, spec_text: str, run_meta: dict[str, str],
                 method: str, actuator_names: tuple[str, ...], omega_labels: list[str],
                 joint_names: tuple[str, ...] = (), links=None):
        self.path = Path(path)
        self._stream, self._writer, image_schema = _open(self.path, run_meta, 8 * 1024 * 1024)
        self.method, self.names, self.labels = method, actuator_names, omega_labels
        # joint names and a function joints -> (L, 3) link origins, for robots with joints
        self.joint_names, self.links = joint_names, links
        self._channels: dict[str, int] = {}
        schema_ids = {name: self._writer.register_schema(
            name, "jsonschema", json.dumps(schema).encode()) for name, schema in SCHEMAS.items()}
        for topic, schema in TOPICS.items():
            self._channels[topic] = self._writer.register_channel(topic, "json",
                                                                  schema_ids[schema])
        for topic in IMAGE_TOPICS:
            self._channels[topic] = self._writer.register_channel(topic, "protobuf",
                                                                  image_schema)
        _add_meta_and_spec(self._writer, "uvs.run", run_meta, spec_text)
        self._since_flush = 0
        # A chunk is compressed and written by one background thread: zstd releases the GIL, so
        # it overlaps the next move's rendering and control. Until it is done the writer is
        # not touched; messages wait in ``_pending`` (in order) and are added afterwards.
        self._flusher = ThreadPoolExecutor(1, thread_name_prefix="uvs-log-flush")
        self._flushing: Future | None = None
        self._pending: list[tuple[int, int, bytes, int]] = []
        self._target_key: bytes = b""
        self._target_pose: dict[str, Any] = {}
        self.closed = False

    def _add(self, topic: str, seq: int, ns: int, data: bytes) -> None:
        if self._flushing is not None:
            if not self._flushing.done():
                self._pending.append((self._channels[topic], ns, data, seq))
                return
            self._end_flush()
        self._writer.add_message(self._channels[topic], ns, data, ns, sequence=seq)

    def _json(self, topic: str, seq: int, ns: int, payload: dict[str, Any]) -> None:
        self._add(topic, seq, ns, _dumps(payload))

    def _image(self, topic: str, seq: int, ns: int, image: np.ndarray) -> None:
        self._add(topic, seq, ns, raw_image(image, ns))

    def _end_flush(self) -> None:
        """Wait for the chunk in flight (re-raising its error), then add what waited."""
        if self._flushing is None:
            return
        flushing, self._flushing = self._flushing, None
        try:
            flushing.result()
        finally:  # what waited is kept even when the chunk could not be written
            for channel, ns, data, seq in self._pending:
                self._writer.add_message(channel, ns, data, ns, sequence=seq)
            self._pending.clear()

    def _flush(self) -> None:
        self._end_flush()  # at most one chunk in flight
        self._flushing = self._flusher.submit(self._writer.flush)
        self._since_flush = 0

    def write_scene(self, landmarks: list[np.ndarray], target_image: np.ndarray | None,
                    target_points: list[np.ndarray] | None = None) -> None:
        """The landmarks (world polygons), target image and target image points, at time 0."""
        lines = [{"type": 1, "pose": _pose(np.eye(4)), "thickness": 2.0,
                  "scale_invariant": True,
                  "points": [{"x": p[0], "y": p[1], "z": p[2]} for p in lm.tolist()],
                  "color": {"r": 0.1, "g": 0.6, "b": 1.0, "a": 1.0}} for lm in landmarks]
        self._json("/landmarks", 0, 0, {"deletions": [], "entities": [{
            "timestamp": _stamp(0), "frame_id": "world", "id": "landmarks",
            "lifetime": _stamp(0), "frame_locked": False, "lines": lines}]})
        if target_image is not None:
            self._image("/camera/target_image", 0, 0, target_image)
        if target_points:
            self._json("/camera/target_points", 0, 0, {
                "timestamp": _stamp(0), "points": [p.tolist() for p in target_points]})

    def write(self, move: Move) -> None:
        """All topics of one move; every FLUSH_EVERY moves the chunk goes to disk."""
        seq, ns = move.move, move.move * SIM_STEP_NS
        ts = _stamp(ns)
        if move.image is not None:
            self._image("/camera/image", seq, ns, move.image)
        if move.cam2world is not None:
            p = _pose(move.cam2world)
            self._json("/camera/pose", seq, ns, {"timestamp": ts, "frame_id": "world",
                                                 "pose": p})
            self._json("/tf", seq, ns, {"timestamp": ts, "parent_frame_id": "world",
                                        "child_frame_id": "camera",
                                        "translation": p["position"],
                                        "rotation": p["orientation"]})
        if move.target2world is not None:
            key = move.target2world.tobytes()
            if key != self._target_key:  # the target moves only with moving targets
                self._target_key, self._target_pose = key, _pose(move.target2world)
            self._json("/camera/target_pose", seq, ns, {"timestamp": ts, "frame_id": "world",
                                                        "pose": self._target_pose})
        self._json("/servo/omega", seq, ns, {"timestamp": ts, "move": seq, "labels": self.labels,
                                             "omega": _floats(move.omega),
                                             "norm": move.omega_norm,
                                             "points": [np.asarray(p, float).tolist()
                                                        for p in move.points]})
        jac = move.jacobian
        upd = move.updated_column
        self._json("/servo/jacobian", seq, ns, {
            "timestamp": ts, "move": seq, "method": self.method,
            "rows": 0 if jac is None else jac.shape[0], "cols": 0 if jac is None else jac.shape[1],
            "data": _floats(jac), "axes": [self.names[a] for a in move.jacobian_axes],
            "updated_column": None if upd is None else ("all" if upd < 0 else self.names[upd])})
        self._json("/servo/command", seq, ns, {
            "timestamp": ts, "move": seq, "kind": move.kind, "command": _floats(move.command),
            "axes": list(self.names), "axis": None if move.axis is None else self.names[move.axis],
            "step_limit": _floats(move.step_limit), "note": move.note})
        if move.joints is not None:
            links = self.links(move.joints).tolist() if self.links else []
            target_links = self.links(move.target_joints).tolist() \
                if self.links and move.target_joints is not None else []
            self._json("/robot/joints", seq, ns, {
                "timestamp": ts, "move": seq, "names": list(self.joint_names),
                "position": _floats(move.joints), "target": _floats(move.target_joints),
                "links": links, "target_links": target_links, "clipped": move.robot_note})
            if move.robot_note:
                self.log("warning", f"move {seq}: {move.robot_note}", seq)
        self._since_flush += 1
        if self._since_flush >= FLUSH_EVERY:
            self._flush()

    def log(self, level: str, message: str, move: int = 0) -> None:
        """A foxglove.Log message at ``move``."""
        ns = move * SIM_STEP_NS
        self._json("/log", move, ns, {"timestamp": _stamp(ns), "level": LOG_LEVEL[level],
                                      "message": message, "name": "uvs", "file": "", "line": 0})

    def close(self, result: dict[str, str] | None = None, moves: int = 0) -> None:
        """Finish the file (result metadata, summary); the stream is closed even on an error."""
        if self.closed:
            return
        self.closed = True
        try:
            if result is not None:
                self.log("info" if result.get("status") == "converged" else "warning",
                         f"{result.get('status')}: {result.get('reason')}", moves)
            try:
                self._end_flush()
            finally:
                self._flusher.shutdown()
            if result is not None:
                self._writer.add_metadata("uvs.result", result)
            self._writer.finish()
        finally:
            self._stream.close()


class FieldLog:
    """A movement field (``uvs quiver --log``) recorded like a run: one message per grid pose
    on ``/field/sample`` (omega, estimated Jacobian, commanded movement, ground-truth pose),
    ``/camera/image`` for contour features, the spec attached, metadata ``uvs.field``."""

    def __init__(self, path: str | Path, spec_text: str, meta: dict[str, str]):
        self.path = Path(path)
        self._stream, self._writer, image_schema = _open(self.path, meta)
        schema = self._writer.register_schema("uvs.FieldSample", "jsonschema", json.dumps(
            _obj({"index": {"type": "array", "items": _INT}, "pose": _POSE, "omega": _ARR,
                  "jacobian": _ARR, "rows": _INT, "cols": _INT, "movement": _ARR})).encode())
        self._sample = self._writer.register_channel("/field/sample", "json", schema)
        self._image = self._writer.register_channel("/camera/image", "protobuf", image_schema)
        _add_meta_and_spec(self._writer, "uvs.field", meta, spec_text)
        self._seq = 0

    def write(self, index, cam2world: np.ndarray, omega: np.ndarray, jacobian: np.ndarray,
              movement: np.ndarray, image: np.ndarray | None = None) -> None:
        self._seq += 1
        ns = self._seq * SIM_STEP_NS
        payload = {"index": [int(i) for i in index], "pose": _pose(cam2world),
                   "omega": _floats(omega), "jacobian": _floats(jacobian),
                   "rows": int(jacobian.shape[0]), "cols": int(jacobian.shape[1]),
                   "movement": _floats(movement)}
        self._writer.add_message(self._sample, ns, _dumps(payload), ns,
                                 sequence=self._seq)
        if image is not None:
            self._writer.add_message(self._image, ns, raw_image(image, ns), ns,
                                     sequence=self._seq)

    def close(self) -> None:
        self._writer.finish()
        self._stream.close()


@dataclass
class FieldData:
    meta: dict[str, str]
    spec_text: str
    samples: list[dict[str, Any]]


def read_field(path: str | Path) -> FieldData | None:
    """The field recorded by :class:`FieldLog`, or None if ``path`` is a run log."""
    msgs, _truncated, atts, meta = _raw_records(Path(path))
    info = next((dict(m.metadata) for m in meta if m.name == "uvs.field"), None)
    if info is None:
        return None
    spec_text = next((a.data.decode("utf-8") for a in atts if a.name == "spec.yaml"), "")
    samples = []
    for _schema, channel, message in msgs:
        if channel.topic == "/field/sample":
            d = json.loads(message.data)
            d["cam2world"] = _matrix(d["pose"])
            samples.append(d)
    return FieldData(info, spec_text, samples)


# -- reading ------------------------------------------------------------------------------
@dataclass
class LogData:
    """Everything replay needs, rebuilt from a log: moves as the same :class:`Move` records."""

    moves: list[Move] = field(default_factory=list)
    run: dict[str, str] = field(default_factory=dict)
    result: dict[str, str] = field(default_factory=dict)
    spec_text: str = ""
    labels: list[str] = field(default_factory=list)
    actuator_names: list[str] = field(default_factory=list)
    method: str = ""
    landmarks: list[np.ndarray] = field(default_factory=list)
    target_image: np.ndarray | None = None
    truncated: bool = False
    counts: dict[str, int] = field(default_factory=dict)
    logs: list[str] = field(default_factory=list)
    target_points: list[np.ndarray] = field(default_factory=list)
    links: dict[int, np.ndarray] = field(default_factory=dict)  # move -> (L, 3) link origins
    joint_names: list[str] = field(default_factory=list)
    target_links: np.ndarray | None = None


class NotMcap(UvsError):
    """The file is not an MCAP file."""


MAGIC = b"\x89MCAP0\r\n"


def _raw_records(path: Path) -> tuple[list[Any], bool, list[Any], list[Any]]:
    """(messages as (schema, channel, message)), truncated?, attachments, metadata."""
    with open(path, "rb") as fh:
        if fh.read(len(MAGIC)) != MAGIC:
            raise NotMcap(f"{path}: not an MCAP file")
    try:
        with open(path, "rb") as fh:
            reader = make_reader(fh)
            msgs = list(reader.iter_messages(log_time_order=True))
            atts = list(reader.iter_attachments())
            meta = list(reader.iter_metadata())
        return msgs, False, atts, meta
    except Exception:  # noqa: BLE001 - no usable summary/footer: stream what survived
        pass
    msgs, atts, meta = [], [], []
    with open(path, "rb") as fh:
        data = fh.read()
    reader = NonSeekingReader(io.BytesIO(data), validate_crcs=False)
    try:
        for item in reader.iter_messages(log_time_order=False):  # unordered: it streams
            msgs.append(item)
    except (McapError, EOFError, ValueError, KeyError, Exception):  # noqa: BLE001
        pass
    # attachments and metadata sit before the first chunk: a second streaming pass finds them
    from mcap.records import Attachment, Metadata
    from mcap.stream_reader import StreamReader

    try:
        for rec in StreamReader(io.BytesIO(data), skip_magic=False,
                                emit_chunks=True).records:
            if isinstance(rec, Attachment):
                atts.append(rec)
            elif isinstance(rec, Metadata):
                meta.append(rec)
    except Exception:  # noqa: BLE001
        pass
    msgs.sort(key=lambda item: item[2].log_time)
    return msgs, True, atts, meta


def read_log(path: str | Path) -> LogData:
    """Read a run log; a truncated file (killed run) gives what its complete chunks hold."""
    path = Path(path)
    msgs, truncated, atts, meta = _raw_records(path)
    out = LogData(truncated=truncated)
    for m in meta:
        if m.name == "uvs.run":
            out.run = dict(m.metadata)
        elif m.name == "uvs.result":
            out.result = dict(m.metadata)
    for a in atts:
        if a.name == "spec.yaml":
            out.spec_text = a.data.decode("utf-8")
    per_move: dict[int, dict[str, Any]] = {}
    for _schema, channel, message in msgs:
        topic = channel.topic
        out.counts[topic] = out.counts.get(topic, 0) + 1
        if channel.message_encoding == "protobuf":
            img = RawImage()
            img.ParseFromString(message.data)
            arr = np.frombuffer(img.data, np.uint8).reshape(img.height, img.width).copy()
            if topic == "/camera/target_image":
                out.target_image = arr
            else:
                per_move.setdefault(message.sequence, {})["image"] = arr
            continue
        payload = json.loads(message.data)
        if topic == "/camera/target_points":
            out.target_points = [np.array(p) for p in payload["points"]]
        elif topic == "/landmarks":
            for ent in payload["entities"]:
                out.landmarks += [np.array([[p["x"], p["y"], p["z"]] for p in line["points"]])
                                  for line in ent["lines"]]
        elif topic == "/log":
            out.logs.append(payload["message"])
        elif topic in ("/camera/pose", "/camera/target_pose", "/servo/omega",
                       "/servo/jacobian", "/servo/command", "/robot/joints"):
            per_move.setdefault(message.sequence, {})[topic] = payload
    for seq in sorted(per_move):
        rec = per_move[seq]
        if "/servo/command" not in rec or "/servo/omega" not in rec:
            continue
        cmd, om = rec["/servo/command"], rec["/servo/omega"]
        jac_msg = rec.get("/servo/jacobian", {})
        names = cmd["axes"]
        out.actuator_names = names
        out.labels = om["labels"]
        out.method = jac_msg.get("method", out.method)
        jac = None
        if jac_msg.get("rows"):
            jac = np.array(jac_msg["data"]).reshape(jac_msg["rows"], jac_msg["cols"])
        upd = jac_msg.get("updated_column")
        out.moves.append(Move(
            move=seq, kind=cmd["kind"], command=np.array(cmd["command"]),
            omega=np.array(om["omega"], float), step_limit=np.array(cmd["step_limit"]),
            axis=None if cmd["axis"] is None else names.index(cmd["axis"]), jacobian=jac,
            jacobian_axes=tuple(names.index(a) for a in jac_msg.get("axes", [])),
            updated_column=None if upd is None else (-1 if upd == "all" else names.index(upd)),
            note=cmd.get("note", ""),
            cam2world=_matrix(rec["/camera/pose"]["pose"]) if "/camera/pose" in rec else None,
            target2world=(_matrix(rec["/camera/target_pose"]["pose"])
                          if "/camera/target_pose" in rec else None),
            image=rec.get("image"),
            points=tuple(np.array(p) for p in om.get("points", [])),
            joints=np.array(rec["/robot/joints"]["position"]) if "/robot/joints" in rec
            else None,
            target_joints=np.array(rec["/robot/joints"]["target"]) if "/robot/joints" in rec
            else None,
            robot_note=rec.get("/robot/joints", {}).get("clipped", "")))
        if "/robot/joints" in rec:
            out.links[seq] = np.array(rec["/robot/joints"]["links"])
            tl = rec["/robot/joints"].get("target_links")
            if tl:
                out.target_links = np.array(tl)
            out.joint_names = rec["/robot/joints"]["names"]
    return out


def repair(src: str | Path, dst: str | Path) -> int:
    """Write a complete, indexed copy of whatever ``src`` holds; returns the message count."""
    msgs, _trunc, atts, meta = _raw_records(Path(src))
    with open(dst, "wb") as fh:
        writer = Writer(fh, compression=CompressionType.ZSTD)
        writer.start(profile="", library="uvs repair")
        schemas: dict[int, int] = {}
        channels: dict[int, int] = {}
        for schema, channel, message in msgs:
            if schema is not None and schema.id not in schemas:
                schemas[schema.id] = writer.register_schema(schema.name, schema.encoding,
                                                            schema.data)
            if channel.id not in channels:
                channels[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding,
                    schemas.get(channel.schema_id, 0), dict(channel.metadata))
            writer.add_message(channels[channel.id], message.log_time, message.data,
                               message.publish_time, sequence=message.sequence)
        for a in atts:
            writer.add_attachment(a.create_time, a.log_time, a.name, a.media_type, a.data)
        for m in meta:
            writer.add_metadata(m.name, dict(m.metadata))
        writer.finish()
    return len(msgs)


def utc_stamp() -> str:
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
