"""Transfer of designs between gait sources: does the device found on one gait work on another?

Notes
-----
For gait sources ``A`` (e.g. the prediction) and ``B`` (e.g. the normative adult), each with its
own step-1 and step-2 designs found by the same settings, the transfer of ``A``'s design to ``B`` is

    transfer_AB = 100 R(design_A on gait_B) / R(design_B on gait_B)      [%]

with ``R`` the Eq. 2 reduction in % (:func:`walkassist.optimize.evaluate_design`, exact spring
law). 100 % means ``A``'s design does on ``B`` all that ``B``'s own optimum does; below 0 it makes
``B`` worse. Step 1 is compared at the placement speed (its fixed stiffness; the free length by
Eq. 4 on the evaluated gait), step 2 at every speed for the speed-specific and the general design
(stiffness and free lengths in m: the same physical device on the same body). The table also says
whether the step-1 optima lie on the same two bodies (in either order: swapping the ends is the
same spring) with the same sign of ``v`` at each body.
"""

from __future__ import annotations

import math
from typing import Mapping

from ..core.labels import speed_key
from ..errors import InputError
from .evaluate import evaluate_design
from .stiffness import stiffness_with_placement

#: The gait sources a transfer table compares, and the direction of the headline figure.
SOURCES = ("predicted", "normative")


def _ratio(value: float, own: float) -> float | None:
    return 100.0 * value / own if own > 0.0 and math.isfinite(value) else None


def transfer_entry(gait_b, design_a, design_b, kind: str | None) -> dict:
    """``design_a`` worn on ``gait_b`` against ``gait_b``'s own ``design_b`` (module Notes).

    Parameters
    ----------
    gait_b : walkassist.gait.Gait
    design_a, design_b
        Designs :func:`~.evaluate.evaluate_design` takes (the same kind).
    kind : {"speed_specific", "general"} or None
        Which design of step-2 results; None for step-1 results.

    Returns
    -------
    dict
        ``reduction_pct`` (of ``design_a`` on ``gait_b``), ``own_reduction_pct`` (of ``design_b``)
        and ``transfer_pct`` (``100 x reduction / own``; None if ``own <= 0``).
    """
    worn = evaluate_design(gait_b, design_a, design_kind=kind).reduction_pct
    own = evaluate_design(gait_b, design_b, design_kind=kind).reduction_pct
    return {"reduction_pct": worn, "own_reduction_pct": own, "transfer_pct": _ratio(worn, own)}


def transfer_table(gaits: Mapping[str, Mapping[float, object]], designs: Mapping[str, tuple[dict, dict]],
                   placement_speed: float) -> dict:
    """Every design of each source worn on the other source's gaits (module Notes).

    Parameters
    ----------
    gaits : mapping
        ``{"predicted": {speed: Gait}, "normative": {speed: Gait}}``, speeds in m/s, the same
        speeds for both.
    designs : mapping
        ``{"predicted": (PlacementResult, StiffnessResult), "normative": (...)}``, e.g. read from
        each source's ``placement.json`` and ``stiffness.json`` (:func:`~.placement.load_placement`,
        :func:`~.stiffness.load_stiffness`).
    placement_speed : float
        The speed of step 1, m/s.

    Returns
    -------
    dict
        ``definition``; ``step1`` with ``predicted_on_normative`` and ``normative_on_predicted``
        (each ``reduction_pct`` of the worn design, ``own_reduction_pct`` of the gait's own
        design, ``transfer_pct``), ``same_bodies`` and ``same_v_signs``; ``speed_specific`` and
        ``general``: per speed key (``"1.30"``, :func:`walkassist.core.labels.speed_key`) the same two entries.
    """
    if sorted(gaits) != sorted(SOURCES) or sorted(designs) != sorted(SOURCES):
        raise InputError("gaits / designs", sorted(gaits), f"one entry for each of {', '.join(SOURCES)}")
    speeds = sorted(gaits["predicted"])
    if sorted(gaits["normative"]) != speeds:
        raise InputError("gaits['normative']", sorted(gaits["normative"]), f"the predicted gaits' speeds {speeds}")
    if placement_speed not in speeds:
        raise InputError("placement_speed", placement_speed, f"one of {speeds} m/s")
    placements = {s: designs[s][0] for s in SOURCES}
    stiffness = {s: stiffness_with_placement(designs[s][1], designs[s][0]) for s in SOURCES}
    directions = (("predicted_on_normative", "predicted", "normative"),
                  ("normative_on_predicted", "normative", "predicted"))
    step1 = {name: transfer_entry(gaits[b][placement_speed], placements[a], placements[b], None)
             for name, a, b in directions}
    ends = {source: {placements[source].body1: placements[source].v1, placements[source].body2: placements[source].v2}
            for source in SOURCES}
    same_bodies = sorted(ends["predicted"]) == sorted(ends["normative"])
    step1.update({
        "speed_m_s": placement_speed,
        "same_bodies": same_bodies,
        "same_v_signs": same_bodies and all((v >= 0) == (ends["normative"][body] >= 0)
                                            for body, v in ends["predicted"].items()),
    })
    table = {"definition": "transfer_pct = 100 x (reduction of the other source's design on this gait) / "
                           "(reduction of this gait's own design), Eq. 2, exact spring law",
             "step1": step1}
    for kind in ("speed_specific", "general"):
        table[kind] = {speed_key(v): {name: transfer_entry(gaits[b][v], stiffness[a], stiffness[b], kind)
                                      for name, a, b in directions}
                       for v in speeds}
    return table
