"""Derivatives of an NLP whose expensive part is one small function evaluated many times.

The collocation NLP evaluates the inverse dynamics with contact (a function of 33 inputs and 19
outputs) at 51 nodes and 50 interval midpoints; everything else in it is cheap. Differentiating
the whole expression graph symbolically (the dynamics substituted at every column) is what made
the NLP slow to build: CasADi's symbolic Hessian of the Lagrangian has 5.5 million instructions
at 50 nodes, and even the chain-rule assembly of it written out symbolically has 3 million (about
6 s to build). Here the objective, the constraints, their first derivatives and the Hessian of
the Lagrangian are all assembled at run time from the value, first and second derivatives of the
small function at each of its evaluations (computed on its own small graph, mapped over the
columns) and the derivatives of the cheap remainder, with the chain-rule products done as sparse
matrix products on the numbers.

Notes
-----
Let the NLP functions be written with the outputs of the small function as symbols ``Y``:
``f(x, Y)``, ``g(x, Y)``, where column ``c`` of ``Y`` is ``y_c = D(z_c(x))`` (``z_c`` a cheap
expression of the variables). With ``J_c = dD/dz (z_c)`` (ny x nz), ``Z = d vec(z)/dx`` and
``C = blockdiag(J_c) Z = d vec(Y)/dx``:

    df/dx = f_x + C' f_Y,        dg/dx = g_x + g_Y C

For the Lagrangian ``L(x) = Phi(x, Y(x))``, ``Phi = lam_f f + lam_g' g``, with
``mu_c = dPhi/dy_c`` and ``H_c = d2/dz2 (mu_c' D)(z_c)`` (nz x nz):

    d2L/dx2 = E' [d2/dw2 Phi~(w)] E + Z' blockdiag(H_c) Z,     w = (x, Y),  E = [I; C]

    Phi~(x, Y) = Phi(x, Y) + sum_c nu_c' z_c(x),               nu_c = J_c' mu_c (held fixed)

The first term carries the second derivatives of the cheap part and its couplings with ``Y``
(``d2Phi/dx dY C``, ``C' d2Phi/dY2 C``), plus through ``nu`` the curvature of the ``z_c(x)``
themselves (the midpoint states are nonlinear in the half period); the second the curvature of
the small function. The results equal the derivatives of the NLP with ``Y`` substituted (up to
rounding; tested against CasADi's symbolic derivatives of the substituted graph). Columns may
stand for different small functions (the dynamics, each muscle-tendon unit of a muscle-driven
body): each column's ``J_c`` and ``H_c`` are those of its own function.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Sequence

import casadi as ca
import numpy as np


def element_derivatives(element: ca.Function) -> tuple[ca.Function, ca.Function, ca.Sparsity]:
    """First- and second-derivative functions of a one-column function ``z -> y``.

    Returns
    -------
    first : casadi.Function
        ``z -> (y, vec(dy/dz))`` (the Jacobian dense, column-major).
    second : casadi.Function
        ``(z, mu) -> nonzeros of d2/dz2 (mu' y)`` (both triangles).
    pattern : casadi.Sparsity
        The pattern of that Hessian (nz x nz, symmetric).
    """
    z = ca.SX.sym("z", element.size1_in(0))
    y = element(z)
    mu = ca.SX.sym("mu", y.shape[0])
    jacobian = ca.densify(ca.jacobian(y, z))
    hessian = ca.hessian(ca.dot(mu, y), z)[0]
    first = ca.Function(f"{element.name()}_first", [z], [y, ca.vec(jacobian)])
    second = ca.Function(f"{element.name()}_second", [z, mu], [hessian.nz[:]])
    return first, second, hessian.sparsity()


@dataclass(frozen=True)
class LiftedFunctions:
    """The NLP's functions in the form IPOPT's interface in CasADi takes them (MX, assembled).

    Attributes
    ----------
    objective_constraints : casadi.Function
        ``(x, p) -> (f, g)``.
    grad_f : casadi.Function
        ``(x, p) -> (f, grad_f_x)``.
    jac_g : casadi.Function
        ``(x, p) -> (g, jac_g_x)``.
    hess_lag : casadi.Function
        ``(x, p, lam_f, lam_g) -> triu_hess_gamma_x_x``.
    """

    objective_constraints: ca.Function
    grad_f: ca.Function
    jac_g: ca.Function
    hess_lag: ca.Function


def lifted_functions(x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX, lifted: Sequence[tuple],
                     element: ca.Function, compile: Callable | None = None,
                     residuals: ca.SX | None = None) -> LiftedFunctions:
    """The objective, constraints, gradient, constraint Jacobian and Hessian of the Lagrangian of
    ``min f s.t. g`` assembled by the chain rule (module Notes).

    Parameters
    ----------
    x, p : casadi.SX
        Decision variables and parameters (column vectors of symbols).
    f, g : casadi.SX
        Objective (scalar) and constraints (column), expressions of ``x``, ``p`` and the
        symbols of ``lifted``.
    lifted : sequence of (Y, Z) or (Y, Z, function)
        ``Y`` a matrix of symbols (``ny`` x ``n``), ``Z`` (``nz`` x ``n``) the expressions of
        ``x`` and ``p`` whose columns are the arguments: column ``c`` of ``Y`` stands for
        ``element(Z[:, c])``, or for ``function(Z[:, c])`` when a third entry names another
        small function (e.g. a muscle's, beside the dynamics).
    element : casadi.Function
        The small function ``z (nz) -> y (ny)``, SX, of the pairs.
    compile : callable, optional
        Maps a list of functions to functions with the same names, inputs and outputs (e.g.
        :meth:`.compiled.FunctionCompiler.compile`), applied to the small functions and their
        derivative functions (:func:`element_derivatives`), where the evaluation time goes;
        default: as they are.
    residuals : casadi.SX, optional
        A column ``r`` of expressions of ``x``, ``p`` and the symbols of ``lifted``: the objective
        is then ``f + r' r``, and its Hessian is taken in Gauss-Newton form, ``2 lam_f R' R``
        with ``R = dr/dx = r_x + r_Y C`` for ``r' r`` (``f``'s exactly): positive semidefinite,
        without the residuals' own curvature ``2 lam_f sum_i r_i d2r_i/dx2``.

    Returns
    -------
    LiftedFunctions

    Notes
    -----
    Only the cheap part is differentiated symbolically (``f``, ``g`` in ``(x, Y)``, the
    arguments in ``x``) and each small function on its own graph; the products with
    ``blockdiag(J_c)`` and ``blockdiag(H_c)`` are sparse matrix products of numbers at each
    evaluation (CasADi MX), so building takes a fraction of a second beyond the symbolic
    Hessian of the cheap part. The columns of one small function are evaluated together
    (``Function.map``).
    """
    groups = _groups(lifted, element)
    derivatives = [element_derivatives(group.function) for group in groups]
    functions = [[group.function, first, second] for group, (first, second, _) in zip(groups, derivatives)]
    if compile is not None:
        flat = compile([function for triple in functions for function in triple])
        functions = [flat[3 * k:3 * k + 3] for k in range(len(groups))]
    y_flat = ca.vertcat(*[ca.vec(group.symbols) for group in groups])
    arguments = ca.vertcat(*[ca.vec(group.arguments) for group in groups])
    n_x = x.shape[0]
    squares = ca.sumsqr(residuals) if residuals is not None else 0
    lam_f, lam_g = ca.SX.sym("lam_f"), ca.SX.sym("lam_g", g.shape[0])
    nus = [ca.SX.sym(f"nu_{k}", *group.arguments.shape) for k, group in enumerate(groups)]
    lagrangian = lam_f * f + ca.dot(lam_g, g)

    # Symbolic functions of the cheap part.
    argument_values = ca.Function("lifted_arguments", [x, p], [group.arguments for group in groups])
    argument_jacobian = ca.Function("lifted_argument_jacobian", [x, p], [ca.jacobian(arguments, x)])
    objective = f + squares
    cheap = ca.Function("lifted_cheap", [x, p, y_flat], [objective, g])
    cheap_first = ca.Function("lifted_cheap_first", [x, p, y_flat],
                              [ca.gradient(objective, x), ca.gradient(objective, y_flat), ca.jacobian(g, x),
                               ca.jacobian(g, y_flat)])
    gradient_y = ca.gradient(lagrangian, y_flat)
    offsets = np.cumsum([0] + [group.symbols.numel() for group in groups])
    multipliers = ca.Function("lifted_multipliers", [x, p, y_flat, lam_f, lam_g],
                              [ca.reshape(gradient_y[int(offsets[k]):int(offsets[k + 1])], *group.symbols.shape)
                               for k, group in enumerate(groups)])
    nu_terms = sum(ca.dot(ca.vec(nu), ca.vec(group.arguments)) for nu, group in zip(nus, groups))
    curvature = ca.hessian(lagrangian + nu_terms, ca.vertcat(x, y_flat))[0]
    cheap_second = ca.Function("lifted_cheap_second", [x, p, y_flat, *nus, lam_f, lam_g],
                               [curvature[:n_x, :n_x], curvature[:n_x, n_x:], curvature[n_x:, n_x:]])
    transposed = []
    for group in groups:
        jz, muz = ca.SX.sym("J", group.n_y * group.n_z), ca.SX.sym("mu", group.n_y)
        transposed.append(ca.Function("lifted_nu", [jz, muz], [ca.mtimes(ca.reshape(jz, group.n_y, group.n_z).T, muz)]))
    jacobian_pattern = ca.diagcat(*[ca.Sparsity.dense(group.n_y, group.n_z) for group in groups
                                    for _ in range(group.n_columns)])
    hessian_pattern = ca.diagcat(*[pattern for group, (_, _, pattern) in zip(groups, derivatives)
                                   for _ in range(group.n_columns)])

    # Numeric pipeline: arguments -> values and Jacobians of the small functions -> chain
    # C = d vec(Y)/dx.
    x_in, p_in = ca.MX.sym("x", n_x), ca.MX.sym("p", p.shape[0])
    lam_f_in, lam_g_in = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
    z_values = argument_values.call([x_in, p_in])
    y_values, jacobian_values = [], []
    for group, (_, first, _), z in zip(groups, functions, z_values):
        y, jacobian = first.map(group.n_columns)(z)
        y_values.append(ca.vec(y))
        jacobian_values.append(jacobian)
    y_in = ca.vertcat(*y_values)
    arguments_x = argument_jacobian(x_in, p_in)
    chain = ca.mtimes(ca.MX(jacobian_pattern, ca.vertcat(*[ca.vec(j) for j in jacobian_values])), arguments_x)

    f_x, f_y, g_x, g_y = cheap_first(x_in, p_in, y_in)
    mu_values = multipliers.call([x_in, p_in, y_in, lam_f_in, lam_g_in])
    nu_values = [t.map(group.n_columns)(j, mu) for t, group, j, mu in zip(transposed, groups, jacobian_values, mu_values)]
    h_xx, h_xy, h_yy = cheap_second(x_in, p_in, y_in, *nu_values, lam_f_in, lam_g_in)
    curvature_values = [ca.vec(second.map(group.n_columns)(z, mu))
                        for group, (_, _, second), z, mu in zip(groups, functions, z_values, mu_values)]
    element_curvature = ca.MX(hessian_pattern, ca.vertcat(*curvature_values))
    cross = ca.mtimes(h_xy, chain)
    hessian = (h_xx + cross + cross.T + ca.mtimes(chain.T, ca.mtimes(h_yy, chain))
               + ca.mtimes(arguments_x.T, ca.mtimes(element_curvature, arguments_x)))
    if residuals is not None:
        residual_jacobian = ca.Function("lifted_residual_jacobian", [x, p, y_flat],
                                        [ca.jacobian(residuals, x), ca.jacobian(residuals, y_flat)])
        r_x, r_y = residual_jacobian(x_in, p_in, y_in)
        r_total = r_x + ca.mtimes(r_y, chain)
        hessian = hessian + 2.0 * lam_f_in * ca.mtimes(r_total.T, r_total)
    f_value, g_value = cheap(x_in, p_in, y_in)
    plain = ca.vertcat(*[ca.vec(function.map(group.n_columns)(z))
                         for group, (function, _, _), z in zip(groups, functions, z_values)])
    f_only, g_only = cheap(x_in, p_in, plain)
    return LiftedFunctions(
        ca.Function("nlp_fg", [x_in, p_in], [f_only, g_only], ["x", "p"], ["f", "g"]),
        ca.Function("nlp_grad_f", [x_in, p_in], [f_value, f_x + ca.mtimes(chain.T, f_y)], ["x", "p"],
                    ["f", "grad_f_x"]),
        ca.Function("nlp_jac_g", [x_in, p_in], [g_value, g_x + ca.mtimes(g_y, chain)], ["x", "p"],
                    ["g", "jac_g_x"]),
        ca.Function("nlp_hess_l", [x_in, p_in, lam_f_in, lam_g_in], [ca.triu(hessian)],
                    ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"]))


@dataclass(frozen=True, eq=False)
class _Group:
    """The columns of ``lifted`` that stand for one small function, side by side."""

    function: ca.Function
    symbols: ca.SX
    arguments: ca.SX

    @property
    def n_y(self) -> int:
        return self.symbols.shape[0]

    @property
    def n_z(self) -> int:
        return self.arguments.shape[0]

    @property
    def n_columns(self) -> int:
        return self.symbols.shape[1]


def _groups(lifted: Sequence[tuple], element: ca.Function) -> list[_Group]:
    """The entries of ``lifted`` grouped by their small function, in order of first appearance."""
    entries: dict[int, tuple[ca.Function, list, list]] = {}
    for entry in lifted:
        function = entry[2] if len(entry) > 2 else element
        _, symbols, arguments = entries.setdefault(id(function), (function, [], []))
        symbols.append(entry[0])
        arguments.append(entry[1])
    return [_Group(function, ca.horzcat(*symbols), ca.horzcat(*arguments))
            for function, symbols, arguments in entries.values()]


def lifted_hessian(x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX, lifted: Sequence[tuple],
                   element: ca.Function) -> ca.Function:
    """``(x, p, lam_f, lam_g) -> triu(d2/dx2 (lam_f f + lam_g' g))`` assembled by the chain rule:
    the ``hess_lag`` of :func:`lifted_functions` (same parameters)."""
    return lifted_functions(x, p, f, g, lifted, element).hess_lag
