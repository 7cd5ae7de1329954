"""Atomic writes of files and result folders: a reader sees the old version or the complete new
one, never a partial one, and what is written gets the user's usual modes (``0o666`` for files and
``0o777`` for folders, less the process's umask), as an ordinary ``open`` or ``mkdir`` would give.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
import uuid
from pathlib import Path

from ..errors import InputError


def _umask() -> int:
    """The process's umask (read by setting it and restoring it at once)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def temporary_directory(parent: Path, prefix: str) -> Path:
    """A new hidden directory in ``parent`` with the user's folder mode (``mkdtemp`` alone gives 0o700)."""
    path = Path(tempfile.mkdtemp(prefix=prefix, dir=parent))
    os.chmod(path, 0o777 & ~_umask())
    return path


def move_into_place(new: Path, final: Path) -> None:
    """Rename the directory ``new`` to ``final``; a previous ``final`` is moved aside first (a rename
    cannot replace a non-empty directory) and deleted afterwards."""
    if final.exists():
        old = final.parent / f".{final.name}.old-{uuid.uuid4().hex}"
        os.replace(final, old)
        os.replace(new, final)
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.replace(new, final)


def atomic_write_text(path: str | Path, text: str) -> None:
    """Write a text file so that it is either absent, the old version, or complete (never partial)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.tmp-", dir=path.parent)
    try:
        os.fchmod(fd, 0o666 & ~_umask())
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
            handle.flush()
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def replace_directory(target, marker: str, write, kind: str | None = None) -> Path:
    """Run ``write(tmp)`` in a temporary sibling of ``target``, then rename it to ``target``.

    ``target`` may be new, empty, or a previous result (holding the file ``marker``), which is
    replaced; ``kind`` names such a result in the error message. An interrupted or failing
    ``write`` leaves ``target`` as it was and removes the temporary directory.
    """
    target = Path(target)
    if target.exists():
        if not target.is_dir():
            raise InputError("directory", str(target), "a directory path (this is a file)")
        if any(target.iterdir()) and not (target / marker).is_file():
            raise InputError("directory", str(target), f"a new or empty directory, or a {kind or f'folder with {marker}'} to replace")
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = temporary_directory(target.parent, f".{target.name}.partial-")
    try:
        write(tmp)
        move_into_place(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target
