"""One writer per output folder: a run holds a lock on OUT from start to end.

Two runs writing one folder at once would both compute every stage and race on the same
temporary files. :func:`output_lock` takes an exclusive operating-system lock on
``OUT/.walkassist.lock`` with :class:`filelock.FileLock` (``fcntl.flock`` on POSIX,
``msvcrt.locking`` on Windows) and records who holds it in ``OUT/.walkassist.lock.json``
(pid, host, start time in UTC). A second run fails at once with :class:`OutputLocked`, whose
one-line message names the holder.

Why a library lock: the kernel releases an ``flock`` when its process dies, however it dies
(SIGKILL, a crash, a lost power supply of the node), so a lock left by a killed run is stale by
construction and the next run simply takes it; there is no pid-liveness guess and no lock file to
clean by hand. The holder record is only information: a record left by a killed run is
overwritten by the next holder. Limits: the lock is as good as the file system's ``flock``; on a
network file system shared by several hosts use one that supports it (NFSv4, Lustre with
``flock`` mounted) or give each host its own OUT.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import json
import os
import socket
from pathlib import Path
from typing import Iterator

from filelock import FileLock, Timeout

from ..core.atomic import atomic_write_text
from ..errors import InputError

#: The lock file and the holder record inside OUT.
LOCK_NAME = ".walkassist.lock"
HOLDER_NAME = ".walkassist.lock.json"


class OutputLocked(InputError):
    """Another run holds the lock on the output folder.

    Parameters
    ----------
    out : Path
        The output folder.
    holder : dict or None
        ``pid``, ``host``, ``since_utc`` and ``command`` of the holder, None when it has not
        recorded itself yet.
    """

    def __init__(self, out: Path, holder: dict | None):
        who = ("another run (starting; not yet recorded)" if holder is None else
               f"pid {holder.get('pid')} on {holder.get('host')} since {holder.get('since_utc')} "
               f"({holder.get('command')})")
        super().__init__("out", str(out), f"a folder no other run is writing; it is locked by {who}")
        self.holder = holder
        self.args = (f"{out} is being written by {who}; wait for it to finish or choose another output folder",)

    def __reduce__(self):
        return (type(self), (Path(self.value), self.holder))


def read_holder(out: str | Path) -> dict | None:
    """The holder record of ``OUT``'s lock (pid, host, since_utc, command), None if absent or unreadable."""
    try:
        record = json.loads((Path(out) / HOLDER_NAME).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


@contextlib.contextmanager
def output_lock(out: str | Path, command: str) -> Iterator[Path]:
    """Hold the exclusive lock on output folder ``out`` (created if needed) within the block.

    Parameters
    ----------
    out : path
    command : str
        What holds it, for the message a second run prints (e.g. ``"walkassist population"``).

    Yields
    ------
    Path
        ``out``.

    Raises
    ------
    OutputLocked
        At once, when another run (any process, this one included) holds the lock.
    """

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    lock = FileLock(out / LOCK_NAME, timeout=0, thread_local=False)
    try:
        lock.acquire()
    except Timeout:
        raise OutputLocked(out, read_holder(out)) from None
    try:
        holder = {"pid": os.getpid(), "host": socket.gethostname(), "command": command,
                  "since_utc": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")}
        atomic_write_text(out / HOLDER_NAME, json.dumps(holder) + "\n")
        yield out
    finally:
        with contextlib.suppress(OSError):
            (out / HOLDER_NAME).unlink()
        lock.release()


__all__ = ["HOLDER_NAME", "LOCK_NAME", "OutputLocked", "output_lock", "read_holder"]
