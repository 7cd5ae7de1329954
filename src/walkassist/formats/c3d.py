"""C3D files (motion capture: marker trajectories and analog force-plate channels), read with ezc3d.

Why ezc3d: it is the field's open C3D library (pyomeca; C++ with Python, MATLAB and R bindings,
BSD-licensed wheels on PyPI for every platform), it reads and writes C3D as the vendors' software
writes it (Vicon, Qualisys, Motion Analysis, BTS ...), and it turns the analog channels of the
force platform types 1-4 into forces, moments and centres of pressure in the lab frame from the
file's own ``FORCE_PLATFORM`` parameters (corners, origin, channels, calibration matrix), which is
the part a hand-written reader most often gets wrong.

Notes
-----
Marker positions and the plates' geometry are in the file's ``POINT:UNITS`` (mm or m) and are
returned in m; plate forces in N and moments in N m. A plate's wrench is returned as the force
and the moment about the lab origin, ``M_O = A x F + M_A`` (``A`` the centre of the plate's
working surface, ``M_A`` the moment about it, which ezc3d computes from the channels), so that no
centre of pressure has to be divided out where the plate carries no load. Its sign: C3D files
store the force on the plate or the reaction on the subject depending on the writer (ezc3d's
Qualisys sample reads upward while loaded); the reader returns the wrench as stored, and
:func:`walkassist.gait.data.c3d.from_c3d`, which knows the lab's vertical axis, turns the sign of a plate
whose vertical force is mostly downward.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import InputError

_LENGTH_UNITS = {"mm": 1e-3, "cm": 1e-2, "m": 1.0}


@dataclass(frozen=True)
class PlateRecord:
    """One force platform of a C3D file, in the lab frame.

    Attributes
    ----------
    force : ndarray (samples, 3)
        As the file stores it: the force on the plate or the reaction on the subject, N (module Notes).
    moment : ndarray (samples, 3)
        Its moment about the lab origin, N m.
    centre_of_pressure : ndarray (samples, 3)
        m (NaN where the plate carries under 1 N).
    corners : ndarray (4, 3)
        The working surface's corners, m.
    """

    force: np.ndarray
    moment: np.ndarray
    centre_of_pressure: np.ndarray
    corners: np.ndarray


@dataclass(frozen=True)
class C3DRecording:
    """What a C3D file holds for a gait analysis.

    Attributes
    ----------
    path : str
    marker_time : ndarray (frames,)
        s, from the first frame.
    markers : dict of str to ndarray (frames, 3)
        Each labelled marker, m, lab frame; NaN where it was not seen.
    analog_time : ndarray (samples,)
        s.
    plates : tuple of PlateRecord
    """

    path: str
    marker_time: np.ndarray
    markers: dict
    analog_time: np.ndarray
    plates: tuple[PlateRecord, ...]


def read_c3d(path) -> C3DRecording:
    """Read the markers and force platforms of a C3D file (module Notes).

    Parameters
    ----------
    path : str or path-like

    Returns
    -------
    C3DRecording

    Raises
    ------
    InputError
        A missing file, a file ezc3d cannot read, no markers, unknown ``POINT:UNITS``, or a force
        platform of a type ezc3d does not convert (its message).
    """
    import ezc3d  # heavy compiled dependency: imported only where C3D files are read or written

    name = os.fspath(path)
    if not Path(name).is_file():
        raise InputError(name, "missing file", "an existing .c3d file")
    try:
        c3d = ezc3d.c3d(name, extract_forceplat_data=True)
    except (RuntimeError, ValueError, IndexError) as err:
        if "FORCE_PLATFORM" in str(err) or "Group" in str(err):
            raise InputError(name, f"force platforms ezc3d cannot convert ({str(err).splitlines()[0]})",
                             "FORCE_PLATFORM parameters of types 1-4 (USED, TYPE, CORNERS, ORIGIN, CHANNEL)") from None
        raise InputError(name, str(err).splitlines()[0] if str(err) else type(err).__name__,
                         "a C3D file ezc3d reads (markers, and force platforms of types 1-4)") from None
    params = c3d["parameters"]
    unit = str(params["POINT"]["UNITS"]["value"][0]).strip().lower() if "UNITS" in params["POINT"] else "m"
    if unit not in _LENGTH_UNITS:
        raise InputError(f"{name}: POINT:UNITS", unit, f"one of {', '.join(_LENGTH_UNITS)}")
    scale = _LENGTH_UNITS[unit]
    labels = [str(label).strip() for label in params["POINT"]["LABELS"]["value"]]
    points = np.asarray(c3d["data"]["points"], dtype=float)
    if points.shape[1] == 0 or not labels:
        raise InputError(name, "no markers", "marker trajectories (POINT data)")
    residuals = np.asarray(c3d["data"]["meta_points"]["residuals"], dtype=float)
    rate = float(c3d["header"]["points"]["frame_rate"])
    frames = points.shape[2]
    markers = {}
    for j, label in enumerate(labels[:points.shape[1]]):
        xyz = points[:3, j, :].T * scale
        missing = ~np.all(np.isfinite(xyz), axis=1) | (residuals[0, j, :] < 0)
        xyz[missing] = np.nan
        markers[label] = xyz
    analog_rate = float(c3d["header"]["analogs"]["frame_rate"]) or rate
    plates = []
    for pf in c3d["data"]["platform"]:
        length = _LENGTH_UNITS.get(str(pf["unit_position"]).strip().lower())
        if length is None:
            raise InputError(f"{name}: force platform position unit", pf["unit_position"], "mm, cm or m")
        force = np.asarray(pf["force"], dtype=float).T
        about_centre = np.asarray(pf["moment"], dtype=float).T * length
        corners = np.asarray(pf["corners"], dtype=float).T * length
        moment = np.cross(corners.mean(axis=0), force) + about_centre
        cop = np.asarray(pf["center_of_pressure"], dtype=float).T * length
        cop[np.linalg.norm(force, axis=1) < 1.0] = np.nan
        plates.append(PlateRecord(force, moment, cop, corners))
    samples = max((len(p.force) for p in plates), default=0)
    return C3DRecording(name, np.arange(frames) / rate, markers, np.arange(samples) / analog_rate, tuple(plates))
