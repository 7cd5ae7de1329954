"""The C3D route without a solve: the marker set, the planar inverse kinematics, and force plates
through a C3D file and back (ezc3d), on a seeded walking-like motion (``gait.data.synthetic``).

The acceptance on a predicted gait (angles and moments given back) is in ``test_lab_trials.py``.
"""

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.errors import InputError
from walkassist.formats.c3d import read_c3d
from walkassist.gait.data.c3d import _plate_loads
from walkassist.gait.data.lab_trial import OvergroundTrial, Plate, write_c3d_trial
from walkassist.gait.data.markers import inverse_kinematics, lab_axes, load_marker_set


@pytest.fixture(scope="module")
def walk():
    """A seeded walking-like cycle, resampled at 100 Hz over 1.2 cycles, with two 'plates' carrying
    seeded smooth loads (half sines with a moving point of application)."""
    model = HumanModel()
    gait = synthetic_gait(model, frames=241, seed=7)
    time = np.arange(0.0, gait.stride_time, 0.01)
    q = np.array([np.interp(time, gait.time, c) for c in gait.q.T]).T
    force_time = np.arange(0.0, time[-1] + 0.0095, 0.001)
    plates = []
    for side, (start, x0) in (("r", (0.05, 0.4)), ("l", (0.55, 1.1))):
        inside = (force_time >= start) & (force_time <= start + 0.6)
        shape = np.where(inside, np.sin(np.pi * (force_time - start) / 0.6), 0.0)
        fy, fx = 800.0 * shape, 120.0 * shape * np.cos(2 * np.pi * (force_time - start) / 0.6)
        cop = x0 + 0.25 * (force_time - start) / 0.6
        plates.append(Plate((x0 - 0.1, x0 + 0.4), side, np.column_stack([fx, fy]), cop * fy))
    return OvergroundTrial(gait, time, q, force_time, tuple(plates), 0.0)


def plane_markers(model, marker_set, q):
    """The markers of ``marker_set`` on ``model`` at ``q``, in the sagittal plane, m."""
    poses = model.body_poses(q)
    out = {}
    for spec in marker_set.markers:
        x, y, theta = poses[spec.body].T
        px, py = spec.point(model)
        out[spec.name] = np.column_stack([x + np.cos(theta) * px - np.sin(theta) * py,
                                          y + np.sin(theta) * px + np.cos(theta) * py])
    return out


def test_inverse_kinematics_gives_back_the_coordinates_of_exact_markers(walk):
    """Markers computed from known coordinates: the least squares recovers them (1e-7 rad or m)
    with residuals at rounding."""
    model, markers = walk.gait.model, load_marker_set()
    ik = inverse_kinematics(model, markers, walk.time, plane_markers(model, markers, walk.q))
    np.testing.assert_allclose(ik.q, walk.q, atol=1e-7)
    assert ik.summary()["max_marker_error_m"] < 1e-8


def test_marker_noise_shows_in_the_residuals_not_in_gross_angle_errors(walk, rng):
    """Seeded 3 mm marker noise: the reported RMS residual is below the noise (the fit absorbs
    part of it: 24 markers, 11 coordinates) and above half of it, and the joint angles stay within
    1.5 deg RMS (segments of 0.2-0.5 m between markers)."""
    model, markers = walk.gait.model, load_marker_set()
    exact = plane_markers(model, markers, walk.q)
    noisy = {n: p + 0.003 * rng.standard_normal(p.shape) for n, p in exact.items()}
    ik = inverse_kinematics(model, markers, walk.time, noisy)
    rms = ik.summary()["rms_marker_error_m"]
    assert 0.5 * 0.003 * np.sqrt(2) < rms < 0.003 * np.sqrt(2)
    angles = np.degrees(np.sqrt(np.mean((ik.q[:, 3:] - walk.q[:, 3:]) ** 2, axis=0)))
    assert np.all(angles < 1.5), angles


def test_plates_through_a_c3d_file_give_back_each_foots_sagittal_load(walk, tmp_path):
    """The writer's channels, read by ezc3d and projected: each foot's force and moment about the
    origin as the trial has them (to the file's single precision), the stances assigned to the
    feet by the foot markers, the lab axes found from the pelvis markers' advance."""
    markers = load_marker_set()
    path = write_c3d_trial(walk, tmp_path / "walk.c3d", markers)
    recording = read_c3d(path)
    assert len(recording.plates) == 2 and set(markers.names) <= set(recording.markers)
    forward, up, right = lab_axes(markers, recording.markers)
    np.testing.assert_array_equal(forward, [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(right, [0.0, -1.0, 0.0])
    loads, assigned = _plate_loads(recording, markers, forward, up, right)
    assert [a["foot"] for a in assigned] == ["foot_r", "foot_l"]
    for plate in walk.plates:
        force = np.array([np.interp(loads.time, walk.force_time, c) for c in plate.force.T]).T
        moment = np.interp(loads.time, walk.force_time, plate.moment)
        np.testing.assert_allclose(loads.force[plate.side], force, atol=1e-4 * 800)
        np.testing.assert_allclose(loads.moment[plate.side], moment, atol=1e-4 * 800 * 1.4)


def test_a_plate_storing_the_force_on_the_plate_is_turned(walk, tmp_path):
    """A file whose channels hold the force on the plate (all six negated): the same loads, and
    one note per plate saying so."""
    import ezc3d

    markers = load_marker_set()
    path = write_c3d_trial(walk, tmp_path / "walk.c3d", markers)
    c3d = ezc3d.c3d(str(path))
    c3d["data"]["analogs"] = -c3d["data"]["analogs"]
    c3d.write(str(tmp_path / "turned.c3d"))
    axes = lab_axes(markers, read_c3d(path).markers)
    straight, _ = _plate_loads(read_c3d(path), markers, *axes)
    turned, _ = _plate_loads(read_c3d(tmp_path / "turned.c3d"), markers, *axes)
    assert len(turned.notes) == 2 and all("sign turned" in n for n in turned.notes) and not straight.notes
    for side in ("r", "l"):
        np.testing.assert_allclose(turned.force[side], straight.force[side], atol=1e-3)
        np.testing.assert_allclose(turned.moment[side], straight.moment[side], atol=1e-3)


@pytest.mark.parametrize("edit,needles", [
    (lambda t: t.replace('body = "thigh_r"\nfrom = "knee"', 'body = "femur_r"\nfrom = "knee"'),
     ["markers.RKNE.body", "femur_r", "thigh_r"]),
    (lambda t: t.replace('from = "heel"\noffset_m = [0.0, 0.03]', 'from = "calcaneus"\noffset_m = [0.0, 0.03]', 1),
     ["markers.RHEE.from", "calcaneus", "heel"]),
    (lambda t: t.replace('vertical_axis = "+z"', 'vertical_axis = "up"'), ["vertical_axis", "'up'", "+z"]),
    (lambda t: t.replace('fraction = 0.5\nlateral_m = 0.10', 'fraction = 1.5\nlateral_m = 0.10', 1),
     ["markers.RTHI.fraction", "1.5", "0-1"]),
])
def test_a_bad_marker_set_names_the_field(tmp_path, edit, needles):
    from importlib import resources

    text = resources.files("walkassist").joinpath("data", "markers", "plug_in_gait_sagittal.toml").read_text()
    (tmp_path / "markers.toml").write_text(edit(text))
    with pytest.raises(InputError) as err:
        load_marker_set(tmp_path / "markers.toml")
    assert all(n in str(err.value) for n in needles), str(err.value)
