"""Step 1 restricted to a pair of u bands (optimize_placement bands=) and the ranking of all pairs."""

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.device.design_space import BAND_WIDTH, BANDS, band_of
from walkassist.errors import InputError
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import (
    BatchObjective,
    band_pair_table,
    load_placement,
    optimize_placement,
    rank_band_pairs,
)
from walkassist.optimize.placement import BAND_PAIRS, band_bounds, placement_at_bounds

STIFFNESS = 5000.0
#: A pair's search is the one step 1 runs for that pair, so the best pair's optimum is step 1's
#: bit for bit; 1e-6 W (4e-8 of Eq. 2 here) is the margin of the "no pair below step 1" check,
#: which also holds for searches that end with Nelder-Mead (fatol 1e-9 W) at the same optimum.
SAME_OPTIMUM_W = 1e-6


@pytest.fixture(scope="module")
def gait():
    return synthetic_gait(HumanModel(), 1.3, frames=81, seed=1)


@pytest.fixture(scope="module")
def unrestricted(gait):
    return optimize_placement(gait, STIFFNESS)


@pytest.fixture(scope="module")
def ranking(gait):
    return rank_band_pairs(gait, stiffness=STIFFNESS)


def test_band_bounds_stay_in_their_band():
    """The restricted u interval of each band starts at its lower edge and ends within 2e-10 of its
    top edge, and band_of puts both ends in the band (the top edge itself is the next body's)."""
    for band in range(len(BANDS)):
        low, high = band_bounds(band)
        assert low == pytest.approx(band * BAND_WIDTH, abs=1e-15)
        assert (band + 1) * BAND_WIDTH - 1e-9 < high <= min((band + 1) * BAND_WIDTH, 1.0)
        assert band_of(low) == band and band_of(high) == band
        if band < len(BANDS) - 1:
            assert band_of((band + 1) * BAND_WIDTH) == band + 1


@pytest.mark.slow
def test_every_pair_is_ranked_once_and_its_optimum_lies_in_its_bands(gait, ranking):
    assert sorted(e.bands for e in ranking) == sorted(BAND_PAIRS) and len(BAND_PAIRS) == 10
    assert [e.objective_W for e in ranking] == sorted(e.objective_W for e in ranking)
    for entry in ranking:
        r = entry.placement
        b1, b2 = entry.bands
        assert (band_of(r.u1), band_of(r.u2)) == (b1, b2)
        assert r.body1.startswith(BANDS[b1][0]) and r.body2.startswith(BANDS[b2][0])
        assert r.starts and all(start.bands == (b1, b2) for start in r.starts)
        for start in r.starts:
            assert (band_of(start.x["u1"]), band_of(start.x["u2"])) == (b1, b2)
        assert r.settings["bands"] == [b1, b2] and r.gait is gait
        assert entry.reduction_pct == pytest.approx(100 * (1 - entry.objective_W / gait.objective), rel=1e-12)
        assert entry.as_dict()["bodies"] == list(entry.stems)
    table = band_pair_table(ranking)
    assert len(table.splitlines()) == 11 and "-".join(ranking[0].stems) in table.splitlines()[1]


@pytest.mark.slow
def test_no_pair_beats_step_1_and_the_best_pair_is_step_1(unrestricted, ranking):
    """Each pair's search space is part of step 1's, so none ends below step 1's optimum; the best
    pair is the bands of step 1's optimum, with the same Eq. 2 and design."""
    for entry in ranking:
        assert entry.objective_W >= unrestricted.objective_assisted - SAME_OPTIMUM_W
    # by construction: step 1 is the best of the very pair searches the ranking runs
    assert ranking[0].placement.design == unrestricted.design
    assert ranking[0].objective_W == unrestricted.objective_assisted
    assert [start.as_dict() for start in unrestricted.starts] == sorted(
        (start.as_dict() for entry in ranking for start in entry.placement.starts), key=lambda s: s["bands"])
    best = ranking[0].placement
    ends = {int(band_of(unrestricted.u1)): (unrestricted.u1, unrestricted.v1),
            int(band_of(unrestricted.u2)): (unrestricted.u2, unrestricted.v2)}
    assert set(ranking[0].bands) == set(ends)
    assert best.objective_assisted == pytest.approx(unrestricted.objective_assisted, abs=SAME_OPTIMUM_W)
    for band, (u, v) in ((ranking[0].bands[0], (best.u1, best.v1)), (ranking[0].bands[1], (best.u2, best.v2))):
        np.testing.assert_allclose((u, v), ends[band], atol=1e-4)
    assert best.d_s == pytest.approx(unrestricted.d_s, abs=1e-3)
    # a pair far from it saves visibly less: the ranking separates pairs of bodies
    assert ranking[-1].reduction_pct < ranking[0].reduction_pct - 5.0


@pytest.mark.parametrize("bands, fixed, edge", [
    ((1, 3), {"v1": 0.0, "v2": 0.05, "d_s": -0.85}, False),
    ((2, 3), {"v1": 0.05, "v2": 0.0, "d_s": -1.0}, True),  # the optimum presses on both top edges
])
def test_restricted_optimum_matches_a_grid_over_the_pair(gait, bands, fixed, edge):
    """With v1, v2, d_s fixed, a 201 x 201 grid of (u1, u2) over the two bands (top edges included up
    to the margin) agrees with the restricted optimizer: never below it, and at the same point."""
    result = optimize_placement(gait, STIFFNESS, bands=bands, fixed=fixed)
    u1, u2 = np.meshgrid(np.linspace(*band_bounds(bands[0]), 201), np.linspace(*band_bounds(bands[1]), 201),
                         indexing="ij")
    values = BatchObjective(gait).evaluate(u1.ravel(), fixed["v1"], u2.ravel(), fixed["v2"], fixed["d_s"], STIFFNESS)
    i = int(np.argmin(values))
    assert values[i] < gait.objective - 1.0  # the slice has a real optimum
    assert result.objective_assisted <= values[i] + 1e-9
    assert (result.u1, result.u2) == pytest.approx((u1.ravel()[i], u2.ravel()[i]), abs=2e-3)
    assert (band_of(result.u1), band_of(result.u2)) == bands
    flags = result.as_dict()["on_search_bound"]
    if edge:
        assert result.u1 == pytest.approx(0.6, abs=1e-9) and result.u2 == pytest.approx(0.8, abs=1e-9)
        assert result.body1 == "thigh_r" and result.body2 == "pelvis"
        assert flags[:2] == ["u1 = 0.600: band edge thigh/pelvis (hip), bound of the thigh band search",
                             "v1 = +5.0 cm: upper bound"]
        assert flags[2] == "u2 = 0.800: band edge pelvis/trunk (lumbar), bound of the pelvis band search"
    else:
        assert not any(line.startswith("u") for line in flags)


def test_a_fixed_u_in_its_band_is_kept_and_the_record_round_trips(gait, tmp_path):
    result = optimize_placement(gait, STIFFNESS, bands=(4, 2), fixed={"u1": 0.9}, resolution=5)
    assert result.u1 == 0.9 and band_of(result.u2) == 2
    flags = result.as_dict()["on_search_bound"]
    result.save(tmp_path / "p")
    loaded = load_placement(tmp_path / "p")
    assert loaded.settings["bands"] == [4, 2]
    assert loaded.on_search_bound == flags == placement_at_bounds(loaded.as_dict())


def test_placement_at_bounds_names_band_edges_as_bounds_of_a_restricted_search():
    record = {"u1": 0.4, "v1_m": 0.01, "u2": 0.79, "v2_m": 0.0, "d_s": 0.0}
    assert placement_at_bounds(record) == ["u1 = 0.400: band edge shank/thigh (knee)"]
    restricted = ["u1 = 0.400: band edge shank/thigh (knee), bound of the thigh band search"]
    assert placement_at_bounds(record, bands=(2, 3)) == restricted
    assert placement_at_bounds({**record, "settings": {"bands": [2, 3]}}) == restricted
    assert placement_at_bounds({**record, "u1": 0.0}, bands=(0, 3)) == ["u1 = 0.000: lower bound (foot, toe end)"]


def test_worker_processes_give_the_same_ranking(gait):
    options = {"stiffness": STIFFNESS, "resolution": 5, "starts": 2}
    here = rank_band_pairs(gait, [(0, 2), (1, 3), (3, 4)], **options)
    forked = rank_band_pairs(gait, [(0, 2), (1, 3), (3, 4)], processes=2, **options)
    assert all(e.placement.gait is gait for e in forked)
    for a, b in zip(here, forked):
        assert a.bands == b.bands
        assert {**a.placement.as_dict(), "wall_time_s": 0} == {**b.placement.as_dict(), "wall_time_s": 0}


@pytest.mark.parametrize("bands", [(1, 1), (0, 5), (-1, 2), (1,), (1, 2, 3), "12", (1.0, 2), (True, 2), 3])
def test_bad_bands(gait, bands):
    """Refused before any search."""
    with pytest.raises(InputError) as caught:
        optimize_placement(gait, bands=bands)
    assert caught.value.field == "bands" and "\n" not in str(caught.value)
    assert "pair of distinct integer band indices 0-4" in str(caught.value)


@pytest.mark.parametrize("fixed", [{"u1": 0.5}, {"u1": 0.4}, {"u2": 0.79}])
def test_a_fixed_u_outside_its_band_is_refused(gait, fixed):
    """bands=(1, 4): u1 on the shank [0.2, 0.4) (0.4 is the knee on the thigh), u2 on the trunk."""
    with pytest.raises(InputError, match="band") as caught:
        optimize_placement(gait, bands=(1, 4), fixed=fixed)
    assert caught.value.field == f"fixed[{next(iter(fixed))!r}]"


@pytest.mark.parametrize("call, field", [
    (lambda g: rank_band_pairs(g, []), "pairs"),
    (lambda g: rank_band_pairs(g, 3), "pairs"),
    (lambda g: rank_band_pairs(g, [(0, 1), (2, 2)]), "pairs[1]"),
    (lambda g: rank_band_pairs(g, [(0, 1), (1, 0)]), "pairs[1]"),
    (lambda g: rank_band_pairs(g, bands=(0, 1)), "bands"),
    (lambda g: rank_band_pairs(g, [(0, 1)], processes=0), "processes"),
])
def test_bad_ranking_input(gait, call, field):
    with pytest.raises(InputError) as caught:
        call(gait)
    assert caught.value.field == field and "\n" not in str(caught.value)
