"""How realistic is a gait? Compare it with the normative adult data of Bovi et al. (2011).

Notes
-----
:func:`validate` compares a :class:`~walkassist.gait.Gait` with :func:`reference_at` ``(speed,
height)`` of the gait and scores (targets: :class:`ValidationTargets`):

- cadence ``f`` and stride length ``L_s``: relative error ``e = 100 (x - x_ref) / x_ref`` %,
  ``|e| <= 10``;
- right hip flexion, knee flexion (``-knee_angle_r``) and ankle dorsiflexion, resampled
  linearly to 0, 1, ..., 100 % of the cycle (``p = 100 t / T``): Pearson correlation
  ``r = cov(x, y) / (sigma_x sigma_y)`` with the reference mean curve (hip, knee ``>= 0.9``,
  ankle ``>= 0.8``), and, for information, the RMS difference after removing each curve's mean
  (deg), ``sqrt(mean(((x - mean x) - (y - mean y))^2))``, which ignores Bovi's ankle offset;
- summed positive power of hip, knee and ankle of both legs,
  ``P+ = sum_j (1/T) integral_0^T max(0, P_j) dt / m`` (W/kg, :func:`walkassist.model.power.positive_power`),
  against the reference's per-subject work rate, ``|e| <= 25`` %; and, for information, against
  the whole-cycle positive power of the mean power curves;
- vertical ground reaction force of the right foot in body weights ``F_y / (m g)``: first peak
  (largest sample in 0-30 % of the cycle) and second peak (30-60 %) each within the band
  ``[min(a, F_ref - k s), max(b, F_ref + k s)]``, where ``a``-``b`` = 1.0-1.3 BW (the band at the
  paper's speeds) and ``F_ref``, ``s`` are that peak's per-subject mean and between-subject
  SD in the reference at the gait's speed and height (``k`` = 2): the band widens only where the
  reference's own spread reaches beyond 1.0-1.3 BW (fast walking, short bodies: Bovi's first
  peak is 1.26 +- 0.10 BW for a 1.50 m walker at 1.6 m/s), and the minimum between the peaks is
  below both (the curve has two humps);
- kinetic realism (its own verdict, :attr:`GaitValidation.kinetics_passed`, which does not enter
  :attr:`GaitValidation.passed`): Pearson correlations of the right hip, knee and ankle moment
  (internal, extension/plantarflexion positive, N m/kg) and power (W/kg) with the reference's mean
  curves; the hip's negative work in 20-55 % of the cycle, ``integral max(0, -P_hip) dt`` (J/kg),
  as % of the reference mean curve's; the right foot's stance % (:attr:`Gait.stance_fraction`)
  against the reference's, in percentage points;
- normative bands, for information: how many of the 101 points of each right-leg angle, moment
  and power curve fall within the reference's mean +- SD at that point (``|x - mu| <= sigma``;
  the ankle angle against Bovi's curve re-zeroed at initial contact, as
  :func:`walkassist.gait.data.reference.bovi_coordinates` does, since Bovi's ankle carries an offset of
  about -22 deg there), next to the correlations with the mean.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Mapping

import numpy as np

from ...errors import InputError
from ...model import JOINT_NAMES
from ...model.power import positive_part_integral, positive_power
from .reference import MOMENT_SIGNS, GaitReference, reference_at
from .result import Gait

#: The files :meth:`GaitValidation.write` writes into a gait folder.
VALIDATION_FILES = ("validation.json", "validation.txt")

#: Joints of both legs whose positive work is compared (the reference has no lumbar/neck data).
LEG_JOINTS = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r", "hip_flexion_l", "knee_angle_l", "ankle_angle_l")
#: Our right-leg angle (deg) -> (reference curve, sign turning ours into the reference's convention).
ANGLE_CURVES = {
    "hip_flexion_deg": ("hip_flexion_r", 1.0),
    "knee_flexion_deg": ("knee_angle_r", -1.0),
    "ankle_dorsiflexion_deg": ("ankle_angle_r", 1.0),
}
#: Window (% of the cycle) of the hip's late-stance negative work: the energy a passive hip spring stores.
HIP_NEGATIVE_WINDOW = (20.0, 55.0)
#: Cycle windows (% of the cycle) holding the first and second vertical GRF peaks.
FIRST_PEAK_WINDOW = (0.0, 30.0)
SECOND_PEAK_WINDOW = (30.0, 60.0)


@dataclass(frozen=True)
class ValidationTargets:
    """Acceptance targets of a gait against the reference (the GRF band widened with the reference's spread).

    Attributes
    ----------
    cadence_percent, stride_length_percent : float
        Largest relative error, %.
    hip_correlation, knee_correlation, ankle_correlation : float
        Smallest Pearson correlation with the reference mean curve.
    positive_work_percent : float
        Largest relative error of the summed positive power, %.
    grf_peak_low_BW, grf_peak_high_BW : float
        Range of each vertical GRF peak, body weights, widened by ``grf_peak_sd``.
    grf_peak_sd : float
        The range of a peak reaches at least this many between-subject SDs either side of the
        reference's mean peak (module Notes); 0 keeps the fixed range.
    hip_moment_correlation, knee_moment_correlation, ankle_moment_correlation : float
        Kinetic realism: smallest Pearson correlation of the right-leg joint moment with the
        reference's mean moment curve.
    hip_power_correlation, knee_power_correlation, ankle_power_correlation : float
        The same for the joint powers.
    hip_negative_work_low_percent, hip_negative_work_high_percent : float
        Range of the hip's negative work in 20-55 % of the cycle, % of the reference's.
    stance_points : float
        Largest difference of the right foot's stance from the reference's, percentage points.

    Raises
    ------
    InputError
        If a target is not a finite number >= 0, or ``grf_peak_low_BW > grf_peak_high_BW``.
    """

    cadence_percent: float = 10.0
    stride_length_percent: float = 10.0
    hip_correlation: float = 0.9
    knee_correlation: float = 0.9
    ankle_correlation: float = 0.8
    positive_work_percent: float = 25.0
    grf_peak_low_BW: float = 1.0
    grf_peak_high_BW: float = 1.3
    grf_peak_sd: float = 2.0
    hip_moment_correlation: float = 0.90
    knee_moment_correlation: float = 0.75
    ankle_moment_correlation: float = 0.95
    hip_power_correlation: float = 0.85
    knee_power_correlation: float = 0.60
    ankle_power_correlation: float = 0.90
    hip_negative_work_low_percent: float = 65.0
    hip_negative_work_high_percent: float = 135.0
    stance_points: float = 3.0

    def __post_init__(self):
        for item in fields(self):
            value = getattr(self, item.name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value) \
                    or value < 0:
                raise InputError(f"targets.{item.name}", value, "a finite number >= 0")
        for low, high in (("grf_peak_low_BW", "grf_peak_high_BW"),
                          ("hip_negative_work_low_percent", "hip_negative_work_high_percent")):
            if getattr(self, low) > getattr(self, high):
                raise InputError(f"targets.{low}", getattr(self, low), f"at most targets.{high} ({getattr(self, high):g})")


@dataclass(frozen=True)
class Metric:
    """One compared quantity.

    Attributes
    ----------
    key : str
        Identifier with its unit, e.g. ``"cadence_steps_per_min"``.
    label : str
        Readable name with unit.
    value : float
        The gait's value (NaN if undefined).
    reference : float or None
        The reference value, None where the metric is itself a comparison (correlation, RMS).
    relative_error_percent : float or None
        ``100 (value - reference) / reference`` where that is meaningful.
    target : str
        The acceptance target, "" for information only.
    passed : bool or None
        None for information-only metrics.
    group : {"motion", "kinetics"}
        ``motion`` metrics decide :attr:`GaitValidation.passed`; ``kinetics`` metrics (kinetic
        realism) decide :attr:`GaitValidation.kinetics_passed`.
    """

    key: str
    label: str
    value: float
    reference: float | None
    relative_error_percent: float | None
    target: str
    passed: bool | None
    group: str = "motion"

    def as_dict(self) -> dict:
        """JSON-ready: NaN becomes None."""
        return {"value": _json(self.value), "reference": _json(self.reference),
                "relative_error_percent": _json(self.relative_error_percent),
                "target": self.target or None, "passed": self.passed, "group": self.group}


@dataclass(frozen=True)
class GaitValidation:
    """The result of :func:`validate`.

    Attributes
    ----------
    speed, height, mass : float
        Of the gait: m/s, m, kg.
    reference : GaitReference
        The normative data the gait was compared with.
    metrics : tuple of Metric
    curves : Mapping of str to ndarray (101,)
        The gait's right-leg angles resampled to ``reference.pct``, deg, in the reference's sign
        convention (keys as in ``reference.mean``), and ``grf_vertical_BW``.
    """

    speed: float
    height: float
    mass: float
    reference: GaitReference
    metrics: tuple[Metric, ...]
    curves: Mapping[str, np.ndarray]

    @property
    def passed(self) -> bool:
        """True when every gated motion metric (spatio-temporal, angles, work, GRF) meets its target."""
        return all(m.passed for m in self.metrics if m.passed is not None and m.group == "motion")

    @property
    def kinetics_passed(self) -> bool:
        """True when every kinetic-realism metric (moments, powers, hip negative work, stance) meets its target."""
        return all(m.passed for m in self.metrics if m.passed is not None and m.group == "kinetics")

    @property
    def failures(self) -> list[str]:
        """One readable line per gated motion metric that misses its target."""
        return self._failures("motion")

    @property
    def kinetics_failures(self) -> list[str]:
        """One readable line per kinetic-realism metric that misses its target."""
        return self._failures("kinetics")

    def _failures(self, group: str) -> list[str]:
        lines = []
        for m in self.metrics:
            if m.passed is False and m.group == group:
                ref = "" if m.reference is None else f" vs reference {m.reference:.4g}"
                err = "" if m.relative_error_percent is None else f" ({m.relative_error_percent:+.1f} %)"
                lines.append(f"{m.label}: {m.value:.4g}{ref}{err}, target {m.target}")
        return lines

    def metric(self, key: str) -> Metric:
        """The metric named ``key`` (see :attr:`Metric.key`)."""
        for m in self.metrics:
            if m.key == key:
                return m
        raise InputError("key", key, f"one of {[m.key for m in self.metrics]}")

    def as_dict(self) -> dict:
        """JSON-ready summary, units in the keys."""
        return {
            "speed_m_s": self.speed, "height_m": self.height, "mass_kg": self.mass,
            "reference": "Bovi et al. 2011, Gait & Posture 33:6-13 (adults)",
            "reference_speed_m_s": self.reference.reference_speed,
            "reference_extrapolated": self.reference.extrapolated,
            "passed": self.passed, "failures": self.failures,
            "kinetics_passed": self.kinetics_passed, "kinetics_failures": self.kinetics_failures,
            "metrics": {m.key: m.as_dict() for m in self.metrics},
        }

    def table(self) -> str:
        """A text table: metric, value, reference, error, target, result."""
        head = ("metric", "value", "reference", "error %", "target", "result")
        rows = [head]
        for m in self.metrics:
            rows.append((m.label, _fmt(m.value), _fmt(m.reference), _fmt(m.relative_error_percent, "+.1f"),
                         m.target or "-", {True: "pass", False: "FAIL", None: "info"}[m.passed]))
        widths = [max(len(r[i]) for r in rows) for i in range(len(head))]
        lines = [f"Gait at {self.speed:.3f} m/s, {self.height:.2f} m, {self.mass:.1f} kg vs Bovi 2011"
                 + (" (extrapolated)" if self.reference.extrapolated else "")]
        for k, r in enumerate(rows):
            lines.append("  ".join(c.ljust(w) if i == 0 else c.rjust(w) for i, (c, w) in enumerate(zip(r, widths))))
            if k == 0:
                lines.append("  ".join("-" * w for w in widths))
        lines.append(f"overall: {'PASS' if self.passed else 'FAIL'} (motion); "
                     f"kinetic realism: {'PASS' if self.kinetics_passed else 'FAIL'}")
        return "\n".join(lines)

    def write(self, folder) -> None:
        """Write ``validation.json`` (:meth:`as_dict`) and ``validation.txt`` (:meth:`table`) into an
        existing folder (a gait folder, or the temporary folder of an atomic write)."""
        folder = Path(folder)
        (folder / VALIDATION_FILES[0]).write_text(json.dumps(self.as_dict(), indent=2, allow_nan=False) + "\n",
                                                  encoding="utf-8")
        (folder / VALIDATION_FILES[1]).write_text(self.table() + "\n", encoding="utf-8")


def validate(gait: Gait, targets: ValidationTargets | None = None) -> GaitValidation:
    """Compare a gait with Bovi et al. (2011) at the gait's speed and body height.

    Parameters
    ----------
    gait : Gait
        One full cycle starting at right-foot initial contact.
    targets : ValidationTargets, optional
        Acceptance targets; the defaults of :class:`ValidationTargets` by default.

    Returns
    -------
    GaitValidation

    Raises
    ------
    InputError
        If ``gait`` is not a Gait, or its speed/height are outside the reference's range
        (:func:`walkassist.gait.data.reference.speed_range`). A gait without ground forces (moments-only
        data) has its GRF metrics reported as not available, not gated.

    Notes
    -----
    The metrics and their equations are listed in the module Notes.
    """
    if not isinstance(gait, Gait):
        raise InputError("gait", gait, "a walkassist.gait.Gait")
    if targets is None:
        targets = ValidationTargets()
    elif not isinstance(targets, ValidationTargets):
        raise InputError("targets", targets, "a walkassist.gait.data.validation.ValidationTargets")
    model = gait.model
    ref = reference_at(gait.speed, model.height)
    time = gait.time - gait.time[0]
    pct = 100.0 * time / gait.stride_time
    metrics: list[Metric] = []

    def relative(name, label, value, reference, limit):
        err = 100.0 * (value - reference) / reference
        metrics.append(Metric(name, label, value, reference, err, f"within {limit:g} %",
                              bool(abs(err) <= limit)))

    relative("cadence_steps_per_min", "cadence (steps/min)", gait.cadence, ref.cadence, targets.cadence_percent)
    relative("stride_length_m", "stride length (m)", gait.stride_length, ref.stride_length,
             targets.stride_length_percent)

    curves = {}
    names = list(model.coordinate_names)
    limits = {"hip_flexion_deg": targets.hip_correlation, "knee_flexion_deg": targets.knee_correlation,
              "ankle_dorsiflexion_deg": targets.ankle_correlation}
    for curve, (coordinate, sign) in ANGLE_CURVES.items():
        ours = np.interp(ref.pct, pct, sign * np.degrees(gait.q[:, names.index(coordinate)]))
        curves[curve] = ours
        theirs = ref.mean[curve]
        r = _pearson(ours, theirs)
        joint = curve.split("_")[0]
        metrics.append(Metric(f"{joint}_correlation", f"{joint} angle correlation", r, None, None,
                              f">= {limits[curve]:g}", bool(r >= limits[curve])))
        rms = float(np.sqrt(np.mean(((ours - ours.mean()) - (theirs - theirs.mean())) ** 2)))
        metrics.append(Metric(f"{joint}_rms_deg", f"{joint} angle RMS, offset removed (deg)", rms,
                              None, None, "", None))
        centre = theirs - theirs[0] if joint == "ankle" else theirs
        metrics.append(_band_metric(f"{joint}_angle", f"{joint} angle", ours, centre, ref.sd[curve], "motion"))

    per_joint = dict(zip(JOINT_NAMES, positive_power(gait.time, gait.powers)))
    work = float(sum(per_joint[j] for j in LEG_JOINTS) / model.mass)
    relative("positive_power_W_per_kg", "positive power hip+knee+ankle (W/kg)", work,
             ref.summed_positive_power, targets.positive_work_percent)
    curve_ref = ref.mean_curve_positive_power
    metrics.append(Metric("positive_power_vs_mean_curves_W_per_kg",
                          "positive power vs mean power curves (W/kg)", work, curve_ref,
                          100.0 * (work - curve_ref) / curve_ref, "", None))

    metrics.extend(_grf_metrics(gait, pct, ref, targets, curves))
    metrics.extend(_kinetic_metrics(gait, pct, ref, targets, curves))
    return GaitValidation(gait.speed, model.height, model.mass, ref, tuple(metrics), curves)


def verdict(gait: Gait, targets: ValidationTargets | None = None) -> GaitValidation | None:
    """:func:`validate`, or None where it has no verdict: a gait outside the reference's range of
    speed and height (or not a Gait), for which :func:`validate` raises."""
    try:
        return validate(gait, targets)
    except InputError:
        return None


def _kinetic_metrics(gait: Gait, pct: np.ndarray, ref: GaitReference, targets: ValidationTargets,
                     curves: dict) -> list[Metric]:
    """Kinetic realism of the right leg: moment and power correlations, hip negative work, stance."""
    names = list(gait.model.coordinate_names)
    mass = gait.model.mass
    metrics = []
    for coordinate, (curve, sign) in MOMENT_SIGNS.items():
        joint = curve.split("_")[0]
        k = names.index(coordinate)
        moment = np.interp(ref.pct, pct, sign * gait.moments[:, k] / mass)
        power = np.interp(ref.pct, pct, gait.powers[:, k - 3] / mass)
        curves[curve], curves[f"{joint}_power_W_per_kg"] = moment, power
        for quantity, ours, theirs in (("moment", moment, ref.mean[curve]),
                                       ("power", power, ref.mean[f"{joint}_power_W_per_kg"])):
            limit = getattr(targets, f"{joint}_{quantity}_correlation")
            r = _pearson(ours, theirs)
            metrics.append(Metric(f"{joint}_{quantity}_correlation", f"{joint} {quantity} correlation", r, None, None,
                                  f">= {limit:g}", bool(r >= limit), "kinetics"))
            band = curve if quantity == "moment" else f"{joint}_power_W_per_kg"
            metrics.append(_band_metric(f"{joint}_{quantity}", f"{joint} {quantity}", ours, ref.mean[band],
                                        ref.sd[band], "kinetics"))
    hip = names.index("hip_flexion_r")
    ours = _negative_work(pct, gait.powers[:, hip - 3] / mass, gait.stride_time)
    theirs = _negative_work(ref.pct, ref.mean["hip_power_W_per_kg"], ref.stride_time)
    share = 100.0 * ours / theirs
    low, high = targets.hip_negative_work_low_percent, targets.hip_negative_work_high_percent
    metrics.append(Metric("hip_negative_work_20_55_J_per_kg", "hip negative work 20-55 % (J/kg)", ours, theirs,
                          share - 100.0, f"{low:g}-{high:g} % of reference", bool(low <= share <= high), "kinetics"))
    stance = 100.0 * gait.stance_fraction
    gap = stance - ref.stance_percent
    metrics.append(Metric("stance_percent", "stance, right foot (%)", stance, ref.stance_percent, None,
                          f"within {targets.stance_points:g} points",
                          None if math.isnan(stance) else bool(abs(gap) <= targets.stance_points), "kinetics"))
    return metrics


def _band_metric(key: str, label: str, ours: np.ndarray, mean: np.ndarray, sd: np.ndarray, group: str) -> Metric:
    """How many points of ``ours`` lie within ``mean +- sd`` (information, module Notes)."""
    inside = int(np.sum(np.abs(ours - mean) <= sd))
    return Metric(f"{key}_within_sd_points", f"{label}: points within mean +- SD (of {len(ours)})", float(inside),
                  None, None, "", None, group)


def _negative_work(pct: np.ndarray, power: np.ndarray, stride_time: float) -> float:
    """``integral max(0, -P) dt`` over :data:`HIP_NEGATIVE_WINDOW` of the cycle (P linear between samples), J/kg."""
    lo, hi = HIP_NEGATIVE_WINDOW
    inside = (pct > lo) & (pct < hi)
    x = np.concatenate([[lo], pct[inside], [hi]])
    return float(positive_part_integral(x, -np.interp(x, pct, power)) * stride_time / 100.0)


def _grf_metrics(gait: Gait, pct: np.ndarray, ref: GaitReference, targets: ValidationTargets,
                 curves: dict) -> list[Metric]:
    """Vertical GRF peaks and the minimum between them, right foot, body weights."""
    if not gait.has_ground_forces:
        return [Metric(key, label, math.nan, ref.parameters[key], None, "", None)
                for key, label in (("grf_first_peak_BW", "vertical GRF first peak (BW), no ground forces"),
                                   ("grf_second_peak_BW", "vertical GRF second peak (BW), no ground forces"))]
    if any(np.shape(f) != (len(gait.time), 2) for k, f in gait.contact_forces.items() if k.startswith("r_")):
        raise InputError("gait.contact_forces", sorted(gait.contact_forces),
                         "right-foot contact points named 'r_...' with forces shaped (frames, 2)")
    force = gait.foot_force("r")
    fy = force[:, 1] / (gait.model.mass * gait.model.gravity)
    curves["grf_vertical_BW"] = np.interp(ref.pct, pct, fy)
    peaks = []
    for window in (FIRST_PEAK_WINDOW, SECOND_PEAK_WINDOW):
        inside = np.flatnonzero((pct >= window[0]) & (pct <= window[1]))
        k = int(inside[np.argmax(fy[inside])])
        peaks.append(k)
    first, second = (float(fy[k]) for k in peaks)
    valley = float(np.min(fy[min(peaks):max(peaks) + 1]))

    def peak(key, label, value):
        low, high = grf_peak_band(ref, key, targets)
        return Metric(key, label, value, ref.parameters[key], None, f"{low:.2f}-{high:.2f} BW",
                      bool(low <= value <= high))

    return [
        peak("grf_first_peak_BW", "vertical GRF first peak (BW)", first),
        peak("grf_second_peak_BW", "vertical GRF second peak (BW)", second),
        Metric("grf_midstance_min_BW", "vertical GRF minimum between peaks (BW)", valley,
               ref.parameters["grf_midstance_min_BW"], None, "below both peaks",
               bool(valley < min(first, second))),
    ]


def grf_peak_band(reference: GaitReference, key: str, targets: ValidationTargets) -> tuple[float, float]:
    """The accepted range of one vertical GRF peak, body weights.

    Parameters
    ----------
    reference : GaitReference
        At the gait's speed and height.
    key : {"grf_first_peak_BW", "grf_second_peak_BW"}
    targets : ValidationTargets

    Returns
    -------
    low, high : float
        BW.

    Notes
    -----
    ``low = min(a, F_ref - k s)``, ``high = max(b, F_ref + k s)`` with ``a``, ``b`` =
    ``grf_peak_low_BW``, ``grf_peak_high_BW``, ``k`` = ``grf_peak_sd`` and ``F_ref``, ``s`` the
    reference's mean and between-subject SD of the peak.
    """
    mean, sd = reference.parameters[key], reference.parameters_sd[key]
    spread = targets.grf_peak_sd * sd
    return min(targets.grf_peak_low_BW, mean - spread), max(targets.grf_peak_high_BW, mean + spread)


def _pearson(x: np.ndarray, y: np.ndarray) -> float:
    """Pearson correlation; NaN when either curve is constant (to rounding)."""
    for curve in (x, y):
        if np.ptp(curve) <= 1e-12 * max(1.0, float(np.max(np.abs(curve)))):
            return math.nan
    dx, dy = x - x.mean(), y - y.mean()
    return float(dx @ dy / math.sqrt(float(dx @ dx) * float(dy @ dy)))


def _json(value):
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _fmt(value, spec: str = ".4g") -> str:
    if value is None:
        return "-"
    return "nan" if not math.isfinite(value) else format(value, spec)
