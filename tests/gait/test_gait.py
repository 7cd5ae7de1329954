"""Predicted gait: convergence, dynamic consistency, symmetry, exact Eq. 2, a real optimum, forward
simulation between nodes, explicit failures, and realism against Bovi et al. (2011).

One coarse-mesh prediction (NODES intervals per half cycle, 1.3 m/s) is solved once per test run
(:func:`solved`) and shared by the tests here and in ``test_track.py``.
"""

import functools
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walkassist import HumanModel
from walkassist.errors import InputError, SolverError
from walkassist.gait import (
    DEFAULT_STARTS,
    FALLBACK_STARTS,
    MUSCLE_DEFAULT_STARTS,
    MUSCLE_FALLBACK_STARTS,
    NAMED_STARTS,
    NORMATIVE_STARTS,
    CollocationSettings,
    Gait,
    PredictSettings,
    predict,
    predict_best,
    predict_speeds,
    track_reference,
    validate,
)
from walkassist.device.clutch import gait_events
from walkassist.gait.data.result import CONTACT_THRESHOLD_N
from walkassist.gait.nlp.collocation import HalfCycleProblem, Trajectory
from walkassist.model.power import positive_power

pytestmark = pytest.mark.slow

#: Coarsest mesh on which the prediction converges to a walking gait: at 20 intervals IPOPT
#: reports success on a degenerate 60 steps/min gait with zero positive power (measured).
NODES = 30
SPEED = 1.3
NAMES = list(HumanModel().coordinate_names)
LEG_PAIRS = [(f"{j}_r", f"{j}_l") for j in ("hip_flexion", "knee_angle", "ankle_angle")]


@functools.lru_cache(maxsize=None)
def solved():
    """(model, tracking solution of the normative angles, prediction from it) at SPEED, NODES."""
    model = HumanModel()
    collocation = CollocationSettings(nodes=NODES)
    start = track_reference(model, SPEED, collocation=collocation)
    gait = predict(model, SPEED, settings=PredictSettings(collocation=collocation), initial_guess=start,
                   second_order=True)
    return model, start, gait


@pytest.fixture(scope="module")
def gait() -> Gait:
    return solved()[2]


def swapped(q: np.ndarray) -> np.ndarray:
    """Coordinates with right and left legs exchanged, by name."""
    out = q.copy()
    for right, left in LEG_PAIRS:
        out[..., NAMES.index(right)] = q[..., NAMES.index(left)]
        out[..., NAMES.index(left)] = q[..., NAMES.index(right)]
    return out


# ---------------------------------------------------------------------------- the solution
def test_converged_with_zero_pelvis_residuals_at_every_frame(gait):
    assert gait.solver["status"] == "Solve_Succeeded"
    assert len(gait.time) == 2 * NODES + 1
    assert gait.max_pelvis_residual < 1e-6
    # Independently of the stored moments: the NumPy inverse dynamics of the motion.
    residual = gait.model.inverse_dynamics(gait.q, gait.qd, gait.qdd, ground_contact=True)[:, :3]
    assert np.max(np.abs(residual)) < 1e-6


def test_exactly_periodic_and_left_right_symmetric(gait):
    n = NODES
    tx = NAMES.index("pelvis_tx")
    shift = np.zeros(len(NAMES))
    shift[tx] = gait.speed * gait.stride_time / 2
    # Frame k + N (t + T/2) is frame k with the legs swapped and the pelvis half a stride ahead;
    # k = 0 is the symmetry constraint itself, the later frames the mirrored half cycle.
    np.testing.assert_allclose(gait.q[n:], swapped(gait.q[:n + 1]) + shift, atol=1e-9)
    np.testing.assert_allclose(gait.qd[n:], swapped(gait.qd[:n + 1]), atol=1e-8)
    np.testing.assert_allclose(gait.qdd[n:], swapped(gait.qdd[:n + 1]), atol=1e-6)
    # Periodic over the stride.
    np.testing.assert_allclose(gait.q[-1], gait.q[0] + 2 * shift, atol=1e-9)
    np.testing.assert_allclose(gait.qd[-1], gait.qd[0], atol=1e-8)
    # The contact model sees the same: the left foot's force half a cycle later is the right's.
    np.testing.assert_allclose(gait.foot_force("l")[n:], gait.foot_force("r")[:n + 1], atol=1e-6)


def test_average_speed_cadence_and_stride_are_consistent(gait):
    assert gait.stride_length / gait.stride_time == pytest.approx(SPEED, rel=1e-9)
    assert gait.stride_length == pytest.approx(gait.speed * gait.stride_time, rel=1e-12)
    assert gait.cadence == pytest.approx(120.0 / gait.stride_time, rel=1e-12)
    assert np.allclose(np.diff(gait.time), gait.time[1] - gait.time[0])
    # No flight (total vertical force >= min_support at every node, and so on the lines between
    # them) means one foot always carries more than 20 N: with the left foot the right's half a
    # cycle later, each foot's stance is at least half the cycle.
    total = gait.foot_force("r")[:, 1] + gait.foot_force("l")[:, 1]
    weight = gait.model.mass * gait.model.gravity
    assert np.min(total) >= CollocationSettings().min_support * weight * (1 - 1e-6)
    assert 0.5 - 1e-12 <= gait.stance_fraction < 1.0
    # the stance ends where the clutches see the toe-off: one rule for both (crossings between frames)
    events = gait_events(gait, "r")
    assert gait.stance_fraction == pytest.approx((events["toe_off"] - events["heel_strike"]) % 1.0, abs=1e-12)


def test_first_frame_is_right_initial_contact(gait):
    fy = gait.foot_force("r")[:, 1]
    assert fy[0] == pytest.approx(CONTACT_THRESHOLD_N, abs=1e-5)
    assert fy[1] > fy[0]  # rising: the foot is landing, not leaving
    heel = gait.model.landmarks["foot_r"]["heel"]
    _, heel_velocity = gait.model.point_kinematics("foot_r", heel, gait.q[:1], gait.qd[:1])[:2]
    assert heel_velocity[0, 1] <= 1e-9
    # The left foot is in stance at right initial contact (double support begins).
    assert gait.foot_force("l")[0, 1] > CONTACT_THRESHOLD_N


def test_objective_is_exact_eq2_of_the_motion(gait):
    model = gait.model
    tau = model.inverse_dynamics(gait.q, gait.qd, gait.qdd, ground_contact=True)[:, 3:]
    power = tau * gait.qd[:, 3:]
    expected = positive_power(gait.time, power)
    assert gait.objective == pytest.approx(float(expected.sum()), rel=1e-9)
    assert gait.objective_per_kg == pytest.approx(float(expected.sum()) / model.mass, rel=1e-9)
    assert list(gait.objective_per_joint) == NAMES[3:]
    np.testing.assert_allclose(list(gait.objective_per_joint.values()), expected, rtol=1e-9, atol=1e-12)
    # The NLP minimized the trapezoidal mean of max(0, P) at the nodes (slack form); the exact
    # integral of the piecewise-linear power's positive part can only be smaller (Jensen), by the
    # triangles at the sign changes.
    share = gait.solver["regularization_share"]
    assert 0.0 <= share < 1.0
    slack_form = gait.solver["objective_nlp"] * (1.0 - share) * model.mass
    assert gait.objective <= slack_form * (1 + 1e-6) + 1e-6
    assert gait.objective > 0.0


# ---------------------------------------------------------------------------- a real optimum
RESTART_SEEDS = range(3, 11)
#: Relative change of Eq. 2 within which a perturbed restart counts as back at the same optimum.
RESTART_BAND = 0.02


def test_the_optimum_is_a_strict_local_minimum(gait):
    """Second-order sufficient conditions (walkassist.gait.nlp.optimality): the Hessian of the
    Lagrangian is positive definite on the directions tangent to the active constraints, so the
    KKT point IPOPT reports is a strict local minimum, not a saddle."""
    check = gait.solver["second_order"]
    assert check["passed"] and check["negative_eigenvalues"] == 0 and check["min_eigenvalue"] > 0
    assert 0 < check["null_space_dimension"] < len(gait.time) * len(NAMES)
    assert check["active_bounds"] > 0  # the power slacks at zero where the joint absorbs power


def test_resolving_from_perturbed_starts_mostly_reaches_the_same_objective(gait):
    """Eight restarts, each from the solution with every joint angle at every node moved by a
    seeded uniform +-2 deg. Every restart must converge, and a majority must end within
    RESTART_BAND of paper Eq. 2. Not all do: the problem has several close local optima
    (docs/gait.md), and which neighbour a restart reaches depends on the machine's floating-point
    details. Measured for seeds 3-10 on 2026-12-14: six within 1 % (+0.08 % five times, +0.99 %),
    two at +1.02 and +1.07 %; on another machine on 2026-12-17: +0.08, +1.06, -0.82, +3.60,
    +0.99, +1.06 % for the first six (three within 1 %, five within 2 %). The failure this guards
    against is a restart in a far optimum (+68 % was seen with an earlier formulation)."""
    joints = [NAMES.index(n) for n in NAMES[3:]]
    settings = PredictSettings(collocation=CollocationSettings(nodes=NODES))
    changes = []
    for seed in RESTART_SEEDS:
        rng = np.random.default_rng(seed)
        q = gait.q.copy()
        # predict starts from the first half cycle of the guess (the rest follows by symmetry).
        q[:, joints] += np.radians(rng.uniform(-2.0, 2.0, size=(len(q), len(joints))))
        start = Gait.from_motion(gait.model, gait.speed, gait.time, q, gait.qd, gait.qdd)
        again = predict(gait.model, SPEED, settings=settings, initial_guess=start)
        assert again.solver["status"] == "Solve_Succeeded"
        changes.append(again.objective / gait.objective - 1.0)
    within = sum(abs(c) <= RESTART_BAND for c in changes)
    assert within > len(changes) / 2, [f"{100 * c:+.2f} %" for c in changes]


# ---------------------------------------------------------------------------- between the nodes
def _forward_simulation(gait: Gait, first: int, duration: float):
    """Integrate the forward dynamics from frame ``first`` driven by the found joint moments
    (linear between frames, zero pelvis residuals); returns (frames compared, simulated q)."""
    model = gait.model
    nq = len(NAMES)

    def rhs(t, y):
        y = np.atleast_2d(y)
        tau = np.zeros((len(y), nq))
        for j in range(3, nq):
            tau[:, j] = np.interp(t, gait.time, gait.moments[:, j])
        qdd = model.forward_dynamics(y[:, :nq], y[:, nq:], tau, ground_contact=True)
        return np.hstack([y[:, nq:], qdd])

    def jacobian(t, y):
        # Finite differences of the stiff contact dynamics, all columns in one batched call.
        step = 1e-6 * np.maximum(1.0, np.abs(y))
        f = rhs(t, np.vstack([y, y + np.diag(step)]))
        return ((f[1:] - f[0]) / step[:, None]).T

    frames = np.flatnonzero((gait.time >= gait.time[first]) & (gait.time <= gait.time[first] + duration + 1e-12))
    y0 = np.concatenate([gait.q[first], gait.qd[first]])
    sol = solve_ivp(lambda t, y: rhs(t, y)[0], (gait.time[frames[0]], gait.time[frames[-1]]), y0,
                    method="Radau", jac=jacobian, t_eval=gait.time[frames], rtol=1e-6, atol=1e-8)
    assert sol.success, sol.message
    return frames, sol.y[:nq].T


@functools.lru_cache(maxsize=None)
def full_resolution() -> Gait:
    """The prediction at SPEED on the default mesh (50 intervals) from the normative start (one solve)."""
    return predict(HumanModel(), SPEED, initial_guess="normative")


#: Largest drift of the open-loop simulation over 0.1 s (pelvis, loaded contact points: m; angles: deg),
#: and for a foot in the air after its lift-off (see the test's docstring).
FORWARD_DRIFT_M, FORWARD_DRIFT_DEG = 5e-3, 3.0
AIRBORNE_DRIFT_M, AIRBORNE_DRIFT_DEG = 20e-3, 10.0


@pytest.mark.parametrize("phase", [pytest.param(0.0, id="initial_contact"), pytest.param(0.25, id="mid_stance")])
def test_forward_simulation_follows_the_motion_for_a_tenth_of_a_second(phase):
    """On the default mesh, as users get it: forward dynamics from the gait's state, driven by its
    moments (linear between frames), stays on the motion for 0.1 s. Measured 2026-12-17 (OpenSim
    pelvis/trunk geometry, forefoot point 0.7): from mid-stance 0.02 mm and 0.01 deg everywhere;
    from initial contact the pelvis 0.28 mm and every loaded contact point within 0.46 mm, but the
    trailing foot, in the air after its lift-off, drifts 10.8 mm and 6.9 deg: the moments, linear
    between frames 11 ms apart, drive a light foot open loop (with the earlier geometry 2.7 mm and
    1.5 deg). Loaded points and the pelvis are held to FORWARD_DRIFT_M, a foot in the air to
    AIRBORNE_DRIFT_M, the angles to FORWARD_DRIFT_DEG unless a foot is in the air."""
    gait = full_resolution()
    first = int(round(phase * (len(gait.time) - 1)))
    frames, q = _forward_simulation(gait, first, 0.1)
    assert gait.time[frames[-1]] - gait.time[first] > 0.09
    assert_simulation_follows(gait, frames, q)


def assert_simulation_follows(gait: Gait, frames: np.ndarray, q: np.ndarray) -> None:
    """The simulated coordinates ``q`` at ``frames`` stay on the gait: pelvis and loaded contact points
    within FORWARD_DRIFT_M, a contact point in the air within AIRBORNE_DRIFT_M, the angles within
    FORWARD_DRIFT_DEG (AIRBORNE_DRIFT_DEG while a foot in the air drifts further)."""
    model = gait.model
    found = gait.q[frames]
    pelvis = np.abs(q[:, :2] - found[:, :2]).max()
    angles = np.degrees(np.abs(q[:, 2:] - found[:, 2:]).max())
    loaded, airborne = 0.0, 0.0
    for side, name, p in model.contact_points:
        body = model.contact_body(side, name)
        drift = np.abs(model.point_kinematics(body, p, q)[0] - model.point_kinematics(body, p, found)[0]).max(axis=1)
        on = gait.contact_forces[f"{side}_{name}"][frames, 1] > CONTACT_THRESHOLD_N
        loaded = max(loaded, drift[on].max(initial=0.0))
        airborne = max(airborne, drift[~on].max(initial=0.0))
    assert pelvis < FORWARD_DRIFT_M, f"pelvis off by {pelvis * 1e3:.2f} mm"
    assert loaded < FORWARD_DRIFT_M, f"loaded contact points off by {loaded * 1e3:.2f} mm"
    assert airborne < AIRBORNE_DRIFT_M, f"contact points in the air off by {airborne * 1e3:.2f} mm"
    limit = FORWARD_DRIFT_DEG if airborne < FORWARD_DRIFT_M else AIRBORNE_DRIFT_DEG
    assert angles < limit, f"angles off by {angles:.2f} deg"


def midpoint_pelvis_residuals(gait: Gait) -> np.ndarray:
    """Pelvis residuals (N, N, N m) of the spline between the frames (acceleration linear,
    integrated exactly) at every interval midpoint, by the NumPy inverse dynamics: an
    implementation independent of the NLP's."""
    h = np.diff(gait.time)[:, None]
    a0, a1 = gait.qdd[:-1], gait.qdd[1:]
    q = gait.q[:-1] + 0.5 * h * gait.qd[:-1] + h * h / 48.0 * (5.0 * a0 + a1)
    qd = gait.qd[:-1] + h / 8.0 * (3.0 * a0 + a1)
    return gait.model.inverse_dynamics(q, qd, 0.5 * (a0 + a1), ground_contact=True)[:, :3]


def assert_small_between_the_nodes(gait: Gait) -> None:
    """Midpoint pelvis forces below 10 N (median) and 0.15 BW (max), moment below 0.15 BW x height."""
    residual = midpoint_pelvis_residuals(gait)
    weight = gait.model.mass * gait.model.gravity
    force = np.abs(residual[:, :2]).max(axis=1)
    assert np.median(force) < 10.0 and force.max() < 0.15 * weight, (np.median(force), force.max())
    assert np.abs(residual[:, 2]).max() < 0.15 * weight * gait.model.height


def test_pelvis_residuals_between_the_nodes_are_small(gait):
    """The between-node term keeps the pelvis residuals at the interval midpoints small (measured
    2026-12-13: median 1.7 N, max 46 N; without the term median 247 N, max 460 N, alternating in
    sign), and the NLP's CasADi expression of them is the same quantity."""
    model = gait.model
    assert_small_between_the_nodes(gait)
    residual = midpoint_pelvis_residuals(gait)
    weight = model.mass * model.gravity
    # the NLP's expression, evaluated at the first half cycle, equals the NumPy value
    problem = HalfCycleProblem(model, SPEED, CollocationSettings(nodes=NODES))
    trajectory = Trajectory(gait.q[:NODES + 1], gait.qd[:NODES + 1], gait.qdd[:NODES + 1], gait.stride_time / 2)
    scaled = problem.evaluate(problem.midpoint_pelvis_residuals(), trajectory)
    scale = np.array([weight, weight, weight * model.height])
    np.testing.assert_allclose(scaled.T * scale, residual[:NODES], rtol=1e-7, atol=1e-6)


# ---------------------------------------------------------------------------- explicit failure
def test_too_few_iterations_raise_a_solver_error_with_ipopts_status():
    model, start, _ = solved()
    settings = PredictSettings(collocation=CollocationSettings(nodes=NODES, max_iterations=3))
    with pytest.raises(SolverError) as caught:
        predict(model, SPEED, settings=settings, initial_guess=start)
    assert caught.value.status == "Maximum_Iterations_Exceeded"
    assert "Maximum_Iterations_Exceeded" in str(caught.value)


@pytest.mark.parametrize("speed", [0.69, 1.81, -1.0, float("nan"), "1.3", True])
def test_speed_outside_the_supported_range_is_an_input_error(speed):
    with pytest.raises(InputError) as caught:
        predict(HumanModel(), speed)
    assert caught.value.field == "speed"
    with pytest.raises(InputError):
        predict_speeds(HumanModel(), [1.3, speed])


def test_no_speeds_is_an_input_error():
    with pytest.raises(InputError):
        predict_speeds(HumanModel(), [])


@pytest.mark.parametrize("field, value", [("effort_weight", -0.01), ("effort_weight", float("inf")),
                                          ("acceleration_weight", float("nan")),
                                          ("acceleration_weight", "1e-3")])
def test_bad_regularization_weights_are_input_errors(field, value):
    with pytest.raises(InputError) as caught:
        PredictSettings(**{field: value})
    assert field in caught.value.field


def test_bad_arguments_to_predict_are_input_errors():
    model = HumanModel()
    with pytest.raises(InputError):
        predict("model", SPEED)
    with pytest.raises(InputError):
        predict(model, SPEED, settings={"nodes": 30})
    with pytest.raises(InputError):
        predict(model, SPEED, initial_guess=np.zeros((3, 11)))
    for call in (predict, functools.partial(predict_best, starts=[None])):
        with pytest.raises(InputError, match="second_order"):
            call(model, SPEED, second_order="yes")


@pytest.mark.parametrize("field, value", [("nodes", 0), ("nodes", 2.5), ("tolerance", -1.0),
                                          ("max_iterations", 0), ("min_support", -1.0),
                                          ("stride_time_bounds", (1.2, 0.8))])
def test_bad_collocation_settings_are_input_errors(field, value):
    with pytest.raises(InputError):
        CollocationSettings(**{field: value})


# ---------------------------------------------------------------------------- realism
def test_realistic_against_bovi_2011(gait):
    """The issue's realism targets at one speed on the coarse mesh. Measured 2026-12-13 (30 nodes,
    1.3 m/s): cadence -5.4 %, stride length +5.7 %, correlations >= 0.9986, positive work +2.4 %,
    vertical GRF peaks 1.21 and 1.14 BW."""
    result = validate(gait)
    assert result.passed, "\n".join(result.failures)
    # The issue's targets, stated here so that a change of ValidationTargets' defaults cannot
    # weaken this test.
    assert abs(result.metric("cadence_steps_per_min").relative_error_percent) <= 10
    assert abs(result.metric("stride_length_m").relative_error_percent) <= 10
    assert result.metric("hip_correlation").value >= 0.9
    assert result.metric("knee_correlation").value >= 0.9
    assert result.metric("ankle_correlation").value >= 0.8
    assert abs(result.metric("positive_power_W_per_kg").relative_error_percent) <= 25
    for peak in ("grf_first_peak_BW", "grf_second_peak_BW"):
        assert 1.0 <= result.metric(peak).value <= 1.3
    assert result.metric("grf_midstance_min_BW").passed


# ---------------------------------------------------------------------------- multi-start
def test_predict_best_keeps_the_lowest_objective_of_parallel_starts(gait):
    """Two starts solved in worker processes: the solution itself (already optimal) and the
    normative tracking start. The kept gait is the one with the lower NLP objective, and every
    start's objective is reported; failures of single starts would be listed, not raised. The
    normative start, tracked ahead in a worker while this process built the solver the solving
    workers inherited, gives the objective of the same start solved here, bit for bit."""
    settings = PredictSettings(collocation=CollocationSettings(nodes=NODES))
    best = predict_best(gait.model, SPEED, [gait, None], fallback=(), settings=settings, processes=2,
                        fallback_restarts=0)
    starts = best.solver["starts"]
    assert set(starts) == {f"gait at {SPEED:g} m/s", "normative tracking"}
    assert best.solver["objective_nlp"] == min(starts.values())
    here = predict(gait.model, SPEED, settings=settings, initial_guess="normative")
    assert starts["normative tracking"] == here.solver["objective_nlp"]
    assert best.solver["start"] in starts
    assert best.max_pelvis_residual < 1e-6
    with pytest.raises(InputError):
        predict_best(gait.model, SPEED, [], settings=settings)
    with pytest.raises(InputError, match=r"starts\[1\]"):
        predict_best(gait.model, SPEED, [None, "standing"], settings=settings)



def test_predict_speeds_keeps_the_best_start_of_every_speed(monkeypatch):
    """The bookkeeping of predict_speeds without solving: a stand-in for predict returns a
    synthetic gait whose NLP objective depends on (speed, start); each speed keeps its lowest,
    with continuation every speed after the first also gets the nearest solved speed's gait."""
    import importlib

    from walkassist.gait.data.synthetic import synthetic_gait

    module = importlib.import_module("walkassist.gait.problems.multistart")
    model = HumanModel()
    cost = {"normative": 2.0, "normative_free_trunk": 1.0}
    calls = []

    def stand_in(model, speed, initial_guess, *, settings=None, second_order=False, device=None, cache=None):
        label = module.start_label(initial_guess)
        calls.append((speed, label))
        gait = synthetic_gait(model, speed=speed, seed=1)
        # the free-trunk start wins at 1.1 m/s only; continuation wins wherever it is offered
        j = 0.5 if isinstance(initial_guess, Gait) else cost[initial_guess] if speed == 1.1 else 3.0 - cost[initial_guess]
        gait.solver.update({"objective_nlp": j, "status": "Solve_Succeeded"})
        return gait

    monkeypatch.setattr(module, "solve_prediction", stand_in)
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=True))  # no fallback
    warmed = []  # nothing to build or track ahead for the stand-in: a named start is made as its key
    monkeypatch.setattr(module, "prepare_normative_starts", lambda *args: None)
    monkeypatch.setattr(module, "prepare_solver",
                        lambda model, speed, settings, cache, device=None: warmed.append(speed))
    monkeypatch.setattr(module, "normative_start", lambda model, speed, collocation, start, cache: start)
    gaits = predict_speeds(model, [1.1, 1.3], processes=1)
    assert list(gaits) == [1.1, 1.3]
    assert gaits[1.1].solver["start"] == "normative tracking, free trunk"
    assert gaits[1.3].solver["start"] == "normative tracking"
    assert sorted(calls) == sorted((v, NORMATIVE_STARTS[s]) for v in (1.1, 1.3) for s in DEFAULT_STARTS)
    calls.clear()
    assert not warmed  # serial solves build the NLP where they run
    # one speed, two processes: its two starts run in the workers (the parent records no call),
    # forked after the parent built the solver they inherit
    one = predict_speeds(model, [1.1], processes=2)
    assert one[1.1].solver["starts"] == {"normative tracking": 2.0, "normative tracking, free trunk": 1.0}
    assert one[1.1].solver["start"] == "normative tracking, free trunk" and not calls and warmed == [1.1]
    gaits = predict_speeds(model, [1.1, 1.3], continuation=True, processes=1)
    assert calls[:2] == [(1.3, "normative tracking"), (1.3, "normative tracking, free trunk")]
    assert calls[2] == (1.1, "gait at 1.3 m/s") and len(calls) == 5
    assert gaits[1.1].solver["start"] == "gait at 1.3 m/s"
    # the order of the study's continuation plan: a tie around 1.3 m/s goes to the lower speed
    # (1.4 - 1.3 is smaller than 1.3 - 1.2 in binary floating point)
    calls.clear()
    predict_speeds(model, [1.4, 1.2], continuation=True, processes=1)
    assert [c[0] for c in calls[:2]] == [1.2, 1.2] and calls[2] == (1.4, "gait at 1.2 m/s")


def test_a_normative_start_is_tracked_coarse_then_on_the_full_mesh_if_that_fails(monkeypatch):
    """The tracking of a normative start runs on TRACKING_START_NODES intervals; only if it does not
    converge is it repeated on the prediction's mesh, and that failure is raised."""
    import importlib

    from walkassist.gait.data.synthetic import synthetic_gait

    module = importlib.import_module("walkassist.gait.problems.starts")
    meshes, failing = [], set()

    def stand_in(model, speed, *, collocation=None, pelvis_tilt=True, upright=True, cache=None):
        meshes.append(collocation.nodes)
        assert collocation.max_iterations == module.TRACKING_START_MAX_ITERATIONS
        if collocation.nodes in failing:
            raise SolverError("tracking", "Maximum_Iterations_Exceeded", "hint")
        return synthetic_gait(model, speed=speed, seed=1)

    monkeypatch.setattr(module, "track_reference", stand_in)  # the tracking prediction imports
    model, fine = HumanModel(), CollocationSettings(nodes=50)
    module.normative_start(model, SPEED, fine, "normative")
    assert meshes == [module.TRACKING_START_NODES]
    failing.add(module.TRACKING_START_NODES)
    meshes.clear()
    module.normative_start(model, SPEED, fine, "normative")
    assert meshes == [module.TRACKING_START_NODES, 50]
    failing.add(50)
    with pytest.raises(SolverError):
        module.normative_start(model, SPEED, fine, "normative")
    meshes.clear()
    with pytest.raises(SolverError):
        module.normative_start(model, SPEED, CollocationSettings(nodes=module.TRACKING_START_NODES), "normative")
    assert meshes == [module.TRACKING_START_NODES]


def test_a_perturbed_start_is_a_smooth_seeded_consistent_motion():
    """perturbed_start moves each joint angle by a curve whose largest change is exactly the
    asked degrees, moves velocity and acceleration by the curve's derivatives (checked against
    central differences on a fine grid), leaves the pelvis alone and repeats for a seed."""
    import importlib

    from walkassist.gait.data.synthetic import synthetic_gait

    module = importlib.import_module("walkassist.gait.problems.starts")
    base = synthetic_gait(HumanModel(), speed=SPEED, frames=2001, seed=2)
    moved = module.perturbed_start(base, 7, degrees=1.5)
    dq, dqd, dqdd = moved.q - base.q, moved.qd - base.qd, moved.qdd - base.qdd
    joints = [NAMES.index(n) for n in NAMES[3:]]
    assert np.allclose(np.degrees(np.abs(dq[:, joints]).max(axis=0)), 1.5, rtol=1e-12)
    assert np.array_equal(dq[:, :3], np.zeros((len(dq), 3)))
    step = base.time[1] - base.time[0]
    # central differences: error h^2/6 of the third derivative, < 1e-4 of the derivative here
    for change, rate in ((dq, dqd), (dqd, dqdd)):
        central = (change[2:] - change[:-2]) / (2 * step)
        assert np.abs(central - rate[1:-1]).max() < 1e-4 * np.abs(rate).max()
    assert np.array_equal(module.perturbed_start(base, 7, degrees=1.5).q, moved.q)
    assert not np.allclose(module.perturbed_start(base, 8, degrees=1.5).q, moved.q)
    for kwargs, field_name in (({"seed": -1}, "seed"), ({"seed": 1, "degrees": 0.0}, "degrees"),
                               ({"seed": 1, "harmonics": 0}, "harmonics"), ({"seed": True}, "seed")):
        with pytest.raises(InputError, match=field_name):
            module.perturbed_start(base, **kwargs)


def _stand_in_solves(monkeypatch, objective, failing=frozenset()):
    """Replace the IPOPT solve of ``predict_best`` by a synthetic gait whose NLP objective is
    ``objective(initial_guess, number of solves so far)``; a start named in ``failing`` (read at
    each call) raises SolverError. Returns the multi-start module and the list of starts solved."""
    import importlib

    from walkassist.gait.data.synthetic import synthetic_gait

    module = importlib.import_module("walkassist.gait.problems.multistart")
    guesses = []

    def stand_in(model, speed, initial_guess, *, settings=None, second_order=False, device=None, cache=None):
        guesses.append(initial_guess)
        if not isinstance(initial_guess, Gait) and initial_guess in failing:
            raise SolverError(f"start {initial_guess}", "Maximum_Iterations_Exceeded", "hint")
        gait = synthetic_gait(model, speed=speed, seed=1)
        gait.solver.update({"objective_nlp": objective(initial_guess, len(guesses)), "status": "Solve_Succeeded"})
        return gait

    monkeypatch.setattr(module, "solve_prediction", stand_in)
    return module, guesses


def test_restarts_keep_the_lowest_objective_of_the_best_and_its_perturbations(monkeypatch):
    """predict_best(restarts=2) solves two perturbations of the best start's solution after the
    starts, labels them by seed and start, keeps the lowest J and lists every start's J and
    Eq. 2; restarts must be an integer in 0-100."""
    def objective(start, solves):
        return {"normative": 2.0, "normative_free_trunk": 1.0}[start] if isinstance(start, str) else 1.0 - 0.1 * solves

    module, guesses = _stand_in_solves(monkeypatch, objective)
    model = HumanModel()
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=True))
    best = predict_best(model, SPEED, DEFAULT_STARTS, fallback=FALLBACK_STARTS, processes=1, restarts=2)
    assert guesses[:2] == list(DEFAULT_STARTS) and all(isinstance(g, Gait) for g in guesses[2:])
    assert len(guesses) == 4
    labels = ["restart 1 from normative tracking, free trunk", "restart 2 from normative tracking, free trunk"]
    assert list(best.solver["starts"]) == [*(NORMATIVE_STARTS[s] for s in DEFAULT_STARTS), *labels]
    assert best.solver["start"] == labels[1] and best.solver["objective_nlp"] == pytest.approx(0.6)
    assert set(best.solver["start_objectives_W_per_kg"]) == set(best.solver["starts"])
    for bad in (-1, 101, 1.5, True):
        with pytest.raises(InputError, match="restarts"):
            predict_best(model, SPEED, DEFAULT_STARTS, processes=1, restarts=bad)


def test_fallback_restarts_are_solved_only_when_the_kept_gait_fails_validation(monkeypatch):
    """predict_best(fallback_restarts=3) solves three restarts of the best only if the gait kept
    after the starts and the fallback fails validation, and solves the larger of restarts and
    fallback_restarts; fallback_restarts must be an integer in 0-100."""
    module, guesses = _stand_in_solves(monkeypatch, lambda start, solves: 1.0 - 0.1 * solves)
    model = HumanModel()
    realistic = [True]
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=realistic[0]))

    def solve(**kwargs):
        guesses.clear()
        return predict_best(model, SPEED, DEFAULT_STARTS, fallback=FALLBACK_STARTS, processes=1,
                            **kwargs)

    solve(fallback_restarts=3)
    assert guesses == list(DEFAULT_STARTS)
    realistic[0] = False
    best = solve(fallback_restarts=3)
    assert guesses[:3] == [*DEFAULT_STARTS, *FALLBACK_STARTS] and len(guesses) == 6
    assert all(isinstance(g, Gait) for g in guesses[3:])
    assert best.solver["start"] == "restart 3 from normative tracking, free pelvis"
    assert len(solve(restarts=5, fallback_restarts=3).solver["starts"]) == 3 + 5
    assert len(solve(restarts=1, fallback_restarts=3).solver["starts"]) == 3 + 3
    for bad in (-1, 101, 2.0, False):
        with pytest.raises(InputError, match="fallback_restarts"):
            solve(fallback_restarts=bad)


def test_fallback_starts_are_solved_only_when_no_start_converges(monkeypatch):
    """predict_best solves FALLBACK_STARTS only if every start fails or the best converged one
    fails validation; their outcome is kept and
    every solved start is listed; if they fail too, the first start's error is raised."""
    failing = set()
    module, calls = _stand_in_solves(monkeypatch, lambda start, solves: 1.0, failing)
    model = HumanModel()
    realistic = [True]
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=realistic[0]))
    best = predict_best(model, SPEED, DEFAULT_STARTS, fallback=FALLBACK_STARTS, fallback_restarts=0,
                        processes=1)
    assert calls == list(DEFAULT_STARTS) and best.solver["start"] == "normative tracking"
    calls.clear()
    # converged but unrealistic: the fallback is solved too, the lowest J of all kept
    realistic[0] = False
    best = predict_best(model, SPEED, DEFAULT_STARTS, fallback=FALLBACK_STARTS, fallback_restarts=0,
                        processes=1)
    assert calls == [*DEFAULT_STARTS, *FALLBACK_STARTS]
    assert set(best.solver["starts"]) == {NORMATIVE_STARTS[s] for s in calls}
    assert best.solver["start"] == "normative tracking"  # equal J: the first start
    realistic[0] = True
    calls.clear()
    failing.update(DEFAULT_STARTS)
    best = predict_best(model, SPEED, DEFAULT_STARTS, fallback=FALLBACK_STARTS, fallback_restarts=0,
                        processes=1)
    assert calls == [*DEFAULT_STARTS, *FALLBACK_STARTS]
    assert best.solver["start"] == "normative tracking, free pelvis"
    assert best.solver["starts"]["normative tracking"] == "failed: Maximum_Iterations_Exceeded"
    failing.update(FALLBACK_STARTS)
    with pytest.raises(SolverError, match="start normative"):
        predict_best(model, SPEED, DEFAULT_STARTS, fallback=FALLBACK_STARTS, fallback_restarts=0,
                     processes=1)
    with pytest.raises(InputError, match=r"fallback\[0\]"):
        predict_best(model, SPEED, DEFAULT_STARTS, fallback=["standing"], processes=1)


def test_a_muscle_body_starts_from_its_torque_driven_twins_prediction(monkeypatch):
    """A muscle-driven body's default starts are MUSCLE_DEFAULT_STARTS: the torque-driven start
    solves the twin (same body, toes included, torque-driven defaults on the same mesh, its default
    path) first and the muscle-driven prediction from that gait, labelled
    "torque-driven prediction"; the free-trunk and free-pelvis trackings are the fallback; the
    start is refused with a one-line error where a start key is checked."""
    module, guesses = _stand_in_solves(monkeypatch, lambda start, solves: 1.0 if isinstance(start, Gait) else 2.0)
    bodies, settings_seen = [], []
    stand_in = module.solve_prediction

    def recording(model, speed, initial_guess, *, settings=None, **kwargs):
        bodies.append(model)
        settings_seen.append(settings)
        return stand_in(model, speed, initial_guess, settings=settings, **kwargs)

    monkeypatch.setattr(module, "solve_prediction", recording)
    realistic = [True]
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=realistic[0]))
    model = HumanModel(actuation="muscles")
    muscle_settings = PredictSettings.for_muscles(collocation=CollocationSettings(nodes=12))
    best = predict(model, SPEED, settings=muscle_settings, processes=1)
    assert MUSCLE_DEFAULT_STARTS == ("torque_prediction", "normative")
    assert guesses[:2] == list(DEFAULT_STARTS) and isinstance(guesses[2], Gait) and guesses[3:] == ["normative"]
    twin = bodies[0]
    assert twin.actuation == "torques" and twin.toes and all(b is model for b in bodies[2:])
    assert {k: v for k, v in twin.to_dict().items() if k != "actuation"} == \
        {k: v for k, v in model.to_dict().items() if k != "actuation"}
    assert settings_seen[0] == PredictSettings(collocation=muscle_settings.collocation)
    assert list(best.solver["starts"]) == [NAMED_STARTS["torque_prediction"], NORMATIVE_STARTS["normative"]]
    assert best.solver["start"] == best.solver["initial_guess"] == "torque-driven prediction"
    realistic[0] = False  # the twin's fallback and restarts too, then the muscle body's fallback
    guesses.clear()
    predict_best(model, SPEED, settings=muscle_settings, processes=1, fallback_restarts=0)
    twin_solves = 3 + module.FALLBACK_RESTARTS
    assert guesses[2:3] == list(FALLBACK_STARTS) and isinstance(guesses[twin_solves], Gait)
    assert guesses[twin_solves + 1:] == ["normative", *MUSCLE_FALLBACK_STARTS]
    with pytest.raises(InputError, match=r"starts\[0\]"):
        predict_best(model, SPEED, ["torque"], processes=1)


def test_predict_by_default_is_the_multi_start_of_the_cli_and_the_study(monkeypatch):
    """predict(model, speed) solves what predict_best's defaults solve (DEFAULT_STARTS; the
    fallback start and FALLBACK_RESTARTS restarts when the kept gait fails validation) and keeps
    the lowest J; predict_best needs no starts; restarts with an initial_guess are refused."""
    module, guesses = _stand_in_solves(monkeypatch, lambda start, solves: 2.0 if start == "normative" else 1.0)
    model = HumanModel()
    realistic = [True]
    monkeypatch.setattr(module, "validate", lambda gait: SimpleNamespace(passed=realistic[0]))
    gait = predict(model, SPEED, processes=1)
    assert guesses == list(DEFAULT_STARTS)
    assert gait.solver["start"] == "normative tracking, free trunk" and gait.solver["objective_nlp"] == 1.0
    guesses.clear()
    assert predict_best(model, SPEED, processes=1).solver["starts"] == gait.solver["starts"]
    assert guesses == list(DEFAULT_STARTS)
    realistic[0] = False
    guesses.clear()
    failing = predict(model, SPEED, processes=1)
    assert guesses[:3] == [*DEFAULT_STARTS, *FALLBACK_STARTS]
    assert len(guesses) == 3 + module.FALLBACK_RESTARTS and all(isinstance(g, Gait) for g in guesses[3:])
    assert len(failing.solver["starts"]) == 3 + module.FALLBACK_RESTARTS
    with pytest.raises(InputError, match="restarts"):
        predict(model, SPEED, initial_guess="normative", restarts=1)
