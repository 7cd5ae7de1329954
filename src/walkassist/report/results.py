"""The results a report is made from, and the curves derived from them.

:class:`StudyResults` gathers what a report renders: the gaits (one per speed), their validation
against Bovi 2011, the step-1 placement, its stiffness sensitivity, the step-2 designs, and every
device case worn on every gait (the assisted moments and powers). The study builds it
(:mod:`walkassist.study.results`); the report only reads it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..model.power import positive_part_integral

#: Device cases of the report: none, the step-1 placement design, and the two step-2 designs.
CASES = ("none", "placement", "speed_specific", "general")
CASE_LABELS = {"none": "no device", "placement": "with device (step 1)", "speed_specific": "speed-specific design",
               "general": "general design"}


@dataclass
class StudyResults:
    """Everything a report shows.

    Attributes
    ----------
    gaits : dict of float to Gait
        One gait per speed (m/s), in increasing speed.
    validation : dict of float to dict
        ``validate(gait).as_dict()`` per speed (``validation.json``).
    validation_tables : dict of float to str
        ``validate(gait).table()`` per speed.
    placement : walkassist.optimize.PlacementResult
        Step 1.
    stiffness : walkassist.optimize.StiffnessResult
        Step 2.
    assisted : dict of (float, str) to walkassist.device.AssistedGait
        Every device case of :data:`CASES` but ``"none"`` at every speed (``"placement"`` at the
        placement speed only): the moments and powers the human produces with it.
    sensitivity : dict of str to PlacementResult
        Stiffness factor (``"0.5"``) -> the step-1 optimum at that stiffness.
    timing_s : dict of str to float
        Compute time of each stage, s (empty when unknown).
    normative : StudyResults, optional
        The same two steps on the normative adult's gaits, when the study ran them.
    transfer : dict, optional
        :func:`walkassist.optimize.transfer.transfer_table` of the two sources.
    landscapes : dict of str to dict
        Gait source (``"predicted"``, ``"normative"``) -> step-1 design landscape
        (``PlacementLandscape.as_dict()``), where computed.
    design_spread : dict, optional
        The design over the gait optima (``design_spread/spread.json``, :mod:`walkassist.study.spread`),
        when the study ran it.
    """

    gaits: dict
    validation: dict
    validation_tables: dict
    placement: object
    stiffness: object
    assisted: dict
    sensitivity: dict = field(default_factory=dict)
    timing_s: dict = field(default_factory=dict)
    normative: "StudyResults | None" = None
    transfer: dict | None = None
    landscapes: dict = field(default_factory=dict)
    design_spread: dict | None = None

    def __post_init__(self):
        if not self.gaits:
            raise InputError("gaits", self.gaits, "at least one gait")
        self.gaits = dict(sorted((float(v), g) for v, g in self.gaits.items()))
        missing = [v for v in self.gaits if v not in self.validation]
        if missing:
            raise InputError("validation", sorted(self.validation), f"an entry for every gait speed (missing {missing})")
        if self.placement.speed not in self.gaits:
            raise InputError("placement.speed_m_s", self.placement.speed, f"one of {list(self.gaits)} m/s")
        designed = sorted(d.speed for d in self.stiffness.speed_specific)
        if designed != list(self.gaits):
            raise InputError("stiffness.speed_specific", designed, f"one design per gait speed {list(self.gaits)}")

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
        return float(self.placement.speed)

    def speed_design(self, speed: float, design: str):
        """The :class:`~walkassist.optimize.SpeedDesign` of ``design`` (``"speed_specific"``, or
        ``"general"`` evaluated at that speed) at ``speed``."""
        if design == "speed_specific":
            entries = self.stiffness.speed_specific
        elif design == "general":
            entries = self.stiffness.general
        else:
            raise InputError("design", design, '"speed_specific" or "general"')
        for entry in entries:
            if entry.speed == speed:
                return entry
        raise InputError("speed", speed, f"one of {self.speeds} m/s")

    def assisted_gait(self, speed: float, case: str):
        """The gait with the device of ``case`` at ``speed`` (:attr:`assisted`)."""
        if case not in CASES[1:]:
            raise InputError("case", case, f"one of {CASES[1:]}")
        if (speed, case) not in self.assisted:
            raise InputError("speed", speed, f"a speed with the {case} device ({sorted(v for v, c in self.assisted if c == case)})")
        return self.assisted[(speed, case)]

    def springs(self, speed: float, case: str):
        """The two springs of a device case at ``speed`` (empty for ``"none"``)."""
        return () if case == "none" else self.assisted_gait(speed, case).springs

    def objective(self, speed: float, case: str) -> float:
        """Paper Eq. 2 (W) at ``speed`` for a device case, as the optimizers recorded it."""
        if case == "none":
            return float(self.gaits[speed].objective)
        if case == "placement":
            if speed != self.placement_speed:
                raise InputError("speed", speed, f"the placement speed {self.placement_speed} m/s")
            return float(self.placement.objective_assisted)
        return float(self.speed_design(speed, case).objective)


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
