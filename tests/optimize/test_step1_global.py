"""Step 1 is global: never beaten by a brute force over the whole design space nor by a finer one
on a slice, deterministic, and the arguments of the former random search only warn."""

import numpy as np
import pytest
from scipy.optimize import minimize

from walkassist import HumanModel
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import BatchObjective, optimize_placement
from walkassist.optimize.placement import BAND_PAIRS

STIFFNESS = 5000.0
#: Nelder-Mead from a grid point stops within its fatol (1e-9 W) of a minimum; 1e-6 W (3e-8 of
#: Eq. 2 here) leaves room for where two simplexes stop at the same minimum.
SAME_MINIMUM_W = 1e-6


@pytest.fixture(scope="module")
def gait():
    """A seeded synthetic gait (41 frames: a brute force costs designs, hardly frames). Its best
    pair (shank - pelvis) is also the best on the brute-force grid, and the next best pair
    (foot - thigh) is 0.85 W worse, so a search that missed the optimum's region would show."""
    return synthetic_gait(HumanModel(), 1.3, frames=41, seed=0)


@pytest.fixture(scope="module")
def objective(gait):
    return BatchObjective(gait)


@pytest.fixture(scope="module")
def step1(gait):
    return optimize_placement(gait, STIFFNESS)


def _band_edges(band: int) -> tuple[float, float]:
    """u interval of a band, top edge excluded (it is the next body's) except the trunk's u = 1."""
    return (0.2 * band, 0.2 * band + 0.2 - 1e-9) if band < 4 else (0.8, 1.0)


def _grid(objective, pair, u_points, offsets, d_s_points):
    """Eq. 2 (W) on a full grid of one band pair, both ends' offsets on ``offsets`` (m). Returns the
    designs (5, n) and their values (n,)."""
    axes = [np.linspace(*_band_edges(pair[0]), u_points), offsets, np.linspace(*_band_edges(pair[1]), u_points),
            offsets, np.linspace(-1.0, 1.0, d_s_points)]
    designs = np.stack([a.ravel() for a in np.meshgrid(*axes, indexing="ij")])
    return designs, objective.evaluate(*designs, STIFFNESS)


def _value(objective, result) -> float:
    return float(objective.evaluate(result.u1, result.v1, result.u2, result.v2, result.d_s, STIFFNESS)[0])


@pytest.mark.slow
def test_no_point_of_a_brute_force_over_the_whole_design_space_beats_step_1(gait, objective, step1):
    """Every band pair on a grid finer than step 1's coarse grid in v (1.67 cm) and d_s (0.05) (u
    every 1/30), 10^6 designs; then Nelder-Mead on the exact objective from the best grid
    point of the three best pairs. Nothing ends below step 1, pair by pair and overall, and the
    best grid pair is step 1's."""
    best_per_pair = {}
    for pair in BAND_PAIRS:
        designs, values = _grid(objective, pair, 7, np.linspace(-0.05, 0.05, 7), 41)
        k = int(np.argmin(values))
        best_per_pair[pair] = (float(values[k]), designs[:, k])
    found = _value(objective, step1)
    grid_best = min(best_per_pair, key=lambda pair: best_per_pair[pair][0])
    assert found <= best_per_pair[grid_best][0]
    assert best_per_pair[grid_best][0] < found + 0.01 * gait.objective  # the grid comes near: a real check
    assert min(step1.starts, key=lambda start: start.objective_W).bands == grid_best
    pair_optimum = {pair: min(s.objective_W for s in step1.starts if s.bands == pair) for pair in BAND_PAIRS}
    for pair in sorted(best_per_pair, key=lambda p: best_per_pair[p][0])[:3]:
        bounds = [_band_edges(pair[0]), (-0.05, 0.05), _band_edges(pair[1]), (-0.05, 0.05), (-1.0, 1.0)]
        polish = minimize(lambda x: float(objective.evaluate(*x, STIFFNESS)[0]), best_per_pair[pair][1],
                          method="Nelder-Mead", bounds=bounds, options={"xatol": 1e-7, "fatol": 1e-9, "maxfev": 1000})
        assert pair_optimum[pair] <= polish.fun + SAME_MINIMUM_W, pair
        assert found <= polish.fun + SAME_MINIMUM_W


@pytest.mark.slow
def test_a_slice_matches_a_fine_grid(gait, objective, step1):
    """With both offsets held at +5 cm (the ends stay interchangeable: 10 pairs), a grid of u
    every 0.0125 and d_s every 0.025 over every pair: step 1 on the slice is never above it and
    lies at its best point (within 1.5 grid steps); the unrestricted optimum is never above the
    slice's."""
    result = optimize_placement(gait, STIFFNESS, fixed={"v1": 0.05, "v2": 0.05})
    assert result.settings["pairs"] == [list(pair) for pair in BAND_PAIRS]
    best, where = np.inf, None
    for pair in BAND_PAIRS:
        designs, values = _grid(objective, pair, 17, np.array([0.05]), 81)
        k = int(np.argmin(values))
        if values[k] < best:
            best, where = float(values[k]), designs[:, k]
    assert best < gait.objective - 1.0  # the slice has a real optimum
    assert _value(objective, result) <= best
    assert abs(result.u1 - where[0]) <= 0.019 and abs(result.u2 - where[2]) <= 0.019
    assert abs(result.d_s - where[4]) <= 0.0375
    assert (result.v1, result.v2) == (0.05, 0.05)
    assert _value(objective, step1) <= _value(objective, result)


def test_held_offsets_that_differ_search_both_orders(gait):
    """v1 != v2 makes the ends distinguishable: the 20 ordered pairs."""
    result = optimize_placement(gait, STIFFNESS, fixed={"v1": 0.05, "v2": -0.05, "d_s": -0.5}, resolution=5,
                                starts=1)
    assert len(result.settings["pairs"]) == 20 and len(result.starts) == 20
    assert {tuple(p) for p in result.settings["pairs"]} == {(a, b) for a in range(5) for b in range(5) if a != b}


def test_deterministic_and_the_former_arguments_only_warn(gait):
    """The same call gives the same record; seed, restarts, popsize and maxiter change nothing and
    say so in one DeprecationWarning."""
    plain = optimize_placement(gait, STIFFNESS, resolution=10, bands=(1, 3))
    with pytest.warns(DeprecationWarning, match="seed, restarts, popsize, maxiter have no effect") as caught:
        former = optimize_placement(gait, STIFFNESS, resolution=10, bands=(1, 3), seed=7, restarts=3, popsize=10,
                                    maxiter=5)
    assert len(caught) == 1
    assert {**former.as_dict(), "wall_time_s": 0} == {**plain.as_dict(), "wall_time_s": 0}
