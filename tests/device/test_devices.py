"""Device kinds beyond the band: rotary springs (two- and one-sided, clutched), clutched bands,
clutch rules and gait events, several devices at once, their records, descriptions and OpenSim
elements; and every kind in the gait NLP at a fixed motion (no solve).

Physics checks: zero stiffness changes nothing; generalized forces are minus the gradient of the
stored energy (central differences); the protocol's share equals an independent evaluation as
external loads through the inverse dynamics; the clutch locks at engagement; the NLP's dynamics
with the devices equal the fixed-motion evaluation, and the bands' NLP dynamics are the band
implementation's operation for operation.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import replace
from types import SimpleNamespace

import casadi as ca
import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.device import Spring, assist
from walkassist.device.clutch import (
    AngleWindow,
    EventWindow,
    PhaseWindow,
    engagement,
    gait_events,
    rule_from_record,
    value_at_phase,
)
from walkassist.device.clutched import ClutchedBand
from walkassist.device.describe import build_devices, check_descriptions
from walkassist.device.protocol import frame_phase
from walkassist.device.rotary import RotarySpring
from walkassist.device.spring import SMOOTH_WIDTH_M, SPRING_PARAMETERS, spring_geometry, spring_share
from walkassist.device.variables import device_from_record, device_share, spring_layout
from walkassist.errors import InputError
from walkassist.gait import CollocationSettings
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.gait.nlp.collocation import HalfCycleProblem, Trajectory, _stacked_dynamics
from walkassist.gait.nlp.devices import LOCK_VARIABLES

NODES = 20


@pytest.fixture(scope="module")
def model():
    return HumanModel()


@pytest.fixture(scope="module")
def gait(model):
    """Left/right symmetric, one frame per node of a NODES-interval half cycle (and its mirror)."""
    return synthetic_gait(model, 1.3, frames=2 * NODES + 1, seed=3)


def _kinds():
    """One device of every kind (right leg), with numbers that make each carry load on the synthetic gait."""
    return {
        "band": Spring("band_r", "thigh_r", (0.03, -0.3), "pelvis", (0.08, 0.0), 5000.0, 0.30),
        "rotary_both": RotarySpring("hip_r", "hip_flexion_r", 80.0, 0.1, "both"),
        "rotary_above": RotarySpring("ankle_r", "ankle_angle_r", 250.0, 0.02, "above"),
        "rotary_below": RotarySpring("knee_r", "knee_angle_r", 40.0, -0.4, "below"),
        "rotary_clutched": RotarySpring("exo_r", "ankle_angle_r", 150.0, None, "above", PhaseWindow(0.1, 0.62, 0.04)),
        "clutched_band": ClutchedBand("cband_r", "thigh_r", (0.03, -0.3), "pelvis", (0.08, 0.0), 5000.0,
                                      PhaseWindow(0.3, 0.8, 0.03)),
    }


KINDS = list(_kinds())


# ---------------------------------------------------------------------------- invariants
@pytest.mark.parametrize("kind", KINDS)
def test_zero_stiffness_changes_nothing(gait, kind):
    device = _kinds()[kind]
    loaded = assist(gait, [device, device.mirror()])
    assert np.abs(loaded.moments - gait.moments).max() > 0.05  # with stiffness it carries load (N m)
    zero = device.with_stiffness(0.0)
    for width in (None, SMOOTH_WIDTH_M):
        assisted = assist(gait, [zero, zero.mirror()], width=width)
        np.testing.assert_allclose(assisted.moments, gait.moments, rtol=0.0, atol=1e-12)
        assert assisted.objective == pytest.approx(gait.objective, abs=1e-12)


@pytest.mark.parametrize("kind", KINDS)
def test_share_equals_external_loads_through_the_inverse_dynamics(model, gait, kind):
    """The protocol's generalized-force form against the device as point forces and pure moment
    pairs on the bodies, through the Newton-Euler recursion."""
    devices = [_kinds()[kind]]
    devices.append(devices[0].mirror())
    assisted = assist(gait, devices)
    loads = [f for d in assisted.springs for f in d.external_loads(gait)]
    independent = model.inverse_dynamics(gait.q, gait.qd, gait.qdd, external_forces=loads, ground_contact=True)
    np.testing.assert_allclose(assisted.moments, independent, rtol=0.0, atol=1e-9)
    np.testing.assert_allclose(assisted.moments[:, :3], gait.moments[:, :3], rtol=0.0, atol=1e-9)  # pelvis rows


def _energy(model, device, q_frame):
    """Stored energy of an unclutched device at one configuration (exact law), J."""
    q = [np.array([x]) for x in q_frame]
    if isinstance(device, Spring):
        length, _, _ = spring_geometry(model, device.body1, device.point1, device.body2, device.point2, q)
        return 0.5 * device.stiffness * max(float(length[0]) - device.resting_length, 0.0) ** 2
    if isinstance(device, ClutchedBand):
        length, _, _ = spring_geometry(model, device.body1, device.point1, device.body2, device.point2, q)
        return 0.5 * device.stiffness * max(float(length[0]) - device.lock_length, 0.0) ** 2
    s = float(q[model.coordinate_names.index(device.coordinate)][0]) - device.rest_angle
    s = {"both": s, "above": max(s, 0.0), "below": min(s, 0.0)}[device.acts]
    return 0.5 * device.stiffness * s * s


@pytest.mark.parametrize("kind", KINDS)
def test_generalized_forces_are_minus_the_energy_gradient(model, gait, kind, rng):
    """``Q = -e dE/dq`` (``e`` the clutch's engagement, frozen at the frame's phase), central
    differences of the stored energy at seeded frames."""
    device = _kinds()[kind].on(gait)
    state = device.state(gait)
    phase = frame_phase(gait)
    for frame in rng.choice(len(gait.time) - 1, 6, replace=False):
        e = 1.0 if getattr(device, "clutch", None) is None else float(engagement(
            phase[frame], *device.clutch.numbers))
        q0 = gait.q[frame]
        gradient = np.zeros(len(q0))
        for i in range(3, len(q0)):
            step = np.zeros(len(q0))
            step[i] = 1e-6
            gradient[i] = (_energy(model, device, q0 + step) - _energy(model, device, q0 - step)) / 2e-6
        np.testing.assert_allclose(state.generalized_forces[frame], -e * gradient, rtol=0.0, atol=1e-5)


def test_nlp_law_derivatives_match_finite_differences(model, gait, rng):
    """The CasADi Jacobian (d share / d q) of every kind's smooth law, at a node of the synthetic
    gait, against central differences of the same law evaluated in NumPy."""
    devices = [d.on(gait) for d in _kinds().values()]
    layouts = tuple(d.layout for d in devices)
    numbers = np.concatenate([d.parameters for d in devices])
    q = ca.SX.sym("q", len(model.coordinate_names))
    phase = 0.3
    share = ca.vertcat(*device_share(model, layouts, numbers, [q[i] for i in range(q.shape[0])], None, phase))
    jacobian = ca.Function("j", [q], [ca.jacobian(share, q)])
    for frame in rng.choice(len(gait.time), 3, replace=False):
        q0 = gait.q[frame]
        numeric = np.zeros((len(q0), len(q0)))
        for i in range(len(q0)):
            step = np.zeros(len(q0))
            step[i] = 1e-6
            plus = device_share(model, layouts, numbers, list((q0 + step)[:, None]), None, phase)
            minus = device_share(model, layouts, numbers, list((q0 - step)[:, None]), None, phase)
            numeric[:, i] = (np.ravel(np.array(plus, dtype=float)) - np.ravel(np.array(minus, dtype=float))) / 2e-6
        np.testing.assert_allclose(jacobian(q0).full(), numeric, rtol=1e-6, atol=1e-4)


# ---------------------------------------------------------------------------- clutch
def test_engagement_window_is_zero_outside_one_inside_and_smooth():
    window = PhaseWindow(0.9, 0.4, 0.05)  # wraps past the end of the cycle
    phase = np.linspace(-1.0, 2.0, 30001)
    e = engagement(phase, *window.numbers)
    inside = ((phase % 1.0) >= 0.95) | ((phase % 1.0) <= 0.35)
    outside = ((phase % 1.0) > 0.4) & ((phase % 1.0) < 0.9)
    assert np.all(e[inside] == 1.0) and np.all(e[outside] == 0.0)
    assert np.all((e >= 0.0) & (e <= 1.0 + 1e-12))  # the quintic rounds to 1 + 2e-16 just below 1
    step = phase[1] - phase[0]
    slope = np.diff(e) / step
    # C1 with a bounded second derivative: max |S''| = 10 sqrt(3) / 3 of the quintic, over w^2
    assert np.abs(np.diff(slope)).max() <= 1.01 * 10 * math.sqrt(3) / 3 / 0.05**2 * step
    with pytest.raises(InputError) as caught:
        PhaseWindow(0.1, 0.15, 0.04)
    assert caught.value.field == "clutch.width"
    with pytest.raises(InputError) as caught:
        PhaseWindow(1.2, 0.5)
    assert caught.value.field == "clutch.engage"


def test_the_clutch_locks_the_length_and_angle_at_engagement(model, gait):
    for device in (_kinds()["clutched_band"], _kinds()["rotary_clutched"]):
        for side_device in (device, device.mirror()):
            worn = side_device.on(gait)
            state = worn.state(gait)
            lock = worn.lock_length if isinstance(worn, ClutchedBand) else worn.rest_angle
            assert lock == pytest.approx(value_at_phase(gait, worn.leg, worn.clutch.engage, state.quantity), abs=1e-15)
            # at the engagement instant the exact law carries no load: the lock is the length then
            t = ((worn.clutch.engage + (0.5 if worn.leg == "l" else 0.0)) % 1.0) * gait.stride_time
            assert np.interp(t, gait.time, state.quantity) == pytest.approx(lock, abs=1e-15)
            # disengaged: nothing on any coordinate
            off = engagement(frame_phase(gait) - (0.5 if worn.leg == "l" else 0.0), *worn.clutch.numbers) == 0.0
            assert off.any() and np.all(state.generalized_forces[off] == 0.0)


def _event_gait(model):
    """A gait-like object with piecewise-linear contact forces (kinks at frames), so that the
    crossings of 20 N by linear interpolation are known exactly: right heel loaded from 0 to
    0.30, forefoot from 0.08 to 0.60 (foot flat at 0.08 + 0.02 * 20/520, toe-off at 0.60 - ...)."""
    phase = np.linspace(0.0, 1.0, 101)

    def tent(start, end, peak=520.0, ramp=0.02):
        return np.interp(phase, [0, start, start + ramp, end - ramp, end, 1], [0, 0, peak, peak, 0, 0])

    heel, toe = tent(0.0, 0.30), tent(0.08, 0.60)
    heel[0] = heel[-1] = 20.0 + 1e-9  # the leg's initial contact at t = 0, as a predicted gait's
    forces = {"r_heel": np.column_stack([0 * phase, heel]), "r_toe": np.column_stack([0 * phase, toe])}
    shift = np.concatenate([np.arange(50, 100), np.arange(0, 51)])
    forces.update({"l_heel": forces["r_heel"][shift], "l_toe": forces["r_toe"][shift]})
    q = np.zeros((101, len(model.coordinate_names)))
    q[:, model.coordinate_names.index("ankle_angle_r")] = 0.2 * np.sin(2 * np.pi * phase)
    return SimpleNamespace(model=model, time=1.1 * phase, q=q, qd=0 * q, contact_forces=forces)


def test_gait_events_from_contact_forces_and_rules_resolved_on_them(model):
    gait = _event_gait(model)
    crossing = 0.02 * 20.0 / 520.0
    expected = {"heel_strike": 0.0, "foot_flat": 0.08 + crossing, "heel_off": 0.30 - crossing,
                "toe_off": 0.60 - crossing}
    for side in ("r", "l"):
        events = gait_events(gait, side)
        for name, value in expected.items():
            distance = abs(events[name] - value)
            assert min(distance, 1.0 - distance) < 1e-9, (side, name)
    window = EventWindow("foot_flat", "toe_off", 0.02).resolve(gait, "r")
    assert (window.engage, window.release) == pytest.approx((0.08 + crossing, 0.60 - crossing), abs=1e-12)
    # angle rule: sin above 0.1 rad between phases asin(0.5)/(2 pi) and 1/2 - that
    angle = AngleWindow("ankle_angle_r", 0.1, "above", 0.02).resolve(gait, "r")
    start = math.asin(0.5) / (2 * math.pi)
    assert (angle.engage, angle.release) == pytest.approx((start, 0.5 - start), abs=2e-4)  # linear between frames
    with pytest.raises(InputError) as caught:
        gait_events(SimpleNamespace(contact_forces={"r_measured": np.zeros((3, 2))}), "r")
    assert caught.value.field == "gait.contact_forces"


# ---------------------------------------------------------------------------- several devices, records
def test_several_devices_add_up(gait):
    devices = [d for d in _kinds().values() for d in (d, d.mirror())]
    together = assist(gait, devices)
    alone = sum(assist(gait, [d]).moments - gait.moments for d in devices)
    np.testing.assert_allclose(together.moments - gait.moments, alone, rtol=0.0, atol=1e-9)


@pytest.mark.parametrize("kind", KINDS)
def test_records_round_trip_and_mirror_twice_is_itself(gait, kind):
    device = _kinds()[kind]
    for d in (device, device.on(gait)):
        assert device_from_record(d.record()) == d
        assert d.mirror().mirror() == d
        assert d.mirror().layout == d.layout.mirror()


def test_the_nlp_set_must_be_mirror_symmetric(model, gait):
    worn = [d.on(gait) for d in _kinds().values()]
    for i, device in enumerate(worn):
        with pytest.raises(InputError) as caught:
            spring_layout(model, [device])
        assert caught.value.field == "device[0]"
        other = device.with_stiffness(device.stiffness + 1.0).mirror()
        with pytest.raises(InputError):
            spring_layout(model, [device, other])
    with pytest.raises(InputError) as caught:
        spring_layout(model, [RotarySpring("x", "hip_flexion_r", 1.0).with_stiffness(1.0),
                              replace(RotarySpring("x", "hip_flexion_r", 1.0), coordinate="elbow_r")])
    assert caught.value.field == "device[1].joint"
    unresolved = _kinds()["rotary_clutched"]
    with pytest.raises(InputError) as caught:
        spring_layout(model, [unresolved, unresolved.mirror()])
    assert caught.value.field == "exo_r.clutch"


def test_rule_records_round_trip():
    for rule in (PhaseWindow(0.1, 0.6, 0.03), EventWindow("heel_strike", "heel_off", 0.05),
                 AngleWindow("hip_flexion_r", -0.1, "below", 0.02)):
        assert rule_from_record(rule.record()) == rule


# ---------------------------------------------------------------------------- descriptions
def test_descriptions_build_mirrored_devices(model, gait):
    exo = {"name": "exo", "kind": "rotary", "joint": "ankle_angle", "stiffness_N_m_per_rad": 50.0, "acts": "above",
           "clutch": {"engage": "foot_flat", "release": "toe_off", "width_pct": 2.0}}
    right, left = build_devices(model, exo)
    assert right == RotarySpring("exo_r", "ankle_angle_r", 50.0, None, "above", EventWindow("foot_flat", "toe_off"))
    assert left == right.mirror()
    band = {"name": "hip", "kind": "band", "u1": 0.45, "v1_m": 0.03, "u2": 0.7, "v2_m": 0.03,
            "stiffness_N_per_m": 5000.0, "d_s": -0.5}
    spring_r, spring_l = build_devices(model, band, gait, stiffness=2000.0)
    assert (spring_r.body1, spring_r.body2, spring_r.stiffness) == ("thigh_r", "pelvis", 2000.0)
    assert spring_l.body1 == "thigh_l"
    lumbar = build_devices(model, {"name": "back", "kind": "rotary", "joint": "lumbar_extension",
                                   "stiffness_N_m_per_rad": 30.0, "rest_angle_deg": 0.0})
    assert len(lumbar) == 1 and lumbar[0].name == "back"  # its own mirror: one device
    one_leg = build_devices(model, {**exo, "legs": "left"})
    assert [d.name for d in one_leg] == ["exo_l"]


BAD_DESCRIPTIONS = [
    ({"name": "x", "kind": "spring"}, "devices[0].kind"),
    ({"name": "x", "kind": "rotary", "joint": "ankle_angle", "stiffness_N_m_per_rad": -5.0, "rest_angle_deg": 0.0},
     "devices[0].stiffness_N_m_per_rad"),
    ({"name": "x", "kind": "band", "u1": 0.45, "v1_m": 0.0, "u2": 0.7, "v2_m": 0.0, "stiffness_N_per_m": -1.0,
      "d_s": 0.0}, "devices[0].stiffness_N_per_m"),
    ({"name": "x", "kind": "rotary", "joint": "elbow", "stiffness_N_m_per_rad": 5.0, "rest_angle_deg": 0.0},
     "devices[0].joint"),
    ({"name": "x", "kind": "rotary", "joint": "ankle_angle", "stiffness_N_m_per_rad": 5.0,
      "clutch": {"engage_pct": 110.0, "release_pct": 50.0}}, "devices[0].clutch.engage_pct"),
    ({"name": "x", "kind": "rotary", "joint": "ankle_angle", "stiffness_N_m_per_rad": 5.0,
      "clutch": {"engage_pct": 10.0, "release_pct": -5.0}}, "devices[0].clutch.release_pct"),
    ({"name": "x", "kind": "rotary", "joint": "ankle_angle", "stiffness_N_m_per_rad": 5.0,
      "clutch": {"engage": "heel_contact", "release": "toe_off"}}, "devices[0].clutch.engage"),
    ({"name": "x", "kind": "rotary", "joint": "ankle_angle", "stiffness_N_m_per_rad": 5.0, "rest_angle_deg": 0.0,
      "clutch": {"engage": "foot_flat", "release": "toe_off"}}, "devices[0].rest_angle_deg"),
    ({"name": "x", "kind": "clutched_band", "body1": "thigh_r", "point1_m": [0.0, -0.2], "body2": "arm",
      "point2_m": [0.0, 0.0], "stiffness_N_per_m": 100.0, "clutch": {"engage_pct": 10.0, "release_pct": 50.0}},
     "devices[0].body2"),
    ({"name": "x", "kind": "rotary", "joint": "ankle_angle", "stiffness_N_m_per_rad": 5.0, "rest_angle_deg": 0.0,
      "colour": "red"}, "devices[0].colour"),
]


@pytest.mark.parametrize("record, field", BAD_DESCRIPTIONS)
def test_bad_descriptions_are_one_line_errors_naming_the_key(model, record, field):
    with pytest.raises(InputError) as caught:
        build_devices(model, record)
    assert caught.value.field == field
    assert "\n" not in str(caught.value)


def test_device_names_must_be_distinct():
    record = {"name": "x", "kind": "rotary", "joint": "hip_flexion", "stiffness_N_m_per_rad": 5.0,
              "rest_angle_deg": 0.0}
    with pytest.raises(InputError) as caught:
        check_descriptions([record, dict(record)])
    assert caught.value.field == "devices[1].name"


# ---------------------------------------------------------------------------- OpenSim elements
def test_opensim_elements(model):
    two = RotarySpring("hip_r", "hip_flexion_r", 80.0, 0.1, "both").opensim_force(model)
    assert two.tag == "SpringGeneralizedForce"
    assert (two.findtext("coordinate"), float(two.findtext("stiffness")), float(two.findtext("rest_length"))) == \
        ("hip_flexion_r", 80.0, 0.1)
    one = RotarySpring("ankle_r", "ankle_angle_r", 250.0, 0.02, "above").opensim_force(model)
    assert one.tag == "ExpressionBasedCoordinateForce" and "max(0,q-(" in one.findtext("expression")
    for device in (_kinds()["rotary_clutched"], _kinds()["clutched_band"]):
        note = device.opensim_force(model)
        assert note.tag is ET.Comment and "not exported" in note.text


# ---------------------------------------------------------------------------- in the gait NLP
def test_bands_dynamics_are_the_band_implementations_operation_for_operation(model, rng):
    """The NLP's dynamics function with bands, built through the device protocol, is the one built
    from :func:`spring_share` (how it was built before there were other kinds): same instructions,
    same numbers bit for bit."""
    bodies = (("thigh_r", "pelvis"), ("thigh_l", "pelvis"), ("shank_r", "foot_r"), ("shank_l", "foot_l"))
    n_q, n_theta = len(model.coordinate_names), len(SPRING_PARAMETERS) * len(bodies)
    z = ca.SX.sym("z", 3 * n_q + n_theta)
    tau, grf = model.casadi_dynamics()(z[:n_q], z[n_q:2 * n_q], z[2 * n_q:3 * n_q])
    theta = z[3 * n_q:]
    share = spring_share(model, bodies, [theta[i] for i in range(n_theta)], [z[i] for i in range(n_q)], SMOOTH_WIDTH_M)
    reference = ca.Function("dynamics", [z], [ca.vertcat(tau + ca.vertcat(*share), grf)], ["z"], ["tau_grf"])
    built = _stacked_dynamics(model, bodies)
    assert str(built) == str(reference) and built.n_instructions() == reference.n_instructions()
    for _ in range(3):
        point = rng.normal(size=reference.size1_in(0))
        assert np.array_equal(built(point).full(), reference(point).full())


def _half(gait) -> Trajectory:
    return Trajectory(gait.q[:NODES + 1], gait.qd[:NODES + 1], gait.qdd[:NODES + 1], gait.stride_time / 2)


@pytest.fixture(scope="module")
def plain_tau(model, gait):
    plain = HalfCycleProblem(model, 1.3, CollocationSettings(nodes=NODES))
    return plain.evaluate(plain.tau, _half(gait)).T


@pytest.mark.parametrize("devices", [["rotary_clutched", "rotary_below"], ["clutched_band", "band", "rotary_both"]])
def test_the_nlp_dynamics_with_devices_equal_the_fixed_motion_evaluation(model, gait, plain_tau, devices):
    """At the nodes of a fixed motion the NLP's human moments are ``assist``'s with the smooth laws,
    the locks' initial values are the clutches' locks on that motion (an engagement at 0.3 of the
    right leg's cycle for the clutched band, whose left twin engages at 0.8 of the right leg's), and
    zero stiffness gives the plain NLP's moments."""
    worn = [d.on(gait) for name in devices for d in (_kinds()[name], _kinds()[name].mirror())]
    layouts, numbers = spring_layout(model, worn)
    problem = HalfCycleProblem(model, 1.3, CollocationSettings(nodes=NODES), spring_bodies=layouts)
    parameters = {"springs": numbers}
    tau = problem.evaluate(problem.tau, _half(gait), parameters).T
    assisted = assist(gait, worn, width=SMOOTH_WIDTH_M)
    assert np.abs(assisted.moments - gait.moments).max() > 1.0
    np.testing.assert_allclose(tau, assisted.moments[:NODES + 1], rtol=0.0, atol=1e-9)
    locks = problem.evaluate(problem.variable(LOCK_VARIABLES), _half(gait), parameters).ravel()
    expected = [d.parameters[d.layout.lock_index] for d in worn if d.layout.lock_index is not None]
    np.testing.assert_allclose(locks, expected, rtol=0.0, atol=1e-12)
    zero_numbers = np.concatenate([d.with_stiffness(0.0).parameters for d in worn])
    zero = problem.evaluate(problem.tau, _half(gait), {"springs": zero_numbers}).T
    np.testing.assert_allclose(zero, plain_tau, rtol=0.0, atol=1e-12)
