"""The policy of a gait prediction: which starts are solved, in which processes, and which
optimum is kept (:func:`predict`, the gait of ``walkassist gait`` and of a study).

The problem has several local optima (docs/gait.md), and which one IPOPT reaches depends on the
start. :func:`predict_best` solves the body's default starts (and its fallback starts, and
perturbed restarts, when the kept gait fails the motion validation) and keeps the lowest objective;
:func:`predict_optima` solves the same starts and returns every distinct optimum they reached
(:class:`Optima`); :func:`predict_speeds` does the former at several speeds. Every solve of one run shares one
:class:`~..nlp.cache.NLPCache`: the solver is built once, in this process, and worker processes
forked after that inherit it.
"""

from __future__ import annotations

import contextlib
import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...core.atomic import atomic_write_text
from ...core.workers import call_with_context, fork_pool, map_in_workers
from ...device.variables import check_devices, spring_layout
from ...errors import InputError, SolverError
from ...model import HumanModel
from ..data.result import Gait
from ..data.speeds import check_speed
from ..data.validation import validate
from ..nlp.cache import NLPCache
from ...core.checks import check_flag, check_integer, finite_number
from .predict import check_prediction, prepare_solver, solve_prediction
from .settings import PredictSettings
from .starts import (
    NAMED_STARTS,
    TORQUE_START,
    default_starts,
    fallback_starts,
    normative_start,
    perturbed_start,
    start_label,
    prepare_normative_starts,
)

#: Restarts :func:`predict_best` solves, for the CLI, :func:`predict_speeds` and the study, when
#: the gait kept after the starts and the fallback still fails :func:`validate` (measured
#: 2026-12-14, version 0.1.0: the 1.50 m / 50 kg body at 1.6 m/s kept an optimum with +49 %
#: positive work; four restarts found one with J 32 % lower and -14 % work; a gait that passes
#: pays nothing).
FALLBACK_RESTARTS = 4
#: The speed at which a continuation starts (the paper's step-1 speed), m/s.
CONTINUATION_START_M_S = 1.3
#: Default J margin of :func:`predict_optima` and of the study's ``[gait] optima_margin_pct``, % of
#: the best ``J``: the neighbouring optima of docs/gait.md ("How many optima") lie within 2 % of
#: each other in ``J`` while their Eq. 2 differs by up to 6 %.
DEFAULT_OPTIMA_MARGIN_PCT = 2.0
#: Two converged solutions are the same optimum when their NLP objectives differ by at most this
#: relative amount *and* their angles by at most :data:`SAME_OPTIMUM_ANGLE_RMS_DEG`.
SAME_OPTIMUM_J_RELATIVE = 1e-6
#: RMS difference of the angles (pelvis tilt and every joint, over the cycle at equal phase), deg.
SAME_OPTIMUM_ANGLE_RMS_DEG = 0.1
#: The file :meth:`Optima.save` writes beside the best gait, and the folder of the other optima.
OPTIMA_FILE = "optima.json"
OPTIMA_FOLDER = "optima"
#: The rule of :func:`same_optimum`, as the outputs state it.
DISTINCT_RULE = (f"two converged solutions are the same optimum when their NLP objectives J differ by at most a "
                 f"relative {SAME_OPTIMUM_J_RELATIVE:g} and their angles (pelvis tilt and joints) by at most "
                 f"{SAME_OPTIMUM_ANGLE_RMS_DEG:g} deg RMS over the cycle at equal phase; otherwise distinct")



def predict(model: HumanModel, speed: float, *, settings: PredictSettings | None = None,
            initial_guess: Gait | str | None = None, second_order: bool = False, restarts: int = 0,
            processes: int = 2, device=None, cache: NLPCache | None = None) -> Gait:
    """Predict the gait at ``speed`` that minimizes total positive joint power (paper Eq. 2).

    By default the gait of ``walkassist gait`` and of a study: :func:`predict_best` from the
    body's default starts (:func:`~.starts.default_starts`), with its fallback starts and
    :data:`FALLBACK_RESTARTS` when the kept gait fails :func:`~walkassist.gait.validate`. Given
    ``initial_guess``, one solve from that start (:func:`.predict.solve_prediction`).

    Parameters
    ----------
    model : HumanModel
    speed : float
        Average forward walking speed, m/s (0.7-1.8).
    settings : PredictSettings, optional
    initial_guess : Gait or str, optional
        None (the default): the best of the default starts, as above. Otherwise one solve
        from this start: a gait (e.g. the solution at a nearby speed), or a key of
        :data:`~.starts.NAMED_STARTS`: ``"normative"`` starts from the dynamically consistent
        tracking solution of the normative leg angles and pelvis tilt with trunk and head
        upright, ``"normative_free_trunk"`` from that with the upper body free,
        ``"normative_free_pelvis"`` from that of the leg angles alone (tracking limited to
        :data:`~.starts.TRACKING_START_MAX_ITERATIONS`), ``"torque_prediction"`` from the gait
        the body's torque-driven twin predicts (:func:`torque_start`).
    second_order : bool
        Also check that the solution is a strict local minimum (second-order sufficient
        conditions, :func:`walkassist.gait.nlp.optimality.second_order_check`; about 5 s at 50 nodes),
        in ``Gait.solver["second_order"]``.
    restarts : int
        Without ``initial_guess``: perturbed restarts of the best start (:func:`predict_best`,
        0-100, about one solve each); with it, 0.
    processes : int
        Without ``initial_guess``: worker processes of the starts (:func:`predict_best`, >= 1).
    device : sequence of walkassist.device.spring.Spring, optional
        Springs worn during the motion (e.g. ``walkassist.device.springs_for_design``), a
        left/right mirror-symmetric set (:func:`walkassist.device.variables.spring_layout`): they enter the
        dynamics with the smooth law (width ``SMOOTH_WIDTH_M``), and Eq. 2 and the effort terms
        count the human's net joint moments (inverse dynamics minus the springs' share). Without
        ``initial_guess`` the device gait is one solve from the unassisted gait of the default
        path.
    cache : NLPCache, optional
        The NLPs built so far in this process (:mod:`..nlp.cache`), shared by every solve of the
        call; a new one if None. Give one cache to several calls to build each NLP once.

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
    cache = NLPCache() if cache is None else cache
    if initial_guess is None:
        best = predict_best(model, speed, settings=settings, processes=processes, restarts=restarts,
                            second_order=second_order and device is None, cache=cache)
        if device is None:
            return best
        # With a device: one solve from the unassisted gait the default path predicts.
        initial_guess, restarts = best, 0
    if restarts != 0:
        raise InputError("restarts", restarts, "0 with an initial_guess (one solve); restarts need the default starts")
    return _solve_from(model, speed, settings, initial_guess, second_order, device, cache)


def _solve_from(model, speed, settings, start, second_order, device, cache) -> Gait:
    """:func:`.predict.solve_prediction` from ``start``, the torque-driven start
    (:data:`~.starts.TORQUE_START`) made first by :func:`torque_start`."""
    if not (isinstance(start, str) and start == TORQUE_START):
        return solve_prediction(model, speed, start, settings=settings, second_order=second_order, device=device,
                                cache=cache)
    gait = solve_prediction(model, speed, torque_start(model, speed, settings, cache), settings=settings,
                            second_order=second_order, device=device, cache=cache)
    gait.solver["initial_guess"] = NAMED_STARTS[TORQUE_START]
    return gait


def torque_start(model: HumanModel, speed: float, settings: PredictSettings | None, cache: NLPCache) -> Gait:
    """The start :data:`~.starts.TORQUE_START`: the gait the torque-driven twin of ``model``
    (:meth:`~walkassist.model.HumanModel.with_actuation`) predicts at ``speed`` by default
    (:func:`predict_best` with its defaults, in this process: ``walkassist gait`` on that body),
    with the torque-driven defaults of :class:`PredictSettings` on ``settings``' collocation. Its
    NLPs are kept in a cache of their own inside ``cache``, so that they do not replace the
    muscle-driven prediction's.

    Notes
    -----
    With the twin's fallback and restarts (run when its gait fails the validation): at 1.5 m/s
    (2026-12-24) the twin's gait after them led the muscle-driven prediction to an optimum that
    passes the validation (J 3.893), the twin's first gait to one that fails it (J 4.220).

    Raises
    ------
    SolverError
        If no start of the torque-driven prediction converges.
    """
    speed, settings = check_prediction(model, speed, settings)
    twin = model.with_actuation("torques")
    return predict_best(twin, speed, settings=PredictSettings(collocation=settings.collocation), processes=1,
                        cache=cache.get("torque start", None, NLPCache))


def predict_or_error(model, speed, settings, initial_guess, second_order=False, device=None,
                     cache: NLPCache | None = None):
    """One solve (:func:`.predict.solve_prediction`) from ``initial_guess`` (None: ``"normative"``;
    :data:`~.starts.TORQUE_START`: from :func:`torque_start`), with ``device`` worn, returning the
    :class:`SolverError` of a failed solve instead of raising it."""
    try:
        return _solve_from(model, speed, settings, "normative" if initial_guess is None else initial_guess,
                           second_order, device, NLPCache() if cache is None else cache)
    except SolverError as error:
        return error


def _make_start(cache: NLPCache, model, speed, settings, start):
    """In a worker: the initial guess a named ``start`` is made from (its normative tracking, or
    :func:`torque_start`'s gait) on the solvers of the worker's inherited ``cache``, or the
    :class:`SolverError` of a failed solve."""
    try:
        if start == TORQUE_START:
            return torque_start(model, speed, settings, cache)
        return normative_start(model, speed, settings.collocation, start, cache)
    except SolverError as error:
        return error


def _solve_made_start(cache: NLPCache, model, speed, settings, start, made, second_order, device=None):
    """In a worker: the prediction from ``made``, the initial guess of ``start`` (a Gait start
    itself, a named one's :func:`_make_start`), labelled as :func:`predict_or_error` labels the
    solve from ``start``; a SolverError (of ``made`` or of this solve) is returned."""
    if isinstance(made, SolverError):
        return made
    try:
        gait = solve_prediction(model, speed, made, settings=settings, second_order=second_order, device=device,
                                cache=cache)
    except SolverError as error:
        return error
    gait.solver["initial_guess"] = start_label(start)
    return gait


def _solve_starts(model, speed: float, settings: PredictSettings | None, starts, processes: int,
                  second_order: bool = False, device=None, cache: NLPCache | None = None) -> list:
    """:func:`predict_or_error` of every start (Gait or SolverError, in start order).

    With one process or one start, one after the other in this process. Otherwise in two stages
    of worker processes, each at most ``processes`` at a time: this process builds into ``cache``
    the coarse tracking solvers of the normative starts and forks the workers that make the named
    starts (:func:`_make_start`: the trackings, a muscle-driven body's torque-driven start); while
    they run, it builds the prediction's solver (about 1 s at 50 nodes) and forks the workers of
    the predictions, which inherit it; each start's prediction is handed to them as soon as its
    initial guess is made (a Gait start at once).

    Notes
    -----
    The results are those of solving each start in this process (the same computations on the
    same solvers). Building the prediction while the trackings run uses the core that building
    before them left idle (measured 2026-12-24, docs/solver.md).
    """
    cache = NLPCache() if cache is None else cache
    if processes <= 1 or len(starts) <= 1:
        return [predict_or_error(model, speed, settings, g, second_order, device, cache) for g in starts]
    speed, settings = check_prediction(model, speed, settings)
    # a Gait start as it is, a normative one by its key (None is "normative")
    starts = [g if isinstance(g, Gait) else "normative" if g is None else g for g in starts]
    named = [k for k, g in enumerate(starts) if not isinstance(g, Gait)]
    prepare_normative_starts(model, speed, settings.collocation, starts, cache)
    with contextlib.ExitStack() as pools:
        made = iter(())
        if named:
            makers = pools.enter_context(fork_pool(min(processes, len(named)), cache))
            made = makers.imap_unordered(_made_start_job, [(k, model, speed, settings, starts[k]) for k in named])
        prepare_solver(model, speed, settings, cache, device)
        solvers = pools.enter_context(fork_pool(min(processes, len(starts)), cache))

        def solve(k, initial_guess):
            return solvers.apply_async(call_with_context, (_solve_made_start, model, speed, settings, starts[k],
                                                           initial_guess, second_order, device))

        results = {k: solve(k, g) for k, g in enumerate(starts) if isinstance(g, Gait)}
        for k, initial_guess in made:
            results[k] = solve(k, initial_guess)
        return [results[k].get() for k in range(len(starts))]


def _made_start_job(job: tuple):
    """A task of the start makers' pool, ``job = (k, *arguments)``: ``(k, _make_start(context,
    *arguments))``."""
    k, *arguments = job
    return k, call_with_context(_make_start, *arguments)


def predict_best(model: HumanModel, speed: float, starts=None, *, fallback=None,
                 settings: PredictSettings | None = None, processes: int = 2, restarts: int = 0,
                 fallback_restarts: int = FALLBACK_RESTARTS, second_order: bool = False, device=None,
                 cache: NLPCache | None = None) -> Gait:
    """Solve from several starts and keep the optimum with the lowest objective ``J``.

    The problem has several local optima (docs/gait.md); which one IPOPT reaches depends on the
    start. With the defaults this is :func:`predict`'s default, the gait of ``walkassist gait``
    and of a study. With ``processes > 1`` the starts run in parallel worker processes (fork),
    the solver built once, in this process, while a worker tracks the normative starts
    (:func:`_solve_starts`); the results do not depend on ``processes``. Every solve shares
    ``cache`` (a new :class:`~..nlp.cache.NLPCache` if None).

    Parameters
    ----------
    model : HumanModel
    speed : float
        m/s (0.7-1.8).
    starts : sequence, optional
        What :func:`predict` takes as ``initial_guess``: a :class:`Gait`, a key of
        :data:`~.starts.NAMED_STARTS` or None (``"normative"``); default (None) the body's,
        :func:`~.starts.default_starts` (:data:`~.starts.DEFAULT_STARTS` for a torque-driven body,
        :data:`~.starts.MUSCLE_DEFAULT_STARTS` for a muscle-driven one).
    fallback : sequence, optional
        Starts solved only if none of ``starts`` converges, or if the converged one with the
        lowest ``J`` fails :func:`~walkassist.gait.validate` (realism against Bovi et al. 2011);
        the lowest ``J`` of all is then kept. Same kinds as ``starts``; default (None) the body's,
        :func:`~.starts.fallback_starts`; ``()`` for none.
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
    device : sequence of walkassist.device.spring.Spring, optional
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
    return select_best(*_solve_every_start(model, speed, starts, fallback, settings, processes, restarts,
                                           fallback_restarts, second_order, device, cache))


def predict_optima(model: HumanModel, speed: float, starts=None, *, margin_pct: float | None = None,
                   fallback=None, settings: PredictSettings | None = None, processes: int = 2,
                   restarts: int = 0, fallback_restarts: int = FALLBACK_RESTARTS, second_order: bool = False,
                   device=None, cache: NLPCache | None = None) -> "Optima":
    """Every distinct optimum that :func:`predict_best` reaches from its starts (and fallback, and restarts).

    The same solves as :func:`predict_best` with the same arguments (nothing is solved twice), and
    ``predict_optima(...).best`` is the gait :func:`predict_best` returns; the other optima are
    those the starts reached too (:func:`select_optima`).

    Parameters
    ----------
    model, speed, starts, fallback, settings, processes, restarts, fallback_restarts, second_order, device, cache
        As :func:`predict_best`.
    margin_pct : float, optional
        Keep only the optima whose NLP objective lies within this many % of the best's
        (0-100; 0 keeps only the best); None (the default): every distinct optimum.

    Returns
    -------
    Optima
        The best first, then the other distinct optima that pass :func:`~walkassist.gait.validate`, in
        increasing ``J``; the converged solutions left out and why in ``dropped``.

    Raises
    ------
    SolverError
        If no start converges (the first start's error).
    """
    if margin_pct is not None:
        finite_number("margin_pct", margin_pct, 0.0, 100.0, "a number in 0-100 (% of the best J) or None")
    return select_optima(*_solve_every_start(model, speed, starts, fallback, settings, processes, restarts,
                                             fallback_restarts, second_order, device, cache), margin_pct=margin_pct)


def _solve_every_start(model, speed, starts, fallback, settings, processes, restarts, fallback_restarts, second_order,
                       device, cache) -> tuple[list, list[str]]:
    """The solves of :func:`predict_best`: ``(outcomes, labels)``, one Gait or SolverError and one
    distinct label per start, in the order solved (the starts, any fallback, any restarts)."""
    check_prediction(model, speed, settings)  # a bad model, speed or settings is an InputError before any solve
    starts = list(default_starts(model) if starts is None else starts)
    fallback = list(fallback_starts(model) if fallback is None else fallback)
    if not starts:
        raise InputError("starts", starts, "at least one start (a Gait, a key of NAMED_STARTS or None)")
    for name, group in (("starts", starts), ("fallback", fallback)):
        for k, start in enumerate(group):
            if not (start is None or isinstance(start, Gait) or (isinstance(start, str) and start in NAMED_STARTS)):
                raise InputError(f"{name}[{k}]", start,
                                 f"a walkassist.gait.Gait, None or one of {sorted(NAMED_STARTS)}")
    check_integer("restarts", restarts, 0, 100)
    check_integer("fallback_restarts", fallback_restarts, 0, 100)
    check_flag("second_order", second_order)
    device = check_devices(model, device)  # a bad device is an InputError before any solve
    if all(getattr(d, "resolved", True) for d in device):
        spring_layout(model, device)
    cache = NLPCache() if cache is None else cache
    outcomes = _solve_starts(model, speed, settings, starts, processes, second_order, device, cache)
    labels = [start_label(g) for g in starts]
    if fallback and _needs_fallback(outcomes):
        outcomes += _solve_starts(model, speed, settings, fallback, processes, second_order, device, cache)
        labels += [start_label(g) for g in fallback]
    best = _best_index(outcomes)
    if best is not None and fallback_restarts > restarts and _fails_validation(outcomes[best]):
        restarts = fallback_restarts
    if restarts and best is not None:
        seeds = range(1, restarts + 1)
        outcomes += _solve_starts(model, speed, settings, [perturbed_start(outcomes[best], k) for k in seeds],
                                  processes, second_order, device, cache)
        labels += [f"restart {k} from {labels[best]}" for k in seeds]
    return outcomes, _distinct(labels)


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


@dataclass(frozen=True)
class Optimum:
    """One distinct optimum of a gait prediction (:func:`select_optima`).

    Attributes
    ----------
    gait : Gait
        The solution (of the first start that reached it); ``solver["start"]`` is that start's label.
    reached_from : tuple of str
        The labels of every start that reached this optimum, its own first.
    objective_gap_pct : float
        ``100 (J - J_best) / |J_best|``, % (0 for the best).
    validation_passed : bool
        Whether the gait passes :func:`~walkassist.gait.validate` (a gait outside the reference's
        range of speed and height counts as passing). Only the best may fail it.
    """

    gait: Gait
    reached_from: tuple
    objective_gap_pct: float
    validation_passed: bool

    @property
    def start(self) -> str:
        """The label of the start whose solution :attr:`gait` is."""
        return self.reached_from[0]

    @property
    def objective_nlp(self) -> float:
        """The NLP objective ``J`` (Eq. 2 per kg plus the regularization)."""
        return float(self.gait.solver["objective_nlp"])

    def as_record(self) -> dict:
        """JSON-ready: the start, every start that reached it, ``J``, its gap, Eq. 2 and validation."""
        return {"start": self.start, "reached_from": list(self.reached_from), "objective_nlp": self.objective_nlp,
                "objective_gap_pct": self.objective_gap_pct, "objective_W": self.gait.objective,
                "objective_W_per_kg": self.gait.objective_per_kg, "validation_passed": self.validation_passed}


@dataclass(frozen=True)
class Optima:
    """The distinct optima of one speed's starts (:func:`predict_optima`).

    Attributes
    ----------
    optima : tuple of Optimum
        The best (the gait :func:`predict_best` keeps, whatever its validation) first, then the
        other distinct optima that pass the validation, in increasing ``J`` (ties in start order).
    dropped : dict of str to str
        Every solved start whose solution is not in ``optima`` under its own label -> why:
        ``"failed: <IPOPT status>"``, ``"fails validation"``, ``"J +x % above the best"`` (beyond the
        margin) or ``"same optimum as <label>"``.
    """

    optima: tuple
    dropped: dict

    @property
    def best(self) -> Gait:
        """The optimum with the lowest ``J``: :func:`predict_best`'s gait."""
        return self.optima[0].gait

    def within(self, margin_pct: float) -> tuple:
        """The optima whose ``J`` lies within ``margin_pct`` % of the best's (:func:`within_margin`)."""
        return tuple(o for o in self.optima if within_margin(o.objective_gap_pct, margin_pct))

    def as_dict(self) -> dict:
        """JSON-ready: the distinct-optimum rule, each optimum's record (with the ``folder``
        :meth:`save` writes it to) and the dropped starts."""
        return {"distinct_rule": DISTINCT_RULE,
                "optima": [{"optimum": k, "folder": optimum_folder(k), **o.as_record()}
                           for k, o in enumerate(self.optima)],
                "dropped": dict(self.dropped)}

    def save(self, directory) -> Path:
        """Write the optima as gait folders: the best into ``directory`` itself, optimum ``k >= 1``
        into ``directory/optima/<k>/`` (each ``Gait.save`` plus ``validation.json`` and
        ``validation.txt``), then ``directory/optima.json`` (:meth:`as_dict`). Read back by
        :func:`load_optima`."""
        directory = Path(directory)
        for k, optimum in enumerate(self.optima):
            folder = directory / optimum_folder(k)
            optimum.gait.save(folder)
            validate(optimum.gait).write(folder)
        atomic_write_text(directory / OPTIMA_FILE, json.dumps(self.as_dict(), indent=2, allow_nan=False) + "\n")
        return directory


def optimum_folder(k: int) -> str:
    """Where :meth:`Optima.save` puts optimum ``k``, relative to the best gait's folder."""
    return "." if k == 0 else f"{OPTIMA_FOLDER}/{k}"


def load_optima(directory) -> Optima:
    """The :class:`Optima` saved by :meth:`Optima.save` in ``directory`` (a gait folder with ``optima.json``).

    Raises
    ------
    InputError
        If ``directory`` holds no ``optima.json`` or a gait folder it names is missing or invalid.
    """
    directory = Path(directory)
    path = directory / OPTIMA_FILE
    if not path.is_file():
        raise InputError("directory", str(directory), f"a gait folder with {OPTIMA_FILE} (Optima.save)")
    data = json.loads(path.read_text(encoding="utf-8"))
    optima = tuple(Optimum(Gait.load(directory / record["folder"]), tuple(record["reached_from"]),
                           float(record["objective_gap_pct"]), bool(record["validation_passed"]))
                   for record in data["optima"])
    return Optima(optima, dict(data["dropped"]))


def within_margin(objective_gap_pct: float, margin_pct: float) -> bool:
    """Whether an optimum ``objective_gap_pct`` % above the best ``J`` lies within ``margin_pct`` % (inclusive)."""
    return objective_gap_pct <= margin_pct


def objective_gap_pct(gait: Gait, best: Gait) -> float:
    """``100 (J - J_best) / |J_best|`` of two converged solutions, %."""
    j, j_best = float(gait.solver["objective_nlp"]), float(best.solver["objective_nlp"])
    return 100.0 * (j - j_best) / abs(j_best) if j_best != 0.0 else (0.0 if j == j_best else np.inf)


def angle_rms_difference_deg(a: Gait, b: Gait) -> float:
    """RMS difference of the angles (every coordinate but the pelvis translations) of two gaits over
    the cycle, at equal phase ``t / T`` (``b`` interpolated onto ``a``'s frames), deg."""
    names = [n for n in a.model.coordinate_names if n not in ("pelvis_tx", "pelvis_ty")]
    phase_a, phase_b = a.time / a.stride_time, b.time / b.stride_time
    columns = [a.model.coordinate_names.index(n) for n in names]
    diff = np.column_stack([a.q[:, k] - np.interp(phase_a, phase_b, b.q[:, k]) for k in columns])
    return float(np.degrees(np.sqrt(np.mean(diff ** 2))))


def same_optimum(a: Gait, b: Gait) -> bool:
    """Whether two converged solutions of one problem are the same optimum (:data:`DISTINCT_RULE`).

    Notes
    -----
    Same iff ``|J_a - J_b| <= 1e-6 max(|J_a|, |J_b|)`` (:data:`SAME_OPTIMUM_J_RELATIVE`) and
    ``sqrt(mean_{t, i} (q_a,i - q_b,i)^2) <= 0.1 deg`` over the pelvis tilt and the joints at equal
    phase (:data:`SAME_OPTIMUM_ANGLE_RMS_DEG`, :func:`angle_rms_difference_deg`).
    """
    j_a, j_b = float(a.solver["objective_nlp"]), float(b.solver["objective_nlp"])
    if abs(j_a - j_b) > SAME_OPTIMUM_J_RELATIVE * max(abs(j_a), abs(j_b)):
        return False
    return angle_rms_difference_deg(a, b) <= SAME_OPTIMUM_ANGLE_RMS_DEG


def select_optima(outcomes, labels, margin_pct: float | None = None) -> Optima:
    """The distinct optima among the outcomes of several starts.

    Parameters
    ----------
    outcomes : sequence of Gait or SolverError
        One per start, in start order.
    labels : sequence of str
        The starts' distinct names.
    margin_pct : float, optional
        Leave out the optima whose ``J`` exceeds the best's by more than this many % (None: no limit).

    Returns
    -------
    Optima
        ``optima[0]`` is :func:`select_best`'s gait (with its ``solver`` annotations). Then, in
        increasing ``J`` (ties in start order), each converged solution that is not the same optimum
        (:func:`same_optimum`) as one already kept, lies within the margin and passes
        :func:`~walkassist.gait.validate`; a solution that is the same optimum as a kept one
        adds its label to that one's ``reached_from``.

    Raises
    ------
    SolverError
        If no outcome converged (the first outcome's error).
    """
    outcomes, labels = list(outcomes), list(labels)
    best = select_best(outcomes, labels)
    first = next(k for k, o in enumerate(outcomes) if o is best)
    dropped = {label: f"failed: {o.status}" for label, o in zip(labels, outcomes) if not isinstance(o, Gait)}
    kept = [(best, [labels[first]], 0.0, not _fails_validation(best))]
    solved = sorted((o.solver["objective_nlp"], k) for k, o in enumerate(outcomes) if isinstance(o, Gait))
    for _, k in solved:
        gait, label = outcomes[k], labels[k]
        if k == first:
            continue
        twin = next((entry for entry in kept if same_optimum(entry[0], gait)), None)
        gap = objective_gap_pct(gait, best)
        if twin is not None:
            twin[1].append(label)
            dropped[label] = f"same optimum as {twin[1][0]}"
        elif margin_pct is not None and not within_margin(gap, margin_pct):
            dropped[label] = f"J {gap:+.3g} % above the best"
        elif _fails_validation(gait):
            dropped[label] = "fails validation"
        else:
            gait.solver["start"] = label
            kept.append((gait, [label], gap, True))
    optima = tuple(Optimum(g, tuple(reached), gap, passed) for g, reached, gap, passed in kept)
    return Optima(optima, {label: dropped[label] for label in labels if label in dropped})


def _best_or_error(cache: NLPCache, model, speed, starts, settings, processes=1):
    """:func:`predict_best` of ``starts`` (and the body's fallback starts), by default one
    after the other in this process (they share the prediction NLP of ``cache``), returning the
    SolverError when none converges."""
    try:
        return predict_best(model, speed, starts, settings=settings, processes=processes,
                            fallback_restarts=FALLBACK_RESTARTS, cache=cache)
    except SolverError as error:
        return error


def predict_speeds(model: HumanModel, speeds, *, settings: PredictSettings | None = None, continuation: bool = False,
                   processes: int = 2, progress=None, cache: NLPCache | None = None) -> dict[float, Gait]:
    """Predict gaits at several speeds, each the best optimum of several starts.

    Without continuation (the default, as in a study) every speed is solved from the body's
    default starts (:func:`~.starts.default_starts`), one after the other (sharing the NLP), the speeds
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
    cache : NLPCache, optional
        Shared by every solve (a new one if None); worker processes inherit it.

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
    cache = NLPCache() if cache is None else cache
    solved: dict[float, Gait] = {}
    if not continuation:
        if len(plan) >= processes:
            outcomes = map_in_workers(_best_or_error, [(model, v, None, settings) for v, _ in plan],
                                      processes, cache)
        else:  # fewer speeds than workers: the starts of each speed in parallel instead
            outcomes = [_best_or_error(cache, model, v, None, settings, processes) for v, _ in plan]
        for (v, _), outcome in zip(plan, outcomes):
            if isinstance(outcome, SolverError):
                raise outcome
            solved[v] = outcome
            if progress is not None:
                progress(v, outcome)
        return {v: solved[v] for v in speeds}
    for v, source in plan:
        starts = list(default_starts(model)) if source is None else [solved[source], *default_starts(model)]
        solved[v] = predict_best(model, v, starts, settings=settings, processes=processes,
                                 fallback_restarts=FALLBACK_RESTARTS, cache=cache)
        if progress is not None:
            progress(v, solved[v])
    return {v: solved[v] for v in speeds}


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
