"""Hostile input: every malformed spec, option and file ends with exit 2 and one line naming
what is wrong, never a traceback, and a refusal never writes a log."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.log import read_log

BASE = """name: h
landmarks:
  - vertices: [[-1, -1], [1.2, -0.8], [0.9, 1.1], [-0.7, 0.9], [-1.1, 0.2]]
    rotation: [30, 0, 0]
start: {position: [1, 1, -12], look_at: [0, 0, 0]}
target: {position: [0, 0, -10], look_at: [0, 0, 0]}
servo: {method: broyden}
"""


def refused(args: list[str], *needles: str) -> str:
    out = CliRunner().invoke(main, args)
    assert out.exit_code == 2, out.output
    assert isinstance(out.exception, SystemExit), out.exception  # no traceback
    lines = [x for x in out.output.splitlines() if x.strip()]
    assert len(lines) <= 3 and "Traceback" not in out.output, out.output
    for needle in needles:
        assert needle in out.output, out.output
    return out.output


@pytest.fixture
def spec(tmp_path: Path) -> Path:
    p = tmp_path / "h.yaml"
    p.write_text(BASE)
    return p


def write(tmp_path: Path, text: str, name: str = "x.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("old, new, key", [
    ("[1, 1, -12]", "[.nan, 1, -12]", "start.position[0]"),
    ("[1, 1, -12]", "[1, .inf, -12]", "start.position[1]"),
    ("[30, 0, 0]", "[-.inf, 0, 0]", "landmarks[0].rotation[0]"),
    ("[-1, -1],", "[.nan, -1],", "landmarks[0].vertices[0][0]"),
    ("[-1, -1],", "[1e308, -1],", "landmarks[0].vertices[0][0]"),
    ("look_at: [0, 0, 0]}\ntarget", "look_at: [0, .nan, 0]}\ntarget", "start.look_at[1]"),
    ("{method: broyden}", "{method: broyden, excitation: .nan}", "servo.excitation"),
    ("{method: broyden}", "{method: broyden, noise_samples: 1000000000}",
     "servo.noise_samples"),
    ("{method: broyden}", "{method: broyden, tolerance: 1e308}", "servo.tolerance"),
    ("{method: broyden}", "{method: broyden, perturbation: {translation: .inf}}",
     "servo.perturbation.translation"),
    ("name: h", "name: h\ncamera: {resolution: [100000, 100000]}", "camera.resolution[0]"),
    ("name: h", "name: h\ncamera: {blur: 1e6}", "camera.blur"),
    ("name: h", "name: h\ncamera: {focal_length: .nan}", "camera.focal_length"),
    ("name: h", "name: h\ncamera: {pixel_noise: 1e6}", "camera.pixel_noise"),
    ("name: h", "name: h\ntarget_motion: {velocity: [.inf, 0, 0]}",
     "target_motion.velocity[0]"),
    ("name: h", "name: h\nbench: {start_region: {radius: [6, 2]}}", "bench.start_region"),
    ("name: h", "name: h\nbench: {start_region: {half_size: .nan}}",
     "bench.start_region.half_size"),
    ("name: h", "name: h\nseed: 99999999999999999999", "seed"),
])
def test_numbers_outside_their_range_are_refused_naming_the_key(tmp_path, old, new, key):
    assert old in BASE
    p = write(tmp_path, BASE.replace(old, new, 1))
    refused(["validate", str(p)], f"{p}: {key}")
    refused(["run", str(p), "--log", str(tmp_path / "x.mcap")], key)
    assert not (tmp_path / "x.mcap").exists()
    assert not (tmp_path / "logs").exists()


def test_yaml_that_is_not_a_spec(tmp_path):
    cases = {
        "dup.yaml": ("name: h\nseed: 1\nseed: 2\n", "duplicate key 'seed'"),
        "deep.yaml": ("name: " + "[" * 5000 + "]" * 5000 + "\n", "nested deeper"),
        "block.yaml": ("".join("  " * i + "k:\n" for i in range(100)), "nested deeper"),
    }
    bomb = "a: &a [x, x, x, x, x, x, x, x, x, x]\n"
    for i in range(1, 9):
        bomb += f"{chr(97 + i)}: &{chr(97 + i)} [" + ", ".join([f"*{chr(96 + i)}"] * 10) + "]\n"
    cases["bomb.yaml"] = (bomb, "expands to more than")
    for name, (text, needle) in cases.items():
        refused(["validate", str(write(tmp_path, text, name))], needle)
    (tmp_path / "latin.yaml").write_bytes("name: caf\xe9\n".encode("latin-1"))
    refused(["validate", str(tmp_path / "latin.yaml")], "not UTF-8")
    (tmp_path / "u16.yaml").write_bytes("name: x\n".encode("utf-16"))
    refused(["validate", str(tmp_path / "u16.yaml")], "not UTF-8")
    (tmp_path / "big.yaml").write_bytes(b"name: h\n" + b" " * (2 << 20))
    refused(["validate", str(tmp_path / "big.yaml")], "larger than")
    refused(["validate", "/dev/zero"], "not a regular file")
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    # refused from its file type, before it is opened (opening a FIFO with no writer blocks):
    # in a process of its own, so that a regression hangs only that process
    proc = _uvs("validate", str(fifo))
    try:
        _out, err = proc.communicate(timeout=120)
    finally:
        proc.kill()
    assert proc.returncode == 2 and "not a regular file" in err, err


def test_scenes_that_cannot_be_served(tmp_path):
    back = write(tmp_path, BASE.replace("[0, 0, -10]", "[0, 0, 10]"))
    refused(["validate", str(back)], "target: landmark 0 is seen from its other side")
    edge = write(tmp_path, BASE.replace("rotation: [30, 0, 0]", "rotation: [90, 0, 0]")
                 .replace("[1, 1, -12]", "[0, 0, -12]").replace("[0, 0, -10]", "[0, 1, -10]"),
                 "edge.yaml")
    refused(["validate", str(edge)], "edge-on")


def test_destinations_are_checked_before_work(tmp_path, spec):
    log = str(tmp_path / "a.mcap")
    refused(["run", str(spec), "--log", log, "--no-log"], "--log and --no-log")
    refused(["run", str(spec), "--log", str(spec)], "refusing to overwrite")
    assert spec.read_text() == BASE
    refused(["run", str(spec), "--log", str(tmp_path)], "--log", "directory")
    refused(["run", str(spec), "--log", str(spec / "x.mcap")], "is a file, not a folder")
    refused(["run", str(spec), "--log", "/dev/full"], "not a regular file")
    refused(["run", str(spec), "--log", str(tmp_path / ("n" * 300 + ".mcap"))], "longer than")
    refused(["run", str(spec), "--log", "/proc/uvs-test/x.mcap"], "cannot create files")
    refused(["quiver", str(spec), "--out", str(tmp_path / "f.xyz")], "unsupported file type")
    refused(["quiver", str(spec), "--out", str(tmp_path / "f.png"), "--data",
             str(tmp_path / "f.txt")], "--data")
    refused(["quiver", str(spec), "--out", str(tmp_path / "f.png"), "--log",
             str(tmp_path / "f.png")], "same file")
    refused(["bench", str(spec), "--out", str(spec), "--starts", "1"], "--out", "is a file")
    assert not any(p.suffix == ".mcap" for p in tmp_path.rglob("*"))


def test_a_log_in_a_read_only_place(tmp_path, spec):
    ro = tmp_path / "ro"
    ro.mkdir()
    ro.chmod(0o500)
    try:
        if os.access(ro, os.W_OK) and os.geteuid() != 0:
            pytest.skip("cannot make a read-only folder here")
        if os.geteuid() == 0:  # root writes anywhere it has a file system: use /proc instead
            refused(["run", str(spec), "--log", "/proc/self/uvs.mcap"], "cannot create files")
        else:
            refused(["run", str(spec), "--log", str(ro / "a.mcap")], "cannot create files")
    finally:
        ro.chmod(0o700)


@pytest.mark.parametrize("args, needle", [
    (["--methods", ",,"], "--methods"), (["--methods", ""], "--methods"),
    (["--methods", "broyden,broyden"], "given twice"), (["--methods", "magic"], "unknown"),
    (["--noise", ""], "--noise"), (["--noise", "nan"], "outside"), (["--noise", "-1"], "outside"),
    (["--noise", "1e308"], "outside"), (["--noise", "0,0"], "given twice"),
    (["--noise", "x"], "not a number"), (["--starts", "1000000000000"], "--starts"),
])
def test_bench_options_are_strict(tmp_path, spec, args, needle):
    refused(["bench", str(spec), "--out", str(tmp_path / "b"), *args], needle)
    assert not (tmp_path / "b" / "results.csv").exists()


@pytest.mark.parametrize("args, needle", [
    (["--depths", ""], "--depths"), (["--depths", "nan"], "outside"),
    (["--depths", ",".join(str(-i) for i in range(1, 30))], "at most"),
    (["--extent", "inf"], "--extent"), (["--extent", "nan"], "--extent"),
])
def test_quiver_options_are_strict(tmp_path, spec, args, needle):
    refused(["quiver", str(spec), "--out", str(tmp_path / "q.png"), *args], needle)


def test_scheduler_that_cannot_be_reached_fails_fast(tmp_path, spec, monkeypatch):
    pytest.importorskip("dask.distributed")
    from uvs.bench import executors

    monkeypatch.setattr(executors, "CONNECT_TIMEOUT", 1)  # the wait is the timeout's, not a bug's

    out = refused(["bench", str(spec), "--starts", "1", "--methods", "broyden", "--noise", "0",
                   "--out", str(tmp_path / "b"), "--scheduler", "tcp://127.0.0.1:9"],
                  "cannot reach the Dask scheduler")
    # it gives up after the connection timeout, not after the bench: nothing was run
    assert f"within {executors.CONNECT_TIMEOUT} s" in out, out
    assert not (tmp_path / "b" / "results.csv").exists()


def test_start_region_without_valid_poses(tmp_path, monkeypatch):
    # a bounded field of view, and every start within 0.1 of a target 0.7 from the landmark:
    # the landmark never fits in the image, so no start is valid
    text = BASE.replace("name: h", "name: h\ncamera: {field_of_view: bounded}").replace(
        "[0, 0, -10]", "[0, 0, -0.7]") + "bench: {start_region: {half_size: 0.1, aim: 0}}\n"
    p = write(tmp_path, text, "empty.yaml")
    from uvs.bench import trials

    monkeypatch.setattr(trials, "MAX_DRAWS", 1000)  # a tenth of the draws: the same refusal
    out = refused(["bench", str(p), "--starts", "5", "--methods", "broyden", "--noise", "0",
                   "--out", str(tmp_path / "b")], "bench.start_region", "0 valid start poses")
    # counted in draws, not seconds: it gives up after MAX_DRAWS for the first pose
    assert "1000 draws gave 0 valid start poses" in " ".join(out.split()), out


def test_honest_results(tmp_path, experiments):
    arm = (experiments / "fig4.yaml").read_text().replace(
        "joints: [3, -116, 53, 119.1, 25]", "joints: [0, -72.12, 101.29, 35.83, 0]")
    out = CliRunner().invoke(main, ["run", str(write(tmp_path, arm)), "--no-log"])
    assert out.exit_code == 0, out.output
    assert "already within tolerance" in out.output and "no move made" in out.output
    assert "moves: 0" in out.output and "no relative error" in out.output
    assert "%" not in out.output


def _mcap_bytes(tmp_path: Path, spec: Path) -> bytes:
    log = tmp_path / "ok.mcap"
    out = CliRunner().invoke(main, ["run", str(spec), "--log", str(log)])
    assert out.exit_code == 0, out.output
    return log.read_bytes()


def test_replay_tells_logs_apart(tmp_path, experiments):
    data = _mcap_bytes(tmp_path, experiments / "fig3a.yaml")
    full = read_log(tmp_path / "ok.mcap")
    (tmp_path / "cut.mcap").write_bytes(data[:len(data) // 2])
    damaged = bytearray(data)
    for i in range(len(data) // 2, len(data) // 2 + 50):
        damaged[i] ^= 0x5A
    (tmp_path / "bad.mcap").write_bytes(bytes(damaged))
    (tmp_path / "junk.mcap").write_bytes(data[:8] + b"\x00garbage" * 50)

    cut = read_log(tmp_path / "cut.mcap")
    assert cut.state == "truncated" and 0 < len(cut.moves) < len(full.moves)
    bad = read_log(tmp_path / "bad.mcap")
    assert bad.state == "corrupt" and bad.problems
    assert len(cut.moves) <= len(bad.moves) < len(full.moves)
    out = CliRunner().invoke(main, ["replay", str(tmp_path / "bad.mcap"), "--out",
                                    str(tmp_path / "f"), "--repair", str(tmp_path / "r.mcap")])
    assert out.exit_code == 0 and "is corrupt" in out.output, out.output
    fixed = read_log(tmp_path / "r.mcap")
    assert fixed.state == "complete" and len(fixed.moves) == len(bad.moves)
    out = CliRunner().invoke(main, ["replay", str(tmp_path / "cut.mcap"), "--out",
                                    str(tmp_path / "f")])
    assert out.exit_code == 0 and "is truncated" in out.output, out.output
    refused(["replay", str(tmp_path / "junk.mcap")], "cannot be read")
    refused(["replay", str(tmp_path / "ok.mcap"), "--repair", str(tmp_path / "ok.mcap")],
            "refusing to overwrite")


def test_replay_refuses_an_mcap_that_uvs_did_not_write(tmp_path):
    from mcap.writer import Writer

    with open(tmp_path / "other.mcap", "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library="someone else")
        s = w.register_schema("x", "jsonschema", b"{}")
        c = w.register_channel("/servo/omega", "json", s)
        w.add_message(c, 1, b"not json", 1)
        w.finish()
    refused(["replay", str(tmp_path / "other.mcap")], "not a uvs log", "someone else")


def test_truncated_field_log_is_said_truncated(tmp_path, experiments):
    log = tmp_path / "f.mcap"
    out = CliRunner().invoke(main, ["quiver", str(experiments / "fig6a.yaml"), "--depths", "-5",
                                    "--grid", "5", "--out", str(tmp_path / "q.png"), "--log",
                                    str(log), "--jobs", "1"])
    assert out.exit_code == 0, out.output
    data = log.read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[:int(len(data) * 0.8)])
    out = CliRunner().invoke(main, ["replay", str(tmp_path / "cut.mcap"), "--out",
                                    str(tmp_path / "g")])
    # the samples are in the last chunk: cut at 80% nothing is left to draw
    assert out.exit_code == 2, out.output
    assert "is truncated" in out.output and "no grid pose recovered of 25" in out.output


def _field_log(tmp_path, experiments) -> Path:
    log = tmp_path / "f.mcap"
    out = CliRunner().invoke(main, ["quiver", str(experiments / "fig6a.yaml"), "--depths",
                                    "-5,-10,-15", "--grid", "3", "--out", str(tmp_path / "q.png"),
                                    "--log", str(log), "--jobs", "1"])
    assert out.exit_code == 0, out.output
    return log


@pytest.mark.parametrize("share", [0.1, 0.5])
def test_a_field_log_cut_short_with_no_pose_is_refused(tmp_path, experiments, share):
    # it printed "0 of 27 grid poses" and then "0.0% command a movement away" for every depth
    data = _field_log(tmp_path, experiments).read_bytes()
    (tmp_path / "cut.mcap").write_bytes(data[:int(len(data) * share)])
    out = CliRunner().invoke(main, ["replay", str(tmp_path / "cut.mcap"), "--out",
                                    str(tmp_path / "g")])
    assert out.exit_code == 2, out.output
    assert "no grid pose recovered of 27" in out.output
    assert "command a movement" not in out.output
    assert not (tmp_path / "g" / "quiver.png").exists()


def test_a_field_log_missing_a_depth_prints_no_share_for_it(tmp_path, experiments):
    from uvs.log import FieldLog, read_field

    full = read_field(_field_log(tmp_path, experiments))
    part = FieldLog(tmp_path / "part.mcap", full.spec_text, full.meta)
    for s in full.samples:
        if s["index"][0] != 1:  # the poses at z = -10 never written
            part.write(tuple(s["index"]), np.array(s["cam2world"]), np.array(s["omega"]),
                       np.array(s["jacobian"]).reshape(s["rows"], s["cols"]),
                       np.array(s["movement"]))
    part.close()
    out = CliRunner().invoke(main, ["replay", str(tmp_path / "part.mcap"), "--out",
                                    str(tmp_path / "g")])
    assert out.exit_code == 0, out.output
    assert "18 of 27 grid poses: the log is truncated" in out.output
    assert "z = -10: no grid pose recovered" in out.output
    assert "z = -5: " in out.output and "% of 9 positions command a movement" in out.output


def test_quiver_refuses_a_depth_in_or_behind_the_landmark_plane(tmp_path, experiments):
    for depths in ("0", "-5,3"):
        out = CliRunner().invoke(main, ["quiver", str(experiments / "fig6a.yaml"), "--depths",
                                        depths, "--grid", "2", "--out", str(tmp_path / "q.png")])
        assert out.exit_code == 2, out.output
        assert "--depths: z = " in out.output and "plane of landmark 0" in out.output
        assert not (tmp_path / "q.png").exists()


def _uvs(*args: str, **kw) -> subprocess.Popen:
    env = dict(os.environ, MPLBACKEND="Agg")
    return subprocess.Popen([sys.executable, "-m", "uvs", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, **kw)


@pytest.mark.slow
def test_write_error_ends_with_one_line_and_a_readable_log(tmp_path, experiments):
    import resource

    def small_files() -> None:  # Python ignores SIGXFSZ: a write past the limit is EFBIG
        resource.setrlimit(resource.RLIMIT_FSIZE, (60_000, 60_000))

    log = tmp_path / "a.mcap"
    proc = _uvs("run", str(experiments / "fig3a-perturbation.yaml"), "--log", str(log),
                preexec_fn=small_files)
    _out, err = proc.communicate(timeout=120)
    assert proc.returncode == 2, err
    assert "could not be written" in err and "Traceback" not in err, err
    assert len(err.strip().splitlines()) == 1, err
    data = read_log(log)
    assert data.state == "truncated" and data.moves


@pytest.mark.slow
def test_sigterm_during_noise_sampling_stops_before_the_first_move(tmp_path):
    spec = write(tmp_path, BASE.replace("name: h", "name: h\nfeatures: contours\ncamera: "
                                        "{resolution: [2048, 1536], pixel_noise: 0.5, "
                                        "target_frames: 1}")
                 .replace("{method: broyden}", "{method: broyden, noise_samples: 1000}"))
    log = tmp_path / "a.mcap"
    proc = _uvs("run", str(spec), "--log", str(log))
    deadline = time.monotonic() + 60
    while not log.exists() and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(1.0)  # inside the noise sampling (1,000 renders at 2048 x 1536)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    assert "interrupted" in out and "Traceback" not in err
    # stopped inside the noise sampling (1,000 frames at rest before the first move), not
    # after it: no move was made
    result = read_log(log).result
    assert result["status"] == "interrupted" and int(result["moves"]) == 0, result
