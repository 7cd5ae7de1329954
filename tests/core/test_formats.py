"""File formats (.mot, CSV tables, ExternalLoads) and the Gait directory: exact round trips,
exactness of the per-foot ground reaction files, atomic saves, and readers that reject bad files
with messages naming the file, the line and the column."""

import json
import os

import numpy as np
import pytest

from walkassist import HumanModel, PointForce
from walkassist.errors import InputError
from walkassist.formats import (
    read_external_loads,
    read_mot,
    read_motion,
    read_table,
    write_external_loads,
    write_mot,
    write_table,
)
from walkassist.gait import Gait
from walkassist.gait.data import storage
from walkassist.gait.data.storage import FILES, foot_loads, save_gait


def sine_motion(model, rng, frames=41, stride_time=1.1, speed=1.3):
    """Seeded smooth motion with exact derivatives; the feet touch the ground at times."""
    t = np.linspace(0.0, stride_time, frames)
    w = 2 * np.pi * np.arange(1, 4) / stride_time
    amp = rng.uniform(-0.25, 0.25, (11, 3)) / np.arange(1, 4)
    amp[:2] *= 0.02
    phase = rng.uniform(0, 2 * np.pi, (11, 3))
    arg = w * t[:, None, None] + phase
    q = np.einsum("jk,tjk->tj", amp, np.sin(arg))
    qd = np.einsum("jk,tjk->tj", amp * w, np.cos(arg))
    qdd = np.einsum("jk,tjk->tj", -amp * w**2, np.sin(arg))
    q[:, 0] += speed * t
    qd[:, 0] += speed
    q[:, 1] += model.standing_hip_height - 0.003
    return t, q, qd, qdd


@pytest.fixture
def gait(model, rng):
    return Gait.from_motion(model, 1.3, *sine_motion(model, rng), solver={"status": "test", "iterations": 3})


# ---------------------------------------------------------------------------- .mot and CSV
def test_mot_round_trip_is_exact(tmp_path, rng):
    t = np.cumsum(rng.uniform(0.001, 0.02, 50))
    cols = {"hip_flexion_r": rng.normal(0, 30, 50), "pelvis_tx": rng.normal(0, 1, 50) * 1e-7}
    write_mot(tmp_path / "a.mot", t, cols, in_degrees=True)
    table = read_mot(tmp_path / "a.mot", ["hip_flexion_r", "pelvis_tx"])
    assert table.labels == ("time", "hip_flexion_r", "pelvis_tx") and table.in_degrees is True
    assert np.array_equal(table.time, t)
    assert np.array_equal(table.columns(["hip_flexion_r", "pelvis_tx"]), np.column_stack(list(cols.values())))
    si = table.coordinates(["hip_flexion_r", "pelvis_tx"])
    np.testing.assert_allclose(si[:, 0], np.deg2rad(cols["hip_flexion_r"]), rtol=1e-15)
    assert np.array_equal(si[:, 1], cols["pelvis_tx"])  # translations are never converted


def test_csv_round_trip_and_units(tmp_path, rng):
    t = np.linspace(0, 1, 7)
    cols = {"knee_angle_r": rng.normal(size=7), "hip_flexion_r": rng.normal(size=7)}
    write_table(tmp_path / "a.csv", t, cols, {"knee_angle_r": "deg", "hip_flexion_r": "rad"}, "test")
    table = read_motion(tmp_path / "a.csv", ["knee_angle_r"])
    assert table.units == ("s", "deg", "rad")
    assert np.array_equal(table.columns(["knee_angle_r", "hip_flexion_r"]), np.column_stack(list(cols.values())))
    si = table.coordinates(["knee_angle_r", "hip_flexion_r"])
    assert np.array_equal(si[:, 0], np.deg2rad(cols["knee_angle_r"])) and np.array_equal(si[:, 1], cols["hip_flexion_r"])


def test_reads_opensim_storage_headers(tmp_path):
    """OpenSim 4 .sto headers carry extra key=value lines and may have no name line."""
    (tmp_path / "a.sto").write_text("version=1\nOpenSimVersion=4.6\nDataType=double\ninDegrees=no\nendheader\n"
                                    "time\tknee_angle_r\n0\t0.1\n0.01\t0.2\n0.02\t0.25\n")
    table = read_mot(tmp_path / "a.sto", ["knee_angle_r"])
    assert table.in_degrees is False and table.data.shape == (3, 2)


GOOD_HEADER = "motion\nversion=1\nnRows=3\nnColumns=3\ninDegrees=yes\nendheader\ntime\tknee_angle_r\thip_flexion_r\n"


@pytest.mark.parametrize("text, where, fragment", [
    ("", None, "empty"),
    (GOOD_HEADER.replace("endheader\n", ""), None, "endheader"),
    (GOOD_HEADER + "0\t-10\t20\n0.01\tnan\t21\n0.02\t-30\t22\n", "line 9, column 'knee_angle_r'", "finite"),
    (GOOD_HEADER + "0\t-10\t20\n0.01\tabc\t21\n0.02\t-30\t22\n", "line 9, column 'knee_angle_r'", "a number"),
    (GOOD_HEADER + "0\t-10\t20\n0.01\t-20\n0.02\t-30\t22\n", "line 9", "3 fields"),
    (GOOD_HEADER + "0\t-10\t20\n0.02\t-20\t21\n0.01\t-30\t22\n", "line 10, column 'time'", "strictly increasing"),
    (GOOD_HEADER + "0\t-10\t20\n0.01\t-20\t21\n0.01\t-30\t22\n", "line 10, column 'time'", "duplicate"),
    (GOOD_HEADER.replace("nRows=3", "nRows=1") + "0\t-10\t20\n", None, "at least 2 rows"),
    (GOOD_HEADER + "0\t-10\t20\n0.01\t-20\t21\n", "line 3, nrows", "actual number of data rows, 2"),
    (GOOD_HEADER.replace("\thip_flexion_r", "") + "0\t-10\n0.01\t-20\n0.02\t-30\n", "line 7", "hip_flexion_r"),
    (GOOD_HEADER.replace("inDegrees=yes", "inDegrees=maybe") + "0\t-10\t20\n", "line 5, inDegrees", "'yes' or 'no'"),
    (GOOD_HEADER + "0\t-0.1\t0.2\n0.01\t-0.3\t0.3\n0.02\t-0.5\t0.4\n", "column 'knee_angle_r'", "look like radians"),
])
def test_bad_mot_files_are_rejected_with_location(tmp_path, text, where, fragment):
    path = tmp_path / "bad.mot"
    path.write_text(text)
    with pytest.raises(InputError) as err:
        read_mot(path, ["knee_angle_r", "hip_flexion_r"])
    message = str(err.value)
    assert str(path) in message and fragment in message
    if where:
        assert where in message


def test_binary_and_missing_files_are_rejected(tmp_path):
    (tmp_path / "bin.mot").write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00")
    with pytest.raises(InputError, match="binary"):
        read_mot(tmp_path / "bin.mot")
    with pytest.raises(InputError, match="missing file"):
        read_table(tmp_path / "none.csv")


def test_bad_csv_units_line(tmp_path):
    (tmp_path / "a.csv").write_text("# units: s,rad\ntime,a,b\n0,1,2\n1,2,3\n")
    with pytest.raises(InputError, match=r"a\.csv line 1.*3 units"):
        read_table(tmp_path / "a.csv")


def test_external_loads_round_trip_and_bad_xml(tmp_path):
    write_external_loads(tmp_path / "el.xml", "grf.mot")
    datafile, forces = read_external_loads(tmp_path / "el.xml")
    assert datafile == "grf.mot"
    assert {(f.applied_to_body, f.force_identifier, f.point_identifier, f.torque_identifier,
             f.force_expressed_in_body, f.point_expressed_in_body) for f in forces} == {
        ("foot_r", "ground_force_r_v", "ground_force_r_p", "ground_torque_r_", "ground", "ground"),
        ("foot_l", "ground_force_l_v", "ground_force_l_p", "ground_torque_l_", "ground", "ground")}
    (tmp_path / "bad.xml").write_text("<OpenSimDocument>\n<ExternalLoads>\n</Oops>\n")
    with pytest.raises(InputError, match=r"bad\.xml line 3, column"):
        read_external_loads(tmp_path / "bad.xml")


# ---------------------------------------------------------------------------- ground reactions
def test_foot_resultants_are_exact(model, gait):
    """Each foot's (F at the centre of pressure, torque T_z) gives the same inverse dynamics as
    the individual contact-point forces."""
    loads = foot_loads(model, gait.q, gait.contact_forces)
    poses = model.body_poses(gait.q)
    forces = []
    for side in ("r", "l"):
        x, y, th = poses[f"foot_{side}"].T
        px, py = loads[f"ground_force_{side}_px"] - x, loads[f"ground_force_{side}_py"] - y
        point = np.column_stack([np.cos(th) * px + np.sin(th) * py, -np.sin(th) * px + np.cos(th) * py])
        forces.append(PointForce(f"foot_{side}", point,
                                 np.column_stack([loads[f"ground_force_{side}_vx"], loads[f"ground_force_{side}_vy"]]),
                                 loads[f"ground_torque_{side}_z"]))
    tau = model.inverse_dynamics(gait.q, gait.qd, gait.qdd, external_forces=forces)
    np.testing.assert_allclose(tau, gait.moments, rtol=0, atol=1e-9 * np.abs(gait.moments).max())
    fy = loads["ground_force_r_vy"]
    assert fy.max() > 100.0  # the motion does load the feet


# ---------------------------------------------------------------------------- Gait directory
def test_gait_round_trip_is_exact(gait, tmp_path):
    gait.save(tmp_path / "g")
    assert sorted(os.listdir(tmp_path / "g")) == sorted(FILES)
    back = Gait.load(tmp_path / "g")
    for name in ("time", "q", "qd", "qdd", "moments"):
        assert np.array_equal(getattr(back, name), getattr(gait, name)), name
    assert back.contact_forces.keys() == gait.contact_forces.keys()
    assert all(np.array_equal(back.contact_forces[k], gait.contact_forces[k]) for k in gait.contact_forces)
    assert back.speed == gait.speed and back.solver == gait.solver
    assert back.model.to_dict() == gait.model.to_dict()
    assert back.scalars() == json.loads(json.dumps(gait.scalars()))
    kin = read_mot(tmp_path / "g" / "kinematics.mot", gait.model.coordinate_names)
    assert kin.in_degrees and kin.time[0] == 0.0 and kin.time[-1] == gait.stride_time
    assert np.array_equal(kin.column("knee_angle_r"), np.rad2deg(gait.q[:, 6]))
    assert np.array_equal(kin.column("pelvis_ty"), gait.q[:, 1])


def test_save_replaces_previous_result_and_refuses_foreign_directories(gait, model, rng, tmp_path):
    gait.save(tmp_path / "g")
    other = Gait.from_motion(model, 1.1, *sine_motion(model, rng, frames=21))
    other.save(tmp_path / "g")
    assert len(Gait.load(tmp_path / "g").time) == 21
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g"]  # no temporary leftovers
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(InputError, match="walkassist gait directory"):
        gait.save(tmp_path / "mine")
    assert (tmp_path / "mine" / "notes.txt").read_text() == "keep me"


def test_interrupted_save_leaves_nothing(gait, tmp_path, monkeypatch):
    def fail(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(storage, "write_osim", fail)
    with pytest.raises(KeyboardInterrupt):
        save_gait(gait, tmp_path / "g")
    assert list(tmp_path.iterdir()) == []


def test_load_rejects_missing_files_and_mixed_models(gait, tmp_path):
    gait.save(tmp_path / "g")
    os.remove(tmp_path / "g" / "grf.mot")
    with pytest.raises(InputError, match="missing files grf.mot"):
        Gait.load(tmp_path / "g")
    gait.save(tmp_path / "g")
    HumanModel(height=1.80).to_opensim(tmp_path / "g" / "model.osim")
    with pytest.raises(InputError, match=r"model\.osim"):
        Gait.load(tmp_path / "g")
    gait.save(tmp_path / "g")
    meta = json.loads((tmp_path / "g" / "gait.json").read_text())
    meta["model"]["bodies"]["thigh_r"]["mass_kg"] *= 1.01
    (tmp_path / "g" / "gait.json").write_text(json.dumps(meta))
    with pytest.raises(InputError, match=r"gait\.json: model.*bodies"):
        Gait.load(tmp_path / "g")


def test_load_rejects_kinematics_of_another_gait(gait, model, rng, tmp_path):
    gait.save(tmp_path / "a")
    Gait.from_motion(model, 1.3, *sine_motion(model, rng)).save(tmp_path / "b")
    os.replace(tmp_path / "b" / "kinematics.mot", tmp_path / "a" / "kinematics.mot")
    with pytest.raises(InputError, match=r"kinematics\.mot, data row \d+, column \d+"):
        Gait.load(tmp_path / "a")
