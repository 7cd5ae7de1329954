"""Device results on disk: the placement folder, stiffness.json, their validation, and the CLI."""

import dataclasses
import json
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from click.testing import CliRunner

import walkassist.optimize.files as files
from walkassist import HumanModel
from walkassist.cli import cli
from walkassist.device import assist, external_force_pair
from walkassist.errors import InputError
from walkassist.formats import read_table
from walkassist.gait import Gait
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.optimize import load_placement, optimize_placement, optimize_stiffness

#: A hip-spanning design (pelvis, 4 cm anterior, to the thigh near the knee); only d_s is searched.
HIP_SPRING = {"u1": 0.7, "v1": 0.04, "u2": 0.45, "v2": 0.03}


@pytest.fixture(scope="module")
def gait():
    return synthetic_gait(HumanModel(), 1.3, frames=61, seed=2)


@pytest.fixture(scope="module")
def result(gait):
    return optimize_placement(gait, resolution=5, fixed=HIP_SPRING)


@pytest.fixture(scope="module")
def folder(result, tmp_path_factory):
    return result.save(tmp_path_factory.mktemp("placement") / "p")


def _table(folder, name, gait):
    return read_table(folder / name, gait.model.coordinate_names, 3).columns(gait.model.coordinate_names)


def test_round_trip(gait, result, folder):
    assert sorted(p.name for p in folder.iterdir()) == sorted(files.PLACEMENT_FILES)
    record = json.loads((folder / "placement.json").read_text())
    assert record == json.loads(json.dumps(files.placement_record(result)))
    loaded = load_placement(folder / "placement.json")
    assert loaded == load_placement(folder) and loaded.gait is None and loaded.model.to_dict() == gait.model.to_dict()
    assert loaded.as_dict() == json.loads(json.dumps(result.as_dict()))
    assert loaded.springs() == result.springs()
    assert record["point1_m"] == list(result.point1) and record["body2"] == "thigh_r"
    assert record["gait"] == files.gait_fingerprint(Gait.load(_saved_gait(gait, folder.parent / "g")))
    assisted = assist(gait, result.springs())
    moments = _table(folder, "moments.csv", gait)
    np.testing.assert_array_equal(moments, assisted.moments)  # repr-written: bit for bit
    np.testing.assert_array_equal(_table(folder, "powers.csv", gait), assisted.moments * gait.qd)
    device = read_table(folder / "device.csv", ["device_r_force", "device_l_length"], 3)
    np.testing.assert_array_equal(device.columns(["device_r_force"])[:, 0], assisted.states[0].force)
    np.testing.assert_array_equal(device.columns(["device_l_length"])[:, 0], assisted.states[1].length)


def _saved_gait(gait, path):
    gait.save(path)
    return path


def test_osim_has_one_path_spring_per_leg(result, folder):
    springs = ET.parse(folder / "model_with_device.osim").getroot().findall(".//PathSpring")
    assert [s.get("name") for s in springs] == ["device_r", "device_l"]
    for element, spring in zip(springs, result.springs()):
        assert float(element.findtext("stiffness")) == result.stiffness
        assert float(element.findtext("resting_length")) == spring.resting_length
        assert float(element.findtext("dissipation")) == 0.0
        points = element.findall(".//PathPoint")
        assert [p.findtext("socket_parent_frame") for p in points] == [f"/bodyset/{spring.body1}",
                                                                        f"/bodyset/{spring.body2}"]
        location = [[float(x) for x in p.findtext("location").split()] for p in points]
        assert location == [[*spring.point1, 0.0], [*spring.point2, 0.0]]


def test_saved_moments_are_inverse_dynamics_with_the_force_pair(gait, result, folder):
    """moments.csv = ID with the springs as external point-force pairs; pelvis residuals unchanged."""
    pairs = [f for spring in result.springs() for f in external_force_pair(gait, spring)]
    reference = gait.model.inverse_dynamics(gait.q, gait.qd, gait.qdd, external_forces=pairs, ground_contact=True)
    moments = _table(folder, "moments.csv", gait)
    scale = np.abs(reference).max(axis=0)
    assert np.all(np.abs(moments - reference) <= 1e-10 * scale)
    # rigid motions do not stretch a spring: its pair has no pelvis generalized force
    assert np.all(np.abs(moments[:, :3] - gait.moments[:, :3]) <= 1e-10 * scale[:3])
    hip = gait.model.coordinate_names.index("hip_flexion_r")
    assert np.abs(moments[:, hip] - gait.moments[:, hip]).max() > 1.0  # the device does act (N m)


def test_step2_accepts_loaded_placement(gait, result, folder, tmp_path):
    from_file = optimize_stiffness([gait], load_placement(folder), grid=11, maxfev=40)
    from_result = optimize_stiffness([gait], result, grid=11, maxfev=40)
    a, b = from_file.as_dict(), from_result.as_dict()
    a.pop("wall_time_s"), b.pop("wall_time_s")
    assert a == b
    from_file.save(tmp_path / "s")
    saved = json.loads((tmp_path / "s" / "stiffness.json").read_text())
    assert saved["format"] == files.STIFFNESS_FORMAT
    assert saved["general"]["stiffness_N_per_m"] == from_file.general_stiffness
    assert saved["placement"] == {k: load_placement(folder).as_dict()[k] for k in ("u1", "v1_m", "u2", "v2_m")}


def test_step2_rejects_placement_of_another_model(folder):
    other = synthetic_gait(HumanModel(1.85, 80.0), 1.3, frames=21, seed=0)
    with pytest.raises(InputError, match="placement.model"):
        optimize_stiffness([other], load_placement(folder), grid=5, maxfev=5)


def _edit(record, key, value):
    if value is None:
        del record[key]
    else:
        record[key] = value


@pytest.mark.parametrize("key, value, field", [
    ("v1_m", None, "v1_m"),
    ("model", None, "model"),
    ("u1", 1.5, "u1"),
    ("u2", -0.1, "u2"),
    ("v2_m", 0.07, "v2_m"),
    ("d_s", 2.0, "d_s"),
    ("stiffness_N_per_m", -100.0, "stiffness_N_per_m"),
    ("stiffness_N_per_m", "stiff", "stiffness_N_per_m"),
    ("free_length_m", 0.0, "free_length_m"),
    ("format", "walkassist gait", "format"),
    ("body1", "trunk", "body1"),
    ("point2_m", [0.0, 0.0], "point2_m"),
])
def test_bad_placement_file_names_the_field(folder, tmp_path, key, value, field):
    record = json.loads((folder / "placement.json").read_text())
    _edit(record, key, value)
    path = tmp_path / "placement.json"
    path.write_text(json.dumps(record))
    with pytest.raises(InputError) as err:
        load_placement(path)
    assert field in str(err.value) and str(path) in str(err.value)


def test_placement_file_of_changed_model_and_not_json(folder, tmp_path):
    record = json.loads((folder / "placement.json").read_text())
    record["model"]["bodies"]["thigh_r"]["mass_kg"] *= 1.1
    (tmp_path / "placement.json").write_text(json.dumps(record))
    with pytest.raises(InputError, match="model"):
        load_placement(tmp_path)
    (tmp_path / "placement.json").write_text("{\"u1\": 0.5,")
    with pytest.raises(InputError, match="line 1"):
        load_placement(tmp_path)


def test_save_is_atomic(result, tmp_path, monkeypatch):
    target = result.save(tmp_path / "p")
    before = (target / "placement.json").read_bytes()

    def fail(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(files, "write_osim", fail)
    with pytest.raises(OSError):
        result.save(target)
    assert (target / "placement.json").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["p"]  # no partial sibling left
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(InputError, match="directory"):
        result.save(tmp_path / "other")


def test_save_needs_the_gait(result, tmp_path):
    with pytest.raises(InputError, match="placement.gait"):
        dataclasses.replace(result, gait=None).save(tmp_path / "p")


def _cli(*args):
    return CliRunner().invoke(cli, list(args), catch_exceptions=False)


def _assert_error(result, *needles):
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    assert all(n in lines[0] for n in needles), lines[0]


@pytest.mark.slow
def test_cli_writes_the_placement_folder(tmp_path):
    synthetic_gait(HumanModel(), 1.3, frames=21, seed=0).save(tmp_path / "g")
    result = _cli("optimize-placement", "--gait", str(tmp_path / "g"), "--out", str(tmp_path / "p"))
    assert result.exit_code == 0, result.output
    assert sorted(p.name for p in (tmp_path / "p").iterdir()) == sorted(files.PLACEMENT_FILES)
    assert load_placement(tmp_path / "p").evaluations > 0


@pytest.mark.parametrize("damage, needles", [
    ("missing", ("missing files", "states.csv")),
    ("model", ("gait.json: model",)),
    ("osim", ("model.osim",)),
])
def test_cli_rejects_bad_gait_folder(tmp_path, damage, needles):
    gait_dir = tmp_path / "g"
    synthetic_gait(HumanModel(), 1.3, frames=21, seed=0).save(gait_dir)
    if damage == "missing":
        (gait_dir / "states.csv").unlink()
    elif damage == "model":
        meta = json.loads((gait_dir / "gait.json").read_text())
        meta["model"]["bodies"]["thigh_r"]["mass_kg"] *= 1.1
        (gait_dir / "gait.json").write_text(json.dumps(meta))
    else:  # model.osim of another body
        HumanModel(1.85, 80.0).to_opensim(gait_dir / "model.osim")
    result = _cli("optimize-placement", "--gait", str(gait_dir), "--out", str(tmp_path / "p"))
    _assert_error(result, str(gait_dir), *needles)
    assert not (tmp_path / "p").exists()


def test_cli_stiffness_rejects_bad_placement(tmp_path, folder):
    synthetic_gait(HumanModel(), 1.3, frames=21, seed=0).save(tmp_path / "g")
    record = json.loads((folder / "placement.json").read_text())
    record["stiffness_N_per_m"] = -5.0
    (tmp_path / "bad.json").write_text(json.dumps(record))
    result = _cli("optimize-stiffness", "--gait", str(tmp_path / "g"), "--placement", str(tmp_path / "bad.json"),
                  "--out", str(tmp_path / "s"))
    _assert_error(result, "bad.json", "stiffness_N_per_m")
    assert not (tmp_path / "s").exists()


def test_gait_edits_time_origin_and_feet_without_contact_points(gait):
    with pytest.raises(InputError, match=r"time\[0\]"):
        Gait.from_motion(gait.model, 1.3, gait.time + 0.1, gait.q, gait.qd, gait.qdd)
    np.testing.assert_array_equal(dataclasses.replace(gait, contact_forces={}).foot_force("r"),
                                  np.zeros((len(gait.time), 2)))
