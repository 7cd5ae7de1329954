"""Second-order sufficient conditions (walkassist.gait.nlp.optimality) on problems solved by hand.

Each case is a small NLP whose minimizer, active set and reduced Hessian are known analytically;
the ones with a real IPOPT solve go through the same code path as a gait prediction
(``HalfCycleProblem._second_order``: IPOPT's multipliers, CasADi's Hessian of the Lagrangian and
constraint Jacobian).
"""

import casadi as ca
import numpy as np
import pytest

from walkassist.errors import InputError
from walkassist.gait.nlp.collocation import HalfCycleProblem
from walkassist.gait.nlp.optimality import second_order_check

OPTIONS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False, "ipopt.tol": 1e-10}


def solved_check(f, x, g=None, lbg=(), ubg=(), lbx=None, ubx=None):
    """(IPOPT's solution, second-order check of it) of ``min f`` over ``x``."""
    nlp = {"x": x, "f": f, "g": ca.SX(0, 1) if g is None else g}
    solver = ca.nlpsol("case", "ipopt", nlp, OPTIONS)
    n = x.numel()
    lbx = np.full(n, -np.inf) if lbx is None else np.asarray(lbx, dtype=float)
    ubx = np.full(n, np.inf) if ubx is None else np.asarray(ubx, dtype=float)
    lbg, ubg = np.asarray(lbg, dtype=float), np.asarray(ubg, dtype=float)
    sol = solver(x0=np.full(n, 0.3), lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    assert solver.stats()["return_status"] == "Solve_Succeeded"
    return sol, HalfCycleProblem._second_order(solver, sol, np.zeros(0), (lbx, ubx), (lbg, ubg))


def test_an_active_inequality_leaves_the_tangent_direction():
    """min x^2 + y^2 s.t. x + y >= 1: minimizer (1/2, 1/2), the constraint active with multiplier
    -1 (CasADi's sign at a lower bound); free direction (1, -1)/sqrt(2), reduced Hessian 2."""
    x = ca.SX.sym("x", 2)
    sol, check = solved_check(ca.sumsqr(x), x, x[0] + x[1], [1.0], [np.inf])
    np.testing.assert_allclose(sol["x"].full().ravel(), [0.5, 0.5], atol=1e-8)
    np.testing.assert_allclose(float(sol["lam_g"]), -1.0, atol=1e-8)
    assert check.passed and check.active_constraints == 1 and check.null_space_dimension == 1
    np.testing.assert_allclose([check.min_eigenvalue, check.max_eigenvalue], [2.0, 2.0], rtol=1e-8)


def test_an_inactive_inequality_and_an_active_bound():
    """min (x + 1)^2 + 3 y^2 s.t. x >= 0 (a bound) and x + y >= -5 (inactive): minimizer (0, 0)
    with the bound active (multiplier -2); free direction y, reduced Hessian 6."""
    x = ca.SX.sym("x", 2)
    sol, check = solved_check((x[0] + 1) ** 2 + 3 * x[1] ** 2, x, x[0] + x[1], [-5.0], [np.inf],
                              lbx=[0.0, -np.inf])
    np.testing.assert_allclose(float(sol["lam_x"][0]), -2.0, atol=1e-7)
    assert check.passed and check.active_constraints == 0 and check.active_bounds == 1
    assert check.null_space_dimension == 1
    np.testing.assert_allclose(check.min_eigenvalue, 6.0, rtol=1e-8)


def test_a_weakly_active_bound_is_left_out_of_the_active_set():
    """min x^2 + y^2 s.t. x >= 0: minimizer at the bound with multiplier 0 (weakly active), so
    both directions stay free (the stricter check)."""
    x = ca.SX.sym("x", 2)
    _, check = solved_check(ca.sumsqr(x), x, lbx=[0.0, -np.inf])
    assert check.passed and check.active_bounds == 0 and check.weakly_active == 1
    assert check.null_space_dimension == 2


def test_a_saddle_along_the_constraint_fails_and_a_minimum_across_it_passes():
    """f = x^2 - y^2 + x y at (0, 0), Hessian [[2, 1], [1, -2]]: with y = 0 the free direction x
    has curvature 2 (a minimum); with x = 0 the free direction y has -2 (a saddle, yet a KKT
    point)."""
    hessian = np.array([[2.0, 1.0], [1.0, -2.0]])
    point, bounds = np.zeros(2), (np.full(2, -np.inf), np.full(2, np.inf))
    on_y = second_order_check(hessian, [[0.0, 1.0]], point, [0.0], bounds, ([0.0], [0.0]), np.zeros(2), [0.0])
    on_x = second_order_check(hessian, [[1.0, 0.0]], point, [0.0], bounds, ([0.0], [0.0]), np.zeros(2), [0.0])
    assert on_y.passed and on_y.min_eigenvalue == pytest.approx(2.0)
    assert not on_x.passed and on_x.negative_eigenvalues == 1 and on_x.min_eigenvalue == pytest.approx(-2.0)
    upper = second_order_check(np.triu(hessian), [[1.0, 0.0]], point, [0.0], bounds, ([0.0], [0.0]),
                               np.zeros(2), [0.0])
    assert upper == on_x  # one triangle (CasADi's form) is the same Hessian


def test_unconstrained_indefinite_and_vertex_cases():
    """No constraints: the full Hessian decides (x^2 - y^2 fails). Two active bounds in two
    variables: an empty null space, a vertex, passes."""
    bounds = (np.full(2, -np.inf), np.full(2, np.inf))
    none = np.zeros((0, 2))
    saddle = second_order_check(np.diag([2.0, -2.0]), none, np.zeros(2), [], bounds, ([], []), np.zeros(2), [])
    assert not saddle.passed and saddle.null_space_dimension == 2
    vertex = second_order_check(np.diag([-2.0, -2.0]), none, np.zeros(2), [], (np.zeros(2), np.full(2, np.inf)),
                                ([], []), np.array([-1.0, -1.0]), [])
    assert vertex.passed and vertex.null_space_dimension == 0 and vertex.active_bounds == 2


@pytest.mark.parametrize(("field", "arguments"), [
    ("hessian", dict(hessian=np.eye(3))),
    ("jacobian", dict(jacobian=np.zeros((2, 2)))),
    ("multiplier_tolerance", dict(multiplier_tolerance=0.0)),
])
def test_wrong_shapes_and_tolerances_are_input_errors(field, arguments):
    bounds = (np.full(2, -np.inf), np.full(2, np.inf))
    call = dict(hessian=np.eye(2), jacobian=np.zeros((1, 2)), x=np.zeros(2), g=[0.0], bounds_x=bounds,
                bounds_g=([0.0], [0.0]), lam_x=np.zeros(2), lam_g=[0.0])
    call.update(arguments)
    with pytest.raises(InputError, match=field):
        second_order_check(**call)
