"""Hessian of the Lagrangian of an NLP whose expensive part is one small function evaluated many times.

The collocation NLP evaluates the inverse dynamics with contact (a function of 33 inputs and 19
outputs) at 51 nodes and 50 interval midpoints; everything else in it is cheap. CasADi's
symbolic Hessian of the whole expression graph (5.5 million instructions at 50 nodes) costs
about 9 s to build and 42 ms per IPOPT iteration. Here the same Hessian is assembled by the chain
rule from the first and second derivatives of the small function at each of its evaluations
(computed on its own small graph) and the derivatives of the cheap remainder.

Notes
-----
Let the NLP functions be written with the outputs of the small function as symbols ``Y``:
``f(x, Y)``, ``g(x, Y)``, where column ``c`` of ``Y`` is ``y_c = D(z_c(x))`` (``z_c`` a cheap
expression of the variables). The Lagrangian is ``L(x) = Phi(x, Y(x))`` with
``Phi = lam_f f + lam_g' g``. With ``mu_c = dPhi/dy_c``, ``J_c = dD/dz (z_c)`` (ny x nz),
``Z_c = dz_c/dx`` and ``H_c = d2/dz2 (mu_c' D)(z_c)`` (nz x nz):

    d2L/dx2 = E' [d2/dw2 Phi~(w)] E + sum_c Z_c' H_c Z_c,       w = (x, Y),  E = [I; J Z]

    Phi~(x, Y) = Phi(x, Y) + sum_c nu_c' z_c(x),                 nu_c = J_c' mu_c (held fixed)

The first term carries the second derivatives of the cheap part and its couplings with ``Y``
(``d2Phi/dx dY J``, ``J' d2Phi/dY2 J``), plus through ``nu`` the curvature of the
``z_c(x)`` themselves (the midpoint states are nonlinear in the half period); the second the
curvature of the small function. ``J Z`` is the block-diagonal of the ``J_c`` times the stacked
``Z_c``. The result equals the Hessian of ``L`` with ``Y`` substituted (up to rounding; tested
against CasADi's symbolic Hessian).
"""

from __future__ import annotations

from typing import Sequence

import casadi as ca


def element_derivatives(element: ca.Function) -> tuple[ca.Function, ca.Function, ca.Sparsity]:
    """First- and second-derivative functions of a one-column function ``z -> y``.

    Returns
    -------
    first : casadi.Function
        ``z -> (y, vec(dy/dz))`` (the Jacobian dense, column-major).
    second : casadi.Function
        ``(z, mu) -> nonzeros of triu(d2/dz2 (mu' y))``.
    triangle : casadi.Sparsity
        The pattern of that upper triangle (nz x nz).
    """
    z = ca.SX.sym("z", element.size1_in(0))
    y = element(z)
    mu = ca.SX.sym("mu", y.shape[0])
    jacobian = ca.densify(ca.jacobian(y, z))
    hessian = ca.triu(ca.hessian(ca.dot(mu, y), z)[0])
    first = ca.Function("element_first", [z], [y, ca.vec(jacobian)])
    second = ca.Function("element_second", [z, mu], [hessian.nz[:]])
    return first, second, hessian.sparsity()


def lifted_hessian(x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX, lifted: Sequence[tuple[ca.SX, ca.SX]],
                   element: ca.Function) -> ca.Function:
    """``(x, p, lam_f, lam_g) -> triu(d2/dx2 (lam_f f + lam_g' g))`` assembled by the chain rule.

    Parameters
    ----------
    x, p : casadi.SX
        Decision variables and parameters (column vectors of symbols).
    f, g : casadi.SX
        Objective (scalar) and constraints (column), expressions of ``x``, ``p`` and the
        symbols of ``lifted``.
    lifted : sequence of (Y, Z)
        ``Y`` a matrix of symbols (``ny`` x ``n``), ``Z`` (``nz`` x ``n``) the expressions of
        ``x`` and ``p`` whose columns are the arguments: column ``c`` of ``Y`` stands for
        ``element(Z[:, c])``.
    element : casadi.Function
        The small function ``z (nz) -> y (ny)``, SX.

    Returns
    -------
    casadi.Function
        The Hessian's upper triangle, with the inputs and outputs IPOPT's interface expects of
        ``hess_lag`` (``x``, ``p``, ``lam_f``, ``lam_g`` -> ``triu_hess_gamma_x_x``).

    Notes
    -----
    The assembly of the module Notes; its symbolic part (``d2 Phi~ / dw2`` and the sparse
    products) is built once here on the cheap expression graph.
    """
    symbols = ca.horzcat(*[y for y, _ in lifted])
    arguments = ca.horzcat(*[z for _, z in lifted])
    n_y, n_columns = symbols.shape
    n_z = arguments.shape[0]
    first, second, triangle_pattern = element_derivatives(element)
    lam_f = ca.SX.sym("lam_f")
    lam_g = ca.SX.sym("lam_g", g.shape[0])
    y_flat = ca.vec(symbols)
    lagrangian = lam_f * f + ca.dot(lam_g, g)
    multiplier = ca.reshape(ca.gradient(lagrangian, y_flat), n_y, n_columns)
    multipliers = ca.Function("lifted_multipliers", [x, p, y_flat, lam_f, lam_g], [multiplier])
    argument_function = ca.Function("lifted_arguments", [x, p], [arguments])

    # Symbolic assembly, with the element derivatives as inputs.
    jacobians = ca.SX.sym("element_jacobians", n_y * n_z, n_columns)
    hessians = ca.SX.sym("element_hessians", triangle_pattern.nnz(), n_columns)
    mu = ca.SX.sym("mu", n_y, n_columns)
    blocks_j, blocks_h, nu = [], [], []
    for c in range(n_columns):
        jacobian_c = ca.reshape(jacobians[:, c], n_y, n_z)
        blocks_j.append(jacobian_c)
        upper = ca.SX(triangle_pattern, hessians[:, c])
        blocks_h.append(upper + upper.T - ca.diag(ca.diag(upper)))
        nu.append(ca.mtimes(jacobian_c.T, mu[:, c]))
    lifted_lagrangian = lagrangian + ca.dot(ca.vec(ca.horzcat(*nu)), ca.vec(arguments))
    w = ca.vertcat(x, y_flat)
    hessian_w = ca.hessian(lifted_lagrangian, w)[0]
    argument_jacobian = ca.jacobian(ca.vec(arguments), x)
    chain = ca.mtimes(ca.diagcat(*blocks_j), argument_jacobian)
    embedding = ca.vertcat(ca.SX.eye(x.shape[0]), chain)
    total = (ca.mtimes([embedding.T, hessian_w, embedding])
             + ca.mtimes([argument_jacobian.T, ca.diagcat(*blocks_h), argument_jacobian]))
    assembly = ca.Function("lifted_assembly", [x, p, y_flat, jacobians, hessians, mu, lam_f, lam_g],
                           [ca.triu(total)])

    # Numeric pipeline: arguments -> element values and Jacobians -> multipliers -> element
    # Hessians -> assembly.
    x_in, p_in = ca.MX.sym("x", x.shape[0]), ca.MX.sym("p", p.shape[0])
    lam_f_in, lam_g_in = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
    z_values = argument_function(x_in, p_in)
    y_values, jacobian_values = first.map(n_columns)(z_values)
    mu_values = multipliers(x_in, p_in, ca.vec(y_values), lam_f_in, lam_g_in)
    hessian_values = second.map(n_columns)(z_values, mu_values)
    result = assembly(x_in, p_in, ca.vec(y_values), jacobian_values, hessian_values, mu_values, lam_f_in, lam_g_in)
    return ca.Function("nlp_hess_l", [x_in, p_in, lam_f_in, lam_g_in], [result],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
