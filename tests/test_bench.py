import numpy as np
import pytest
from click.testing import CliRunner
from scipy.spatial.transform import Rotation

from uvs.baselines.ibvs import VISP_LIMITS, Gain, delta_motion, exponential_map, saturate, simulate
from uvs.bench.executors import run_jobs
from uvs.bench.trials import make_jobs, run_job, summarise, with_method
from uvs.cli.commands import main
from uvs.geometry import invert, transform
from uvs.spec.schema import load_spec


def test_ibvs_reproduces_corke_rvc3():
    # Four points of a 0.5 square at z = 3; camera at (1, 1, -3) turned 0.6 rad about z; the
    # goal a 400 px square in a 1000 x 1000 image at f = 800 px (the points 1 m ahead);
    # lambda 0.08, each step the pose composed with the differential motion. Corke: 85 steps
    # to an error of 0.5 px.
    points = np.array([[-0.25, -0.25, 3], [-0.25, 0.25, 3], [0.25, 0.25, 3], [0.25, -0.25, 3]])
    start = transform(Rotation.from_rotvec([0, 0, 0.6]).as_matrix(), [1, 1, -3])
    f = 800.0
    goal = (200 * np.array([[-1, -1, 1, 1], [-1, 1, 1, -1]]).T + 500 - 500) / f
    run = simulate(points, start, goal, Gain(0.08), delta_motion,
                   lambda xy, e: np.linalg.norm(e * f) < 0.5)
    assert run.converged and abs(run.steps - 85) <= 0.05 * 85
    np.testing.assert_allclose(run.cam2world[:3, 3], [0, 0, 2], atol=5e-3)


def visp_tutorial(gain):
    points = np.array([[-0.1, -0.1, 0], [0.1, -0.1, 0], [0.1, 0.1, 0], [-0.1, 0.1, 0]])
    c_m_o = transform(Rotation.from_rotvec(np.radians([10, -10, 50])).as_matrix(),
                      [0.15, -0.1, 1.0])
    goal = points[:, :2] / 0.75  # the square 0.75 m ahead
    return simulate(points, invert(c_m_o), goal, gain,
                    lambda v: exponential_map(saturate(v, VISP_LIMITS), 0.04),
                    lambda xy, e: float(e @ e) < 1e-4)


def test_ibvs_reproduces_visp_constant_gain():
    run = visp_tutorial(Gain(0.5))
    assert run.converged and abs(run.steps - 191) <= 0.05 * 191


def test_ibvs_reproduces_visp_adaptive_gain():
    # vpAdaptiveGain(4, 0.4, 30), evaluated as vpServo does on max |pinv(L) e|: ViSP reports
    # convergence in 91 iterations.
    run = visp_tutorial(Gain(adaptive=True))
    assert run.converged and abs(run.steps - 91) <= 0.05 * 91
    assert Gain(adaptive=True)(np.zeros(6)) == pytest.approx(4.0)
    assert Gain(adaptive=True)(np.full(6, 10.0)) == pytest.approx(0.4)


def test_bench_identical_with_every_executor(experiments):
    spec, _ = load_spec(experiments / "fig3a.yaml")
    work = make_jobs(spec, ["broyden", "ibvs"], [0.0], 2)
    one = run_jobs(work, jobs=1)
    two = run_jobs(work, jobs=2)
    assert list(map(repr, one)) == list(map(repr, two))  # repr: nan equals nan
    pytest.importorskip("dask.distributed")
    dask = run_jobs(work, scheduler="local")
    assert list(map(repr, one)) == list(map(repr, dask))
    s = summarise([t for t in one if t.method == "broyden"])
    assert s["success"] == 1.0


def test_batches_keep_job_order_and_send_each_spec_once(experiments):
    from uvs.bench.executors import batches, run_batch

    spec, _ = load_spec(experiments / "fig3a.yaml")
    work = make_jobs(spec, ["broyden", "calibration"], [0.0, 0.5], 3)  # 12 jobs, one spec
    for count in (1, 5, 12, 50):
        parts = batches(work, count)
        assert len(parts) <= count
        assert all(len(b.specs) == 1 and not any(j.spec_json for _, j in b.jobs)
                   for b in parts)
        assert [(j.method, j.noise, j.start) for b in parts for _, j in b.jobs] == \
            [(j.method, j.noise, j.start) for j in work]
    few = batches(work[:4], 2)
    assert list(map(repr, [t for b in few for t in run_batch(b)])) == \
        list(map(repr, [run_job(j) for j in work[:4]]))


def test_guided_batches_shrink_to_the_end_in_job_order(experiments):
    from uvs.bench.executors import GUIDED_SHARE, MIN_BATCH, guided_batches

    spec, _ = load_spec(experiments / "fig3a.yaml")
    work = make_jobs(spec, ["broyden", "calibration"], [0.0], 300)
    parts = guided_batches(work, 2)
    sizes = [len(b.jobs) for b in parts]
    assert sizes[0] == 600 // (GUIDED_SHARE * 2) and sizes == sorted(sizes, reverse=True)
    assert min(sizes[:-1]) == MIN_BATCH and sum(sizes) == 600
    assert all(len(b.specs) == 1 for b in parts)
    assert [(j.method, j.start) for b in parts for _, j in b.jobs] == \
        [(j.method, j.start) for j in work]
    assert [len(b.jobs) for b in guided_batches(work[:3], 2)] == [3]


def test_moving_target_tracking_stays_bounded(experiments, tmp_path):
    spec, _ = load_spec(experiments / "fig3a-moving.yaml")
    slow = make_jobs(spec, ["broyden"], [0.0], 2, moving=True)
    trials = [run_job(j) for j in slow]
    for t in trials:  # tracking to the end, or to |omega| < 1e-12 with the motion estimated
        assert t.status in ("max_moves", "converged"), t
        assert t.steady_position_error < 0.2 and t.steady_orientation_error < 2.0


def test_the_target_motion_estimate_tracks_without_lag(experiments):
    # dynamic Broyden: the target's motion term of omega estimated beside the Jacobian. Two
    # starts of the fast target (0.056 units and 0.5 deg a move), steady-state errors:
    # ignoring it 0.478 / 0.479 behind and 3.9 / 4.1 deg; estimating it 0.0 / 0.0033 and
    # 0.0 / 0.022 deg
    spec, _ = load_spec(experiments / "fig3a-moving-fast.yaml")
    for motion, low, high in (("ignore", 0.1, 1.0), ("estimate", 0.0, 0.02)):
        moving = with_method(spec, "broyden", target_motion=motion)
        for t in [run_job(j) for j in make_jobs(moving, ["broyden"], [0.0], 2, moving=True)]:
            assert low <= t.steady_position_error <= high, (motion, t)
            assert t.steady_orientation_error < (10.0 if motion == "ignore" else 0.2), t


def test_only_broyden_estimates_the_target_motion(tmp_path, experiments):
    text = (experiments / "fig3a-moving.yaml").read_text()  # it estimates the target motion
    assert "target_motion: estimate" in text
    text = text.replace("method: broyden", "method: calibration")
    (tmp_path / "m.yaml").write_text(text)
    out = CliRunner().invoke(main, ["validate", str(tmp_path / "m.yaml")])
    assert out.exit_code == 2 and "servo" in out.output and "target_motion" in out.output \
        and "broyden" in out.output, out.output


def test_moving_arm_bench_starts_each_run_from_its_own_configuration(experiments):
    """An arm's moving-target runs start from the drawn configurations, not the spec's start
    (they did, every one of them, before)."""
    from uvs.spec.variants import parse_sweep, variants

    spec, _ = load_spec(experiments / "ur5.yaml")
    spec = variants(spec, [parse_sweep("target_motion.velocity=[0.0005,0,0]"),
                           parse_sweep("bench.moving_moves=20"),
                           parse_sweep("bench.steady_moves=5")])[0][1]
    jobs = make_jobs(spec, ["broyden", "ibvs"], [0.0], 2, moving=True)
    assert jobs[0].start_joints != jobs[1].start_joints
    trials = [run_job(j) for j in jobs]
    for method in ("broyden", "ibvs"):
        a, b = (t for t in trials if t.method == method)
        assert a.path_ratio != b.path_ratio, (a, b)


def test_bench_command_writes_results(experiments, tmp_path):
    # noise levels are the report test's (docs/reports/bench-fig3a-10.md); ibvs under noise
    # runs to its move budget
    out = CliRunner().invoke(main, ["bench", str(experiments / "fig3a.yaml"), "--starts", "3",
                                    "--methods", "broyden,ibvs", "--noise", "0",
                                    "--out", str(tmp_path)])
    assert out.exit_code == 0, out.output
    assert "ibvs (calibrated)" in out.output
    rows = (tmp_path / "results.csv").read_text().splitlines()
    assert rows[0].startswith("method,appearance,noise,start,status,success")
    assert {r.split(",")[1] for r in rows[1:]} == {"affine", "points"}
    assert len(rows) == 1 + 3 * 2
    assert "| broyden |" in (tmp_path / "summary.md").read_text()
    for name in ("success_vs_noise", "moves", "path_ratios"):
        assert (tmp_path / f"{name}.png").stat().st_size > 5000
    out = CliRunner().invoke(main, ["bench", str(experiments / "fig3a.yaml"), "--starts", "2",
                                    "--methods", "broyden", "--noise", "0", "--logs",
                                    "--out", str(tmp_path / "with-logs")])
    assert out.exit_code == 0, out.output
    logs = sorted((tmp_path / "with-logs" / "logs").glob("broyden-noise0-start*.mcap"))
    assert len(logs) == 2
    from uvs.log import read_log

    assert read_log(logs[0]).result["status"] == "converged"
    bad = CliRunner().invoke(main, ["bench", str(experiments / "fig3a.yaml"), "--methods",
                                    "newton"])
    assert bad.exit_code == 2 and "unknown method 'newton'" in bad.output


def test_noise_streams_are_independent_per_start_and_shared_by_methods(experiments):
    from uvs.runs.run import NoiseStreams, Run, Start

    spec, _ = load_spec(experiments / "fig3a.yaml")

    def first_noise(stream):
        run = Run(spec, render=False, start=Start(pixel_noise=1.0, stream=stream))
        return run.scene.rng.normal(size=3), run.actuation.rng.normal(size=3)

    assert np.array_equal(first_noise(4)[0], first_noise(4)[0])  # one start: one stream
    assert not np.array_equal(first_noise(4)[0], first_noise(5)[0])
    assert not np.array_equal(first_noise(4)[0], first_noise(4)[1])  # pixel apart from drive
    # uvs run keeps its meaning: the spec's seed itself
    assert NoiseStreams.of(spec.seed).pixel == spec.seed
    jobs = make_jobs(spec, ["broyden", "calibration"], [1.0], 2)
    assert [(j.method, j.start) for j in jobs] == [("broyden", 0), ("broyden", 1),
                                                    ("calibration", 0), ("calibration", 1)]


def test_a_noisy_success_rate_does_not_hang_on_the_spec_seed(experiments):
    # Every start used to draw the same noise stream (the spec's seed): a bench measured one
    # realisation of the noise from many places, and its rate hung on the seed. This row gave
    # 11, 7 and 0 successes of 12 for seeds 0, 3 and 7301 (intervals apart); drawn per start,
    # 10, 8 and 8. Run cheaper (all three at 12 starts: 14 s): the two seeds furthest apart
    # before, 6 starts each (5 and 5 successes now, 5 and 4 with 8 averaging moves at the floor;
    # the old streams' 11 and 0 of 12 would give Wilson intervals that do not meet at 6
    # starts).
    from uvs.bench.intervals import wilson

    # (with one frame's noise damping every step, the default until 3985676: with the measured
    # damping this row succeeds 6 and 5 times of 6, near 100%, where a rate at 6 starts cannot
    # show whether it hangs on the seed)
    spec, _ = load_spec(experiments / "fig3a.yaml")
    spec = spec.model_copy(update={"servo": spec.servo.model_copy(update={"frames": 16,
                                                                          "damping": "frame"})})
    rates = {}
    for seed in (0, 7301):
        seeded = spec.model_copy(update={"seed": seed})
        trials = [run_job(j) for j in make_jobs(seeded, ["broyden"], [1.0], 6)]
        ok = sum(t.success for t in trials)
        rates[seed] = (ok / 6, wilson(ok, 6))
    for seed, (rate, _interval) in rates.items():
        for other, (_r, (low, high)) in rates.items():
            assert low <= rate <= high, (seed, other, rates)


def test_intervals_wilson_and_a_seeded_bootstrap(experiments, tmp_path):
    from uvs.bench.intervals import median_interval, wilson

    assert wilson(0, 10) == pytest.approx((0.0, 0.2775), abs=1e-4)  # Newcombe (1998), method 3
    assert wilson(20, 20) == pytest.approx((0.8389, 1.0), abs=1e-4)
    assert wilson(15, 20) == pytest.approx((0.5313, 0.8881), abs=1e-4)
    x = np.random.default_rng(1).exponential(size=200)
    low, high = median_interval(x)
    assert low < np.median(x) < high and (low, high) == median_interval(x)
    assert np.isnan(median_interval([np.nan])[0])
    out = CliRunner().invoke(main, ["bench", str(experiments / "fig3a.yaml"), "--starts", "3",
                                    "--methods", "broyden", "--noise", "0", "--out",
                                    str(tmp_path)])
    assert out.exit_code == 0, out.output
    assert "100% (44-100)" in out.output  # 3 of 3: Wilson's interval
    rows = (tmp_path / "summary.csv").read_text().splitlines()
    head = rows[0].split(",")
    assert {"success_low", "success_high", "median_moves_low", "median_moves_high"} <= set(head)
    assert len(rows) == 2 and float(rows[1].split(",")[head.index("success_low")]) == \
        pytest.approx(0.4385, abs=1e-4)
