"""Worker processes shared by the multi-start gait solves and the parallel stage runner."""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
from collections.abc import Iterator

#: The interrupts a worker leaves to its parent.
INTERRUPTS = frozenset({signal.SIGINT, signal.SIGTERM})


def quiet_worker() -> None:
    """Pool initializer: workers leave interrupts to the parent and die silently when it
    terminates them (they would otherwise inherit the parent's handlers, e.g. the study's
    SIGTERM-to-exception, and print tracebacks). Unblocks the interrupts :func:`fork_pool`
    blocked over the fork, so one that arrived in between is acted on only now."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, INTERRUPTS)


@contextlib.contextmanager
def fork_pool(processes: int) -> Iterator[multiprocessing.pool.Pool]:
    """A fork ``multiprocessing.Pool`` of ``processes`` :func:`quiet_worker` workers, terminated
    on exit.

    Notes
    -----
    SIGINT and SIGTERM are blocked while the pool starts, so its threads and every worker it
    forks (also the replacements its handler thread forks later) begin with them blocked. A
    worker interrupted between ``fork`` and its initializer would otherwise run the parent's
    handler and unwind into the parent's code in the child (seen once in the test suite: a
    child printed pytest's summary). The parent's mask is restored at once; an interrupt that
    arrived meanwhile is delivered to the parent then.
    """
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, INTERRUPTS)
    try:
        pool = multiprocessing.get_context("fork").Pool(processes, quiet_worker)
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
    with pool:
        yield pool
