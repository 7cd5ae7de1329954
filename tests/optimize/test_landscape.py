"""The step-1 design landscape: its best design, its cells against a brute force, the figure, bad inputs."""

import io
import json

import matplotlib.pyplot as plt
import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.device import Design, assist_design
from walkassist.errors import InputError
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import BatchObjective, optimize_placement, placement_landscape
from walkassist.optimize.landscape import landscape_from_dict, landscape_of_placement
from walkassist.report.figures import fig_landscape

RESOLUTION = 20
STIFFNESS = 5000.0


@pytest.fixture(scope="module")
def gait():
    return synthetic_gait(HumanModel(), 1.3, frames=61, seed=1)


@pytest.fixture(scope="module")
def landscape(gait):
    return placement_landscape(gait, STIFFNESS, resolution=RESOLUTION)


@pytest.mark.slow
def test_best_design_is_the_step1_optimum(gait, landscape):
    """The landscape's cells at resolution 20 are the cells of step 1's coarse stage (the same
    cell search), which step 1 then refines: its optimum is at least as good as the best cell and
    lies in that cell or the next."""
    result = optimize_placement(gait, STIFFNESS, resolution=RESOLUTION)
    (u1, _), (u2, _) = sorted([(result.u1, result.v1), (result.u2, result.v2)])
    best = landscape.best
    assert result.objective_assisted <= best["objective_W"] * (1.0 + 1e-9)
    assert abs(best["u1"] - u1) <= 1.0 / RESOLUTION and abs(best["u2"] - u2) <= 1.0 / RESOLUTION
    assert best["reduction_pct"] == pytest.approx(result.reduction_pct, abs=0.5)
    design = Design(best["u1"], best["v1"], best["u2"], best["v2"], best["d_s"], STIFFNESS)
    assert assist_design(gait, design).objective == pytest.approx(best["objective_W"], rel=1e-10)
    # the landscape read off step 1's coarse stage is the landscape computed on its own, bit for bit
    reused = landscape_of_placement(result)
    for name in ("u1", "v1", "u2", "v2", "d_s", "objective_W", "reduction_pct"):
        np.testing.assert_array_equal(getattr(reused, name), getattr(landscape, name))
    assert reused.evaluations == landscape.evaluations and reused.objective_baseline_W == landscape.objective_baseline_W
    with pytest.raises(InputError):
        landscape_of_placement(optimize_placement(gait, STIFFNESS, resolution=5, bands=(1, 3), refine=False))


def _brute_force(objective, u1_cell, u2_cell):
    """Lowest Eq. 2 (W) on a grid of the cell (edges included) and of v1, v2, d_s."""
    axes = [np.linspace(*u1_cell, 3), np.linspace(*u2_cell, 3), np.linspace(-0.05, 0.05, 11),
            np.linspace(-0.05, 0.05, 11), np.linspace(-1.0, 1.0, 41)]
    u1, u2, v1, v2, d_s = (a.ravel() for a in np.meshgrid(*axes, indexing="ij"))
    return objective.evaluate(u1, v1, u2, v2, d_s, STIFFNESS).min()


@pytest.mark.slow
def test_cells_match_a_brute_force(gait, landscape):
    objective = BatchObjective(gait)
    edges = landscape.edges
    best = np.unravel_index(int(np.nanargmax(landscape.reduction_pct)), landscape.reduction_pct.shape)
    for i, j in (best, (2, 11)):  # the best cell; a foot - thigh cell
        cell = [(edges[k], edges[k + 1] - 1e-9) for k in (i, j)]
        assert landscape.objective_W[i, j] <= _brute_force(objective, *cell) + 0.002 * objective.baseline
        assert edges[i] <= landscape.u1[i, j] <= edges[i + 1] and edges[j] <= landscape.u2[i, j] <= edges[j + 1]
        value = objective.evaluate(landscape.u1[i, j], landscape.v1[i, j], landscape.u2[i, j], landscape.v2[i, j],
                                   landscape.d_s[i, j], STIFFNESS)[0]
        assert value == pytest.approx(landscape.objective_W[i, j], rel=1e-12)


def test_swapping_the_ends_changes_nothing(gait):
    """Why only cells with u1 < u2 are computed."""
    x = np.random.default_rng(4).uniform([0.0, -0.05, 0.0, -0.05, -1.0], [1.0, 0.05, 1.0, 0.05, 1.0], (50, 5))
    objective = BatchObjective(gait)
    np.testing.assert_allclose(objective.evaluate(*x.T, STIFFNESS),
                               objective.evaluate(x[:, 2], x[:, 3], x[:, 0], x[:, 1], x[:, 4], STIFFNESS), rtol=1e-12)


@pytest.mark.slow
def test_grid_layout_and_record(landscape):
    below = np.tril_indices(RESOLUTION)
    assert np.all(np.isnan(landscape.reduction_pct[below]))
    one_body = np.triu(np.ones((RESOLUTION, RESOLUTION), bool), 1) & np.isnan(landscape.d_s)
    assert one_body.sum() == 5 * 6 and np.all(landscape.reduction_pct[one_body] == 0.0)
    record = json.loads(json.dumps(landscape.as_dict(), allow_nan=False))
    assert record["best"]["reduction_pct"] == landscape.best["reduction_pct"] == np.nanmax(landscape.reduction_pct)
    assert record["reduction_pct"][3][1] is None and len(record["edges"]) == RESOLUTION + 1
    assert landscape_from_dict(record).as_dict() == record


@pytest.mark.slow
def test_figure_renders(landscape):
    fig = fig_landscape(landscape)
    fig.savefig(io.BytesIO(), format="png")
    plt.close(fig)
    fig, ax = plt.subplots()
    assert fig_landscape(landscape, ax=ax, title="mine") is fig and ax.get_title() == "mine"
    plt.close(fig)


@pytest.mark.parametrize("call, field", [
    (lambda g: placement_landscape({"gait": 1}), "gait"),
    (lambda g: placement_landscape(g, -1.0), "stiffness"),
    (lambda g: placement_landscape(g, resolution=12), "resolution"),
    (lambda g: placement_landscape(g, resolution=2.5), "resolution"),
    (lambda g: placement_landscape(g, v_points=1), "v_points"),
    (lambda g: placement_landscape(g, d_s_points=True), "d_s_points"),
    (lambda g: placement_landscape(g, tolerance=0.0), "tolerance"),
    (lambda g: fig_landscape({"reduction_pct": []}), "landscape"),
])
def test_bad_input_names_the_field(gait, call, field):
    with pytest.raises(InputError) as err:
        call(gait)
    assert err.value.field == field
