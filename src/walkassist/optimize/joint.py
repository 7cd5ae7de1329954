"""One step instead of two: placement, stiffness and free length optimized together on a fixed motion.

Notes
-----
The paper designs in two steps: step 1 places the spring at a fixed stiffness, step 2 then keeps
the placement and sets the stiffness and free length. This module solves the problem those steps
approximate, on the same fixed (unassisted) motion and over the co-design's variables ``d``
(:class:`walkassist.gait.nlp.collocation.SpringDesignVariables`: the springs' numbers
``theta = M d + c``, with bounds):

    min_d  f(d) = Eq. 2 of the human's net joint moments with the springs theta(d),

the gait held fixed; over several gaits (one device for all speeds) ``f`` is the mean of their
Eq. 2 (paper Eq. 5). It separates the co-design's gain over the two-step design into what a joint
design of the device gives (this problem) and what the gait's adaptation adds (the co-design,
which solves the same problem with the gait free).

Method: from each start, L-BFGS-B on the smooth law (softplus width ``SMOOTH_WIDTH_M``,
forward-difference gradients; six variables of order one), then Nelder-Mead's derivative-free
search on the exact law from the best of those ends (the exact law's kinks where a spring goes
slack); variables with equal bounds are held. The result is the start or end with the lowest exact
Eq. 2, so it is never worse than any start. A local method: more starts search
more of the box.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize

from ..device.assist import assist
from ..device.spring import SMOOTH_WIDTH_M
from ..device.variables import SpringDesignVariables, springs_at
from ..errors import InputError
from ..gait.data.result import Gait

#: Forward-difference step of the smooth objective's gradient, in design-variable units (order one).
GRADIENT_STEP = 1e-6


@dataclass
class JointDesign:
    """The jointly designed springs on a fixed motion.

    Attributes
    ----------
    design : ndarray
        The design variables ``d``.
    springs : tuple of Spring
    objective_W : float
        Eq. 2 with the springs (exact law; over several gaits their mean), W.
    baseline_W : float
        Eq. 2 of the motion without them (over several gaits their mean), W.
    start_objectives_W : list of float
        Eq. 2 at each start (exact law), W.
    evaluations : int
        Objective evaluations of the local searches.
    """

    design: np.ndarray
    springs: tuple
    objective_W: float
    baseline_W: float
    start_objectives_W: list
    evaluations: int

    @property
    def reduction_pct(self) -> float:
        """``100 (1 - objective / baseline)``, %."""
        return 100.0 * (1.0 - self.objective_W / self.baseline_W)


def joint_design(gaits, names, spring_bodies, design: SpringDesignVariables, starts,
                 width: float = SMOOTH_WIDTH_M) -> JointDesign:
    """Minimize Eq. 2 over the design variables ``d`` on fixed motions (module Notes).

    Parameters
    ----------
    gaits : Gait or sequence of Gait
        The fixed motion, or several (their mean Eq. 2 is minimized).
    names : sequence of str
        The springs' names.
    spring_bodies : sequence of (str, str)
        ``(body1, body2)`` of each spring, in the order of ``design``'s rows.
    design : SpringDesignVariables
        The springs' numbers as an affine function of ``d``, with the bounds of the search.
    starts : sequence of array_like
        Starting values of ``d`` (at least one), each within the bounds.
    width : float
        Softplus width of the smooth law of the local search, m (> 0).

    Returns
    -------
    JointDesign
    """
    gaits = [gaits] if isinstance(gaits, Gait) else list(gaits)
    if not gaits or not all(isinstance(g, Gait) for g in gaits):
        raise InputError("gaits", gaits, "a walkassist.gait.Gait or a non-empty sequence of them")
    if not isinstance(design, SpringDesignVariables):
        raise InputError("design", design, "a walkassist.gait.nlp.collocation.SpringDesignVariables")
    if not (isinstance(width, (int, float)) and np.isfinite(width) and width > 0):
        raise InputError("width", width, "a softplus width > 0, m")
    lower, upper = np.array(design.lower), np.array(design.upper)
    starts = [np.asarray(s, dtype=float) for s in starts]
    if not starts:
        raise InputError("starts", starts, "at least one start")
    for i, s in enumerate(starts):
        if s.shape != lower.shape or np.any(s < lower) or np.any(s > upper):
            raise InputError(f"starts[{i}]", s.tolist(), f"{lower.size} values within {lower.tolist()} - {upper.tolist()}")
    names, bodies = list(names), [tuple(b) for b in spring_bodies]

    def eq2(d, law_width=None) -> float:
        springs = springs_at(names, bodies, design.values(d))
        return float(np.mean([assist(g, springs, law_width).objective for g in gaits]))

    candidates = [(eq2(s), s) for s in starts]
    start_objectives = [f for f, _ in candidates]
    evaluations = 0
    # variables whose bounds coincide are held: a simplex over them would be degenerate
    free = lower < upper
    bounds = list(zip(lower[free], upper[free]))
    def full(x):
        d = starts[0].copy()
        d[free] = x
        return d

    smooth_ends = []
    for s in starts if free.any() else ():
        smooth = minimize(lambda x: eq2(full(x), width), s[free], method="L-BFGS-B", bounds=bounds,
                          options={"eps": GRADIENT_STEP, "maxiter": 500})
        evaluations += smooth.nfev
        end = np.clip(full(smooth.x), lower, upper)
        smooth_ends.append((eq2(end), end))
    candidates += smooth_ends
    if smooth_ends:
        # the exact law's optimum lies near the best smooth one's; its kinks (a spring going
        # slack) call for a derivative-free polish (Nelder-Mead: SciPy's bounded Powell left the
        # smooth optimum for a worse point on this problem)
        middle = min(smooth_ends, key=lambda c: c[0])[1]
        exact = minimize(lambda x: eq2(full(x)), middle[free], method="Nelder-Mead", bounds=bounds,
                         options={"xatol": 1e-7, "fatol": 1e-9, "maxfev": 3000, "adaptive": True})
        evaluations += exact.nfev
        end = np.clip(full(exact.x), lower, upper)
        candidates.append((eq2(end), end))
    objective, best = min(candidates, key=lambda c: c[0])
    return JointDesign(best, springs_at(names, bodies, design.values(best)), objective,
                       float(np.mean([g.objective for g in gaits])), start_objectives, evaluations)
