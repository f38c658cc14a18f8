import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from mcap.reader import make_reader
from scipy.spatial.transform import Rotation

from uvs.cli.commands import main
from uvs.geometry import quaternion
from uvs.log import RunLog, read_log, repair
from uvs.log.mcap_file import McapFile
from uvs.log.schemas import FLUSH_EVERY
from uvs.records import Move
from uvs.runs.run import Run
from uvs.runs.session import logged_run
from uvs.spec.schema import load_spec

ROOT = Path(__file__).resolve().parents[1]
PER_MOVE = ("/camera/image", "/camera/pose", "/camera/target_pose", "/tf", "/servo/omega",
            "/servo/jacobian", "/servo/command")


@pytest.fixture(scope="module")
def default_log(tmp_path_factory):
    spec, text = load_spec(ROOT / "experiments/default.yaml")
    path = tmp_path_factory.mktemp("log") / "run.mcap"
    records = []
    result = logged_run(spec, text, path, on_move=records.append)
    return path, spec, text, result, records


def test_counts_and_round_trip(default_log):
    path, spec, text, result, records = default_log
    data = read_log(path)
    assert not data.truncated
    n = result.outcome.moves + 1  # move 0 is the start
    for topic in PER_MOVE:
        assert data.counts[topic] == n, topic
    for topic in ("/landmarks", "/camera/target_image", "/camera/target_points"):
        assert data.counts[topic] == 1
    assert data.counts["/log"] == 1
    assert data.spec_text == text  # the attachment is the spec verbatim
    assert data.run["spec_name"] == spec.name and data.result["status"] == "converged"
    assert int(data.result["moves"]) == result.outcome.moves
    written = records[len(records) // 2]
    back = next(m for m in data.moves if m.move == written.move)
    np.testing.assert_allclose(back.omega, written.omega)
    np.testing.assert_allclose(back.command, written.command)
    np.testing.assert_allclose(back.step_limit, written.step_limit)
    np.testing.assert_allclose(back.cam2world, written.cam2world, atol=1e-12)
    np.testing.assert_allclose(back.jacobian, written.jacobian)
    assert back.kind == written.kind and back.axis == written.axis
    assert back.jacobian_axes == written.jacobian_axes
    np.testing.assert_array_equal(back.image, written.image)
    assert len(back.points) == 1 and back.points[0].shape == (5, 2)


def test_schemas_are_foxglove_names(default_log):
    path = default_log[0]
    with open(path, "rb") as fh:
        summary = make_reader(fh).get_summary()
    names = {s.name for s in summary.schemas.values()}
    assert {"foxglove.RawImage", "foxglove.PoseInFrame", "foxglove.FrameTransform",
            "foxglove.SceneUpdate", "foxglove.Log"} <= names
    enc = {c.topic: c.message_encoding for c in summary.channels.values()}
    assert enc["/camera/image"] == "protobuf" and enc["/servo/omega"] == "json"


def test_same_spec_same_payloads(tmp_path):
    spec, text = load_spec(ROOT / "experiments/default.yaml")
    payloads = []
    for name in ("a", "b"):
        logged_run(spec, text, tmp_path / f"{name}.mcap")
        with open(tmp_path / f"{name}.mcap", "rb") as fh:
            payloads.append([(c.topic, m.log_time, m.data)
                             for _s, c, m in make_reader(fh).iter_messages()])
    assert payloads[0] == payloads[1]


def test_quaternion_matches_scipy():
    rots = Rotation.random(200, random_state=1)
    for r in rots:
        q = quaternion(r.as_matrix())
        ref = r.as_quat()
        assert min(np.abs(q - ref).max(), np.abs(q + ref).max()) < 1e-12


KILL_SCRIPT = """
import os, signal, sys, time
from pathlib import Path
from uvs.log.mcap_file import McapFile
from uvs.runs.session import logged_run
from uvs.spec.schema import load_spec
spec, text = load_spec(sys.argv[1])
if sys.argv[4] == "slow":  # every chunk still in flight when the next moves are made
    write_chunk = McapFile._write_chunk
    McapFile._write_chunk = lambda self, chunk: (time.sleep(0.25), write_chunk(self, chunk))
def hook(move):
    if move.move == int(sys.argv[3]):
        os.kill(os.getpid(), signal.SIGKILL)
logged_run(spec, text, Path(sys.argv[2]), on_move=hook)
"""


@pytest.mark.parametrize("flush", ["fast", "slow"])
def test_sigkill_leaves_a_recoverable_log(tmp_path, flush):
    path, kill_at = tmp_path / "killed.mcap", 47
    proc = subprocess.run([sys.executable, "-c", KILL_SCRIPT,
                           str(ROOT / "experiments/fig3a-perturbation.yaml"),
                           str(path), str(kill_at), flush], capture_output=True)
    assert proc.returncode == -signal.SIGKILL, proc.stderr.decode()
    data = read_log(path)
    assert data.truncated
    # moves 0..kill_at were made; at most the chunk in flight and the moves after it are lost
    assert len(data.moves) >= kill_at + 1 - 2 * FLUSH_EVERY
    if flush == "slow":  # the worst case: the chunk of moves 30-39 was still being written
        assert len(data.moves) == 30
    assert data.spec_text.startswith("#")
    out = CliRunner().invoke(main, ["replay", str(path), "--out", str(tmp_path / "f"),
                                    "--repair", str(tmp_path / "fixed.mcap")])
    assert out.exit_code == 0, out.output
    assert "truncated" in out.output
    with open(tmp_path / "fixed.mcap", "rb") as fh:
        reader = make_reader(fh)
        summary = reader.get_summary()
        assert summary is not None and summary.chunk_indexes
        count = sum(1 for _ in reader.iter_messages())
    assert count == repair(path, tmp_path / "again.mcap")
    assert not read_log(tmp_path / "fixed.mcap").truncated


def long_spec(tmp_path) -> str:
    """A run that would go on for 100,000 moves: it never reaches its tolerance."""
    text = (ROOT / "experiments/default.yaml").read_text()
    text = text.replace("tolerance: 1.0e-3", "tolerance: 1.0e-14\n  divergence: {cycles: 100000}")
    text = text.replace("max_moves: 1000", "max_moves: 100000")
    (tmp_path / "long.yaml").write_text(text)
    return str(tmp_path / "long.yaml")


def test_ctrl_c_finishes_the_file(tmp_path):
    path = tmp_path / "int.mcap"
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-m", "uvs", "run", long_spec(tmp_path), "--log",
                             str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env)
    deadline = time.time() + 30
    while time.time() < deadline and (not path.exists() or path.stat().st_size < 200_000):
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err.decode()
    assert b"status: interrupted" in out
    data = read_log(path)
    assert not data.truncated and data.result["status"] == "interrupted"
    assert len(data.moves) > 5


def test_sigterm_finishes_the_file(tmp_path):
    path = tmp_path / "term.mcap"
    proc = subprocess.Popen([sys.executable, "-m", "uvs", "run", long_spec(tmp_path), "--log",
                             str(path)], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    deadline = time.time() + 30
    while time.time() < deadline and (not path.exists() or path.stat().st_size < 200_000):
        time.sleep(0.05)
    proc.terminate()
    proc.communicate(timeout=60)
    assert read_log(path).result["status"] == "interrupted"


def test_replay_writes_figures(default_log, tmp_path):
    path = default_log[0]
    out = CliRunner().invoke(main, ["replay", str(path), "--out", str(tmp_path), "--verify"])
    assert out.exit_code == 0, out.output
    assert "largest |omega| difference 0" in out.output
    import matplotlib.image as mpimg

    for name in ("trajectory", "omega", "contours", "step_limits"):
        img = mpimg.imread(tmp_path / f"{name}.png")
        assert img.shape[:2] == (600, 800)
        assert img[..., :3].std() > 0.01  # not a blank canvas
    from uvs.plots.figures import omega  # replay --format svg: see the vector-figure test

    svg = omega(read_log(path, keep_images=False), tmp_path / "s", "svg")
    assert svg.stat().st_size > 1000 and svg.read_text().startswith("<?xml")


def test_replay_rejects_non_mcap(tmp_path):
    bad = tmp_path / "x.mcap"
    bad.write_text("hello")
    out = CliRunner().invoke(main, ["replay", str(bad)])
    assert out.exit_code == 2 and "not an MCAP file" in out.output
    assert "Traceback" not in out.output


def test_run_prints_log_path(tmp_path):
    spec = ROOT / "experiments/default.yaml"
    out = CliRunner().invoke(main, ["run", str(spec), "--log", str(tmp_path / "r.mcap")])
    assert out.exit_code == 0 and f"log: {tmp_path / 'r.mcap'}" in out.output


def test_run_without_log_argument_uses_log_dir(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    text = (ROOT / "experiments/default.yaml").read_text().replace("dir: logs", "dir: out")
    (tmp_path / "s.yaml").write_text(text)
    out = CliRunner().invoke(main, ["run", "s.yaml"])
    assert out.exit_code == 0, out.output
    logs = list((tmp_path / "out").glob("default-*.mcap"))
    assert len(logs) == 1 and Run is not None


def test_typescript_reference_reader_agrees(default_log):
    import json
    import shutil

    node = shutil.which("node")
    script = ROOT / "tools/mcap_validate.js"
    if node is None:
        pytest.skip("node is not on this machine")
    if not (ROOT / ".node/node_modules/@mcap/core").exists():
        pytest.skip("@mcap/core is not installed: run `make node-mcap`")
    path = default_log[0]
    out = subprocess.run([node, str(script), str(path)], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert json.loads(out.stdout) == read_log(path).counts


def test_raw_image_encoding_parses_as_the_library_message():
    from foxglove_schemas_protobuf.RawImage_pb2 import RawImage

    from uvs.log import raw_image

    img = np.random.default_rng(0).integers(0, 255, (48, 64)).astype(np.uint8)
    parsed = RawImage()
    parsed.ParseFromString(raw_image(img, 123_456_789_012))
    ref = RawImage(frame_id="camera", width=64, height=48, encoding="mono8", step=64,
                   data=img.tobytes())
    ref.timestamp.FromNanoseconds(123_456_789_012)
    assert parsed == ref


def _moves(n: int) -> list[Move]:
    """``n`` small synthetic moves with an image each (seeded)."""
    rng = np.random.default_rng(4)
    out = []
    for k in range(1, n + 1):
        image = np.zeros((48, 64), np.uint8)
        image[10:20 + k % 7, 5:30] = 200
        out.append(Move(move=k, kind="step", command=rng.normal(size=6),
                        omega=rng.normal(size=6), step_limit=np.ones(6), axis=k % 6,
                        jacobian=rng.normal(size=(6, 6)), jacobian_axes=tuple(range(6)),
                        cam2world=np.eye(4), target2world=np.eye(4), image=image))
    return out


def _run_log(path: Path) -> RunLog:
    return RunLog(path, "name: t\n", {}, "broyden", tuple("abcdef"), [f"w{i}" for i in range(6)])


def test_messages_written_during_a_background_flush_keep_their_order(tmp_path, monkeypatch):
    log = _run_log(tmp_path / "slow.mcap")
    real_write = McapFile._write_chunk
    in_flight = []

    def slow_write(self, chunk):  # a slow disk: the next moves arrive while it is in flight
        time.sleep(0.05)
        real_write(self, chunk)

    monkeypatch.setattr(McapFile, "_write_chunk", slow_write)
    moves = _moves(35)
    for move in moves:
        log.write(move)
        flying = log._writer._in_flight
        in_flight.append(flying is not None and not flying.done())
    log.close({"status": "converged", "reason": "test"}, len(moves))
    assert sum(in_flight) >= 10  # moves were written while a chunk was being written
    data = read_log(tmp_path / "slow.mcap")
    assert not data.truncated and [m.move for m in data.moves] == list(range(1, 36))
    for back, written in zip(data.moves, moves, strict=True):
        np.testing.assert_array_equal(back.omega, written.omega)
        np.testing.assert_array_equal(back.image, written.image)
    with open(tmp_path / "slow.mcap", "rb") as fh:  # file order: each topic's sequences ascend
        seqs: dict[str, list[int]] = {}
        for _s, channel, message in make_reader(fh).iter_messages(log_time_order=False):
            seqs.setdefault(channel.topic, []).append(message.sequence)
    assert seqs["/camera/image"] == list(range(1, 36)) == seqs["/servo/jacobian"]


def test_a_failed_background_flush_is_raised(tmp_path, monkeypatch):
    log = _run_log(tmp_path / "full.mcap")
    real_write = McapFile._write_chunk
    failures = []

    def full_disk(self, chunk):  # the first chunk fails half-written, then the disk has room
        if not failures:
            failures.append(chunk)
            self._stream.write(b"half a chunk")
            raise OSError(28, "No space left on device")
        real_write(self, chunk)

    monkeypatch.setattr(McapFile, "_write_chunk", full_disk)
    moves = _moves(30)
    with pytest.raises(OSError, match="No space left"):  # at the next flush, not lost
        for move in moves:
            log.write(move)
    assert move.move == 20  # raised by the flush after the failed one
    log.close()  # the failed chunk written again, the file finished and closed
    data = read_log(tmp_path / "full.mcap")
    assert log.closed and not data.truncated and [m.move for m in data.moves] == \
        list(range(1, 21))


def test_a_write_failing_at_close_is_raised_and_the_file_still_finished(tmp_path, monkeypatch):
    log = _run_log(tmp_path / "late.mcap")
    real_write = McapFile._write_chunk
    failures = []

    def full_disk(self, chunk):  # the chunk of moves 1-10 fails once, in flight at close
        if not failures:
            failures.append(chunk)
            raise OSError(28, "No space left on device")
        real_write(self, chunk)

    monkeypatch.setattr(McapFile, "_write_chunk", full_disk)
    moves = _moves(15)
    for move in moves:
        log.write(move)
    with pytest.raises(OSError, match="No space left"):
        log.close({"status": "converged", "reason": "test"}, len(moves))
    data = read_log(tmp_path / "late.mcap")
    assert failures and log.closed and not data.truncated
    assert [m.move for m in data.moves] == list(range(1, 16))
    assert data.result["status"] == "converged"


def test_lost_landmark_logs_null_and_reads_back_nan(tmp_path):
    log = _run_log(tmp_path / "lost.mcap")
    move = _moves(1)[0]
    log.write(Move(**{**move.__dict__, "omega": np.full(6, np.nan), "kind": "lost"}))
    log.close()

    def no_constants(name):
        raise ValueError(f"not JSON: {name}")

    with open(tmp_path / "lost.mcap", "rb") as fh:  # strict JSON everywhere (no NaN literal)
        for _s, channel, message in make_reader(fh).iter_messages():
            if channel.message_encoding == "json":
                json.loads(message.data, parse_constant=no_constants)
    assert np.isnan(read_log(tmp_path / "lost.mcap").moves[0].omega).all()


def test_replay_compares_runs_and_writes_reproducible_vector_figures(tmp_path):
    logs = []
    for name in ("fig3a", "fig3b"):
        log = tmp_path / f"{name}.mcap"
        out = CliRunner().invoke(main, ["run", str(ROOT / "experiments" / f"{name}.yaml"),
                                        "--log", str(log)])
        assert out.exit_code == 0, out.output
        logs.append(str(log))
    out = CliRunner().invoke(main, ["replay", *logs, "--out", str(tmp_path / "cmp"),
                                    "--format", "svg"])
    assert out.exit_code == 0, out.output
    assert "fig3a (broyden)" in out.output and "fig3b (broyden)" in out.output
    svg = (tmp_path / "cmp" / "trajectories.svg").read_text()
    assert svg.count("fig3a (broyden)") == 1 and "<dc:date>" not in svg
    from uvs.plots.figures import errors

    data = read_log(logs[0], keep_images=False)
    for fmt in ("svg", "pdf"):  # the same log gives the same bytes: no date, fixed ids
        first = errors(data, tmp_path / fmt, fmt)
        assert errors(data, tmp_path / f"{fmt}-again", fmt).read_bytes() == first.read_bytes()
    refused = CliRunner().invoke(main, ["replay", *logs, "--repair", str(tmp_path / "r.mcap")])
    assert refused.exit_code == 2 and "give one log" in refused.output
