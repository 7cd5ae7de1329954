"""A gait as the start of a prediction at another speed (:func:`walkassist.gait.problems.starts.resample`):
at its own speed the gait's first half itself; at another the same poses at another pace, so that
every point of the body (a foot on the ground too) moves as in the gait, only faster or slower."""

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.gait.problems.starts import resample

NODES = 20


def _points(model):
    """The heel and the forefoot of both feet (body-fixed points, as the contact law's)."""
    return model.casadi_points({f"{label}_{side}": (f"foot_{side}", model.landmarks[f"foot_{side}"][label])
                                for side in "rl" for label in ("heel", "contact_toe")})


def _velocities(model, q, qd) -> np.ndarray:
    points = _points(model)
    return np.array([np.asarray(points(q_k, qd_k)[1]).ravel() for q_k, qd_k in zip(q, qd)])


def test_at_its_own_speed_the_start_is_the_gaits_first_half_bit_for_bit():
    model = HumanModel()
    gait = synthetic_gait(model, speed=1.3, seed=1)
    start = resample(gait, NODES, 1.3, (0.6, 2.0))
    phases = np.linspace(0.0, 0.5 * gait.stride_time, NODES + 1)
    tx = model.coordinate_names.index("pelvis_tx")
    for ours, theirs in ((start.q, gait.q), (start.qd, gait.qd), (start.qdd, gait.qdd)):
        expected = np.column_stack([np.interp(phases, gait.time, column) for column in theirs.T])
        if ours is start.q:
            expected[:, tx] -= expected[0, tx]  # the pelvis's forward position starts at 0
        np.testing.assert_array_equal(ours, expected)
    assert start.half_period == 0.5 * gait.stride_time


@pytest.mark.parametrize("speed", [0.9, 1.1, 1.5])
def test_at_another_speed_every_point_moves_as_in_the_gait_at_another_pace(speed):
    """Same stride length, stride time times 1.3 / speed: each contact point's velocity at a phase is
    the gait's at that phase times the pace ratio, so a foot at rest on the ground stays at rest
    (scaling the pelvis's forward motion alone slides it at (speed / 1.3 - 1) x speed), and the
    pelvis travels speed x half in the half cycle, the step of the symmetry condition."""
    model = HumanModel()
    gait = synthetic_gait(model, speed=1.3, seed=1)
    start = resample(gait, NODES, speed, (0.6, 2.0))
    rate = speed / 1.3
    assert start.half_period == pytest.approx(0.5 * gait.stride_time / rate, rel=1e-15)
    source = resample(gait, NODES, 1.3)
    np.testing.assert_allclose(_velocities(model, start.q, start.qd), rate * _velocities(model, source.q, source.qd),
                               rtol=0, atol=1e-12)
    np.testing.assert_allclose(start.qdd, rate**2 * source.qdd, rtol=0, atol=1e-12)
    tx = model.coordinate_names.index("pelvis_tx")
    end = np.interp(start.half_period * rate, gait.time, gait.q[:, tx]) - gait.q[0, tx]
    assert start.q[-1, tx] == pytest.approx(end) and end == pytest.approx(speed * start.half_period, rel=0.05)


def test_beyond_the_stride_time_bounds_the_pelvis_takes_the_rest_of_the_speed_change():
    """From 1.3 to 0.7 m/s the stretched stride would be 1.86 x the gait's: held at the bound, the
    forward motion is scaled for the rest, so that the start still travels at 0.7 m/s on average."""
    model = HumanModel()
    gait = synthetic_gait(model, speed=1.3, seed=1)
    bounds = (0.6, 1.5)
    start = resample(gait, NODES, 0.7, bounds)
    assert 0.5 * gait.stride_time * 1.3 / 0.7 > 0.5 * bounds[1] and start.half_period == 0.5 * bounds[1]
    tx = model.coordinate_names.index("pelvis_tx")
    unbounded = resample(gait, NODES, 0.7)
    travelled = unbounded.q[-1, tx] / unbounded.half_period  # the stretched gait's average speed
    assert start.q[-1, tx] / start.half_period == pytest.approx(travelled, rel=1e-12)


def test_a_muscle_driven_gaits_states_keep_their_phases_and_the_tendon_force_rate_its_pace():
    """The muscle variables at the same phases; the tendon force rate, a time derivative, times the
    pace ratio (the activation and excitation are states and controls, not rates)."""
    from walkassist.gait import Gait

    body = HumanModel(actuation="muscles")
    gait = synthetic_gait(body, 1.3, seed=2)
    rng = np.random.default_rng(3)
    states = {name: rng.uniform(0.05, 0.9, size=(gait.time.size, len(body.muscles.muscle_names)))
              for name in ("activation", "tendon_force", "tendon_force_rate", "excitation", "activation_rate")}
    gait = Gait.from_motion(body, 1.3, gait.time, gait.q, gait.qd, gait.qdd, muscle_states=states)
    same, faster = resample(gait, NODES, 1.3), resample(gait, NODES, 1.5, (0.6, 2.0))
    for name in ("activation", "tendon_force", "excitation"):
        np.testing.assert_array_equal(faster.extra[name], same.extra[name])
    np.testing.assert_allclose(faster.extra["tendon_force_rate"], 1.5 / 1.3 * same.extra["tendon_force_rate"],
                               rtol=1e-15)
    phases = np.linspace(0.0, 0.5 * gait.stride_time, NODES + 1)
    np.testing.assert_array_equal(same.extra["activation"][0], np.interp(phases, gait.time, states["activation"][:, 0]))
