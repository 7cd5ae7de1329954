"""Normative adult gait of Bovi et al. (2011), interpolated to any walking speed and body height.

Source: Bovi G, Rabuffetti M, Mazzoleni P, Ferrarin M (2011). A multiple-task gait analysis
approach: kinematic, kinetic and EMG reference data for healthy young and adult subjects.
Gait & Posture 33:6-13 (adult group, shipped in ``walkassist/data/bovi2011``).

Notes
-----
**Tasks and interpolation nodes.** The data hold five self-selected speed tasks. Their mean speed
is ``v = L_s f / 120`` (stride length ``L_s`` in m, cadence ``f`` in steps/min): XS 0.852,
S 1.196, Free (called "Natural" in the parameters file) 1.213, M 1.498, L 1.961 m/s. S and Free
are the same condition in practice (1.4 % apart in speed, against a between-subject speed SD of
about 0.1 m/s), so they are pooled into one node "S+Free" (equal-weight average of the means;
SD of the equal-weight mixture ``sqrt((s1^2 + s2^2)/2 + ((m1 - m2)/2)^2)``). Keeping them as two
nodes 0.017 m/s apart would let the sampling noise between them set the slope of the
interpolation. The four nodes are XS, S+Free, M and L; a node's speed is its (pooled) stride
length times its (pooled) cadence / 120.

Every curve (mean and SD), the cadence, stance %, the ground-reaction-force peaks and the joint
work *rates* ``W f / 120`` (W/kg; ``W`` the work per stride in J/kg) are interpolated linearly in
speed between the two bracketing nodes. Stride length, stride time and work per stride are
derived from them so that ``L_s f / 120 = v`` and ``W = rate T`` hold exactly:

    L_s = 120 v / f,      T = 120 / f,      W = rate T

At the nodes these are the tabulated stride length and work (the tabulated mean stride time
differs from 120 / mean cadence by up to 1.6 % because a mean of reciprocals is not the
reciprocal of a mean). The summed positive joint power of hip, knee and ankle of both legs is

    P+ = 2 (W_hip+ + W_knee+ + W_ankle+) / T      [W/kg]

with the per-subject mean positive work per stride ``W+`` (J/kg) of the parameters file. At
0.9, 1.1, 1.3, 1.5 m/s this gives 0.60, 0.86, 1.07, 1.23 W/kg and cadences 91, 103, 114,
123 steps/min. From XS to M these works are 7-17 % *lower* than the whole-cycle positive work
of the mean power curves (:attr:`GaitReference.mean_curve_positive_power`: 0.70, 0.94, 1.18,
1.43 W/kg at the same speeds), although by Jensen's inequality the subjects' mean of
``integral max(0, P)`` cannot be below that of the mean curve: the file's works evidently count
only the main power bursts, and under-state whole-cycle positive work (see ``docs/validation.md``).

**Speed range.** The 1.70 m-equivalent speed must lie in :data:`SPEED_RANGE_M_S`, 0.70 m/s to the
L task's 1.961 m/s. Between 0.70 m/s and the XS node (0.852 m/s) the XS--S+Free segment is
extrapolated linearly (at most 0.15 m/s, 43 % of that segment; :attr:`GaitReference.extrapolated`
is then true and SD curves are floored at 0); there is no extrapolation above L.

**Height scaling** (dynamic similarity: Alexander & Jayes 1983, J Zool 201:135-152; Hof 1996,
"Scaling gait data to body size", Gait & Posture 4:222-223). Bovi's adults are 1.70 m tall
(stride length / body height ratios imply 1.70-1.73 m). With ``s = h / 1.70`` and geometric
similarity (our segment lengths are proportional to height), a subject of height ``h`` at speed
``v`` walks like a 1.70 m subject at the same Froude speed ``v / sqrt(g h)``, i.e. at

    v_ref = v / sqrt(s),

and the data are scaled from ``v_ref`` by Hof's rules: angles, stance %, GRF in body weights
unchanged; stride length ``x s``; cadence ``/ sqrt(s)``; stride time ``x sqrt(s)``;
moments (N m/kg) and work (J/kg) ``x s``; powers (W/kg) ``x sqrt(s)``.

**Units and signs** are the source's: angles in degrees (hip flexion, knee flexion, ankle
dorsiflexion positive; the ankle carries an offset of about -22 deg at initial contact), moments
internal in N m/kg with extension and plantarflexion positive, powers in W/kg, ground reaction
forces in body weights (vertical up, antero-posterior positive forward), 101 samples over one
gait cycle starting at initial contact of the same foot.
"""

from __future__ import annotations

import csv
import functools
import math
import re
from dataclasses import dataclass
from importlib import resources
from types import MappingProxyType
from typing import Mapping

import numpy as np

from ...errors import InputError
from ...model.human import HEIGHT_RANGE_M
from ...model.power import positive_part_integral

#: Height of Bovi's adult subjects, m.
REFERENCE_HEIGHT_M = 1.70
#: Task codes of the curves file (the parameters file calls "Free" "Natural").
TASKS = ("XS", "S", "Free", "M", "L")
#: Interpolation nodes: tasks pooled into each node (S and Free are one condition, see Notes).
NODES = MappingProxyType({"XS": ("XS",), "S+Free": ("S", "Free"), "M": ("M",), "L": ("L",)})
#: Lowest 1.70 m-equivalent speed served (linear extrapolation below the XS node), m/s.
MIN_SPEED_M_S = 0.70
#: Joints with work and power data, and the names used for them here.
JOINTS = ("hip", "knee", "ankle")
#: Curves served, our name -> column prefix in the curves file.
CURVE_COLUMNS = MappingProxyType({
    "hip_flexion_deg": "hip_flex_deg",
    "knee_flexion_deg": "knee_flex_deg",
    "ankle_dorsiflexion_deg": "ankle_dorsi_deg",
    "pelvis_tilt_deg": "pelvis_tilt_deg",
    "hip_moment_N_m_per_kg": "hip_mom_Nm_per_kg",
    "knee_moment_N_m_per_kg": "knee_mom_Nm_per_kg",
    "ankle_moment_N_m_per_kg": "ankle_mom_Nm_per_kg",
    "hip_power_W_per_kg": "hip_pow_W_per_kg",
    "knee_power_W_per_kg": "knee_pow_W_per_kg",
    "ankle_power_W_per_kg": "ankle_pow_W_per_kg",
    "grf_vertical_BW": "grf_vert_BW",
    "grf_ap_BW": "grf_ap_BW",
})
#: Scalar parameters served, our name -> parameter label in the parameters file.
PARAMETER_LABELS = MappingProxyType({
    "cadence_steps_per_min": "Cadence [steps / min]",
    "stride_length_m": "Stride length [m]",
    "stride_time_s": "Stride time [s]",
    "stance_percent": "Stance time [%GC]",
    "hip_positive_work_J_per_kg": "Hip positive work [J / kg]",
    "knee_positive_work_J_per_kg": "Knee positive work [J / kg]",
    "ankle_positive_work_J_per_kg": "Ankle positive work [J / kg]",
    "hip_negative_work_J_per_kg": "Hip negative work [J / kg]",
    "knee_negative_work_J_per_kg": "Knee negative work [J / kg]",
    "ankle_negative_work_J_per_kg": "Ankle negative work [J / kg]",
    "grf_first_peak_BW": "First vertical peak force [BW]",
    "grf_second_peak_BW": "Second vertical peak force [BW]",
    "grf_midstance_min_BW": "Mid stance force min [BW]",
})
_WORK_NAMES = tuple(n for n in PARAMETER_LABELS if "_work_" in n)
_PARAMETER_TASK = {"XS": "XS", "S": "S", "Free": "Natural", "M": "M", "L": "L"}
_PCT = np.linspace(0.0, 100.0, 101)


def _height_exponent(name: str) -> float:
    """Exponent of ``s = h / 1.70`` by which a quantity scales under dynamic similarity (Hof 1996)."""
    if "moment" in name or "work" in name or name == "stride_length_m":
        return 1.0
    if "power" in name or name == "stride_time_s":
        return 0.5
    if name == "cadence_steps_per_min":
        return -0.5
    return 0.0


@dataclass(frozen=True)
class _Task:
    mean: dict[str, np.ndarray]
    sd: dict[str, np.ndarray]


def _read_text(name: str) -> str:
    return resources.files("walkassist").joinpath("data", "bovi2011", name).read_text(encoding="utf-8")


@functools.lru_cache(maxsize=1)
def _load() -> dict[str, _Task]:
    """Curves and parameters of the five tasks, as read from the shipped CSV files."""
    rows = list(csv.DictReader(_read_text("bovi2011_adults_sagittal_wide.csv").splitlines()))
    pct = np.array([float(r["pct_gait_cycle"]) for r in rows])
    if not np.array_equal(pct, _PCT):
        raise RuntimeError("bovi2011 curves file: pct_gait_cycle is not 0, 1, ..., 100")
    params: dict[tuple[str, str], tuple[float, float]] = {}
    for r in csv.DictReader(_read_text("bovi2011_adults_parameters.csv").splitlines()):
        label = re.sub(r"\s+", " ", r["parameter"].strip())
        params[(label, r["task"])] = (float(r["mean"]), float(r["sd"]))
    tasks = {}
    for task in TASKS:
        mean = {n: np.array([float(r[f"{c}_{task}_mean"]) for r in rows]) for n, c in CURVE_COLUMNS.items()}
        sd = {n: np.array([float(r[f"{c}_{task}_sd"]) for r in rows]) for n, c in CURVE_COLUMNS.items()}
        for name, label in PARAMETER_LABELS.items():
            m, s = params[(label, _PARAMETER_TASK[task])]
            mean[name], sd[name] = np.float64(m), np.float64(s)
        tasks[task] = _Task(mean, sd)
    return tasks


def _task_speed(task: _Task) -> float:
    return float(task.mean["stride_length_m"] * task.mean["cadence_steps_per_min"] / 120.0)


@functools.lru_cache(maxsize=1)
def _nodes() -> tuple[np.ndarray, list[_Task]]:
    """Node speeds (m/s, increasing) and the pooled data of each node."""
    tasks = _load()
    pooled = []
    for members in NODES.values():
        group = [tasks[t] for t in members]
        mean = {k: np.mean([g.mean[k] for g in group], axis=0) for k in group[0].mean}
        sd = {k: np.sqrt(np.mean([g.sd[k] ** 2 + (g.mean[k] - mean[k]) ** 2 for g in group], axis=0))
              for k in group[0].sd}
        pooled.append(_Task(mean, sd))
    speeds = np.array([_task_speed(t) for t in pooled])
    return speeds, pooled


def bovi2011_speeds() -> dict[str, float]:
    """Mean speed of each of the five tasks, ``stride length x cadence / 120``, m/s."""
    return {task: _task_speed(data) for task, data in _load().items()}


def reference_node_speeds() -> dict[str, float]:
    """Speed of each interpolation node (XS, S+Free, M, L), m/s, for a 1.70 m subject."""
    return dict(zip(NODES, _nodes()[0].tolist()))


def speed_range(height: float = REFERENCE_HEIGHT_M) -> tuple[float, float]:
    """Walking speeds (m/s) the reference serves for a subject of ``height`` (m).

    Notes
    -----
    ``[0.70, v_L] sqrt(h / 1.70)`` with ``v_L`` = 1.961 m/s the speed of the fastest task.
    """
    _check_height(height)
    factor = math.sqrt(height / REFERENCE_HEIGHT_M)
    return MIN_SPEED_M_S * factor, float(_nodes()[0][-1]) * factor


@dataclass(frozen=True)
class GaitReference:
    """Normative gait at one speed and height (Bovi et al. 2011, interpolated and scaled).

    Attributes
    ----------
    speed : float
        Walking speed asked for, m/s.
    height : float
        Body height asked for, m.
    reference_speed : float
        Speed of a 1.70 m subject at the same Froude number, ``speed sqrt(1.70 / height)``,
        at which the data were interpolated, m/s.
    extrapolated : bool
        True when ``reference_speed`` is below the slowest node (linear extrapolation).
    pct : ndarray, shape (101,)
        Percent of the gait cycle, 0 at initial contact.
    mean, sd : Mapping of str to ndarray (101,)
        Mean and SD curves, names and units in :data:`CURVE_COLUMNS` keys (deg, N m/kg, W/kg, BW).
    parameters, parameters_sd : Mapping of str to float
        Scalar parameters (mean and between-subject SD), names with units as in
        :data:`PARAMETER_LABELS`; ``stride_length_m`` and ``stride_time_s`` are derived from the
        cadence (see module Notes); their SDs are interpolated from the file.
    """

    speed: float
    height: float
    reference_speed: float
    extrapolated: bool
    pct: np.ndarray
    mean: Mapping[str, np.ndarray]
    sd: Mapping[str, np.ndarray]
    parameters: Mapping[str, float]
    parameters_sd: Mapping[str, float]

    @property
    def cadence(self) -> float:
        """Steps per minute."""
        return self.parameters["cadence_steps_per_min"]

    @property
    def stride_length(self) -> float:
        """Stride length, m."""
        return self.parameters["stride_length_m"]

    @property
    def stride_time(self) -> float:
        """Stride time ``120 / cadence``, s."""
        return self.parameters["stride_time_s"]

    @property
    def stance_percent(self) -> float:
        """Stance duration, % of the gait cycle."""
        return self.parameters["stance_percent"]

    @property
    def positive_work(self) -> dict[str, float]:
        """Positive work per stride of one leg's hip, knee, ankle (per-subject means), J/kg."""
        return {j: self.parameters[f"{j}_positive_work_J_per_kg"] for j in JOINTS}

    @property
    def negative_work(self) -> dict[str, float]:
        """Negative work per stride of one leg's hip, knee, ankle (negative numbers), J/kg."""
        return {j: self.parameters[f"{j}_negative_work_J_per_kg"] for j in JOINTS}

    @property
    def positive_power(self) -> dict[str, float]:
        """Positive work of each of hip, knee, ankle, both legs, per unit time ``2 W_j+ / T``,
        W/kg: :attr:`summed_positive_power` split by joint."""
        return {j: 2.0 * w / self.stride_time for j, w in self.positive_work.items()}

    @property
    def summed_positive_power(self) -> float:
        """Positive work of hip, knee and ankle of both legs per unit time, W/kg.

        Notes
        -----
        ``P+ = 2 sum_j W_j+ / T`` with ``W_j+`` the per-stride positive work of one leg's joint j.
        """
        return 2.0 * sum(self.positive_work.values()) / self.stride_time

    @property
    def mean_curve_positive_power(self) -> float:
        """The same as :attr:`summed_positive_power` but from the mean power curves, W/kg.

        Notes
        -----
        ``2 sum_j (1/100) integral_0^100 max(0, P_j(p)) dp`` with ``P_j`` linear between samples.
        Lower than the per-subject figure because averaging across subjects smooths the peaks.
        """
        curves = np.array([self.mean[f"{j}_power_W_per_kg"] for j in JOINTS])
        return float(2.0 * positive_part_integral(self.pct, curves).sum() / 100.0)


def reference_at(speed: float, height: float = REFERENCE_HEIGHT_M) -> GaitReference:
    """Normative gait at ``speed`` (m/s) for a subject of ``height`` (m).

    Parameters
    ----------
    speed : float
        Walking speed, m/s; allowed range :func:`speed_range` ``(height)``, 0.70-1.961 m/s at 1.70 m.
    height : float
        Body height, m (1.40-2.10, the range of :class:`walkassist.model.HumanModel`).

    Returns
    -------
    GaitReference

    Raises
    ------
    InputError
        If the speed is outside the range served for this height, or the height is outside
        1.40-2.10 m.

    Notes
    -----
    With node speeds ``v_k`` and ``v_k <= v_ref <= v_k+1``, every quantity is
    ``y = (1 - w) y_k + w y_k+1`` with ``w = (v_ref - v_k) / (v_k+1 - v_k)``, then scaled by
    ``s^e`` (``s = h / 1.70``, ``e`` per quantity, see the module Notes). Exact at the nodes.
    """
    _check_height(height)
    if not _is_number(speed):
        raise InputError("speed", speed, "a finite walking speed, m/s")
    low, high = speed_range(height)
    if not low <= speed <= high:
        raise InputError("speed", speed, f"{low:.3f} to {high:.3f} m/s for height {height:.2f} m "
                         f"(Bovi 2011 covers 0.852-1.961 m/s at 1.70 m, extrapolated down to 0.70 m/s, "
                         f"scaled by sqrt(height / 1.70))")
    s = height / REFERENCE_HEIGHT_M
    v_ref = speed / math.sqrt(s)
    x, nodes = _nodes()
    i = int(np.clip(np.searchsorted(x, v_ref, side="right") - 1, 0, len(x) - 2))
    w = (v_ref - x[i]) / (x[i + 1] - x[i])
    a, b = nodes[i], nodes[i + 1]

    def blend(field: str, name: str) -> np.ndarray:
        value = (1.0 - w) * getattr(a, field)[name] + w * getattr(b, field)[name]
        if field == "sd":
            value = np.maximum(value, 0.0)
        return value * s ** _height_exponent(name)

    mean = {n: blend("mean", n) for n in CURVE_COLUMNS}
    sd = {n: blend("sd", n) for n in CURVE_COLUMNS}
    parameters = {n: float(blend("mean", n)) for n in PARAMETER_LABELS}
    parameters_sd = {n: float(blend("sd", n)) for n in PARAMETER_LABELS}
    cadence_ref = parameters["cadence_steps_per_min"] * math.sqrt(s)
    parameters["stride_length_m"] = 120.0 * v_ref / cadence_ref * s
    parameters["stride_time_s"] = 120.0 / cadence_ref * math.sqrt(s)
    for name in _WORK_NAMES:
        # The work rate (what validation compares) is interpolated; work per stride follows.
        rate = ((1.0 - w) * a.mean[name] * a.mean["cadence_steps_per_min"]
                + w * b.mean[name] * b.mean["cadence_steps_per_min"]) / 120.0
        parameters[name] = float(rate * 120.0 / cadence_ref * s)
    return GaitReference(
        speed=float(speed), height=float(height), reference_speed=float(v_ref),
        extrapolated=bool(v_ref < x[0]), pct=_PCT.copy(),
        mean=MappingProxyType(mean), sd=MappingProxyType(sd),
        parameters=MappingProxyType(parameters), parameters_sd=MappingProxyType(parameters_sd),
    )


def bovi_coordinates(reference: GaitReference) -> dict[str, np.ndarray]:
    """The reference's right-leg angles and pelvis tilt as our coordinates, rad, at ``reference.pct``.

    Notes
    -----
    ``hip_flexion_r`` and ``pelvis_tilt`` are the data's (same signs as ours: ``thigh segment angle
    = pelvis_tilt + hip_flexion`` in both); ``knee_angle_r = -knee flexion`` (OpenSim sign);
    ``ankle_angle_r`` is the dorsiflexion re-zeroed at initial contact (the data carry an offset of
    about -22 deg there, see the data README).
    """
    ankle = reference.mean["ankle_dorsiflexion_deg"]
    return {
        "hip_flexion_r": np.radians(reference.mean["hip_flexion_deg"]),
        "knee_angle_r": -np.radians(reference.mean["knee_flexion_deg"]),
        "ankle_angle_r": np.radians(ankle - ankle[0]),
        "pelvis_tilt": np.radians(reference.mean["pelvis_tilt_deg"]),
    }


#: Our right-leg joint -> (reference moment curve, sign turning the reference's internal
#: extension/plantarflexion-positive moment into our coordinate's generalized force).
MOMENT_SIGNS = MappingProxyType({
    "hip_flexion_r": ("hip_moment_N_m_per_kg", -1.0),
    "knee_angle_r": ("knee_moment_N_m_per_kg", 1.0),
    "ankle_angle_r": ("ankle_moment_N_m_per_kg", -1.0),
})


def _check_height(height) -> None:
    low, high = HEIGHT_RANGE_M
    if not _is_number(height) or not low <= height <= high:
        raise InputError("height", height, f"a body height from {low} to {high} m (adults)")


def _is_number(value) -> bool:
    return (not isinstance(value, bool) and isinstance(value, (int, float, np.floating, np.integer))
            and math.isfinite(value))
