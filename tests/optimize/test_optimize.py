"""Batched objective, its gradient, and the two optimization steps."""

import numpy as np
import pytest

from walkassist.device import Attachment
from walkassist import HumanModel
from walkassist.device import Design, assist, assist_design, springs_for_design
from walkassist.errors import InputError
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.model.power import positive_part_integral
from walkassist.optimize import (
    BatchObjective,
    optimize_placement,
    optimize_stiffness,
    placement_table,
    stiffness_sensitivity,
)
from walkassist.optimize.batch import positive_part_mean
from walkassist.optimize.placement import BAND_PAIRS
from walkassist.optimize.stiffness import _grid_then_simplex

LOW = np.array([0.0, -0.05, 0.0, -0.05, -1.0])
HIGH = np.array([1.0, 0.05, 1.0, 0.05, 1.0])


@pytest.fixture(scope="module")
def model():
    return HumanModel()


@pytest.fixture(scope="module")
def gait(model):
    return synthetic_gait(model, 1.3, frames=81, seed=1)


@pytest.fixture(scope="module")
def objective(gait):
    return BatchObjective(gait)


def test_batched_equals_one_at_a_time(gait, objective):
    """Matrix-product formulation vs the model's point Jacobians and Eq. 2, design by design."""
    x = np.random.default_rng(7).uniform(LOW, HIGH, size=(40, 5))
    k = np.random.default_rng(8).uniform(0.0, 20000.0, size=40)
    batch = objective.evaluate(*x.T, k, per_joint=True)
    changed = 0
    for xi, ki, row in zip(x, k, batch):
        assisted = assist_design(gait, Design(*xi, ki))
        np.testing.assert_allclose(row, list(assisted.objective_per_joint.values()), rtol=1e-10, atol=1e-10)
        changed += abs(assisted.objective - gait.objective) > 1e-3
    assert changed >= 10  # most random designs do act on the body


def test_batched_free_length_override(gait, objective):
    design = Design(0.5, 0.04, 0.72, 0.03, 0.0, 7000.0)
    length = 0.95 * springs_for_design(gait, design)[0].resting_length
    value = objective.evaluate(0.5, 0.04, 0.72, 0.03, 0.0, 7000.0, free_length=length)[0]
    assert value == pytest.approx(assist_design(gait, design, free_length=length).objective, rel=1e-12)


def test_smooth_objective_close_to_exact_and_matches_spring_module(gait, objective):
    x = (0.5, 0.04, 0.72, 0.03, -0.4)
    smooth = objective.evaluate(*x, 6000.0, width=1e-3)[0]
    assert smooth == pytest.approx(assist(gait, springs_for_design(gait, Design(*x, 6000.0)), width=1e-3).objective,
                                   rel=1e-12)
    assert smooth == pytest.approx(objective.evaluate(*x, 6000.0)[0], rel=2e-3)


def test_positive_part_mean_matches_objective_module():
    rng = np.random.default_rng(0)
    t = np.cumsum(rng.uniform(0.005, 0.02, 60))
    p = rng.standard_normal((30, 60))
    np.testing.assert_allclose(positive_part_mean(t, np.r_[0.5 * np.diff(t)[0], 0.5 * (np.diff(t)[:-1] + np.diff(t)[1:]),
                                                        0.5 * np.diff(t)[-1]], p),
                               positive_part_integral(t, p) / (t[-1] - t[0]), rtol=1e-12)


@pytest.mark.parametrize("x", [(0.5, 0.03, 0.7, 0.02, -0.3, 5000.0), (0.3, -0.02, 0.9, 0.04, -0.6, 3000.0),
                               (0.85, 0.01, 0.1, 0.03, -0.8, 8000.0)])
def test_gradient_matches_finite_differences(objective, x):
    value, grad = objective.value_and_gradient(*x, width=1e-3)
    assert value == pytest.approx(objective.evaluate(*x, width=1e-3)[0], rel=1e-12)
    assert np.linalg.norm(grad) > 0.0
    fd = np.zeros(6)
    for i in range(6):
        h = 1e-6 * max(1.0, abs(x[i]))
        xp, xm = np.array(x), np.array(x)
        xp[i] += h
        xm[i] -= h
        fd[i] = (objective.evaluate(*xp, width=1e-3)[0] - objective.evaluate(*xm, width=1e-3)[0]) / (2 * h)
    # central differences: truncation O(h^2) and round-off ~1e-16 f / h
    np.testing.assert_allclose(grad, fd, rtol=1e-5, atol=1e-7 * (1.0 + np.abs(fd).max()))


def test_known_answer_linear_torsion_spring():
    """Moment tau = c theta + d theta', theta = A sin(w t). A parallel linear spring (moment -kappa theta)
    leaves P = ((c + kappa) theta + d theta') theta' = A^2 w / 2 [d w + R cos(2 w t - phi)],
    R = sqrt(d^2 w^2 + (c + kappa)^2), whose mean positive part grows with R: the optimum is
    kappa* = -c with f* = A^2 w^2 d / 2."""
    c, d, amp, w = -60.0, 4.0, 0.4, 2 * np.pi
    t = np.linspace(0.0, 1.0, 4001)
    dt = np.diff(t)
    weights = np.r_[0.5 * dt[0], 0.5 * (dt[:-1] + dt[1:]), 0.5 * dt[-1]]
    theta, rate = amp * np.sin(w * t), amp * w * np.cos(w * t)

    def f(a, b):  # a: kappa in [0, 200] N m/rad (normalized); b: unused second variable
        kappa = 200.0 * a[:, None]
        return positive_part_mean(t, weights, ((c + kappa) * theta + d * rate) * rate) + 0.0 * b

    (a, _), value = _grid_then_simplex(f, 41, 400)
    # f - f* grows only like |kappa - kappa*|^3 (R - d w ~ (kappa - kappa*)^2), so the location is
    # found less sharply than the value
    assert 200.0 * a == pytest.approx(-c, rel=1e-3)
    assert value == pytest.approx(amp**2 * w**2 * d / 2, rel=1e-5)  # trapezoid of a smooth periodic function


def test_placement_slice_matches_brute_force(gait):
    fixed = {"u1": 0.5, "v1": 0.04, "v2": 0.04}
    result = optimize_placement(gait, stiffness=6000.0, fixed=fixed)
    objective = BatchObjective(gait)
    u2, d_s = np.meshgrid(np.linspace(0.0, 1.0, 401), np.linspace(-1.0, 1.0, 201), indexing="ij")
    values = objective.evaluate(0.5, 0.04, u2.ravel(), 0.04, d_s.ravel(), 6000.0)
    i = int(np.argmin(values))
    assert values[i] < objective.baseline - 0.05  # the slice has a real optimum
    assert result.objective_assisted <= values[i] + 1e-9
    assert result.u2 == pytest.approx(u2.ravel()[i], abs=0.01)
    assert result.d_s == pytest.approx(d_s.ravel()[i], abs=0.03)
    assert (result.u1, result.v1, result.v2) == (0.5, 0.04, 0.04)


def test_placement_result(gait):
    result = optimize_placement(gait, resolution=10, starts=2, refine=False)
    d = result.as_dict()
    for key in ("speed_m_s", "stiffness_N_per_m", "u1", "v1_m", "u2", "v2_m", "d_s", "body1", "body2",
                "free_length_m", "objective_baseline_W", "objective_assisted_W", "reduction_pct", "evaluations",
                "point1_m", "point2_m"):
        assert key in d
    # two local starts in each of the 10 band pairs
    assert len(d["starts"]) == 20 and [s["bands"] for s in d["starts"][::2]] == [list(p) for p in BAND_PAIRS]
    assert d["settings"]["resolution"] == 10 and d["settings"]["starts"] == 2
    assert result.objective_assisted == pytest.approx(min(r.objective_W for r in result.starts))
    assert all(r.objective_W <= r.coarse_objective_W for r in result.starts)
    assert result.reduction_pct > 0.0
    right, left = result.springs()
    assert left.body1.endswith("_l") or left.body1 in ("pelvis", "trunk")
    assert assist(gait, [right, left]).objective == pytest.approx(result.objective_assisted, rel=1e-12)
    assert result.evaluations > 1000


def test_stiffness_sensitivity_runs_each_factor(gait):
    results = stiffness_sensitivity(gait, 4000.0, factors=(0.5, 2.0), resolution=5, refine=False)
    assert [r.stiffness for r in results.values()] == [2000.0, 8000.0]
    assert "8000" in placement_table(results)


def test_optimize_stiffness(model):
    gaits = [synthetic_gait(model, s, frames=61, seed=1) for s in (1.0, 1.4)]
    placement = Attachment(0.5, 0.04, 0.72, 0.03)
    result = optimize_stiffness(gaits, placement, grid=41)
    d = result.as_dict()
    assert [s["speed_m_s"] for s in d["speed_specific"]] == [1.0, 1.4]
    assert d["general"]["free_length_m"] == result.general_free_length
    rng = np.random.default_rng(2)
    for g, spec, gen in zip(gaits, result.speed_specific, result.general):
        obj = BatchObjective(g)
        # never worse than no device (k = 0 is in the box) nor than random designs in the box
        assert spec.objective <= obj.baseline + 1e-12
        sample = obj.evaluate(0.5, 0.04, 0.72, 0.03, rng.uniform(-1, 1, 2000), rng.uniform(0, 50000, 2000))
        assert spec.objective <= sample.min() + 1e-9
        assert spec.objective == pytest.approx(obj.evaluate(0.5, 0.04, 0.72, 0.03, spec.d_s, spec.stiffness)[0])
        if abs(gen.d_s) <= 1.0:  # the general design is then a candidate of the speed-specific problem
            assert spec.objective <= gen.objective + 1e-9
    mean = np.mean([g.objective for g in result.general])
    assert mean == pytest.approx(result.general_mean_objective)


@pytest.mark.parametrize("call, field", [
    (lambda o: o.evaluate(1.5, 0.0, 0.5, 0.0, 0.0, 1000.0), "u1"),
    (lambda o: o.evaluate(0.5, 0.0, 0.5, -0.2, 0.0, 1000.0), "v2"),
    (lambda o: o.evaluate(0.5, 0.0, 0.5, 0.0, np.nan, 1000.0), "d_s"),
    (lambda o: o.evaluate(0.5, 0.0, 0.7, 0.0, 0.0, -1.0), "stiffness"),
])
def test_bad_batch_input(objective, call, field):
    with pytest.raises(InputError) as err:
        call(objective)
    assert err.value.field == field


def test_bad_optimizer_input(gait):
    with pytest.raises(InputError, match="stiffness"):
        optimize_placement(gait, stiffness=-10.0)
    with pytest.raises(InputError, match="fixed"):
        optimize_placement(gait, fixed={"w": 1.0})
    with pytest.raises(InputError, match="different bodies") as caught:
        optimize_placement(gait, fixed={"u1": 0.45, "u2": 0.55})  # both ends on the thigh
    assert caught.value.field == "fixed"
    for name, value in (("resolution", 12), ("resolution", 0), ("resolution", 10.0), ("starts", 0),
                        ("starts", True)):
        with pytest.raises(InputError) as caught:
            optimize_placement(gait, **{name: value})
        assert caught.value.field == name and "\n" not in str(caught.value)
    with pytest.raises(InputError, match="placement"):
        optimize_stiffness([gait], {"u1": 0.5})
    with pytest.raises(InputError, match="u2"):
        optimize_stiffness([gait], {"u1": 0.5, "v1_m": 0.0, "u2": 2.0, "v2_m": 0.0})


def test_placement_variables_on_a_bound_or_band_edge_are_flagged():
    """placement_at_bounds lists u on a band edge (the joint centre between two bodies) or at 0/1,
    |v| = 5 cm and |d_s| = 1, within 0.1 % of each range, and nothing inside."""
    from walkassist.optimize import placement_at_bounds

    inside = {"u1": 0.55, "v1_m": 0.01, "u2": 0.71, "v2_m": -0.049, "d_s": 0.997}
    assert placement_at_bounds(inside) == []
    on = {"u1": 0.6, "v1_m": -0.05, "u2": 0.2 + 0.4e-3, "v2_m": 0.05, "d_s": -1.0}
    assert placement_at_bounds(on) == ["u1 = 0.600: band edge thigh/pelvis (hip)", "v1 = -5.0 cm: lower bound",
                                       "u2 = 0.200: band edge foot/shank (ankle)", "v2 = +5.0 cm: upper bound",
                                       "d_s = -1.00: lower bound"]
    ends = placement_at_bounds({**inside, "u1": 0.0, "u2": 1.0})
    assert ends == ["u1 = 0.000: lower bound (foot, toe end)", "u2 = 1.000: upper bound (trunk, neck end)"]


def test_a_step_1_optimum_on_a_bound_is_flagged_in_placement_json(gait, tmp_path):
    """With u1 and v1 held on the hip centre and the v bound, the optimum's record and its saved
    placement.json name both; load_placement reads the file back."""
    from walkassist.optimize import load_placement

    result = optimize_placement(gait, fixed={"u1": 0.6, "v1": -0.05}, resolution=5)
    flags = result.as_dict()["on_search_bound"]
    assert flags[:2] == ["u1 = 0.600: band edge thigh/pelvis (hip)", "v1 = -5.0 cm: lower bound"]
    result.save(tmp_path / "p")
    assert load_placement(tmp_path / "p").on_search_bound == flags


def test_optimize_stiffness_takes_a_mapping_of_speed_to_gait(model):
    """{speed: gait} (what predict_speeds returns) gives the result of the list of its gaits; anything
    else is one InputError naming what is expected."""
    gaits = {1.0: synthetic_gait(model, 1.0, frames=61, seed=1), 1.4: synthetic_gait(model, 1.4, frames=61, seed=1)}
    placement = Attachment(0.5, 0.04, 0.72, 0.03)
    by_speed = optimize_stiffness(gaits, placement, grid=9, maxfev=40).as_dict()
    listed = optimize_stiffness(list(gaits.values()), placement, grid=9, maxfev=40).as_dict()
    for record in (by_speed, listed):
        record.pop("wall_time_s")
    assert by_speed == listed
    for bad, field in (({1.0: gaits[1.0], 1.4: 1.4}, "gaits[1.4]"), ({}, "gaits"), (gaits[1.0], "gaits"),
                       ([gaits[1.0], "gait"], "gaits[1]")):
        with pytest.raises(InputError, match=field.replace("[", r"\[")) as caught:
            optimize_stiffness(bad, placement, grid=9)
        assert "\n" not in str(caught.value) and "mapping of speed to Gait" in str(caught.value)
