"""Bad input to the body model raises InputError naming the argument, the value and what is allowed."""

import numpy as np
import pytest

from walkassist import ContactParameters, HumanModel, PointForce
from walkassist.errors import InputError

N = len(HumanModel.coordinate_names)


def _state(frames=3):
    q = np.zeros((frames, N))
    q[:, HumanModel.coordinate_names.index("pelvis_ty")] = 0.9
    return q, np.zeros((frames, N)), np.zeros((frames, N))


def _raises(call, field, value_text):
    """``call()`` raises InputError whose field and message name ``field`` and ``value_text``."""
    with pytest.raises(InputError) as info:
        call()
    message = str(info.value)
    assert field in info.value.field and field in message, message
    assert value_text in message, message
    assert info.value.allowed and info.value.allowed in message
    return info.value


@pytest.mark.parametrize("name", ["height", "mass"])
@pytest.mark.parametrize("value, text", [(-1.70, "-1.7"), (0.0, "0.0"), (float("nan"), "nan"), (float("inf"), "inf"),
                                         (True, "True"), ("1.70", "'1.70'"), (None, "None"), ([1.7], "[1.7]"),
                                         (1e3, "1000.0"), (1.0, "1.0")])
def test_non_physical_body_size_is_rejected(name, value, text):
    _raises(lambda: HumanModel(**{name: value}), name, text)


@pytest.mark.parametrize("height, mass", [(1.40, 35.0), (2.10, 150.0), (np.float64(1.8), np.int64(80))])
def test_body_sizes_at_the_limits_are_accepted(height, mass):
    model = HumanModel(height=height, mass=mass)
    assert model.height == float(height) and model.mass == float(mass)


@pytest.mark.parametrize("value", [-9.81, float("nan"), 100.0, "g"])
def test_bad_gravity_is_rejected(value):
    _raises(lambda: HumanModel(gravity=value), "gravity", repr(value))


def test_bad_contact_argument_is_rejected():
    _raises(lambda: HumanModel(contact={"stiffness": 1e6}), "contact", "stiffness")


@pytest.mark.parametrize("field, value", [("stiffness", -1e6), ("stiffness", 0.0), ("stiffness", float("nan")),
                                          ("stiffness", True), ("stiffness", "1e6"), ("exponent", float("inf")),
                                          ("damping", -1.0), ("damping", float("nan")), ("friction", -0.1),
                                          ("damping_depth", 0.0), ("slip_velocity", -0.05),
                                          ("penetration_smoothing", 0.0), ("force_smoothing", -10.0)])
def test_non_physical_contact_parameters_are_rejected(field, value):
    _raises(lambda: ContactParameters(**{field: value}), f"contact.{field}", repr(value))


@pytest.mark.parametrize("points, text", [((), "()"), ((("heel", 0.0), ("heel", 0.8)), "heel"),
                                          ((("toe", 1.2),), "1.2"), ((("toe", float("nan")),), "nan"),
                                          ((("toe", "front"),), "front")])
def test_bad_contact_points_are_rejected(points, text):
    _raises(lambda: ContactParameters(points=points), "contact.points", text)


@pytest.mark.parametrize("argument", ["q", "qd", "qdd"])
@pytest.mark.parametrize("shape", [(3, 10), (3, 12), (2, 3, N), (N + 1,), ()])
def test_wrong_state_shapes_are_rejected(model, argument, shape):
    state = dict(zip(("q", "qd", "qdd"), _state()))
    state[argument] = np.zeros(shape)
    _raises(lambda: model.inverse_dynamics(**state), argument, f"shape {shape}")


@pytest.mark.parametrize("argument", ["qd", "qdd"])
def test_frame_count_mismatch_is_rejected(model, argument):
    state = dict(zip(("q", "qd", "qdd"), _state()))
    state[argument] = np.zeros((4, N))
    _raises(lambda: model.inverse_dynamics(**state), argument, "4 frames")


@pytest.mark.parametrize("argument", ["q", "qd", "qdd"])
@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_non_finite_states_are_rejected_with_their_position(model, argument, bad):
    state = dict(zip(("q", "qd", "qdd"), _state()))
    state[argument][2, model.coordinate_names.index("knee_angle_l")] = bad
    error = _raises(lambda: model.inverse_dynamics(**state), argument, repr(bad))
    assert error.field == f"{argument}[2, knee_angle_l]"


def test_non_numeric_states_are_rejected(model):
    q, qd, qdd = _state()
    _raises(lambda: model.inverse_dynamics(q.astype(str).astype(object) + "x", qd, qdd), "q", "0.0x")


@pytest.mark.parametrize("call", ["point_kinematics", "point_jacobian"])
def test_unknown_body_names_are_rejected(model, call):
    q, _, _ = _state()
    _raises(lambda: getattr(model, call)("foot", (0.0, 0.0), q), "body", "'foot'")
    with pytest.raises(InputError):
        getattr(model, call)("Foot_R", (0.0, 0.0), q)


def test_bad_point_shape_is_rejected(model):
    q, _, _ = _state()
    _raises(lambda: model.point_kinematics("foot_r", (0.0, 0.0, 0.0), q), "point", "(3,)")
    _raises(lambda: model.point_jacobian("foot_r", np.zeros((4, 2)), q), "point", "(4, 2)")


@pytest.mark.parametrize("load, field, text", [
    (PointForce("arm_r", (0.0, 0.0), (1.0, 0.0)), "body", "'arm_r'"),
    (PointForce("foot_r", (0.0, 0.0, 0.0), (1.0, 0.0)), "external_forces[0].point", "(3,)"),
    (PointForce("foot_r", (0.0, 0.0), np.zeros((5, 2))), "external_forces[0].force", "(5, 2)"),
    (PointForce("foot_r", (0.0, 0.0), (1.0, float("nan"))), "external_forces[0].force", "finite"),
    (PointForce("foot_r", (float("inf"), 0.0), (1.0, 0.0)), "external_forces[0].point", "finite"),
    (PointForce("foot_r", (0.0, 0.0), ("a", "b")), "external_forces[0].force", "'a'"),
    (PointForce("foot_r", (0.0, 0.0), (1.0, 0.0), float("nan")), "external_forces[0].moment", "nan"),
    (PointForce("foot_r", (0.0, 0.0), (1.0, 0.0), np.zeros(5)), "external_forces[0].moment", "(5,)"),
])
def test_bad_point_forces_are_rejected(model, load, field, text):
    q, qd, qdd = _state()
    _raises(lambda: model.inverse_dynamics(q, qd, qdd, external_forces=[load]), field, text)


def test_non_point_force_load_is_rejected(model):
    q, qd, qdd = _state()
    _raises(lambda: model.inverse_dynamics(q, qd, qdd, external_forces=[("foot_r", (0, 0), (1, 0))]),
            "external_forces[0]", "foot_r")


def test_forward_dynamics_checks_tau(model):
    q, qd, _ = _state()
    _raises(lambda: model.forward_dynamics(q, qd, np.zeros((3, 8))), "tau", "(3, 8)")
    bad = np.zeros((3, N))
    bad[0, 0] = float("nan")
    _raises(lambda: model.forward_dynamics(q, qd, bad), "tau[0, pelvis_tx]", "nan")


def test_with_actuation_is_the_same_body_driven_otherwise():
    """Every option of the body (geometry, toes, contact, gravity) is kept; only the actuation changes."""
    body = HumanModel(1.62, 58.0, contact=ContactParameters(friction=0.9), gravity=9.7, lumbar_angle_deg=3.0,
                      trunk_com_angle_deg=-2.0, toes=True, mtp_stiffness=30.0, mtp_damping=1.5, actuation="muscles")
    twin = body.with_actuation("torques")
    assert twin.actuation == "torques"
    assert {**twin.to_dict(), "actuation": "muscles"} == body.to_dict()
    assert twin.with_actuation("muscles").to_dict() == body.to_dict()
