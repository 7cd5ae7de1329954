"""The Lagrangian Hessian assembled from per-evaluation derivatives (walkassist.gait.nlp.lifted).

Checked against CasADi's symbolic Hessian of the same Lagrangian with the small function
substituted (an independent differentiation of the whole graph), on an analytic case, on a
small NLP with every kind of coupling, and on the gait NLPs themselves (prediction and tracking,
10 intervals).
"""

import casadi as ca
import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.gait import (
    CollocationSettings,
    NLPCache,
    PredictSettings,
    TrackSettings,
)
from walkassist.gait.nlp.lifted import lifted_hessian
from walkassist.gait.problems.predict import prediction
from walkassist.gait.problems.track import tracking_nlp


def dense(matrix) -> np.ndarray:
    return ca.densify(matrix).full()


def reference_hessian(x, p, f, g, lifted, element):
    """CasADi's triu Hessian of ``lam_f f + lam_g' g`` with ``Y = element(Z)`` substituted."""
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.shape[0])
    symbols = ca.vertcat(*[ca.vec(y) for y, _ in lifted])
    values = ca.vertcat(*[ca.vec(element.map(z.shape[1])(z)) for _, z in lifted])
    lagrangian = ca.substitute(lam_f * f + ca.dot(lam_g, g), symbols, values)
    return ca.Function("reference", [x, p, lam_f, lam_g], [ca.triu(ca.hessian(lagrangian, x)[0])])


def test_a_square_of_the_variables_has_hessian_twice_the_multiplier():
    """f = sum_c y_c with y_c = z_c^2, z_c = x_c: d2L/dx2 = 2 lam_f I (by hand)."""
    z = ca.SX.sym("z")
    element = ca.Function("square", [z], [z**2])
    x, p = ca.SX.sym("x", 3), ca.SX.sym("p", 0)
    y = ca.SX.sym("y", 1, 3)
    hessian = lifted_hessian(x, p, ca.sum2(y), ca.SX(0, 1), [(y, x.T)], element)
    np.testing.assert_allclose(dense(hessian([0.3, -1.2, 2.0], [], 1.5, [])), 3.0 * np.eye(3), rtol=1e-15)


def test_every_coupling_agrees_with_the_symbolic_hessian():
    """Arguments nonlinear in the variables and the parameter, outputs entering the objective
    and the constraints nonlinearly, mixed with the variables, two lifted groups."""
    z = ca.SX.sym("z", 3)
    element = ca.Function("element", [z], [ca.vertcat(z[0] ** 2 * z[1], ca.sin(z[1]) * z[2], ca.exp(0.3 * z[0] * z[2]))])
    x, p = ca.SX.sym("x", 4), ca.SX.sym("p")
    nodes = ca.horzcat(ca.vertcat(x[0] * x[3], x[1], p * x[3] ** 2), ca.vertcat(x[1], x[2] * x[0], x[3]))
    midpoint = ca.vertcat(0.5 * (x[0] + x[1]) * x[3], x[2] ** 2, p)
    y_nodes, y_mid = ca.SX.sym("y", 3, 2), ca.SX.sym("ym", 3, 1)
    lifted = [(y_nodes, nodes), (y_mid, midpoint)]
    f = y_nodes[0, 0] * y_nodes[1, 1] + y_mid[2] ** 2 + x[0] * y_nodes[2, 1] + ca.sumsqr(x)
    g = ca.vertcat(y_nodes[1, 0] - x[0], y_nodes[0, 1] * x[1], ca.sin(y_mid[0]) + x[3] ** 3)
    ours = lifted_hessian(x, p, f, g, lifted, element)
    reference = reference_hessian(x, p, f, g, lifted, element)
    rng = np.random.default_rng(7)
    for _ in range(5):
        args = (rng.normal(size=4), rng.normal(), rng.normal(), rng.normal(size=3))
        expected = dense(reference(*args))
        np.testing.assert_allclose(dense(ours(*args)), expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


def gait_problem_arguments(problem, seed):
    """(x, p, lam_f, lam_g) at a seeded random point near a standing posture."""
    rng = np.random.default_rng(seed)
    lbx, ubx = problem.bounds()
    x = np.clip(rng.normal(scale=0.2, size=lbx.size), lbx, ubx)
    x[problem.n_q * problem.n_nodes * 3] = 0.55  # half period, s
    ty = problem.model.coordinate_names.index("pelvis_ty")
    x[ty:problem.n_q * problem.n_nodes:problem.n_q] = 0.9 * problem.model.standing_hip_height
    p = rng.normal(scale=0.2, size=problem._parameter_vector().shape[0])
    p[0] = 1.2  # speed, m/s (the first parameter)
    return x, p, 0.8, rng.normal(size=ca.vertcat(*problem._g).shape[0])


def assert_matches_casadi(hessian, problem, objective, seeds=(1, 2)):
    """``hessian`` equals CasADi's symbolic Hessian of the gait NLP at seeded random points."""
    x, p, g = problem.variables(), problem._parameter_vector(), ca.vertcat(*problem._g)
    reference = reference_hessian(x, p, objective, g, problem._lifted, problem._dynamics)
    for seed in seeds:
        args = gait_problem_arguments(problem, seed)
        expected = dense(reference(*args))
        np.testing.assert_allclose(dense(hessian(*args)), expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())


def assert_same_hessian(problem, objective):
    x, p, g = problem.variables(), problem._parameter_vector(), ca.vertcat(*problem._g)
    assert_matches_casadi(lifted_hessian(x, p, objective, g, problem._lifted, problem._dynamics), problem, objective)


def test_the_prediction_hessian_equals_casadis():
    """Every term of the prediction objective (slacks, effort, rates, between-node residuals,
    normative prior, upright posture) and every constraint, 10 intervals."""
    settings = PredictSettings(collocation=CollocationSettings(nodes=10))
    problem, objective, _, _ = prediction(HumanModel(), 1.2, settings, NLPCache())
    assert_same_hessian(problem, objective)


def test_the_tracking_hessian_equals_casadis():
    settings = TrackSettings(collocation=CollocationSettings(nodes=10))
    tracked = ("pelvis_tilt", "hip_flexion_r", "hip_flexion_l", "knee_angle_r", "knee_angle_l",
               "ankle_angle_r", "ankle_angle_l")
    problem, objective = tracking_nlp(HumanModel(), 1.2, settings, tracked, (True, True), NLPCache())
    assert_same_hessian(problem, objective)


def test_the_solver_uses_the_assembled_hessian():
    settings = PredictSettings(collocation=CollocationSettings(nodes=10))
    problem, objective, _, _ = prediction(HumanModel(), 1.2, settings, NLPCache())
    solver_hessian = problem.prepare(objective).get_function("nlp_hess_l")
    assert solver_hessian.is_a("MXFunction")  # the assembly; CasADi's own is an SXFunction
    assert_matches_casadi(solver_hessian, problem, objective, seeds=(3,))


@pytest.mark.parametrize("value", ["yes", 1, None])
def test_a_bad_lifted_hessian_flag_is_named(value):
    with pytest.raises(InputError, match="settings.lifted_hessian"):
        CollocationSettings(lifted_hessian=value)
