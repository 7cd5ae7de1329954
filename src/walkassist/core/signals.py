"""SIGTERM as an exception: a terminated run cleans up exactly as an interrupted one.

The study's stages and the command line install it around their work, so that ``finally`` blocks,
temporary folders and worker processes are handled the same for Ctrl-C and SIGTERM.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from typing import Iterator


class Terminated(KeyboardInterrupt):
    """Raised in the main thread when the process receives SIGTERM (see :func:`terminate_as_exception`).

    A subclass of KeyboardInterrupt so that every ``finally`` and cleanup path treats SIGTERM
    exactly like Ctrl-C.
    """
    def __init__(self, signum: int = signal.SIGTERM):
        super().__init__(f"terminated by signal {signum}")
        self.signum = signum


@contextlib.contextmanager
def terminate_as_exception() -> Iterator[None]:
    """Within the block, SIGTERM raises :class:`Terminated` instead of killing the process.

    Only installed from the main thread and only when SIGTERM still has its default action
    (so an outer handler, e.g. the CLI's, is left alone); the previous handler is restored.
    """
    install = (threading.current_thread() is threading.main_thread()
               and signal.getsignal(signal.SIGTERM) in (signal.SIG_DFL, None))
    if not install:
        yield
        return

    def handler(signum, _frame):
        raise Terminated(signum)

    previous = signal.signal(signal.SIGTERM, handler)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)


#: The interrupts :func:`interrupts_deferred` holds back.
DEFERRED = (signal.SIGINT, signal.SIGTERM)


@contextlib.contextmanager
def interrupts_deferred() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM are recorded, and their handler runs when it ends.

    For CasADi's graph building: its C++ code calls back into Python (SWIG's conversions), and an
    exception a signal handler raises in such a call is dropped: ``walkassist gait`` sent SIGINT or
    SIGTERM 0.55-0.75 s after its start, while it built the prediction, ran to its end in 10 of 80
    tries (measured 2026-12-24; the handler ran inside ``casadi.plus``), in none with the deferral.
    Only signals whose handler is a Python function are deferred (the default action and an
    ignored signal act as before, e.g. a pool's worker still dies at once on SIGTERM); only from
    the main thread. The first signal received is acted on, once, when the block ends (or with the
    block's own exception, which it then replaces).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []

    def record(signum, _frame):
        received.append(signum)

    previous = {signum: signal.getsignal(signum) for signum in DEFERRED}
    deferred = {signum: handler for signum, handler in previous.items() if callable(handler)}
    for signum in deferred:
        signal.signal(signum, record)
    try:
        yield
    finally:
        for signum, handler in deferred.items():
            signal.signal(signum, handler)
        if received:
            deferred[received[0]](received[0], None)
