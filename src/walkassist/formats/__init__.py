"""File formats at the edges: OpenSim ``.mot``/``.sto``, walkassist CSV tables and OpenSim
ExternalLoads XML. Every reader validates and raises :class:`walkassist.errors.InputError` naming
the file, the line and column, the value and what is allowed."""

import os

from ..errors import InputError
from .loads import (ExternalForceSpec, grf_labels, read_external_loads, read_xml_root, resolve_datafile,
                    write_external_loads)
from .mot import check_declared_degrees, read_mot, write_mot
from .tables import DEGREE_UNITS, Table, read_table, write_table


def read_motion(path, required=(), min_frames: int = 2, angle_columns=None) -> Table:
    """Read a motion from an OpenSim ``.mot``/``.sto`` or a CSV table, chosen by the suffix.

    Use :meth:`Table.coordinates` on the result for SI values (m, rad): angles are converted from
    degrees for ``inDegrees=yes`` files and for CSV columns whose ``# units:`` entry is ``deg``; a
    CSV without a units line is taken to be in SI units (radians).

    ``angle_columns`` are the columns checked for radians where degrees are declared
    (``inDegrees=yes``, or unit ``deg`` in a CSV; see :func:`walkassist.formats.read_mot`); those
    absent from the file are ignored. Default: for a ``.mot``/``.sto`` the non-translation columns
    of ``required``, for a CSV none.
    """
    suffix = str(path).lower().rsplit(".", 1)[-1]
    if suffix in ("mot", "sto"):
        return read_mot(path, required, min_frames, angle_columns)
    if suffix == "csv":
        table = read_table(path, required, min_frames)
        if table.units is not None and angle_columns is not None:
            declared = [c for c in angle_columns if c in table.labels
                        and table.units[table.labels.index(c)].strip().lower() in DEGREE_UNITS]
            check_declared_degrees(table, declared, "unit deg", "write rad in the '# units:' line for radians")
        return table
    raise InputError(str(path), f"suffix {os.path.splitext(str(path))[1] or '(none)'}", "a .mot, .sto or .csv file")


__all__ = ["ExternalForceSpec", "Table", "grf_labels", "read_external_loads", "read_mot", "read_motion",
           "read_table", "read_xml_root", "resolve_datafile", "write_external_loads", "write_mot", "write_table"]
