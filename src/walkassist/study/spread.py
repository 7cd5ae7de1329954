"""The design over the gait optima: steps 1 and 2 on every kept optimum, each design worn on every
optimum, and the design recommended by its worst case (stages ``design_spread_placement`` and
``design_spread``; the stage declarations are in :mod:`.pipeline`).

Notes
-----
Every speed's gait stage saves each distinct optimum its starts reached
(:class:`walkassist.gait.Optima`, ``gait_<v>/optima.json``; the rule of "distinct" is
:data:`walkassist.gait.problems.multistart.DISTINCT_RULE`). The *kept* optima of a speed are those
whose NLP objective ``J`` lies within ``[gait] optima_margin_pct`` of the best one's; optimum 0 is
the best, the study's gait. On them:

* **step 1** at the placement speed ``v0`` on each kept optimum ``i`` (stage
  ``design_spread_placement``; optimum 0's is the study's ``placement``): the placement ``P_i``;
* **step 2** (speed-specific) at every speed ``v`` on each kept optimum ``m``, with the study's
  placement ``P_0``: ``S_vm`` (optimum 0's is the study's ``stiffness``);
* **every design worn on every kept optimum** of its speed, the motion fixed
  (:func:`walkassist.optimize.evaluate_design`, exact spring law): the Eq. 2 reductions (%)
  ``R1[i][j]`` of ``P_i`` on optimum ``j`` at ``v0`` (free length by Eq. 4 on the gait worn) and
  ``R2_v[m][n]`` of ``S_vm`` on optimum ``n`` at ``v`` (stiffness and free lengths in m);
* with the normative stages, each design's **transfer** to the normative adult
  (:func:`walkassist.optimize.transfer.transfer_entry`: its reduction on the normative gait over the
  normative gait's own design's, %);
* the **recommended design** (:data:`RECOMMENDATION_RULE`, :func:`robust_choice`): the step-1
  design with the best worst case over the kept optima, ``max_i min_j R1[i][j]``, ties to the highest
  mean ``(1/n) sum_j R1[i][j]``, then to the lowest ``i``; with its own step 2 on the study's gaits
  when it is not ``P_0``.

The design *changes* with the optimum when some ``P_i`` lies on other bodies than ``P_0`` (the
two ends in either order, as the transfer's ``same_bodies``).
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence

import numpy as np

from ..core.labels import speed_key
from ..errors import InputError
from ..gait import Gait
from ..gait.problems.multistart import DISTINCT_RULE, load_optima, optimum_folder
from ..optimize import load_placement, load_stiffness, optimize_placement, optimize_stiffness
from ..optimize.evaluate import evaluate_design
from ..optimize.placement import PlacementResult
from ..optimize.stiffness import StiffnessResult, stiffness_with_placement
from ..optimize.transfer import transfer_entry

#: The stages of the spread, and the files they write.
SPREAD_PLACEMENT = "design_spread_placement"
DESIGN_SPREAD = "design_spread"
SPREAD_FILE = "spread.json"
PLACEMENTS_FILE = "placements.json"
#: The rule of :func:`robust_choice`, as the outputs state it.
RECOMMENDATION_RULE = ("the step-1 design with the best worst-case Eq. 2 reduction over the kept optima of the "
                       "placement speed (max over designs of the min over optima), ties to the highest mean "
                       "reduction over the optima, then to the design of the lower optimum")


def optimum_placement_folder(k: int) -> str:
    """The folder of the step-1 result on kept optimum ``k >= 1`` in ``design_spread_placement/``."""
    return f"optimum_{k}"


@dataclass(frozen=True)
class NormativeDesigns:
    """The normative adult's gaits and its own step-1 and step-2 designs (the transfer's reference).

    Attributes
    ----------
    gaits : dict of float to Gait
        One per study speed, m/s.
    placement : PlacementResult
    stiffness : StiffnessResult
        With the placement's body (:func:`~walkassist.optimize.stiffness.stiffness_with_placement`).
    """

    gaits: dict
    placement: PlacementResult
    stiffness: StiffnessResult


def robust_choice(reductions) -> tuple[int, float, float]:
    """The row with the best worst case of a design x optimum matrix (:data:`RECOMMENDATION_RULE`).

    Parameters
    ----------
    reductions : array-like, shape (designs, optima)
        Eq. 2 reduction (%) of design ``i`` worn on optimum ``j``; finite, at least one of each.

    Returns
    -------
    (int, float, float)
        The chosen row ``i``, its worst case ``min_j R[i][j]`` and its mean over ``j``.

    Notes
    -----
    ``i* = argmax_i min_j R[i][j]``; among rows of equal worst case the highest mean
    ``(1/n) sum_j R[i][j]``, then the lowest ``i``.
    """
    matrix = np.asarray(reductions, dtype=float)
    if matrix.ndim != 2 or matrix.size == 0 or not np.all(np.isfinite(matrix)):
        raise InputError("reductions", matrix.shape, "a non-empty 2-D array of finite reductions (designs x optima)")
    worst, mean = matrix.min(axis=1), matrix.mean(axis=1)
    best = min(range(len(matrix)), key=lambda i: (-worst[i], -mean[i], i))
    return best, float(worst[best]), float(mean[best])


def _uv(placement: PlacementResult) -> dict:
    return {"body1": placement.body1, "body2": placement.body2, "u1": placement.u1, "v1_m": placement.v1,
            "u2": placement.u2, "v2_m": placement.v2, "d_s": placement.d_s}


def _same_bodies(a: PlacementResult, b: PlacementResult) -> bool:
    return sorted((a.body1, a.body2)) == sorted((b.body1, b.body2))


def _speed_design(result: StiffnessResult, speed: float):
    return next(d for d in result.speed_specific if d.speed == speed)


def design_spread(optima: Mapping[float, Sequence], placements: Sequence[PlacementResult], stiffness: StiffnessResult,
                  *, stiffness_bounds: tuple[float, float], normative: NormativeDesigns | None = None) -> dict:
    """Steps 1 and 2 of every kept optimum, worn on every kept optimum, and the recommended design (module Notes).

    Parameters
    ----------
    optima : mapping of float to sequence of Optimum
        Per speed (m/s) the kept optima, the study's gait first.
    placements : sequence of PlacementResult
        Step 1 on each kept optimum of the placement speed, in the same order (the study's first).
    stiffness : StiffnessResult
        The study's step 2 (on the optima 0), with its body (``stiffness_with_placement``).
    stiffness_bounds : (float, float)
        Step 2's stiffness search range, N/m.
    normative : NormativeDesigns, optional
        For the transfer of every design; None: no transfer (``null`` in the record).

    Returns
    -------
    dict
        JSON-ready (``docs/outputs.md``, ``design_spread``): ``placement_speed_m_s``, ``speeds``
        (per speed key the kept optima with their designs and the reduction matrices),
        ``design_changes``, ``optima_changing_bodies`` and ``recommended``.
    """
    speed0 = float(placements[0].speed)
    if speed0 not in optima or len(optima[speed0]) != len(placements):
        raise InputError("placements", len(placements), f"one step-1 result per kept optimum at {speed0:g} m/s")
    speeds = sorted(optima)
    records = {}
    for v in speeds:
        kept = list(optima[v])
        designs = [stiffness] + [optimize_stiffness([o.gait], placements[0], stiffness_bounds) for o in kept[1:]]
        r2 = [[evaluate_design(o.gait, d, design_kind="speed_specific").reduction_pct for o in kept] for d in designs]
        entries = []
        for k, (optimum, design) in enumerate(zip(kept, designs)):
            chosen = _speed_design(design, v)
            entry = {"optimum": k, "folder": optimum_folder(k), **optimum.as_record()}
            entry["speed_specific"] = {
                "stiffness_N_per_m": chosen.stiffness, "free_length_m": chosen.free_length_r,
                "free_length_left_m": chosen.free_length_l, "d_s": chosen.d_s, "reduction_pct": r2[k][k],
                "worst_case_reduction_pct": min(r2[k]),
                "transfer": None if normative is None else transfer_entry(normative.gaits[v], design,
                                                                          normative.stiffness, "speed_specific")}
            entries.append(entry)
        record = {"optima": entries, "speed_specific_reductions_pct": r2}
        if v == speed0:
            r1 = [[evaluate_design(o.gait, p).reduction_pct for o in kept] for p in placements]
            for k, (entry, placement) in enumerate(zip(entries, placements)):
                entry["step1"] = {**_uv(placement), "reduction_pct": r1[k][k], "worst_case_reduction_pct": min(r1[k]),
                                  "same_bodies_as_optimum_0": _same_bodies(placement, placements[0]),
                                  "transfer": None if normative is None else transfer_entry(
                                      normative.gaits[v], placement, normative.placement, None)}
            record["step1_reductions_pct"] = r1
        records[speed_key(v)] = record
    r1 = records[speed_key(speed0)]["step1_reductions_pct"]
    changing = sum(not _same_bodies(p, placements[0]) for p in placements[1:])
    return {"placement_speed_m_s": speed0, "speeds": records, "design_changes": changing > 0,
            "optima_changing_bodies": changing,
            "recommended": _recommended(optima, placements, stiffness, r1, stiffness_bounds)}


def _recommended(optima, placements, stiffness, r1, stiffness_bounds) -> dict:
    """The design of :func:`robust_choice` on ``R1``, with its step 2 on the study's gaits and both
    step-2 designs worn on every kept optimum of their speed."""
    choice, worst, mean = robust_choice(r1)
    speeds = sorted(optima)
    chosen = stiffness if choice == 0 else optimize_stiffness([optima[v][0].gait for v in speeds], placements[choice],
                                                              stiffness_bounds)
    specific, general = {}, {}
    for v in speeds:
        design = _speed_design(chosen, v)
        specific[speed_key(v)] = {
            "stiffness_N_per_m": design.stiffness, "free_length_m": design.free_length_r,
            "reductions_on_optima_pct": [evaluate_design(o.gait, chosen, design_kind="speed_specific").reduction_pct
                                         for o in optima[v]]}
        general[speed_key(v)] = [evaluate_design(o.gait, chosen, design_kind="general").reduction_pct
                                 for o in optima[v]]
    return {"rule": RECOMMENDATION_RULE, "optimum": choice, "single_optimum_design": choice == 0,
            **_uv(placements[choice]), "worst_case_reduction_pct": worst, "mean_reduction_pct": mean,
            "single_optimum_worst_case_reduction_pct": min(r1[0]),
            "single_optimum_mean_reduction_pct": float(np.mean(r1[0])),
            "speed_specific": specific,
            "general": {"stiffness_N_per_m": chosen.general_stiffness, "free_length_m": chosen.general_free_length,
                        "reductions_on_optima_pct": general}}


# ------------------------------------------------------------------------------------- stages
def _write_json(path: Path, data) -> None:
    path.write_text(json.dumps(data, indent=2, allow_nan=False) + "\n", encoding="utf-8")


def _read_json(path: Path):
    return json.loads(Path(path).read_text(encoding="utf-8"))


def spread_placement_stage(context) -> None:
    """Step 1 on every kept optimum but the first at the placement speed: ``optimum_<k>/`` (the
    ``placement/`` files, ``PlacementResult.save``) and ``placements.json`` (the optima searched)."""
    config = context.config
    kept = load_optima(context.upstream[context.params["gait"]]).within(config.gait.optima_margin_pct)
    searched = {}
    for k, optimum in enumerate(kept[1:], start=1):
        optimize_placement(optimum.gait, stiffness=config.placement.stiffness_N_per_m,
                           resolution=config.placement.resolution).save(
            context.out / optimum_placement_folder(k))
        searched[str(k)] = optimum_placement_folder(k)
    _write_json(context.out / PLACEMENTS_FILE, {"speed_m_s": config.placement.speed_m_s, "optima": searched})


def design_spread_stage(context) -> None:
    """:func:`design_spread` of the study's stage folders: ``spread.json`` (``docs/outputs.md``).

    ``context.params``: ``gaits``, ``[speed, gait stage]`` pairs; ``normative_gaits``,
    ``[speed, stage, sub-folder]`` triples (empty without the normative stages).
    """
    config, up, params = context.config, context.upstream, context.params
    margin = config.gait.optima_margin_pct
    every = {float(v): load_optima(up[name]) for v, name in params["gaits"]}
    optima = {v: every[v].within(margin) for v in every}
    placement = load_placement(up["placement"])
    searched = _read_json(up[SPREAD_PLACEMENT] / PLACEMENTS_FILE)["optima"]
    placements = [placement] + [load_placement(up[SPREAD_PLACEMENT] / searched[str(k)])
                                for k in range(1, len(optima[placement.speed]))]
    normative = None
    if params["normative_gaits"]:
        own = load_placement(up["normative_placement"])
        normative = NormativeDesigns({float(v): Gait.load(up[stage] / folder) for v, stage, folder in
                                      params["normative_gaits"]},
                                     own, stiffness_with_placement(load_stiffness(up["normative_stiffness"]), own))
    spread = design_spread(optima, placements, stiffness_with_placement(load_stiffness(up["stiffness"]), placement),
                           stiffness_bounds=tuple(config.stiffness.bounds_N_per_m), normative=normative)
    for v, kept in optima.items():
        dropped = dict(every[v].dropped)
        dropped.update({o.start: f"J {o.objective_gap_pct:+.3g} % above the best (beyond the margin)"
                        for o in every[v].optima[len(kept):]})
        spread["speeds"][speed_key(v)]["dropped"] = dropped
    _write_json(context.out / SPREAD_FILE, {"optima_margin_pct": margin, "restarts": config.gait.restarts,
                                            "distinct_rule": DISTINCT_RULE, **spread})


def design_spread_summary(directory: Path) -> dict:
    """``summary.json["design_spread"]``: the stage's ``spread.json``."""
    return {"design_spread": _read_json(Path(directory) / SPREAD_FILE)}
