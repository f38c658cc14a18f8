"""Reading run and field logs back into the records they were written from; a truncated log
(a killed run) is streamed for what its complete chunks hold."""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
from google.protobuf.message import DecodeError

from uvs.errors import UvsError
from uvs.log.scan import Scan, scan
from uvs.log.schemas import LINE_LOOP, SCENE_TOPIC, TARGET, pose_matrix, scene_polygons
from uvs.records import Move


@dataclass
class FieldData:
    meta: dict[str, str]
    spec_text: str
    samples: list[dict[str, Any]]
    state: str = "complete"  # complete, truncated or corrupt
    problems: list[str] = field(default_factory=list)


def read_field(path: str | Path) -> FieldData | None:
    """The field recorded by :class:`FieldLog`, or None if ``path`` is a run log."""
    if log_kind(path) != "field":
        return None
    samples: list[dict[str, Any]] = []
    bad = 0

    def take(channel: Any, message: Any) -> None:
        nonlocal bad
        if channel.topic != "/field/sample":
            return
        try:
            d = json.loads(message.data)
            d["cam2world"] = pose_matrix(d["pose"])
            samples.append(d)
        except (ValueError, KeyError, TypeError, IndexError):
            bad += 1

    found = scan(path, take)
    state, problems = _state_note(found, bad)
    info = found.metadata.get("uvs.field", {})
    spec_text = _text(found)
    return FieldData(info, spec_text, samples, state, problems)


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
    truncated: bool = False  # cut short (a killed run); see state
    state: str = "complete"  # complete, truncated or corrupt
    problems: list[str] = field(default_factory=list)  # the damage a corrupt log showed
    start_image: np.ndarray | None = None  # the first and last recorded camera images (kept
    final_image: np.ndarray | None = None  # even when the moves' images are not)
    counts: dict[str, int] = field(default_factory=dict)
    logs: list[str] = field(default_factory=list)
    target_points: list[np.ndarray] = field(default_factory=list)
    links: dict[int, np.ndarray] = field(default_factory=dict)  # move -> (L, 3) link origins
    joint_names: list[str] = field(default_factory=list)
    joint_limits: np.ndarray | None = None  # (n, 2) low and high (inf: none)
    target_links: np.ndarray | None = None
    # the target view's region outlines, as /camera/annotations draws them (contour logs)
    target_outlines: list[np.ndarray] = field(default_factory=list)
    # a rig run's label image of the target view (0 nothing, k landmark k)
    target_labels: np.ndarray | None = None


class NotUvsLog(UvsError):
    """A valid MCAP file that uvs did not write."""


def log_kind(path: str | Path) -> str:
    """``run`` or ``field``, from what a uvs log writes before its first chunk; raises
    :class:`NotMcap` or :class:`NotUvsLog`."""
    found = scan(path, stop_at_first_chunk=True)
    if not found.header:
        raise NotUvsLog(f"{path}: starts with the MCAP magic but its records cannot be read ("
                        f"{'; '.join(found.problems) or 'no header'}): not a usable log")
    if "uvs.field" in found.metadata:
        return "field"
    if "uvs.run" in found.metadata or (found.library.startswith("uvs") and not found.metadata):
        return "run"
    names = ", ".join(sorted(found.metadata)) or "none"
    raise NotUvsLog(f"{path}: a valid MCAP file but not a uvs log (written by "
                    f"{found.library or 'an unnamed library'!r}; metadata: {names}; a uvs log "
                    f"has uvs.run or uvs.field)")


def _text(found: Scan) -> str:
    att = found.attachments.get("spec.yaml")
    return "" if att is None else att.data.decode("utf-8", "replace")


def _labels(found: Scan) -> np.ndarray | None:
    att = found.attachments.get("target_labels.png")
    if att is None:
        return None
    import cv2

    return cv2.imdecode(np.frombuffer(att.data, np.uint8), cv2.IMREAD_UNCHANGED)


def _state_note(found: Scan, undecodable: int) -> tuple[str, list[str]]:
    problems = list(found.problems)
    if undecodable:
        problems.append(f"{undecodable} message(s) could not be decoded")
    state = found.state if not undecodable or found.state == "corrupt" else "corrupt"
    return state, problems


def read_log(path: str | Path, keep_images: bool = True,
             on_move: Callable[[Move, LogData], None] | None = None) -> LogData:
    """Read a run log in one streaming pass; a truncated file (killed run) or a corrupt one
    gives what its intact chunks hold, with ``state`` and ``problems`` saying which.

    ``keep_images=False`` drops each move's image once ``on_move`` has seen it, so memory stays
    bounded however long the run (``start_image`` and ``final_image`` are kept).
    """
    path = Path(path)
    out = LogData()
    builder = _Moves(out, keep_images, on_move)
    found = Scan()

    def take(channel: Any, message: Any) -> None:
        if not out.run and not out.spec_text:  # written before the first chunk
            out.run = found.metadata.get("uvs.run", {})
            out.spec_text = _text(found)
            out.target_labels = _labels(found)
        try:
            builder.add(channel, message)
        except (ValueError, KeyError, TypeError, IndexError, AttributeError, DecodeError):
            builder.undecodable += 1

    if log_kind(path) != "run":
        raise NotUvsLog(f"{path}: a uvs field log (uvs quiver --log), not a run log")
    scan(path, take, into=found)
    builder.finish()
    out.run = found.metadata.get("uvs.run", {})
    out.result = found.metadata.get("uvs.result", {})
    out.spec_text = _text(found)
    out.target_labels = _labels(found)
    out.state, out.problems = _state_note(found, builder.undecodable)
    out.truncated = out.state == "truncated"
    return out


def _outlines(payload: dict[str, Any]) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """The measured and the target region outlines of a ``/camera/annotations`` message, in
    uvs pixel positions (its closed polygons, told apart by their colours)."""
    measured: list[np.ndarray] = []
    target: list[np.ndarray] = []
    for shape in payload.get("points", []):
        if shape.get("type") != LINE_LOOP:
            continue
        xy = np.array([[p["x"] - 0.5, p["y"] - 0.5] for p in shape["points"]], float)
        (target if shape.get("outline_color") == TARGET else measured).append(xy)
    return measured, target


class _Moves:
    """Assembles each move's messages into a :class:`Move` as soon as the next move starts
    (a uvs log is written in move order)."""

    def __init__(self, out: LogData, keep_images: bool,
                 on_move: Callable[[Move, LogData], None] | None):
        self.out, self.keep_images, self.on_move = out, keep_images, on_move
        self.pending: dict[int, dict[str, Any]] = {}
        self.undecodable = 0

    def add(self, channel: Any, message: Any) -> None:
        out, topic = self.out, channel.topic
        out.counts[topic] = out.counts.get(topic, 0) + 1
        if topic == SCENE_TOPIC and channel.message_encoding == "protobuf":
            out.landmarks += scene_polygons(message.data)
            return
        if channel.message_encoding == "protobuf":
            img = RawImage()
            img.ParseFromString(message.data)
            arr = np.frombuffer(img.data, np.uint8).reshape(img.height, img.width).copy()
            if topic == "/camera/target_image":
                out.target_image = arr
            else:
                self._at(message.sequence)["image"] = arr
            return
        payload = json.loads(message.data)
        if topic == SCENE_TOPIC:  # earlier logs wrote the scene as JSON
            for ent in payload["entities"]:
                out.landmarks += [np.array([[p["x"], p["y"], p["z"]] for p in line["points"]],
                                           float) for line in ent["lines"]]
        elif topic == "/camera/target_points":
            out.target_points = [np.array(p, float) for p in payload["points"]]
        elif topic == "/log":
            out.logs.append(str(payload["message"]))
        elif topic == "/camera/annotations":
            measured, target = _outlines(payload)
            if target and not out.target_outlines:
                out.target_outlines = target
            self._at(message.sequence)["outlines"] = measured
        elif topic in ("/camera/pose", "/camera/target_pose", "/servo/omega",
                       "/servo/jacobian", "/servo/command", "/robot/joints"):
            self._at(message.sequence)[topic] = payload
            if topic == "/servo/command":  # the move's simulated time
                self._at(message.sequence)["time"] = message.log_time / 1e9

    def _at(self, seq: int) -> dict[str, Any]:
        if seq not in self.pending:
            for done in sorted(s for s in self.pending if s < seq):
                self._emit(done)
        return self.pending.setdefault(seq, {})

    def finish(self) -> None:
        for seq in sorted(self.pending):
            self._emit(seq)

    def _emit(self, seq: int) -> None:
        rec = self.pending.pop(seq)
        try:
            move = self._move(seq, rec)
        except (ValueError, KeyError, TypeError, IndexError, AttributeError):
            self.undecodable += 1
            return
        if move is None:
            return
        out = self.out
        if move.image is not None:
            if out.start_image is None:
                out.start_image = move.image
            out.final_image = move.image
        if self.on_move is not None:
            self.on_move(move, out)
        if not self.keep_images and move.image is not None:
            move = dataclasses.replace(move, image=None)
        out.moves.append(move)

    def _move(self, seq: int, rec: dict[str, Any]) -> Move | None:
        out = self.out
        if "/servo/command" not in rec or "/servo/omega" not in rec:
            return None
        cmd, om = rec["/servo/command"], rec["/servo/omega"]
        jac_msg = rec.get("/servo/jacobian", {})
        names = cmd["axes"]
        out.actuator_names = names
        out.labels = om["labels"]
        out.method = jac_msg.get("method", out.method)
        jac = None
        if jac_msg.get("rows"):
            jac = np.array(jac_msg["data"], float).reshape(jac_msg["rows"], jac_msg["cols"])
        upd = jac_msg.get("updated_column")
        omega = np.array([np.nan if v is None else v for v in om["omega"]], float)
        move = Move(
            move=seq, kind=cmd["kind"], command=np.array(cmd["command"], float),
            omega=omega, step_limit=np.array(cmd["step_limit"], float),
            axis=None if cmd["axis"] is None else names.index(cmd["axis"]), jacobian=jac,
            jacobian_axes=tuple(names.index(a) for a in jac_msg.get("axes", [])),
            updated_column=None if upd is None else (-1 if upd == "all" else names.index(upd)),
            note=cmd.get("note", ""),
            cam2world=pose_matrix(rec["/camera/pose"]["pose"]) if "/camera/pose" in rec else None,
            target2world=(pose_matrix(rec["/camera/target_pose"]["pose"])
                          if "/camera/target_pose" in rec else None),
            image=rec.get("image"),
            points=tuple(np.array(p, float) for p in om.get("points", [])),
            outlines=tuple(rec.get("outlines", ())),
            joints=np.array(rec["/robot/joints"]["position"], float) if "/robot/joints" in rec
            else None,
            target_joints=np.array(rec["/robot/joints"]["target"], float)
            if "/robot/joints" in rec else None,
            robot_note=rec.get("/robot/joints", {}).get("clipped", ""),
            features_note=om.get("features", ""),
            time=rec.get("time"))
        if "/robot/joints" in rec:
            out.links[seq] = np.array(rec["/robot/joints"]["links"], float)
            tl = rec["/robot/joints"].get("target_links")
            if tl:
                out.target_links = np.array(tl, float)
            out.joint_names = rec["/robot/joints"]["names"]
            lim = rec["/robot/joints"].get("limits")
            if lim:
                arr = np.array([[np.nan if v is None else v for v in row] for row in lim], float)
                arr[:, 0] = np.where(np.isnan(arr[:, 0]), -np.inf, arr[:, 0])
                arr[:, 1] = np.where(np.isnan(arr[:, 1]), np.inf, arr[:, 1])
                out.joint_limits = arr
            end = rec["/robot/joints"].get("end_pose")
            if end is not None:
                move = dataclasses.replace(
                    move, end2world=pose_matrix(end),
                    target_end2world=pose_matrix(rec["/robot/joints"]["target_end_pose"]))
        return move
