"""Worker processes shared by the multi-start gait solves and the parallel stage runner."""

from __future__ import annotations

import signal


def quiet_worker() -> None:
    """Pool initializer: workers leave interrupts to the parent and die silently when it
    terminates them (they would otherwise inherit the parent's handlers, e.g. the study's
    SIGTERM-to-exception, and print tracebacks)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
