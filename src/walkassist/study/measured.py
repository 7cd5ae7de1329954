"""Measured effects of devices to compare sweeps with: the package's data set
(``data/device_experiments/measured.csv``, its README gives the sources) or a CSV file of the same
format."""

from __future__ import annotations

import csv
import io
import math
from importlib import resources
from pathlib import Path

from ..errors import InputError
from ..report.sweep import MeasuredPoint

#: The columns of a measured-data file.
MEASURED_COLUMNS = ("study", "speed_m_s", "stiffness", "stiffness_unit", "quantity", "value", "sd", "relation",
                    "source")
RELATIONS = ("measured", "not_reduced", "reference")


def _packaged_text() -> str:
    return resources.files("walkassist").joinpath("data/device_experiments/measured.csv").read_text(encoding="utf-8")


def measured_studies() -> list[str]:
    """The studies of the package's data set."""
    return sorted({p.study for p in _parse(_packaged_text(), "measured.csv")})


def measured_points(name: str, base_dir=None) -> list[MeasuredPoint]:
    """The measured points named by a sweep's ``measured`` key.

    Parameters
    ----------
    name : str
        ``""`` (none), a study of the package's data set (:func:`measured_studies`), or a CSV file
        of the same format (``.csv``; relative to ``base_dir``).
    base_dir : path, optional

    Raises
    ------
    InputError
        Naming ``sweep.measured`` for an unknown study or an unreadable file, or the file's row and
        column for a bad value.
    """
    if not isinstance(name, str):
        raise InputError("sweep.measured", name, 'a study name, a .csv file or ""')
    if name == "":
        return []
    if name.endswith(".csv"):
        path = Path(name) if base_dir is None or Path(name).is_absolute() else Path(base_dir) / name
        try:
            text = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError("sweep.measured", str(path), f"a readable UTF-8 CSV file ({exc})") from None
        return _parse(text, str(path))
    points = [p for p in _parse(_packaged_text(), "measured.csv") if p.study == name]
    if not points:
        raise InputError("sweep.measured", name, f'one of {", ".join(measured_studies())}, a .csv file or ""')
    return points


def _number(text: str, where: str, allow_empty: bool = True) -> float | None:
    if text.strip() == "" and allow_empty:
        return None
    try:
        value = float(text)
    except ValueError:
        raise InputError(where, text, "a number") from None
    if not math.isfinite(value):
        raise InputError(where, text, "a finite number")
    return value


def _parse(text: str, source: str) -> list[MeasuredPoint]:
    lines = [line for line in text.splitlines() if not line.startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    if not rows or tuple(rows[0]) != MEASURED_COLUMNS:
        raise InputError(f"{source} header", rows[0] if rows else None, f"the columns {', '.join(MEASURED_COLUMNS)}")
    points = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(MEASURED_COLUMNS):
            raise InputError(f"{source} row {number}", row, f"{len(MEASURED_COLUMNS)} columns")
        record = dict(zip(MEASURED_COLUMNS, row))
        if record["relation"] not in RELATIONS:
            raise InputError(f"{source} row {number} relation", record["relation"], f"one of {', '.join(RELATIONS)}")
        points.append(MeasuredPoint(
            record["study"], _number(record["speed_m_s"], f"{source} row {number} speed_m_s", False),
            _number(record["stiffness"], f"{source} row {number} stiffness"), record["stiffness_unit"],
            record["quantity"], _number(record["value"], f"{source} row {number} value"),
            _number(record["sd"], f"{source} row {number} sd"), record["relation"], record["source"]))
    return points
