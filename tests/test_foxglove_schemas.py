"""Every message on every Foxglove-typed topic of a log validates against Foxglove's published
schemas: JSON ones with ajv against @foxglove/schemas (skipped, with its reason, where node or
the package is absent; `make node-mcap` installs it), protobuf ones by parsing with the
published protobuf message."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest
from mcap.reader import make_reader

from uvs.runs.session import logged_run
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]


def _foxglove_messages(path: Path) -> tuple[list[dict], int]:
    """(JSON messages on foxglove.* schemas as validator input, protobuf messages parsed)."""
    from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
    from foxglove_schemas_protobuf.SceneUpdate_pb2 import SceneUpdate

    lines, parsed = [], 0
    with open(path, "rb") as fh:
        for schema, channel, message in make_reader(fh).iter_messages():
            if schema is None or not schema.name.startswith("foxglove."):
                continue
            if channel.message_encoding == "protobuf":
                if schema.name == "foxglove.SceneUpdate":
                    update = SceneUpdate()
                    update.ParseFromString(message.data)
                    assert update.entities[0].lines and update.entities[0].frame_id == "world"
                else:
                    assert schema.name == "foxglove.RawImage"
                    img = RawImage()
                    img.ParseFromString(message.data)
                    assert img.width * img.height == len(img.data) and img.encoding == "mono8"
                    assert img.step == img.width
                parsed += 1
                continue
            lines.append({"schema": schema.name, "topic": channel.topic,
                          "data": json.loads(message.data)})
    return lines, parsed


@pytest.mark.parametrize("name", ["fig3a", "fig3a-contours", "fig4"])
def test_every_foxglove_message_validates(tmp_path, name):
    node = shutil.which("node")
    if node is None:
        pytest.skip("node is not on this machine")
    if not (ROOT / ".node/node_modules/@foxglove/schemas").exists():
        pytest.skip("@foxglove/schemas is not installed: run `make node-mcap`")
    spec, text = load_spec(ROOT / "experiments" / f"{name}.yaml")
    spec = spec.model_copy(update={"servo": spec.servo.model_copy(update={"max_moves": 25})})
    path = tmp_path / f"{name}.mcap"
    logged_run(spec, text, path)
    lines, parsed = _foxglove_messages(path)
    assert parsed > 0 and {x["schema"] for x in lines} >= {
        "foxglove.PoseInFrame", "foxglove.FrameTransform", "foxglove.Log",
        "foxglove.ImageAnnotations"}
    drawn = [x["data"] for x in lines if x["topic"] == "/camera/annotations"]
    assert len(drawn) == parsed - 2  # one with every camera image (not the target or scene)
    assert all(d["points"] for d in drawn)  # the target view's features on every image
    # and what was measured, with a label per landmark, on every image that was measured
    # (fig4 loses its landmark at one move, which is undone)
    assert sum(bool(d["texts"]) for d in drawn) >= len(drawn) - 1, name
    out = subprocess.run([node, str(ROOT / "tools/foxglove_validate.js")],
                         input="\n".join(json.dumps(x) for x in lines), capture_output=True,
                         text=True, timeout=120)
    report = json.loads(out.stdout) if out.stdout else {"failures": out.stderr}
    assert out.returncode == 0, report["failures"]
    assert report["checked"] == len(lines)


def _leaves(node) -> list:
    """Every panel in a Foxglove layout tree."""
    if isinstance(node, str):
        return [node]
    return _leaves(node["first"]) + _leaves(node["second"])


def _path_value(payload, path: str):
    """Resolve a Foxglove message path tail such as ``omega[3]`` or ``norm`` in a payload."""
    import re

    for part in path.split("."):
        m = re.fullmatch(r"([A-Za-z_]+)((?:\[\d+\])*)", part)
        assert m, part
        payload = payload[m.group(1)]
        for index in re.findall(r"\[(\d+)\]", m.group(2)):
            payload = payload[int(index)]
    return payload


def test_layout_refers_to_what_a_log_holds(tmp_path):
    layout = json.loads((ROOT / "foxglove/uvs-layout.json").read_text())
    panels = _leaves(layout["layout"])
    assert set(panels) == set(layout["configById"])
    kinds = {p.split("!")[0] for p in panels}
    assert {"Image", "3D", "Plot", "RosOut"} <= kinds
    spec, text = load_spec(ROOT / "experiments/fig3a.yaml")
    path = tmp_path / "run.mcap"
    logged_run(spec, text, path)
    first: dict[str, dict | bytes] = {}
    with open(path, "rb") as fh:
        for _schema, channel, message in make_reader(fh).iter_messages():
            if channel.topic not in first:
                first[channel.topic] = json.loads(message.data) \
                    if channel.message_encoding == "json" else message.data
    used = []
    for panel, config in layout["configById"].items():
        if panel.startswith("Plot!"):
            # the keys Foxglove's Plot panel reads: its title and each series' time
            assert "title" not in config and config["foxglovePanelTitle"], panel
            assert all(p["timestampMethod"] == "receiveTime" for p in config["paths"]), panel
            for p in config["paths"]:
                topic, field = p["value"].split(".", 1)
                used.append(topic)
                assert isinstance(_path_value(first[topic], field), (int, float)), p
        elif panel.startswith("Image!"):
            used.append(config["imageMode"]["imageTopic"])
            shown = [a for a, s in config["imageMode"]["annotations"].items() if s["visible"]]
            assert shown == ["/camera/annotations"], config["imageMode"]
            used += shown
        elif panel.startswith("3D!"):
            used += list(config["topics"])
        elif panel.startswith("RosOut!"):
            used.append(config["topicToRender"])
        elif panel.startswith("RawMessages!"):
            used.append(config["topicPath"])
    missing = sorted(set(used) - set(first))
    assert not missing, missing
