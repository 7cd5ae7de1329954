"""Devices beyond the band in the gait prediction (solves, on ``test_gait``'s coarse mesh): the band's
numbers bit for bit as before the device protocol, zero stiffness is the plain prediction, a clutched
ankle spring's lock is the solution's ankle angle at engagement and its window the solution's events,
another objective than Eq. 2 as the prediction's main term."""

from dataclasses import replace

import numpy as np
import pytest
from tests.gait.test_gait import NODES, SPEED, solved

from walkassist.device import Attachment, Design, assist, springs_for_design
from walkassist.device.clutch import EventWindow, gait_events, value_at_phase
from walkassist.device.objective import Objective, ObjectiveTerm
from walkassist.device.rotary import RotarySpring
from walkassist.device.variables import springs_from_record
from walkassist.gait import CollocationSettings, PredictSettings, predict
from walkassist.gait.problems.predict import CLUTCH_WINDOW_TOLERANCE

pytestmark = pytest.mark.slow

SETTINGS = PredictSettings(collocation=CollocationSettings(nodes=NODES))
#: The band's numbers through the device protocol with the gait NLP of 2026-12-23 (this machine; recorded
#: at the merge of the device kinds with the better-conditioned NLP, whose least-squares stages moved
#: them by 3e-4 relative from the band implementation before the protocol): the plain prediction at
#: 1.3 m/s on 30 intervals from the normative tracking, and the prediction with a 5 kN/m hip band from
#: it. Bit-identical on this machine; compared to 1e-9 relative, since another machine's libraries may
#: order floating-point sums differently (a change of the band's law or of the NLP moves them by far more).
RECORDED = {"plain_J": "0x1.9f92ab3857be9p+1", "device_J": "0x1.9c34544d71ddap+1",
            "device_q_sum": "0x1.439c33d679620p+6", "objective_with_device_W": "0x1.1f42e05d46083p+6"}
EXO = RotarySpring("exo_r", "ankle_angle_r", 150.0, None, "above", EventWindow("foot_flat", "toe_off"))


def test_the_band_gives_the_recorded_numbers():
    model, _, gait = solved()

    def recorded(key):
        return pytest.approx(float.fromhex(RECORDED[key]), rel=1e-9)

    assert gait.solver["objective_nlp"] == recorded("plain_J")
    placement = Attachment(0.45, 0.03, 0.7, 0.03)
    springs = springs_for_design(gait, Design(placement.u1, placement.v1, placement.u2, placement.v2, -0.5, 5000.0))
    with_band = predict(model, SPEED, settings=SETTINGS, initial_guess=gait, device=springs)
    assert with_band.solver["objective_nlp"] == recorded("device_J")
    assert float(np.sum(with_band.q)) == recorded("device_q_sum")
    assert with_band.solver["objective_with_device_W"] == recorded("objective_with_device_W")


def test_a_clutched_spring_of_zero_stiffness_is_the_plain_prediction():
    """Both NLPs solved from the plain optimum return the same J (the device's zero entries change
    the sparsity, not the problem)."""
    model, _, gait = solved()
    plain = predict(model, SPEED, settings=SETTINGS, initial_guess=gait)
    zero = EXO.with_stiffness(0.0)
    with_device = predict(model, SPEED, settings=SETTINGS, initial_guess=gait, device=[zero, zero.mirror()])
    assert abs(with_device.solver["objective_nlp"] - plain.solver["objective_nlp"]) < 1e-8
    np.testing.assert_allclose(with_device.q, plain.q, atol=1e-6)


def test_the_clutched_ankle_spring_locks_at_engagement_and_its_window_is_the_solutions_events():
    model, _, gait = solved()
    assisted_gait = predict(model, SPEED, settings=SETTINGS, initial_guess=gait, device=[EXO, EXO.mirror()])
    worn = springs_from_record(assisted_gait.solver["device"])
    assert [d.name for d in worn] == ["exo_r", "exo_l"]
    events = {side: gait_events(assisted_gait, side) for side in "rl"}
    ankle = model.coordinate_names.index
    for device in worn:
        # the lock is the solution's ankle angle at the engagement (nodes = frames, linear between them)
        angle = assisted_gait.q[:, ankle(device.coordinate)]
        assert device.rest_angle == pytest.approx(value_at_phase(assisted_gait, device.leg, device.clutch.engage,
                                                                 angle), abs=1e-9)
        for phase, event in ((device.clutch.engage, "foot_flat"), (device.clutch.release, "toe_off")):
            distance = abs(phase - events[device.leg][event])
            assert min(distance, 1 - distance) <= CLUTCH_WINDOW_TOLERANCE
    assisted = assist(assisted_gait, worn)
    assert assisted_gait.solver["objective_with_device_W"] == pytest.approx(assisted.objective, rel=1e-12)
    torque = assisted.states[0].load
    assert np.abs(torque).max() > 0.1 * model.mass  # more than 0.1 N m/kg
    column = ankle("ankle_angle_r")  # the spring takes ankle moment off the human
    assert np.abs(assisted.moments[:, column]).max() < np.abs(gait.moments[:, column]).max()


def test_another_objective_as_the_predictions_main_term():
    """The ankles' positive power as the objective (relative to the start's): the solution's is below
    the start's, the plain optimum of Eq. 2."""
    model, _, gait = solved()
    ankles = Objective((ObjectiveTerm("positive_power", ("ankle_angle",)),))
    other = predict(model, SPEED, settings=replace(SETTINGS, design_objective=ankles), initial_guess=gait)
    assert other.solver["settings"]["design_objective"] == ankles.records()
    assert ankles.value(assist(other, ()), gait) < 1.0
