"""The toe model: toes hinged to each foot by a passive metatarsophalangeal joint.

* with the toes held at zero the body is the 9-body model (same inertia, same dynamics);
* the passive law, inside the gait problem and in the OpenSim export;
* a coarse predicted gait: converged, the joint's moment is its passive moment at every node, Eq. 2
  counts the actuated joints only, the foot rolls over its toes, and a forward simulation from late
  stance follows it;
* the toe model through the configuration and the gait folder.
"""

import functools
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.gait import (
    CollocationSettings,
    Gait,
    PredictSettings,
    predict,
    track_reference,
)
from walkassist.gait.data.result import CONTACT_THRESHOLD_N
from walkassist.model import JOINT_NAMES
from walkassist.model.power import positive_power

NODES = 30
SPEED = 1.3


@pytest.fixture
def toes() -> HumanModel:
    return HumanModel(toes=True)


def seeded_states(model, rng, frames=40):
    n = len(model.coordinate_names)
    q = rng.uniform(-1.0, 1.0, (frames, n))
    q[:, 1] = rng.uniform(0.7, 1.1, frames)
    return q, rng.normal(0.0, 3.0, (frames, n)), rng.normal(0.0, 30.0, (frames, n))


def test_toes_held_at_zero_give_the_9_body_dynamics(toes, rng):
    """The foot and toes keep de Leva's foot as one rigid body at mtp = 0: mass matrix, centre of
    mass and inverse dynamics of the other coordinates equal the 9-body model's (no contact)."""
    nine = HumanModel()
    q, qd, qdd = seeded_states(toes, rng)
    mtp = [toes.coordinate_names.index(n) for n in ("mtp_angle_r", "mtp_angle_l")]
    for x in (q, qd, qdd):
        x[:, mtp] = 0.0
    tau = toes.inverse_dynamics(q, qd, qdd)[:, :11]
    expected = nine.inverse_dynamics(q[:, :11], qd[:, :11], qdd[:, :11])
    np.testing.assert_allclose(tau, expected, rtol=0, atol=1e-9 * np.abs(expected).max())
    np.testing.assert_allclose(toes.mass_matrix(q)[:, :11, :11], nine.mass_matrix(q[:, :11]), rtol=0, atol=1e-12)
    np.testing.assert_allclose(toes.center_of_mass(q), nine.center_of_mass(q[:, :11]), rtol=0, atol=1e-14)
    assert sum(toes.body_masses.values()) == pytest.approx(toes.mass, rel=1e-14)
    # The toes do move: with the toe joint turned, the dynamics differ.
    q[:, mtp] = 0.5
    assert np.abs(toes.inverse_dynamics(q, qd, qdd)[:, :11] - expected).max() > 1e-3


def test_passive_moment_is_the_spring_damper_law(toes, rng):
    q, qd, _ = seeded_states(toes, rng, 5)
    passive = toes.passive_moments(q, qd)
    for name in ("mtp_angle_r", "mtp_angle_l"):
        j = toes.coordinate_names.index(name)
        np.testing.assert_allclose(passive[:, j], -25.0 * q[:, j] - 2.0 * qd[:, j], rtol=1e-14)
    others = [j for j, n in enumerate(toes.coordinate_names) if not n.startswith("mtp")]
    assert np.all(passive[:, others] == 0.0)
    assert np.all(HumanModel().passive_moments(q[:, :11], qd[:, :11]) == 0.0)


def test_contact_points_beyond_the_joint_ride_on_the_toes(toes):
    assert {(s, n): toes.contact_body(s, n) for s, n, _ in toes.contact_points} == {
        ("r", "heel"): "foot_r", ("r", "toe"): "foot_r", ("r", "tip"): "toes_r",
        ("l", "heel"): "foot_l", ("l", "toe"): "foot_l", ("l", "tip"): "toes_l"}
    q = np.zeros((1, 13))
    tip = toes.point_kinematics("toes_r", dict((n, p) for s, n, p in toes.contact_points if s == "r")["tip"], q)[0]
    heel = toes.point_kinematics("foot_r", toes.landmarks["foot_r"]["heel"], q)[0]
    length = toes.anthropometry.foot.length
    np.testing.assert_allclose(tip - heel, [[1.0 * length, 0.0]], atol=1e-15)


@pytest.mark.parametrize("field, value", [("toes", "yes"), ("mtp_stiffness", -1.0), ("mtp_damping", 50.0)])
def test_bad_toe_options_are_input_errors(field, value):
    with pytest.raises(InputError, match=field):
        HumanModel(**{field: value})


def test_opensim_export_has_the_toe_joints_and_their_passive_springs(toes, tmp_path):
    toes.to_opensim(tmp_path / "model.osim")
    root = ET.parse(tmp_path / "model.osim").getroot()
    joints = {j.get("name") for j in root.iter("PinJoint")} | {j.get("name") for j in root.iter("CustomJoint")}
    assert {"mtp_r", "mtp_l"} <= joints
    springs = {f.findtext("coordinate"): (float(f.findtext("stiffness")), float(f.findtext("viscosity")))
               for f in root.iter("SpringGeneralizedForce")}
    assert springs == {"mtp_angle_r": (25.0, 2.0), "mtp_angle_l": (25.0, 2.0)}


# ---------------------------------------------------------------------------- a predicted gait
@functools.lru_cache(maxsize=None)
def solved() -> Gait:
    model = HumanModel(toes=True)
    collocation = CollocationSettings(nodes=NODES)
    start = track_reference(model, SPEED, collocation=collocation)
    return predict(model, SPEED, settings=PredictSettings(collocation=collocation), initial_guess=start)


@pytest.fixture(scope="module")
def gait() -> Gait:
    return solved()


@pytest.mark.slow
def test_the_toe_joint_carries_only_its_passive_moment(gait):
    model = gait.model
    assert gait.solver["status"] == "Solve_Succeeded"
    assert gait.max_pelvis_residual < 1e-6 * model.mass * model.gravity
    passive = model.passive_moments(gait.q, gait.qd)
    for name in model.passive_coordinate_names:
        j = model.coordinate_names.index(name)
        # The NLP's constraint, at IPOPT's tolerance (scaled by 1 % of body weight x 1 m).
        np.testing.assert_allclose(gait.moments[:, j], passive[:, j], rtol=0, atol=1e-6 * model.mass * model.gravity)
        assert np.abs(passive[:, j]).max() > 1.0, "the toes must be loaded"


@pytest.mark.slow
def test_eq2_counts_the_actuated_joints_only(gait):
    columns = [gait.model.coordinate_names.index(n) for n in JOINT_NAMES]
    expected = positive_power(gait.time, gait.moments[:, columns] * gait.qd[:, columns]).sum()
    assert gait.objective == pytest.approx(expected, rel=1e-12)
    assert list(gait.objective_per_joint) == list(JOINT_NAMES)


@pytest.mark.slow
def test_the_foot_rolls_over_its_toes_before_it_leaves_the_ground(gait):
    """In late stance the ball lifts while the toes still carry load, bent upward. The stance is
    the one that starts the cycle (the last frame may already be the next one's heel strike)."""
    ball = gait.contact_forces["r_toe"][:, 1] > CONTACT_THRESHOLD_N
    tip = gait.contact_forces["r_tip"][:, 1] > CONTACT_THRESHOLD_N
    loaded = gait.foot_force("r")[:, 1] > CONTACT_THRESHOLD_N
    assert loaded[0]
    stance_end = np.flatnonzero(~loaded)[0] - 1
    assert tip[stance_end] and not ball[stance_end]
    mtp = np.degrees(gait.q[stance_end, gait.model.coordinate_names.index("mtp_angle_r")])
    assert 5.0 < mtp < 60.0, mtp


@pytest.mark.slow
def test_forward_simulation_from_late_stance_follows_the_motion(gait):
    """Forward dynamics from 45 % of the cycle (push-off, toes loaded), driven by the actuated
    moments (linear between frames) and the passive toe law on the simulated state, stays on the
    motion for 0.05 s: pelvis within 5 mm."""
    model = gait.model
    nq = len(model.coordinate_names)
    actuated = list(model.joint_columns)
    first = int(round(0.45 * (len(gait.time) - 1)))

    def rhs(t, y):
        y = np.atleast_2d(y)
        tau = model.passive_moments(y[:, :nq], y[:, nq:])
        for j in actuated:
            tau[:, j] = np.interp(t, gait.time, gait.moments[:, j])
        return np.hstack([y[:, nq:], model.forward_dynamics(y[:, :nq], y[:, nq:], tau, ground_contact=True)])

    def jacobian(t, y):
        step = 1e-6 * np.maximum(1.0, np.abs(y))
        f = rhs(t, np.vstack([y, y + np.diag(step)]))
        return ((f[1:] - f[0]) / step[:, None]).T

    frames = np.flatnonzero((gait.time >= gait.time[first]) & (gait.time <= gait.time[first] + 0.05 + 1e-12))
    sol = solve_ivp(lambda t, y: rhs(t, y)[0], (gait.time[frames[0]], gait.time[frames[-1]]),
                    np.concatenate([gait.q[first], gait.qd[first]]), method="Radau", jac=jacobian,
                    t_eval=gait.time[frames], rtol=1e-6, atol=1e-8)
    assert sol.success, sol.message
    pelvis = np.abs(sol.y[:2].T - gait.q[frames, :2]).max()
    assert pelvis < 5e-3, f"pelvis off by {pelvis * 1e3:.2f} mm"


@pytest.mark.slow
def test_a_toe_gait_folder_round_trips(gait, tmp_path):
    gait.save(tmp_path / "g")
    again = Gait.load(tmp_path / "g")
    assert again.model.toes and again.model.coordinate_names == gait.model.coordinate_names
    np.testing.assert_allclose(again.q, gait.q, rtol=0, atol=1e-9)
    assert again.objective == pytest.approx(gait.objective, rel=1e-6)


def test_the_configuration_builds_the_toe_model_with_its_contact_points():
    from walkassist.study.config import ConfigError, default_config, validate_config

    data = default_config().model_dump()
    data["model"]["toes"] = True
    model = validate_config(data).model.human_model()
    assert model.toes and model.contact.points == (("heel", 0.0), ("toe", 0.7), ("tip", 1.0))
    data["model"]["toes"] = "maybe"
    with pytest.raises(ConfigError, match="model.toes"):
        validate_config(data)
