"""Rigs (docs/rigs.md): the example rig servoed end to end, the contract's refusals (exit 2,
nothing logged), and the safety rules (bounds, step limits, stale frames, the rig's errors,
Ctrl-C, dry runs)."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

from uvs.cli.commands import main
from uvs.log import read_log

ROOT = Path(__file__).resolve().parents[1]
DOUBLES = Path(__file__).with_name("rig_doubles.py")


def _spec(tmp_path: Path, driver: str, **changes) -> Path:
    """A copy of experiments/rigs/flat.yaml in ``tmp_path`` driving ``driver``, its target
    images captured from the example rig."""
    spec = yaml.safe_load((ROOT / "experiments/rigs/flat.yaml").read_text())
    spec["rig"]["driver"] = str(ROOT / "docs/examples/flat_rig.py") + ":make"
    spec["log"] = {"dir": str(tmp_path / "logs")}
    path = tmp_path / "rig.yaml"
    path.write_text(yaml.safe_dump(spec))
    if not (tmp_path / "flat-target.png").exists():
        result = CliRunner().invoke(main, ["capture", str(path)])
        assert result.exit_code == 0, result.output
    spec["rig"]["driver"] = driver
    for key, value in changes.items():
        section, _, name = key.partition(".")
        if name:
            spec.setdefault(section, {})[name] = value
        else:
            spec[section] = value
    path.write_text(yaml.safe_dump(spec))
    return path


def _run(path: Path, *args: str):
    return CliRunner().invoke(main, ["run", str(path), *args])


@pytest.fixture()
def doubles():
    import importlib.util

    spec = importlib.util.spec_from_file_location("rig_doubles_calls", DOUBLES)
    assert spec is not None and spec.loader is not None
    # the driver loader imports the file under its own name; read its CALLS from there
    return spec


def _calls():
    import sys

    mods = [m for name, m in sys.modules.items() if name.startswith("uvs_rig_")
            and getattr(m, "__file__", "") == str(DOUBLES)]
    assert mods
    return mods[-1].CALLS


def test_the_docs_example_rig_converges_logs_and_verifies(tmp_path):
    path = _spec(tmp_path, str(ROOT / "docs/examples/flat_rig.py") + ":make")
    log = tmp_path / "run.mcap"
    result = _run(path, "--log", str(log))
    assert result.exit_code == 0, result.output
    assert "status: converged" in result.output
    err = float(result.output.split("position error (the rig's truth): ")[1].split()[0])
    assert err < 0.02 * 1.375, result.output
    data = read_log(log)
    assert data.result["status"] == "converged" and data.run["rig"].endswith(":make")
    assert data.target_image is not None and data.target_labels is not None
    assert len(data.moves) == int(data.result["moves"]) + 1
    assert all(m.image is not None and m.cam2world is not None for m in data.moves)
    replay = CliRunner().invoke(main, ["replay", str(log), "--verify", "--out",
                                       str(tmp_path / "fig")])
    assert replay.exit_code == 0, replay.output
    assert "largest |omega| difference 0" in replay.output, replay.output


def test_the_docs_page_shows_the_example_rig_and_it_is_short():
    page = (ROOT / "docs/rigs.md").read_text()
    assert '--8<-- "examples/flat_rig.py"' in page
    assert len((ROOT / "docs/examples/flat_rig.py").read_text().splitlines()) < 60


@pytest.mark.parametrize("driver, changes, words", [
    ("nowhere.py:make", {}, "rig.driver"),
    ("no_module_called_this:make", {}, "rig.driver: no module"),
    ("{doubles}:missing", {}, "has no callable 'missing'"),
    ("{doubles}:raises", {}, "rig.driver: "),
    ("{doubles}:no_grab", {}, "has no grab"),
    ("{doubles}:bad_kinds", {}, "rig.kinds: 'revolute'"),
    ("{doubles}:short_kinds", {}, "rig.kinds: 3 kinds for 6 axes"),
    ("{doubles}:make", {"rig.options": {"mode": "grab_float"}}, "rig.grab() returned dtype"),
    ("{doubles}:make", {"rig.bounds": [1, 1]}, "rig.bounds: 2 values"),
    ("{doubles}:make", {"rig.options": {"size": [320, 240]}}, "rig.grab: the camera gives"),
    ("{doubles}:make", {"servo.method": "ibvs"}, "servo.method: ibvs is the calibrated"),
])
def test_a_rig_that_breaks_the_contract_exits_2_naming_it_and_logs_nothing(
        tmp_path, driver, changes, words):
    path = _spec(tmp_path, driver.format(doubles=DOUBLES), **changes)
    result = _run(path)
    assert result.exit_code == 2, result.output
    assert words in result.output and "Traceback" not in result.output, result.output
    assert not (tmp_path / "logs").exists() or not list((tmp_path / "logs").iterdir())


def test_a_label_image_of_another_size_is_refused(tmp_path):
    path = _spec(tmp_path, f"{DOUBLES}:make")
    import cv2

    cv2.imwrite(str(tmp_path / "flat-labels.png"), np.ones((10, 10), np.uint8))
    result = _run(path)
    assert result.exit_code == 2 and "target.landmarks" in result.output, result.output
    cv2.imwrite(str(tmp_path / "flat-labels.png"), np.zeros((480, 640), np.uint8))
    result = _run(path)
    assert result.exit_code == 2 and "no landmark" in result.output, result.output


def test_the_rigs_error_ends_the_run_exit_1_naming_the_method_stopped_and_logged(tmp_path):
    path = _spec(tmp_path, f"{DOUBLES}:make", **{"rig.options": {"mode": "raise_move",
                                                                  "after": 3}})
    log = tmp_path / "run.mcap"
    result = _run(path, "--log", str(log))
    assert result.exit_code == 1, result.output
    assert "rig.move() raised RuntimeError: the arm's controller faulted" in result.output
    calls = [name for name, _ in _calls()]
    assert calls[-1] == "stop" and calls.count("move") == 4
    data = read_log(log)
    assert data.state == "complete" and data.result["status"] == "rig_error"


def test_a_stale_camera_ends_the_run_stale_after_its_retries(tmp_path):
    path = _spec(tmp_path, f"{DOUBLES}:make", **{"rig.options": {"mode": "stale"},
                                                  "rig.stale": {"retries": 2, "wait": 0}})
    result = _run(path, "--no-log")
    assert result.exit_code == 0, result.output
    assert "status: stale" in result.output and "moves: 3\n" in result.output, result.output
    assert _calls()[-1][0] == "stop"


def test_no_command_past_the_bounds_or_the_step_limits_reaches_the_rig(tmp_path):
    bounds = [0.3, 0.3, 0.3, 2.0, 2.0, 2.0]
    path = _spec(tmp_path, f"{DOUBLES}:make", **{"rig.bounds": bounds})
    result = _run(path, "--no-log")
    assert result.exit_code == 0 and "status: out_of_bounds" in result.output, result.output
    assert "past rig.bounds" in result.output
    commands = np.array([c for name, c in _calls() if name == "move"])
    assert np.all(np.abs(commands.sum(axis=0)) <= np.array(bounds) + 1e-9)
    assert np.all(np.abs(commands[:, :3]) <= 1.0 + 1e-9)
    assert np.all(np.abs(commands[:, 3:]) <= 5.0 + 1e-9)
    assert _calls()[-1][0] == "stop"


def test_a_dry_run_prints_commands_and_never_moves(tmp_path):
    path = _spec(tmp_path, f"{DOUBLES}:make", **{"servo.max_moves": 5})
    result = _run(path, "--dry-run", "--no-log")
    assert result.exit_code == 0, result.output
    assert result.output.count("dry run: would move") == 5
    assert "move" not in [name for name, _ in _calls()]


def test_ctrl_c_stops_the_rig_first_and_finishes_the_log(tmp_path):
    path = _spec(tmp_path, f"{DOUBLES}:make", **{"rig.options": {"mode": "interrupt",
                                                                  "after": 4}})
    log = tmp_path / "run.mcap"
    result = _run(path, "--log", str(log))
    assert result.exit_code == 130, result.output
    assert _calls()[-1][0] == "stop"
    data = read_log(log)
    assert data.state == "complete" and data.result["status"] == "interrupted"


def test_a_rig_spec_is_refused_by_commands_that_need_a_simulated_spec(tmp_path):
    path = _spec(tmp_path, f"{DOUBLES}:make")
    result = CliRunner().invoke(main, ["quiver", str(path)])
    assert result.exit_code == 2 and "needs a simulated spec" in result.output
    ok = CliRunner().invoke(main, ["validate", str(path)])
    assert ok.exit_code == 0 and "ok" in ok.output


def test_shipped_rig_specs_validate():
    for spec in sorted((ROOT / "experiments/rigs").glob("*.yaml")):
        shutil.which("uvs")
        result = CliRunner().invoke(main, ["validate", str(spec)])
        assert result.exit_code == 0, (spec, result.output)


def _video(tmp_path: Path, frames: int = 12):
    """A short video and folder of the example rig's camera moving, and its target images."""
    import cv2

    spec = importlib_flat()
    rig = spec.FlatRig()
    target, labels = rig.target_view()
    cv2.imwrite(str(tmp_path / "t.png"), target)
    cv2.imwrite(str(tmp_path / "l.png"), labels)
    (tmp_path / "frames").mkdir()
    writer = cv2.VideoWriter(str(tmp_path / "v.avi"), cv2.VideoWriter_fourcc(*"FFV1"), 30,
                             (640, 480), False)
    for i in range(frames):
        rig.move(np.array([0.01, 0.01, 0.02, 0.1, -0.1, 0.2]))
        image = rig.grab()
        writer.write(image)
        cv2.imwrite(str(tmp_path / "frames" / f"{i:03d}.png"), image)
    writer.release()


def importlib_flat():
    import importlib.util

    spec = importlib.util.spec_from_file_location("flat_rig_t",
                                                  ROOT / "docs/examples/flat_rig.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_track_measures_every_frame_of_a_video_and_a_folder_and_logs_them(tmp_path):
    _video(tmp_path)
    log = tmp_path / "track.mcap"
    args = ["--target", str(tmp_path / "t.png"), "--landmarks", str(tmp_path / "l.png")]
    result = CliRunner().invoke(main, ["track", str(tmp_path / "v.avi"), *args, "--log",
                                       str(log)])
    assert result.exit_code == 0, result.output
    assert "frames: 12, tracked 12, lost 0" in result.output, result.output
    folder = CliRunner().invoke(main, ["track", str(tmp_path / "frames"), *args])
    assert "frames: 12, tracked 12, lost 0" in folder.output, folder.output
    data = read_log(log)
    assert data.result["tracked"] == "12" and len(data.moves) == 12
    assert all(m.image is not None and m.omega.size == 12 and m.outlines for m in data.moves)
    replay = CliRunner().invoke(main, ["replay", str(log), "--verify", "--out",
                                       str(tmp_path / "fig")])
    assert replay.exit_code == 0 and "largest |omega| difference 0" in replay.output


@pytest.mark.parametrize("source, words", [("nowhere.avi", "no such file"),
                                           ("frames", "a folder with no image")])
def test_track_refuses_a_source_it_cannot_read(tmp_path, source, words):
    import cv2

    (tmp_path / "frames").mkdir()
    labels = np.zeros((60, 60), np.uint8)
    labels[10:20, 10:40] = labels[20:45, 10:20] = 1  # an L
    cv2.imwrite(str(tmp_path / "t.png"), labels * 200)
    cv2.imwrite(str(tmp_path / "l.png"), labels)
    result = CliRunner().invoke(main, ["track", str(tmp_path / source), "--target",
                                       str(tmp_path / "t.png"), "--landmarks",
                                       str(tmp_path / "l.png")])
    assert result.exit_code == 2 and words in result.output, result.output


def test_the_pybullet_arm_rig_is_servoed_eye_to_hand_with_its_own_physics(tmp_path):
    pytest.importorskip("pybullet")
    spec = yaml.safe_load((ROOT / "experiments/rigs/pybullet-world.yaml").read_text())
    spec["rig"]["options"]["size"] = [480, 360]  # half the pixels: a quicker test
    spec["target"] = {"image": "t.png", "landmarks": "l.png"}
    spec["log"] = {"dir": str(tmp_path / "logs")}
    path = tmp_path / "pb.yaml"
    path.write_text(yaml.safe_dump(spec))
    assert CliRunner().invoke(main, ["capture", str(path)]).exit_code == 0
    log = tmp_path / "pb.mcap"
    result = _run(path, "--log", str(log))
    assert result.exit_code == 0, result.output
    assert "status: converged" in result.output, result.output
    share = float(result.output.split("% of the start-target distance")[0].split("(")[-1])
    assert share < 1.0, result.output
    data = read_log(log)
    assert data.run["rig_truth"] == "true" and data.moves[-1].joints is not None


def test_a_rig_that_can_be_reset_is_benched_from_its_starts(tmp_path):
    path = _spec(tmp_path, str(ROOT / "docs/examples/flat_rig.py") + ":make")
    spec = yaml.safe_load(path.read_text())
    spec["bench"] = {"starts": [[0.8, -0.5, -9.0, 4.0, -3.0, 10.0],
                                [-0.6, 0.4, -8.6, -3.0, 2.0, -6.0]]}
    path.write_text(yaml.safe_dump(spec))
    out = tmp_path / "bench"
    result = CliRunner().invoke(main, ["bench", str(path), "--starts", "2", "--methods",
                                       "broyden", "--out", str(out), "--report",
                                       str(tmp_path / "r.md")])
    assert result.exit_code == 0, result.output
    assert "| broyden | 2 |" in result.output and "converged 2 |" in result.output
    rows = (out / "results.csv").read_text().splitlines()
    assert len(rows) == 3 and rows[1].startswith("broyden,0,converged,")
    assert "| broyden | 2 |" in (tmp_path / "r.md").read_text()
    refused = CliRunner().invoke(main, ["bench", str(path), "--jobs", "2"])
    assert refused.exit_code == 2 and "--jobs: a rig bench" in refused.output


def test_a_rig_without_reset_is_refused_by_bench(tmp_path):
    path = _spec(tmp_path, f"{DOUBLES}:no_reset")
    result = CliRunner().invoke(main, ["bench", str(path), "--starts", "2"])
    assert result.exit_code == 2 and "rig.reset" in result.output, result.output
