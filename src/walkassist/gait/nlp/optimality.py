"""Second-order sufficient conditions: is a converged IPOPT point a strict local minimum?

IPOPT's ``Solve_Succeeded`` certifies a first-order (KKT) point, which may also be a saddle. The
check here certifies the second-order sufficient conditions at that point, so the gait is a
strict local minimum of its NLP, not a saddle point and not an unfinished iterate.

Notes
-----
At a KKT point ``x*`` with multipliers ``lambda_g`` (constraints ``lbg <= g(x) <= ubg``) and
``lambda_x`` (bounds ``lbx <= x <= ubx``), CasADi's sign convention, the Lagrangian is
``L = f + lambda_g^T g + lambda_x^T x``. A constraint or bound is *strongly active* when

    |lambda_i| > tau   and   d_i < |lambda_i|,

with ``d_i`` its distance to the nearer bound (an interior-point solution has inactive multipliers
``~ mu / d_i``, tiny, at distances of order one, and active ones of order the objective's
gradient at distances ``~ mu / lambda_i``); equality constraints are always active. With ``A`` the
rows of ``[dg/dx; I]`` of the active set and ``Z`` an orthonormal basis of its null space
(singular value decomposition, singular values below :data:`RANK_TOLERANCE` times the largest
count as zero), the conditions hold when the reduced Hessian

    R = Z^T (d^2 L / dx^2) Z

is positive definite. Only strongly active constraints are in ``A``: the weakly active ones (at
their bound with a multiplier of at most ``tau``) are left out, which makes the null space larger
and the check stricter (it covers the critical cone whatever their status). The test used is
``min eig(R) > EIGENVALUE_TOLERANCE * max |eig(R)|``. If the null space is empty (as many independent active
constraints as variables) the point is a vertex: strictly minimal by first-order conditions.
Cost: one dense SVD of the active Jacobian, O(n^3); about 5 s for the 2092 variables of a
50-node gait.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from ...errors import InputError

#: Smallest multiplier of a strongly active constraint or bound (``tau`` of the module Notes). The
#: gait NLPs are scaled to variables and objective of order one; measured at 1.5 m/s, 50 nodes:
#: the active multipliers are 1e-3-1e-2 and the active set is the same for ``tau`` from 1e-6 to
#: 1e-3. An interior-point solution leaves a degenerate constraint (active, zero multiplier) at
#: multiplier and distance ``~ sqrt(mu)`` (above 1e-6 in tests/gait/test_optimality.py's solve at tol
#: 1e-10); counted as active it would weaken the check, hence ``tau`` well above that.
MULTIPLIER_TOLERANCE = 1e-4
#: Relative threshold of the singular values that span the active Jacobian's row space.
RANK_TOLERANCE = 1e-10
#: Smallest reduced-Hessian eigenvalue, relative to the largest in magnitude, that counts as positive.
EIGENVALUE_TOLERANCE = 1e-12


@dataclass(frozen=True)
class SecondOrderCheck:
    """Result of :func:`second_order_check`.

    Attributes
    ----------
    passed : bool
        The reduced Hessian is positive definite (or the null space is empty): a strict local
        minimum.
    min_eigenvalue, max_eigenvalue : float
        Extreme eigenvalues of the reduced Hessian (in the NLP's scaled variables; NaN when the
        null space is empty).
    negative_eigenvalues : int
        How many eigenvalues are below the positive threshold (directions of descent or flatness).
    null_space_dimension : int
        Dimension of the space of directions tangent to the active constraints.
    active_constraints, active_bounds : int
        Equality and strongly active inequality constraints; strongly active variable bounds.
    weakly_active : int
        Constraints and bounds at their bound (distance below ``tau``) whose multiplier is at most
        ``tau`` (left out of the active set).
    """

    passed: bool
    min_eigenvalue: float
    max_eigenvalue: float
    negative_eigenvalues: int
    null_space_dimension: int
    active_constraints: int
    active_bounds: int
    weakly_active: int

    def as_dict(self) -> dict:
        """The fields as a JSON-ready dict."""
        return asdict(self)


def _strongly_active(value, lower, upper, multiplier, tolerance):
    """(strongly active, weakly active) masks of values within [lower, upper] with ``multiplier``."""
    distance = np.minimum(value - lower, upper - value)
    size = np.abs(multiplier)
    strong = (size > tolerance) & (distance < size)
    weak = ~strong & (distance < tolerance)
    return strong, weak


def second_order_check(hessian, jacobian, x, g, bounds_x, bounds_g, lam_x, lam_g, *,
                       multiplier_tolerance: float = MULTIPLIER_TOLERANCE) -> SecondOrderCheck:
    """Check the second-order sufficient conditions at a KKT point (module Notes).

    Parameters
    ----------
    hessian : array (n, n)
        Hessian of the Lagrangian ``f + lam_g^T g`` at ``x`` (full, or one triangle of it).
    jacobian : array (m, n)
        Constraint Jacobian ``dg/dx`` at ``x``.
    x : array (n,)
        The point.
    g : array (m,)
        Constraint values at ``x``.
    bounds_x : (array (n,), array (n,))
        ``(lbx, ubx)``.
    bounds_g : (array (m,), array (m,))
        ``(lbg, ubg)``; rows with ``lbg == ubg`` are equalities.
    lam_x, lam_g : array (n,), array (m,)
        Multipliers of the bounds and of the constraints (CasADi's signs).
    multiplier_tolerance : float
        ``tau``, > 0.

    Returns
    -------
    SecondOrderCheck
    """
    import scipy.linalg  # here: importing it costs every prediction 0.2 s; the check is optional

    hessian = np.asarray(hessian, dtype=float)
    jacobian = np.asarray(jacobian, dtype=float)
    x, g = np.asarray(x, dtype=float).ravel(), np.asarray(g, dtype=float).ravel()
    lam_x, lam_g = np.asarray(lam_x, dtype=float).ravel(), np.asarray(lam_g, dtype=float).ravel()
    lbx, ubx = (np.asarray(b, dtype=float).ravel() for b in bounds_x)
    lbg, ubg = (np.asarray(b, dtype=float).ravel() for b in bounds_g)
    n, m = x.size, g.size
    if hessian.shape != (n, n):
        raise InputError("hessian", hessian.shape, f"an array of shape ({n}, {n})")
    if jacobian.shape != (m, n):
        raise InputError("jacobian", jacobian.shape, f"an array of shape ({m}, {n})")
    if isinstance(multiplier_tolerance, bool) or not (isinstance(multiplier_tolerance, (int, float))
                                                       and multiplier_tolerance > 0):
        raise InputError("multiplier_tolerance", multiplier_tolerance, "a number > 0")
    if not np.any(np.tril(hessian, -1)) or not np.any(np.triu(hessian, 1)):  # one triangle given
        hessian = hessian + hessian.T - np.diag(np.diag(hessian))
    equality = lbg == ubg
    strong_g, weak_g = _strongly_active(g, lbg, ubg, lam_g, multiplier_tolerance)
    strong_g[equality], weak_g[equality] = True, False
    strong_x, weak_x = _strongly_active(x, lbx, ubx, lam_x, multiplier_tolerance)
    active = np.vstack([jacobian[strong_g], np.eye(n)[strong_x]])
    basis = scipy.linalg.null_space(active, rcond=RANK_TOLERANCE) if active.size else np.eye(n)
    counts = {"active_constraints": int(strong_g.sum()), "active_bounds": int(strong_x.sum()),
              "weakly_active": int(weak_g.sum() + weak_x.sum()), "null_space_dimension": int(basis.shape[1])}
    if basis.shape[1] == 0:
        return SecondOrderCheck(True, float("nan"), float("nan"), 0, **counts)
    reduced = basis.T @ hessian @ basis
    eigenvalues = np.linalg.eigvalsh(0.5 * (reduced + reduced.T))
    threshold = EIGENVALUE_TOLERANCE * np.abs(eigenvalues).max()
    negative = int(np.sum(eigenvalues <= threshold))
    return SecondOrderCheck(negative == 0, float(eigenvalues[0]), float(eigenvalues[-1]), negative, **counts)
