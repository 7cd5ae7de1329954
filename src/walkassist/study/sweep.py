"""A stiffness sweep with the device in the loop: the gait re-predicted with each device, at each
speed (``walkassist sweep``), against the measured effects the configuration names.

Method
------
1. The configuration's ``[[devices]]`` tables are checked and built on the body (errors name the
   key; nothing is computed or written before they pass), the measured points are read and the
   output folder is checked.
2. At every speed the unassisted gait is predicted (:func:`walkassist.gait.predict_speeds`, the
   study's gait); it is also the condition of stiffness 0 (a device of zero stiffness changes
   nothing: ``tests/test_devices.py``), unless other devices are worn with the swept one (``wear``),
   when stiffness 0 is a condition like the others.
3. Every other condition (speed, stiffness) wears the swept device at that stiffness, mirrored on
   both legs, with the ``wear`` devices at their own stiffness, and re-predicts the gait from the
   unassisted one (:func:`walkassist.gait.predict` with ``device=``; a clutch timed by gait events is
   re-solved until its window agrees with the solution's events). The device NLP is built once in
   this process and the conditions are solved in ``processes`` forked workers that inherit it
   (:func:`walkassist.core.workers.map_in_workers`). A condition that fails from the unassisted gait
   is solved again from the solved condition of the nearest stiffness at its speed; if that fails
   too it is reported as failed, without values. Then the unassisted gait is predicted again from
   every solved condition's gait (the device taken off): the problem has several optima, and a
   device's solve can leave the unassisted gait's basin for a better one. If one of these has a
   lower NLP objective than the speed's unassisted gait, it becomes that speed's unassisted gait and
   the speed's conditions are solved again from it (at most :data:`BASELINE_ROUNDS` rounds). Each
   condition also reports its Eq. 2 change against the unassisted optimum of its own basin
   (``eq2_change_same_basin_pct``): the device's effect without the change of optimum.
4. Per condition, on the human's share of the moments with the devices as worn (exact laws,
   :func:`walkassist.device.assist`): Eq. 2 (W, W/kg, change), its per-joint terms, the right leg's
   biological peak hip, knee and ankle moments, the swept device's peak torque or force per kg, the
   stride time, and the net metabolic rate (the muscles' mean metabolic power over the cycle,
   basal rate removed, as the experiments subtract standing, W/kg: :meth:`Gait.metabolic_scalars`)
   when the prediction is muscle-driven (None otherwise). Changes are in % of the unassisted gait
   at the same speed. Every solved condition's gait, and every unassisted one, is also judged
   against people's walking (:func:`walkassist.gait.validate`, the motion and the inverse-dynamics
   moments of body and devices, as a laboratory measures a person wearing them): the row's
   ``info["validation"]`` and the column ``validation_passed``. A speed whose unassisted gait fails
   it compares its devices with a gait outside people's range.
"""

from __future__ import annotations

import time as _time
from pathlib import Path

import numpy as np

from ..core.atomic import replace_directory
from ..core.labels import speed_label
from ..core.workers import map_in_workers
from ..device.assist import assist
from ..device.describe import build_devices, stiffness_unit
from ..device.variables import springs_from_record
from ..errors import InputError, SolverError
from ..gait import Gait, NLPCache, predict, predict_speeds
from ..gait.data.validation import verdict
from ..gait.data.speeds import check_speed
from ..gait.problems.predict import prepare_solver, with_nodes
from ..report.figures import LEG_JOINTS
from ..report.sweep import SWEEP_FILE, SWEEP_JOINTS, SweepResult, SweepRow, finite
from .config import StudyConfig
from .measured import measured_points
from .pipeline import predict_settings


def sweep_plan(config: StudyConfig, device: str | None = None, stiffness=None, speeds=None, measured=None) -> dict:
    """The sweep's device, stiffnesses, speeds, worn devices and measured data set: the ``[sweep]``
    table, with the given arguments replacing its values.

    Raises
    ------
    InputError
        Naming ``--device`` (or ``sweep.device``), ``--stiffness``, ``--speeds`` when a value is
        missing, unknown or out of range.
    """
    table = config.sweep
    names = [d["name"] for d in config.devices]
    name = device if device is not None else (table.device if table is not None else None)
    if name is None:
        raise InputError("--device", None, f"the name of a [[devices]] table of the configuration ({', '.join(names) or 'none'})")
    if name not in names:
        raise InputError("--device" if device is not None else "sweep.device", name,
                         f"the name of a [[devices]] table of the configuration ({', '.join(names) or 'none'})")
    values = list(stiffness) if stiffness is not None else (list(table.stiffness) if table is not None else None)
    if not values:
        raise InputError("--stiffness", values, "one or more stiffnesses >= 0 (or a [sweep] table's stiffness)")
    for k in values:
        if isinstance(k, bool) or not isinstance(k, (int, float)) or not np.isfinite(k) or k < 0:
            raise InputError("--stiffness", k, "stiffnesses >= 0 in the device's unit")
    if len(set(values)) != len(values):
        raise InputError("--stiffness", values, "distinct stiffnesses")
    chosen = list(speeds) if speeds is not None else (list(table.speeds_m_s) if table is not None else None)
    if not chosen:
        raise InputError("--speeds", chosen, "one or more speeds in m/s (or a [sweep] table's speeds_m_s)")
    chosen = [check_speed(v) for v in chosen]
    if len(set(chosen)) != len(chosen):
        raise InputError("--speeds", chosen, "distinct speeds")
    wear = list(table.wear) if table is not None else []
    if name in wear:
        raise InputError("sweep.wear", wear, "devices other than the swept one")
    return {"device": name, "stiffness": sorted(float(k) for k in values), "speeds": sorted(chosen), "wear": wear,
            "measured": measured if measured is not None else (table.measured if table is not None else "")}


def _description(config: StudyConfig, name: str) -> dict:
    return next(d for d in config.devices if d["name"] == name)


def _devices(model, config: StudyConfig, plan: dict, stiffness: float, gait=None) -> tuple:
    """The swept device at ``stiffness`` and the worn ones, each mirrored as its table says."""
    index = {d["name"]: i for i, d in enumerate(config.devices)}
    devices = build_devices(model, _description(config, plan["device"]), gait, f"devices[{index[plan['device']]}]",
                            stiffness=stiffness)
    for name in plan["wear"]:
        devices += build_devices(model, _description(config, name), gait, f"devices[{index[name]}]")
    return devices


#: Rounds of the sweep's solves (module Method, 3.): a better unassisted gait found in a round
#: re-solves its speed's conditions from it in the next, at most this many rounds in all.
BASELINE_ROUNDS = 2
#: The words of the human's cost in ``sweep.json``'s settings.
MAIN_TERMS = {"eq2": "paper Eq. 2", "metabolic": "metabolic energy per distance"}
#: Relative decrease of the NLP objective ``J`` below which an unassisted gait re-solved from a
#: condition's gait does not replace the speed's unassisted gait (the solver's tolerance, not an optimum).
BASELINE_MARGIN = 1e-6


def _condition(cache, model, speed, settings, start, devices):
    """One condition's re-predicted gait, or the SolverError of its failed solve."""
    try:
        return predict(model, speed, settings=settings, initial_guess=start, device=devices, cache=cache)
    except SolverError as error:
        return error


def _device_round(cache, model, settings, baselines, worn, todo, processes, say) -> dict:
    """The conditions ``todo`` re-predicted with their devices from their speeds' unassisted gaits, in
    workers sharing one built device NLP; a failed one again from the nearest solved stiffness."""
    first = todo[0]
    prepare_solver(model, first[0], settings, cache, worn[first])
    jobs = [(model, v, settings, baselines[v], worn[(v, k)]) for v, k in todo]
    outcomes = dict(zip(todo, map_in_workers(_condition, jobs, processes, cache)))
    for v, k in todo:
        if isinstance(outcomes[(v, k)], SolverError):
            solved = [s for (w, s), o in outcomes.items() if w == v and isinstance(o, Gait)]
            if solved:
                nearest = min(solved, key=lambda s: (abs(s - k), s))
                say(f"{speed_label(v)} m/s, stiffness {k:g}: again from the solution at stiffness {nearest:g}")
                retry = _condition(cache, model, v, settings, outcomes[(v, nearest)], worn[(v, k)])
                if isinstance(retry, Gait):
                    retry.solver["sweep_start"] = f"condition at stiffness {nearest:g}"
                outcomes[(v, k)] = retry
    return outcomes


def _unassisted_round(cache, model, settings, starts: dict, processes) -> dict:
    """The unassisted prediction from each condition's gait (the device taken off), in workers sharing
    one built NLP: the unassisted optimum in the basin each condition's gait lies in."""
    if not starts:
        return {}
    keys = list(starts)
    prepare_solver(model, keys[0][0], settings, cache)
    jobs = [(model, v, settings, starts[(v, k)], ()) for v, k in keys]
    return dict(zip(keys, map_in_workers(_condition, jobs, processes, cache)))


def run_sweep(config: StudyConfig, out, *, device: str | None = None, stiffness=None, speeds=None,
              measured: str | None = None, config_dir=None, nodes: int | None = None, processes: int = 2,
              progress=None) -> SweepResult:
    """Run a stiffness sweep (module Method) and write its folder ``out`` atomically.

    Parameters
    ----------
    config : StudyConfig
        With ``[[devices]]`` tables (and usually a ``[sweep]`` table).
    out : path
        Output folder: new, empty, or a previous sweep (holding ``sweep.json``), which is replaced.
    device, stiffness, speeds, measured : optional
        Replace the ``[sweep]`` table's values (:func:`sweep_plan`).
    config_dir : path, optional
        Folder a measured CSV file is named relative to (the configuration file's).
    nodes : int, optional
        Mesh intervals per half cycle (default: the configuration's ``gait.nodes``).
    processes : int
        Worker processes of the conditions (and of the unassisted gaits).
    progress : callable, optional
        Called with one line of text per stage.

    Returns
    -------
    SweepResult

    Raises
    ------
    InputError
        For a bad device description, sweep value, measured data set or output folder (before any
        solve; nothing is written).
    SolverError
        If the unassisted gait of a speed cannot be predicted (nothing is written).
    """
    start_time = _time.perf_counter()
    say = progress or (lambda line: None)
    if isinstance(processes, bool) or not isinstance(processes, int) or processes < 1:
        raise InputError("processes", processes, "an integer >= 1")
    plan = sweep_plan(config, device, stiffness, speeds, measured)
    model = config.model.human_model()
    settings = predict_settings(config.gait)
    if nodes is not None:
        settings = with_nodes(settings, nodes)
    if not _needs_gait(config, plan):  # every condition's devices build on this body (else after the gaits)
        for k in plan["stiffness"]:
            _devices(model, config, plan, k)
    points = measured_points(plan["measured"], config_dir)
    out = Path(out)
    if out.exists() and (not out.is_dir() or (any(out.iterdir()) and not (out / SWEEP_FILE).is_file())):
        raise InputError("--out", str(out), "a new or empty directory, or a sweep folder (with sweep.json) to replace")
    cache = NLPCache()
    say(f"unassisted gaits at {', '.join(speed_label(v) for v in plan['speeds'])} m/s")
    baselines = predict_speeds(model, plan["speeds"], settings=settings, processes=processes, cache=cache)
    # stiffness 0 is the unassisted gait itself, unless other devices are worn with the swept one
    conditions = [(v, k) for v in plan["speeds"] for k in plan["stiffness"] if k > 0.0 or plan["wear"]]
    outcomes: dict = {}
    unassisted: dict = {}
    improved: dict = {}
    todo = list(conditions)
    for round_ in range(1, BASELINE_ROUNDS + 1):
        if not todo:
            break
        worn = {(v, k): _devices(model, config, plan, k, baselines[v]) for v, k in todo}
        say(f"{len(todo)} conditions with the device on, in {min(processes, len(todo))} processes")
        outcomes.update(_device_round(cache, model, settings, baselines, worn, todo, processes, say))
        solved = [c for c in todo if isinstance(outcomes[c], Gait)]
        say(f"the unassisted gait again from each of the {len(solved)} solved conditions")
        unassisted.update(_unassisted_round(cache, model, settings, {c: outcomes[c] for c in solved}, processes))
        todo = []
        for v in plan["speeds"]:
            found = [(o.solver["objective_nlp"], k) for (w, k), o in unassisted.items()
                     if w == v and isinstance(o, Gait)]
            if found and min(found)[0] < baselines[v].solver["objective_nlp"] * (1.0 - BASELINE_MARGIN):
                best_k = min(found)[1]
                improved.setdefault(v, []).append({
                    "round": round_, "from_stiffness": best_k, "objective_nlp_before": baselines[v].solver["objective_nlp"],
                    "objective_nlp_after": unassisted[(v, best_k)].solver["objective_nlp"]})
                baselines[v] = unassisted[(v, best_k)]
                baselines[v].solver["sweep_start"] = f"unassisted gait re-solved from the condition at stiffness {best_k:g}"
                if round_ < BASELINE_ROUNDS:
                    todo += [c for c in conditions if c[0] == v]
                    say(f"{speed_label(v)} m/s: a better unassisted gait (J {min(found)[0]:.5g}) from the solution "
                        f"at stiffness {best_k:g}; its conditions again from it")
    rows = []
    for v in plan["speeds"]:
        for k in plan["stiffness"]:
            if (v, k) not in outcomes:  # stiffness 0 without other devices: the unassisted gait
                rows.append(SweepRow(v, k, "unassisted", condition_values(baselines[v], baselines[v], None, plan),
                                     {"validation": validation_record(baselines[v]),
                                      "iterations": baselines[v].solver.get("iterations"),
                                      "start": baselines[v].solver.get("sweep_start", "the study's gait prediction"),
                                      "improved": improved.get(v, [])}))
                continue
            outcome = outcomes[(v, k)]
            if isinstance(outcome, SolverError):
                rows.append(SweepRow(v, k, f"failed: {outcome.status}", {}, {"error": str(outcome)}))
                continue
            swept = springs_from_record(outcome.solver["device"])
            values = condition_values(outcome, baselines[v], swept, plan)
            other = unassisted.get((v, k))
            values["eq2_change_same_basin_pct"] = (finite(100.0 * (values["eq2_W"] / other.objective - 1.0))
                                                   if isinstance(other, Gait) else None)
            rows.append(SweepRow(v, k, "solved", values,
                                 {"validation": validation_record(outcome),
                                  "iterations": outcome.solver.get("iterations"),
                                  "time_s": outcome.solver.get("time_s"),
                                  "start": outcome.solver.get("sweep_start", "unassisted gait"),
                                  "clutch_window_changes": outcome.solver.get("clutch_window_changes", []),
                                  "unassisted_from_here_objective_nlp": (other.solver["objective_nlp"]
                                                                         if isinstance(other, Gait) else None),
                                  "devices": outcome.solver["device"]}))
    description = _description(config, plan["device"])
    result = SweepResult(plan["device"], stiffness_unit(description), description,
                         [_description(config, n) for n in plan["wear"]], rows, points,
                         {"height_m": model.height, "mass_kg": model.mass, "nodes": settings.collocation.nodes,
                          "actuation": model.actuation,
                          "objective": (f"{MAIN_TERMS[settings.objective]} + the prediction's regularization"),
                          "processes": processes, "measured": plan["measured"]},
                         _time.perf_counter() - start_time)

    def write(folder: Path) -> None:
        result.write(folder, config.report.formats)
        for v, gait in baselines.items():
            gait.save(folder / "gaits" / f"{speed_label(v)}_unassisted")
        for (v, k), outcome in outcomes.items():
            if isinstance(outcome, Gait):
                outcome.save(folder / "gaits" / f"{speed_label(v)}_k{k:g}")

    replace_directory(out, SWEEP_FILE, write, "sweep folder")
    return result


def validation_record(gait: Gait) -> dict:
    """``{"passed", "failures"}`` of :func:`walkassist.gait.validate` on ``gait`` (the motion metrics
    that miss their targets, one line each); ``passed`` None for a gait outside the reference's
    speeds and heights, which has no verdict."""
    judged = verdict(gait)
    return {"passed": None, "failures": []} if judged is None else {"passed": judged.passed,
                                                                    "failures": judged.failures}


def _needs_gait(config: StudyConfig, plan: dict) -> bool:
    """Whether a swept or worn band is given by ``d_s`` (its free length needs the gait's ``l_initial``)."""
    return any("d_s" in _description(config, n) for n in [plan["device"], *plan["wear"]])


def condition_values(gait: Gait, baseline: Gait, devices, plan: dict) -> dict:
    """The quantities of one condition (module Method, 4.), changes against ``baseline``."""
    assisted = assist(gait, devices) if devices else None
    moments = assisted.moments if assisted is not None else gait.moments
    per_joint = assisted.objective_per_joint if assisted is not None else gait.objective_per_joint
    eq2 = assisted.objective if assisted is not None else gait.objective
    mass = gait.model.mass
    values = {"eq2_W": eq2, "eq2_W_per_kg": eq2 / mass, "eq2_change_pct": 100.0 * (eq2 / baseline.objective - 1.0)}
    metabolic = gait.metabolic_scalars()["net_metabolic_power_W_per_kg"]
    base_metabolic = baseline.metabolic_scalars()["net_metabolic_power_W_per_kg"]
    values["metabolic_W_per_kg"] = finite(metabolic)
    values["metabolic_change_pct"] = (None if metabolic is None or base_metabolic is None
                                      else 100.0 * (metabolic / base_metabolic - 1.0))
    names = gait.model.coordinate_names
    for joint in SWEEP_JOINTS:
        column = names.index(LEG_JOINTS[joint][0])
        peak = float(np.max(np.abs(moments[:, column])))
        base = float(np.max(np.abs(baseline.moments[:, column])))
        values[f"{joint}_peak_moment_N_m"] = peak
        values[f"{joint}_peak_moment_change_pct"] = 100.0 * (peak / base - 1.0)
        power = sum(per_joint[f"{LEG_JOINTS[joint][0][:-2]}_{s}"] for s in "rl")
        base_power = sum(baseline.objective_per_joint[f"{LEG_JOINTS[joint][0][:-2]}_{s}"] for s in "rl")
        values[f"{joint}_positive_power_W"] = power
        values[f"{joint}_positive_power_change_pct"] = 100.0 * (power / base_power - 1.0)
    names_swept = {plan["device"], f"{plan['device']}_r", f"{plan['device']}_l"}
    swept = [s for s in (assisted.states if assisted is not None else ()) if s.device.name in names_swept]
    values["device_peak_load_per_kg"] = max((float(np.max(np.abs(s.load))) for s in swept), default=0.0) / mass
    values["stride_time_s"] = gait.stride_time
    values["stride_time_change_pct"] = 100.0 * (gait.stride_time / baseline.stride_time - 1.0)
    return {k: finite(v) for k, v in values.items()}
