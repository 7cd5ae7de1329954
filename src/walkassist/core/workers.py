"""Worker processes: the one fork pool of the package (multi-start gait solves, band pairs, the
parallel stage runner) and the one map over it.

A pool may be forked with a context object (e.g. the gait solves' :class:`NLPCache` with the
NLPs built in the parent): the workers inherit it through the fork, without pickling, and read it
with :func:`worker_context`.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import signal
from collections.abc import Iterator

#: The interrupts a worker leaves to its parent.
INTERRUPTS = frozenset({signal.SIGINT, signal.SIGTERM})
#: The context of this process's pool (:func:`fork_pool`): set in worker processes only.
_context = None


def worker_context():
    """The context object this worker's pool was forked with (None in the parent process)."""
    return _context


def quiet_worker(context=None) -> None:
    """Pool initializer: workers leave interrupts to the parent and die silently when it
    terminates them (they would otherwise inherit the parent's handlers, e.g. the study's
    SIGTERM-to-exception, and print tracebacks). Unblocks the interrupts :func:`fork_pool`
    blocked over the fork, so one that arrived in between is acted on only now."""
    global _context
    _context = context
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, INTERRUPTS)


@contextlib.contextmanager
def fork_pool(processes: int, context=None) -> Iterator[multiprocessing.pool.Pool]:
    """A fork ``multiprocessing.Pool`` of ``processes`` :func:`quiet_worker` workers, terminated
    on exit; each worker's :func:`worker_context` is ``context`` (inherited, not pickled).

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
        pool = multiprocessing.get_context("fork").Pool(processes, quiet_worker, (context,))
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)
    with pool:
        yield pool


def map_in_workers(function, jobs, processes: int, context=None) -> list:
    """``[function(*job) for job in jobs]``, in a :func:`fork_pool` of ``processes`` workers when
    there is more than one of each, else in this process.

    With a ``context``, ``function(context, *job)`` instead: in the pool every worker's
    inherited copy (:func:`worker_context`), in this process the object itself. ``function``
    must be a module-level function (the pool sends it by name).

    The pool's context exit terminates the workers, so an interrupt stops at once. One job per
    task: a computed chunk size divides by the number of live workers, zero for a moment if a
    signal killed them all.
    """
    jobs = [tuple(job) for job in jobs]
    if processes > 1 and len(jobs) > 1:
        with fork_pool(min(processes, len(jobs)), context) as pool:
            if context is None:
                return pool.starmap(function, jobs, chunksize=1)
            return pool.starmap(call_with_context, [(function, *job) for job in jobs], chunksize=1)
    if context is None:
        return [function(*job) for job in jobs]
    return [function(context, *job) for job in jobs]


def call_with_context(function, *job):
    """``function(worker_context(), *job)``: a task of a :func:`fork_pool` with the worker's
    context (``function`` module-level, sent by name)."""
    return function(_context, *job)
