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
from uvs.runs.workers import quiet_worker

CONNECT_TIMEOUT = 3  # seconds to reach a Dask scheduler before giving up
TASKS_PER_WORKER = 8  # Dask: batches per worker thread (a task per job cost 40% of a node)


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
        for trial in pool.map(run_job, work, chunksize=max(1, len(work) // (8 * jobs))):
            out.append(trial)
            tick(1)
    except BaseException:  # Ctrl-C, SIGTERM, a failed job: drop the queued work at once
        pool.shutdown(wait=False, cancel_futures=True)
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
        parts = batches(work, threads * TASKS_PER_WORKER)
        futures = client.map(run_batch, parts, pure=False)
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
LOCAL_WORKER_CONFIG = {"distributed.worker.profile.enabled": False,
                       "distributed.worker.multiprocessing-method": "fork"}


def _local_cluster(local_cluster):
    """A LocalCluster of this machine's two cores, one single-threaded worker process each."""
    import dask

    with dask.config.set(LOCAL_WORKER_CONFIG):
        return local_cluster(n_workers=2, threads_per_worker=1, processes=True,
                             dashboard_address=None)


@dataclasses.dataclass(frozen=True)
class Batch:
    """Consecutive jobs sent as one task: each distinct spec once, the jobs without it."""

    specs: tuple[str, ...]
    jobs: tuple[tuple[int, Job], ...]  # (index into specs, the job with spec_json "")


def batches(work: Sequence[Job], count: int) -> list[Batch]:
    """``work`` in at most ``count`` batches of consecutive jobs, in job order."""
    size = max(1, -(-len(work) // max(1, count)))
    out = []
    for i in range(0, len(work), size):
        specs: dict[str, int] = {}
        jobs = tuple((specs.setdefault(j.spec_json, len(specs)),
                      dataclasses.replace(j, spec_json="")) for j in work[i:i + size])
        out.append(Batch(tuple(specs), jobs))
    return out


def run_batch(batch: Batch) -> list[Trial]:
    """Run a batch's jobs in order (a Dask task)."""
    return [run_job(dataclasses.replace(job, spec_json=batch.specs[k]))
            for k, job in batch.jobs]
