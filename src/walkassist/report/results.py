"""The results a report is made from, and the curves derived from them.

:class:`StudyResults` gathers the gaits (one per speed), their validation against Bovi 2011, the
step-1 placement (``placement.json``), its stiffness sensitivity and the step-2 designs
(``stiffness.json``); the assisted moments and powers are recomputed from those designs with
:func:`walkassist.device.assist` (cheap, exact, and the same computation the optimizers made).
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping

import numpy as np

from ..errors import InputError
from ..model.power import positive_part_integral

#: Device cases of the report: none, the step-1 placement design, and the two step-2 designs.
CASES = ("none", "placement", "speed_specific", "general")
CASE_LABELS = {"none": "no device", "placement": "with device (step 1)", "speed_specific": "speed-specific design",
               "general": "general design"}


def _read_json(path: Path):
    return json.loads(Path(path).read_text(encoding="utf-8"))


@dataclass
class StudyResults:
    """Everything a report shows.

    Attributes
    ----------
    gaits : dict of float to Gait
        One gait per speed (m/s), in increasing speed.
    validation : dict of float to dict
        ``validate(gait).as_dict()`` per speed.
    validation_tables : dict of float to str
        ``validate(gait).table()`` per speed.
    placement : dict
        Step 1, as ``PlacementResult.as_dict()`` (placement.json).
    stiffness : dict
        Step 2, as ``StiffnessResult.as_dict()`` (stiffness.json).
    sensitivity : dict
        Stiffness factor (str) -> placement.json-like dict of the step-1 optimum at that stiffness.
    timing_s : dict of str to float
        Compute time of each stage, s (empty when unknown).
    normative : StudyResults, optional
        The same two steps on the normative adult's gaits, when the study ran them.
    transfer : dict, optional
        :func:`walkassist.optimize.transfer.transfer_table` of the two sources.
    landscapes : dict of str to dict
        Gait source (``"predicted"``, ``"normative"``) -> step-1 design landscape
        (``PlacementLandscape.as_dict()``), where computed.
    """

    gaits: dict
    validation: dict
    validation_tables: dict
    placement: dict
    stiffness: dict
    sensitivity: dict = field(default_factory=dict)
    timing_s: dict = field(default_factory=dict)
    normative: "StudyResults | None" = None
    transfer: dict | None = None
    landscapes: dict = field(default_factory=dict)

    def __post_init__(self):
        if not self.gaits:
            raise InputError("gaits", self.gaits, "at least one gait")
        self.gaits = dict(sorted((float(v), g) for v, g in self.gaits.items()))
        missing = [v for v in self.gaits if v not in self.validation]
        if missing:
            raise InputError("validation", sorted(self.validation), f"an entry for every gait speed (missing {missing})")
        if self.placement["speed_m_s"] not in self.gaits:
            raise InputError("placement.speed_m_s", self.placement["speed_m_s"], f"one of {list(self.gaits)} m/s")
        designed = sorted(d["speed_m_s"] for d in self.stiffness["speed_specific"])
        if designed != list(self.gaits):
            raise InputError("stiffness.speed_specific", designed, f"one design per gait speed {list(self.gaits)}")

    # ------------------------------------------------------------------ construction
    @classmethod
    def load(cls, gait_dirs: Mapping[float, Path], placement_dir: Path, stiffness_dir: Path,
             timing_s: Mapping[str, float] | None = None) -> "StudyResults":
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
        from ..gait import Gait, validate

        gaits, validation, tables = {}, {}, {}
        for speed, directory in gait_dirs.items():
            gait = Gait.load(directory)
            gaits[float(speed)] = gait
            validation[float(speed)] = _read_json(Path(directory) / "validation.json")
            tables[float(speed)] = validate(gait).table()
        sensitivity_file = Path(placement_dir) / "sensitivity.json"
        sensitivity = _read_json(sensitivity_file)["results"] if sensitivity_file.is_file() else {}
        return cls(gaits, validation, tables, _read_json(Path(placement_dir) / "placement.json"),
                   _read_json(Path(stiffness_dir) / "stiffness.json"), sensitivity, dict(timing_s or {}))

    @classmethod
    def from_results(cls, gaits, placement, stiffness, sensitivity=None, timing_s=None) -> "StudyResults":
        """Build from in-memory results.

        Parameters
        ----------
        gaits : sequence of Gait
        placement : walkassist.optimize.PlacementResult
        stiffness : walkassist.optimize.StiffnessResult
        sensitivity : dict of float to PlacementResult, optional
        timing_s : dict, optional
        """
        from ..gait import validate

        checks = {float(g.speed): validate(g) for g in gaits}
        return cls({float(g.speed): g for g in gaits}, {v: c.as_dict() for v, c in checks.items()},
                   {v: c.table() for v, c in checks.items()}, placement.as_dict(), stiffness.as_dict(),
                   {f"{k:g}": r.as_dict() for k, r in (sensitivity or {}).items()}, dict(timing_s or {}))

    # ------------------------------------------------------------------ access
    @property
    def speeds(self) -> list[float]:
        """Gait speeds, m/s, increasing."""
        return list(self.gaits)

    @property
    def model(self):
        """The body model (of the first gait; all gaits share it)."""
        return next(iter(self.gaits.values())).model

    @property
    def placement_speed(self) -> float:
        """Speed of step 1, m/s."""
        return float(self.placement["speed_m_s"])

    def speed_design(self, speed: float, design: str) -> dict:
        """The stiffness.json entry of ``design`` (``"speed_specific"`` or ``"general"``) at ``speed``."""
        if design == "speed_specific":
            entries = self.stiffness["speed_specific"]
        elif design == "general":
            entries = self.stiffness["general"]["per_speed"]
        else:
            raise InputError("design", design, '"speed_specific" or "general"')
        for entry in entries:
            if entry["speed_m_s"] == speed:
                return entry
        raise InputError("speed", speed, f"one of {self.speeds} m/s")

    def springs(self, speed: float, case: str):
        """The two springs of a device case at ``speed`` (empty for ``"none"``)."""
        from ..optimize.stiffness import design_springs, stiffness_design_springs

        gait = self.gaits[speed]
        if case == "none":
            return ()
        if case == "placement":
            p = self.placement
            return design_springs(gait, p, p["stiffness_N_per_m"], p["free_length_m"], p["free_length_left_m"])
        if case in ("speed_specific", "general"):
            return stiffness_design_springs(gait, self.stiffness, case)
        raise InputError("case", case, f"one of {CASES}")

    def assisted(self, speed: float, case: str):
        """Moments/powers the human produces with the device of ``case`` at ``speed``.

        Returns
        -------
        walkassist.device.AssistedGait
            For ``"none"`` the unassisted gait's moments (no springs).
        """
        from ..device import assist

        return assist(self.gaits[speed], self.springs(speed, case))

    def objective(self, speed: float, case: str) -> float:
        """Paper Eq. 2 (W) at ``speed`` for a device case, as the optimizers recorded it."""
        if case == "none":
            return float(self.gaits[speed].objective)
        if case == "placement":
            if speed != self.placement_speed:
                raise InputError("speed", speed, f"the placement speed {self.placement_speed} m/s")
            return float(self.placement["objective_assisted_W"])
        return float(self.speed_design(speed, case)["objective_W"])


# ------------------------------------------------------------------------------ curve helpers
def cycle_percent(gait) -> np.ndarray:
    """Percent of the gait cycle of each frame, ``100 t / T``."""
    return 100.0 * (gait.time - gait.time[0]) / gait.stride_time


def window_integral(pct: np.ndarray, values: np.ndarray, window: tuple[float, float], part: str) -> float:
    """Integral over a window of the cycle of the positive or negative part of a curve, unit x %.

    Parameters
    ----------
    pct : ndarray (frames,)
        Percent of cycle, increasing.
    values : ndarray (frames,)
    window : (float, float)
        Start and end, % of cycle.
    part : {"positive", "negative"}
        ``max(0, y)`` or ``max(0, -y)``.

    Notes
    -----
    ``integral_a^b max(0, +-y(p)) dp`` with ``y`` linear between samples (exact), the window ends
    included by linear interpolation. Divide by 100 and multiply by the stride time to get
    seconds instead of percent.
    """
    lo, hi = window
    inside = (pct > lo) & (pct < hi)
    x = np.concatenate([[lo], pct[inside], [hi]])
    y = np.interp(x, pct, values)
    sign = {"positive": 1.0, "negative": -1.0}[part]
    return float(positive_part_integral(x, sign * y))
