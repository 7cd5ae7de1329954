"""Predictive gait: the periodic, symmetric walking motion that minimizes total positive joint power.

:func:`predict` is the gait of ``walkassist gait`` and of a study: the best optimum of the
normative starts (:func:`predict_best` with :data:`DEFAULT_STARTS`, the fallback start and the
restarts on a failed validation); ``predict(..., initial_guess=...)`` is one solve from one start.

Notes
-----
The optimal control problem is the half-cycle collocation problem of :mod:`.collocation` with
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
``a_m = (a_k + a_k+1) / 2`` (``H`` the body height). The terms and weights are in
:mod:`.regularization`.

Why the terms: positive-power minimization alone is degenerate (isometric moments and negative
work cost nothing), so crouched postures, ringing accelerations, impacts of several body weights
and start-dependent gaits all come out optimal. Effort and acceleration remove the free postures
and the ringing, the moment rate (Doke & Kuo 2007) bang-bang moments, the load rate impact
transients, the total-support rate (the vertical jerk of the centre of mass) a compressed weight
transfer, the between-node term the node-to-node ringing that the friction law balanced at the
nodes only, and the normative prior selects the human-like optimum among many (nearby optima
remain; :func:`predict_best` with ``restarts`` searches them). The measurements behind each term
and the weights (a sweep at 1.3 m/s against Bovi et al. 2011, so realism there is partly
calibrated) are in docs/gait.md, "Objective of prediction". With ``w_q = 0`` the method is pure
prediction. The reported objective is always the exact Eq. 2 of the final motion
(:attr:`Gait.objective`); the regularization's share of ``J`` is
``Gait.solver["regularization_share"]``.

Initialization: a dynamically consistent tracking solution of the Bovi et al. (2011) normative
joint angles at the requested speed, with the pelvis tilt and the trunk upright or free, or
without the pelvis tilt (:func:`.track.track_reference`, :data:`NORMATIVE_STARTS`), or a given gait
(continuation from a nearby speed), resampled to the mesh.
"""

from __future__ import annotations

import contextlib
from dataclasses import replace

import numpy as np

from .._workers import fork_pool
from ..errors import InputError, SolverError
from ..model import COORDINATE_NAMES, JOINT_NAMES, HumanModel
from .assisted import device_record, objective_with_device, spring_layout
from .collocation import (CollocationSettings, HalfCycleProblem, LastBuilt, Trajectory, body_key, check_flag,
                          check_integer)
from .regularization import (FOOT_FLAT_PHASE, PRIOR_OPTION_DEFAULTS, PredictSettings, check_speed,
                             regularization_terms, upright_posture)
from .result import Gait
from .track import reference_angles, track_reference, tracked_curves
from .validation import validate

#: Named initializations of :func:`predict` and their labels in ``Gait.solver["starts"]``: the
#: dynamically consistent tracking solution (:func:`.track.track_reference`) of the normative
#: (Bovi 2011) leg angles with the pelvis tilt, trunk and head upright (``"normative"``); the same
#: with the upper body free (``"normative_free_trunk"``); of the leg angles alone
#: (``"normative_free_pelvis"``).
NORMATIVE_STARTS = {"normative": "normative tracking",
                    "normative_free_trunk": "normative tracking, free trunk",
                    "normative_free_pelvis": "normative tracking, free pelvis"}
#: :func:`.track.track_reference` options of each normative start.
NORMATIVE_START_OPTIONS = {"normative": {"pelvis_tilt": True, "upright": True},
                           "normative_free_trunk": {"pelvis_tilt": True, "upright": False},
                           "normative_free_pelvis": {"pelvis_tilt": False, "upright": False}}
#: The starts :func:`predict_best` is given by the CLI, :func:`predict_speeds` and the study, and
#: the ones solved only when none of those gives a converged gait that passes :func:`validate`
#: (docs/gait.md gives the measurements).
DEFAULT_STARTS = ("normative", "normative_free_trunk")
FALLBACK_STARTS = ("normative_free_pelvis",)
#: IPOPT iteration limit of the tracking that makes a normative start: a tracking that needs more
#: is dropped as a start (measured: the one tracking that needed more, 2610 iterations with the
#: tilt at 0.8 m/s, led to an optimum with twice the free-pelvis start's positive work).
TRACKING_START_MAX_ITERATIONS = 1000
#: Mesh intervals (at most) of the tracking that makes a normative start; it is resampled to the
#: prediction's mesh. The start need not be fine: on 50 intervals its tracking cost as much as
#: the prediction itself (measured 2026-12-13).
TRACKING_START_NODES = 25
#: Largest change of a joint angle in the start of a restart (:func:`perturbed_start`), deg.
RESTART_DEGREES = 2.0
#: Restarts :func:`predict_best` solves, for the CLI, :func:`predict_speeds` and the study, when
#: the gait kept after the starts and the fallback still fails :func:`validate` (measured
#: 2026-12-14, version 0.1.0: the 1.50 m / 50 kg body at 1.6 m/s kept an optimum with +49 %
#: positive work; four restarts found one with J 32 % lower and -14 % work; a gait that passes
#: pays nothing).
FALLBACK_RESTARTS = 4
#: The speed at which a continuation starts (the paper's step-1 speed), m/s.
CONTINUATION_START_M_S = 1.3


def resample(gait: Gait, nodes: int, speed: float) -> Trajectory:
    """First half cycle of ``gait`` on ``nodes`` intervals, its forward motion rescaled to ``speed``.

    The joint motion keeps its phase; the pelvis's forward position and velocity are scaled by
    ``speed / gait.speed`` so the guess travels at the new speed with the same stride time.
    """
    half = 0.5 * gait.stride_time
    t = np.linspace(0.0, half, nodes + 1)
    cols = [np.interp(t, gait.time, gait.q[:, i]) for i in range(gait.q.shape[1])]
    q = np.column_stack(cols)
    qd = np.column_stack([np.interp(t, gait.time, gait.qd[:, i]) for i in range(gait.q.shape[1])])
    qdd = np.column_stack([np.interp(t, gait.time, gait.qdd[:, i]) for i in range(gait.q.shape[1])])
    tx = COORDINATE_NAMES.index("pelvis_tx")
    ratio = speed / gait.speed
    q[:, tx] = (q[:, tx] - q[0, tx]) * ratio
    qd[:, tx] *= ratio
    qdd[:, tx] *= ratio
    return Trajectory(q, qd, qdd, half)


def predict(model: HumanModel, speed: float, *, settings: PredictSettings | None = None,
            initial_guess: Gait | str | None = None, second_order: bool = False, restarts: int = 0,
            processes: int = 2, device=None) -> Gait:
    """Predict the gait at ``speed`` that minimizes total positive joint power (paper Eq. 2).

    By default the gait of ``walkassist gait`` and of a study: :func:`predict_best` from
    :data:`DEFAULT_STARTS`, with :data:`FALLBACK_STARTS` and :data:`FALLBACK_RESTARTS` when the
    kept gait fails :func:`~walkassist.gait.validate`. Given ``initial_guess``, one solve from
    that start.

    Parameters
    ----------
    model : HumanModel
    speed : float
        Average forward walking speed, m/s (0.7-1.8).
    settings : PredictSettings, optional
    initial_guess : Gait or str, optional
        None (the default): the best of the normative starts, as above. Otherwise one solve
        from this start: a gait (e.g. the solution at a nearby speed), or a key of
        :data:`NORMATIVE_STARTS`: ``"normative"`` starts from the dynamically consistent
        tracking solution of the normative leg angles and pelvis tilt with trunk and head
        upright, ``"normative_free_trunk"`` from that with the upper body free,
        ``"normative_free_pelvis"`` from that of the leg angles alone (tracking limited to
        :data:`TRACKING_START_MAX_ITERATIONS`).
    second_order : bool
        Also check that the solution is a strict local minimum (second-order sufficient
        conditions, :func:`walkassist.gait.optimality.second_order_check`; about 5 s at 50 nodes),
        in ``Gait.solver["second_order"]``.
    restarts : int
        Without ``initial_guess``: perturbed restarts of the best start (:func:`predict_best`,
        0-100, about one solve each); with it, 0.
    processes : int
        Without ``initial_guess``: worker processes of the starts (:func:`predict_best`, >= 1).
    device : sequence of walkassist.model.springs.Spring, optional
        Springs worn during the motion (e.g. ``walkassist.device.springs_for_design``), a
        left/right mirror-symmetric set (:func:`.assisted.spring_layout`): they enter the
        dynamics with the smooth law (width ``SMOOTH_WIDTH_M``), and Eq. 2 and the effort terms
        count the human's net joint moments (inverse dynamics minus the springs' share). Without
        ``initial_guess`` the device gait is one solve from the unassisted gait of the default
        path.

    Returns
    -------
    Gait
        One full cycle (2N + 1 frames), with ``solver`` holding IPOPT's status, iterations, time,
        the settings and the regularization share (and, without ``initial_guess``, every
        start's objective, :func:`select_best`). With a device, the gait's ``moments`` are the
        inverse dynamics of the motion (body and springs together, as for any gait:
        ``walkassist.device.assist(gait, springs)`` gives the human's share), and ``solver`` holds
        the springs (``"device"``) and Eq. 2 of the human's share with the exact law
        (``"objective_with_device_W"``, W).

    Raises
    ------
    SolverError
        If IPOPT does not converge (from no start; nothing is returned or written).
    """
    check_flag("second_order", second_order)
    if initial_guess is None:
        best = predict_best(model, speed, settings=settings, processes=processes, restarts=restarts,
                            second_order=second_order and device is None)
        if device is None:
            return best
        # With a device: one solve from the unassisted gait the default path predicts.
        initial_guess, restarts = best, 0
    if restarts != 0:
        raise InputError("restarts", restarts, "0 with an initial_guess (one solve); restarts need the default starts")
    speed, settings = _checked(model, speed, settings)
    check_flag("second_order", second_order)
    bodies, numbers = spring_layout(model, device)
    nodes = settings.collocation.nodes
    if not isinstance(initial_guess, Gait) and not (isinstance(initial_guess, str) and initial_guess in NORMATIVE_STARTS):
        raise InputError("initial_guess", initial_guess, f"a walkassist.gait.Gait or one of {sorted(NORMATIVE_STARTS)}")
    start = start_label(initial_guess)
    if not isinstance(initial_guess, Gait):
        # Starting straight from the normative angles (feet sliding, impacts) can end in a poor
        # local optimum on coarse meshes; their dynamically consistent tracking solution does not.
        initial_guess = _normative_start(model, speed, settings.collocation, initial_guess)
    guess = resample(initial_guess, nodes, speed)
    problem, objective, regularization, parameters = _prediction(model, speed, settings, bodies)
    if bodies:
        parameters["springs"] = numbers
    trajectory, info = problem.solve(objective, guess, f"gait prediction at {speed:g} m/s", parameters,
                                     second_order=second_order)
    share = problem.evaluate(regularization, trajectory, parameters).item() / info["objective_nlp"]
    info.update({
        "method": "predict",
        "initial_guess": start,
        "regularization_share": share,
        "settings": {"nodes": nodes, "effort_weight": settings.effort_weight,
                     "acceleration_weight": settings.acceleration_weight,
                     "torque_rate_weight": settings.torque_rate_weight,
                     "tracking_weight": settings.tracking_weight,
                     "load_rate_weight": settings.load_rate_weight,
                     "support_rate_weight": settings.support_rate_weight,
                     "midpoint_weight": settings.midpoint_weight,
                     "min_support_BW": settings.collocation.min_support,
                     "tolerance": settings.collocation.tolerance,
                     **{name: getattr(settings, name) for name, default in PRIOR_OPTION_DEFAULTS.items()
                        if getattr(settings, name) != default}},
    })
    gait = problem.full_cycle(trajectory, info)
    if bodies:
        gait.solver["device"] = device_record(device)
        gait.solver["objective_with_device_W"] = objective_with_device(gait, device)
    return gait


def _checked(model, speed, settings) -> tuple[float, PredictSettings]:
    """The checked speed (m/s) and settings (defaults for None) of a prediction."""
    if not isinstance(model, HumanModel):
        raise InputError("model", model, "a walkassist.HumanModel")
    speed = check_speed(speed)
    settings = settings or PredictSettings()
    if not isinstance(settings, PredictSettings):
        raise InputError("settings", settings, "a walkassist.gait.PredictSettings")
    return speed, settings


def _prediction(model: HumanModel, speed: float, settings: PredictSettings, spring_bodies=()):
    """``(problem, objective, regularization, parameter values)`` of the prediction at ``speed``
    (the problem's :attr:`~.HalfCycleProblem.speed` set to it), with springs between
    ``spring_bodies`` (their numbers the parameter ``"springs"``, not in the values returned)."""
    targets = prior_targets(model, speed, settings.collocation.nodes, settings) if settings.tracking_weight > 0 else {}
    problem, objective, regularization = _prediction_nlp(model, speed, settings, tuple(targets), tuple(spring_bodies))
    problem.speed = speed
    return problem, objective, regularization, ({"prior": np.array(list(targets.values()))} if targets else {})


#: Normative starts tracked in another process (:func:`_solve_starts`), by (body, speed,
#: collocation settings, start): the tracking's outcome (Gait or SolverError), for
#: :func:`_normative_start` in a solving worker.
_TRACKED_AHEAD: dict = {}


def _normative_start(model: HumanModel, speed: float, collocation: CollocationSettings, start: str) -> Gait:
    """The tracking solution that makes the normative start ``start``: on at most
    :data:`TRACKING_START_NODES` intervals, or, if that tracking does not converge, on the
    prediction's own mesh (measured in the coverage benchmark, 2026-12-13: at 0.8 m/s the coarse
    tracking failed for four of the nine bodies, and for three of them the one on the full mesh
    converged); each limited to :data:`TRACKING_START_MAX_ITERATIONS`. A tracking done in another
    process (:data:`_TRACKED_AHEAD`) is taken from there.

    Raises
    ------
    SolverError
        If the tracking on the prediction's mesh does not converge either.
    """
    ahead = _TRACKED_AHEAD.get((body_key(model), speed, collocation, start))
    if isinstance(ahead, SolverError):
        raise ahead
    if ahead is not None:
        return ahead
    return _track_start(model, speed, collocation, start)


def _track_start(model: HumanModel, speed: float, collocation: CollocationSettings, start: str) -> Gait:
    """The tracking of :func:`_normative_start`, always computed."""
    limit = min(collocation.max_iterations, TRACKING_START_MAX_ITERATIONS)

    def tracking(nodes: int) -> Gait:
        return track_reference(model, speed, collocation=replace(collocation, nodes=nodes, max_iterations=limit),
                               **NORMATIVE_START_OPTIONS[start])

    coarse = min(collocation.nodes, TRACKING_START_NODES)
    try:
        return tracking(coarse)
    except SolverError:
        if coarse == collocation.nodes:
            raise
        return tracking(collocation.nodes)


#: The prediction NLP last built in this process: see _prediction_nlp.
_PREDICTION_NLP = LastBuilt()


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


def _prediction_nlp(model: HumanModel, speed: float, settings: PredictSettings, prior: tuple[str, ...],
                    spring_bodies: tuple = ()):
    """``(problem, objective, regularization)`` of the prediction, built once per body, settings,
    prior coordinates and spring bodies in a process.

    Every start and every speed solves the same NLP (speed and prior curves are its
    parameters, ``"speed"`` and ``"prior"``); building it, and IPOPT's derivative functions with
    it (``nlpsol``, cached by the problem), costs 12-15 s at 50 nodes with the between-node
    term (about 4 s without), as much as a solve. Only the last NLP is kept.
    """
    def build():
        return prediction_objective(HalfCycleProblem(model, speed, settings.collocation, spring_bodies=spring_bodies),
                                    settings, prior)

    return _PREDICTION_NLP.get((body_key(model), settings, prior, spring_bodies), build)


def prediction_objective(problem: HalfCycleProblem, settings: PredictSettings, prior: tuple[str, ...]):
    """``(problem, objective, regularization)``: the objective of the module Notes on ``problem``
    (the prior's curves for the coordinates ``prior`` its parameter ``"prior"``)."""
    model = problem.model
    power = problem.positive_power() / model.mass
    regularization = regularization_terms(problem, settings)
    if settings.tracking_weight > 0:
        deviation = problem.reference_deviation(prior, "prior")
        posture = upright_posture(problem, lean=np.radians(settings.trunk_lean_deg))
        regularization = regularization + settings.tracking_weight * (deviation + posture)
    return problem, power + regularization, regularization


def continuation_plan(speeds, continuation: bool = True) -> list[tuple[float, float | None]]:
    """The order of the gait solves and the speed each continues from (None: normative starts only).

    Parameters
    ----------
    speeds : sequence of float
        Distinct walking speeds, m/s.
    continuation : bool
        False: every speed from its own normative starts (sources all None), in the same order.

    Returns
    -------
    list of (speed, source speed or None)
        In solve order (nearest :data:`CONTINUATION_START_M_S` first, ties to the lower speed);
        every source is the nearest speed earlier in the list.
    """
    def distance(a: float, b: float) -> float:
        # rounded so that ties (1.2 and 1.4 around 1.3) do not depend on binary round-off
        return round(abs(a - b), 9)

    order = sorted({float(v) for v in speeds}, key=lambda v: (distance(v, CONTINUATION_START_M_S), v))
    plan: list[tuple[float, float | None]] = []
    for v in order:
        solved = [s for s, _ in plan]
        source = min(solved, key=lambda s: (distance(s, v), s)) if solved and continuation else None
        plan.append((v, source))
    return plan


def _map_in_workers(function, jobs, processes: int) -> list:
    """``[function(*job) for job in jobs]``, in a fork Pool of ``processes`` workers when there is
    more than one of each (the Pool's context exit terminates the workers, so an interrupt stops
    at once)."""
    jobs = list(jobs)
    if processes > 1 and len(jobs) > 1:
        with fork_pool(min(processes, len(jobs))) as pool:
            # chunksize 1: one long solve per task (a computed chunk size divides by the number of
            # live workers, zero for a moment if a signal killed them all)
            return pool.starmap(function, jobs, chunksize=1)
    return [function(*job) for job in jobs]


def _tracked_or_error(model, speed, collocation, start):
    """:func:`_track_start`, returning the :class:`SolverError` of a failed tracking instead of
    raising it."""
    try:
        return _track_start(model, speed, collocation, start)
    except SolverError as error:
        return error


def _prepare_solver(model: HumanModel, speed: float, settings: PredictSettings, device=None) -> None:
    """Build the prediction's IPOPT solver (with ``device``'s springs) in this process
    (:meth:`~.HalfCycleProblem.prepare`)."""
    bodies, _ = spring_layout(model, device)
    problem, objective, _, _ = _prediction(model, speed, settings, bodies)
    problem.prepare(objective)


def _predict_tracked(model, speed, settings, start, tracked, second_order, device=None):
    """:func:`predict_or_error` from ``start`` with its normative tracking ``tracked`` (done in
    another process) put in :data:`_TRACKED_AHEAD` first; ``tracked`` None: none."""
    if tracked is not None:
        _TRACKED_AHEAD[(body_key(model), speed, settings.collocation, start)] = tracked
    return predict_or_error(model, speed, settings, start, second_order, device)


def _solve_starts(model, speed: float, settings: PredictSettings | None, starts, processes: int,
                  second_order: bool = False, device=None) -> list:
    """:func:`predict_or_error` of every start (Gait or SolverError, in start order).

    With one process or one start, one after the other in this process. Otherwise pipelined
    over the processes: a worker tracks the normative starts while this process builds the
    prediction's IPOPT solver; the solving workers, forked after that, inherit the solver, and
    each start is solved as soon as its tracking is done.

    Notes
    -----
    Building the solver (12-15 s at 50 nodes) and tracking a normative start (4-12 s) no longer
    follow one another in every solving worker; the results are those of solving each start in
    its own process (the same computations).
    """
    if processes <= 1 or len(starts) <= 1:
        return [predict_or_error(model, speed, settings, g, second_order, device) for g in starts]
    speed, settings = _checked(model, speed, settings)
    # a Gait start as it is, a normative one by its key (None is "normative")
    starts = [g if isinstance(g, Gait) else "normative" if g is None else g for g in starts]
    names = list(dict.fromkeys(g for g in starts if not isinstance(g, Gait)))
    with contextlib.ExitStack() as stack:
        tracked = {}
        if names:
            # one tracker while the solver is built here: a third process would only slow the build
            tracking = stack.enter_context(fork_pool(1))
            tracked = {n: tracking.apply_async(_tracked_or_error, (model, speed, settings.collocation, n))
                       for n in names}
        _prepare_solver(model, speed, settings, device)
        solving = stack.enter_context(fork_pool(min(processes, len(starts))))
        jobs = [solving.apply_async(_predict_tracked, (model, speed, settings, g,
                                                       None if isinstance(g, Gait) else tracked[g].get(), second_order,
                                                       device))
                for g in starts]
        return [job.get() for job in jobs]


def predict_or_error(model, speed, settings, initial_guess, second_order=False, device=None):
    """One :func:`predict` solve from ``initial_guess`` (None: ``"normative"``), with ``device``
    worn, returning the :class:`SolverError` of a failed solve instead of raising it."""
    try:
        return predict(model, speed, settings=settings, initial_guess="normative" if initial_guess is None else initial_guess,
                       second_order=second_order, device=device)
    except SolverError as error:
        return error


def perturbed_start(gait: Gait, seed: int, degrees: float = RESTART_DEGREES, harmonics: int = 3) -> Gait:
    """``gait`` with every joint angle moved by a smooth seeded curve: a start for a restart.

    Parameters
    ----------
    gait : Gait
    seed : int
        Seed of the curves' random amplitudes and phases (NumPy ``default_rng``), >= 0.
    degrees : float
        Largest change of each joint angle over the cycle, deg (> 0).
    harmonics : int
        The curves are sums of the first ``harmonics`` harmonics of the stride (>= 1).

    Returns
    -------
    Gait
        The moved motion, its velocities and accelerations moved by the curves' exact derivatives
        (the start is a smooth, kinematically consistent motion, not node-wise noise).

    Notes
    -----
    For each joint ``j``: ``d_j(t) = c_j sum_k A_jk sin(k w t + phi_jk)``, ``w = 2 pi / T``,
    ``A_jk`` standard normal, ``phi_jk`` uniform in [0, 2 pi), ``c_j`` such that
    ``max_t |d_j| = degrees``.
    """
    if not isinstance(gait, Gait):
        raise InputError("gait", gait, "a walkassist.gait.Gait")
    check_integer("seed", seed, 0)
    if isinstance(degrees, bool) or not isinstance(degrees, (int, float)) or not (0 < degrees <= 30):
        raise InputError("degrees", degrees, "a number in (0, 30] deg")
    check_integer("harmonics", harmonics, 1, 10)
    rng = np.random.default_rng(seed)
    q, qd, qdd = gait.q.copy(), gait.qd.copy(), gait.qdd.copy()
    omega = 2.0 * np.pi * np.arange(1, harmonics + 1) / gait.stride_time
    for name in JOINT_NAMES:
        amplitude, phase = rng.normal(size=harmonics), rng.uniform(0.0, 2.0 * np.pi, size=harmonics)
        angle = np.outer(gait.time, omega) + phase
        curve = np.sin(angle) @ amplitude
        scale = np.radians(degrees) / np.abs(curve).max()
        column = COORDINATE_NAMES.index(name)
        q[:, column] += scale * curve
        qd[:, column] += scale * (np.cos(angle) * omega) @ amplitude
        qdd[:, column] -= scale * (np.sin(angle) * omega**2) @ amplitude
    return Gait.from_motion(gait.model, gait.speed, gait.time, q, qd, qdd)


def predict_best(model: HumanModel, speed: float, starts=DEFAULT_STARTS, *, fallback=FALLBACK_STARTS,
                 settings: PredictSettings | None = None, processes: int = 2, restarts: int = 0,
                 fallback_restarts: int = FALLBACK_RESTARTS, second_order: bool = False, device=None) -> Gait:
    """Solve from several starts and keep the optimum with the lowest objective ``J``.

    The problem has several local optima (docs/gait.md); which one IPOPT reaches depends on the
    start. With the defaults this is :func:`predict`'s default, the gait of ``walkassist gait``
    and of a study. With ``processes > 1`` the starts run in parallel worker processes (fork),
    the solver built once, in this process, while a worker tracks the normative starts
    (:func:`_solve_starts`); the results do not depend on ``processes``.

    Parameters
    ----------
    model : HumanModel
    speed : float
        m/s (0.7-1.8).
    starts : sequence
        What :func:`predict` takes as ``initial_guess``: a :class:`Gait`, a key of
        :data:`NORMATIVE_STARTS` or None (``"normative"``); default :data:`DEFAULT_STARTS`.
    fallback : sequence
        Starts solved only if none of ``starts`` converges, or if the converged one with the
        lowest ``J`` fails :func:`~walkassist.gait.validate` (realism against Bovi et al. 2011);
        the lowest ``J`` of all is then kept. Same kinds as ``starts``; default
        :data:`FALLBACK_STARTS`, ``()`` for none.
    settings : PredictSettings, optional
    processes : int
        Worker processes (fork); 1 solves in this process.
    restarts : int
        After the starts (and any fallback), solve again from this many smooth perturbations of
        the best solution (:func:`perturbed_start`, seeds 1, 2, ...) and keep the lowest ``J`` of
        all: a local search among the neighbouring optima (docs/gait.md, "How many optima").
        0-100; each costs about one solve.
    fallback_restarts : int
        If the gait kept after the starts and the fallback fails :func:`~walkassist.gait.validate`,
        this many restarts are solved instead of ``restarts`` (the larger of the two; 0-100);
        default :data:`FALLBACK_RESTARTS`.
    second_order : bool
        Check every converged start for the second-order sufficient conditions (as
        :func:`predict`); the kept one's result is ``solver["second_order"]``, every start's
        passed/failed in ``solver["start_second_order"]``.
    device : sequence of walkassist.model.springs.Spring, optional
        Springs worn in every start's solve (as :func:`predict`'s ``device``): the best gait with
        the device on. The fallback's realism check (:func:`~walkassist.gait.validate`) judges the
        motion and its inverse-dynamics moments (body and springs together), which are what a gait
        laboratory measures on a person wearing the device.

    Returns
    -------
    Gait
        The best solution; ``solver["starts"]`` lists every solved start's NLP objective (or
        failure), ``solver["start_objectives_W_per_kg"]`` the paper Eq. 2 objective of each
        converged one.

    Raises
    ------
    SolverError
        If no start converges (the first start's error).
    """
    starts, fallback = list(starts), list(fallback)
    if not starts:
        raise InputError("starts", starts, "at least one start (a Gait, a key of NORMATIVE_STARTS or None)")
    for name, group in (("starts", starts), ("fallback", fallback)):
        for k, start in enumerate(group):
            if not (start is None or isinstance(start, Gait) or (isinstance(start, str) and start in NORMATIVE_STARTS)):
                raise InputError(f"{name}[{k}]", start,
                                 f"a walkassist.gait.Gait, None or one of {sorted(NORMATIVE_STARTS)}")
    check_integer("restarts", restarts, 0, 100)
    check_integer("fallback_restarts", fallback_restarts, 0, 100)
    check_flag("second_order", second_order)
    spring_layout(model, device)  # a bad device is an InputError before any solve
    outcomes = _solve_starts(model, speed, settings, starts, processes, second_order, device)
    labels = [start_label(g) for g in starts]
    if fallback and _needs_fallback(outcomes):
        outcomes += _solve_starts(model, speed, settings, fallback, processes, second_order, device)
        labels += [start_label(g) for g in fallback]
    best = _best_index(outcomes)
    if best is not None and fallback_restarts > restarts and _fails_validation(outcomes[best]):
        restarts = fallback_restarts
    if restarts and best is not None:
        seeds = range(1, restarts + 1)
        outcomes += _solve_starts(model, speed, settings, [perturbed_start(outcomes[best], k) for k in seeds],
                                  processes, second_order, device)
        labels += [f"restart {k} from {labels[best]}" for k in seeds]
    return select_best(outcomes, _distinct(labels))


def _distinct(labels) -> list[str]:
    """``labels`` with repeated ones numbered (two Gait starts at one speed are both
    ``"gait at 1.3 m/s"``), so that ``solver["starts"]`` keeps every start."""
    counts = {label: labels.count(label) for label in labels}
    seen: dict = {}
    out = []
    for label in labels:
        seen[label] = seen.get(label, 0) + 1
        out.append(f"{label} ({seen[label]})" if counts[label] > 1 else label)
    return out


def _needs_fallback(outcomes) -> bool:
    """No outcome converged, or the one :func:`select_best` would keep fails :func:`validate`."""
    best = _best_index(outcomes)
    return best is None or _fails_validation(outcomes[best])


def _fails_validation(gait: Gait) -> bool:
    """The gait fails :func:`validate` (a gait outside the reference's range of speed and height
    counts as passing: there is no judgement to act on)."""
    try:
        return not validate(gait).passed
    except InputError:
        return False


def _best_index(outcomes) -> int | None:
    """Index of the converged outcome with the lowest NLP objective ``J`` (the first of equals),
    None if none converged."""
    solved = [(o.solver["objective_nlp"], k) for k, o in enumerate(outcomes) if isinstance(o, Gait)]
    return min(solved)[1] if solved else None


def start_label(start: Gait | str | None) -> str:
    """How a start is named in ``solver["starts"]``: a value of :data:`NORMATIVE_STARTS` or
    ``"gait at 1.3 m/s"``."""
    if isinstance(start, Gait):
        return f"gait at {start.speed:g} m/s"
    return NORMATIVE_STARTS["normative" if start is None else start]


def select_best(outcomes, labels) -> Gait:
    """The converged outcome with the lowest NLP objective ``J`` (the first of equals).

    Parameters
    ----------
    outcomes : sequence of Gait or SolverError
        One per start, in start order.
    labels : sequence of str
        The starts' names (:func:`start_label`).

    Returns
    -------
    Gait
        The best solution, with ``solver["starts"]`` (label -> J, or ``"failed: <status>"``) and
        ``solver["start"]`` (the label of the start it came from).

    Raises
    ------
    SolverError
        If no outcome converged (the first outcome's error).
    """
    outcomes, labels = list(outcomes), list(labels)
    if len(outcomes) != len(labels) or not outcomes:
        raise InputError("labels", labels, f"one label per outcome ({len(outcomes)} outcomes, at least one)")
    index = _best_index(outcomes)
    if index is None:
        raise outcomes[0]
    best = outcomes[index]
    best.solver["starts"] = {label: (o.solver["objective_nlp"] if isinstance(o, Gait) else f"failed: {o.status}")
                             for label, o in zip(labels, outcomes)}
    best.solver["start_objectives_W_per_kg"] = {label: o.objective_per_kg for label, o in zip(labels, outcomes)
                                                if isinstance(o, Gait)}
    checked = {label: o.solver["second_order"]["passed"] for label, o in zip(labels, outcomes)
               if isinstance(o, Gait) and "second_order" in o.solver}
    if checked:
        best.solver["start_second_order"] = checked
    best.solver["start"] = labels[index]
    return best


def _best_or_error(model, speed, starts, settings, processes=1):
    """:func:`predict_best` of ``starts`` (and :data:`FALLBACK_STARTS`), by default one after the
    other in this process (they share the prediction NLP), returning the SolverError when none
    converges."""
    try:
        return predict_best(model, speed, starts, fallback=FALLBACK_STARTS, settings=settings, processes=processes,
                            fallback_restarts=FALLBACK_RESTARTS)
    except SolverError as error:
        return error


def predict_speeds(model: HumanModel, speeds, *, settings: PredictSettings | None = None, continuation: bool = False,
                   processes: int = 2, progress=None) -> dict[float, Gait]:
    """Predict gaits at several speeds, each the best optimum of several starts.

    Without continuation (the default, as in a study) every speed is solved from its two
    normative starts (:data:`DEFAULT_STARTS`), one after the other (sharing the NLP), the speeds
    in ``processes`` worker processes (with fewer speeds than processes, the starts of each speed
    in parallel instead, as :func:`predict_best`). With ``continuation=True`` the speeds are solved in the
    order of :func:`continuation_plan` (nearest 1.3 m/s first): each from the solution at the
    nearest speed already solved and from its own normative starts, keeping the best optimum
    (:func:`predict_best`). A study solves the same plan (:mod:`walkassist.study.pipeline`).

    Parameters
    ----------
    model : HumanModel
    speeds : sequence of float
        m/s, each 0.7-1.8.
    settings : PredictSettings, optional
    continuation : bool
        Also start each speed from the nearest speed already solved.
    processes : int
        Worker processes (fork); 1 solves in this process.
    progress : callable, optional
        Called as ``progress(speed, gait)`` after each speed.

    Returns
    -------
    dict of float to Gait, in the order of ``speeds``.

    Raises
    ------
    SolverError
        If no start of a speed converges (the speeds after it are not solved with continuation).
    """
    speeds = [check_speed(v) for v in speeds]
    if not speeds:
        raise InputError("speeds", speeds, "at least one speed")
    plan = continuation_plan(speeds, continuation)
    solved: dict[float, Gait] = {}
    if not continuation:
        if len(plan) >= processes:
            outcomes = _map_in_workers(_best_or_error, [(model, v, DEFAULT_STARTS, settings) for v, _ in plan],
                                       processes)
        else:  # fewer speeds than workers: the starts of each speed in parallel instead
            outcomes = [_best_or_error(model, v, DEFAULT_STARTS, settings, processes) for v, _ in plan]
        for (v, _), outcome in zip(plan, outcomes):
            if isinstance(outcome, SolverError):
                raise outcome
            solved[v] = outcome
            if progress is not None:
                progress(v, outcome)
        return {v: solved[v] for v in speeds}
    for v, source in plan:
        starts = list(DEFAULT_STARTS) if source is None else [solved[source], *DEFAULT_STARTS]
        solved[v] = predict_best(model, v, starts, fallback=FALLBACK_STARTS, settings=settings, processes=processes,
                                 fallback_restarts=FALLBACK_RESTARTS)
        if progress is not None:
            progress(v, solved[v])
    return {v: solved[v] for v in speeds}


def with_nodes(settings: PredictSettings, nodes: int) -> PredictSettings:
    """A copy of ``settings`` on another mesh."""
    return replace(settings, collocation=replace(settings.collocation, nodes=nodes))
