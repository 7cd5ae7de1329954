"""Numerical guards: NaN or inf stops a run with a message saying where it appeared.

:func:`check_finite` checks an array in memory; :func:`check_output_files` scans the number
files a stage wrote (``.csv``, ``.mot``, ``.sto``, ``.json``) before the stage counts as
finished. Both raise :class:`walkassist.errors.NumericalError` naming the place, the first
offending entry (file or array, column, line or row, time when known) and its value.

Notes
-----
walkassist writes numbers with ``repr`` (CSV, ``.mot``) and ``json.dumps``, so a non-finite
number is always one of the tokens ``nan``, ``inf`` (``-inf``), ``NaN``, ``Infinity``
(``-Infinity``). A file in which no such letters occur (case-insensitive ``nan`` or ``inf``) is
clean without being parsed; only the others are parsed to find the first offending entry.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Sequence

import numpy as np

from ..errors import NumericalError

#: Suffixes of the files that hold numbers, scanned by :func:`check_output_files`.
NUMBER_FILES = (".csv", ".mot", ".sto", ".json")
_TOKENS = (b"nan", b"inf")


def check_finite(where: str, name: str, array, columns: Sequence[str] | None = None, time=None) -> None:
    """Raise :class:`NumericalError` if ``array`` holds a NaN or an inf.

    Parameters
    ----------
    where : str
        The place, for the message (a stage, a function).
    name : str
        What the array is (e.g. ``"moments"``).
    array : array_like
        Numbers of any shape; a 2-D array is read as rows (frames) by columns.
    columns : sequence of str, optional
        Names of the columns of a 2-D array (the last axis).
    time : array_like, shape (rows,), optional
        Time of each row, s, shown with the offending row.

    Raises
    ------
    NumericalError
        Naming the first non-finite entry in row-major order: its column (by name when
        ``columns`` is given) and row as 0-based array indices, the time of the row, the value.
    """
    values = np.asarray(array, dtype=float)
    finite = np.isfinite(values)
    if finite.all():
        return
    index = tuple(int(i) for i in np.argwhere(~finite)[0])
    value = float(values[index])
    if values.ndim == 2:
        column = columns[index[1]] if columns is not None else index[1]
        entry = f"{name} column {column} at row {index[0]}"
        if time is not None:
            entry += f" (t = {float(np.asarray(time)[index[0]]):.3f} s)"
    else:
        entry = f"{name}[{', '.join(map(str, index))}]"
    raise NumericalError(where, entry, value)


def check_output_files(where: str, directory: Path, names: Sequence[str]) -> None:
    """Scan the number files among ``names`` (paths relative to ``directory``) for NaN or inf.

    Parameters
    ----------
    where : str
        The place, for the message (e.g. ``"stage 'gait_1.30'"``).
    directory : Path
        The folder the files are in.
    names : sequence of str
        Relative file paths; those without a suffix of :data:`NUMBER_FILES` are not read.

    Raises
    ------
    NumericalError
        At the first non-finite number: the file, and its column, line, data row (1-based)
        and time (tables) or key path (JSON).
    """
    for name in names:
        suffix = Path(name).suffix.lower()
        if suffix not in NUMBER_FILES:
            continue
        raw = (directory / name).read_bytes()
        lowered = raw.lower()
        if not any(token in lowered for token in _TOKENS):
            continue
        text = raw.decode("utf-8", errors="replace")
        if suffix == ".json":
            _scan_json(where, name, text)
        else:
            _scan_table(where, name, text, motion=suffix != ".csv")


def _scan_table(where: str, name: str, text: str, motion: bool) -> None:
    lines = text.splitlines()
    start = 0
    if motion:
        end = next((k for k, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
        start = 0 if end is None else end + 1
    labels: list[str] | None = None
    row = 0
    for number, line in enumerate(lines[start:], start=start + 1):
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        fields = _split(line, motion)
        if labels is None and not _is_number(fields[0]):
            labels = fields
            continue
        row += 1
        for k, field in enumerate(fields):
            try:
                value = float(field)
            except ValueError:
                continue
            if not math.isfinite(value):
                column = labels[k] if labels is not None and k < len(labels) else f"{k + 1}"
                timed = labels is not None and labels[0].lower() == "time" and k > 0 and _is_number(fields[0])
                when = f", t = {float(fields[0]):.3f} s" if timed else ""
                raise NumericalError(where, f"{name} column {column} at line {number} (data row {row}{when})", value)


def _split(line: str, motion: bool) -> list[str]:
    if not motion:
        return [f.strip() for f in line.split(",")]
    return [f.strip() for f in (line.split("\t") if "\t" in line else line.split())]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _scan_json(where: str, name: str, text: str) -> None:
    try:
        data = json.loads(text)
    except ValueError:
        return  # not JSON: nothing numeric to check here
    found = first_non_finite(data)
    if found is not None:
        path, value = found
        raise NumericalError(where, f"{name} at {path or 'top level'}", value)


def first_non_finite(node, path: str = "") -> tuple[str, float] | None:
    """The first NaN or inf in parsed JSON (dicts, lists, numbers), depth first.

    Parameters
    ----------
    node : object
        What :func:`json.loads` returned.
    path : str
        Key path of ``node`` itself.

    Returns
    -------
    (str, float) or None
        The key path (``a.b[2].c``) and the value, or None when every number is finite.
    """
    if isinstance(node, float):
        return None if math.isfinite(node) else (path, node)
    if isinstance(node, dict):
        items = ((f"{path}.{key}" if path else str(key), value) for key, value in node.items())
    elif isinstance(node, list):
        items = ((f"{path}[{k}]", value) for k, value in enumerate(node))
    else:
        return None
    for child_path, child in items:
        found = first_non_finite(child, child_path)
        if found is not None:
            return found
    return None
