"""Local worker processes end when their pool is stopped, whatever job they are in."""

import os
import signal
import tempfile
import time
from concurrent.futures import CancelledError, Future, ProcessPoolExecutor

from uvs.runs.workers import quiet_worker, stop_pool


def _sleep(folder: str, seconds: float) -> float:
    os.close(tempfile.mkstemp(dir=folder)[0])  # a marker of each job that starts
    time.sleep(seconds)
    return seconds


def _dead(pid: int) -> bool:
    """Whether process ``pid`` has ended (gone, or a zombie not yet reaped; its exit code is
    the executor's to collect, which races a join from here)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] in ("Z", "X")
    except FileNotFoundError:
        return True


def _never_ran(future: Future) -> bool:
    try:
        return future.exception(timeout=60) is not None  # the pool broken under it
    except CancelledError:
        return True


def test_a_stopped_pool_ends_its_workers_in_the_middle_of_a_job(tmp_path):
    """Under the CLI's SIGTERM handler (an interrupt), inherited by forked workers, a
    terminated worker went on to its next job; with the pool stopped, each worker ends while its
    job sleeps, and the queued jobs never start."""
    def as_interrupt(signum, frame):  # the handler uvs's CLI installs for a bench
        raise KeyboardInterrupt

    before = signal.signal(signal.SIGTERM, as_interrupt)
    try:
        pool = ProcessPoolExecutor(2, initializer=quiet_worker)
        futures = [pool.submit(_sleep, str(tmp_path), 120.0) for _ in range(6)]
        for _ in range(1200):  # both workers in their first job (at most a minute)
            if len(os.listdir(tmp_path)) == 2:
                break
            time.sleep(0.05)
        assert len(os.listdir(tmp_path)) == 2
        pids = list(pool._processes)
        stop_pool(pool)
        for _ in range(1200):  # (at most a minute)
            if all(_dead(pid) for pid in pids):
                break
            time.sleep(0.05)
        assert all(_dead(pid) for pid in pids)
        assert all(_never_ran(f) for f in futures)
        assert len(os.listdir(tmp_path)) == 2  # no worker went on to a queued job
    finally:
        signal.signal(signal.SIGTERM, before)
