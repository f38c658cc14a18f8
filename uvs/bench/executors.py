"""Where bench jobs run: in this process, in local processes, or on a Dask cluster.

Every job is self-contained and deterministic, so the results are identical whichever runs
them; they come back in job order.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor

from uvs.bench.trials import Job, Trial, run_job
from uvs.errors import UvsError
from uvs.runs.workers import quiet_worker, stop_pool

CONNECT_TIMEOUT = 3  # seconds to reach a Dask scheduler before giving up
# Jobs go out in batches (a task per job cost a Dask node 40%), largest first: each batch is
# the remaining jobs over GUIDED_SHARE x the workers, down to MIN_BATCH jobs, so that the last
# batches are short and no worker idles long at the end while another finishes a big one.
GUIDED_SHARE = 4
MIN_BATCH = 4


def run_jobs(work: Sequence[Job], jobs: int = 1, scheduler: str | None = None,
             progress: Callable[[int], None] | None = None) -> list[Trial]:
    """Run ``work`` here (``jobs=1``), on ``jobs`` local processes, or on the Dask scheduler
    at ``scheduler`` (``'local'`` starts a LocalCluster)."""
    tick = progress or (lambda n: None)
    if scheduler:
        return _dask(work, scheduler, tick)
    if jobs <= 1:
        out = []
        for job in work:
            out.append(run_job(job))
            tick(1)
        return out
    pool = ProcessPoolExecutor(jobs, initializer=quiet_worker)
    try:
        out = []
        for trials in pool.map(run_batch, guided_batches(work, jobs)):
            out.extend(trials)
            tick(len(trials))
    except BaseException:  # Ctrl-C, SIGTERM, a failed job: drop the queued work at once
        stop_pool(pool)
        raise
    pool.shutdown()
    return out


def _dask(work: Sequence[Job], scheduler: str, tick: Callable[[int], None]) -> list[Trial]:
    try:
        from dask.distributed import Client, LocalCluster, as_completed
    except ImportError:
        raise UvsError("--scheduler needs Dask: pip install 'uvs[cluster]'") from None
    cluster = _local_cluster(LocalCluster) if scheduler == "local" else None
    try:
        client = Client(cluster if cluster is not None else scheduler,
                        timeout=CONNECT_TIMEOUT)
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        if cluster is not None:
            cluster.close()
        raise UvsError(f"--scheduler {scheduler}: cannot reach the Dask scheduler within "
                       f"{CONNECT_TIMEOUT} s ({type(exc).__name__}: {exc})") from None
    try:
        threads = max(1, sum(client.nthreads().values()))
        parts = guided_batches(work, threads)
        # in order, largest first: the scheduler's own order of independent tasks is its keys'
        futures = [client.submit(run_batch, part, pure=False, priority=len(parts) - i)
                   for i, part in enumerate(parts)]
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[list[Trial]] = [[] for _ in futures]
        for future in as_completed(futures):
            out[index[future.key]] = future.result()
            tick(len(out[index[future.key]]))
        return [t for part in out for t in part]
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# The LocalCluster's workers: no stack sampling every 10 ms for a dashboard it does not have
# (it cost trials about 15% of their time here, 7.5 -> 6.5 ms each on fig3a), and forked from
# this process, which has uvs imported already, where spawning took 1.7-2.2 s of a bench's
# start (0.2 s forked). A real cluster is its owner's to configure (docs/benchmarks.md).
# Their event loops' health check every second instead of every 20 ms, the system and memory
# monitors every 5 s and 1 s instead of 0.5 s and 0.1 s: 4% of a 4000-start bench's time here
# (13.7 against 14.3 s, two runs each).
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                       "distributed.worker.multiprocessing-method": "fork",
                       "distributed.admin.tick.interval": "1s",
                       "distributed.admin.system-monitor.interval": "5s",
                       "distributed.worker.memory.monitor-interval": "1s"}


def _local_cluster(local_cluster):
    """A LocalCluster of this machine's two cores, one single-threaded worker process each.
    Its processes log only what is critical: a worker's heartbeat that meets the scheduler
    closing at the end printed a traceback to the bench's terminal (once in about 15 closes),
    and a job's own error comes back through its future, raised here."""
    import logging

    import dask

    with dask.config.set(LOCAL_WORKER_CONFIG):
        return local_cluster(n_workers=2, threads_per_worker=1, processes=True,
                             dashboard_address=None, silence_logs=logging.CRITICAL)


@dataclasses.dataclass(frozen=True)
class Batch:
    """Consecutive jobs sent as one task: each distinct spec once, the jobs without it."""

    specs: tuple[str, ...]
    jobs: tuple[tuple[int, Job], ...]  # (index into specs, the job with spec_json "")


def batch(work: Sequence[Job]) -> Batch:
    """``work`` as one batch."""
    specs: dict[str, int] = {}
    jobs = tuple((specs.setdefault(j.spec_json, len(specs)),
                  dataclasses.replace(j, spec_json="")) for j in work)
    return Batch(tuple(specs), jobs)


def batches(work: Sequence[Job], count: int) -> list[Batch]:
    """``work`` in at most ``count`` batches of consecutive jobs, in job order."""
    size = max(1, -(-len(work) // max(1, count)))
    return [batch(work[i:i + size]) for i in range(0, len(work), size)]


def guided_batches(work: Sequence[Job], workers: int) -> list[Batch]:
    """``work`` in batches of consecutive jobs, in job order, shrinking from the remaining
    jobs over GUIDED_SHARE x ``workers`` down to MIN_BATCH."""
    out, at = [], 0
    while at < len(work):
        size = max(MIN_BATCH, (len(work) - at) // (GUIDED_SHARE * max(1, workers)))
        out.append(batch(work[at:at + size]))
        at += size
    return out


def run_batch(batch: Batch) -> list[Trial]:
    """Run a batch's jobs in order (a Dask task)."""
    return [run_job(dataclasses.replace(job, spec_json=batch.specs[k]))
            for k, job in batch.jobs]
