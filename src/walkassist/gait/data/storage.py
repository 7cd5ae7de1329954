"""A :class:`~walkassist.gait.Gait` on disk: OpenSim-readable files plus a lossless copy.

This module knows the files, not the :class:`~walkassist.gait.Gait` class: :func:`save_gait`
writes any object with a gait's attributes and :func:`read_gait_fields` returns the constructor
arguments, from which :meth:`Gait.load <walkassist.gait.Gait.load>` builds the gait.

Directory layout
----------------
``gait.json``
    Format name and version, the gait's ``source`` (predicted, tracked, normative, measured),
    ``gait.scalars()`` (speed, stride, cadence, objective ...), the model parameters
    ``model.to_dict()``, the contact-point names and the files present.
``kinematics.mot``
    OpenSim motion, ``inDegrees=yes``: time (s) and the 11 coordinates (m for ``pelvis_tx``,
    ``pelvis_ty``, degrees for the rest), exactly one cycle, first row t = 0, last row t = T.
``states.csv``
    Lossless SI states: ``q_<name>`` (m, rad), ``qd_<name>`` (m/s, rad/s), ``qdd_<name>``
    (m/s^2, rad/s^2) for every coordinate.
``moments.csv``
    The 11 generalized forces (pelvis residuals N, N, N m; joint moments N m).
``powers.csv``
    ``P_i = tau_i qd_i`` for the 11 coordinates, W (pelvis columns: residual powers).
``contact_forces.csv``
    ``<side>_<point>_Fx``, ``_Fy``: the force at every contact point, N (for the normative and
    measured sources one resultant per foot, ``r_measured`` ..., or no column when the gait has
    no ground forces).
``grf.mot`` and ``external_loads.xml``
    Ground reaction per foot for OpenSim (see :func:`foot_loads` and :func:`resultant_loads`);
    absent when the point of application is not known (normative curves, moments-only data).
``model.osim``
    The model, :func:`walkassist.model.opensim.write_osim` (with its muscles when muscle-driven).
``muscles.csv`` (muscle-driven gaits only)
    Per unit (``<variable>_<unit>``, e.g. ``activation_soleus_r``): the solution's muscle
    variables of :data:`MUSCLE_STATES` -- activation, excitation (dimensionless), normalized
    tendon force (maximal isometric forces), their rates (1/s) -- read back bit for bit; then,
    derived from them and the motion (written for the reader, not read back): the tendon force
    ``force_<unit>`` (N), the metabolic power ``metabolic_power_<unit>`` (W) and the body's
    ``metabolic_power_total`` (W, basal rate included).

Every number is written with ``repr``, so the CSV files read back bit for bit and
:func:`read_gait_fields` returns the fields of a Gait equal to the saved one. :func:`save_gait` writes into a hidden
temporary sibling directory and renames it into place, so an interrupted save leaves either the
previous result or nothing under the target name, never a partial result.
"""

from __future__ import annotations

import json
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from ...core.atomic import replace_directory
from ...core.guards import first_non_finite
from ...errors import InputError
from ...formats import (
    grf_labels,
    read_external_loads,
    read_mot,
    read_table,
    write_external_loads,
    write_mot,
    write_table,
)
from ...formats.tables import TRANSLATIONS
from ...model import HumanModel
from ...model.opensim import write_osim

#: Where a gait comes from: the contact model's ground forces (``predicted``, ``tracked``), the
#: normative adult's mean curves (``normative``) or a lab's files (``measured``).
SOURCES = ("predicted", "tracked", "normative", "measured")
#: Sources whose ground forces come from the model's contact law (one force per contact point).
CONTACT_MODEL_SOURCES = ("predicted", "tracked")

FORMAT = "walkassist gait"
#: 2 adds ``source`` and gaits without a contact model; version-1 folders are contact-model gaits.
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
#: The ground-reaction files, written when the gait's loads and their points are known.
LOAD_FILES = ("grf.mot", "external_loads.xml")
FILES = ("gait.json", "kinematics.mot", "states.csv", "moments.csv", "powers.csv",
         "contact_forces.csv", *LOAD_FILES, "model.osim")
#: The muscle variables of a muscle-driven gait (``Gait.muscle_states``), with their units.
MUSCLE_STATES = ("activation", "tendon_force", "tendon_force_rate", "excitation", "activation_rate")
MUSCLE_STATE_UNITS = {"activation": "-", "tendon_force": "F_max", "tendon_force_rate": "1/s", "excitation": "-",
                      "activation_rate": "1/s"}
MUSCLE_FILE = "muscles.csv"
#: Vertical force (N) above which a foot's resultant is written at its centre of pressure; below
#: it, at the ground origin with the moment as a free torque (the pair is equivalent either way).
COP_MIN_FORCE_N = 1.0
#: kinematics.mot holds degrees; converting back to radians may change the last bits.
KINEMATICS_TOLERANCE = 1e-9


def _units(name: str, rate: int = 0) -> str:
    base = "m" if name in TRANSLATIONS else "rad"
    return base + ("", "/s", "/s^2")[rate]


def _force_unit(name: str) -> str:
    return "N" if name in TRANSLATIONS else "N m"


def foot_loads(model: HumanModel, q: np.ndarray, contact_forces: dict) -> dict[str, np.ndarray]:
    """Per-foot ground reaction columns (``grf.mot``) equivalent to the contact-point forces.

    Parameters
    ----------
    model : HumanModel
    q : ndarray, shape (frames, 11)
        Coordinates, m and rad.
    contact_forces : dict of str to ndarray (frames, 2)
        Force at each contact point (``"r_heel"`` ...), ground frame, N.

    Returns
    -------
    dict of str to ndarray (frames,)
        ``ground_force_{s}_vx/vy/vz`` (N), ``ground_force_{s}_px/py/pz`` (m, ground) and
        ``ground_torque_{s}_x/y/z`` (N m) for ``s`` = ``r``, ``l``.

    Notes
    -----
    With contact point ``i`` of a foot at ground position ``(x_i, y_i)`` carrying ``(F_xi, F_yi)``:
    resultant ``F = sum F_i``; point of application ``p = (x_c, 0, 0)`` with the centre of pressure
    ``x_c = sum F_yi x_i / sum F_yi`` (the mean of the ``x_i`` if the foot carries no vertical
    load); and the torque about z that makes the pair (F at p, T) equivalent to the point forces,
    ``T_z = sum_i (x_i - x_c) F_yi - (y_i - 0) F_xi`` (it is ``-sum y_i F_xi``, the friction times
    the penetration depth, whenever ``x_c`` is the centre of pressure). Force, point and torque are
    therefore exact, not an approximation, and the columns follow OpenSim's usual naming.
    """
    out = {}
    for side in ("r", "l"):
        points = [(f"{side}_{name}", point) for s, name, point in model.contact_points if s == side]
        pos = [model.point_kinematics(model.contact_body(side, key[2:]), point, q)[0] for key, point in points]
        forces = [np.asarray(contact_forces[key], dtype=float) for key, _ in points]
        fx = sum(f[:, 0] for f in forces)
        fy = sum(f[:, 1] for f in forces)
        mean_x = sum(p[:, 0] for p in pos) / len(pos)
        loaded = fy > 0.0
        cop = np.where(loaded, sum(f[:, 1] * p[:, 0] for f, p in zip(forces, pos)) / np.where(loaded, fy, 1.0),
                       mean_x)
        tz = sum((p[:, 0] - cop) * f[:, 1] - p[:, 1] * f[:, 0] for f, p in zip(forces, pos))
        zero = np.zeros(len(q))
        values = [fx, fy, zero, cop, zero, zero, zero, zero, tz]
        out.update(zip(grf_labels(side), values))
    return out


def resultant_loads(forces: dict, ground_moments: dict) -> dict[str, np.ndarray]:
    """``grf.mot`` columns of per-foot resultants given as force and moment about the ground origin.

    Parameters
    ----------
    forces : dict of str to ndarray (frames, 2)
        ``"r"``, ``"l"``: the foot's ground reaction, ground frame, N.
    ground_moments : dict of str to ndarray (frames,)
        ``"r"``, ``"l"``: its moment about the ground origin, N m.

    Returns
    -------
    dict of str to ndarray (frames,)
        The 18 columns of :func:`foot_loads`.

    Notes
    -----
    Where ``F_y > COP_MIN_FORCE_N`` the force acts at the centre of pressure on the ground line,
    ``p = (M_O / F_y, 0, 0)`` with no free torque; elsewhere at the origin with ``T_z = M_O``. Both
    are the same load: ``p_x F_y - p_y F_x + T_z = M_O``.
    """
    out = {}
    for side in ("r", "l"):
        fx, fy = np.asarray(forces[side], dtype=float).T
        moment = np.asarray(ground_moments[side], dtype=float)
        loaded = fy > COP_MIN_FORCE_N
        px = np.where(loaded, moment / np.where(loaded, fy, 1.0), 0.0)
        tz = np.where(loaded, 0.0, moment)
        zero = np.zeros(len(fx))
        out.update(zip(grf_labels(side), [fx, fy, zero, px, zero, zero, zero, zero, tz]))
    return out


def _json_default(value):
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.ndarray):
        return value.tolist()
    raise InputError("gait.solver", value, "JSON-serializable values (numbers, strings, lists, dicts)")


#: What :func:`save_gait` reads of a gait.
GAIT_ATTRIBUTES = ("model", "speed", "time", "q", "qd", "qdd", "moments", "contact_forces", "solver", "source",
                   "ground_moments", "scalars")


def gait_files(source: str, has_loads: bool, has_muscles: bool = False) -> tuple[str, ...]:
    """The files of a gait folder (module docstring): all of :data:`FILES`, less the
    ground-reaction files when the loads' points are not known, plus :data:`MUSCLE_FILE` for a
    muscle-driven gait."""
    files = FILES if source in CONTACT_MODEL_SOURCES or has_loads else tuple(f for f in FILES if f not in LOAD_FILES)
    return (*files, MUSCLE_FILE) if has_muscles else files


def save_gait(gait, directory) -> Path:
    """Write ``gait`` to ``directory`` atomically (layout in the module docstring).

    Parameters
    ----------
    gait : walkassist.gait.Gait
    directory : str or path-like
        A new directory, an empty one, or a previous gait directory (which is replaced).

    Returns
    -------
    Path
        The directory written.
    """
    if not all(hasattr(gait, name) for name in GAIT_ATTRIBUTES):
        raise InputError("gait", gait, "a walkassist.gait.Gait")
    if gait.time[0] != 0.0:
        raise InputError("gait.time[0]", float(gait.time[0]), "0.0 (the cycle starts at right-foot initial contact)")
    return replace_directory(directory, "gait.json", lambda tmp: _write_files(gait, tmp), "walkassist gait directory")


def _contact_keys(model: HumanModel, source: str, present) -> list[str]:
    """The contact-force keys a gait of ``source`` may have: the model's contact points, or one
    resultant per foot named after the source (any subset, in r, l order)."""
    if source in CONTACT_MODEL_SOURCES:
        return [f"{side}_{name}" for side, name, _ in model.contact_points]
    return [f"{side}_{source}" for side in ("r", "l") if f"{side}_{source}" in present]


def _write_files(gait, out: Path) -> None:
    model = gait.model
    names = model.coordinate_names
    keys = _contact_keys(model, gait.source, gait.contact_forces)
    if sorted(gait.contact_forces) != sorted(keys):
        allowed = (f"the model's contact points {keys}" if gait.source in CONTACT_MODEL_SOURCES
                   else f"per-foot resultants r_{gait.source}, l_{gait.source}")
        raise InputError("gait.contact_forces", sorted(gait.contact_forces), allowed)
    has_loads = gait.ground_moments is not None
    if has_loads and gait.source not in CONTACT_MODEL_SOURCES and len(keys) != 2:
        raise InputError("gait.ground_moments", "given", f"both feet's forces r_{gait.source}, l_{gait.source} with them")
    muscle_states = getattr(gait, "muscle_states", None)
    files = gait_files(gait.source, has_loads, muscle_states is not None)
    meta = {"format": FORMAT, "format_version": FORMAT_VERSION, "source": gait.source, "scalars": gait.scalars(),
            "model": model.to_dict(), "contact_points": keys, "files": list(files)}
    try:
        text = json.dumps(meta, indent=2, default=_json_default, allow_nan=False)
    except ValueError:
        raise InputError("gait.scalars()", "NaN or infinite values", "finite scalars (JSON has no NaN)") from None
    t = gait.time
    degrees = {n: (gait.q[:, k] if n in TRANSLATIONS else np.rad2deg(gait.q[:, k])) for k, n in enumerate(names)}
    write_mot(out / "kinematics.mot", t, degrees, in_degrees=True, name="kinematics")
    states = {}
    units = {}
    for prefix, array, rate in (("q", gait.q, 0), ("qd", gait.qd, 1), ("qdd", gait.qdd, 2)):
        for k, n in enumerate(names):
            states[f"{prefix}_{n}"] = array[:, k]
            units[f"{prefix}_{n}"] = _units(n, rate)
    write_table(out / "states.csv", t, states, units, "states (lossless, SI)")
    write_table(out / "moments.csv", t, dict(zip(names, gait.moments.T)),
                {n: _force_unit(n) for n in names}, "generalized forces (pelvis residuals, joint moments)")
    write_table(out / "powers.csv", t, dict(zip(names, (gait.moments * gait.qd).T)),
                dict.fromkeys(names, "W"), "generalized powers tau_i * qd_i")
    contact = {}
    for key in keys:
        contact[f"{key}_Fx"], contact[f"{key}_Fy"] = np.asarray(gait.contact_forces[key], float).T
    write_table(out / "contact_forces.csv", t, contact, dict.fromkeys(contact, "N"), "contact-point forces, ground frame")
    if gait.source in CONTACT_MODEL_SOURCES:
        loads = foot_loads(model, gait.q, gait.contact_forces)
    elif has_loads:
        loads = resultant_loads({s: gait.contact_forces[f"{s}_{gait.source}"] for s in "rl"}, gait.ground_moments)
    if "grf.mot" in files:
        write_mot(out / "grf.mot", t, loads, in_degrees=False, name="grf")
        write_external_loads(out / "external_loads.xml", "grf.mot")
    write_osim(model, out / "model.osim", muscles=model.muscles)
    if muscle_states is not None:
        _write_muscles(out / MUSCLE_FILE, gait)
    (out / "gait.json").write_text(text + "\n", encoding="utf-8")


def _write_muscles(path: Path, gait) -> None:
    names = gait.model.muscles.muscle_names
    columns, units = {}, {}
    for state in MUSCLE_STATES:
        for k, unit in enumerate(names):
            columns[f"{state}_{unit}"] = gait.muscle_states[state][:, k]
            units[f"{state}_{unit}"] = MUSCLE_STATE_UNITS[state]
    outputs = gait.muscle_outputs()
    for label, rows, unit in (("force", outputs.tendon_forces, "N"), ("metabolic_power", outputs.metabolic_power, "W")):
        for k, name in enumerate(names):
            columns[f"{label}_{name}"] = np.asarray(rows[k], float)
            units[f"{label}_{name}"] = unit
    columns["metabolic_power_total"] = np.asarray(outputs.metabolic_power_total, float).ravel()
    units["metabolic_power_total"] = "W"
    write_table(path, gait.time, columns, units, "muscle variables (activation ... activation_rate), tendon forces, "
                "metabolic power")


def _read_muscles(path: Path, model: HumanModel, time: np.ndarray) -> dict:
    if model.muscles is None:
        raise InputError(str(path), "present", "no muscles.csv for a torque-driven model (gait.json model)")
    names = model.muscles.muscle_names
    table = read_table(path, [f"{s}_{n}" for s in MUSCLE_STATES for n in names], 3)
    if len(table.time) != len(time) or np.any(table.time != time):
        raise InputError(table.path, "a time column different from states.csv", "the same frames as states.csv")
    return {s: table.columns([f"{s}_{n}" for n in names]) for s in MUSCLE_STATES}


def _read_meta(path: Path) -> dict:
    try:
        meta = json.loads(path.read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:
        raise InputError(f"{path} line {err.lineno}, column {err.colno}", err.msg, "valid JSON") from None
    except UnicodeDecodeError:
        raise InputError(str(path), "binary content", "a UTF-8 JSON file") from None
    non_finite = first_non_finite(meta)
    if non_finite is not None:
        raise InputError(f"{path}: {non_finite[0]}", non_finite[1], "a finite number (no NaN or Infinity)")
    if not isinstance(meta, dict) or meta.get("format") != FORMAT:
        raise InputError(f"{path}: format", meta.get("format") if isinstance(meta, dict) else meta, repr(FORMAT))
    if meta.get("format_version") not in READABLE_VERSIONS:
        raise InputError(f"{path}: format_version", meta.get("format_version"),
                         " or ".join(str(v) for v in READABLE_VERSIONS))
    source = meta.setdefault("source", "predicted")
    if source not in SOURCES or (meta["format_version"] == 1 and source != "predicted"):
        raise InputError(f"{path}: source", source, f"one of {', '.join(SOURCES)}")
    for key in ("scalars", "model", "contact_points"):
        if key not in meta:
            raise InputError(f"{path}: {key}", "missing", f"a {key!r} entry")
    return meta


def _osim_bodies(path: Path) -> dict[str, tuple[float, ...]]:
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as err:
        line, column = err.position
        raise InputError(f"{path} line {line}, column {column + 1}", str(err), "well-formed XML") from None
    bodies = {}
    for body in root.iter("Body"):
        try:
            values = [float(body.findtext("mass"))] + [float(v) for v in body.findtext("mass_center").split()]
            values += [float(v) for v in body.findtext("inertia").split()]
        except (TypeError, ValueError):
            raise InputError(f"{path}: body {body.get('name')!r}", "unreadable mass properties",
                             "<mass>, <mass_center> and <inertia> numbers") from None
        bodies[body.get("name")] = tuple(values)
    return bodies


def read_gait_fields(directory) -> dict:
    """Read a gait directory written by :func:`save_gait`: the arguments of ``Gait(**fields)``.

    Parameters
    ----------
    directory : str or path-like

    Returns
    -------
    dict
        ``model``, ``speed``, ``time``, ``q``, ``qd``, ``qdd``, ``moments``, ``contact_forces``,
        ``solver``, ``source``, ``ground_moments``, ``muscle_states``: equal to the saved gait's (the arrays bit for
        bit from the lossless CSV files, the model rebuilt from ``gait.json``; the ground moments
        of measured data to rounding, from ``grf.mot``).

    Raises
    ------
    InputError
        Missing directory or files; a file that fails its reader's checks (in the tables: a NaN or
        inf, named by file, line and column; in gait.json: by key); files that do not
        belong together: model parameters the rebuilt model does not reproduce, a ``model.osim``
        whose bodies differ from that model, tables whose times or columns differ, or
        ``kinematics.mot``/``powers.csv``/``grf.mot`` inconsistent with the states.
    """
    d = Path(directory)
    if not d.is_dir():
        raise InputError(str(d), "not a directory", "an existing gait directory written by save_gait")
    if not (d / "gait.json").is_file():
        raise InputError(str(d), "missing files gait.json", f"a gait directory with {', '.join(FILES)}")
    meta = _read_meta(d / "gait.json")
    source = meta["source"]
    files = gait_files(source, "grf.mot" in meta.get("files", FILES), MUSCLE_FILE in meta.get("files", ()))
    missing = [f for f in files if not (d / f).is_file()]
    if missing:
        raise InputError(str(d), f"missing files {', '.join(missing)}", f"a gait directory with {', '.join(files)}")
    model = HumanModel.from_dict(meta["model"], f"{d / 'gait.json'}: model")
    names = model.coordinate_names
    keys = _contact_keys(model, source, meta["contact_points"])
    if meta["contact_points"] != keys:
        raise InputError(f"{d / 'gait.json'}: contact_points", meta["contact_points"],
                         f"the model's {keys}" if source in CONTACT_MODEL_SOURCES
                         else f"a subset of ['r_{source}', 'l_{source}']")

    states = read_table(d / "states.csv", [f"{p}_{n}" for p in ("q", "qd", "qdd") for n in names], 3)
    time = states.time.copy()
    q, qd, qdd = (states.columns([f"{p}_{n}" for n in names]) for p in ("q", "qd", "qdd"))
    moments_t = read_table(d / "moments.csv", names, 3)
    powers_t = read_table(d / "powers.csv", names, 3)
    contact_t = read_table(d / "contact_forces.csv", [f"{k}_F{a}" for k in keys for a in "xy"], 3)
    kin = read_mot(d / "kinematics.mot", names, 3)
    tables = [moments_t, powers_t, contact_t, kin]
    grf = read_mot(d / "grf.mot", grf_labels("r") + grf_labels("l"), 3) if "grf.mot" in files else None
    if grf is not None:
        tables.append(grf)
    for table in tables:
        if len(table.time) != len(time) or np.any(table.time != time):
            raise InputError(table.path, "a time column different from states.csv", "the same frames as states.csv")
    moments = moments_t.columns(names)
    contact = {k: contact_t.columns([f"{k}_Fx", f"{k}_Fy"]) for k in keys}

    _check_close(kin.path, kin.coordinates(names), q, KINEMATICS_TOLERANCE, "the coordinates of states.csv")
    _check_close(powers_t.path, powers_t.columns(names), moments * qd, 0.0, "moments.csv times the speeds")
    ground_moments = None
    if source in CONTACT_MODEL_SOURCES:
        resultants = foot_loads(model, q, contact)
        _check_close(grf.path, grf.columns(list(resultants)), np.column_stack(list(resultants.values())),
                     KINEMATICS_TOLERANCE, "the per-foot resultants of contact_forces.csv")
    elif grf is not None:
        ground_moments = {}
        for side in ("r", "l"):
            fx, fy, _, px, py, _, _, _, tz = grf.columns(grf_labels(side)).T
            _check_close(grf.path, np.column_stack([fx, fy]), contact[f"{side}_{source}"], 0.0,
                         "the forces of contact_forces.csv")
            ground_moments[side] = px * fy - py * fx + tz
    if grf is not None:
        datafile, forces = read_external_loads(d / "external_loads.xml")
        if datafile != "grf.mot" or sorted(f.applied_to_body for f in forces) != ["foot_l", "foot_r"]:
            raise InputError(str(d / "external_loads.xml"), f"datafile {datafile!r}, bodies "
                             f"{[f.applied_to_body for f in forces]}", "datafile grf.mot, one force on each of foot_r, foot_l")
    expected = {b.name: (b.mass, b.com[0], b.com[1], 0.0, b.inertia, b.inertia, b.inertia, 0.0, 0.0, 0.0)
                for b in model.tree.bodies}
    if _osim_bodies(d / "model.osim") != expected:
        raise InputError(str(d / "model.osim"), "bodies or mass properties different from gait.json's model",
                         "the model.osim written with this gait")
    scalars = meta["scalars"]
    return {"model": model, "speed": float(scalars["speed_m_s"]), "time": time, "q": q, "qd": qd, "qdd": qdd,
            "moments": moments, "contact_forces": contact, "solver": dict(scalars.get("solver") or {}),
            "source": source, "ground_moments": ground_moments,
            "muscle_states": _read_muscles(d / MUSCLE_FILE, model, time) if MUSCLE_FILE in files else None}


def _check_close(path: str, actual: np.ndarray, expected: np.ndarray, rtol: float, what: str) -> None:
    scale = np.maximum(np.abs(expected).max(axis=0), 1.0)
    err = np.abs(actual - expected) / scale
    if np.any(err > rtol):
        row, col = np.unravel_index(int(np.argmax(err)), err.shape)
        raise InputError(f"{path}, data row {row + 1}, column {col + 2}", actual[row, col],
                         f"{what} ({expected[row, col]!r}, relative tolerance {rtol:g})")
