"""validate(gait): perfect scores on the reference itself, hand-computed work and GRF metrics."""

import json
import math

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.gait import Gait
from walkassist.gait.data.reference import reference_at
from walkassist.gait.data.validation import ValidationTargets, validate, verdict

FRAMES = 2001  # pct step 0.05 %, so the GRF knots below are samples


def _reference_motion(model: HumanModel, speed: float, frames: int = 101, ankle_offset_deg: float = 0.0,
                      knee_sign: float = -1.0):
    """One cycle whose right/left angles are the reference means (left = right shifted by 50 %)."""
    ref = reference_at(speed, model.height)
    pct = np.linspace(0.0, 100.0, frames)
    time = pct / 100.0 * ref.stride_time
    names = list(model.coordinate_names)
    q = np.zeros((frames, len(names)))
    q[:, names.index("pelvis_tx")] = speed * time
    q[:, names.index("pelvis_ty")] = model.standing_hip_height
    for side, shift in (("r", 0.0), ("l", 50.0)):
        where = pct if shift == 0.0 else (pct + shift) % 100.0  # the right leg keeps its 100 % sample

        def curve(name):
            return np.radians(np.interp(where, ref.pct, ref.mean[name]))
        q[:, names.index(f"hip_flexion_{side}")] = curve("hip_flexion_deg")
        q[:, names.index(f"knee_angle_{side}")] = knee_sign * curve("knee_flexion_deg")
        q[:, names.index(f"ankle_angle_{side}")] = curve("ankle_dorsiflexion_deg") + math.radians(ankle_offset_deg)
    return time, q


@pytest.mark.parametrize("speed, height", [(1.1, 1.70), (1.4, 1.85)])
def test_the_reference_itself_scores_perfectly(speed, height):
    model = HumanModel(height=height)
    time, q = _reference_motion(model, speed)
    qd = np.gradient(q, time, axis=0)
    qdd = np.gradient(qd, time, axis=0)
    result = validate(Gait.from_motion(model, speed, time, q, qd, qdd))
    for joint in ("hip", "knee", "ankle"):
        assert result.metric(f"{joint}_correlation").value == pytest.approx(1.0, abs=1e-12)
        assert result.metric(f"{joint}_correlation").passed
        assert result.metric(f"{joint}_rms_deg").value < 1e-10
    for key in ("cadence_steps_per_min", "stride_length_m"):
        assert abs(result.metric(key).relative_error_percent) < 1e-9
        assert result.metric(key).passed


def test_angle_metrics_are_offset_invariant_and_catch_a_sign_error(model):
    time, q = _reference_motion(model, 1.3, ankle_offset_deg=12.0, knee_sign=1.0)
    gait = Gait(model, 1.3, time, q, np.zeros_like(q), np.zeros_like(q), np.zeros_like(q),
                _grf(time, lambda p: np.zeros_like(p)))
    result = validate(gait)
    assert result.metric("ankle_correlation").value == pytest.approx(1.0, abs=1e-12)
    assert result.metric("ankle_rms_deg").value < 1e-10
    knee = result.metric("knee_correlation")
    assert knee.value < 0 and knee.passed is False
    assert not result.passed
    assert any(line.startswith("knee angle correlation") for line in result.failures)


def _grf(time, vertical_bw, mass=70.0, g=9.81):
    """Contact forces: the right foot's vertical force (BW as a function of %) split heel/toe."""
    pct = 100.0 * time / time[-1]
    fy = vertical_bw(pct) * mass * g
    heel = np.clip(1.0 - pct / 60.0, 0.0, 1.0)
    zero = np.zeros((len(time), 2))
    return {"r_heel": np.column_stack([np.zeros_like(fy), heel * fy]),
            "r_toe": np.column_stack([np.zeros_like(fy), (1.0 - heel) * fy]),
            "l_heel": zero, "l_toe": zero}


def _work_gait(model, speed, powers, vertical_bw):
    """A gait with reference angles, chosen joint powers ``P_j(phase)`` (W) and a chosen GRF."""
    time, q = _reference_motion(model, speed, frames=FRAMES)
    phase = 2.0 * np.pi * time / time[-1]
    names = list(model.coordinate_names)
    qd = np.zeros_like(q)
    moments = np.zeros_like(q)
    for joint, power in powers.items():
        # P = tau omega with omega = 1 rad/s: the moment is the power.
        qd[:, names.index(joint)] = 1.0
        moments[:, names.index(joint)] = power(phase)
    return Gait(model, speed, time, q, qd, np.zeros_like(q), moments, _grf(time, vertical_bw))


def _two_humps(pct):
    # Knots: 1.10 BW at 12 %, 0.75 BW at 28 %, 1.20 BW at 48 %, off at 62 %.
    return np.interp(pct, [0, 12, 28, 48, 62, 100], [0, 1.10, 0.75, 1.20, 0, 0])


@pytest.mark.parametrize("scale, passes", [(1.0, True), (0.8, True), (1.3, False)])
def test_positive_work_against_a_sine_power(model, scale, passes):
    # (1/T) integral max(0, A sin) dt = A / pi: four leg joints with A sin, A chosen so that they
    # sum to scale x the reference. A purely negative leg power adds nothing, and the lumbar
    # power must not count (the reference has no lumbar data).
    ref = reference_at(1.3)
    share = scale * ref.summed_positive_power * model.mass * np.pi / 4.0
    def sine(phase):
        return share * np.sin(phase)
    powers = {"hip_flexion_r": sine, "hip_flexion_l": sine, "knee_angle_r": sine, "ankle_angle_l": sine,
              "ankle_angle_r": lambda phase: -share * np.abs(np.sin(phase)),
              "lumbar_extension": lambda phase: 500.0 * np.sin(phase)}
    result = validate(_work_gait(model, 1.3, powers, _two_humps))
    metric = result.metric("positive_power_W_per_kg")
    expected = 4 * share / np.pi / model.mass
    # Piecewise-linear integration of a sampled sine: relative error O(1/N^2) ~ 1e-6.
    assert metric.value == pytest.approx(expected, rel=1e-5)
    assert metric.relative_error_percent == pytest.approx(100.0 * (scale - 1.0), abs=1e-3)
    assert metric.passed is passes
    assert result.passed is passes
    assert any("positive power" in line for line in result.failures) is (not passes)


def test_vertical_grf_peaks_and_valley(model):
    result = validate(_work_gait(model, 1.3, {}, _two_humps))
    assert result.metric("grf_first_peak_BW").value == pytest.approx(1.10, rel=1e-12)
    assert result.metric("grf_second_peak_BW").value == pytest.approx(1.20, rel=1e-12)
    assert result.metric("grf_midstance_min_BW").value == pytest.approx(0.75, rel=1e-12)
    assert all(result.metric(k).passed for k in ("grf_first_peak_BW", "grf_second_peak_BW", "grf_midstance_min_BW"))
    gait = _work_gait(model, 1.3, {}, _two_humps)
    assert result.metric("stance_percent").value == pytest.approx(100.0 * gait.stance_fraction)


def test_a_single_hump_fails_the_grf_criteria(model):
    def hump(pct):
        return np.interp(pct, [0, 30, 60, 100], [0, 1.5, 0, 0])
    result = validate(_work_gait(model, 1.3, {}, hump))
    for key in ("grf_first_peak_BW", "grf_second_peak_BW", "grf_midstance_min_BW"):
        assert result.metric(key).passed is False
    assert len([line for line in result.failures if "vertical GRF" in line]) == 3


def _first_peak(height_bw):
    """Two humps with the first peak at ``height_bw`` (second 1.15 BW, valley 0.75 BW)."""
    def vertical(pct):
        return np.interp(pct, [0, 12, 28, 48, 62, 100], [0, height_bw, 0.75, 1.15, 0, 0])
    return vertical


@pytest.mark.parametrize("speed, height, first, passes", [
    (1.3, 1.70, 1.35, False),  # reference 1.10 +- 0.085 BW: mean + 2 SD (1.27) is inside, 1.3 stays the limit
    (1.3, 1.70, 0.95, True),   # ... but its mean - 2 SD (0.93) is below 1.0
    (1.6, 1.50, 1.35, True),   # reference 1.26 +- 0.10 BW: the band reaches 1.46
    (1.6, 1.50, 1.50, False),
])
def test_grf_peak_band_follows_the_reference_spread(speed, height, first, passes):
    model = HumanModel(height=height, mass=70.0)
    metric = validate(_work_gait(model, speed, {}, _first_peak(first))).metric("grf_first_peak_BW")
    assert metric.value == pytest.approx(first, rel=1e-12)
    assert metric.passed is passes
    low, high = (float(x) for x in metric.target.removesuffix(" BW").split("-"))
    assert low <= 1.0 and high >= 1.3


def test_grf_peak_band_without_spread_is_the_fixed_band():
    model = HumanModel(height=1.50, mass=70.0)
    gait = _work_gait(model, 1.6, {}, _first_peak(1.35))
    metric = validate(gait, ValidationTargets(grf_peak_sd=0.0)).metric("grf_first_peak_BW")
    assert metric.passed is False and metric.target == "1.00-1.30 BW"


@pytest.mark.parametrize("field, value", [("grf_peak_sd", -1.0), ("cadence_percent", math.nan),
                                          ("hip_correlation", "0.9"), ("grf_peak_low_BW", 1.5)])
def test_bad_targets_are_named(field, value):
    with pytest.raises(InputError) as info:
        ValidationTargets(**{field: value})
    assert info.value.field == f"targets.{field}"


def test_reports_are_json_ready_and_readable(model):
    time, q = _reference_motion(model, 1.3)
    constant = np.tile(q[:1], (len(time), 1))
    constant[:, 0] = q[:, 0]
    gait = Gait(model, 1.3, time, constant, np.zeros_like(q), np.zeros_like(q), np.zeros_like(q),
                _grf(time, _two_humps))
    result = validate(gait)
    # Constant angles: correlation undefined -> NaN in the metric, None in JSON, and a failure.
    assert math.isnan(result.metric("hip_correlation").value)
    data = json.loads(json.dumps(result.as_dict(), allow_nan=False))
    assert data["metrics"]["hip_correlation"]["value"] is None
    assert data["passed"] is False and data["failures"] == result.failures
    assert data["metrics"]["cadence_steps_per_min"]["passed"] is True
    table = result.table()
    for metric in result.metrics:
        assert metric.label in table
    assert "FAIL" in table and "pass" in table and "info" in table


def test_a_gait_without_ground_forces_has_its_grf_metrics_not_available(model):
    """Moments-only lab data carry no ground forces: nothing to gate, nothing invented."""
    time, q = _reference_motion(model, 1.3)
    z = np.zeros_like(q)
    result = validate(Gait(model, 1.3, time, q, z, z, z, {}, source="measured"))
    for key in ("grf_first_peak_BW", "grf_second_peak_BW"):
        metric = result.metric(key)
        assert metric.passed is None and np.isnan(metric.value)
    assert np.isnan(result.metric("stance_percent").value)


def test_bad_input(model):
    with pytest.raises(InputError) as info:
        validate("not a gait")
    assert info.value.field == "gait"
    time, q = _reference_motion(model, 1.3)
    z = np.zeros_like(q)
    with pytest.raises(InputError) as info:
        validate(Gait(model, 1.3, time, q, z, z, z, {"r_heel": np.zeros((3, 2))}))
    assert info.value.field == "gait.contact_forces"
    with pytest.raises(InputError) as info:
        validate(Gait(model, 2.5, time, q, z, z, z, _grf(time, _two_humps)))
    assert info.value.field == "speed"


def test_the_verdict_is_the_validation_or_none_where_there_is_none(model):
    """``verdict``: what the multistart fallback, the co-design, the sweep and the CLI's warnings ask."""
    time, q = _reference_motion(model, 1.3)
    z = np.zeros_like(q)
    gait = Gait(model, 1.3, time, q, z, z, z, _grf(time, _two_humps))
    assert verdict(gait).as_dict() == validate(gait).as_dict()
    assert verdict(Gait(model, 2.5, time, q, z, z, z, _grf(time, _two_humps))) is None  # beyond the reference
    assert verdict("not a gait") is None
