"""Local worker processes shared by the bench and the movement field."""

from __future__ import annotations

import signal


def quiet_worker() -> None:
    """Initializer of local worker processes: Ctrl-C reaches the whole process group, but only
    the parent answers it (and cancels the work); workers printing tracebacks would not."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
