"""Design results on disk: the placement folder (step 1), ``stiffness.json`` (step 2) and
``evaluation.json`` (a design worn on a gait, :func:`walkassist.optimize.evaluate_design`).

Placement folder (:func:`save_placement`, ``PlacementResult.save``)
-------------------------------------------------------------------
``placement.json``
    Format name and version, ``PlacementResult.as_dict()`` (u-v design, bodies and body-frame
    attachment points ``point1_m``/``point2_m`` in m, free lengths in m, stiffness in N/m,
    objective without/with the device in W and W/kg, reduction in %, evaluations, every
    restart's optimum), the model parameters ``model.to_dict()`` and a fingerprint of the gait
    (speed, frames, stride time and the SHA-256 of its time grid and states).
``moments.csv``, ``powers.csv``
    The assisted gait: the 11 generalized forces the human must still produce with the device,
    ``tau_human = tau_gait + sum_s F_s (dl_s/dq)^T`` (N, N m), and ``tau_human,i qd_i`` (W), on
    the gait's time grid, in the format of the gait folder's files of the same names.
``device.csv``
    Per leg ``<name>_length`` (m), ``_lengthening_speed`` (m/s), ``_force`` (N), ``_power``
    (W, delivered to the body) and ``_energy`` (J) of each spring over the gait.
``model_with_device.osim``
    The gait's model plus one OpenSim ``PathSpring`` per leg (stiffness K, resting length l_s
    of that leg, dissipation 0, path points at the attachment points).

``stiffness.json`` (:func:`save_stiffness`, read back by :func:`~.stiffness.load_stiffness`)
-------------------------------------------------------------------------------
Format name and version plus ``StiffnessResult.as_dict()``: the placement ``u1, v1_m, u2,
v2_m``, per speed the speed-specific stiffness (N/m), ``d_s`` and free length of each leg (m),
and the general stiffness and one free length (m) with its ``d_s_equivalent`` per speed.

``evaluation.json`` (:func:`save_evaluation`)
---------------------------------------------
Format name and version plus ``DesignEvaluation.as_dict()``: the design as worn (bodies,
body-frame points in m, stiffness in N/m, free lengths in m) and Eq. 2 without and with it (W,
W/kg, per joint, reduction in %).

Every number is written with ``repr`` (exact round trip). The folder is written into a hidden
temporary sibling directory and renamed into place (as :func:`walkassist.gait.data.storage.save_gait`),
so an interrupted save leaves the previous result or nothing, never a partial folder. The writers
take the result objects; the readers that return them are beside their classes
(:func:`~.placement.load_placement`, :func:`~.stiffness.load_stiffness`), on the checks here.
"""

from __future__ import annotations

import hashlib
import json
import math
from pathlib import Path

import numpy as np

from ..core.atomic import replace_directory
from ..device.assist import assist
from ..device.design import D_S_RANGE
from ..device.design_space import U_RANGE, V_RANGE
from ..core.checks import finite_number
from ..errors import InputError
from ..formats import write_table
from ..formats.tables import TRANSLATIONS
from ..model.opensim import write_osim

PLACEMENT_FORMAT = "walkassist placement"
STIFFNESS_FORMAT = "walkassist stiffness"
EVALUATION_FORMAT = "walkassist evaluation"
FORMAT_VERSION = 1
PLACEMENT_FILES = ("placement.json", "moments.csv", "powers.csv", "device.csv", "model_with_device.osim")
#: Keys every placement.json must hold (with the body-frame points and the model, so that a record
#: can be checked against the body it was designed on).
PLACEMENT_KEYS = ("format", "format_version", "speed_m_s", "stiffness_N_per_m", "u1", "v1_m", "u2", "v2_m", "d_s",
                  "body1", "body2", "point1_m", "point2_m", "free_length_m", "free_length_left_m",
                  "objective_baseline_W", "objective_assisted_W", "reduction_pct", "evaluations", "model", "gait")
#: Keys every stiffness.json must hold (the designs are checked by :func:`check_stiffness_record`).
STIFFNESS_KEYS = ("format", "format_version", "placement", "speed_specific", "general")
#: Attachment points stored in placement.json must reproduce the u-v map of its model to this, m.
POINT_TOLERANCE_M = 1e-12


def gait_fingerprint(gait) -> dict:
    """Identity of a gait: speed (m/s), frames, stride time (s) and SHA-256 of time, q, qd, qdd.

    Notes
    -----
    The hash covers the little-endian float64 bytes of ``time, q, qd, qdd``; a gait saved and
    loaded by :mod:`walkassist.gait.data.storage` is bit-identical, so it keeps its fingerprint.
    """
    digest = hashlib.sha256()
    for array in (gait.time, gait.q, gait.qd, gait.qdd):
        digest.update(np.ascontiguousarray(array, dtype="<f8").tobytes())
    return {"speed_m_s": float(gait.speed), "frames": int(len(gait.time)), "stride_time_s": gait.stride_time,
            "sha256": digest.hexdigest()}


def _model_record(model) -> dict:
    """``model.to_dict()`` as JSON reads it back (tuples become lists)."""
    return json.loads(json.dumps(model.to_dict()))


def same_model(record, model) -> bool:
    """Whether ``record`` (a ``model.to_dict()``, as built or as JSON reads it back) holds ``model``'s parameters."""
    return json.loads(json.dumps(record)) == _model_record(model)


def check_model(field: str, record: dict, model) -> None:
    """Raise :class:`InputError` naming ``field`` unless ``record`` is ``model.to_dict()``."""
    ours = _model_record(model)
    if record != ours:
        keys = sorted(k for k in set(ours) | set(record) if ours.get(k) != record.get(k)) if isinstance(record, dict) \
            else ["(not a dict)"]
        raise InputError(field, f"model parameters that differ in {', '.join(keys)}",
                         "the parameters of the gait's model (a placement found for another body does not apply)")


def _json_text(record: dict, field: str) -> str:
    try:
        return json.dumps(record, indent=2, allow_nan=False) + "\n"
    except ValueError:
        raise InputError(field, "NaN or infinite values", "finite numbers (JSON has no NaN)") from None


def placement_record(result) -> dict:
    """The content of ``placement.json`` for a :class:`PlacementResult` that knows its gait."""
    if result.gait is None:
        raise InputError("placement.gait", None, "the Gait the placement was optimized on (optimize_placement sets it)")
    return {"format": PLACEMENT_FORMAT, "format_version": FORMAT_VERSION, **result.as_dict(),
            "model": result.gait.model.to_dict(), "gait": gait_fingerprint(result.gait),
            "files": list(PLACEMENT_FILES)}


def save_placement(result, directory) -> Path:
    """Write the placement folder of ``result`` (layout in the module docstring), atomically.

    Parameters
    ----------
    result : PlacementResult
        With ``result.gait`` set (as :func:`optimize_placement` returns it).
    directory : str or path-like
        New, empty, or a previous placement folder (replaced).

    Returns
    -------
    Path
    """
    gait = result.gait
    record = placement_record(result)
    text = _json_text(record, "placement")
    springs = result.springs()
    assisted = assist(gait, springs)
    names = gait.model.coordinate_names
    force_units = {n: "N" if n in TRANSLATIONS else "N m" for n in names}

    def write(out: Path) -> None:
        write_table(out / "moments.csv", gait.time, dict(zip(names, assisted.moments.T)), force_units,
                    "generalized forces with the device (pelvis residuals, human joint moments)")
        write_table(out / "powers.csv", gait.time, dict(zip(names, (assisted.moments * gait.qd).T)),
                    dict.fromkeys(names, "W"), "generalized powers tau_i * qd_i with the device")
        columns, units = {}, {}
        for state in assisted.states:
            for key, unit in (("length", "m"), ("lengthening_speed", "m/s"), ("force", "N"), ("power", "W"),
                              ("energy", "J")):
                columns[f"{state.spring.name}_{key}"] = getattr(state, key)
                units[f"{state.spring.name}_{key}"] = unit
        write_table(out / "device.csv", gait.time, columns, units, "spring length, speed, tension, power, energy")
        write_osim(gait.model, out / "model_with_device.osim", devices=springs)
        (out / "placement.json").write_text(text, encoding="utf-8")

    return replace_directory(directory, "placement.json", write)


def save_stiffness(result, directory) -> Path:
    """Write ``stiffness.json`` (format name, version and ``StiffnessResult.as_dict()``) atomically.

    Parameters
    ----------
    result : StiffnessResult
    directory : str or path-like
        New, empty, or a previous step-2 folder (replaced).
    """
    return _save_record(directory, "stiffness.json", STIFFNESS_FORMAT, result.as_dict(), "stiffness")


def _save_record(directory, filename: str, format_name: str, content: dict, field: str) -> Path:
    """Write ``directory/filename``: the format name and version plus ``content``, as JSON, atomically
    (``directory`` new, empty, or a previous folder holding ``filename``, which is replaced)."""
    text = _json_text({"format": format_name, "format_version": FORMAT_VERSION, **content}, field)
    return replace_directory(directory, filename, lambda out: (out / filename).write_text(text, encoding="utf-8"))


def check_number(field: str, value, low: float, high: float, unit: str = "", open_low: bool = False) -> float:
    """A finite number of a file in ``[low, high]`` (``(low, high]`` with ``open_low``), else
    :class:`InputError` naming ``field``."""
    interval = f"({low}, {high}]" if open_low else f"[{low}, {high}]"
    return finite_number(field, value, low, high, f"a finite number in {interval}{unit}", open_low=open_low)


def read_record(path, field: str, filename: str, command: str, keys, format_name: str) -> tuple[Path, dict]:
    """Read the JSON object ``filename`` (``path`` is the file or its folder) and check that it holds
    ``keys`` and is of format ``format_name`` and version :data:`FORMAT_VERSION`.

    Returns
    -------
    path : Path
        The file read.
    record : dict

    Raises
    ------
    InputError
        Naming the file (and the line and column of a JSON syntax error, or the missing keys).
    """
    p = Path(path)
    if p.is_dir():
        p = p / filename
    if not p.is_file():
        raise InputError(field, str(p), f"an existing {filename} (from `{command}`)")
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
    except json.JSONDecodeError as err:
        raise InputError(f"{p} line {err.lineno}, column {err.colno}", err.msg, "valid JSON") from None
    except UnicodeDecodeError:
        raise InputError(str(p), "binary content", "a UTF-8 JSON file") from None
    if not isinstance(data, dict):
        raise InputError(str(p), type(data).__name__, f"a JSON object ({filename})")
    missing = [k for k in keys if k not in data]
    if missing:
        raise InputError(f"{p}: {', '.join(missing)}", "missing", f"the keys of a {filename} from `{command}`")
    if data["format"] != format_name:
        raise InputError(f"{p}: format", data["format"], repr(format_name))
    if data["format_version"] != FORMAT_VERSION:
        raise InputError(f"{p}: format_version", data["format_version"], str(FORMAT_VERSION))
    return p, data


def check_placement_uv(prefix: str, record: dict) -> None:
    """``u1``, ``u2`` in [0, 1] and ``v1_m``, ``v2_m`` in [-0.05, 0.05] m, else :class:`InputError`
    naming ``prefix + key``."""
    for key in ("u1", "u2"):
        check_number(f"{prefix}{key}", record[key], *U_RANGE)
    for key in ("v1_m", "v2_m"):
        check_number(f"{prefix}{key}", record[key], *V_RANGE, " m")


def _entry(container, key: str, field: str, kind: type = dict):
    """``container[key]``, which must exist and be a ``kind``, else :class:`InputError` naming ``field``."""
    if not isinstance(container, dict) or key not in container:
        raise InputError(field, "missing", "the keys of a stiffness.json from `walkassist optimize-stiffness`")
    value = container[key]
    if not isinstance(value, kind):
        raise InputError(field, value, f"a JSON {'object' if kind is dict else 'array'}")
    return value


def check_stiffness_record(record, where: str = "stiffness") -> dict:
    """Check the designs of a ``stiffness.json`` record (:func:`load_stiffness`, ``StiffnessResult.as_dict()``).

    Parameters
    ----------
    record : dict
    where : str
        Names the record in error messages (the file, or ``"design"``).

    Returns
    -------
    dict
        ``record`` itself.

    Raises
    ------
    InputError
        Naming ``where`` and the key: ``placement`` with ``u1``, ``u2`` in [0, 1] and ``v1_m``,
        ``v2_m`` in [-0.05, 0.05] m; ``speed_specific`` a list of designs with ``speed_m_s`` > 0,
        ``stiffness_N_per_m`` >= 0, ``d_s`` in [-1, 1], ``free_length_m`` and
        ``free_length_left_m`` > 0 (m); ``general`` with ``stiffness_N_per_m`` >= 0,
        ``free_length_m`` > 0 and ``per_speed`` a list with ``speed_m_s`` > 0 and a finite
        ``d_s_equivalent``.
    """
    placement = _entry(record, "placement", f"{where}: placement")
    for key in ("u1", "v1_m", "u2", "v2_m"):
        _entry(placement, key, f"{where}: placement.{key}", object)
    check_placement_uv(f"{where}: placement.", placement)
    for i, design in enumerate(_entry(record, "speed_specific", f"{where}: speed_specific", list)):
        name = f"{where}: speed_specific[{i}]"
        checks = (("speed_m_s", 0.0, " m/s", True), ("stiffness_N_per_m", 0.0, " N/m", False),
                  ("free_length_m", 0.0, " m", True), ("free_length_left_m", 0.0, " m", True))
        for key, low, unit, open_low in checks:
            check_number(f"{name}.{key}", _entry(design, key, f"{name}.{key}", object), low, math.inf, unit, open_low)
        check_number(f"{name}.d_s", _entry(design, "d_s", f"{name}.d_s", object), *D_S_RANGE)
    general = _entry(record, "general", f"{where}: general")
    check_number(f"{where}: general.stiffness_N_per_m", _entry(general, "stiffness_N_per_m",
            f"{where}: general.stiffness_N_per_m", object), 0.0, math.inf, " N/m")
    check_number(f"{where}: general.free_length_m", _entry(general, "free_length_m", f"{where}: general.free_length_m",
            object), 0.0, math.inf, " m", open_low=True)
    for i, entry in enumerate(_entry(general, "per_speed", f"{where}: general.per_speed", list)):
        name = f"{where}: general.per_speed[{i}]"
        check_number(f"{name}.speed_m_s", _entry(entry, "speed_m_s", f"{name}.speed_m_s", object), 0.0, math.inf,
                " m/s", open_low=True)
        check_number(f"{name}.d_s_equivalent", _entry(entry, "d_s_equivalent", f"{name}.d_s_equivalent", object),
                -math.inf, math.inf)
    return record


def save_evaluation(evaluation, directory) -> Path:
    """Write ``evaluation.json`` (format name, version and ``DesignEvaluation.as_dict()``) atomically.

    Parameters
    ----------
    evaluation : DesignEvaluation
    directory : str or path-like
        New, empty, or a previous evaluation folder (replaced).
    """
    return _save_record(directory, "evaluation.json", EVALUATION_FORMAT, evaluation.as_dict(), "evaluation")


__all__ = ["EVALUATION_FORMAT", "FORMAT_VERSION", "PLACEMENT_FILES", "PLACEMENT_FORMAT", "PLACEMENT_KEYS",
           "STIFFNESS_FORMAT", "STIFFNESS_KEYS", "check_model", "check_number", "check_placement_uv",
           "check_stiffness_record", "gait_fingerprint", "placement_record", "read_record", "same_model",
           "save_evaluation", "save_placement", "save_stiffness"]
