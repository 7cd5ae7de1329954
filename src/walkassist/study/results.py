"""A study's results as the report renders them (:class:`walkassist.report.StudyResults`): read
from the stage folders, or gathered from results in memory, with every device case worn on
every gait.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Mapping

from ..device.assist import assist
from ..gait import Gait, validate
from ..optimize.placement import PlacementResult, load_placement
from ..optimize.stiffness import StiffnessResult, load_stiffness
from ..report.results import CASES, StudyResults


def _devices_worn(gaits: Mapping[float, Gait], placement: PlacementResult, stiffness: StiffnessResult) -> dict:
    """``(speed, case) -> AssistedGait`` of every device case but ``"none"`` (the step-1 device at
    its speed only), exact spring law."""
    worn = {(placement.speed, "placement"): assist(gaits[placement.speed], placement.springs())}
    for speed, gait in gaits.items():
        for case in CASES[2:]:
            worn[(speed, case)] = assist(gait, stiffness.springs(gait.model, case, speed))
    return worn


def load_study_results(gait_dirs: Mapping[float, Path], placement_dir: Path, stiffness_dir: Path,
                       timing_s: Mapping[str, float] | None = None) -> StudyResults:
    """Read the stage folders of a study (see ``docs/outputs.md``).

    Parameters
    ----------
    gait_dirs : mapping of float to path
        Speed (m/s) -> gait folder (``Gait.save`` layout plus ``validation.json``).
    placement_dir, stiffness_dir : path
        Folders holding ``placement.json`` (and ``sensitivity.json``) and ``stiffness.json``.
    timing_s : mapping, optional
        Stage name -> compute time, s.
    """
    gaits, validation, tables = {}, {}, {}
    for speed, directory in gait_dirs.items():
        gait = Gait.load(directory)
        gaits[float(speed)] = gait
        validation[float(speed)] = json.loads((Path(directory) / "validation.json").read_text(encoding="utf-8"))
        tables[float(speed)] = validate(gait).table()
    placement, stiffness = load_placement(placement_dir), load_stiffness(stiffness_dir)
    sensitivity_file = Path(placement_dir) / "sensitivity.json"
    sensitivity = {}
    if sensitivity_file.is_file():
        sensitivity = {factor: PlacementResult.from_record(record, placement.model)
                       for factor, record in json.loads(sensitivity_file.read_text(encoding="utf-8"))["results"].items()}
    return StudyResults(gaits, validation, tables, placement, stiffness, _devices_worn(gaits, placement, stiffness),
                        sensitivity, dict(timing_s or {}))


def study_results(gaits, placement: PlacementResult, stiffness: StiffnessResult, sensitivity=None,
                  timing_s=None) -> StudyResults:
    """Gather results in memory.

    Parameters
    ----------
    gaits : sequence of Gait
    placement : PlacementResult
    stiffness : StiffnessResult
    sensitivity : dict of float to PlacementResult, optional
    timing_s : dict, optional
    """
    gaits = {float(g.speed): g for g in gaits}
    checks = {v: validate(g) for v, g in gaits.items()}
    return StudyResults(gaits, {v: c.as_dict() for v, c in checks.items()}, {v: c.table() for v, c in checks.items()},
                        placement, stiffness, _devices_worn(gaits, placement, stiffness),
                        {f"{k:g}": r for k, r in (sensitivity or {}).items()}, dict(timing_s or {}))
