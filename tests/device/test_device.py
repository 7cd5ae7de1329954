"""The spring device: u-v map, spring law, generalized forces and the assisted inverse dynamics."""

import numpy as np
import pytest

from walkassist.device import (
    Design,
    DesignSpace,
    Spring,
    assist,
    assist_design,
    external_force_pair,
    spring_state,
    springs_for_design,
    tension,
)
from walkassist.device.design_space import BANDS, band_of
from walkassist.errors import InputError
from walkassist.model.power import positive_power


@pytest.fixture(scope="module")
def space(model):
    return DesignSpace(model)


def test_uv_landmarks_and_offsets(model, space):
    marks = model.landmarks
    assert space.point(0.0, 0.0) == ("foot_r", pytest.approx(marks["foot_r"]["toe"]))
    assert space.point(0.1, 0.0)[1] == pytest.approx(tuple(0.5 * (np.array(marks["foot_r"]["toe"])
                                                                  + np.array(marks["foot_r"]["heel"]))))
    # boundaries belong to the proximal band
    assert space.point(0.2, 0.0) == ("shank_r", pytest.approx(marks["shank_r"]["ankle"]))
    assert space.point(0.6, 0.0, "l") == ("pelvis", pytest.approx((0.0, 0.0)))
    assert space.point(1.0, 0.0)[0] == "trunk"
    assert space.point(0.5, 0.0, "l")[0] == "thigh_l"
    # v: dorsal (up) on the foot, anterior (+x) on the upright segments
    (_, p0), (_, p1) = space.point(0.1, 0.0), space.point(0.1, 0.04)
    assert np.subtract(p1, p0) == pytest.approx((0.0, 0.04))
    for u in (0.3, 0.5, 0.7, 0.9):
        (body, p0), (_, p1) = space.point(u, 0.0), space.point(u, -0.03)
        # v is along the axis's anterior normal: +x on the upright segments, tilted with the pelvis's axis
        _, distal, proximal = BANDS[int(u / 0.2)]
        axis = np.subtract(marks[body][proximal], marks[body][distal])
        axis /= np.linalg.norm(axis)
        assert np.subtract(p1, p0) == pytest.approx(tuple(-0.03 * np.array([axis[1], -axis[0]])))
    body, p = space.point(0.37, 0.021)
    assert space.uv(body, p) == pytest.approx((0.37, 0.021))


def test_uv_continuous_at_joint_boundaries(gait, space):
    """At u = 0.4, 0.6, 0.8 and v = 0 the points just below and at the boundary coincide in the ground frame
    (the joint centre); with v != 0 the offset direction turns with the body, so the point jumps."""
    model = gait.model
    for u in (0.4, 0.6, 0.8):
        (b_lo, p_lo), (b_hi, p_hi) = space.point(u - 1e-12, 0.0), space.point(u, 0.0)
        assert b_lo != b_hi
        g_lo = model.point_kinematics(b_lo, p_lo, gait.q)[0]
        g_hi = model.point_kinematics(b_hi, p_hi, gait.q)[0]
        assert np.max(np.abs(g_lo - g_hi)) < 1e-9
    assert band_of([0.0, 0.19999, 0.2, 0.6, 1.0]).tolist() == [0, 0, 1, 3, 4]


@pytest.mark.parametrize("field, kwargs", [
    ("u1", dict(u1=1.2)), ("v2", dict(v2=0.06)), ("v1", dict(v1=float("nan"))),
    ("stiffness", dict(stiffness=-1.0)), ("d_s", dict(d_s=1.5)), ("u2", dict(u2="0.5")),
])
def test_bad_design_names_field(field, kwargs):
    values = dict(u1=0.5, v1=0.0, u2=0.7, v2=0.0, d_s=0.0, stiffness=1000.0) | kwargs
    with pytest.raises(InputError) as err:
        Design(**values)
    assert err.value.field == field


def test_spring_rejects_negative_stiffness():
    with pytest.raises(InputError, match="stiffness"):
        Spring("s", "thigh_r", (0, 0), "pelvis", (0, 0.1), -5.0, 0.2)


def test_tension_law():
    s = np.array([-0.01, 0.0, 0.02])
    assert tension(s, 1000.0).tolist() == pytest.approx([0.0, 0.0, 20.0])
    smooth = tension(s, 1000.0, width=1e-3)
    assert smooth[1] == pytest.approx(1000.0 * 1e-3 * np.log(2.0))
    assert np.all(smooth >= tension(s, 1000.0)) and np.all(smooth - tension(s, 1000.0) <= 1000.0 * 1e-3 * np.log(2))


@pytest.mark.parametrize("design", [Design(0.5, 0.03, 0.7, 0.03, 0.0, 0.0),       # zero stiffness
                                    Design(0.45, 0.02, 0.55, -0.04, -0.5, 8000.0)])  # one body (thigh)
def test_no_effect(gait, design):
    assisted = assist_design(gait, design)
    # dl/dq of a rigid pair is zero up to round-off (1e-17 m)
    np.testing.assert_allclose(assisted.moments, gait.moments, rtol=0, atol=1e-12 * np.max(np.abs(gait.moments)))
    assert assisted.objective == pytest.approx(gait.objective, rel=1e-12)


def test_slack_spring_no_effect(gait):
    right, _ = springs_for_design(gait, Design(0.3, 0.0, 0.9, 0.0, 0.0, 8000.0))
    long = Spring("slack", right.body1, right.point1, right.body2, right.point2, 8000.0,
                  1.01 * spring_state(gait, right).length.max())
    assisted = assist(gait, [long])
    assert np.all(assisted.states[0].force == 0.0)
    np.testing.assert_array_equal(assisted.moments, gait.moments)


@pytest.mark.parametrize("design", [Design(0.5, 0.03, 0.7, 0.03, -0.3, 6000.0),
                                    Design(0.1, 0.02, 0.9, -0.04, -0.9, 3000.0),
                                    Design(0.85, 0.01, 0.3, 0.05, -0.8, 4000.0)])
def test_generalized_forces_equal_external_force_pair(gait, design):
    """tau_human = tau_gait - Q equals the inverse dynamics with the pair applied as external loads."""
    assisted = assist_design(gait, design)
    assert max(np.max(st.force) for st in assisted.states) > 10.0  # the spring is active
    loads = [f for s in assisted.springs for f in external_force_pair(gait, s)]
    tau = gait.model.inverse_dynamics(gait.q, gait.qd, gait.qdd, external_forces=loads, ground_contact=True)
    scale = np.max(np.abs(gait.moments[:, 3:]))
    assert np.max(np.abs(tau - assisted.moments)) < 1e-10 * scale
    # the force pair is internal: pelvis residuals unchanged
    assert np.max(np.abs(assisted.moments[:, :3] - gait.moments[:, :3])) < 1e-9 * np.max(np.abs(gait.moments[:, :3]))
    for st in assisted.states:
        assert np.max(np.abs(st.dl_dq[:, :3])) < 1e-12


def test_spring_power_is_minus_energy_rate(gait):
    """sum_j Q_j qd_j = -F dl/dt = -dE/dt (E = k (l - l_s)^2 / 2, spring always taut)."""
    right, _ = springs_for_design(gait, Design(0.5, 0.04, 0.7, 0.04, 0.0, 5000.0))
    taut = Spring("taut", right.body1, right.point1, right.body2, right.point2, 5000.0,
                  0.9 * spring_state(gait, right).length.min())
    st = spring_state(gait, taut)
    joint_power = np.sum(st.generalized_forces * gait.qd, axis=1)
    np.testing.assert_allclose(joint_power, st.power, rtol=1e-10, atol=1e-10 * np.max(np.abs(st.power)))
    # independent check: finite-difference rate of the stored energy (2nd order, interior frames)
    de_dt = np.gradient(st.energy, gait.time, edge_order=2)
    err = np.max(np.abs(joint_power + de_dt)[5:-5])
    assert err < 2e-3 * np.max(np.abs(joint_power))  # O(dt^2) truncation, dt = T / 120


def test_left_leg_free_length_uses_half_cycle(gait):
    """The synthetic gait is exactly symmetric, so l_initial of the left leg (t = T/2) equals the right one's."""
    right, left = springs_for_design(gait, Design(0.5, 0.03, 0.7, 0.03, 0.2, 5000.0))
    assert left.body1 == "thigh_l" and left.body2 == "pelvis"
    assert left.resting_length == pytest.approx(right.resting_length, rel=1e-9)
    st = spring_state(gait, right)
    assert right.resting_length == pytest.approx(st.length[0] * 1.02, rel=1e-12)


@pytest.mark.parametrize("design", [Design(0.5, 0.03, 0.7, 0.03, -0.3, 6000.0),
                                    Design(0.25, 0.02, 0.1, -0.04, -0.6, 9000.0),
                                    Design(0.85, 0.01, 0.3, 0.05, -0.8, 4000.0)])
def test_passive_spring_saves_at_most_the_negative_work_it_spans(gait, design):
    """A passive spring saves at most the negative joint work it can store.

    Per joint, integral P = integral max(0, P) - integral max(0, -P), exactly for the piecewise-linear
    powers, and the human's power is the gait's minus the power the spring delivers; summed over the
    joints, f_with - neg_with = f_without - neg_without - W_spring, with W_spring the trapezoid of the
    spring power over the cycle (zero for a periodic gait up to discretization). As neg_with >= 0,
    the reduction f_without - f_with is at most neg_without - W_spring: for any passive placement
    the negative work of the spanned joints bounds the saving.
    """
    assisted = assist_design(gait, design)
    period = gait.stride_time
    neg_without = positive_power(gait.time, -gait.powers).sum()
    neg_with = positive_power(gait.time, -assisted.powers).sum()
    spring_work = sum(np.trapezoid(st.power, gait.time) for st in assisted.states) / period
    assert abs(gait.objective - assisted.objective) > 0.01 * gait.objective  # the device acts
    identity = (assisted.objective - neg_with) - (gait.objective - neg_without - spring_work)
    assert abs(identity) < 1e-12 * gait.objective
    assert abs(spring_work) < 1e-6 * gait.objective  # the spring returns what it stores
