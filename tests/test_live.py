"""``uvs run --live``: a Foxglove WebSocket client sees the log's channels and receives the
same bytes the log records; a port in use exits 2; no client, no delay."""

from __future__ import annotations

import json
import os
import socket
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from uvs.cli.commands import main

ROOT = Path(__file__).resolve().parents[1]
websockets = pytest.importorskip("websockets.sync.client")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.mark.slow
def test_a_client_receives_the_logged_payloads(tmp_path):
    from mcap.reader import make_reader

    port = _free_port()
    log = tmp_path / "live.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "uvs", "run",
                             str(ROOT / "experiments/fig3a.yaml"), "--log", str(log), "--live",
                             "--port", str(port), "--pace", "0.1"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env=dict(os.environ, MPLBACKEND="Agg"))
    try:
        deadline = time.monotonic() + 30
        while True:
            try:
                ws = websockets.connect(f"ws://127.0.0.1:{port}",
                                        subprotocols=["foxglove.sdk.v1"],
                                        open_timeout=2)
                break
            except OSError:
                if time.monotonic() > deadline:
                    raise
                time.sleep(0.1)
        channels: dict[str, dict] = {}
        got: list[bytes] = []
        with ws:
            while "/servo/omega" not in channels:
                msg = ws.recv(timeout=10)
                if isinstance(msg, str) and json.loads(msg).get("op") == "advertise":
                    for ch in json.loads(msg)["channels"]:
                        channels[ch["topic"]] = ch
            assert {"/camera/image", "/landmarks", "/tf", "/servo/jacobian"} <= set(channels)
            assert channels["/landmarks"]["schemaName"] == "foxglove.SceneUpdate"
            ws.send(json.dumps({"op": "subscribe", "subscriptions": [
                {"id": 7, "channelId": channels["/servo/omega"]["id"]}]}))
            while len(got) < 2:
                msg = ws.recv(timeout=10)
                if isinstance(msg, bytes) and msg[0] == 1:
                    sub, _ns = struct.unpack_from("<IQ", msg, 1)
                    assert sub == 7
                    got.append(msg[13:])
        out, err = proc.communicate(timeout=60)
    finally:
        proc.kill()
        proc.wait()
    assert proc.returncode == 0, err
    assert f"live: ws://127.0.0.1:{port}" in out
    with open(log, "rb") as fh:
        logged = {m.data for _s, c, m in make_reader(fh).iter_messages(topics=["/servo/omega"])}
    assert all(payload in logged for payload in got)  # the same bytes as the file


def test_port_in_use_exits_2(tmp_path):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        out = CliRunner().invoke(main, ["run", str(ROOT / "experiments/fig3a.yaml"), "--log",
                                        str(tmp_path / "x.mcap"), "--live", "--port",
                                        str(port)])
    assert out.exit_code == 2 and isinstance(out.exception, SystemExit), out.output
    assert f"--live: cannot serve on 127.0.0.1:{port}" in out.output
    assert not (tmp_path / "x.mcap").exists()


def test_live_options_conflict(tmp_path):
    spec = str(ROOT / "experiments/fig3a.yaml")
    out = CliRunner().invoke(main, ["run", spec, "--no-log", "--live"])
    assert out.exit_code == 2 and "--live and --no-log" in out.output
    out = CliRunner().invoke(main, ["run", spec, "--log", str(tmp_path / "a.mcap"),
                                    "--pace", "1"])
    assert out.exit_code == 2 and "--pace: only with --live" in out.output
