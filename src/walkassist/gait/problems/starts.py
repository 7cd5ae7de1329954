"""The starts of a gait prediction: the normative starts (dynamically consistent trackings of the
normative angles), the torque-driven start of a muscle-driven body (named here, solved by
:func:`.multistart.torque_start`), a gait resampled to the mesh, and the smooth perturbations of a
restart.

Starting straight from the normative angles (feet sliding, impacts) can end in a poor local
optimum on coarse meshes; their dynamically consistent tracking solution does not.
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from ...errors import InputError, SolverError
from ...model import COORDINATE_NAMES, JOINT_NAMES, HumanModel
from ..data.result import Gait
from ..nlp.cache import NLPCache
from ..nlp.collocation import CollocationSettings, Trajectory
from ...core.checks import check_integer
from ..nlp.muscles import MUSCLE_VARIABLES
from .track import prepare_reference_tracking, track_reference

#: Named initializations of :func:`~walkassist.gait.predict` and their labels in ``Gait.solver["starts"]``: the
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
#: The start of a muscle-driven prediction from the gait its torque-driven twin predicts
#: (:meth:`~walkassist.model.HumanModel.with_actuation`, the torque-driven default path): a
#: dynamically consistent motion whose joint moments the muscles can produce, where a normative
#: tracking's hip flexion moment reaches 3.3 N m/kg in loading response at 1.3 m/s (measured
#: 2026-12-24, docs/muscles.md "The torque-driven start").
TORQUE_START = "torque_prediction"
#: Every named start (a key of :data:`NORMATIVE_STARTS` or :data:`TORQUE_START`) and its label.
NAMED_STARTS = {**NORMATIVE_STARTS, TORQUE_START: "torque-driven prediction"}
#: The starts :func:`predict_best` is given by the CLI, :func:`predict_speeds` and the study for a
#: torque-driven body, and the ones solved only when none of those gives a converged gait that
#: passes :func:`validate` (docs/gait.md gives the measurements).
DEFAULT_STARTS = ("normative", "normative_free_trunk")
FALLBACK_STARTS = ("normative_free_pelvis",)
#: The same for a muscle-driven body: the torque-driven start and the normative one first, the
#: free-trunk and free-pelvis trackings as the fallback (measured 2026-12-24 at 0.9-1.5 m/s,
#: docs/muscles.md "The torque-driven start": the free-trunk start never gave the lowest objective
#: beside the torque-driven one, and took the longest).
MUSCLE_DEFAULT_STARTS = (TORQUE_START, "normative")
MUSCLE_FALLBACK_STARTS = ("normative_free_trunk", "normative_free_pelvis")


def default_starts(model: HumanModel) -> tuple[str, ...]:
    """The default starts of a prediction on ``model``: :data:`MUSCLE_DEFAULT_STARTS` for a
    muscle-driven body, :data:`DEFAULT_STARTS` otherwise."""
    return MUSCLE_DEFAULT_STARTS if model.actuation == "muscles" else DEFAULT_STARTS


def fallback_starts(model: HumanModel) -> tuple[str, ...]:
    """The fallback starts of a prediction on ``model`` (:data:`MUSCLE_FALLBACK_STARTS` or
    :data:`FALLBACK_STARTS`)."""
    return MUSCLE_FALLBACK_STARTS if model.actuation == "muscles" else FALLBACK_STARTS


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


def resample(gait: Gait, nodes: int, speed: float, stride_time_bounds: tuple[float, float] | None = None) -> Trajectory:
    """First half cycle of ``gait`` on ``nodes`` intervals, as a start at ``speed``.

    At another speed the motion is slowed down or sped up: the same poses at the same phases over
    the same stride length, the time stretched by ``gait.speed / speed`` (velocities times
    ``rate = speed / gait.speed``, accelerations times ``rate**2``), so that every point of the
    body moves as before, only at another pace: a foot on the ground stays on it. Where the
    stretched stride time would leave ``stride_time_bounds`` (s) it is held at the bound and the
    rest of the speed change is made by scaling the pelvis's forward motion alone. At the gait's own
    speed the start is the gait's first half (nothing scaled). A muscle-driven gait's muscle
    variables come along (``Trajectory.extra``, units x nodes; the tendon force rate times ``rate``).

    Notes
    -----
    Scaling only the pelvis's forward motion (the rule before 2026-12-24) keeps the stride time
    and moves the stance foot forward or back over the ground at ``(speed / gait.speed - 1)``
    times the walking speed; the contact law's friction then made the start's pelvis residuals
    large. From the default 1.3 m/s gait, one prediction at 1.1 / 0.9 / 1.5 m/s took 988 / 424 /
    307 IPOPT iterations with that start and 45 / 63 / 31 with this one (docs/solver.md,
    "Continuation").
    """
    half_source = 0.5 * gait.stride_time
    half = half_source * (gait.speed / speed)  # exactly the source's at its own speed
    if stride_time_bounds is not None:
        half = float(np.clip(half, 0.5 * stride_time_bounds[0], 0.5 * stride_time_bounds[1]))
    rate = half_source / half  # source time per start time
    source_time = np.linspace(0.0, half_source, nodes + 1)

    def at_phases(values: np.ndarray) -> np.ndarray:
        return np.column_stack([np.interp(source_time, gait.time, column) for column in values.T])

    q, qd, qdd = at_phases(gait.q), rate * at_phases(gait.qd), rate * rate * at_phases(gait.qdd)
    tx = COORDINATE_NAMES.index("pelvis_tx")
    forward = speed / (gait.speed * rate)  # what the stretch leaves of the speed change
    q[:, tx] = (q[:, tx] - q[0, tx]) * forward
    qd[:, tx] *= forward
    qdd[:, tx] *= forward
    extra = {}
    if gait.muscle_states is not None:
        extra = {name: at_phases(gait.muscle_states[name]).T for name in MUSCLE_VARIABLES}
        extra["tendon_force_rate"] = rate * extra["tendon_force_rate"]
    return Trajectory(q, qd, qdd, half, extra=extra)


def normative_start(model: HumanModel, speed: float, collocation: CollocationSettings, start: str,
                    cache: NLPCache | None = None) -> Gait:
    """The tracking solution that makes the normative start ``start``: on at most
    :data:`TRACKING_START_NODES` intervals, or, if that tracking does not converge, on the
    prediction's own mesh (measured in the coverage benchmark, 2026-12-13: at 0.8 m/s the coarse
    tracking failed for four of the nine bodies, and for three of them the one on the full mesh
    converged); each limited to :data:`TRACKING_START_MAX_ITERATIONS`.

    Raises
    ------
    SolverError
        If the tracking on the prediction's mesh does not converge either.
    """
    cache = NLPCache() if cache is None else cache

    def tracking(nodes: int) -> Gait:
        return track_reference(model, speed, collocation=tracking_collocation(collocation, nodes), cache=cache,
                               **NORMATIVE_START_OPTIONS[start])

    coarse = min(collocation.nodes, TRACKING_START_NODES)
    try:
        return tracking(coarse)
    except SolverError:
        if coarse == collocation.nodes:
            raise
        return tracking(collocation.nodes)


def prepare_normative_starts(model: HumanModel, speed: float, collocation: CollocationSettings, starts,
                             cache: NLPCache) -> None:
    """Build into ``cache`` the coarse tracking solvers of the normative starts among ``starts``
    (keys of :data:`NORMATIVE_STARTS`; Gait starts need none), e.g. before forking workers that
    track them (:func:`normative_start`)."""
    coarse = tracking_collocation(collocation, min(collocation.nodes, TRACKING_START_NODES))
    for pelvis_tilt in dict.fromkeys(NORMATIVE_START_OPTIONS[start]["pelvis_tilt"] for start in starts
                                     if isinstance(start, str) and start in NORMATIVE_START_OPTIONS):
        prepare_reference_tracking(model, speed, coarse, pelvis_tilt=pelvis_tilt, cache=cache)


def tracking_collocation(collocation: CollocationSettings, nodes: int) -> CollocationSettings:
    """The collocation settings of a normative start's tracking on ``nodes`` intervals."""
    return replace(collocation, nodes=nodes, max_iterations=min(collocation.max_iterations,
                                                                TRACKING_START_MAX_ITERATIONS))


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
    return Gait.from_motion(gait.model, gait.speed, gait.time, q, qd, qdd, muscle_states=gait.muscle_states)


def start_label(start: Gait | str | None) -> str:
    """How a start is named in ``solver["starts"]``: a value of :data:`NAMED_STARTS` or
    ``"gait at 1.3 m/s"``."""
    if isinstance(start, Gait):
        return f"gait at {start.speed:g} m/s"
    return NAMED_STARTS["normative" if start is None else start]
