"""The prediction problem: the periodic, symmetric walking motion that minimizes total positive
joint power, and one solve of it from one start (:func:`solve_prediction`).

Which starts are solved, and which optimum is kept, is the policy of :mod:`.multistart`
(:func:`walkassist.gait.predict`).

Notes
-----
The optimal control problem is the half-cycle collocation problem of :mod:`..nlp.collocation` with
the objective (all terms per unit body mass, so the weights do not depend on body size)

    J = f / m                                                   paper Eq. 2, W/kg (exact slacks)
      + w_tau mean_k sum_j (tau_kj / (0.1 m g))^2                joint moments (effort)
      + w_a   mean_k sum_j (a_kj / 50 s^-2)^2                    joint accelerations
      + w_r   mean_k sum_j ((tau_k+1,j - tau_kj) / (h m g / s))^2  joint-moment rate
      + w_F   mean_k sum_c ((F_k+1,c - F_kc) / (h 10 m g / s))^2   vertical load rate per contact point
      + w_S   mean_k ((F_k+1 - F_k) / (h 10 m g / s))^2              rate of the total vertical GRF
      + w_m   mean_k [ (R_x,k+1/2 / m g)^2 + (R_y,k+1/2 / m g)^2 + (R_z,k+1/2 / (m g H))^2 ]
                                                                  pelvis residuals between nodes
      + w_q [ mean_k sum_j (q_kj - r_j(phi_k))^2 + mean_k (theta_trunk^2 + theta_head^2) ]

with ``r_j`` the normative leg joint angles and pelvis tilt (Bovi et al. 2011, interpolated to
the speed and scaled to the height) at the node's phase ``phi_k`` of the cycle, ``theta`` the
ground angles of trunk and head (upright posture, level gaze), ``F_k`` the total vertical force
of both feet and ``R`` the three unactuated (pelvis) rows of the inverse dynamics of the
collocated spline at every interval's midpoint,
``q_m = q_k + h/2 v_k + h^2/48 (5 a_k + a_k+1)``, ``v_m = v_k + h/8 (3 a_k + a_k+1)``,
``a_m = (a_k + a_k+1) / 2`` (``H`` the body height). The terms are the objects of
:mod:`..nlp.terms`, their weights the fields of :class:`~.settings.PredictSettings`.

Why the terms: positive-power minimization alone is degenerate (isometric moments and negative
work cost nothing), so crouched postures, ringing accelerations, impacts of several body weights
and start-dependent gaits all come out optimal. Effort and acceleration remove the free postures
and the ringing, the moment rate (Doke & Kuo 2007) bang-bang moments, the load rate impact
transients, the total-support rate (the vertical jerk of the centre of mass) a compressed weight
transfer, the between-node term the node-to-node ringing that the friction law balanced at the
nodes only, and the normative prior selects the human-like optimum among many (nearby optima
remain; :func:`.multistart.predict_best` with ``restarts`` searches them). The measurements behind each term
and the weights (a sweep at 1.3 m/s against Bovi et al. 2011, so realism there is partly
calibrated) are in docs/gait.md, "Objective of prediction". With ``w_q = 0`` the method is pure
prediction. The reported objective is always the exact Eq. 2 of the final motion
(:attr:`Gait.objective`); the regularization's share of ``J`` is
``Gait.solver["regularization_share"]``.

Initialization: a dynamically consistent tracking solution of the Bovi et al. (2011) normative
joint angles at the requested speed, with the pelvis tilt and the trunk upright or free, or
without the pelvis tilt (:func:`.track.track_reference`, :data:`.starts.NORMATIVE_STARTS`), or a given gait
(continuation from a nearby speed), resampled to the mesh.
"""

from __future__ import annotations

from dataclasses import replace

import casadi as ca
import numpy as np

from ...device.assist import assist
from ...device.clutch import PhaseWindow
from ...device.variables import check_devices, device_record, spring_layout
from ...errors import InputError
from ...model import HumanModel
from ..data.result import Gait
from ..data.speeds import check_speed
from ..nlp.cache import NLPCache, body_key
from ...core.checks import check_flag
from ..nlp.actuation import JointTorques
from ..nlp.collocation import HalfCycleProblem
from ..nlp.devices import LOCK_VARIABLES
from ..nlp.muscles import actuation_of
from ..nlp.objectives import REFERENCE_PARAMETER, objective_main_term, objective_references
from ..nlp.terms import MetabolicCost, PositivePower, least_squares_parts, weights_record
from .settings import FOOT_FLAT_PHASE, OPTION_DEFAULTS, PredictSettings
from .starts import NORMATIVE_STARTS, normative_start, resample, start_label
from .track import reference_angles, tracked_curves


def solve_prediction(model: HumanModel, speed: float, initial_guess: Gait | str, *,
                     settings: PredictSettings | None = None, second_order: bool = False, device=None,
                     cache: NLPCache | None = None) -> Gait:
    """One solve of the prediction at ``speed`` from ``initial_guess``.

    Parameters
    ----------
    model : HumanModel
    speed : float
        Average forward walking speed, m/s (0.7-1.8).
    initial_guess : Gait or str
        A gait (e.g. the solution at a nearby speed), or a key of :data:`.starts.NORMATIVE_STARTS`:
        ``"normative"`` starts from the dynamically consistent tracking solution of the normative
        leg angles and pelvis tilt with trunk and head upright, ``"normative_free_trunk"`` from
        that with the upper body free, ``"normative_free_pelvis"`` from that of the leg angles
        alone (tracking limited to :data:`.starts.TRACKING_START_MAX_ITERATIONS`).
    settings : PredictSettings, optional
    second_order : bool
        Also check that the solution is a strict local minimum (second-order sufficient
        conditions, :func:`walkassist.gait.nlp.optimality.second_order_check`; about 5 s at 50
        nodes), in ``Gait.solver["second_order"]``.
    device : sequence of walkassist.device.Spring, optional
        Springs worn during the motion, a left/right mirror-symmetric set
        (:func:`walkassist.device.variables.spring_layout`): they enter the dynamics with the smooth
        law (width ``SMOOTH_WIDTH_M``), and Eq. 2 and the effort terms count the human's net joint
        moments (inverse dynamics minus the springs' share).
    cache : NLPCache, optional
        The NLPs built so far in this process (:mod:`..nlp.cache`); a new one if None.

    Returns
    -------
    Gait
        One full cycle (2N + 1 frames), with ``solver`` holding IPOPT's status, iterations, time,
        the settings and the regularization share. With a device, the gait's ``moments`` are the
        inverse dynamics of the motion (body and springs together, as for any gait:
        ``walkassist.device.assist(gait, springs)`` gives the human's share), and ``solver`` holds
        the springs (``"device"``) and Eq. 2 of the human's share with the exact law
        (``"objective_with_device_W"``, W).

    Raises
    ------
    SolverError
        If IPOPT does not converge (nothing is returned or written).
    """
    speed, settings = check_prediction(model, speed, settings)
    check_flag("second_order", second_order)
    cache = NLPCache() if cache is None else cache
    device = check_devices(model, device)
    if not isinstance(initial_guess, Gait) and not (isinstance(initial_guess, str) and initial_guess in NORMATIVE_STARTS):
        raise InputError("initial_guess", initial_guess, f"a walkassist.gait.Gait or one of {sorted(NORMATIVE_STARTS)}")
    start = start_label(initial_guess)
    if not isinstance(initial_guess, Gait):
        if all(getattr(d, "resolved", True) for d in device):
            spring_layout(model, device)  # an asymmetric device is an InputError before any solve
        initial_guess = normative_start(model, speed, settings.collocation, initial_guess, cache)
    worn = tuple(d.on(initial_guess) for d in device)
    bodies, numbers = spring_layout(model, worn)
    guess = resample(initial_guess, settings.collocation.nodes, speed, settings.collocation.stride_time_bounds)
    problem, objective, regularization_value, parameters = prediction(model, speed, settings, cache, bodies)
    rounds = []
    if not settings.design_objective.is_paper:
        if bodies:
            parameters["springs"] = numbers
        parameters[REFERENCE_PARAMETER] = objective_references(problem, problem.design_objective_terms, guess,
                                                               parameters)
    while True:
        if bodies:
            parameters["springs"] = numbers
        trajectory, info = problem.solve(objective, guess, f"gait prediction at {speed:g} m/s", parameters,
                                         second_order=second_order)
        gait = problem.full_cycle(trajectory, info)
        worn = _worn(worn, numbers, trajectory)
        if not any(_timed(d) for d in device):
            break
        # A clutch timed by the gait's events (or a joint angle): its window from the solution, until they agree.
        timed = tuple(d.on(gait) for d in device)
        moved = max(_window_change(a, b) for a, b in zip(worn, timed))
        rounds.append(moved)
        if moved <= CLUTCH_WINDOW_TOLERANCE or len(rounds) > CLUTCH_ROUNDS:
            break
        worn = timed
        _, numbers = spring_layout(model, worn)
        guess = trajectory
    share = problem.evaluate(regularization_value, trajectory, parameters).item() / info["objective_nlp"]
    info.update({"method": "predict", "initial_guess": start, "regularization_share": share,
                 "settings": settings_record(settings, model.actuation),
                 "actuation": problem.actuation.record(problem, trajectory)})
    gait = problem.full_cycle(trajectory, info)
    if rounds:
        gait.solver["clutch_window_changes"] = rounds
    if bodies:
        gait.solver["device"] = device_record(worn)
        gait.solver["objective_with_device_W"] = assist(gait, worn).objective
    return gait


#: Largest change of a clutch's window (phase of engagement or release, fraction of the cycle)
#: between the solution's gait events and the window it was solved with, at which a prediction
#: with an event-timed clutch stops re-solving (a tenth of a node interval at 50 intervals).
CLUTCH_WINDOW_TOLERANCE = 1e-3
#: Re-solves of a prediction with an event-timed clutch at most (it then keeps the last solution and
#: records every change of the window in ``Gait.solver["clutch_window_changes"]``).
CLUTCH_ROUNDS = 4


def _timed(device) -> bool:
    """Whether a device's clutch is timed by the motion (gait events or a joint angle)."""
    clutch = getattr(device, "clutch", None)
    return clutch is not None and not isinstance(clutch, PhaseWindow)


def _window_change(a, b) -> float:
    """Largest distance on the cycle between the engagement and release phases of two worn devices'
    clutches (0 without a clutch), fraction of the cycle."""
    if getattr(a, "clutch", None) is None:
        return 0.0
    change = np.abs(np.array([a.clutch.engage, a.clutch.release]) - np.array([b.clutch.engage, b.clutch.release]))
    return float(np.max(np.minimum(change, 1.0 - change)))


def _worn(devices, numbers, trajectory) -> tuple:
    """The devices as solved: their numbers with every clutched device's lock from the solution."""
    locks = iter(np.ravel(trajectory.extra.get(LOCK_VARIABLES, [])))
    worn, start = [], 0
    for d in devices:
        values = np.array(numbers[start:start + len(d.parameters)], dtype=float)
        index = d.layout.lock_index
        if index is not None:
            values[index] = next(locks)
        worn.append(d.with_numbers(values))
        start += len(values)
    return tuple(worn)


def settings_record(settings: PredictSettings, actuation: str = "torques") -> dict:
    """The settings of a prediction as ``Gait.solver["settings"]`` records them: the mesh, the
    objective, every term's weight, the support bound, the tolerance, the prior's options that
    are not default and a design objective other than Eq. 2."""
    record = {"nodes": settings.collocation.nodes, "objective": settings.objective,
              **weights_record(settings.terms(actuation=actuation)),
              "min_support_BW": settings.collocation.min_support, "tolerance": settings.collocation.tolerance,
              **{name: getattr(settings, name) for name, default in OPTION_DEFAULTS.items()
                 if getattr(settings, name) != default}}
    if not settings.design_objective.is_paper:
        record["design_objective"] = settings.design_objective.records()
    return record


def check_prediction(model, speed, settings) -> tuple[float, PredictSettings]:
    """The checked speed (m/s) and settings (defaults for None) of a prediction."""
    if not isinstance(model, HumanModel):
        raise InputError("model", model, "a walkassist.HumanModel")
    speed = check_speed(speed)
    settings = settings or PredictSettings()
    if not isinstance(settings, PredictSettings):
        raise InputError("settings", settings, "a walkassist.gait.PredictSettings")
    if settings.objective == "metabolic" and model.muscles is None:
        raise InputError("settings.objective", settings.objective,
                         "'eq2' for a torque-driven body ('metabolic' needs HumanModel(actuation='muscles'))")
    return speed, settings


def prediction(model: HumanModel, speed: float, settings: PredictSettings, cache: NLPCache, spring_bodies=()):
    """``(problem, objective, regularization, parameter values)`` of the prediction at ``speed``
    (the problem's :attr:`~..nlp.collocation.HalfCycleProblem.speed` set to it), with springs
    between ``spring_bodies`` (their numbers the parameter ``"springs"``, not in the values
    returned), from ``cache`` or built into it."""
    targets = prior_targets(model, speed, settings.collocation.nodes, settings) if settings.tracking_weight > 0 else {}
    problem, objective, regularization_value = prediction_nlp(model, speed, settings, tuple(targets), cache,
                                                              tuple(spring_bodies))
    problem.speed = speed
    return problem, objective, regularization_value, ({"prior": np.array(list(targets.values()))} if targets else {})


def prior_targets(model: HumanModel, speed: float, nodes: int,
                  settings: PredictSettings | None = None) -> dict[str, np.ndarray]:
    """The normative-kinematics prior at ``speed``: coordinate name -> target angle at the
    half-cycle nodes, rad (leg angles and pelvis tilt of Bovi et al. 2011; with ``settings``,
    its pelvis offset and ankle zero)."""
    data = reference_angles(model, speed)
    if settings is not None and settings.prior_ankle_zero == "foot_flat":
        angles = data.angles
        foot = angles["pelvis_tilt"] + angles["hip_flexion_r"] + angles["knee_angle_r"] + angles["ankle_angle_r"]
        flat = (data.phase >= FOOT_FLAT_PHASE[0]) & (data.phase <= FOOT_FLAT_PHASE[1])
        data = replace(data, angles={**angles, "ankle_angle_r": angles["ankle_angle_r"] - np.mean(foot[flat])})
    targets = tracked_curves(data, nodes)
    if settings is not None and settings.prior_pelvis_offset_deg:
        offset = np.radians(settings.prior_pelvis_offset_deg)
        targets["pelvis_tilt"] = targets["pelvis_tilt"] + offset
        for name in ("hip_flexion_r", "hip_flexion_l"):
            targets[name] = targets[name] - offset
    return targets


def prediction_nlp(model: HumanModel, speed: float, settings: PredictSettings, prior: tuple[str, ...],
                   cache: NLPCache, spring_bodies: tuple = ()):
    """``(problem, objective, regularization)`` of the prediction, built once per body, settings,
    prior coordinates and spring bodies into ``cache``.

    Every start and every speed solves the same NLP (speed and prior curves are its
    parameters, ``"speed"`` and ``"prior"``); building it, and IPOPT's derivative functions with
    it (``nlpsol``, kept by the problem), costs 12-15 s at 50 nodes with the between-node
    term (about 4 s without), as much as a solve. Only the last prediction NLP is kept.
    """
    actuation = actuation_of(model)

    def build():
        problem = HalfCycleProblem(model, speed, settings.collocation, spring_bodies=spring_bodies, actuation=actuation)
        return prediction_objective(problem, settings, prior)

    key = (body_key(model), (actuation or JointTorques()).key(), settings, prior, spring_bodies)
    return cache.get("prediction", key, build)


def prediction_objective(problem: HalfCycleProblem, settings: PredictSettings, prior: tuple[str, ...]):
    """``(problem, objective, regularization)``: the objective of the module Notes on ``problem``,
    Eq. 2 (:class:`~..nlp.terms.PositivePower`) plus ``settings``' terms (the prior's curves for the
    coordinates ``prior`` its parameter ``"prior"``), posed as a least-squares objective
    (:meth:`~..nlp.collocation.CollocationNLP.least_squares_objective`): the main term and the
    prior exact, the other terms as weighted residuals, solved Gauss-Newton first. The main term is
    Eq. 2, the metabolic cost with ``settings.objective="metabolic"``, or
    ``settings.design_objective``'s (:mod:`..nlp.objectives`, whose terms are then
    ``problem.design_objective_terms``) when that is not Eq. 2."""
    if not settings.design_objective.is_paper:
        main, problem.design_objective_terms = objective_main_term(problem, settings.design_objective)
    else:
        main = (MetabolicCost(settings.metabolic_exponent) if settings.objective == "metabolic"
                else PositivePower()).expression(problem)
    quadratic, residuals = least_squares_parts(problem, settings.terms(prior, problem.actuation.name))
    objective = problem.least_squares_objective(main + quadratic, residuals)
    return problem, objective, quadratic + ca.sumsqr(residuals)


def prepare_solver(model: HumanModel, speed: float, settings: PredictSettings, cache: NLPCache, device=None) -> None:
    """Build the prediction's IPOPT solver (with ``device``'s springs) into ``cache``
    (:meth:`~..nlp.collocation.HalfCycleProblem.prepare`)."""
    bodies = tuple(d.layout for d in check_devices(model, device))
    problem, objective, _, _ = prediction(model, speed, settings, cache, bodies)
    problem.prepare(objective)


def with_nodes(settings: PredictSettings, nodes: int) -> PredictSettings:
    """A copy of ``settings`` on another mesh."""
    return replace(settings, collocation=replace(settings.collocation, nodes=nodes))
