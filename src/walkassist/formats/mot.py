"""OpenSim motion and storage files (``.mot``, ``.sto``).

Format
------
::

    kinematics
    version=1
    nRows=101
    nColumns=12
    inDegrees=yes
    endheader
    time<TAB>pelvis_tx<TAB>...
    0.0<TAB>0.0<TAB>...

A header of ``key=value`` lines (the first line may be a bare name; the older header style's
``datarows N`` and ``datacolumns N`` lines stand for ``nRows`` and ``nColumns``, its ``range``
line is ignored) closed by ``endheader``;
then a tab-separated row of column labels, ``time`` first, and one row per frame. ``nRows`` counts
the data rows and ``nColumns`` the columns including time. ``inDegrees=yes`` means rotational
coordinates are in degrees (translations are always m). OpenSim 4 storage files may add lines
such as ``DataType=double`` or ``OpenSimVersion=4.6``; they are accepted and ignored. Lines may end
in CRLF and carry whitespace after their last field (a trailing tab, as several writers leave
it); neither is a field.
"""

from __future__ import annotations

import os
from typing import Mapping, Sequence

import numpy as np

from ..errors import InputError
from .tables import (MIN_FRAMES, TRANSLATIONS, Table, check_labels, format_rows, parse_rows,
                     read_file_text, split_fields, table_columns)

#: The older (SIMM and OpenSim 3 motion file) header lines ``datarows N`` and ``datacolumns N``,
#: read as ``nRows`` and ``nColumns``.
OLD_HEADER_KEYS = {"datarows": "nrows", "datacolumns": "ncolumns"}
#: With ``inDegrees=yes``, a file whose every angle column moves less than this (and stays
#: within +-2 pi) is taken for radians: no human motion moves all joints by under 3.2 degrees.
RADIAN_LOOKING_RANGE = np.pi


def write_mot(path, time, columns: Mapping[str, object], in_degrees: bool, name: str = "walkassist") -> None:
    """Write an OpenSim ``.mot``/``.sto`` file with full-precision (``repr``) numbers.

    Parameters
    ----------
    path : str or path-like
    time : array_like, shape (frames,)
        s, strictly increasing.
    columns : mapping of str to array_like, shape (frames,)
        Label to values, in the file's units (the caller converts angles to degrees when
        ``in_degrees``), written in the mapping's order.
    in_degrees : bool
        Value of the ``inDegrees`` header line.
    name : str
        First header line (OpenSim shows it as the storage's name).
    """
    fname = os.fspath(path)
    t, values = table_columns(fname, time, columns)
    header = (f"{name}\nversion=1\nnRows={len(t)}\nnColumns={len(values) + 1}\n"
              f"inDegrees={'yes' if in_degrees else 'no'}\nendheader\n"
              + "\t".join(["time", *columns]) + "\n")
    with open(fname, "w", encoding="utf-8", newline="\n") as f:
        f.write(header + format_rows([t, *values], "\t"))


def read_mot(path, required: Sequence[str] = (), min_frames: int = MIN_FRAMES,
             angle_columns: Sequence[str] | None = None, check_degrees: bool = True) -> Table:
    """Read and validate an OpenSim ``.mot`` or ``.sto`` file.

    Parameters
    ----------
    path : str or path-like
    required : sequence of str
        Columns that must be present.
    min_frames : int
        Fewest data rows allowed.
    angle_columns : sequence of str, optional
        Columns holding angles, for the degrees check; default: every label of ``required``
        that is not a translation (:data:`walkassist.formats.tables.TRANSLATIONS`).
    check_degrees : bool
        With ``inDegrees=yes``, reject files whose angles look like radians (see Notes).

    Returns
    -------
    Table
        Values as in the file (degrees stay degrees; use :meth:`Table.coordinates` for SI).

    Raises
    ------
    InputError
        Missing, empty or binary file; no ``endheader``; ``nRows``/``nColumns`` that are not
        integers or disagree with the data; ``inDegrees`` other than yes/no; missing or duplicate
        columns; a row with the wrong number of fields, a non-number, NaN or inf; duplicate or
        decreasing time; too few rows; radian-looking angles under ``inDegrees=yes``. Messages
        name the file, the line and the column.

    Notes
    -----
    The degrees check flags ``inDegrees=yes`` when some angle column moves and yet
    ``max_j (max_t a_j - min_t a_j) < pi`` and ``max_{j,t} |a_j(t)| <= 2 pi``: every angle stays
    within a radian-sized band, which a motion in degrees (walking moves the knee by > 40 deg)
    does not.
    """
    name, lines = read_file_text(path)
    end = next((k for k, line in enumerate(lines) if line.strip().lower() == "endheader"), None)
    if end is None:
        raise InputError(name, "no 'endheader' line", "an OpenSim .mot/.sto header ending in 'endheader'")
    header = {}
    for k, line in enumerate(lines[:end]):
        if "=" in line:
            key, _, value = line.partition("=")
            header[key.strip().lower()] = (value.strip(), k + 1)
        else:
            words = line.split()
            if len(words) == 2 and words[0].lower() in OLD_HEADER_KEYS:
                header[OLD_HEADER_KEYS[words[0].lower()]] = (words[1], k + 1)
    in_degrees = None
    if "indegrees" in header:
        value, n = header["indegrees"]
        if value.lower() not in ("yes", "no"):
            raise InputError(f"{name} line {n}, inDegrees", value, "'yes' or 'no'")
        in_degrees = value.lower() == "yes"
    counts = {}
    for key in ("nrows", "ncolumns"):
        if key in header:
            value, n = header[key]
            try:
                counts[key] = (int(value), n)
            except ValueError:
                raise InputError(f"{name} line {n}, {key}", value, "a whole number") from None
    k = end + 1
    while k < len(lines) and not lines[k].strip():
        k += 1
    if k == len(lines):
        raise InputError(name, "no column labels after 'endheader'", "a row of labels starting with 'time'")
    sep = "\t" if "\t" in lines[k].strip() else None
    labels = tuple(split_fields(lines[k], sep))
    check_labels(name, k + 1, labels, required)
    data = parse_rows(name, lines[k + 1:], k + 2, labels, sep, min_frames)
    for key, actual in (("nrows", len(data)), ("ncolumns", len(labels))):
        if key in counts and counts[key][0] != actual:
            raise InputError(f"{name} line {counts[key][1]}, {key}", counts[key][0],
                             f"the actual number of {'data rows' if key == 'nrows' else 'columns'}, {actual}")
    table = Table(labels, data, in_degrees, None, name)
    if check_degrees and in_degrees:
        angles = [c for c in (angle_columns if angle_columns is not None else required)
                  if c in labels and c not in TRANSLATIONS]
        check_declared_degrees(table, angles)
    return table


def check_declared_degrees(table: Table, angles: Sequence[str], declared: str = "inDegrees=yes",
                  remedy: str = "write inDegrees=no for radians") -> None:
    """Reject angle columns declared in degrees that look like radians (see :func:`read_mot`, Notes).

    Parameters
    ----------
    table : Table
    angles : sequence of str
        The columns declared in degrees.
    declared : str
        How the file declares degrees, for the message.
    remedy : str
        How to declare radians instead, for the message.
    """
    if not angles:
        return
    values = table.columns(angles)
    ranges = values.max(axis=0) - values.min(axis=0)
    if ranges.max() > 0.0 and ranges.max() < RADIAN_LOOKING_RANGE and np.abs(values).max() <= 2 * np.pi:
        j = int(np.argmax(ranges))
        raise InputError(f"{table.path}, column {angles[j]!r}",
                         f"angles within {values[:, j].min():.4g}..{values[:, j].max():.4g} under {declared}",
                         "angles in degrees (these look like radians: every angle column moves less than "
                         f"3.2 units); {remedy}")
