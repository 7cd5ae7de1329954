"""Time tables on disk: the :class:`Table` container, a validating parser shared by all text
formats, and walkassist's CSV tables.

CSV format
----------
::

    # walkassist moments
    # units: s,N,N,N m,N m,...
    time,pelvis_tx,pelvis_ty,...
    0.0,12.5,...

Comment lines start with ``#``; the optional ``# units:`` line gives one unit per column, in column
order (``s`` for time; ``m``, ``rad`` or ``deg``, ``N``, ``N m``, ``W`` ...). Then one header row of
column names, the first of which is ``time``, and one row per frame. Values are written with
``repr`` (shortest text that reads back to the same double), so a written table reads back
bit for bit.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..errors import InputError

#: Coordinates that are translations (m); every other coordinate column is an angle.
TRANSLATIONS = frozenset({"pelvis_tx", "pelvis_ty", "pelvis_tz"})
#: Fewest frames a motion table may have.
MIN_FRAMES = 2
DEGREE_UNITS = frozenset({"deg", "degree", "degrees"})
RADIAN_UNITS = frozenset({"rad", "radian", "radians"})


@dataclass(frozen=True)
class Table:
    """Columns of numbers over time, as read from a file.

    Attributes
    ----------
    labels : tuple of str
        Column names; ``labels[0] == "time"``.
    data : ndarray, shape (frames, columns)
        The values, in the file's units; ``data[:, 0]`` is time in s.
    in_degrees : bool or None
        Whether angle columns are in degrees (None: the file does not say).
    units : tuple of str or None
        One unit per column, if the file states them.
    path : str
        Where the table was read from ('' for a table built in memory).
    """

    labels: tuple[str, ...]
    data: np.ndarray
    in_degrees: bool | None = None
    units: tuple[str, ...] | None = None
    path: str = ""

    @property
    def time(self) -> np.ndarray:
        """Time column, s."""
        return self.data[:, 0]

    def column(self, label: str) -> np.ndarray:
        """One column by name, in the file's units."""
        if label not in self.labels:
            raise InputError(f"{self.path or 'table'}: column", label, f"one of {', '.join(self.labels)}")
        return self.data[:, self.labels.index(label)]

    def columns(self, labels: Sequence[str]) -> np.ndarray:
        """Several columns by name, shape (frames, len(labels)), in the file's units."""
        missing = [name for name in labels if name not in self.labels]
        if missing:
            raise InputError(f"{self.path or 'table'}: columns", ", ".join(missing),
                             f"columns present in the file ({', '.join(self.labels[1:])})")
        return np.column_stack([self.data[:, self.labels.index(name)] for name in labels])

    def coordinates(self, names: Sequence[str]) -> np.ndarray:
        """Coordinate columns in SI units (m, rad), shape (frames, len(names)).

        Angle columns (every name not in :data:`TRANSLATIONS`) are converted from degrees when the
        file says they are in degrees (``inDegrees=yes``, or unit ``deg``). A table with units must
        give ``m`` for translations and ``rad`` or ``deg`` for angles (else :class:`InputError`).
        """
        values = self.columns(names).copy()
        for k, name in enumerate(names):
            if self._column_in_degrees(name) and name not in TRANSLATIONS:
                values[:, k] = np.deg2rad(values[:, k])
        return values

    def _column_in_degrees(self, name: str) -> bool:
        if self.units is None:
            return bool(self.in_degrees)
        unit = self.units[self.labels.index(name)].strip()
        allowed = {"m"} if name in TRANSLATIONS else DEGREE_UNITS | RADIAN_UNITS
        if unit.lower() not in allowed:
            raise InputError(f"{self.path or 'table'}, column {name!r}: unit", unit,
                             "m (a translation)" if name in TRANSLATIONS else "rad or deg (an angle)")
        return unit.lower() in DEGREE_UNITS


def read_file_text(path) -> tuple[str, list[str]]:
    """Read a text file, rejecting missing, empty and binary files.

    Returns
    -------
    name : str
        The path as text, for messages.
    lines : list of str
        The lines, without line endings.
    """
    name = os.fspath(path)
    p = Path(name)
    if not p.is_file():
        raise InputError(name, "missing file", "an existing, readable file")
    raw = p.read_bytes()
    if not raw.strip():
        raise InputError(name, "an empty file", "a text table with a header and at least one row")
    if b"\x00" in raw:
        raise InputError(name, "binary content (NUL bytes)", "a UTF-8 text table")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise InputError(name, f"undecodable byte at offset {err.start}", "a UTF-8 text table") from None
    return name, text.splitlines()


def parse_rows(name: str, lines: Sequence[str], first_line: int, labels: Sequence[str],
               sep: str | None, min_frames: int = MIN_FRAMES) -> np.ndarray:
    """Parse and validate the numeric rows of a table.

    Parameters
    ----------
    name : str
        File name, for messages.
    lines : sequence of str
        The data lines (blank lines are skipped).
    first_line : int
        1-based line number of ``lines[0]`` in the file.
    labels : sequence of str
        Column names; the first is time.
    sep : str or None
        Field separator (None: any whitespace).
    min_frames : int
        Fewest rows allowed.

    Returns
    -------
    ndarray, shape (rows, len(labels))

    Notes
    -----
    Every value must be a finite number and time must increase strictly from row to row; each
    failure raises :class:`InputError` naming the file, the line and the column. Empty fields
    after the last column (a trailing tab after the last value, as several writers leave it) are
    not fields, as in OpenSim's own reader; an empty cell within the columns is an error.
    """
    rows, numbers = [], []
    for offset, line in enumerate(lines):
        if not line.strip():
            continue
        n = first_line + offset
        fields = [f.strip() for f in (line.split(sep) if sep else line.split())]
        while len(fields) > len(labels) and not fields[-1]:
            fields.pop()
        if len(fields) != len(labels):
            raise InputError(f"{name} line {n}", f"{len(fields)} fields",
                             f"{len(labels)} fields, one per column ({', '.join(labels)})")
        values = []
        for label, text in zip(labels, fields):
            try:
                value = float(text)
            except ValueError:
                raise InputError(f"{name} line {n}, column {label!r}", text, "a number") from None
            if not math.isfinite(value):
                raise InputError(f"{name} line {n}, column {label!r}", text, "a finite number (no NaN or inf)")
            values.append(value)
        if numbers and values[0] <= numbers[-1][0]:
            what = "a duplicate time" if values[0] == numbers[-1][0] else "a time earlier than the row before"
            raise InputError(f"{name} line {n}, column {labels[0]!r}", f"{fields[0]} ({what})",
                             f"times strictly increasing (previous row, line {rows[-1]}: {numbers[-1][0]!r})")
        rows.append(n)
        numbers.append(values)
    if len(numbers) < min_frames:
        raise InputError(name, f"{len(numbers)} data rows", f"at least {min_frames} rows (frames)")
    return np.array(numbers, dtype=float)


def split_fields(line: str, sep: str | None) -> list[str]:
    """The labels of a header line: split at ``sep`` (None: any whitespace), each stripped, without
    the empty fields after the last one (a trailing separator)."""
    fields = [f.strip() for f in (line.split(sep) if sep else line.split())]
    while fields and not fields[-1]:
        fields.pop()
    return fields


def check_labels(name: str, line_number: int, labels: Sequence[str], required: Sequence[str]) -> None:
    """Check a header row: ``time`` first, no duplicates, every required column present."""
    if not labels or labels[0].lower() != "time":
        raise InputError(f"{name} line {line_number}, column 1", labels[0] if labels else "",
                         "'time' as the first column")
    seen = set()
    for label in labels:
        if label in seen:
            raise InputError(f"{name} line {line_number}", f"column {label!r} twice", "unique column names")
        seen.add(label)
    missing = [r for r in required if r not in seen]
    if missing:
        raise InputError(f"{name} line {line_number}", f"missing columns {', '.join(missing)}",
                         f"a header with the columns {', '.join(required)}")


def format_rows(columns: Sequence[np.ndarray], sep: str) -> str:
    """Rows of full-precision (``repr``) numbers, one line per frame."""
    return "".join(sep.join(repr(float(v)) for v in row) + "\n" for row in zip(*columns))


def table_columns(field: str, time, columns: Mapping[str, object]) -> tuple[np.ndarray, list[np.ndarray]]:
    """Validate the arrays to be written: finite, all of the length of ``time``, time increasing."""
    t = np.asarray(time, dtype=float)
    if t.ndim != 1 or len(t) < MIN_FRAMES or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        raise InputError(f"{field}: time", f"{np.shape(t)} samples",
                         f"at least {MIN_FRAMES} finite, strictly increasing times, s")
    out = []
    for label, values in columns.items():
        v = np.asarray(values, dtype=float)
        if v.shape != t.shape:
            raise InputError(f"{field}: column {label!r}", f"shape {v.shape}", f"shape {t.shape}, one value per time")
        if not np.all(np.isfinite(v)):
            raise InputError(f"{field}: column {label!r}", "non-finite values", "finite numbers")
        if label == "time" or not label or any(c in label for c in ",\t\n "):
            raise InputError(f"{field}: column name", label, "a non-empty name other than 'time' without spaces or commas")
        out.append(v)
    return t, out


def write_table(path, time, columns: Mapping[str, object], units: Mapping[str, str], title: str) -> None:
    """Write a walkassist CSV table (format in the module docstring).

    Parameters
    ----------
    path : str or path-like
    time : array_like, shape (frames,)
        s, strictly increasing.
    columns : mapping of str to array_like, shape (frames,)
        Column name to values, written in the mapping's order.
    units : mapping of str to str
        The unit of every column, e.g. ``"N m"``.
    title : str
        What the table holds (first comment line).
    """
    name = os.fspath(path)
    t, values = table_columns(name, time, columns)
    missing = [c for c in columns if c not in units]
    if missing:
        raise InputError(f"{name}: units", ", ".join(missing), "a unit for every column")
    header = (f"# walkassist {title}\n# units: " + ",".join(["s", *(units[c] for c in columns)]) + "\n"
              + ",".join(["time", *columns]) + "\n")
    with open(name, "w", encoding="utf-8", newline="\n") as f:
        f.write(header + format_rows([t, *values], ","))


def read_table(path, required: Sequence[str] = (), min_frames: int = MIN_FRAMES) -> Table:
    """Read and validate a CSV table (walkassist's, or any CSV with a ``time`` column first).

    Parameters
    ----------
    path : str or path-like
    required : sequence of str
        Columns that must be present.
    min_frames : int
        Fewest rows allowed.

    Returns
    -------
    Table
        ``units`` from the ``# units:`` line if present (else None).

    Raises
    ------
    InputError
        Missing, empty or binary file; no header; a units line of the wrong length; missing or
        duplicate columns; a row with the wrong number of fields, a non-number, NaN or inf;
        duplicate or decreasing time; fewer than ``min_frames`` rows. The message names the file
        and the line and column.
    """
    name, lines = read_file_text(path)
    units = None
    k = 0
    while k < len(lines) and (not lines[k].strip() or lines[k].lstrip().startswith("#")):
        text = lines[k].lstrip()[1:].strip()
        if text.lower().startswith("units:"):
            units = tuple(u.strip() for u in text[len("units:"):].split(","))
            units_line = k + 1
        k += 1
    if k == len(lines):
        raise InputError(name, "no header row", "a row of column names starting with 'time'")
    labels = tuple(split_fields(lines[k], ","))
    check_labels(name, k + 1, labels, required)
    if units is not None and len(units) != len(labels):
        raise InputError(f"{name} line {units_line}", f"{len(units)} units",
                         f"{len(labels)} units, one per column of line {k + 1}")
    data = parse_rows(name, lines[k + 1:], k + 2, labels, ",", min_frames)
    return Table(labels, data, None, units, name)
