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

from uvs.session import logged_run
from uvs.spec import load_spec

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
        "foxglove.PoseInFrame", "foxglove.FrameTransform", "foxglove.Log"}
    out = subprocess.run([node, str(ROOT / "tools/foxglove_validate.js")],
                         input="\n".join(json.dumps(x) for x in lines), capture_output=True,
                         text=True, timeout=120)
    report = json.loads(out.stdout) if out.stdout else {"failures": out.stderr}
    assert out.returncode == 0, report["failures"]
    assert report["checked"] == len(lines)
