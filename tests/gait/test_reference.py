"""The Bovi 2011 reference: exact at the tasks, linear and monotonic between, scaled, guarded."""

import math
from importlib import resources

import numpy as np
import pytest

from walkassist.errors import InputError
from walkassist.gait.data.reference import (
    CURVE_COLUMNS,
    GaitReference,
    bovi2011_speeds,
    reference_at,
    reference_node_speeds,
    speed_range,
)


def _raw_curves() -> dict[str, np.ndarray]:
    """The shipped curves file read independently of the module (numpy, not csv)."""
    path = resources.files("walkassist").joinpath("data", "bovi2011", "bovi2011_adults_sagittal_wide.csv")
    table = np.genfromtxt(str(path), delimiter=",", names=True)
    return {name: table[name] for name in table.dtype.names}


def _node_curve(raw, name: str, node: str) -> np.ndarray:
    tasks = {"XS": ("XS",), "S+Free": ("S", "Free"), "M": ("M",), "L": ("L",)}[node]
    return np.mean([raw[f"{CURVE_COLUMNS[name]}_{t}_mean"] for t in tasks], axis=0)


def test_task_speeds_match_the_data_readme_and_the_speed_per_height_column():
    # README: "Mean speeds ~ 0.85, 1.20, 1.21, 1.50, 1.96 m/s"; the file's own "speed / BH"
    # column (a mean of per-subject ratios) must agree with 1.70 m x it to within 2 %.
    speeds = bovi2011_speeds()
    assert [round(speeds[t], 2) for t in ("XS", "S", "Free", "M", "L")] == [0.85, 1.20, 1.21, 1.50, 1.96]
    speed_per_bh = {"XS": 49.259, "S": 69.79, "Free": 71.358, "M": 87.328, "L": 115.44}
    for task, value in speed_per_bh.items():
        assert speeds[task] == pytest.approx(1.70 * value / 100.0, rel=0.02)


def test_exact_at_the_nodes():
    raw = _raw_curves()
    for node, speed in reference_node_speeds().items():
        ref = reference_at(speed)
        assert not ref.extrapolated
        for name in ("hip_flexion_deg", "knee_flexion_deg", "ankle_power_W_per_kg", "grf_vertical_BW"):
            np.testing.assert_allclose(ref.mean[name], _node_curve(raw, name, node), rtol=0, atol=1e-12)
        assert ref.stride_length * ref.cadence / 120.0 == pytest.approx(speed, rel=1e-12)
    # Single-task nodes reproduce the parameters file exactly (values copied from it).
    xs = reference_at(reference_node_speeds()["XS"])
    assert xs.cadence == pytest.approx(87.736, rel=1e-12)
    assert xs.stride_length == pytest.approx(1.1655, rel=1e-12)
    assert xs.positive_work == pytest.approx({"hip": 0.10599, "knee": 0.031096, "ankle": 0.23104}, rel=1e-9)
    assert xs.stance_percent == pytest.approx(65.357, rel=1e-12)


@pytest.mark.parametrize("segment", [0, 1, 2])
def test_linear_and_monotonic_between_nodes(segment):
    nodes = list(reference_node_speeds().values())
    low, high = nodes[segment], nodes[segment + 1]
    a, b = reference_at(low), reference_at(high)
    speeds = np.linspace(low, high, 7)
    refs = [reference_at(v) for v in speeds]
    for name in CURVE_COLUMNS:
        values = np.array([r.mean[name] for r in refs])
        lo, hi = np.minimum(a.mean[name], b.mean[name]), np.maximum(a.mean[name], b.mean[name])
        assert np.all(values >= lo - 1e-12) and np.all(values <= hi + 1e-12), name
        steps = np.diff(values, axis=0) * np.sign(b.mean[name] - a.mean[name])
        assert np.all(steps >= -1e-12), name
        # Linear: the midpoint is the average of the ends.
        np.testing.assert_allclose(values[3], 0.5 * (a.mean[name] + b.mean[name]), atol=1e-12)
    for attr in ("cadence", "stride_length", "stance_percent", "summed_positive_power"):
        series = np.array([getattr(r, attr) for r in refs])
        assert np.all(np.diff(series) * np.sign(series[-1] - series[0]) >= -1e-12), attr


def test_design_figures_are_reproduced():
    # DESIGN.md: summed positive work 0.60, 0.86, 1.07, 1.23 W/kg and cadence 91, 104, 114,
    # 123 steps/min at 0.9-1.5 m/s (given to 2-3 digits, hence 2 %).
    for speed, power, cadence in zip((0.9, 1.1, 1.3, 1.5), (0.60, 0.86, 1.07, 1.23), (91, 104, 114, 123)):
        ref = reference_at(speed)
        assert ref.summed_positive_power == pytest.approx(power, rel=0.02)
        assert ref.cadence == pytest.approx(cadence, rel=0.02)
        assert ref.summed_positive_power == pytest.approx(2 * sum(ref.positive_work.values()) / ref.stride_time)
        assert sum(ref.positive_power.values()) == pytest.approx(ref.summed_positive_power, rel=1e-14)
        assert ref.positive_power["ankle"] == pytest.approx(2 * ref.positive_work["ankle"] / ref.stride_time)


def test_mean_curve_power_against_a_fine_grid_integral():
    ref = reference_at(1.3)
    fine = np.linspace(0.0, 100.0, 200_001)
    total = sum(np.trapezoid(np.maximum(np.interp(fine, ref.pct, ref.mean[f"{j}_power_W_per_kg"]), 0.0), fine)
                for j in ("hip", "knee", "ankle"))
    assert ref.mean_curve_positive_power == pytest.approx(2 * total / 100.0, rel=1e-6)


def test_height_scaling_is_dynamic_similarity(rng):
    for speed, height in zip(rng.uniform(0.9, 1.6, 5), rng.uniform(1.5, 1.95, 5)):
        s = height / 1.70
        tall, base = reference_at(speed, height), reference_at(speed / math.sqrt(s))
        assert tall.reference_speed == pytest.approx(base.speed)
        assert tall.stride_length * tall.cadence / 120.0 == pytest.approx(speed, rel=1e-12)
        assert tall.stride_length == pytest.approx(base.stride_length * s, rel=1e-12)
        assert tall.cadence == pytest.approx(base.cadence / math.sqrt(s), rel=1e-12)
        assert tall.summed_positive_power == pytest.approx(base.summed_positive_power * math.sqrt(s), rel=1e-12)
        np.testing.assert_allclose(tall.mean["knee_flexion_deg"], base.mean["knee_flexion_deg"], atol=1e-12)
        np.testing.assert_allclose(tall.mean["hip_moment_N_m_per_kg"], base.mean["hip_moment_N_m_per_kg"] * s,
                                   atol=1e-12)


def test_extrapolation_below_the_slowest_task_is_flagged():
    ref = reference_at(0.75)
    assert isinstance(ref, GaitReference) and ref.extrapolated
    assert all(np.all(sd >= 0) for sd in ref.sd.values())
    assert ref.cadence < reference_at(0.86).cadence
    assert speed_range() == pytest.approx((0.70, bovi2011_speeds()["L"]))


@pytest.mark.parametrize("speed", [0.69, 1.97, -1.0, float("nan"), float("inf"), "fast", True, None])
def test_bad_speeds_raise_input_error(speed):
    with pytest.raises(InputError) as info:
        reference_at(speed)
    assert info.value.field == "speed"


def test_speed_range_depends_on_height_and_bad_heights_raise():
    low, high = speed_range(2.0)
    assert low == pytest.approx(0.70 * math.sqrt(2.0 / 1.70))
    with pytest.raises(InputError, match="for height 2.00 m"):
        reference_at(0.72, 2.0)
    for height in (1.2, 2.5, float("nan"), "tall"):
        with pytest.raises(InputError) as info:
            reference_at(1.2, height)
        assert info.value.field == "height"
