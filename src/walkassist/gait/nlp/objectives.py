"""A design objective (:mod:`walkassist.device.objective`) as the main term of a gait NLP, in place
of paper Eq. 2 (:class:`~.terms.PositivePower`).

Notes
-----
The main term is ``J = sum_i w_i t_i / r_i / sum_i w_i``, the objective's terms ``t_i`` relative to
reference values ``r_i``, the NLP parameter ``"objective_reference"`` (one per term; the values of
the unassisted start, :func:`objective_references`), so that ``J`` is about 1 like Eq. 2 per kg and
the regularization keeps its balance. The terms on the nodes:

* positive power of joints ``S``: ``mean_k sum_{j in S} s_kj`` with the exact slacks of Eq. 2
  (:meth:`~.collocation.HalfCycleProblem.positive_power`), W; every other joint's slack enters with
  the weight :data:`FREE_SLACK_WEIGHT` (a slack without a weight is unbounded above: IPOPT's
  barrier would push it away);
* positive work: the positive power times the stride time ``T = 2 half``, J;
* peak moment of joints ``S``: the smooth maximum ``(mean_k sum_{j in S} tau_kj^p)^(1/p)`` with
  ``p = PEAK_POWER`` (exact ``max`` only in the limit; the reported value is the exact one), N m;
* a muscle term: the actuation's ``objective_term(problem, kind, muscles)`` (the muscle-driven
  body's), an :class:`~walkassist.errors.InputError` for an actuation without it.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from ...device.objective import MUSCLE_KINDS, Objective
from ...errors import InputError
from ...model import JOINT_NAMES

#: Weight (relative to a chosen joint's) of the slack of a joint no positive-power term names.
FREE_SLACK_WEIGHT = 1e-3
#: Exponent of the smooth maximum of a peak-moment term.
PEAK_POWER = 8
#: The NLP parameter of the terms' reference values.
REFERENCE_PARAMETER = "objective_reference"


def term_expressions(problem, objective: Objective) -> list:
    """Each term of ``objective`` on ``problem`` (module Notes), in its unit; creates the slacks of
    Eq. 2 when a term needs them."""
    needs_slacks = any(t.kind in ("positive_power", "positive_work") for t in objective.terms)
    slacks = None
    if needs_slacks:
        problem.positive_power()
        slacks = problem.S * problem.scale_s
    joint_rows = {name: problem.names.index(name) for name in JOINT_NAMES}
    out = []
    for i, term in enumerate(objective.terms):
        if term.kind in ("positive_power", "positive_work"):
            rows = [JOINT_NAMES.index(j) for j in term.joints]
            power = problem.trapezoid_mean(ca.sum1(slacks[rows, :]))
            out.append(power if term.kind == "positive_power" else power * 2.0 * problem.half)
        elif term.kind == "peak_moment":
            tau = problem.tau[[joint_rows[j] for j in term.joints], :]
            out.append(problem.trapezoid_mean(ca.sum1(tau ** PEAK_POWER)) ** (1.0 / PEAK_POWER))
        elif term.kind in MUSCLE_KINDS:
            hook = getattr(problem.actuation, "objective_term", None)
            if hook is None:
                raise InputError(f"objective[{i}].kind", term.kind,
                                 "a term of the muscle-driven body: predict with a model of actuation 'muscles'")
            out.append(hook(problem, term.kind, term.muscles))
    return out


def objective_main_term(problem, objective: Objective):
    """``(J, terms)``: the main term of module Notes and the terms' expressions; declares the
    parameter :data:`REFERENCE_PARAMETER`."""
    terms = term_expressions(problem, objective)
    reference = problem.parameter(REFERENCE_PARAMETER, len(terms))
    total = sum(t.weight for t in objective.terms)
    main = sum(t.weight * e / reference[i] for i, (t, e) in enumerate(zip(objective.terms, terms))) / total
    chosen = {j for t in objective.terms if t.kind in ("positive_power", "positive_work") for j in t.joints}
    free = [JOINT_NAMES.index(j) for j in JOINT_NAMES if j not in chosen]
    if problem.S is not None and free:
        free_power = problem.trapezoid_mean(ca.sum1((problem.S * problem.scale_s)[free, :]))
        main = main + FREE_SLACK_WEIGHT * free_power / problem.model.mass
    return main, ca.vertcat(*terms)


def objective_references(problem, terms, trajectory, parameters) -> np.ndarray:
    """The terms' values at ``trajectory`` (the unassisted start) with the devices' stiffness set to 0,
    for :data:`REFERENCE_PARAMETER`.

    Raises
    ------
    InputError
        Naming ``objective`` if a term is zero there (it cannot be made relative to it).
    """
    values = dict(parameters)
    values[REFERENCE_PARAMETER] = np.ones(terms.shape[0])
    if problem.D is not None:  # co-design: the design variables' stiffness
        design = np.array(trajectory.design, dtype=float)
        design[list(problem.spring_design.names).index("kappa")] = 0.0
        trajectory = replace(trajectory, design=design)
    if "springs" in values:
        numbers = np.array(values["springs"], dtype=float)
        start = 0
        for layout in problem.spring_bodies:
            names = layout.parameter_names
            numbers[start + names.index("stiffness")] = 0.0
            start += len(names)
        values["springs"] = numbers
    reference = problem.evaluate(terms, trajectory, values).ravel()
    if not np.all(reference > 0.0):
        raise InputError("objective", reference.tolist(), "terms with a positive value on the unassisted start")
    return reference
