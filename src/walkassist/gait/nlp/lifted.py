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
against CasADi's symbolic Hessian). Columns may stand for different small functions (the
dynamics, each muscle-tendon unit of a muscle-driven body): each column's ``J_c`` and ``H_c`` are
those of its own function.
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


def lifted_hessian(x: ca.SX, p: ca.SX, f: ca.SX, g: ca.SX, lifted: Sequence[tuple],
                   element: ca.Function) -> ca.Function:
    """``(x, p, lam_f, lam_g) -> triu(d2/dx2 (lam_f f + lam_g' g))`` assembled by the chain rule.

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

    Returns
    -------
    casadi.Function
        The Hessian's upper triangle, with the inputs and outputs IPOPT's interface expects of
        ``hess_lag`` (``x``, ``p``, ``lam_f``, ``lam_g`` -> ``triu_hess_gamma_x_x``).

    Notes
    -----
    The assembly of the module Notes, each column with the derivatives of its own function; its
    symbolic part (``d2 Phi~ / dw2`` and the sparse products) is built once here on the cheap
    expression graph. The columns of one function are evaluated together (``Function.map``).
    """
    groups: dict[int, list] = {}  # id(function) -> [function, [Y], [Z]], in order of appearance
    for entry in lifted:
        function = entry[2] if len(entry) > 2 else element
        group = groups.setdefault(id(function), [function, [], []])
        group[1].append(entry[0])
        group[2].append(entry[1])
    kinds = [(function, ca.horzcat(*ys), ca.horzcat(*zs)) for function, ys, zs in groups.values()]
    derivatives = [element_derivatives(function) for function, _, _ in kinds]
    lam_f = ca.SX.sym("lam_f")
    lam_g = ca.SX.sym("lam_g", g.shape[0])
    y_flat = ca.vertcat(*[ca.vec(symbols) for _, symbols, _ in kinds])
    arguments = ca.vertcat(*[ca.vec(z) for _, _, z in kinds])
    lagrangian = lam_f * f + ca.dot(lam_g, g)
    gradient = ca.gradient(lagrangian, y_flat)

    # Symbolic assembly, with each function's derivatives as inputs.
    inputs, multiplier_outputs, blocks_j, blocks_h, nu = [], [], [], [], []
    offset = 0
    for (function, symbols, _), (_, _, triangle_pattern) in zip(kinds, derivatives):
        n_y, n_columns = symbols.shape
        n_z = function.size1_in(0)
        multiplier_outputs.append(ca.reshape(gradient[offset:offset + n_y * n_columns], n_y, n_columns))
        offset += n_y * n_columns
        jacobians = ca.SX.sym("element_jacobians", n_y * n_z, n_columns)
        hessians = ca.SX.sym("element_hessians", triangle_pattern.nnz(), n_columns)
        mu = ca.SX.sym("mu", n_y, n_columns)
        inputs += [jacobians, hessians, mu]
        for c in range(n_columns):
            jacobian_c = ca.reshape(jacobians[:, c], n_y, n_z)
            blocks_j.append(jacobian_c)
            upper = ca.SX(triangle_pattern, hessians[:, c])
            blocks_h.append(upper + upper.T - ca.diag(ca.diag(upper)))
            nu.append(ca.mtimes(jacobian_c.T, mu[:, c]))
    multipliers = ca.Function("lifted_multipliers", [x, p, y_flat, lam_f, lam_g], multiplier_outputs)
    argument_function = ca.Function("lifted_arguments", [x, p], [z for _, _, z in kinds])
    lifted_lagrangian = lagrangian + ca.dot(ca.vertcat(*nu), arguments)
    w = ca.vertcat(x, y_flat)
    hessian_w = ca.hessian(lifted_lagrangian, w)[0]
    argument_jacobian = ca.jacobian(arguments, x)
    chain = ca.mtimes(ca.diagcat(*blocks_j), argument_jacobian)
    embedding = ca.vertcat(ca.SX.eye(x.shape[0]), chain)
    total = (ca.mtimes([embedding.T, hessian_w, embedding])
             + ca.mtimes([argument_jacobian.T, ca.diagcat(*blocks_h), argument_jacobian]))
    assembly = ca.Function("lifted_assembly", [x, p, y_flat, *inputs, lam_f, lam_g], [ca.triu(total)])

    # Numeric pipeline: arguments -> element values and Jacobians -> multipliers -> element
    # Hessians -> assembly.
    x_in, p_in = ca.MX.sym("x", x.shape[0]), ca.MX.sym("p", p.shape[0])
    lam_f_in, lam_g_in = ca.MX.sym("lam_f"), ca.MX.sym("lam_g", g.shape[0])
    z_values = argument_function(x_in, p_in)
    z_values = z_values if isinstance(z_values, (list, tuple)) else [z_values]
    values, jacobian_values = [], []
    for (_, symbols, _), (first, _, _), z in zip(kinds, derivatives, z_values):
        y, jacobian = first.map(symbols.shape[1])(z)
        values.append(ca.vec(y))
        jacobian_values.append(jacobian)
    y_values = ca.vertcat(*values)
    mu_values = multipliers(x_in, p_in, y_values, lam_f_in, lam_g_in)
    mu_values = mu_values if isinstance(mu_values, (list, tuple)) else [mu_values]
    numeric = []
    for (_, symbols, _), (_, second, _), z, jacobian, mu in zip(kinds, derivatives, z_values, jacobian_values,
                                                                mu_values):
        numeric += [jacobian, second.map(symbols.shape[1])(z, mu), mu]
    result = assembly(x_in, p_in, y_values, *numeric, lam_f_in, lam_g_in)
    return ca.Function("nlp_hess_l", [x_in, p_in, lam_f_in, lam_g_in], [result],
                       ["x", "p", "lam_f", "lam_g"], ["triu_hess_gamma_x_x"])
