"""Gait and springs in one NLP: the prediction of :mod:`.predict` with the springs' numbers as
decision variables.

Notes
-----
The NLP is the prediction's (same constraints, same objective ``J`` of :mod:`.predict`, Eq. 2 and
the effort terms on the human's net joint moments, :mod:`walkassist.device.variables`), with the
numbers of the springs (points in the body frames, stiffness, free length; six per spring) an
affine function ``theta = M d + c`` of design variables ``d`` with bounds
(:class:`walkassist.device.variables.SpringDesignVariables`).
Which ``d`` mean what (u-v coordinates within a band, stiffness, free length) is the caller's
choice: the device layer knows the design space, this layer only the springs.

Every spring of the set depends on the same ``d`` (the caller builds ``M`` so that the left leg's
spring is the mirror of the right leg's), so the co-designed device stays left/right symmetric
and so does the half-cycle problem. The springs enter the dynamics with the smooth law (softplus
width ``SMOOTH_WIDTH_M``); the reported Eq. 2 with the device uses the exact law.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from ...device.assist import assist
from ...device.variables import (
    SpringDesignVariables,
    device_record,
    spring_layout,
    springs_at,
)
from ...errors import InputError
from ...model import HumanModel
from ..data.result import Gait
from ..data.speeds import distinct_speeds, gait_per_speed
from ..nlp.cache import NLPCache, body_key
from ..nlp.collocation import HalfCycleProblem
from ..nlp.coupled import CoupledProblems
from ..nlp.muscles import actuation_of
from ..nlp.objectives import REFERENCE_PARAMETER, objective_references
from .predict import check_prediction, prediction_objective, prior_targets
from .settings import PredictSettings
from .starts import resample

#: IPOPT's initial barrier parameter of a co-design (unless ``extra_ipopt`` sets ``mu_init``): it
#: starts at a converged gait, and with IPOPT's default (0.1 here) the barrier of the design
#: variables' bounds outweighed their small gradient, pushed them to the middle of their
#: bounds, where the spring went slack (no gradient) and stayed there: measured at 1.3 m/s, 30
#: nodes, Eq. 2 back to the unassisted value; with 1e-4 the co-design improved on its start.
CODESIGN_MU_INIT = 1e-4


def codesign_nlp(model: HumanModel, speed: float, settings: PredictSettings, spring_bodies,
                 design: SpringDesignVariables, cache: NLPCache):
    """``(problem, objective, regularization, parameter values)`` of the co-design at ``speed``.

    Built once per body, settings, spring bodies and design map (``M``, ``c``) into ``cache``; the
    bounds of ``design`` are those of the next solve (they are not part of the NLP's functions).
    """
    targets = prior_targets(model, speed, settings.collocation.nodes, settings) if settings.tracking_weight > 0 else {}
    prior = tuple(targets)
    bodies = tuple(tuple(b) for b in spring_bodies)

    def build():
        problem = HalfCycleProblem(model, speed, settings.collocation, spring_bodies=bodies, spring_design=design,
                                   actuation=actuation_of(model))
        return prediction_objective(problem, settings, prior)

    key = (body_key(model), model.actuation, settings, prior, bodies, design.names, design.matrix, design.offset)
    problem, objective, regularization = cache.get("codesign", key, build)
    problem.spring_design = design
    problem.speed = speed
    return problem, objective, regularization, ({"prior": np.array(list(targets.values()))} if targets else {})


def _with_mu_init(settings: PredictSettings) -> PredictSettings:
    """``settings`` with IPOPT's ``mu_init`` at :data:`CODESIGN_MU_INIT` unless it is set."""
    collocation = settings.collocation
    if "mu_init" in dict(collocation.extra_ipopt):
        return settings
    return replace(settings, collocation=replace(
        collocation, extra_ipopt={**dict(collocation.extra_ipopt), "mu_init": CODESIGN_MU_INIT}))


def _checked_design(model, start_springs, design, start_design):
    """The springs' bodies and the start's design variables, checked against ``design``."""
    if not isinstance(design, SpringDesignVariables):
        raise InputError("design", design, "a walkassist.gait.nlp.collocation.SpringDesignVariables")
    bodies, numbers = spring_layout(model, start_springs)
    start_design = np.asarray(start_design, dtype=float)
    if start_design.shape != (len(design.names),) or np.any(start_design < np.array(design.lower)) \
            or np.any(start_design > np.array(design.upper)):
        raise InputError("start_design", start_design.tolist(),
                         f"{len(design.names)} values within the design's bounds "
                         f"{list(design.lower)} - {list(design.upper)}")
    if not np.allclose(design.values(start_design), numbers, rtol=0.0, atol=1e-9):
        raise InputError("start_design", start_design.tolist(), "the design variables of start_springs (within 1e-9)")
    return bodies, start_design


def predict_codesign(model: HumanModel, speed: float, start_springs, design: SpringDesignVariables, start_design, *,
                     initial_guess: Gait, settings: PredictSettings | None = None,
                     cache: NLPCache | None = None) -> tuple[Gait, np.ndarray]:
    """The gait and the springs that together minimize the prediction's objective at ``speed``.

    Parameters
    ----------
    model : HumanModel
    speed : float
        m/s (0.7-1.8).
    start_springs : sequence of Spring
        The springs at ``start_design`` (a mirror-symmetric set,
        :func:`walkassist.device.variables.spring_layout`):
        their bodies and names are kept, their numbers must equal ``design.values(start_design)``.
    design : SpringDesignVariables
        The springs' numbers as an affine function of the design variables, with their bounds.
    start_design : array_like
        Design variables of the start, within the bounds.
    initial_guess : Gait
        The motion to start from (e.g. the gait predicted with ``start_springs`` on).
    settings : PredictSettings, optional
        IPOPT's ``mu_init`` is :data:`CODESIGN_MU_INIT` unless ``settings.collocation.extra_ipopt``
        sets it.
    cache : NLPCache, optional
        The NLPs built so far in this process (:mod:`walkassist.gait.nlp.cache`); a new one if None.

    Returns
    -------
    gait : Gait
        The co-designed motion (its ``moments`` the inverse dynamics, as :func:`.predict` with a
        device), ``solver["device"]`` the co-designed springs, ``solver["design"]`` the design
        variables by name, ``solver["objective_with_device_W"]`` Eq. 2 of the human's share with
        the exact law, W.
    design_values : ndarray
        The co-designed design variables.

    Raises
    ------
    SolverError
        If IPOPT does not converge.
    """
    speed, settings = check_prediction(model, speed, settings)
    settings = _with_mu_init(settings)
    if not isinstance(initial_guess, Gait):
        raise InputError("initial_guess", initial_guess, "a walkassist.gait.Gait")
    bodies, start_design = _checked_design(model, start_springs, design, start_design)
    problem, objective, regularization, parameters = codesign_nlp(model, speed, settings, bodies, design,
                                                                  NLPCache() if cache is None else cache)
    guess = resample(initial_guess, settings.collocation.nodes, speed, settings.collocation.stride_time_bounds)
    guess.design = start_design
    if not settings.design_objective.is_paper:
        parameters[REFERENCE_PARAMETER] = objective_references(problem, problem.design_objective_terms, guess,
                                                               parameters)
    trajectory, info = problem.solve(objective, guess, f"co-design of gait and springs at {speed:g} m/s", parameters)
    share = problem.evaluate(regularization, trajectory, parameters).item() / info["objective_nlp"]
    springs = springs_at([s.name for s in start_springs], bodies, design.values(trajectory.design))
    info.update({"method": "predict_codesign", "initial_guess": f"gait at {initial_guess.speed:g} m/s",
                 "regularization_share": share,
                 "design": dict(zip(design.names, trajectory.design.tolist())),
                 "design_start": dict(zip(design.names, start_design.tolist())),
                 "settings": {"nodes": settings.collocation.nodes, "tracking_weight": settings.tracking_weight}})
    gait = problem.full_cycle(trajectory, info)
    gait.solver["device"] = device_record(springs)
    gait.solver["objective_with_device_W"] = assist(gait, springs).objective
    return gait, trajectory.design


def shared_codesign_nlp(model: HumanModel, speeds, settings: PredictSettings, spring_bodies,
                        design: SpringDesignVariables, cache: NLPCache):
    """``(coupled problem, objective, per-speed terms, parameter values)`` of the co-design at
    ``speeds`` with one design shared by all of them (:mod:`.coupled`); the terms are each
    speed's objective and regularization, one (2 x 1) expression per speed.

    Built once per body, settings, number of speeds, spring bodies and design map into ``cache``;
    the speeds and the prior's curves are the problems' parameters.
    """
    targets = [prior_targets(model, v, settings.collocation.nodes, settings) if settings.tracking_weight > 0 else {}
               for v in speeds]
    prior = tuple(targets[0])
    bodies = tuple(tuple(b) for b in spring_bodies)

    def build():
        symbol = ca.SX.sym("design", len(design.names))
        built = [prediction_objective(HalfCycleProblem(model, v, settings.collocation, spring_bodies=bodies,
                                                       spring_design=design, design_symbol=symbol,
                                                       actuation=actuation_of(model)), settings, prior)
                 for v in speeds]
        coupled = CoupledProblems([problem for problem, _, _ in built])
        terms = [ca.vertcat(objective, regularization) for _, objective, regularization in built]
        return coupled, coupled.objective([objective for _, objective, _ in built]), terms

    key = (body_key(model), model.actuation, settings, prior, len(speeds), bodies, design.names, design.matrix,
           design.offset)
    coupled, objective, terms = cache.get("shared_codesign", key, build)
    coupled.spring_design = design
    for problem, v in zip(coupled.problems, speeds):
        problem.spring_design = design
        problem.speed = v
    parameters = [({"prior": np.array(list(t.values()))} if t else {}) for t in targets]
    return coupled, objective, terms, parameters


def predict_codesign_shared(model: HumanModel, speeds, start_springs, design: SpringDesignVariables, start_design, *,
                            initial_guesses, settings: PredictSettings | None = None,
                            cache: NLPCache | None = None) -> tuple[dict, np.ndarray]:
    """The gaits at ``speeds`` and one set of springs for all of them that together minimize the
    mean of the speeds' prediction objectives (:mod:`.coupled`); with ``settings.design_objective``
    other than Eq. 2, each speed's main term is that objective relative to its value on that
    speed's start (as :func:`predict_codesign`'s).

    Parameters
    ----------
    model : HumanModel
    speeds : sequence of float
        m/s (0.7-1.8 each), distinct.
    start_springs : sequence of Spring
        The springs at ``start_design`` (as :func:`predict_codesign`).
    design : SpringDesignVariables
        The springs' numbers as an affine function of the design variables, with their bounds.
    start_design : array_like
        Design variables of the start, within the bounds.
    initial_guesses : mapping of float to Gait
        The motion to start from at each speed (e.g. the gait predicted with ``start_springs`` on).
    settings : PredictSettings, optional
        As :func:`predict_codesign` (``mu_init`` :data:`CODESIGN_MU_INIT` unless set).
    cache : NLPCache, optional
        As :func:`predict_codesign`.

    Returns
    -------
    gaits : dict of float to Gait
        The co-designed motion per speed (``solver`` as :func:`predict_codesign`'s: ``objective_nlp``
        the speed's own ``J``, ``objective_coupled_nlp`` the coupled NLP's mean, iterations and
        time those of the coupled solve).
    design_values : ndarray
        The co-designed design variables.

    Raises
    ------
    SolverError
        If IPOPT does not converge.
    """
    speeds = distinct_speeds(speeds)
    settings = _with_mu_init(check_prediction(model, speeds[0], settings)[1])
    guesses = gait_per_speed("initial_guesses", initial_guesses, speeds)
    bodies, start_design = _checked_design(model, start_springs, design, start_design)
    coupled, objective, terms, parameters = shared_codesign_nlp(model, speeds, settings, bodies, design,
                                                                NLPCache() if cache is None else cache)
    starts = [resample(guesses[v], settings.collocation.nodes, v, settings.collocation.stride_time_bounds)
              for v in speeds]
    if not settings.design_objective.is_paper:  # each speed's terms relative to their values on its start
        for problem, start, values in zip(coupled.problems, starts, parameters):
            start.design = start_design
            values[REFERENCE_PARAMETER] = objective_references(problem, problem.design_objective_terms, start, values)
    what = "co-design of gaits and one set of springs at " + ", ".join(f"{v:g}" for v in speeds) + " m/s"
    trajectories, packed, info = coupled.solve(objective, starts, start_design, what, parameters)
    d = trajectories[0].design
    springs = springs_at([s.name for s in start_springs], bodies, design.values(d))
    gaits = {}
    for v, problem, trajectory, x, term, values in zip(speeds, coupled.problems, trajectories, packed, terms,
                                                         parameters):
        own = problem.evaluate_packed(term, x, values).ravel()
        record = dict(info, method="predict_codesign_shared", initial_guess=f"gait at {guesses[v].speed:g} m/s",
                      speeds=list(speeds), objective_nlp=float(own[0]), objective_coupled_nlp=info["objective_nlp"],
                      regularization_share=float(own[1] / own[0]),
                      design=dict(zip(design.names, d.tolist())),
                      design_start=dict(zip(design.names, start_design.tolist())),
                      settings={"nodes": settings.collocation.nodes, "tracking_weight": settings.tracking_weight})
        gait = problem.full_cycle(trajectory, record)
        gait.solver["device"] = device_record(springs)
        gait.solver["objective_with_device_W"] = assist(gait, springs).objective
        gaits[v] = gait
    return gaits, d
