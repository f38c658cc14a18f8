"""Local worker processes shared by the bench and the movement field."""

from __future__ import annotations

import signal
from concurrent.futures import ProcessPoolExecutor


def quiet_worker() -> None:
    """Initializer of local worker processes: Ctrl-C reaches the whole process group, but only
    the parent answers it (and cancels the work); workers printing tracebacks would not. A
    worker ends on SIGTERM (the CLI's handler, which turns it into an interrupt in the parent,
    is not theirs: under it a terminated worker went on to its next job)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Queued work dropped and the workers ended now, not once their jobs in hand are done
    (the first batch of a 10,000-start fig3a bench is 1,250 jobs: Ctrl-C waited 16 s for it).
    Python 3.14 has ``terminate_workers``; before it, the executor's own table of its
    processes, read before ``shutdown`` drops it."""
    terminate = getattr(pool, "terminate_workers", None)
    if terminate is not None:
        terminate()
    else:
        processes = getattr(pool, "_processes", None) or {}
        for process in list(processes.values()):
            process.terminate()
    pool.shutdown(wait=False, cancel_futures=True)
