"""The paper's study as stages: gaits by speed continuation, step-1 placement, step-2 stiffness, report.

Each builder maps a :class:`~walkassist.study.config.StudyConfig` to its
:class:`~walkassist.study.stages.Stage` objects; :data:`PIPELINE_BUILDERS` lists them in pipeline
order (the body-model stage comes first, from :mod:`walkassist.study`). The folder layout and the
summary schema are documented in ``docs/outputs.md``.

Notes
-----
**Gaits.** Every speed is predicted from the body's default starts
(:func:`walkassist.gait.problems.starts.default_starts`; torque-driven: the tracking solution of the
Bovi 2011 angles and pelvis tilt with trunk and head upright, and with the upper body free, the
free-pelvis start if neither converges; muscle-driven: the torque-driven twin's gait and the upright
tracking) in its stage ``gait_<v>``, which keeps the lower NLP objective
(the problem has several local optima and neither start always reaches the better one,
docs/gait.md). The starts of a speed run one after the other in the
stage's process, sharing the prediction NLP (its construction costs about as much as a solve);
the speeds are independent and run in parallel when the study has several jobs. By default
(``[gait] continuation = false``) ``gait_<v>`` equals ``walkassist gait --speed V`` for the
same body and settings. With ``continuation = true`` the speed nearest
:data:`walkassist.gait.predict.CONTINUATION_START_M_S` (1.3 m/s; ties go to the lower speed) is taken first; every
other speed is also solved from the gait at the nearest speed already solved (visiting speeds
in order of ``|v - 1.3|``), whose stage is then upstream, so the fingerprint follows the whole
chain. These are the solves of :func:`walkassist.gait.predict_speeds`. The results do not
depend on the number of jobs (IPOPT runs single-threaded and deterministically in every
process).

**Settings mapping.** Every ``[gait]`` key except ``speeds_m_s`` and ``continuation`` is a field of
:class:`~walkassist.gait.PredictSettings` or of its
:class:`~walkassist.gait.CollocationSettings` of the same name (``nodes``, ``max_iterations``,
``tolerance``, and any regularization key added to the configuration later); a key that is
neither raises :class:`~walkassist.errors.InputError` rather than being silently ignored.
"""

from __future__ import annotations

import functools
import json
from dataclasses import fields
from pathlib import Path

from ..core.labels import speed_key, speed_label
from ..device import assist
from ..errors import InputError
from ..formats import write_table
from ..formats.tables import TRANSLATIONS
from ..gait import CollocationSettings, Gait, PredictSettings, normative, predict_best, predict_optima, validate
from ..gait.data.result import METABOLIC_SCALARS
from ..gait.problems.multistart import continuation_plan
from ..gait.problems.starts import default_starts
from ..optimize import (load_placement, load_stiffness, optimize_stiffness, placement_table,
                        stiffness_sensitivity, transfer_table)
from ..optimize.landscape import landscape_from_dict, landscape_of_placement, placement_landscape
from ..optimize.placement import placement_at_bounds
from ..optimize.stiffness import designs_at_bounds
from ..report import write_report
from ..report.codesign import write_codesign_report
from ..report.figures import (STUDY_FIGURES, bovi_figure_name, fig_bovi, fig_landscape, make_figures, save_figure,
                               stick_animation)
from .codesign import codesign, prior_sweep
from .config import SPREAD_GAIT_KEYS
from .results import load_study_results
from .spread import (DESIGN_SPREAD, SPREAD_FILE, SPREAD_PLACEMENT, design_spread_stage, design_spread_summary,
                     spread_placement_stage)
from .stages import Stage, StageContext, read_marker

#: Stiffness factors of the step-1 sensitivity study (half and double the fixed stiffness).
SENSITIVITY_FACTORS = (0.5, 2.0)
#: The initial-guess parameter of a gait stage that has only its normative starts.
NORMATIVE = "normative (Bovi 2011 tracking)"
#: ``[gait]`` keys that shape the study rather than each solve (not PredictSettings fields).
STUDY_ONLY_GAIT_KEYS = ("speeds_m_s", "continuation", "source", *SPREAD_GAIT_KEYS)
DESIGNS = ("speed_specific", "general")
#: The stage holding the normative adult's gait at every study speed (one sub-folder per speed).
NORMATIVE_GAITS = "normative_gaits"
#: The design landscape's file, in the landscape stages (and in the step-1 stages that make it).
LANDSCAPE_FILE = "landscape.json"
#: Prefix of the stages that design on the normative gaits (``normative_placement`` ...).
NORMATIVE_PREFIX = "normative_"


# ------------------------------------------------------------------------------------ names
def gait_stage_name(speed: float) -> str:
    """Folder of the gait at ``speed``: ``gait_1.30``."""
    return f"gait_{speed_label(speed)}"



def study_plan(config) -> list[tuple[float, float | None]]:
    """:func:`continuation_plan` of a configuration's ``[gait]`` speeds and ``continuation`` switch."""
    return continuation_plan(config.gait.speeds_m_s, config.gait.continuation)


def predict_settings(gait_config):
    """:class:`~walkassist.gait.PredictSettings` from a ``[gait]`` configuration (module Notes).

    Raises
    ------
    InputError
        If a ``[gait]`` key is neither a PredictSettings nor a CollocationSettings field.
    """
    predict_fields = {f.name: f for f in fields(PredictSettings) if f.name != "collocation"}
    collocation_fields = {f.name: f for f in fields(CollocationSettings)}
    top, collocation = {}, {}
    for key, value in gait_config.model_dump().items():
        if key in STUDY_ONLY_GAIT_KEYS:
            continue
        if isinstance(value, list):
            value = tuple(value)
        if key in predict_fields:
            top[key] = value
        elif key in collocation_fields:
            collocation[key] = value
        else:
            raise InputError(f"gait.{key}", value, "a field of walkassist.gait.PredictSettings or CollocationSettings: "
                             + ", ".join(sorted({*predict_fields, *collocation_fields})))
    return PredictSettings(collocation=CollocationSettings(**collocation), **top)


def _gait_keys(config) -> tuple[str, ...]:
    return tuple(f"gait.{k}" for k in type(config.gait).model_fields if k not in STUDY_ONLY_GAIT_KEYS)


def _write_json(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def _read_json(path: Path):
    return json.loads(Path(path).read_text(encoding="utf-8"))


# ------------------------------------------------------------------------------------- gaits
def _gait_stage(context: StageContext) -> None:

    config = context.config
    speed, source = context.params["speed_m_s"], context.params["initial_guess"]
    model, settings = config.model.human_model(), predict_settings(config.gait)
    # predict(model, speed)'s solves (predict_best's defaults) with any continuation start first; one
    # process: the starts share the prediction NLP (built once); the study runs speeds in parallel
    starts = list(default_starts(model))
    if source != NORMATIVE:
        starts.insert(0, Gait.load(context.upstream[source]))
    if context.params.get("optima"):  # the same solves; every distinct optimum saved for the design spread
        predict_optima(model, speed, starts, settings=settings, processes=1, restarts=config.gait.restarts,
                       cache=context.cache).save(context.out)
        return
    gait = predict_best(model, speed, starts, settings=settings, processes=1, restarts=config.gait.restarts,
                        cache=context.cache)
    gait.save(context.out)
    validate(gait).write(context.out)


def _gait_summary(directory: Path) -> dict:
    scalars = _read_json(directory / "gait.json")["scalars"]
    validation = _read_json(directory / "validation.json")
    solver = scalars.get("solver", {})
    entry = {k: scalars[k] for k in ("speed_m_s", "stride_time_s", "stride_length_m", "cadence_steps_per_min",
                                     "stance_fraction", "objective_W", "objective_W_per_kg", "max_pelvis_residual")}
    # the metabolic cost of a muscle-driven gait (None for the others; absent in older gait folders)
    entry.update({k: scalars.get(k) for k in METABOLIC_SCALARS})
    entry.update({"solver_status": solver.get("status"), "iterations": solver.get("iterations"),
                  "validation_passed": validation["passed"], "validation_failures": validation["failures"],
                  "kinetics_passed": validation["kinetics_passed"], "kinetics_failures": validation["kinetics_failures"]})
    return {"gaits": {speed_key(scalars["speed_m_s"]): entry}}


def _normative_gait_stage(context: StageContext) -> None:

    model = context.config.model.human_model()
    for speed in context.params["speeds_m_s"]:
        gait = normative(model, speed)
        folder = context.out / gait_stage_name(speed) if context.params["per_speed_folders"] else context.out
        gait.save(folder)
        validate(gait).write(folder)


def gait_stages(config) -> list[Stage]:
    """One stage ``gait_<v>`` per speed, in solve order (module Notes).

    Each solves its speed from the body's default starts (:func:`walkassist.gait.problems.starts.default_starts`)
    (with continuation also from ``gait_<source>``) and keeps the lowest NLP objective; it writes
    the :class:`~walkassist.gait.Gait` (``gait.save``: gait.json, kinematics.mot, moments.csv, ...;
    every start's objective in ``gait.json``) plus ``validation.json`` and ``validation.txt``
    (comparison with Bovi 2011). With ``[gait] source = "normative"`` each writes the normative
    adult's gait at its speed instead (:func:`walkassist.gait.normative`, no solve).
    """
    if config.gait.source == "normative":
        return [Stage(gait_stage_name(v), _normative_gait_stage, sections=("model", "gait.source"), upstream=("model",),
                      params={"speeds_m_s": [v], "per_speed_folders": False},
                      label=f"normative gait {speed_label(v)} m/s (Bovi 2011)", summarize=_gait_summary)
                for v in sorted(config.gait.speeds_m_s)]
    # restarts at 0 stay out of the fingerprint: a study without the key keeps its stages (config_hash)
    restarts = ("gait.restarts",) if config.gait.restarts else ()
    sections = ("model", "gait.source", *_gait_keys(config), *restarts)
    optima = {"optima": True} if spreads_design(config) else {}
    stages = []
    for speed, source in _gait_stage_order(config):
        upstream, label = ("model",), f"gait {speed_label(speed)} m/s (two normative starts)"
        if source is not None:
            upstream += (gait_stage_name(source),)
            label = f"gait {speed_label(speed)} m/s (two normative starts and the gait at {speed_label(source)} m/s)"
        stages.append(Stage(
            gait_stage_name(speed), _gait_stage, sections=sections, upstream=upstream,
            params={"speed_m_s": speed, "initial_guess": NORMATIVE if source is None else gait_stage_name(source),
                    **optima},
            label=label, summarize=_gait_summary))
    return stages


def _gait_stage_order(config) -> list[tuple[float, float | None]]:
    """The gait stages' order in the stage list, which the runner starts first come first: with
    continuation the solve order (:func:`study_plan`); without, the placement speed first (step 1
    waits for it), then the others slowest walk first, the slowest to predict (measured 2026-12-24
    on the default study, 2 jobs: 0.9 m/s 16.7 s against 8.6-12.6 s at 1.1-1.5 m/s; started last, it
    held the study's end back by about 4 s). Independent stages: the results do not depend on it."""
    plan = study_plan(config)
    if config.gait.continuation:
        return plan
    return sorted(plan, key=lambda item: (item[0] != config.placement.speed_m_s, item[0]))


def spreads_design(config) -> bool:
    """Whether the study designs on several gait optima (predicted gaits, ``[gait] optima_margin_pct`` > 0;
    :mod:`.spread`): each gait stage then also saves every distinct optimum (``optima.json``)."""
    return config.gait.source == "predicted" and config.gait.optima_margin_pct > 0


def gait_folder(context: StageContext, speed: float) -> Path:
    """The gait folder at ``speed`` of the gaits a stage designs on (``params["gaits"]``: the study's
    own or the normative adult's)."""
    if context.params.get("gaits") == "normative":
        return context.upstream[NORMATIVE_GAITS] / gait_stage_name(speed)
    return context.upstream[gait_stage_name(speed)]


def _gait_upstream(config, gaits: str, speeds) -> tuple[str, ...]:
    return (NORMATIVE_GAITS,) if gaits == "normative" else tuple(gait_stage_name(v) for v in speeds)


# ---------------------------------------------------------------------------------- placement
def write_assisted_tables(directory: Path, assisted, prefix: str = "") -> None:
    """``<prefix>moments.csv``, ``<prefix>powers.csv`` and ``<prefix>device.csv`` of an assisted gait.

    The same files as the placement folder's (:func:`walkassist.optimize.files.save_placement`), for
    any pair of springs.

    Parameters
    ----------
    directory : Path
    assisted : walkassist.device.AssistedGait
    prefix : str
        File-name prefix, e.g. ``"general_1.30_"``.

    Notes
    -----
    moments.csv holds the generalized forces the human still produces with the device,
    ``tau_human = tau_gait - sum_s Q_s`` (pelvis residuals N, N, N m; joints N m); powers.csv the
    powers ``tau_human,i qd_i`` (W); device.csv each spring's length (m), lengthening speed
    (m/s), tension (N), stored energy (J) and power delivered to the body ``-F dl/dt`` (W).
    """
    gait = assisted.gait
    names = gait.model.coordinate_names
    t = gait.time
    write_table(directory / f"{prefix}moments.csv", t, dict(zip(names, assisted.moments.T)),
                {n: "N" if n in TRANSLATIONS else "N m" for n in names},
                "generalized forces the human produces with the device (pelvis residuals, joint moments)")
    write_table(directory / f"{prefix}powers.csv", t, dict(zip(names, (assisted.moments * gait.qd).T)),
                dict.fromkeys(names, "W"), "generalized powers with the device, tau_human_i * qd_i")
    columns, units = {}, {}
    for state in assisted.states:
        name = state.spring.name
        for key, values, unit in (("length", state.length, "m"), ("lengthening_speed", state.lengthening_speed, "m/s"),
                                  ("force", state.force, "N"), ("energy", state.energy, "J"),
                                  ("power", state.power, "W")):
            columns[f"{name}_{key}"] = values
            units[f"{name}_{key}"] = unit
    write_table(directory / f"{prefix}device.csv", t, columns, units, "device springs over the cycle")


def _placement_stage(context: StageContext) -> None:

    cfg = context.config.placement
    gait = Gait.load(gait_folder(context, cfg.speed_m_s))
    # the step-1 stiffness and the sensitivity's searched side by side (each as if alone)
    searched = stiffness_sensitivity(gait, cfg.stiffness_N_per_m, factors=(1.0, *SENSITIVITY_FACTORS),
                                     resolution=cfg.resolution)
    result = searched.pop(1.0)
    sensitivity = searched
    result.save(context.out)
    if context.params.get("landscape"):  # the design landscape is step 1's coarse stage (landscape_stages)
        _write_json(context.out / LANDSCAPE_FILE, landscape_of_placement(result).as_dict())
    _write_json(context.out / "sensitivity.json",
                {"stiffness_factors": list(SENSITIVITY_FACTORS),
                 "results": {f"{factor:g}": r.as_dict() for factor, r in sensitivity.items()}})
    (context.out / "sensitivity.txt").write_text(
        placement_table({1.0: result, **sensitivity}) + "\n", encoding="utf-8")


#: The keys of ``placement.json`` copied into ``summary.json["placement"]``.
PLACEMENT_SUMMARY_KEYS = ("speed_m_s", "stiffness_N_per_m", "u1", "v1_m", "u2", "v2_m", "d_s", "body1", "body2",
                          "free_length_m", "objective_baseline_W", "objective_assisted_W", "reduction_pct",
                          "evaluations")


def _placement_summary(directory: Path) -> dict:

    load_placement(directory)  # the summary of a valid placement file only
    data = _read_json(directory / "placement.json")
    entry = {k: data[k] for k in PLACEMENT_SUMMARY_KEYS}
    entry["on_search_bound"] = placement_at_bounds(data)
    sensitivity = _read_json(directory / "sensitivity.json")["results"]
    entry["sensitivity"] = {factor: {**{k: r[k] for k in ("stiffness_N_per_m", "body1", "body2", "u1", "v1_m", "u2",
                                                          "v2_m", "d_s", "reduction_pct")},
                                     "on_search_bound": placement_at_bounds(r)}
                            for factor, r in sensitivity.items()}
    return {"placement": entry}


def placement_stages(config, gaits: str = "study") -> list[Stage]:
    """Step 1 at ``[placement].speed_m_s``: ``placement/`` (see ``docs/outputs.md``).

    ``PlacementResult.save`` (placement.json, moments.csv, powers.csv, device.csv,
    model_with_device.osim) plus ``sensitivity.json``/``.txt``: the optimum at half and double the
    fixed stiffness. ``gaits = "normative"``: the same on the normative gaits, ``normative_placement/``.
    """
    speed = config.placement.speed_m_s
    prefix, on = (NORMATIVE_PREFIX, " on the normative gait") if gaits == "normative" else ("", "")
    landscape = {"landscape": True} if landscape_from_placement(config) else {}
    return [Stage(f"{prefix}placement", _placement_stage, sections=("placement",),
                  upstream=_gait_upstream(config, gaits, [speed]), params={"gaits": gaits, **landscape},
                  label=f"step 1: placement at {speed_label(speed)} m/s{on}",
                  summarize=functools.partial(_nested_summary, prefix, _placement_summary))]


def _landscape_stage(context: StageContext) -> None:

    cfg = context.config.placement
    gait = Gait.load(gait_folder(context, cfg.speed_m_s))
    placement = context.params.get("placement")
    if placement:
        landscape = landscape_from_dict(_read_json(context.upstream[placement] / LANDSCAPE_FILE))
    else:
        landscape = placement_landscape(gait, cfg.stiffness_N_per_m, resolution=cfg.landscape_resolution)
    _write_json(context.out / LANDSCAPE_FILE, landscape.as_dict())
    source = "normative" if context.params["gaits"] == "normative" else gait.source
    save_figure(fig_landscape(landscape, title=f"Step-1 design landscape, {source} gait, {cfg.speed_m_s:g} m/s, "
                                               f"{cfg.stiffness_N_per_m / 1000:g} kN/m"),
                context.out, "landscape", tuple(context.config.report.formats))


def landscape_stages(config, gaits: str = "study") -> list[Stage]:
    """The step-1 design landscape (:func:`walkassist.optimize.landscape.placement_landscape`) at the
    placement speed and stiffness: ``landscape/`` (``normative_landscape/`` on the normative gait),
    ``landscape.json`` and the figure; none with ``landscape_resolution = 0``. At step 1's resolution
    (:func:`landscape_from_placement`) the landscape is the step-1 stage's coarse stage, which that
    stage writes; at another it is computed here."""
    if config.placement.landscape_resolution == 0:
        return []
    speed = config.placement.speed_m_s
    prefix = NORMATIVE_PREFIX if gaits == "normative" else ""
    upstream, params = _gait_upstream(config, gaits, [speed]), {"gaits": gaits}
    if landscape_from_placement(config):
        upstream += (f"{prefix}placement",)
        params["placement"] = f"{prefix}placement"
    return [Stage(f"{prefix}landscape", _landscape_stage, sections=("placement", "report.formats"),
                  upstream=upstream, params=params,
                  label=f"step-1 design landscape at {speed_label(speed)} m/s"
                  + (" on the normative gait" if prefix else ""))]


def landscape_from_placement(config) -> bool:
    """Whether the design landscape is step 1's coarse stage (``[placement] landscape_resolution``
    equals step 1's ``resolution``): the step-1 stages then write it (``landscape.json``,
    :func:`walkassist.optimize.landscape.landscape_of_placement`) and the landscape stages draw it,
    instead of evaluating the same cells again."""
    return config.placement.landscape_resolution == config.placement.resolution


def _nested_summary(prefix: str, summarize, directory: Path) -> dict:
    """A stage summary, under ``summary["normative"]`` for the normative stages."""
    entry = summarize(directory)
    return {"normative": entry} if prefix == NORMATIVE_PREFIX else entry


# ---------------------------------------------------------------------------------- stiffness
def _stiffness_stage(context: StageContext) -> None:

    config = context.config
    speeds = sorted(config.gait.speeds_m_s)
    gaits = [Gait.load(gait_folder(context, v)) for v in speeds]
    placement = load_placement(context.upstream[context.params["placement"]])
    result = optimize_stiffness(gaits, placement, stiffness_bounds=tuple(config.stiffness.bounds_N_per_m))
    result.save(context.out)
    for gait in gaits:
        for design in DESIGNS:
            write_assisted_tables(context.out, assist(gait, result.springs(gait.model, design, gait.speed)),
                                  prefix=f"{design}_{speed_label(gait.speed)}_")


def _stiffness_summary(directory: Path) -> dict:

    data = _read_json(directory / "stiffness.json")
    specific = {speed_key(d["speed_m_s"]): {k: d[k] for k in ("stiffness_N_per_m", "free_length_m",
                                                              "free_length_left_m", "d_s", "objective_baseline_W",
                                                              "objective_W", "objective_W_per_kg", "reduction_pct")}
                for d in data["speed_specific"]}
    general = data["general"]
    return {"stiffness_on_search_bound": designs_at_bounds(data),
            "speed_specific": specific,
            "general": {"stiffness_N_per_m": general["stiffness_N_per_m"], "free_length_m": general["free_length_m"],
                        "mean_objective_W": general["mean_objective_W"],
                        "per_speed": {speed_key(d["speed_m_s"]): {k: d[k] for k in (
                            "objective_W", "objective_W_per_kg", "objective_baseline_W", "reduction_pct",
                            "d_s_equivalent")} for d in general["per_speed"]}}}


def stiffness_stages(config, gaits: str = "study") -> list[Stage]:
    """Step 2: speed-specific and general designs at the step-1 placement, ``stiffness/``
    (``normative_stiffness/`` on the normative gaits with ``gaits = "normative"``)."""
    prefix = NORMATIVE_PREFIX if gaits == "normative" else ""
    speeds = [v for v, _ in study_plan(config)]
    upstream = _gait_upstream(config, gaits, speeds) + (f"{prefix}placement",)
    return [Stage(f"{prefix}stiffness", _stiffness_stage, sections=("stiffness",), upstream=upstream,
                  params={"gaits": gaits, "placement": f"{prefix}placement"},
                  label="step 2: stiffness per speed and general" + (" on the normative gaits" if prefix else ""),
                  summarize=functools.partial(_nested_summary, prefix, _stiffness_summary))]


# ----------------------------------------------------------------------- normative kinetics and transfer
def normative_stages(config) -> list[Stage]:
    """With ``[transfer]`` on and predicted gaits: the normative adult's gaits (``normative_gaits/``,
    one sub-folder per speed), steps 1 and 2 on them (``normative_placement/``,
    ``normative_stiffness/``) and the transfer (``transfer/``)."""
    if not config.compares_with_normative:
        return []
    speeds = sorted(config.gait.speeds_m_s)
    gaits = Stage(NORMATIVE_GAITS, _normative_gait_stage, sections=("model", "gait.speeds_m_s"), upstream=("model",),
                  params={"speeds_m_s": speeds, "per_speed_folders": True},
                  label="normative gaits (Bovi 2011)")
    transfer_upstream = (*(gait_stage_name(v) for v, _ in study_plan(config)), "placement", "stiffness",
                         NORMATIVE_GAITS, "normative_placement", "normative_stiffness")
    return [gaits, *placement_stages(config, "normative"), *stiffness_stages(config, "normative"),
            Stage("transfer", _transfer_stage, upstream=transfer_upstream, label="transfer of the designs",
                  summarize=_transfer_summary), *landscape_stages(config, "normative")]


def _transfer_stage(context: StageContext) -> None:

    speeds = sorted(context.config.gait.speeds_m_s)
    up = context.upstream
    gaits = {"predicted": {v: Gait.load(up[gait_stage_name(v)]) for v in speeds},
             "normative": {v: Gait.load(up[NORMATIVE_GAITS] / gait_stage_name(v)) for v in speeds}}
    designs = {"predicted": (load_placement(up["placement"]), load_stiffness(up["stiffness"])),
               "normative": (load_placement(up["normative_placement"]), load_stiffness(up["normative_stiffness"]))}
    _write_json(context.out / "transfer.json", transfer_table(gaits, designs, context.config.placement.speed_m_s))


def _transfer_summary(directory: Path) -> dict:
    return {"transfer": _read_json(directory / "transfer.json")}


# ------------------------------------------------------------------------------- the design spread
def spread_placement_stages(config) -> list[Stage]:
    """With :func:`spreads_design`: step 1 on the other kept optima at the placement speed,
    ``design_spread_placement/`` (:func:`.spread.spread_placement_stage`)."""
    if not spreads_design(config):
        return []
    speed = config.placement.speed_m_s
    return [Stage(SPREAD_PLACEMENT, spread_placement_stage, sections=("placement", "gait.optima_margin_pct"),
                  upstream=(gait_stage_name(speed),), params={"gait": gait_stage_name(speed)},
                  label=f"step 1 on the other gait optima at {speed_label(speed)} m/s")]


def design_spread_stages(config) -> list[Stage]:
    """With :func:`spreads_design`: every design worn on every kept optimum, step 2 on each and the
    recommended design, ``design_spread/spread.json`` (:func:`.spread.design_spread_stage`)."""
    if not spreads_design(config):
        return []
    speeds = sorted(config.gait.speeds_m_s)
    upstream = (*(gait_stage_name(v) for v, _ in study_plan(config)), "placement", "stiffness", SPREAD_PLACEMENT)
    normative_gaits = []
    if config.compares_with_normative:
        upstream += (NORMATIVE_GAITS, "normative_placement", "normative_stiffness")
        normative_gaits = [[v, NORMATIVE_GAITS, gait_stage_name(v)] for v in speeds]
    return [Stage(DESIGN_SPREAD, design_spread_stage, sections=("gait.optima_margin_pct", "gait.restarts", "stiffness"),
                  upstream=upstream, params={"gaits": [[v, gait_stage_name(v)] for v in speeds],
                                             "normative_gaits": normative_gaits},
                  label="the design over the gait optima", summarize=design_spread_summary)]


# ------------------------------------------------------------------------------- device in the loop
def _codesign_stage(context: StageContext) -> None:

    config = context.config
    speeds = sorted(config.gait.speeds_m_s)
    gaits = {v: Gait.load(context.upstream[gait_stage_name(v)]) for v in speeds}
    placement = load_placement(context.upstream["placement"])
    settings = predict_settings(config.gait)
    model = gaits[speeds[0]].model
    bounds = tuple(config.stiffness.bounds_N_per_m)
    weights = list(config.codesign.prior_weights)
    if weights and weights[0] != settings.tracking_weight:
        weights = [settings.tracking_weight, *(w for w in weights if w != settings.tracking_weight)]
    if len(weights) > 1:
        result = prior_sweep(model, speeds, weights, settings=settings, gaits=gaits, placement=placement,
                             stiffness_bounds=bounds, processes=1, shared=config.codesign.shared,
                             band_pairs=config.codesign.band_pairs)
    else:
        result = codesign(model, speeds, settings=settings, gaits=gaits, placement=placement,
                          stiffness_bounds=bounds, processes=1, shared=config.codesign.shared,
                          band_pairs=config.codesign.band_pairs)
    result.write(context.out)
    write_codesign_report(result, context.out, formats=tuple(config.report.formats))


def _codesign_summary(directory: Path) -> dict:
    data = _read_json(directory / "codesign.json")
    keys = ("fixed_motion_reduction_pct", "repredicted_reduction_pct", "codesign_reduction_pct")
    summary = {"codesign": {key: {k: row[k] for k in keys} for key, row in data["speeds"].items()}}
    worn = {key: row["normative"] for key, row in data["speeds"].items() if row.get("normative")}
    if worn:
        summary["codesign_on_normative"] = worn
    if "shared" in data:
        summary["codesign_shared"] = {k: data["shared"][k] for k in (
            "fixed_motion_mean_reduction_pct", "repredicted_mean_reduction_pct", "codesign_mean_reduction_pct")}
    if "band_search" in data:
        summary["codesign_band_pairs"] = data["band_search"]["best"]
    return summary


def codesign_stages(config) -> list[Stage]:
    """With ``[codesign]`` on: the device in the loop (``codesign/``: codesign.json, codesign.md,
    figures and the re-predicted and co-designed gaits), from the study's gaits and step-1 placement."""
    if not config.codesign.enabled:
        return []
    upstream = (*(gait_stage_name(v) for v, _ in study_plan(config)), "placement")
    return [Stage("codesign", _codesign_stage, sections=("gait", "codesign", "stiffness", "report"), upstream=upstream,
                  label="device in the loop: gaits re-predicted and co-designed", summarize=_codesign_summary)]


# ------------------------------------------------------------------------------------- report
#: Folder of the study's own figures (:data:`walkassist.report.figures.STUDY_FIGURES`).
FIGURES = "figures"


def _bovi_figure_stage(context: StageContext) -> None:

    folder = context.upstream[context.params["gait"]]
    figure = fig_bovi(Gait.load(folder), _read_json(folder / "validation.json"))
    save_figure(figure, context.out, bovi_figure_name(context.params["speed_m_s"]),
                tuple(context.config.report.formats))


def _bovi_figure_stage_name(speed: float) -> str:
    return f"figure_{bovi_figure_name(speed)}"


def bovi_figure_stages(config) -> list[Stage]:
    """``figure_bovi_<v>``: each gait's figure against Bovi 2011 (:func:`walkassist.report.figures.fig_bovi`),
    drawn as soon as its gait is, beside the design stages; the report copies it in."""
    return [Stage(_bovi_figure_stage_name(v), _bovi_figure_stage, sections=("report.formats",),
                  upstream=(gait_stage_name(v),), params={"gait": gait_stage_name(v), "speed_m_s": v},
                  label=f"figure of the gait at {speed_label(v)} m/s against Bovi 2011")
            for v in sorted(config.gait.speeds_m_s)]


def _study_results(context: StageContext, timing_s: dict | None = None):
    """The study's own gaits, step 1 and step 2 from a stage's upstream folders (:class:`walkassist.report.StudyResults`)."""
    up = context.upstream
    return load_study_results({v: up[gait_stage_name(v)] for v in sorted(context.config.gait.speeds_m_s)},
                              up["placement"], up["stiffness"], timing_s=timing_s)


def _figures_stage(context: StageContext) -> None:

    results = _study_results(context)
    make_figures(results, context.out, tuple(context.config.report.formats), animation=False, names=STUDY_FIGURES)


def _animation_stage(context: StageContext) -> None:

    gait = Gait.load(context.upstream[gait_stage_name(context.config.placement.speed_m_s)])
    stick_animation(assist(gait, load_placement(context.upstream["placement"]).springs()), context.out / "walking.gif")


def _report_stage(context: StageContext) -> None:

    config = context.config
    speeds = sorted(config.gait.speeds_m_s)
    up = context.upstream
    timing = {name: float(read_marker(path)["compute_s"]) for name, path in up.items()}
    results = _study_results(context, timing_s=timing)
    if "transfer" in up:
        results.normative = load_study_results({v: up[NORMATIVE_GAITS] / gait_stage_name(v) for v in speeds},
                                               up["normative_placement"], up["normative_stiffness"])
        results.transfer = _read_json(up["transfer"] / "transfer.json")
    landscapes = {source: up[name] for source, name in (("predicted", "landscape"), ("normative", "normative_landscape"))
                  if name in up}
    if DESIGN_SPREAD in up:
        results.design_spread = _read_json(up[DESIGN_SPREAD] / SPREAD_FILE)
    drawn = {bovi_figure_name(v): up[_bovi_figure_stage_name(v)] for v in speeds}
    drawn.update({name: up[FIGURES] for name in STUDY_FIGURES})
    write_report(results, context.out, formats=tuple(config.report.formats),
                 animation=context.upstream["animation"] / "walking.gif", landscapes=landscapes, drawn=drawn)


def _report_summary(directory: Path) -> dict:
    return {"findings": {f["id"]: {"verdict": f["verdict"], "ours": f["ours"]}
                         for f in _read_json(directory / "findings.json")}}


def report_stages(config) -> list[Stage]:
    """The study's figures (``figures/``: paper Figs. 2, 4-7, once steps 1 and 2 are done), each gait's
    figure against Bovi 2011 (:func:`bovi_figure_stages`), ``animation/walking.gif``
    (stick figure with the step-1 springs; it needs only the placement, so it runs beside the last
    gaits) and the report: figures, ``report.md``/``.html``, ``findings.json`` and copies of the
    figures drawn earlier and of the GIF in ``report/``."""
    speed = config.placement.speed_m_s
    gaits = tuple(gait_stage_name(v) for v, _ in study_plan(config))
    figures = [Stage(FIGURES, _figures_stage, sections=("report.formats",), upstream=(*gaits, "placement", "stiffness"),
                     label="figures of the gaits and of steps 1 and 2 (paper Figs. 2, 4-7)"),
               *bovi_figure_stages(config)]
    upstream = ("model", *gaits, "placement", "stiffness", "animation", *(stage.name for stage in figures))
    upstream += tuple(stage.name for stage in (*normative_stages(config), *landscape_stages(config),
                                               *design_spread_stages(config)))
    return [*figures,
            Stage("animation", _animation_stage, upstream=(gait_stage_name(speed), "placement"),
                  label=f"stick-figure animation at {speed_label(speed)} m/s"),
            Stage("report", _report_stage, sections=("report",), upstream=upstream, label="report",
                  summarize=_report_summary)]


#: Builders after the body-model stage, in pipeline order.
PIPELINE_BUILDERS = (gait_stages, placement_stages, spread_placement_stages, landscape_stages, stiffness_stages,
                     normative_stages, design_spread_stages, codesign_stages, report_stages)
