"""Writing run and field logs: what each topic of a move carries, through the chunked MCAP
file of :mod:`uvs.log.mcap_file` (its chunks compressed and written on a background thread)."""

from __future__ import annotations

import functools
import json
import time
from pathlib import Path
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate
from mcap_protobuf.schema import build_file_descriptor_set

from uvs.log.mcap_file import McapFile
from uvs.log.schemas import (
    ARR,
    FLUSH_EVERY,
    IMAGE_TOPICS,
    INT,
    LOG_LEVEL,
    POSE,
    SCENE_TOPIC,
    SCHEMAS,
    SIM_STEP_NS,
    TOPICS,
    encode_json,
    floats,
    image_annotations,
    obj,
    pose_payload,
    raw_image,
    raw_image_parts,
    scene_update,
    stamp,
)
from uvs.records import Move


@functools.cache
def _descriptors(message_type) -> bytes:
    """The serialised file descriptor set of a Foxglove protobuf message, built once a process
    (3 of them cost 0.2 ms, a tenth of a short run's log)."""
    return build_file_descriptor_set(message_type).SerializeToString()


@functools.cache
def _schema_texts() -> dict[str, bytes]:
    """The JSON schemas of the run log's topics as bytes, dumped once a process."""
    return {name: json.dumps(schema).encode() for name, schema in SCHEMAS.items()}


def _open(path: Path, meta: dict[str, str],
          chunk_size: int = 1024 * 1024) -> tuple[Any, McapFile, int]:
    """The file, a started MCAP writer and the id of the foxglove.RawImage schema.
    ``chunk_size`` is a ceiling: a run log cuts its chunks by explicit flushes.
    """
    path.parent.mkdir(parents=True, exist_ok=True)
    stream = open(path, "wb")  # noqa: SIM115 - closed by the log's close()
    writer = McapFile(stream, chunk_size=chunk_size)
    writer.start(profile="", library=f"uvs {meta.get('uvs_version', '')}")
    image_schema = writer.register_schema("foxglove.RawImage", "protobuf", _descriptors(RawImage))
    return stream, writer, image_schema


def _add_meta_and_spec(writer: McapFile, name: str, meta: dict[str, str], spec_text: str) -> None:
    writer.add_metadata(name, meta)
    writer.add_attachment(0, 0, "spec.yaml", "application/yaml", spec_text.encode("utf-8"))


class RunLog:
    """Writes one run to an MCAP file; call :meth:`close` at the end (also after an error)."""

    def __init__(self, path: str | Path, spec_text: str, run_meta: dict[str, str],
                 method: str, actuator_names: tuple[str, ...], omega_labels: list[str],
                 joint_names: tuple[str, ...] = (), links=None, live=None,
                 annotate: bool = True, joint_limits: np.ndarray | None = None):
        self.path = Path(path)
        self.annotate = annotate  # /camera/annotations with every camera image
        self.live = live  # a uvs.log.live.LiveServer: every message goes there too, same bytes
        self._stream, self._writer, image_schema = _open(self.path, run_meta, 8 * 1024 * 1024)
        self.method, self.names, self.labels = method, actuator_names, omega_labels
        # joint names and a function joints -> (L, 3) link origins, for robots with joints
        self.joint_names, self.links = joint_names, links
        self._target_figure: tuple[bytes, list] | None = None  # the target's links, once
        self.joint_limits = None if joint_limits is None else \
            [[v if np.isfinite(v) else None for v in row]
             for row in np.asarray(joint_limits).tolist()]
        self._channels: dict[str, int] = {}
        texts = _schema_texts()
        schema_ids = {name: self._writer.register_schema(name, "jsonschema", text)
                      for name, text in texts.items()}
        for topic, schema in TOPICS.items():
            self._channels[topic] = self._writer.register_channel(topic, "json",
                                                                  schema_ids[schema])
            self._advertise(topic, "json", schema, "jsonschema", texts[schema])
        image_fds = _descriptors(RawImage)
        for topic in IMAGE_TOPICS:
            self._channels[topic] = self._writer.register_channel(topic, "protobuf",
                                                                  image_schema)
            self._advertise(topic, "protobuf", "foxglove.RawImage", "protobuf", image_fds)
        scene_fds = _descriptors(SceneUpdate)
        scene_schema = self._writer.register_schema("foxglove.SceneUpdate", "protobuf",
                                                    scene_fds)
        self._channels[SCENE_TOPIC] = self._writer.register_channel(SCENE_TOPIC, "protobuf",
                                                                    scene_schema)
        self._advertise(SCENE_TOPIC, "protobuf", "foxglove.SceneUpdate", "protobuf", scene_fds)
        _add_meta_and_spec(self._writer, "uvs.run", run_meta, spec_text)
        self._since_flush = 0
        self._time_ns: int | None = None  # the last move's, where moves carry their time
        self._target_key: bytes = b""
        self._target_points: list[np.ndarray] = []
        self._target_outlines: list[np.ndarray] = []
        self._target_pose: dict[str, Any] = {}
        self.closed = False

    def _advertise(self, topic: str, encoding: str, name: str, schema_encoding: str,
                   data: bytes) -> None:
        if self.live is not None:
            self.live.advertise(topic, encoding, name, schema_encoding, data)

    def _add(self, topic: str, seq: int, ns: int, data: bytes | tuple) -> None:
        """``data``: the payload, or a tuple of the buffers that make it up."""
        if self.live is not None:
            self.live.log(topic, b"".join(data) if isinstance(data, tuple) else data, ns)
        self._writer.add_message(self._channels[topic], ns, data, ns, sequence=seq)

    def _json(self, topic: str, seq: int, ns: int, payload: dict[str, Any]) -> None:
        self._add(topic, seq, ns, encode_json(payload))

    def _image(self, topic: str, seq: int, ns: int, image: np.ndarray) -> None:
        self._add(topic, seq, ns, raw_image_parts(image, ns))

    def _flush(self) -> None:
        """The moves so far to the file as one chunk, compressed and written on the writer's
        thread while the next moves run (zstd releases the GIL)."""
        self._writer.flush()
        self._since_flush = 0

    def write_scene(self, landmarks: list[np.ndarray], target_image: np.ndarray | None,
                    target_points: list[np.ndarray] | None = None,
                    target_outlines: list[np.ndarray] | None = None) -> None:
        """The landmarks (world polygons), target image and target image points, at time 0;
        the target view's points or region outlines are drawn over every camera image."""
        self._add(SCENE_TOPIC, 0, 0, scene_update(landmarks))
        self._target_points = list(target_points or [])
        self._target_outlines = list(target_outlines or [])
        if target_image is not None:
            self._image("/camera/target_image", 0, 0, target_image)
        if target_points:
            self._json("/camera/target_points", 0, 0, {
                "timestamp": stamp(0), "points": [p.tolist() for p in target_points]})

    def attach(self, name: str, media_type: str, data: bytes) -> None:
        """A file beside the spec (a rig run's label image, ``target_labels.png``)."""
        self._writer.add_attachment(0, 0, name, media_type, data)

    def _target_links(self, target_joints: np.ndarray | None) -> list:
        """The target configuration's stick figure, computed once per target (it is the same
        on every move of a run)."""
        if not self.links or target_joints is None:
            return []
        key = np.asarray(target_joints, float).tobytes()
        if self._target_figure is None or self._target_figure[0] != key:
            self._target_figure = (key, self.links(target_joints).tolist())
        return self._target_figure[1]

    def write(self, move: Move) -> None:
        """All topics of one move; every FLUSH_EVERY moves the chunk goes to disk."""
        seq = move.move
        ns = move.move * SIM_STEP_NS if move.time is None else int(round(move.time * 1e9))
        self._time_ns = None if move.time is None else ns
        ts = stamp(ns)
        if move.image is not None:
            self._image("/camera/image", seq, ns, move.image)
            if self.annotate:
                self._json("/camera/annotations", seq, ns, image_annotations(
                    ns, list(move.points), self._target_points, list(move.outlines),
                    self._target_outlines, move.fixation))
        if move.cam2world is not None:
            p = pose_payload(move.cam2world)
            self._json("/camera/pose", seq, ns, {"timestamp": ts, "frame_id": "world",
                                                 "pose": p})
            self._json("/tf", seq, ns, {"timestamp": ts, "parent_frame_id": "world",
                                        "child_frame_id": "camera",
                                        "translation": p["position"],
                                        "rotation": p["orientation"]})
        if move.target2world is not None:
            key = move.target2world.tobytes()
            if key != self._target_key:  # the target moves only with moving targets
                self._target_key, self._target_pose = key, pose_payload(move.target2world)
            self._json("/camera/target_pose", seq, ns, {"timestamp": ts, "frame_id": "world",
                                                        "pose": self._target_pose})
        omega = {"timestamp": ts, "move": seq, "labels": self.labels,
                 "omega": floats(move.omega), "norm": move.omega_norm,
                 "points": [np.asarray(p, float).tolist() for p in move.points]}
        if move.features_note:  # with a scene: the thresholds the tracker chose
            omega["features"] = move.features_note
        if move.frames > 1:  # a precise measurement: the mean of this many frames at rest
            omega["frames"] = move.frames
        self._json("/servo/omega", seq, ns, omega)
        jac = move.jacobian
        upd = move.updated_column
        self._json("/servo/jacobian", seq, ns, {
            "timestamp": ts, "move": seq, "method": self.method,
            "rows": 0 if jac is None else jac.shape[0], "cols": 0 if jac is None else jac.shape[1],
            "data": floats(jac), "axes": [self.names[a] for a in move.jacobian_axes],
            "updated_column": None if upd is None else ("all" if upd < 0 else self.names[upd])})
        self._json("/servo/command", seq, ns, {
            "timestamp": ts, "move": seq, "kind": move.kind, "command": floats(move.command),
            "axes": list(self.names), "axis": None if move.axis is None else self.names[move.axis],
            "step_limit": floats(move.step_limit), "note": move.note})
        if move.joints is not None:
            links = self.links(move.joints).tolist() if self.links else []
            target_links = self._target_links(move.target_joints)
            joints = {
                "timestamp": ts, "move": seq, "names": list(self.joint_names),
                "position": floats(move.joints), "target": floats(move.target_joints),
                "links": links, "target_links": target_links, "clipped": move.robot_note}
            if self.joint_limits is not None:
                joints["limits"] = self.joint_limits
            if move.end2world is not None and move.target_end2world is not None:
                joints["end_pose"] = pose_payload(move.end2world)
                joints["target_end_pose"] = pose_payload(move.target_end2world)
            self._json("/robot/joints", seq, ns, joints)
            if move.robot_note:
                self.log("warning", f"move {seq}: {move.robot_note}", seq, ns)
        self._since_flush += 1
        if self._since_flush >= FLUSH_EVERY:
            self._flush()

    def log(self, level: str, message: str, move: int = 0, ns: int | None = None) -> None:
        """A foxglove.Log message at ``move`` (at ``ns``, the move's simulated time, where it
        is not the look-then-move 0.1 s a move)."""
        ns = move * SIM_STEP_NS if ns is None else ns
        self._json("/log", move, ns, {"timestamp": stamp(ns), "level": LOG_LEVEL[level],
                                      "message": message, "name": "uvs", "file": "", "line": 0})

    def close(self, result: dict[str, str] | None = None, moves: int = 0) -> None:
        """Finish the file (result metadata, summary); the stream is closed even on an error."""
        if self.closed:
            return
        self.closed = True
        try:
            try:
                if result is not None:
                    self.log("info" if result.get("status") == "converged" else "warning",
                             f"{result.get('status')}: {result.get('reason')}", moves,
                             self._time_ns)
                    self._writer.add_metadata("uvs.result", result)
            finally:  # also after an error of an earlier chunk's write: it is written again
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
            obj({"index": {"type": "array", "items": INT}, "pose": POSE, "omega": ARR,
                  "jacobian": ARR, "rows": INT, "cols": INT, "movement": ARR})).encode())
        self._sample = self._writer.register_channel("/field/sample", "json", schema)
        self._image = self._writer.register_channel("/camera/image", "protobuf", image_schema)
        _add_meta_and_spec(self._writer, "uvs.field", meta, spec_text)
        self._seq = 0

    def write(self, index, cam2world: np.ndarray, omega: np.ndarray, jacobian: np.ndarray,
              movement: np.ndarray, image: np.ndarray | None = None) -> None:
        self._seq += 1
        ns = self._seq * SIM_STEP_NS
        payload = {"index": [int(i) for i in index], "pose": pose_payload(cam2world),
                   "omega": floats(omega), "jacobian": floats(jacobian),
                   "rows": int(jacobian.shape[0]), "cols": int(jacobian.shape[1]),
                   "movement": floats(movement)}
        self._writer.add_message(self._sample, ns, encode_json(payload), ns,
                                 sequence=self._seq)
        if image is not None:
            self._writer.add_message(self._image, ns, raw_image(image, ns), ns,
                                     sequence=self._seq)

    def close(self) -> None:
        try:
            self._writer.finish()
        finally:
            self._stream.close()


def utc_stamp() -> str:
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
