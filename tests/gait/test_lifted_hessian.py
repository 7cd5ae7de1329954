"""The NLP's derivatives assembled from per-evaluation derivatives (walkassist.gait.nlp.lifted).

Checked against CasADi's symbolic derivatives of the same functions with the small function
substituted (an independent differentiation of the whole graph), on an analytic case, on a
small NLP with every kind of coupling, and on the gait NLPs themselves (prediction and tracking,
10 intervals); and the compiled dynamics (walkassist.gait.nlp.compiled) against CasADi's virtual
machine.
"""

import casadi as ca
import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.gait import CollocationSettings, NLPCache, PredictSettings, TrackSettings
from walkassist.gait.nlp.compiled import FunctionCompiler, find_compiler
from walkassist.gait.nlp.lifted import element_derivatives, lifted_functions, lifted_hessian
from walkassist.gait.problems.predict import prediction
from walkassist.gait.nlp.collocation import HalfCycleProblem
from walkassist.gait.nlp.terms import PositivePower, least_squares_parts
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


def reference_first_order(x, p, f, g, lifted, element):
    """CasADi's (f, g, gradient of f, Jacobian of g) with ``Y = element(Z)`` substituted."""
    symbols = ca.vertcat(*[ca.vec(y) for y, _ in lifted])
    values = ca.vertcat(*[ca.vec(element.map(z.shape[1])(z)) for _, z in lifted])
    f, g = ca.substitute([f, g], [symbols], [values])
    return ca.Function("reference", [x, p], [f, g, ca.gradient(f, x), ca.jacobian(g, x)])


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
    functions = lifted_functions(x, p, f, g, lifted, element)
    reference = reference_hessian(x, p, f, g, lifted, element)
    first_order = reference_first_order(x, p, f, g, lifted, element)
    rng = np.random.default_rng(7)
    for _ in range(5):
        args = (rng.normal(size=4), rng.normal(), rng.normal(), rng.normal(size=3))
        expected = dense(reference(*args))
        np.testing.assert_allclose(dense(functions.hess_lag(*args)), expected, rtol=1e-12,
                                   atol=1e-12 * np.abs(expected).max())
        f_ref, g_ref, grad_ref, jac_ref = (dense(v) for v in first_order(*args[:2]))
        f_val, g_val = functions.objective_constraints(*args[:2])
        f_grad, grad = functions.grad_f(*args[:2])
        g_jac, jac = functions.jac_g(*args[:2])
        for ours, expected in ((f_val, f_ref), (g_val, g_ref), (f_grad, f_ref), (g_jac, g_ref), (grad, grad_ref),
                               (jac, jac_ref)):
            np.testing.assert_allclose(dense(ours), expected, rtol=1e-12, atol=1e-12 * np.abs(expected).max())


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
    functions = lifted_functions(x, p, objective, g, problem._lifted, problem._dynamics)
    assert_matches_casadi(functions.hess_lag, problem, objective)
    reference = reference_first_order(x, p, objective, g, problem._lifted, problem._dynamics)
    x_value, p_value, _, _ = gait_problem_arguments(problem, 4)
    _, _, grad_ref, jac_ref = (dense(v) for v in reference(x_value, p_value))
    grad, jac = dense(functions.grad_f(x_value, p_value)[1]), dense(functions.jac_g(x_value, p_value)[1])
    np.testing.assert_allclose(grad, grad_ref, rtol=1e-9, atol=1e-12 * np.abs(grad_ref).max())
    np.testing.assert_allclose(jac, jac_ref, rtol=1e-9, atol=1e-12 * np.abs(jac_ref).max())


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


def element_arguments(seed):
    """A seeded batch of 12 arguments (q, qd, qdd) of the dynamics near standing, and multipliers."""
    rng = np.random.default_rng(seed)
    z = rng.normal(scale=0.3, size=(33, 12))
    z[1] = 0.9 + rng.normal(scale=0.02, size=12)  # pelvis height about the standing contact
    return z, rng.normal(size=(19, 12))


@pytest.mark.skipif(find_compiler() is None, reason="needs a C compiler")
def test_the_compiled_dynamics_equal_the_virtual_machine_to_the_last_bit(tmp_path):
    element = HumanModel().casadi_dynamics()
    z = ca.SX.sym("z", 33)
    element = ca.Function("dynamics", [z], [ca.vertcat(*element(z[:11], z[11:22], z[22:]))])
    functions = [element, *element_derivatives(element)[:2]]
    compiled = FunctionCompiler(tmp_path).compile(functions)
    assert [f.class_name() for f in compiled] == ["External"] * 3
    z_value, mu = element_arguments(5)
    for ours, theirs in zip(compiled, functions):
        args = (z_value, mu) if theirs.n_in() == 2 else (z_value,)
        for a, b in zip(ours.map(12)(*args) if ours.n_out() > 1 else [ours.map(12)(*args)],
                        theirs.map(12)(*args) if theirs.n_out() > 1 else [theirs.map(12)(*args)]):
            np.testing.assert_array_equal(dense(a), dense(b))
    again = FunctionCompiler(tmp_path).compile(functions)  # from the cache: the one library
    assert len(list(tmp_path.glob("*.so"))) == 1 and again[0].class_name() == "External"
    z_square = ca.SX.sym("z", 2)
    for power in (2, 3):  # other functions of the same name: another library each
        FunctionCompiler(tmp_path).compile([ca.Function("dynamics", [z_square], [z_square**power])])
    assert len(list(tmp_path.glob("*.so"))) == 3


def test_without_a_compiler_the_functions_stay_as_they_are_with_a_note(tmp_path, capsys):
    z = ca.SX.sym("z", 2)
    function = ca.Function("square", [z], [z**2])
    assert FunctionCompiler(tmp_path, compiler="").compile([function]) == [function]
    note = capsys.readouterr().err.strip().splitlines()
    assert len(note) == 1 and "no C compiler" in note[0]
    assert not list(tmp_path.iterdir())


def test_a_failing_compiler_is_a_note_not_an_error(tmp_path, capsys):
    z = ca.SX.sym("z", 2)
    function = ca.Function("square", [z], [z**2])
    assert FunctionCompiler(tmp_path, compiler="/bin/false").compile([function]) == [function]
    assert "compiling the gait NLP's dynamics failed" in capsys.readouterr().err


@pytest.mark.parametrize("value", ["yes", 1, None])
@pytest.mark.parametrize("name", ["lifted_hessian", "compiled"])
def test_a_bad_flag_is_named(name, value):
    with pytest.raises(InputError, match=f"settings.{name}"):
        CollocationSettings(**{name: value})


def test_the_gauss_newton_hessian_is_the_exact_part_plus_twice_the_residual_jacobian_squared():
    """With residuals, the assembled Hessian is d2(lam_f f + lam_g' g)/dx2 + 2 lam_f R'R, R = dr/dx
    through the dynamics (CasADi's derivatives of the substituted graph), and the objective is
    f + r'r: on the 10-interval prediction NLP at a seeded point."""
    settings = PredictSettings(collocation=CollocationSettings(nodes=10))
    problem = HalfCycleProblem(HumanModel(), 1.2, settings.collocation)
    exact = PositivePower().expression(problem)
    _, residuals = least_squares_parts(problem, settings.terms())
    x, p, g = problem.variables(), problem._parameter_vector(), ca.vertcat(*problem._g)
    functions = lifted_functions(x, p, exact, g, problem._lifted, problem._dynamics, residuals=residuals)
    f_sub, g_sub, r_sub = problem._expand(exact, g, residuals)
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.shape[0])
    jacobian = ca.jacobian(r_sub, x)
    reference = ca.Function("reference", [x, p, lam_f, lam_g],
                            [ca.triu(ca.hessian(lam_f * f_sub + ca.dot(lam_g, g_sub), x)[0]
                                     + 2 * lam_f * ca.mtimes(jacobian.T, jacobian)), f_sub + ca.sumsqr(r_sub)])
    args = gait_problem_arguments(problem, 6)
    expected, objective = (dense(v) for v in reference(*args))
    np.testing.assert_allclose(dense(functions.hess_lag(*args)), expected, rtol=1e-9, atol=1e-12 * np.abs(expected).max())
    np.testing.assert_allclose(dense(functions.objective_constraints(*args[:2])[0]), objective, rtol=1e-12)
    # positive semidefinite where only the squares remain (no multipliers, no slack curvature)
    hessian = dense(functions.hess_lag(args[0], args[1], 1.0, np.zeros(g.shape[0])))
    hessian = np.triu(hessian) + np.triu(hessian, 1).T
    eigenvalues = np.linalg.eigvalsh(hessian)
    assert eigenvalues[0] > -1e-12 * eigenvalues[-1]


def test_the_regularization_residuals_square_to_the_terms_written_out():
    """r'r of the terms' residuals (least_squares_parts) equals each term of the prediction
    objective written out (trapezoidal means, rates per interval, midpoint residuals), at a seeded
    point."""
    settings = PredictSettings(collocation=CollocationSettings(nodes=10))
    problem = HalfCycleProblem(HumanModel(), 1.2, settings.collocation)
    model, n = problem.model, 10
    weight, joints, h = model.mass * model.gravity, list(model.joint_columns), problem.half / n
    exact, residuals = least_squares_parts(problem, settings.terms())
    squares = exact + ca.sumsqr(residuals)
    midpoint = problem.midpoint_pelvis_residuals()
    vertical, support = problem.grf[1::2, :], ca.sum1(problem.grf[1::2, :])

    def rate(values, scale):
        return ca.sum2(ca.sum1(((values[:, 1:] - values[:, :-1]) / (h * scale)) ** 2)) / n

    terms = (settings.effort_weight * problem.trapezoid_mean(ca.sum1((problem.tau[joints, :] / (0.1 * weight)) ** 2))
             + settings.acceleration_weight * problem.trapezoid_mean(ca.sum1((problem.a[3:, :] / 50.0) ** 2))
             + settings.torque_rate_weight * rate(problem.tau[joints, :], weight)
             + settings.load_rate_weight * rate(vertical, 10 * weight)
             + settings.support_rate_weight * rate(support, 10 * weight)
             + settings.midpoint_weight * ca.sum2(ca.sum1(midpoint**2)) / n)
    x = gait_problem_arguments(problem, 8)[0]
    np.testing.assert_allclose(problem.evaluate_packed(squares, x), problem.evaluate_packed(terms, x), rtol=1e-12)
