"""Atomic writes of result directories, shared by every result that is saved as a folder."""

from __future__ import annotations

import os
import shutil
import tempfile
import uuid
from pathlib import Path

from ..errors import InputError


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
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.partial-", dir=target.parent))
    try:
        os.chmod(tmp, 0o755)
        write(tmp)
        if target.exists():
            old = target.parent / f".{target.name}.old-{uuid.uuid4().hex}"
            os.replace(target, old)
            os.replace(tmp, target)
            shutil.rmtree(old)
        else:
            os.replace(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return target
