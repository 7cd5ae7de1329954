"""``from_data(..., hip_in_pelvis=...)`` and :func:`walkassist.gait.hip_in_pelvis_of_osim`, without lab data.

OpenSim's gait models put the pelvis origin about 7 cm in front of and above the hip centres,
where ours is. The round trip here writes a walkassist gait's kinematics as such a model would
report them, with ``pelvis_tx, pelvis_ty`` at a pelvis-fixed point that has the hip centre at
``HIP`` in its frame, and checks that ``hip_in_pelvis=HIP`` gives back the moments of the
unshifted file. The gait is the normative adult (:func:`walkassist.gait.normative`, no solve)
with a centre of pressure of our own (the normative curves have none): on the ground line under
the foot, moving from the heel contact point to the toe contact point as the foot's vertical
impulse accumulates over its stance.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from walkassist import HumanModel
from walkassist.errors import InputError
from walkassist.formats import write_mot
from walkassist.formats.tables import TRANSLATIONS
from walkassist.gait import from_data, hip_in_pelvis_of_osim, normative

#: The hip centre in the pelvis frame of OpenSim's gait10dof18musc subject model, m.
HIP = (-0.0724378, -0.0677247)
SPEED = 1.3


def with_centre_of_pressure(gait):
    """``gait`` with per-foot moments about the ground origin: each foot's force at a point
    moving heel -> toe with its cumulative vertical impulse (module docstring)."""
    model = gait.model
    moments = {}
    for side in ("r", "l"):
        fy = gait.contact_forces[f"{side}_normative"][:, 1]
        points = {name: point for s, name, point in model.contact_points if s == side}
        heel, toe = (model.point_kinematics(f"foot_{side}", points[n], gait.q)[0][:, 0] for n in ("heel", "toe"))
        loaded = np.clip(fy, 0.0, None)
        along = np.cumsum(loaded) / loaded.sum()
        moments[side] = (heel + along * (toe - heel)) * fy  # p_x F_y - p_y F_x with p_y = 0
    return dataclasses.replace(gait, ground_moments=moments)


def write_kinematics(path, gait, q):
    """``q`` as an OpenSim IK file (degrees for the angles), frames of ``gait``."""
    names = gait.model.coordinate_names
    columns = {n: q[:, k] if n in TRANSLATIONS else np.degrees(q[:, k]) for k, n in enumerate(names)}
    write_mot(path, gait.time, columns, in_degrees=True, name="Coordinates")
    return path


@pytest.fixture(scope="module")
def lab(tmp_path_factory):
    """The saved gait (``grf.mot``, ``external_loads.xml``, ``states.csv``) and two IK files of it:
    at the hip centres (ours) and at the pelvis-fixed point ``-HIP`` (an OpenSim gait model's origin)."""
    gait = with_centre_of_pressure(normative(HumanModel(), SPEED))
    folder = tmp_path_factory.mktemp("hip_offset")
    gait.save(folder / "gait")
    names = gait.model.coordinate_names
    # The data model's origin: the pelvis point at -HIP in our pelvis frame (our model's own
    # kinematics, independent of from_data's rotation by pelvis_tilt).
    origin = gait.model.point_kinematics("pelvis", (-HIP[0], -HIP[1]), gait.q)[0]
    shifted = gait.q.copy()
    shifted[:, names.index("pelvis_tx")] = origin[:, 0]
    shifted[:, names.index("pelvis_ty")] = origin[:, 1]
    files = {"grf": folder / "gait" / "grf.mot", "external_loads": folder / "gait" / "external_loads.xml",
             "states": folder / "gait" / "states.csv",
             "at_hips": write_kinematics(folder / "at_hips.mot", gait, gait.q),
             "at_origin": write_kinematics(folder / "at_origin.mot", gait, shifted)}
    return gait, files


def _loads(files):
    return {"grf": files["grf"], "external_loads": files["external_loads"]}


def test_the_shift_is_what_the_test_says(lab):
    """The shifted file's pelvis point lies |HIP| (9.9 cm) from the hip centres, forward and up
    as seen in the pelvis frame (tilt -8.4 to -9.1 deg here, so the rotation matters: 1.5 cm)."""
    gait, _ = lab
    names = gait.model.coordinate_names
    origin = gait.model.point_kinematics("pelvis", (-HIP[0], -HIP[1]), gait.q)[0]
    hips = gait.q[:, [names.index("pelvis_tx"), names.index("pelvis_ty")]]
    np.testing.assert_allclose(np.hypot(*(origin - hips).T), math.hypot(*HIP), rtol=1e-12)
    unrotated = hips - np.array(HIP)
    assert np.min(np.hypot(*(origin - unrotated).T)) > 0.01


def test_hip_in_pelvis_gives_back_the_unshifted_moments(lab):
    """IK at the data model's origin + ``hip_in_pelvis``: the same gait as IK at the hip centres.

    The shift is undone before filtering, so the two differ by the round-off of the written
    translations (``repr``, 1e-17 m): 1e-9 of each moment's range is far above that and far below
    any physical difference (without the shift the tilt residual is off by tens of N m).
    """
    gait, files = lab
    ours = from_data(gait.model, files["at_hips"], **_loads(files))
    back = from_data(gait.model, files["at_origin"], hip_in_pelvis=HIP, **_loads(files))
    raw = from_data(gait.model, files["at_origin"], speed=ours.speed, **_loads(files))
    assert back.solver["hip_in_pelvis_m"] == list(HIP) and ours.solver["hip_in_pelvis_m"] is None
    assert back.speed == pytest.approx(ours.speed, rel=1e-12)
    np.testing.assert_allclose(back.time, ours.time, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.q, ours.q, rtol=0, atol=1e-12)
    scale = np.ptp(ours.moments, axis=0)
    assert np.max(np.abs(back.moments - ours.moments) / scale) < 1e-9
    tilt = gait.model.coordinate_names.index("pelvis_tilt")
    assert np.sqrt(np.mean((raw.moments[:, tilt] - ours.moments[:, tilt]) ** 2)) > 10.0


# ----------------------------------------------------------------------- bad hip_in_pelvis
@pytest.mark.parametrize("value", [0.07, (0.07,), (-0.07, -0.07, 0.08), ("a", "b"), "x y"])
def test_hip_in_pelvis_must_be_two_numbers(lab, value):
    gait, files = lab
    with pytest.raises(InputError, match=r"hip_in_pelvis = .* two numbers"):
        from_data(gait.model, files["at_origin"], hip_in_pelvis=value, **_loads(files))


@pytest.mark.parametrize("value", [(0.25, -0.2), (0.0, 0.31), (-1.0, 0.0), (math.nan, 0.0), (0.0, math.inf)])
def test_hip_in_pelvis_farther_than_30_cm_or_not_finite_is_refused(lab, value):
    gait, files = lab
    with pytest.raises(InputError, match=r"hip_in_pelvis = .* within 0.3 m"):
        from_data(gait.model, files["at_origin"], hip_in_pelvis=value, **_loads(files))


def test_hip_in_pelvis_with_a_states_file_is_refused(lab):
    """A walkassist states.csv is already at the hip centres."""
    gait, files = lab
    with pytest.raises(InputError, match=r"hip_in_pelvis = .* states file"):
        from_data(gait.model, files["states"], hip_in_pelvis=HIP, **_loads(files))


# ------------------------------------------------------------------ hip_in_pelvis_of_osim
def test_our_own_model_has_its_pelvis_origin_at_the_hips(tmp_path):
    HumanModel().to_opensim(tmp_path / "model.osim")
    assert hip_in_pelvis_of_osim(tmp_path / "model.osim") == (0.0, 0.0)


def test_opensim_3_location_in_parent_is_read(tmp_path):
    path = tmp_path / "gait2354.osim"
    path.write_text('<OpenSimDocument Version="30000"><Model name="m"><BodySet><objects>'
                    '<Body name="femur_r"><joint><CustomJoint name="hip_r"><parent_body>pelvis</parent_body>'
                    '<location_in_parent>-0.0707 -0.0661 0.0835</location_in_parent></CustomJoint></joint></Body>'
                    '</objects></BodySet></Model></OpenSimDocument>', encoding="utf-8")
    assert hip_in_pelvis_of_osim(path) == (-0.0707, -0.0661)


def test_missing_osim_is_refused(tmp_path):
    with pytest.raises(InputError, match="missing file"):
        hip_in_pelvis_of_osim(tmp_path / "nowhere.osim")
    with pytest.raises(InputError, match="missing file"):
        hip_in_pelvis_of_osim(tmp_path)  # a folder is not a model


def test_malformed_osim_is_refused_with_its_line_and_column(tmp_path):
    path = tmp_path / "broken.osim"
    path.write_text('<?xml version="1.0"?>\n<OpenSimDocument>\n  <Model name="m">\n</OpenSimDocument>\n',
                    encoding="utf-8")
    with pytest.raises(InputError, match=r"broken.osim line 4, column \d+ = .*well-formed XML"):
        hip_in_pelvis_of_osim(path)


def test_osim_without_hip_r_is_refused(tmp_path):
    HumanModel().to_opensim(tmp_path / "model.osim")
    text = (tmp_path / "model.osim").read_text(encoding="utf-8")
    assert text.count('name="hip_r"') == 1
    (tmp_path / "no_hip.osim").write_text(text.replace('name="hip_r"', 'name="hip_right"'), encoding="utf-8")
    with pytest.raises(InputError, match=r"joint 'hip_r' = .*no translation in the pelvis frame"):
        hip_in_pelvis_of_osim(tmp_path / "no_hip.osim")


def test_hip_r_not_on_the_pelvis_is_refused(tmp_path):
    """A hip_r joint whose parent frame hangs on another body gives no pelvis-frame offset."""
    HumanModel().to_opensim(tmp_path / "model.osim")
    text = (tmp_path / "model.osim").read_text(encoding="utf-8")
    start = text.index('<PinJoint name="hip_r">')
    end = text.index("</PinJoint>", start)
    joint = text[start:end].replace("<socket_parent>/bodyset/pelvis</socket_parent>",
                                    "<socket_parent>/bodyset/trunk</socket_parent>")
    (tmp_path / "elsewhere.osim").write_text(text[:start] + joint + text[end:], encoding="utf-8")
    with pytest.raises(InputError, match="no translation in the pelvis frame"):
        hip_in_pelvis_of_osim(tmp_path / "elsewhere.osim")
