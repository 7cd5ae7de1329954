"""The runs of a sampled periodic signal: crossings between samples on piecewise-linear signals,
whose crossings are known exactly."""

import numpy as np
import pytest

from walkassist.core.periodic import positive_runs

PHASE = np.linspace(0.0, 1.0, 11)
#: Rises through 0 halfway between samples 1 and 2 (phase 0.15), falls halfway between 5 and 6 (0.55).
TRAPEZOID = np.array([-1.0, -1.0, 1.0, 3.0, 3.0, 1.0, -1.0, -1.0, -1.0, -1.0, -1.0])


def test_a_run_starts_and_ends_between_samples_where_the_lines_cross_zero():
    assert positive_runs(PHASE, TRAPEZOID) == [pytest.approx((0.15, 0.55), abs=1e-12)]
    # a quarter of the way: -1 -> 3 crosses at 0.25 of the interval
    signal = np.array([-1.0, 3.0, 3.0, -1.0, -1.0])
    assert positive_runs(np.linspace(0.0, 1.0, 5), signal) == [pytest.approx((0.0625, 0.6875), abs=1e-12)]


def test_a_run_through_the_end_of_the_cycle_and_the_limits():
    shifted = np.concatenate([TRAPEZOID[4:-1], TRAPEZOID[:5]])  # the same cycle started 0.4 later
    (start, end), = positive_runs(PHASE, shifted)
    assert (start, end - 1.0) == pytest.approx((0.75, 0.15), abs=1e-12)
    assert end - start == pytest.approx(0.4, abs=1e-12)
    assert positive_runs(PHASE, np.ones(11)) == [(0.0, 1.0)]
    assert positive_runs(PHASE, -np.ones(11)) == []
    two = np.array([-1.0, 1.0, -1.0, -1.0, 1.0, -1.0, -1.0, -1.0, -1.0, -1.0, -1.0])
    assert positive_runs(PHASE, two) == [pytest.approx((0.05, 0.15)), pytest.approx((0.35, 0.45))]
