"""Device in the loop: springs inside the gait NLP, and the co-design of springs and gait.

Invariants (zero stiffness is the plain prediction; at a fixed motion the NLP's spring forces are
the device package's), derivatives with respect to the design variables against finite
differences, the co-design against the paper's design with the gait re-predicted, and a forward
simulation of a co-designed gait with its springs. All on the coarse mesh of ``test_gait``.
"""

import functools
from dataclasses import replace

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import solve_ivp
from tests.gait.test_gait import NODES, SPEED, assert_simulation_follows, solved

from walkassist.device import Attachment, Design, assist, springs_for_design
from walkassist.device.spring import SMOOTH_WIDTH_M
from walkassist.device.variables import design_map, design_values, springs_from_record
from walkassist.errors import InputError
from walkassist.gait import CollocationSettings, NLPCache, PredictSettings, predict
from walkassist.gait.nlp.collocation import HalfCycleProblem, Trajectory
from walkassist.gait.problems.codesign import codesign_nlp
from walkassist.model import PointForce
from walkassist.study.codesign import codesign

pytestmark = pytest.mark.slow

#: A hip-flexion spring (front of the thigh to the front of the pelvis), stretched in late stance.
PLACEMENT = Attachment(0.45, 0.03, 0.7, 0.03)
SETTINGS = PredictSettings(collocation=CollocationSettings(nodes=NODES))


def _springs(gait, stiffness=5000.0, d_s=-0.5):
    return springs_for_design(gait, Design(PLACEMENT.u1, PLACEMENT.v1, PLACEMENT.u2, PLACEMENT.v2,
                                           d_s, stiffness))


def _half(gait, design=None) -> Trajectory:
    return Trajectory(gait.q[:NODES + 1], gait.qd[:NODES + 1], gait.qdd[:NODES + 1], gait.stride_time / 2, design)


@functools.lru_cache(maxsize=None)
def codesigned():
    """The co-design at SPEED on the coarse mesh from ``test_gait``'s prediction (given placement)."""
    model, _, gait = solved()
    return codesign(model, [SPEED], settings=SETTINGS, gaits={SPEED: gait}, placement=PLACEMENT, processes=1)


# ---------------------------------------------------------------------------- invariants
def test_zero_stiffness_device_gives_the_plain_prediction():
    """With k = 0 the device NLP is the plain one: at the plain optimum both objectives agree to
    rounding, and both NLPs solved from that optimum return the same J to 1e-8. (From the
    normative start the two reach optima 0.2 % apart, measured 2026-12-17: the springs' zero
    entries change the sparsity, hence MUMPS's rounding, and the problem has many optima.)"""
    model, _, gait = solved()
    zero = tuple(replace(s, stiffness=0.0) for s in _springs(gait))
    plain = predict(model, SPEED, settings=SETTINGS, initial_guess=gait)
    with_device = predict(model, SPEED, settings=SETTINGS, initial_guess=gait, device=zero)
    assert with_device.solver["status"] == "Solve_Succeeded"
    assert abs(with_device.solver["objective_nlp"] - plain.solver["objective_nlp"]) < 1e-8
    np.testing.assert_allclose(with_device.q, plain.q, atol=1e-6)
    assert with_device.solver["objective_with_device_W"] == pytest.approx(with_device.objective, abs=1e-12)


def test_spring_forces_in_the_nlp_equal_the_device_packages_assisted_moments():
    """At a fixed motion, the NLP's human moments (inverse dynamics plus the springs' share, each
    spring with its own free length) equal ``device.assist`` with the same smooth law."""
    model, _, gait = solved()
    springs = _springs(gait)
    assisted = assist(gait, springs, width=SMOOTH_WIDTH_M)
    assert np.abs(assisted.moments - gait.moments).max() > 2.0  # the springs carry load (N m)
    bodies = tuple((s.body1, s.body2) for s in springs)
    parameters = {"springs": np.concatenate([s.parameters for s in springs])}
    problem = HalfCycleProblem(model, SPEED, SETTINGS.collocation, spring_bodies=bodies)
    plain = HalfCycleProblem(model, SPEED, SETTINGS.collocation)
    tau = problem.evaluate(problem.tau, _half(gait), parameters).T
    share = tau - plain.evaluate(plain.tau, _half(gait)).T
    np.testing.assert_allclose(share, (assisted.moments - gait.moments)[:NODES + 1], rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(tau, assisted.moments[:NODES + 1], rtol=0.0, atol=1e-9)


def test_predict_best_with_a_device_keeps_the_lowest_j_of_its_starts_with_the_springs_on():
    from walkassist.gait import predict_best
    from walkassist.gait.problems.starts import perturbed_start

    model, _, gait = solved()
    springs = _springs(gait)
    starts = [gait, perturbed_start(gait, 1)]
    single = [predict(model, SPEED, settings=SETTINGS, initial_guess=g, device=springs) for g in starts]
    best = predict_best(model, SPEED, starts, fallback=(), settings=SETTINGS, processes=2, fallback_restarts=0,
                        device=springs)
    assert best.solver["objective_nlp"] == pytest.approx(min(g.solver["objective_nlp"] for g in single), rel=1e-12)
    assert len(best.solver["starts"]) == 2
    assert best.solver["device"][0]["stiffness_N_per_m"] == pytest.approx(springs[0].stiffness)
    with pytest.raises(InputError) as caught:
        predict_best(model, SPEED, starts, settings=SETTINGS, device=springs[:1])
    assert caught.value.field.startswith("device")


def test_an_asymmetric_device_is_an_input_error():
    model, _, gait = solved()
    right, left = _springs(gait)
    with pytest.raises(InputError) as caught:
        predict(model, SPEED, settings=SETTINGS, initial_guess=gait, device=(right, replace(left, stiffness=1.0)))
    assert caught.value.field == "device[0]"
    with pytest.raises(InputError):
        predict(model, SPEED, settings=SETTINGS, initial_guess=gait, device=(right,))


# ---------------------------------------------------------------------------- derivatives
def test_derivatives_with_respect_to_the_design_variables_match_finite_differences(rng):
    """Gradient of J, Jacobian of the constraints and IPOPT's (assembled) Hessian of the
    Lagrangian in the design variables' directions against central differences."""
    model, _, gait = solved()
    right = _springs(gait)[0]
    l0 = right.resting_length / (1 - 0.05)
    design = design_map(model, PLACEMENT, (0.0, 5e4), l0)
    start = design_values(PLACEMENT, 5000.0, 0.95 * l0, l0)
    problem, objective, _, parameters = codesign_nlp(model, SPEED, SETTINGS, ((right.body1, right.body2),
                                                                              ("thigh_l", "pelvis")), design,
                                                     NLPCache())
    solver = problem.prepare(objective)
    x0 = problem.initial_point(_half(gait, start))
    p = problem.parameter_values(parameters)
    n_g = solver.size_in("lbg")[0]
    lam = rng.normal(size=n_g)
    f_fun, g_fun = solver.get_function("nlp_f"), solver.get_function("nlp_g")
    grad_f = np.asarray(solver.get_function("nlp_grad_f")(x0, p)[1]).ravel()
    jac_g = ca.densify(solver.get_function("nlp_jac_g")(x0, p)[1]).full()
    upper = ca.densify(solver.get_function("nlp_hess_l")(x0, p, 1.0, lam)).full()
    hessian = upper + upper.T - np.diag(np.diag(upper))

    def lagrangian_gradient(x):
        g = solver.get_function("nlp_grad_f")(x, p)[1]
        j = ca.densify(solver.get_function("nlp_jac_g")(x, p)[1]).full()
        return np.asarray(g).ravel() + j.T @ lam

    n_d = len(start)
    columns = range(len(x0) - n_d, len(x0))
    for k in columns:
        step = 1e-6
        plus, minus = x0.copy(), x0.copy()
        plus[k] += step
        minus[k] -= step
        df = (float(f_fun(plus, p)) - float(f_fun(minus, p))) / (2 * step)
        dg = (np.asarray(g_fun(plus, p)).ravel() - np.asarray(g_fun(minus, p)).ravel()) / (2 * step)
        dl = (lagrangian_gradient(plus) - lagrangian_gradient(minus)) / (2 * step)
        assert df == pytest.approx(grad_f[k], rel=1e-6, abs=1e-8)
        np.testing.assert_allclose(dg, jac_g[:, k], rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(dl, hessian[:, k], rtol=1e-4, atol=1e-5 * np.abs(hessian[:, k]).max())
    assert np.abs(grad_f[list(columns)]).max() > 0  # the design variables matter


# ---------------------------------------------------------------------------- the co-design
def test_codesign_is_not_worse_than_the_two_step_design_with_the_gait_repredicted():
    result = codesigned()
    row = result.speeds[SPEED]
    record = row.as_dict()
    stages = record["stages"]
    assert stages["codesign"]["objective_nlp"] <= stages["repredicted"]["objective_nlp"]
    assert row.codesigned_W <= row.repredicted_W
    assert record["codesign_reduction_pct"] >= record["repredicted_reduction_pct"]
    # the start was the two-step design; the reported design is the one the springs carry
    design = record["codesign_design"]
    assert row.codesign_springs[0].stiffness == pytest.approx(design["stiffness_N_per_m"])
    assert row.codesigned.solver["design_start"]["kappa"] == pytest.approx(
        record["two_step_design"]["stiffness_N_per_m"] / 1e4)
    # the joint design on the fixed motion starts from both designs: never worse than either there
    assert row.joint_W <= row.fixed_motion_W
    assert row.joint_W <= assist(row.baseline, row.codesign_springs).objective + 1e-9
    assert record["stages"]["joint_fixed_motion"]["objective_W"] == pytest.approx(row.joint_W)


def test_the_devices_worn_by_the_normative_adult():
    """Each device on the normative adult's gait at its speed: Eq. 2 reduction (exact law) against
    that gait's own, and the transfer against the adult's own two-step design; zero stiffness
    gives 0 % (the device does nothing on any gait)."""
    from walkassist.gait import normative
    from walkassist.study.codesign import normative_designs, on_normative

    row = codesigned().speeds[SPEED]
    worn = row.normative
    adult = normative(row.baseline.model, SPEED)
    assert worn["baseline_objective_W"] == pytest.approx(adult.objective)
    assert worn["codesign_reduction_pct"] == pytest.approx(
        100 * (1 - assist(adult, row.codesign_springs).objective / adult.objective))
    gaits, own = normative_designs(row.baseline.model, [SPEED], SPEED)
    assert worn["own_reduction_pct"] == pytest.approx(own.speed_specific[0].reduction_pct)
    assert worn["two_step_transfer_pct"] == pytest.approx(100 * worn["two_step_reduction_pct"] / worn["own_reduction_pct"])
    slack = replace(row, two_step_springs=tuple(replace(s, stiffness=0.0) for s in row.two_step_springs))
    assert on_normative(slack, gaits[SPEED], 5.0)["two_step_reduction_pct"] == pytest.approx(0.0, abs=1e-12)


@pytest.mark.parametrize("phase", [pytest.param(0.0, id="initial_contact"), pytest.param(0.25, id="mid_stance")])
def test_forward_simulation_of_a_codesigned_gait_with_its_springs_follows_the_motion(phase):
    """Forward dynamics from initial contact and from mid-stance, driven by the human's net moments
    (linear between frames) and the springs (exact law, from the simulated state), stays on the
    motion for 0.1 s within ``test_gait``'s limits."""
    row = codesigned().speeds[SPEED]
    gait, springs = row.codesigned, row.codesign_springs
    model = gait.model
    nq = len(model.coordinate_names)
    human = assist(gait, springs).moments

    def rhs(t, y):
        y = np.atleast_2d(y)
        q, qd = y[:, :nq], y[:, nq:]
        tau = np.zeros((len(y), nq))
        for j in range(3, nq):
            tau[:, j] = np.interp(t, gait.time, human[:, j])
        loads = []
        for s in springs:
            p1 = model.point_kinematics(s.body1, s.point1, q)[0]
            p2 = model.point_kinematics(s.body2, s.point2, q)[0]
            length = np.linalg.norm(p2 - p1, axis=1)
            f = (s.stiffness * np.maximum(length - s.resting_length, 0.0) / length)[:, None] * (p2 - p1)
            loads += [PointForce(s.body1, s.point1, f), PointForce(s.body2, s.point2, -f)]
        qdd = model.forward_dynamics(q, qd, tau, external_forces=loads, ground_contact=True)
        return np.hstack([qd, qdd])

    def jacobian(t, y):
        step = 1e-6 * np.maximum(1.0, np.abs(y))
        f = rhs(t, np.vstack([y, y + np.diag(step)]))
        return ((f[1:] - f[0]) / step[:, None]).T

    first = int(round(phase * (len(gait.time) - 1)))
    frames = np.flatnonzero((gait.time >= gait.time[first]) & (gait.time <= gait.time[first] + 0.1 + 1e-12))
    sol = solve_ivp(lambda t, y: rhs(t, y)[0], (gait.time[frames[0]], gait.time[frames[-1]]),
                    np.concatenate([gait.q[first], gait.qd[first]]), method="Radau", jac=jacobian,
                    t_eval=gait.time[frames], rtol=1e-6, atol=1e-8)
    assert sol.success, sol.message
    assert_simulation_follows(gait, frames, sol.y[:nq].T)


# ---------------------------------------------------------------------------- one design for all speeds
OTHER_SPEED = 1.1


@functools.lru_cache(maxsize=None)
def two_speeds():
    """The unassisted gaits at OTHER_SPEED and SPEED (the former continued from the latter)."""
    model, _, gait = solved()
    return model, {OTHER_SPEED: predict(model, OTHER_SPEED, settings=SETTINGS, initial_guess=gait), SPEED: gait}


@functools.lru_cache(maxsize=None)
def shared_codesigned():
    model, gaits = two_speeds()
    return codesign(model, sorted(gaits), settings=SETTINGS, gaits=gaits, placement=PLACEMENT, processes=1,
                    shared=True)


def _fixed_design(gaits, stiffness=5000.0):
    """A design map, its start and springs at ``stiffness`` with the free length at initial contact."""
    model = next(iter(gaits.values())).model
    right, left = _springs(gaits[SPEED], stiffness=stiffness, d_s=0.0)
    l0 = right.resting_length
    start = design_values(PLACEMENT, stiffness, l0, l0)
    return design_map(model, PLACEMENT, (0.0, 5e4), l0), start, (right, left)


@pytest.mark.parametrize("objective", [pytest.param(None, id="eq2"), pytest.param("ankles", id="ankles")])
def test_a_coupled_set_of_one_speed_is_the_per_speed_codesign(objective):
    """The coupled NLP over one speed is the per-speed co-design NLP: same J and design to rounding;
    also with the ankles' positive power as each speed's main term (relative to its start's), where
    the co-designed ankles do less positive work than at the start."""
    from walkassist.device.objective import Objective, ObjectiveTerm
    from walkassist.gait.problems.codesign import (
        predict_codesign,
        predict_codesign_shared,
    )

    model, gaits = two_speeds()
    design, start, springs = _fixed_design(gaits)
    ankles = Objective((ObjectiveTerm("positive_power", ("ankle_angle",)),))
    settings = SETTINGS if objective is None else replace(SETTINGS, design_objective=ankles)
    alone, d_alone = predict_codesign(model, SPEED, springs, design, start, initial_guess=gaits[SPEED],
                                      settings=settings)
    coupled, d_coupled = predict_codesign_shared(model, [SPEED], springs, design, start,
                                                 initial_guesses={SPEED: gaits[SPEED]}, settings=settings)
    assert coupled[SPEED].solver["objective_nlp"] == pytest.approx(alone.solver["objective_nlp"], rel=1e-9)
    np.testing.assert_allclose(d_coupled, d_alone, atol=1e-7)
    if objective is not None:
        worn = springs_from_record(coupled[SPEED].solver["device"])
        assert ankles.value(assist(coupled[SPEED], worn), gaits[SPEED]) < 1.0


def test_with_the_design_held_fixed_each_coupled_gait_is_its_own_speeds_prediction_with_the_device():
    """The coupling enters only through the design: with its bounds closed on one design, each
    speed's prediction with those springs is an optimum of the coupled NLP, which started there
    stays there. At IPOPT's default tolerance (1e-6) the coupled solve ends 5e-5 apart in J at
    1.1 m/s, as far as that tolerance leaves J itself undetermined (2e-5 between tolerances 1e-6
    and 1e-8, measured 2026-12-17); both are solved at 1e-7 (at 1e-8 the NLP without IPOPT's
    gradient scaling stops at IPOPT's acceptable level, 2026-12-23), where they agree within the
    1e-6 asserted here."""
    from walkassist.gait.problems.codesign import predict_codesign_shared

    model, gaits = two_speeds()
    design, start, springs = _fixed_design(gaits)
    fixed = replace(design, lower=tuple(start), upper=tuple(start))
    tight = replace(SETTINGS, collocation=replace(SETTINGS.collocation, tolerance=1e-7))
    own = {v: predict(model, v, settings=tight, initial_guess=gait, device=springs) for v, gait in gaits.items()}
    coupled, _ = predict_codesign_shared(model, sorted(gaits), springs, fixed, start, initial_guesses=own,
                                         settings=tight)
    for v in gaits:
        assert coupled[v].solver["objective_nlp"] == pytest.approx(own[v].solver["objective_nlp"], rel=1e-6)
        np.testing.assert_allclose(coupled[v].q, own[v].q, atol=1e-5)
    mean = np.mean([g.solver["objective_nlp"] for g in coupled.values()])
    assert coupled[SPEED].solver["objective_coupled_nlp"] == pytest.approx(mean, rel=1e-9)


def test_coupled_derivatives_in_the_design_directions_match_finite_differences():
    """Gradient of the coupled objective (the mean of the speeds' J) in the design variables
    against central differences, and equal to the mean of the speeds' own gradients."""
    from walkassist.gait.nlp.coupled import CoupledProblems
    from walkassist.gait.problems.codesign import codesign_nlp, shared_codesign_nlp

    model, gaits = two_speeds()
    design, start, springs = _fixed_design(gaits)
    bodies = tuple((s.body1, s.body2) for s in springs)
    cache = NLPCache()
    coupled, objective, _, parameters = shared_codesign_nlp(model, sorted(gaits), SETTINGS, bodies, design, cache)
    assert isinstance(coupled, CoupledProblems)
    solver = coupled.prepare(objective)
    n_d = len(start)
    x0 = np.concatenate([problem.initial_point(_half(gaits[problem.speed], start), values)[:-n_d]
                         for problem, values in zip(coupled.problems, parameters)] + [start])
    p = np.concatenate([problem.parameter_values(values) for problem, values in zip(coupled.problems, parameters)])
    f_fun, grad = solver.get_function("nlp_f"), solver.get_function("nlp_grad_f")
    gradient = np.asarray(grad(x0, p)[1]).ravel()[-n_d:]
    for k in range(n_d):
        step = 1e-6
        plus, minus = x0.copy(), x0.copy()
        plus[len(x0) - n_d + k] += step
        minus[len(x0) - n_d + k] -= step
        assert (float(f_fun(plus, p)) - float(f_fun(minus, p))) / (2 * step) == pytest.approx(gradient[k], rel=1e-6,
                                                                                             abs=1e-8)
    own = []
    for v in sorted(gaits):
        problem, single, _, values = codesign_nlp(model, v, SETTINGS, bodies, design, cache)
        one = problem.prepare(single)
        point = problem.initial_point(_half(gaits[v], start), values)
        own.append(np.asarray(one.get_function("nlp_grad_f")(point, problem.parameter_values(values))[1]).ravel()[-n_d:])
    np.testing.assert_allclose(gradient, np.mean(own, axis=0), rtol=1e-9, atol=1e-12)
    assert np.abs(gradient).max() > 0


def test_one_design_for_all_speeds_is_not_worse_than_the_general_design_with_the_gaits_repredicted():
    result = shared_codesigned()
    shared = result.shared_summary()
    assert shared["codesign_mean_reduction_pct"] >= shared["repredicted_mean_reduction_pct"]
    rows = list(result.shared.values())
    assert np.mean([r.codesigned.solver["objective_nlp"] for r in rows]) <= \
        np.mean([r.repredicted.solver["objective_nlp"] for r in rows])
    # one device: the same springs at every speed, the general design's at the start
    assert len({r.codesign_springs for r in rows}) == 1 and len({r.two_step_springs for r in rows}) == 1
    general = result.as_dict()["shared"]["general_design"]
    assert rows[0].two_step_springs[0].stiffness == pytest.approx(general["stiffness_N_per_m"])
    assert rows[0].two_step_springs[0].resting_length == pytest.approx(general["free_length_m"])


def test_the_shared_design_is_written_and_reported(tmp_path):
    import json

    from walkassist.gait import Gait
    from walkassist.report.codesign import codesign_markdown

    result = shared_codesigned()
    result.save(tmp_path / "out")
    record = json.loads((tmp_path / "out" / "codesign.json").read_text())
    shared = record["shared"]
    rows = result.shared
    baseline = np.mean([r.baseline.objective for r in rows.values()])
    assert shared["codesign_mean_reduction_pct"] == pytest.approx(
        100 * (1 - np.mean([r.codesigned_W for r in rows.values()]) / baseline))
    again = Gait.load(tmp_path / "out" / "gaits" / "1.10" / "shared_codesign")
    assert again.solver["device"][0]["stiffness_N_per_m"] == pytest.approx(shared["codesign_design"]["stiffness_N_per_m"])
    report = codesign_markdown(record)
    assert "## One device for all speeds" in report
    assert f"| mean | {shared['fixed_motion_mean_reduction_pct']:.2f} |" in report


# ---------------------------------------------------------------------------- other band pairs
def test_band_pair_search_codesigns_in_the_next_best_pair_and_keeps_the_lowest_per_speed():
    from walkassist.study.codesign import pair_label
    from walkassist.optimize.placement import band_of

    model, _, gait = solved()
    result = codesign(model, [SPEED], settings=SETTINGS, gaits={SPEED: gait}, placement=PLACEMENT, processes=1,
                      band_pairs=2)
    search = result.band_search_summary()
    ranking = search["ranking"]
    assert len(ranking) == 10
    assert [e["objective_assisted_W"] for e in ranking] == sorted(e["objective_assisted_W"] for e in ranking)
    given = {int(band_of(PLACEMENT.u1)), int(band_of(PLACEMENT.u2))}
    expected = next(e for e in ranking if set(e["bands"]) != given)
    (label, (placement, _, rows)), = result.band_search["pairs"].items()
    assert label == "-".join(expected["bodies"])
    assert placement.u1 == pytest.approx(expected["placement"]["u1"])
    row = rows[SPEED]
    assert row.codesigned.solver["objective_nlp"] <= row.repredicted.solver["objective_nlp"]
    # the co-design stays in the pair's bands
    assert {int(band_of(row.codesign["u1"] - 1e-9)), int(band_of(row.codesign["u2"] - 1e-9))} == set(expected["bands"])
    own = pair_label(given)
    candidates = {label: row.codesigned_W, own: result.speeds[SPEED].codesigned_W}
    assert search["best"]["1.30"]["pair"] == min(candidates, key=candidates.get)
    assert set(search["pairs"]) == {own, label}


@pytest.mark.parametrize("field,value", [("band_pairs", 0), ("band_pairs", 11), ("band_pairs", True),
                                         ("shared", "yes")])
def test_codesign_options_are_checked(field, value):
    model, _, gait = solved()
    with pytest.raises(InputError) as caught:
        codesign(model, [SPEED], settings=SETTINGS, gaits={SPEED: gait}, placement=PLACEMENT, **{field: value})
    assert caught.value.field == field


# ---------------------------------------------------------------------------- command line
@pytest.mark.parametrize("args,needle", [
    (["codesign", "--speeds", "1.3,fast", "--out", "x"], "--speeds"),
    (["codesign", "--speeds", "2.5", "--out", "x"], "speed"),
    (["gait", "--speed", "1.3", "--source", "normative", "--device", "pyproject.toml", "--out", "x"], "--device"),
])
def test_codesign_and_device_usage_errors_exit_2_with_one_line(args, needle, tmp_path, monkeypatch):
    from tests.cli.test_cli import assert_one_line_error, invoke

    monkeypatch.chdir(tmp_path)
    (tmp_path / "pyproject.toml").write_text("")
    assert_one_line_error(invoke(*args), 2, needle)
    assert not (tmp_path / "x").exists()


def test_codesign_json_report_and_gaits_are_written_together(tmp_path):
    import json

    from walkassist.gait import Gait
    from walkassist.report.codesign import write_codesign_report

    result = codesigned()
    result.save(tmp_path / "out", extra=lambda folder: write_codesign_report(result, folder))
    record = json.loads((tmp_path / "out" / "codesign.json").read_text())
    row = record["speeds"]["1.30"]
    for key in ("fixed_motion_reduction_pct", "repredicted_reduction_pct", "codesign_reduction_pct"):
        assert np.isfinite(row[key])
    assert row["codesign_reduction_pct"] == pytest.approx(result.speeds[SPEED].reduction(result.speeds[SPEED].codesigned_W))
    again = Gait.load(tmp_path / "out" / "gaits" / "1.30" / "codesign")
    np.testing.assert_allclose(again.q, result.speeds[SPEED].codesigned.q)
    assert again.solver["device"][0]["stiffness_N_per_m"] == pytest.approx(row["codesign_design"]["stiffness_N_per_m"])
    report = (tmp_path / "out" / "codesign.md").read_text()
    assert report.count("| paper's design, fixed motion |") == 1 and "| co-designed device and gait |" in report
    assert (tmp_path / "out" / "codesign_1.30.png").stat().st_size > 10_000


def test_prior_sweep_records_every_weight_and_each_keeps_the_codesign_at_or_below_the_repredicted():
    from walkassist.study.codesign import prior_sweep

    model, _, gait = solved()
    result = prior_sweep(model, [SPEED], (1000.0, 100.0), settings=SETTINGS, gaits={SPEED: gait}, placement=PLACEMENT,
                         processes=1)
    assert sorted(result.prior_sweep) == ["100", "1000"]
    first = result.prior_sweep["1000"]["1.30"]
    assert first["codesign_reduction_pct"] == pytest.approx(result.as_dict()["speeds"]["1.30"]["codesign_reduction_pct"])
    lighter = result.prior_sweep["100"]["1.30"]
    assert lighter["baseline_objective_W"] != pytest.approx(first["baseline_objective_W"], rel=1e-6)
    for rows in result.prior_sweep.values():
        assert rows["1.30"]["codesign_reduction_pct"] >= rows["1.30"]["repredicted_reduction_pct"]


# ---------------------------------------------------------------------------- study stage
def test_the_codesign_stage_is_off_by_default_and_runs_on_the_studys_gaits(tmp_path):

    from walkassist.optimize import optimize_placement
    from walkassist.study import build_stages, default_config, validate_config
    from walkassist.study.pipeline import _codesign_stage, _codesign_summary
    from walkassist.study.stages import StageContext

    assert "codesign" not in [s.name for s in build_stages(default_config())]
    data = default_config().model_dump(mode="json")
    data["codesign"]["enabled"] = True
    data["gait"].update({"speeds_m_s": [SPEED], "nodes": NODES})
    data["placement"].update({"speed_m_s": SPEED})
    data["report"]["formats"] = ["png"]
    config = validate_config(data)
    stages = {s.name: s for s in build_stages(config)}
    assert set(stages["codesign"].upstream) == {"gait_1.30", "placement"}
    _, _, gait = solved()
    gait.save(tmp_path / "gait_1.30")
    # step 1's file with the attachment points held at PLACEMENT (only d_s free): the stage reads the
    # placement the study's step 1 writes
    held = {"u1": PLACEMENT.u1, "v1": PLACEMENT.v1, "u2": PLACEMENT.u2, "v2": PLACEMENT.v2}
    optimize_placement(gait, fixed=held).save(tmp_path / "placement")
    (tmp_path / "codesign").mkdir()
    _codesign_stage(StageContext("codesign", tmp_path / "codesign", config,
                                 {"gait_1.30": tmp_path / "gait_1.30", "placement": tmp_path / "placement"}, {}))
    summary = _codesign_summary(tmp_path / "codesign")["codesign"]["1.30"]
    expected = codesigned().as_dict()["speeds"]["1.30"]
    for key in ("fixed_motion_reduction_pct", "repredicted_reduction_pct", "codesign_reduction_pct"):
        assert summary[key] == pytest.approx(expected[key], rel=1e-6)
    assert (tmp_path / "codesign" / "codesign.md").is_file()
