"""Reading run and field logs back into the records they were written from; a truncated log
(a killed run) is streamed for what its complete chunks hold."""

from __future__ import annotations

import io
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from mcap.exceptions import McapError
from mcap.reader import NonSeekingReader, make_reader

from uvs.errors import UvsError
from uvs.log.schemas import pose_matrix
from uvs.records import Move


@dataclass
class FieldData:
    meta: dict[str, str]
    spec_text: str
    samples: list[dict[str, Any]]


def read_field(path: str | Path) -> FieldData | None:
    """The field recorded by :class:`FieldLog`, or None if ``path`` is a run log."""
    msgs, _truncated, atts, meta = raw_records(Path(path))
    info = next((dict(m.metadata) for m in meta if m.name == "uvs.field"), None)
    if info is None:
        return None
    spec_text = next((a.data.decode("utf-8") for a in atts if a.name == "spec.yaml"), "")
    samples = []
    for _schema, channel, message in msgs:
        if channel.topic == "/field/sample":
            d = json.loads(message.data)
            d["cam2world"] = pose_matrix(d["pose"])
            samples.append(d)
    return FieldData(info, spec_text, samples)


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


def raw_records(path: Path) -> tuple[list[Any], bool, list[Any], list[Any]]:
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
    msgs, truncated, atts, meta = raw_records(path)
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
            cam2world=pose_matrix(rec["/camera/pose"]["pose"]) if "/camera/pose" in rec else None,
            target2world=(pose_matrix(rec["/camera/target_pose"]["pose"])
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
