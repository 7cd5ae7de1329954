"""Tracking users' joint-angle data: a predicted gait's own angles are reproduced by a dynamically
consistent gait; bad data files are input errors naming what is wrong."""

import numpy as np
import pytest
from tests.gait.test_gait import NODES, SPEED, assert_small_between_the_nodes, solved

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.formats import write_mot
from walkassist.gait import CollocationSettings, TrackSettings, track
from walkassist.gait.problems.track import TRACKABLE, TRACKED_KINETICS

NAMES = list(HumanModel().coordinate_names)


def write_angles(path, time, q, columns, degrees=True, knee_sign=1.0):
    """A .mot of ``columns`` of ``q`` (angles in degrees when ``degrees``), knee optionally negated."""
    data = {}
    for name in columns:
        values = q[:, NAMES.index(name)]
        if name.startswith("knee_angle"):
            values = knee_sign * values
        data[name] = values if name in ("pelvis_tx", "pelvis_ty") or not degrees else np.degrees(values)
    write_mot(path, time, data, in_degrees=degrees)
    return path


@pytest.fixture(scope="module")
def source():
    """The predicted gait of test_gait (coarse mesh, 1.3 m/s)."""
    return solved()[2]


@pytest.fixture(scope="module")
def tracked(source, tmp_path_factory):
    path = tmp_path_factory.mktemp("track") / "angles.mot"
    write_angles(path, source.time, source.q, ["pelvis_tx", *TRACKABLE])
    settings = TrackSettings(collocation=CollocationSettings(nodes=NODES))
    return track(source.model, path, settings=settings)


@pytest.mark.slow
def test_tracking_a_gaits_own_angles_reproduces_them(source, tracked):
    assert tracked.solver["status"] == "Solve_Succeeded"
    assert tracked.solver["method"] == "track"
    # Speed from pelvis_tx, stride time from the data's time span.
    assert tracked.speed == pytest.approx(SPEED, rel=1e-9)
    assert tracked.stride_time == pytest.approx(source.stride_time, rel=1e-12)
    # The data are reachable exactly (they are a dynamically consistent gait); only the small
    # effort, acceleration and load-rate terms pull the tracked motion away from them (measured
    # 2026-12-13 at 30 nodes on the source gaits of that day's versions: up to 1.9 deg RMS at the
    # knee, and 2.56 deg at the hip and 2.50 at the knee over the half cycle; the bound leaves margin).
    joints = [NAMES.index(n) for n in TRACKABLE]
    data = np.column_stack([np.interp(tracked.time, source.time, source.q[:, j]) for j in joints])
    difference = np.degrees(tracked.q[:, joints] - data)
    rms = np.sqrt(np.mean(difference ** 2, axis=0))
    assert np.max(rms) < 3.0, dict(zip(TRACKABLE, np.round(rms, 2)))
    assert max(tracked.solver["tracking_rms_deg"].values()) < 3.0
    assert tracked.solver["kinetics"] == TRACKED_KINETICS  # the kinetics are the model's, said so


@pytest.mark.slow
def test_tracked_gait_is_dynamically_consistent_and_symmetric(tracked):
    assert tracked.max_pelvis_residual < 1e-6
    residual = tracked.model.inverse_dynamics(tracked.q, tracked.qd, tracked.qdd, ground_contact=True)[:, :3]
    assert np.max(np.abs(residual)) < 1e-6
    n = NODES
    np.testing.assert_allclose(tracked.foot_force("l")[n:], tracked.foot_force("r")[:n + 1], atol=1e-6)
    assert tracked.stride_length == pytest.approx(tracked.speed * tracked.stride_time, rel=1e-12)


@pytest.mark.slow
def test_tracked_gait_is_dynamically_consistent_between_the_nodes(tracked):
    """User tracking has prediction's between-node term (w_m = 10): the pelvis residuals of the
    spline at the interval midpoints are small, not only those at the nodes (measured 2026-12-13:
    median 1.9 N, max 24 N; without the term 174 N and 460 N)."""
    assert tracked.solver["settings"]["midpoint_weight"] == 10.0
    assert_small_between_the_nodes(tracked)


def test_an_nlp_built_at_another_speed_gives_the_same_solution_bit_for_bit(model):
    """Speed, reference curves and stride time are NLP parameters, so one tracking NLP serves every
    speed (and likewise one prediction NLP): solving at 1.1 m/s with the NLP built for 1.3 m/s
    gives exactly the solution of an NLP built for 1.1 m/s (the result does not depend on the
    order of the solves). 20 intervals: the cheapest mesh on which both converge."""
    from walkassist.gait import NLPCache
    from walkassist.gait.problems.track import track_reference

    collocation = CollocationSettings(nodes=20)
    cache = NLPCache()
    track_reference(model, 1.3, collocation=collocation, cache=cache)
    reused = track_reference(model, 1.1, collocation=collocation, cache=cache)
    fresh = track_reference(model, 1.1, collocation=collocation, cache=NLPCache())
    assert fresh.solver["iterations"] == reused.solver["iterations"]
    np.testing.assert_array_equal(fresh.q, reused.q)
    assert fresh.stride_time == reused.stride_time


# ---------------------------------------------------------------------------- bad data
def _cycle(frames=51, stride_time=1.05):
    """One synthetic cycle of plausible angles (rad): enough to be read, not solved."""
    time = np.linspace(0.0, stride_time, frames)
    phase = 2 * np.pi * time / stride_time
    q = np.zeros((frames, len(NAMES)))
    q[:, NAMES.index("pelvis_tx")] = 1.2 * time
    for side, shift in (("r", 0.0), ("l", np.pi)):
        q[:, NAMES.index(f"hip_flexion_{side}")] = 0.35 * np.cos(phase + shift)
        q[:, NAMES.index(f"knee_angle_{side}")] = -0.5 * (1 - np.cos(phase + shift - 0.5))
        q[:, NAMES.index(f"ankle_angle_{side}")] = 0.15 * np.sin(phase + shift)
    return time, q


def test_missing_required_columns_are_named(model, tmp_path):
    time, q = _cycle()
    path = write_angles(tmp_path / "no_knee.mot", time, q, ["pelvis_tx", "hip_flexion_r", "ankle_angle_r"])
    with pytest.raises(InputError) as caught:
        track(model, path)
    assert "knee_angle_r" in str(caught.value)


def test_knee_in_flexion_positive_convention_is_rejected(model, tmp_path):
    time, q = _cycle()
    path = write_angles(tmp_path / "knee_positive.mot", time, q,
                        ["pelvis_tx", "hip_flexion_r", "knee_angle_r", "ankle_angle_r"], knee_sign=-1.0)
    with pytest.raises(InputError) as caught:
        track(model, path)
    assert "knee_angle_r" in caught.value.field
    assert "negative in flexion" in caught.value.allowed


def test_too_few_frames_are_rejected(model, tmp_path):
    time, q = _cycle(frames=6)
    path = write_angles(tmp_path / "short.mot", time, q, ["pelvis_tx", "hip_flexion_r", "knee_angle_r",
                                                          "ankle_angle_r"])
    with pytest.raises(InputError):
        track(model, path)


@pytest.mark.parametrize("stride_time", [0.3, 3.0])
def test_a_time_span_that_is_not_one_gait_cycle_is_rejected(model, tmp_path, stride_time):
    time, q = _cycle(stride_time=stride_time)
    path = write_angles(tmp_path / "span.mot", time, q, ["pelvis_tx", "hip_flexion_r", "knee_angle_r",
                                                         "ankle_angle_r"])
    with pytest.raises(InputError) as caught:
        track(model, path)
    assert "time span" in caught.value.field


def test_speed_is_required_without_pelvis_tx_and_must_be_in_range(model, tmp_path):
    time, q = _cycle()
    path = write_angles(tmp_path / "no_speed.mot", time, q, ["hip_flexion_r", "knee_angle_r", "ankle_angle_r"])
    with pytest.raises(InputError) as caught:
        track(model, path)
    assert caught.value.field == "speed"
    with pytest.raises(InputError) as caught:
        track(model, path, speed=2.5)
    assert caught.value.field == "speed"


def test_unsupported_file_type_and_bad_model_are_input_errors(model, tmp_path):
    bad = tmp_path / "angles.txt"
    bad.write_text("time\thip_flexion_r\n0\t0\n", encoding="utf-8")
    with pytest.raises(InputError):
        track(model, bad)
    time, q = _cycle()
    path = write_angles(tmp_path / "ok.mot", time, q, ["pelvis_tx", "hip_flexion_r", "knee_angle_r", "ankle_angle_r"])
    with pytest.raises(InputError):
        track("model", path)
