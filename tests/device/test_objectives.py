"""Design objectives beyond Eq. 2: their values on a fixed motion against an independent evaluation,
the batched steps with joint weights (values and gradients), step 2 and the population design with
an objective, and the objective as a gait NLP's main term at a fixed motion (no solve)."""

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.device import Design, assist, assist_design
from walkassist.device.objective import Objective, ObjectiveTerm
from walkassist.errors import InputError
from walkassist.gait import CollocationSettings, PredictSettings, normative
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.gait.nlp.collocation import HalfCycleProblem, Trajectory
from walkassist.gait.nlp.objectives import PEAK_POWER, REFERENCE_PARAMETER, objective_main_term
from walkassist.model import JOINT_NAMES
from walkassist.optimize import optimize_stiffness
from walkassist.optimize.batch import BatchObjective
from walkassist.optimize.population import LocalShards, optimize_population_design, polish_design
from walkassist.optimize.population_objective import PopulationObjective

ANKLES = Objective((ObjectiveTerm("positive_power", ("ankle_angle",)),))
MIXED = Objective((ObjectiveTerm("positive_power", ("hip_flexion",), weight=2.0),
                   ObjectiveTerm("positive_work", ("knee_angle_r", "knee_angle_l"), weight=1.0)))
HIP_BAND = Design(0.45, 0.03, 0.7, 0.03, -0.3, 5000.0)


def test_the_paper_objective_is_eq2_and_batched_values_are_unchanged(gait, rng):
    assert Objective().is_paper and Objective.of(None).is_paper and not ANKLES.is_paper
    plain, paper = BatchObjective(gait), BatchObjective(gait, Objective())
    x = np.column_stack([rng.uniform(0.41, 0.59, 20), rng.uniform(-0.05, 0.05, 20), rng.uniform(0.61, 0.79, 20),
                         rng.uniform(-0.05, 0.05, 20), rng.uniform(-1, 1, 20)])
    assert np.array_equal(plain(x, 5000.0), paper(x, 5000.0))
    assisted = assist_design(gait, HIP_BAND)
    assert Objective().value(assisted, gait) == pytest.approx(assisted.objective / gait.objective, rel=1e-12)


@pytest.mark.parametrize("objective", [ANKLES, MIXED])
def test_batched_objective_equals_the_objective_of_the_assisted_gait(gait, rng, objective):
    """``value = J f_0``: the batch's weighted per-joint terms against the objective evaluated on the
    assisted gait (``device.assist``), for seeded designs."""
    batch = BatchObjective(gait, objective)
    for _ in range(5):
        design = Design(rng.uniform(0.41, 0.59), rng.uniform(-0.05, 0.05), rng.uniform(0.61, 0.79),
                        rng.uniform(-0.05, 0.05), rng.uniform(-1, 1), 5000.0)
        value = batch.evaluate(design.u1, design.v1, design.u2, design.v2, design.d_s, design.stiffness)[0]
        expected = objective.value(assist_design(gait, design), gait) * gait.objective
        assert value == pytest.approx(expected, rel=1e-10)


def test_weighted_gradient_matches_finite_differences(gait):
    batch = BatchObjective(gait, MIXED)
    x = np.array([0.47, 0.02, 0.72, 0.035, -0.2, 6000.0])
    value, gradient = batch.value_and_gradient(*x, width=1e-3)
    assert value == pytest.approx(batch.evaluate(*x, width=1e-3)[0], rel=1e-12)
    steps = np.array([1e-6, 1e-7, 1e-6, 1e-7, 1e-6, 1e-2])
    for i, h in enumerate(steps):
        up, down = x.copy(), x.copy()
        up[i] += h
        down[i] -= h
        numeric = (batch.evaluate(*up, width=1e-3)[0] - batch.evaluate(*down, width=1e-3)[0]) / (2 * h)
        assert gradient[i] == pytest.approx(numeric, rel=1e-4, abs=1e-6)


def test_peak_moment_and_the_terms_that_are_not_joint_weights(gait):
    assisted = assist_design(gait, HIP_BAND)
    peak = Objective((ObjectiveTerm("peak_moment", ("hip_flexion_r",)),))
    column = gait.model.coordinate_names.index("hip_flexion_r")
    assert peak.term_values(assisted) == [pytest.approx(np.abs(assisted.moments[:, column]).max(), rel=1e-15)]
    with pytest.raises(InputError) as caught:
        BatchObjective(gait, peak)
    assert caught.value.field == "objective"
    metabolic = Objective((ObjectiveTerm("metabolic"),))
    with pytest.raises(InputError) as caught:
        metabolic.term_values(assisted)
    assert caught.value.field == "objective[0].kind"
    assert metabolic.term_values(assisted, muscles=lambda kind, names: 3.5) == [3.5]


def test_objective_records_are_checked_naming_the_term():
    assert Objective.of([{"kind": "positive_power", "joints": ["ankle_angle"]}]) == ANKLES
    for record, field in (([{"kind": "power"}], "objective[0].kind"),
                          ([{"kind": "peak_moment", "joints": ["elbow"]}], "objective[0].joints[0]"),
                          ([{"kind": "positive_power", "weight": -1.0}], "objective[0].weight"),
                          ([{"kind": "muscle_force"}], "objective[0].muscles")):
        with pytest.raises(InputError) as caught:
            Objective.of(record)
        assert caught.value.field == field


def test_step2_with_an_objective_reports_eq2_of_the_design_it_finds(gait):
    placement = HIP_BAND.attachment
    paper = optimize_stiffness([gait], placement, grid=11, maxfev=60)
    ankles = optimize_stiffness([gait], placement, grid=11, maxfev=60, objective=ANKLES)
    assert "objective" not in paper.settings and ankles.settings["objective"] == ANKLES.records()
    design = ankles.speed_specific[0]
    worn = assist(gait, ankles.springs(gait.model, "speed_specific", gait.speed))
    assert design.objective == pytest.approx(worn.objective, rel=1e-9)


# ---------------------------------------------------------------------------- in the gait NLP
def test_objective_terms_in_the_nlp_at_a_fixed_motion(model):
    """At a fixed motion (slacks at ``max(0, P)``): a positive-power term is the trapezoidal mean of
    the chosen joints' positive power at the nodes, a positive-work term that times the stride time,
    a peak-moment term the smooth maximum of the module; the main term is their weighted mean
    relative to the references."""
    nodes = 20
    gait = synthetic_gait(model, 1.3, frames=2 * nodes + 1, seed=3)
    half = Trajectory(gait.q[:nodes + 1], gait.qd[:nodes + 1], gait.qdd[:nodes + 1], gait.stride_time / 2)
    objective = Objective((*MIXED.terms, ObjectiveTerm("peak_moment", ("ankle_angle_r",), weight=0.5)))
    problem = HalfCycleProblem(model, 1.3, CollocationSettings(nodes=nodes))
    main, terms = objective_main_term(problem, objective)
    reference = np.array([2.0, 3.0, 50.0])
    values = problem.evaluate(terms, half, {REFERENCE_PARAMETER: reference}).ravel()
    powers = gait.powers[:nodes + 1]
    w = np.full(nodes + 1, 1.0 / nodes)
    w[[0, -1]] *= 0.5
    mean_positive = np.maximum(powers, 0.0).T @ w
    hips = [JOINT_NAMES.index(j) for j in ("hip_flexion_r", "hip_flexion_l")]
    knees = [JOINT_NAMES.index(j) for j in ("knee_angle_r", "knee_angle_l")]
    tau = gait.moments[:nodes + 1, model.coordinate_names.index("ankle_angle_r")]
    smooth_peak = (w @ tau ** PEAK_POWER) ** (1.0 / PEAK_POWER)
    expected = [mean_positive[hips].sum(), mean_positive[knees].sum() * gait.stride_time, smooth_peak]
    # slacks start at max(0, P) + 1e-3 W (HalfCycleProblem.initial_point)
    np.testing.assert_allclose(values, expected, rtol=0.0, atol=2.5e-3 * gait.stride_time)
    assert np.abs(tau).max() * 0.6 < smooth_peak <= np.abs(tau).max()
    weights = np.array([t.weight for t in objective.terms])
    total = problem.evaluate(main, half, {REFERENCE_PARAMETER: reference}).item()
    free = [JOINT_NAMES.index(j) for j in JOINT_NAMES if j not in {JOINT_NAMES[i] for i in hips + knees}]
    free_part = 1e-3 * (mean_positive[free].sum() + 1e-3 * len(free)) / model.mass
    assert total == pytest.approx(weights @ (values / reference) / weights.sum() + free_part, rel=1e-9)


def test_predict_settings_take_objective_records():
    settings = PredictSettings(design_objective=[{"kind": "positive_power", "joints": ["ankle_angle"]}])
    assert settings.design_objective == ANKLES
    assert hash(settings) == hash(PredictSettings(design_objective=ANKLES))
    with pytest.raises(InputError) as caught:
        PredictSettings(design_objective=[{"kind": "speed"}])
    assert caught.value.field == "settings.design_objective[0].kind"


@pytest.fixture(scope="module")
def body_gaits():
    """Normative gaits of two bodies at two speeds: each gait its own unassisted per-joint terms, so
    each its own joint weights."""
    return [normative(HumanModel(h, m), v) for h, m in ((1.58, 52.0), (1.88, 95.0)) for v in (1.0, 1.4)]


def test_the_population_objective_with_an_objective_is_that_of_each_assisted_gait(body_gaits):
    """``J_g f_0,g`` per gait, against the objective evaluated on the assisted gait (``device.assist``)
    for seeded designs on several body pairs; Eq. 2 given as an objective is the plain path, bit for bit."""
    rng = np.random.default_rng(23)
    n = 40
    u1, v1, u2, v2 = rng.uniform([0.0, -0.05, 0.0, -0.05], [1.0, 0.05, 1.0, 0.05], size=(n, 4)).T
    d_s = rng.uniform(-1.0, 1.0, size=(len(body_gaits), n))
    k = rng.uniform(0.0, 3e4, size=(len(body_gaits), n))
    for objective in (ANKLES, MIXED):
        values = PopulationObjective(body_gaits, objective).evaluate(u1, v1, u2, v2, d_s, k)
        for g, gait in enumerate(body_gaits):
            for i in range(0, n, 8):
                design = Design(u1[i], v1[i], u2[i], v2[i], d_s[g, i], k[g, i])
                expected = objective.value(assist_design(gait, design), gait) * gait.objective
                assert values[g, i] == pytest.approx(expected, rel=1e-9)
    plain = PopulationObjective(body_gaits).evaluate(u1, v1, u2, v2, d_s, k)
    assert np.array_equal(PopulationObjective(body_gaits, Objective()).evaluate(u1, v1, u2, v2, d_s, k), plain)
    with pytest.raises(InputError) as caught:
        PopulationObjective(body_gaits, [{"kind": "peak_moment", "joints": ["ankle_angle"]}])
    assert caught.value.field == "objective"


def test_a_population_design_for_the_ankles_is_no_worse_for_them_than_the_eq2_design(body_gaits):
    """The ankle design's search starts from the Eq. 2 design (``start``): by construction it does at
    least as well on the ankles' objective, and the record names the objective it was found for."""
    options = {"stiffness_bounds": (0.0, 30000.0), "seed": 3, "restarts": 1, "generations": 8}
    sizes, names = [0] * len(body_gaits), ["everyone"]
    paper = optimize_population_design(body_gaits, sizes, names, **options)
    ankles = optimize_population_design(body_gaits, sizes, names, start=paper, objective=ANKLES, **options)
    assert ankles.settings["objective"] == ANKLES.records()
    assert paper.settings["objective"] == Objective().records()
    shards = LocalShards(body_gaits, objective=ANKLES)
    worn = [float(shards.map("values", [(d.parameters(), np.zeros(len(body_gaits), dtype=int))])[0].mean())
            for d in (paper, ankles)]
    assert ankles.mean_objective == pytest.approx(worn[1], rel=1e-12)
    assert worn[1] <= worn[0]
    # the Eq. 2 design worn for the ankles' sake, from the gaits' own evaluation
    ankle_share = np.mean([ANKLES.value(assist_design(g, paper.design("everyone")), g) * g.objective
                           for g in body_gaits])
    assert worn[0] == pytest.approx(ankle_share, rel=1e-9)
    with pytest.raises(InputError) as caught:
        optimize_population_design(shards, sizes, names, objective=MIXED, **options)
    assert caught.value.field == "objective"
    polished = polish_design(body_gaits[0], ankles.design("everyone"), (0.0, 30000.0), maxfev=80, objective=ANKLES)
    ankle_batch = BatchObjective(body_gaits[0], ANKLES)
    value = [ankle_batch.evaluate(d.u1, d.v1, d.u2, d.v2, d.d_s, d.stiffness)[0]
             for d in (polished, ankles.design("everyone"))]
    assert value[0] <= value[1]
