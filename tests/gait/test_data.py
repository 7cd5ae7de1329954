"""Gaits from lab files (:func:`walkassist.gait.from_data`) and the normative adult
(:func:`walkassist.gait.normative`): round trips on a predicted gait, the normative gait's
invariants, gait folders of both sources, malformed lab files through the CLI, and the cycle rule
on a longer recording.

The lab files of the fast tests are a synthetic recording written here from the normative gait
(:func:`recording`): its angles sampled at 100 Hz, its per-foot ground reactions, and a centre of
pressure that we construct ourselves (the normative curves have none): on the ground line, moving
linearly in time from under the heel contact point at initial contact to under the toe contact
point at :data:`COP_AT_TOE` of the cycle and staying there until toe-off, with no free torque.
"""

import functools
import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from walkassist import HumanModel
from walkassist.cli import main
from walkassist.formats import grf_labels, write_external_loads, write_mot
from walkassist.gait import Gait, from_data, normative, reference_at
from walkassist.gait.data.reference import MOMENT_SIGNS

NAMES = list(HumanModel().coordinate_names)
TRANSLATIONS = ("pelvis_tx", "pelvis_ty")
#: Sampling rate of the synthetic recording, Hz.
RATE = 100.0
#: Fraction of the cycle at which the constructed centre of pressure reaches the toe.
COP_AT_TOE = 0.6
SPEED = 1.3


@functools.lru_cache(maxsize=None)
def base() -> Gait:
    """The normative gait at SPEED on the default body: the source of the synthetic recording."""
    return normative(HumanModel(), SPEED)


def moment_label(name: str) -> str:
    return f"{name}_force" if name in TRANSLATIONS else f"{name}_moment"


def recording(first_phase: float = 0.0, cycles: float = 1.0):
    """The normative gait as a recording at RATE from ``first_phase`` (fraction of the cycle) for
    ``cycles`` cycles: ``(time, q, grf columns, moment columns)``.

    Angles and ``pelvis_ty`` are the periodic cubic spline through the normative frames,
    ``pelvis_tx`` advances at the gait's speed; each foot's force is the normative resultant
    (linear in the phase), its point the constructed centre of pressure (module docstring); the
    moments are the normative joint moments with zero pelvis residuals.
    """
    gait = base()
    period = gait.stride_time
    frames = int(round(cycles * period * RATE))
    time = np.linspace(0.0, cycles * period, frames + 1)
    phase = first_phase + time / period
    q = np.empty((len(time), len(NAMES)))
    moments = {}
    for k, name in enumerate(NAMES):
        if name == "pelvis_tx":
            q[:, k] = gait.speed * period * phase
        else:
            values = gait.q[:, k].copy()
            values[-1] = values[0]
            q[:, k] = CubicSpline(gait.time, values, bc_type="periodic")(np.mod(phase, 1.0) * period)
        moments[moment_label(name)] = np.interp(np.mod(phase, 1.0) * period, gait.time, gait.moments[:, k])
    loads = {}
    for side, shift in (("r", 0.0), ("l", 0.5)):
        local = np.mod(phase + shift, 1.0)
        force = gait.contact_forces["r_normative"]
        fx, fy = (np.interp(local, gait.time / period, force[:, a]) for a in (0, 1))
        points = {name: point for s, name, point in gait.model.contact_points if s == side}
        heel, toe = (gait.model.point_kinematics(f"foot_{side}", points[n], q)[0][:, 0] for n in ("heel", "toe"))
        along = np.clip(local / COP_AT_TOE, 0.0, 1.0)
        zero = np.zeros(len(time))
        loads.update(zip(grf_labels(side), [fx, fy, zero, heel + along * (toe - heel), zero, zero, zero, zero, zero]))
    return time, q, loads, moments


def write_lab_files(folder, time, q, loads, moments, degrees=True):
    """``kinematics.mot`` (degrees unless told), ``grf.mot``, ``loads.xml`` and ``id.sto`` in ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    angles = {n: q[:, k] if n in TRANSLATIONS or not degrees else np.degrees(q[:, k]) for k, n in enumerate(NAMES)}
    write_mot(folder / "kinematics.mot", time, angles, in_degrees=degrees, name="Coordinates")
    write_mot(folder / "grf.mot", time, loads, in_degrees=False, name="grf")
    write_external_loads(folder / "loads.xml", "grf.mot")
    write_mot(folder / "id.sto", time, moments, in_degrees=False, name="Inverse Dynamics")
    return {name: folder / name for name in ("kinematics.mot", "grf.mot", "loads.xml", "id.sto")}


@pytest.fixture
def lab(tmp_path):
    """One valid cycle of lab files (module docstring)."""
    return write_lab_files(tmp_path / "lab", *recording())


def run(capsys, *args):
    """``walkassist <args>`` in-process: (exit status, stdout, stderr)."""
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def relative_rms_of_range(actual, expected):
    """Largest, over columns, RMS difference divided by the column's range."""
    return float(np.max(np.sqrt(np.mean((actual - expected) ** 2, axis=0)) / np.ptp(expected, axis=0)))


# ------------------------------------------------------------ round trips on a predicted gait
@pytest.fixture(scope="module")
def predicted_folder(tmp_path_factory):
    """The 30-node predicted gait of test_gait, saved, with an OpenSim-format ID .sto of its moments."""
    from tests.gait.test_gait import solved

    gait = solved()[2]
    folder = tmp_path_factory.mktemp("predicted")
    gait.save(folder / "gait")
    write_mot(folder / "id.sto", gait.time, {moment_label(n): gait.moments[:, k] for k, n in enumerate(NAMES)},
              in_degrees=False, name="Inverse Dynamics")
    return gait, folder


@pytest.mark.slow
def test_kinematics_and_moments_files_give_back_the_moments(predicted_folder):
    """kinematics.mot + ID .sto: the moments as given (measured 2026-12-17: 1.5e-15 relative)."""
    gait, folder = predicted_folder
    measured = from_data(gait.model, folder / "gait" / "kinematics.mot", moments=folder / "id.sto")
    assert measured.source == "measured" and measured.solver["cycle"]["end_s"] == pytest.approx(gait.stride_time)
    np.testing.assert_allclose(measured.time, gait.time, rtol=0, atol=1e-12)
    assert np.max(np.abs(measured.moments - gait.moments)) <= 1e-9 * np.max(np.abs(gait.moments))
    assert measured.speed == pytest.approx(gait.speed, rel=1e-12)


@pytest.mark.slow
def test_states_and_ground_reactions_give_back_the_moments(predicted_folder):
    """states.csv + grf.mot + external_loads.xml: our inverse dynamics with the per-foot resultants
    is the contact model's (measured 2026-12-17: joint moments to 2.5e-15 of their range, pelvis
    residuals 2.5e-10 N)."""
    gait, folder = predicted_folder
    measured = from_data(gait.model, folder / "gait" / "states.csv", grf=folder / "gait" / "grf.mot",
                         external_loads=folder / "gait" / "external_loads.xml")
    joints = slice(3, None)
    error = np.abs(measured.moments[:, joints] - gait.moments[:, joints]) / np.ptp(gait.moments[:, joints], axis=0)
    assert np.max(error) < 1e-6
    assert measured.max_pelvis_residual < 1e-6
    np.testing.assert_allclose(measured.foot_force("r"), gait.foot_force("r"), atol=1e-9)


@pytest.mark.slow
def test_kinematics_and_ground_reactions_unfiltered_give_back_the_moments(predicted_folder):
    """kinematics.mot (degrees) + grf.mot + external_loads.xml, ``cutoff_hz=None``: the periodic
    cubic spline reproduces the collocation's accelerations (measured 2026-12-17: 2.7e-13 RMS of
    the range on this 30-node gait; 6.5e-13 on a 50-node one), so the moments come back well
    within 2 % RMS of their range."""
    gait, folder = predicted_folder
    measured = from_data(gait.model, folder / "gait" / "kinematics.mot", grf=folder / "gait" / "grf.mot",
                         external_loads=folder / "gait" / "external_loads.xml", cutoff_hz=None)
    assert measured.solver["filter"].startswith("none")
    assert relative_rms_of_range(measured.moments[:, 3:], gait.moments[:, 3:]) < 0.02


# ------------------------------------------------------------------------- normative gait
@pytest.mark.parametrize("speed", [0.9, 1.1, 1.3, 1.5])
@pytest.mark.parametrize("height,mass", [(1.70, 70.0), (1.85, 90.0)])
def test_normative_matches_its_reference(speed, height, mass):
    """Cadence and stride are the reference's; Eq. 2 per kg is the positive power of the mean
    power curves within 3 % (it counts the same hip, knee and ankle of both legs, from the mean
    moments times our spline's velocities: measured 1.186 vs 1.180 W/kg at 1.3 m/s)."""
    model = HumanModel(height, mass)
    gait = normative(model, speed)
    ref = reference_at(speed, height)
    assert gait.source == "normative" and gait.ground_moments is None and not gait.has_pelvis_residuals
    assert gait.cadence == pytest.approx(ref.cadence, rel=1e-12)
    assert gait.stride_length == pytest.approx(ref.stride_length, rel=1e-12)
    assert gait.objective_per_kg == pytest.approx(ref.mean_curve_positive_power, rel=0.03)
    assert math.isnan(gait.max_pelvis_residual)


def test_normative_left_leg_is_the_right_half_a_cycle_later():
    gait = base()
    frames = len(gait.time)
    half = (np.arange(frames) + (frames - 1) // 2) % (frames - 1)
    for joint in ("hip_flexion", "knee_angle", "ankle_angle"):
        right, left = NAMES.index(f"{joint}_r"), NAMES.index(f"{joint}_l")
        for array in (gait.q, gait.qd, gait.qdd, gait.moments):
            np.testing.assert_allclose(array[:, left], array[half, right], rtol=0, atol=1e-9 * np.ptp(array[:, right]))
    np.testing.assert_allclose(gait.foot_force("l"), gait.foot_force("r")[half], rtol=0, atol=1e-12)


def test_normative_powers_follow_bovis_power_curves():
    """Our powers are Bovi's mean moments times our spline's velocities; their shapes are Bovi's
    mean power curves' (measured 2026-12-17: r 0.999 / 0.997 / 0.999 hip / knee / ankle)."""
    gait = base()
    ref = reference_at(SPEED, gait.model.height)
    for joint, (curve, _) in MOMENT_SIGNS.items():
        ours = gait.powers[:, NAMES.index(joint) - 3] / gait.model.mass
        theirs = ref.mean[curve.replace("moment_N_m", "power_W")]
        assert np.corrcoef(ours, theirs)[0, 1] > 0.98, joint


def assert_same_gait(loaded: Gait, gait: Gait):
    assert loaded.source == gait.source and loaded.solver == gait.solver
    for name in ("time", "q", "qd", "qdd", "moments"):
        np.testing.assert_array_equal(getattr(loaded, name), getattr(gait, name))
    assert sorted(loaded.contact_forces) == sorted(gait.contact_forces)
    for key, force in gait.contact_forces.items():
        np.testing.assert_array_equal(loaded.contact_forces[key], force)
    if gait.ground_moments is None:
        assert loaded.ground_moments is None
    else:
        for side in ("r", "l"):
            scale = np.max(np.abs(gait.ground_moments[side]))
            np.testing.assert_allclose(loaded.ground_moments[side], gait.ground_moments[side], rtol=0,
                                       atol=1e-12 * scale)


def test_normative_and_measured_gaits_round_trip_through_their_folders(tmp_path, lab):
    """Gait.save then Gait.load: source, solver, arrays (bit for bit) and, for ground reactions
    with points, the ground moments (to rounding, from grf.mot's centre of pressure) come back;
    the ground-reaction files are there only when the points are known."""
    model = HumanModel()
    gaits = {"normative": base(),
             "measured_grf": from_data(model, lab["kinematics.mot"], external_loads=lab["loads.xml"]),
             "measured_moments": from_data(model, lab["kinematics.mot"], moments=lab["id.sto"])}
    for name, gait in gaits.items():
        gait.save(tmp_path / name)
        assert_same_gait(Gait.load(tmp_path / name), gait)
        meta = json.loads((tmp_path / name / "gait.json").read_text())
        assert meta["source"] == gait.source and meta["scalars"]["source"] == gait.source
        assert ("grf.mot" in meta["files"]) == (name == "measured_grf")
        assert (tmp_path / name / "grf.mot").is_file() == (name == "measured_grf")
    assert not gaits["measured_moments"].contact_forces


# -------------------------------------------------------------------------------- the CLI
def test_cli_normative_writes_a_validated_gait_folder(tmp_path, capsys):
    out = tmp_path / "normative"
    code, stdout, stderr = run(capsys, "gait", "--source", "normative", "--speed", "1.3", "--out", out)
    assert code == 0 and stderr == "", stderr
    lines = stdout.splitlines()
    assert lines[0].startswith("gait 1.30 m/s: cadence 114.1 steps/min") and lines[0].endswith(str(out))
    assert lines[1].startswith("Gait at 1.300 m/s") and lines[-1].startswith("overall:")
    assert json.loads((out / "gait.json").read_text())["source"] == "normative"
    validation = json.loads((out / "validation.json").read_text())
    assert validation["metrics"]["cadence_steps_per_min"]["value"] == pytest.approx(base().cadence)
    assert (out / "validation.txt").read_text() == "\n".join(lines[1:]) + "\n"
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["gait.json", "kinematics.mot", "states.csv", "moments.csv", "powers.csv", "contact_forces.csv",
         "model.osim", "validation.json", "validation.txt"])


@pytest.mark.parametrize("route", ["grf", "moments", "states"])
def test_cli_from_data_prints_residuals_and_assumptions(tmp_path, capsys, lab, route):
    """The data route: gait line, cycle and filter, pelvis residuals, what was assumed, the
    validation table; gait.json says measured; a left leg and a trunk missing from the file are
    reported as assumed; the cycle starts at the GRF's right heel strike, and only without GRF is
    a start assumed, with a warning (the normative recording's constructed centre of pressure
    leaves large residuals: warned about too, on stderr)."""
    model = HumanModel()
    if route == "states":
        from_data(model, lab["kinematics.mot"], moments=lab["id.sto"]).save(tmp_path / "g")
        args = ["--from-data", tmp_path / "g" / "states.csv", "--external-loads", lab["loads.xml"],
                "--grf", lab["grf.mot"]]
    else:
        time, q, loads, moments = recording()
        kept = [n for n in NAMES if not n.endswith("_l") and n not in ("lumbar_extension", "neck_flexion")]
        angles = {n: q[:, NAMES.index(n)] if n in TRANSLATIONS else np.degrees(q[:, NAMES.index(n)]) for n in kept}
        write_mot(tmp_path / "right.mot", time, angles, in_degrees=True)
        extra = ["--external-loads", lab["loads.xml"]] if route == "grf" else ["--moments", lab["id.sto"]]
        args = ["--from-data", tmp_path / "right.mot", *extra, "--height", "1.70"]
    out = tmp_path / "out"
    code, stdout, stderr = run(capsys, "gait", *args, "--out", out)
    assert code == 0 and all(line.startswith("warning: ") for line in stderr.splitlines()), stderr
    assert ("assumed a right-foot initial contact at 0.0000 s" in stderr) == (route == "moments")
    lines = stdout.splitlines()
    assert lines[0].startswith("gait 1.30 m/s") and lines[1].startswith("cycle ")
    if route == "grf":
        assert "found from ground reaction forces (right-foot heel strike)" in lines[1]
    assert lines[2].startswith("pelvis residuals: max ") and lines[3].startswith("assumed: ")
    if route == "states":
        assert "filter: none (exact states)" in lines[1]
        assert lines[3] == "assumed: nothing (every coordinate in the file)"
    else:
        assert "fc = 6 Hz" in lines[1]
        assert "held at 0: lumbar_extension, neck_flexion" in lines[3]
        assert "from the right leg half a cycle later: hip_flexion_l, knee_angle_l, ankle_angle_l" in lines[3]
        assert "periodicity mismatch largest: " in lines[3]
    assert lines[4].startswith("Gait at 1.300 m/s") and lines[-1].startswith("overall:")
    saved = json.loads((out / "gait.json").read_text())
    assert saved["source"] == "measured"
    assert (out / "validation.txt").read_text() == "\n".join(lines[4:]) + "\n"
    gait = Gait.load(out)
    if route == "moments":
        residual = np.max(np.abs(gait.moments[:, :2]))
        assert f"max {residual:.3g} N," in lines[2] and "from the moments file" in lines[2]


def test_cli_cutoff_zero_means_no_filter(tmp_path, capsys, lab):
    out = tmp_path / "out"
    code, stdout, _ = run(capsys, "gait", "--from-data", lab["kinematics.mot"], "--moments", lab["id.sto"],
                          "--cutoff-hz", "0", "--out", out)
    assert code == 0
    assert "filter: none (periodic cubic spline)" in stdout.splitlines()[1]
    assert Gait.load(out).solver["filter"] == "none (periodic cubic spline)"


#: A subject model's hip joint as OpenSim 4 writes it: the pelvis origin away from the hips.
SUBJECT_OSIM = """<?xml version="1.0" encoding="UTF-8"?>
<OpenSimDocument Version="40000"><Model name="subject"><JointSet><objects>
<CustomJoint name="hip_r"><socket_parent_frame>pelvis_offset</socket_parent_frame><frames>
<PhysicalOffsetFrame name="pelvis_offset"><socket_parent>/bodyset/pelvis</socket_parent>
<translation>%r %r 0.0835</translation></PhysicalOffsetFrame></frames></CustomJoint>
</objects></JointSet></Model></OpenSimDocument>
"""


def test_cli_osim_moves_the_pelvis_to_the_hip_centres(tmp_path, capsys):
    """Kinematics of a model whose pelvis origin is not at the hips (OpenSim's gait models: about
    7 cm in front of and above them) with --osim give the gait of the hip-centred file."""
    hip = (-0.0724, -0.0677)
    time, q, loads, moments = recording()
    centred = write_lab_files(tmp_path / "centred", time, q, loads, moments)
    tilt = q[:, NAMES.index("pelvis_tilt")]
    origin = q.copy()
    origin[:, NAMES.index("pelvis_tx")] -= np.cos(tilt) * hip[0] - np.sin(tilt) * hip[1]
    origin[:, NAMES.index("pelvis_ty")] -= np.sin(tilt) * hip[0] + np.cos(tilt) * hip[1]
    moved = write_lab_files(tmp_path / "origin", time, origin, loads, moments)
    (tmp_path / "subject.osim").write_text(SUBJECT_OSIM % hip)
    code, _, _ = run(capsys, "gait", "--from-data", centred["kinematics.mot"], "--external-loads", centred["loads.xml"],
                     "--out", tmp_path / "a")
    assert code == 0
    code, stdout, _ = run(capsys, "gait", "--from-data", moved["kinematics.mot"], "--external-loads", moved["loads.xml"],
                          "--osim", tmp_path / "subject.osim", "--out", tmp_path / "b")
    assert code == 0
    assert "pelvis_tx/ty moved to the hip centres (-0.0724, -0.0677) m in the pelvis frame" in stdout
    expected, actual = Gait.load(tmp_path / "a"), Gait.load(tmp_path / "b")
    np.testing.assert_allclose(actual.moments, expected.moments, rtol=0, atol=1e-9 * np.abs(expected.moments).max())


def test_cli_interrupted_save_leaves_no_folder(tmp_path, capsys, lab, monkeypatch):
    """The gait files and validation files are renamed into place together: an interrupt while
    writing validation.txt (after gait.save) leaves no --out folder."""
    from walkassist.gait.data.validation import GaitValidation

    def interrupted(self):
        raise KeyboardInterrupt

    monkeypatch.setattr(GaitValidation, "table", interrupted)
    out = tmp_path / "out"
    code, _, stderr = run(capsys, "gait", "--source", "normative", "--speed", "1.3", "--out", out)
    assert code == 130 and stderr == "interrupted\n"
    assert not out.exists() and not [p for p in tmp_path.iterdir() if p.name.startswith(".out")]


@pytest.mark.parametrize("args,needles", [
    (["--source", "normative", "--from-data", "{kin}", "--moments", "{id}"], ["--from-data", "--source"]),
    (["--from-data", "{kin}", "--moments", "{id}", "--restarts", "2"], ["--restarts", "--from-data"]),
    (["--from-data", "{kin}", "--moments", "{id}", "--second-order"], ["--second-order", "--from-data"]),
    (["--source", "normative", "--speed", "1.3", "--restarts", "0"], ["--restarts", "--source normative"]),
    (["--speed", "1.3", "--moments", "{id}"], ["--moments", "needs --from-data"]),
    (["--source", "normative", "--speed", "1.3", "--cutoff-hz", "0"], ["--cutoff-hz", "needs --from-data"]),
    (["--speed", "1.3", "--osim", "{kin}"], ["--osim", "needs --from-data"]),
    (["--from-data", "{kin}"], ["--from-data needs --moments"]),
    (["--source", "normative"], ["Missing option '--speed'"]),
    (["--from-data", "{kin}", "--moments", "{id}", "--cutoff-hz", "-1"], ["--cutoff-hz", "-1"]),
    (["--from-data", "{kin}", "--from-data", "{kin}", "--moments", "{id}"], ["--moments given 1 times for 2"]),
    (["--from-c3d", "{kin}", "--moments", "{id}"], ["--moments cannot be used with --from-c3d"]),
    (["--from-c3d", "{kin}", "--from-data", "{kin}"], ["--from-data and --from-c3d exclude each other"]),
    (["--from-data", "{kin}", "--moments", "{id}", "--markers", "{kin}"], ["--markers needs --from-c3d"]),
])
def test_cli_option_combinations_that_make_no_sense(tmp_path, capsys, lab, args, needles):
    args = [a.format(kin=lab["kinematics.mot"], id=lab["id.sto"]) for a in args]
    out = tmp_path / "out"
    code, stdout, stderr = run(capsys, "gait", *args, "--out", out)
    assert code == 2 and stdout == ""
    assert len(stderr.splitlines()) == 1 and stderr.startswith("error: "), stderr
    assert all(n in stderr for n in needles), (needles, stderr)
    assert not out.exists()


# -------------------------------------------------------------------- malformed lab files
def replace_in(path, old, new, count=1):
    text = path.read_text()
    assert text.count(old) >= count, (old, path)
    path.write_text(text.replace(old, new, count))


def drop_column(path, label):
    """Remove the column ``label`` from a .mot/.sto (header nColumns kept consistent)."""
    lines = path.read_text().splitlines()
    end = next(k for k, line in enumerate(lines) if line == "endheader")
    j = lines[end + 1].split("\t").index(label)
    body = ["\t".join(f for i, f in enumerate(line.split("\t")) if i != j) for line in lines[end + 1:]]
    head = [f"nColumns={len(body[0].split(chr(9)))}" if line.startswith("nColumns=") else line for line in lines[:end + 1]]
    path.write_text("\n".join(head + body) + "\n")


def set_cell(path, row, label, text):
    """Put ``text`` in data row ``row`` (0-based) of column ``label`` of a .mot/.sto."""
    lines = path.read_text().splitlines()
    end = next(k for k, line in enumerate(lines) if line == "endheader")
    j = lines[end + 1].split("\t").index(label)
    fields = lines[end + 2 + row].split("\t")
    fields[j] = text
    lines[end + 2 + row] = "\t".join(fields)
    path.write_text("\n".join(lines) + "\n")


def set_xml(path, tag, text):
    """Set (text) or remove (None) every ``tag`` element of an ExternalLoads file."""
    tree = ET.parse(path)
    for parent in list(tree.getroot().iter()):
        for child in list(parent):
            if child.tag == tag:
                if text is None:
                    parent.remove(child)
                else:
                    child.text = text
    tree.write(path, encoding="UTF-8", xml_declaration=True)


def rewrite(files, first_phase=0.0, cycles=1.0, degrees=True, knee_sign=1.0, speed_factor=1.0, grf_until=None):
    """Write the lab files again from a changed recording."""
    time, q, loads, moments = recording(first_phase, cycles)
    q[:, NAMES.index("knee_angle_r")] *= knee_sign
    q[:, NAMES.index("pelvis_tx")] *= speed_factor
    write_lab_files(files["kinematics.mot"].parent, time, q, loads, moments, degrees)
    if grf_until is not None:
        keep = time <= grf_until
        write_mot(files["grf.mot"], time[keep], {k: v[keep] for k, v in loads.items()}, in_degrees=False)


GRF = ["--external-loads", "@loads.xml"]
ID = ["--moments", "@id.sto"]
#: (id, how the valid files are broken, extra CLI arguments ("@<file>": that lab file), what the one
#: stderr line must contain)
MALFORMED = [
    ("missing hip_flexion_r", lambda f: drop_column(f["kinematics.mot"], "hip_flexion_r"), GRF,
     ["kinematics.mot", "hip_flexion_r missing", "at least hip_flexion_r, knee_angle_r, ankle_angle_r"]),
    ("degrees declared as radians", lambda f: replace_in(f["kinematics.mot"], "inDegrees=yes", "inDegrees=no"), GRF,
     ["kinematics.mot, column 'pelvis_tilt', data row 1", "within +-pi rad", "inDegrees=yes"]),
    ("radians declared as degrees", lambda f: (rewrite(f, degrees=False), replace_in(
        f["kinematics.mot"], "inDegrees=no", "inDegrees=yes")), GRF,
     ["kinematics.mot, column", "under inDegrees=yes", "angles in degrees", "inDegrees=no for radians"]),
    ("time not increasing", lambda f: set_cell(f["kinematics.mot"], 20, "time", "0.1"), GRF,
     ["kinematics.mot line 28, column 'time'", "0.1", "times strictly increasing"]),
    ("shorter than a cycle", lambda f: rewrite(f, cycles=0.7), GRF,
     ["kinematics.mot: end of the gait cycle", "deg RMS from t = 0.000749519 s",
      "a return within 10 deg 0.5-2.5 s later"]),
    ("GRF not covering the cycle", lambda f: rewrite(f, grf_until=0.6), GRF,
     ["grf.mot: time span", "0-0.59", "ground reactions covering the gait cycle 0.000749519-1.05"]),
    ("NaN in the GRF", lambda f: set_cell(f["grf.mot"], 10, "ground_force_r_vy", "nan"), GRF,
     ["grf.mot line", "column 'ground_force_r_vy'", "a finite number"]),
    ("NaN in the moments", lambda f: set_cell(f["id.sto"], 3, "knee_angle_r_moment", "NaN"), ID,
     ["id.sto line", "column 'knee_angle_r_moment'", "a finite number"]),
    ("unknown applied_to_body", lambda f: set_xml(f["loads.xml"], "applied_to_body", "pelvis"), GRF,
     ["loads.xml: ExternalForce 'right' applied_to_body = 'pelvis'", "a foot body", "calcn_r"]),
    ("force in a body frame", lambda f: set_xml(f["loads.xml"], "force_expressed_in_body", "calcn_r"), GRF,
     ["loads.xml: ExternalForce 'right' force_expressed_in_body = 'calcn_r'", "'ground'"]),
    ("ExternalLoads without datafile", lambda f: set_xml(f["loads.xml"], "datafile", None), GRF,
     ["loads.xml", "no <datafile>", "the name of the ground-reaction data file"]),
    ("--grf without --external-loads", lambda f: None, ["--grf", "@grf.mot"],
     ["--grf needs --external-loads"]),
    ("moments without hip_flexion_r_moment", lambda f: drop_column(f["id.sto"], "hip_flexion_r_moment"), ID,
     ["id.sto", "missing columns hip_flexion_r_moment"]),
    ("--speed outside 0.7-1.8", lambda f: None, [*ID, "--speed", "2.5"],
     ["speed = 2.5", "a walking speed in 0.7-1.8 m/s"]),
    ("pelvis_tx speed outside 0.7-1.8", lambda f: rewrite(f, speed_factor=1.6), ID,
     ["kinematics.mot: speed from pelvis_tx", "= 2.08", "a walking speed in 0.7-1.8 m/s"]),
    ("knee flexion positive", lambda f: rewrite(f, knee_sign=-1.0), GRF,
     ["kinematics.mot: knee_angle_r", "knee_angle negative in flexion (OpenSim convention)"]),
]


@pytest.mark.parametrize("breaks,extra,needles", [m[1:] for m in MALFORMED], ids=[m[0] for m in MALFORMED])
def test_cli_malformed_lab_files(tmp_path, capsys, lab, breaks, extra, needles):
    """Each: exit status 2, one stderr line naming the file (or option) and the column or field
    and what is allowed, and nothing in --out."""
    breaks(lab)
    args = [lab[a[1:]] if a.startswith("@") else a for a in extra]
    out = tmp_path / "out"
    code, stdout, stderr = run(capsys, "gait", "--from-data", lab["kinematics.mot"], *args, "--out", out)
    assert code == 2 and stdout == "", (code, stdout, stderr)
    assert len(stderr.splitlines()) == 1 and stderr.startswith("error: "), stderr
    assert all(n in stderr for n in needles), (needles, stderr)
    assert not out.exists()


# ------------------------------------------------------------------ a longer recording
@pytest.fixture
def long_lab(tmp_path, rng):
    """Two cycles starting at 80 % of the cycle (mid-swing of the right leg); the angles carry
    seeded noise of 0.2 deg SD (the GRF none: the contacts stay where the normative curves put them)."""
    time, q, loads, moments = recording(first_phase=0.8, cycles=2.0)
    angles = [k for k, n in enumerate(NAMES) if n not in TRANSLATIONS]
    q[:, angles] += np.radians(0.2) * rng.standard_normal((len(time), len(angles)))
    return write_lab_files(tmp_path / "long", time, q, loads, moments)


def first_contact_phase() -> float:
    """Where, as a fraction of the cycle, the normative right vertical force first exceeds 20 N."""
    gait = base()
    fy = gait.contact_forces["r_normative"][:, 1]
    k = int(np.flatnonzero(fy >= 20.0)[0])
    return float(np.interp(20.0, fy[k - 1:k + 1], gait.time[k - 1:k + 1])) / gait.stride_time


def test_long_recording_is_cut_at_the_grfs_right_initial_contacts(long_lab):
    """The cycle runs from the first right initial contact found in the GRF (at 20 % of the
    recording's first cycle plus the 20 N threshold's delay) to the next one (to the sampling
    interval: the contacts are interpolated between 100 Hz samples)."""
    period = base().stride_time
    gait = from_data(HumanModel(), long_lab["kinematics.mot"], external_loads=long_lab["loads.xml"], cutoff_hz=None)
    cycle = gait.solver["cycle"]
    assert cycle["found_from"].startswith("ground reaction forces")
    expected = (0.2 + first_contact_phase()) * period
    assert cycle["start_s"] == pytest.approx(expected, abs=1.0 / RATE)
    assert gait.stride_time == pytest.approx(period, abs=1.0 / RATE)
    # the cut cycle is the normative one: the right knee at the cut's start is the normative's near 0 %
    knee = NAMES.index("knee_angle_r")
    pct = 100.0 * gait.time / gait.stride_time
    reference = np.interp(pct, 100.0 * base().time / period, base().q[:, knee])
    assert np.degrees(np.sqrt(np.mean((gait.q[:, knee] - reference) ** 2))) < 1.5


def test_long_recording_without_grf_is_cut_from_the_kinematics(long_lab):
    """With moments only: from the first frame (or ``start``) to where the right leg's angles and
    velocities come back, one stride later to a frame (measured 2026-12-17 on eight noise seeds:
    -1, -1, 0, 0, +1, 0, 0, 0 frames; exactly one stride without the noise)."""
    period = base().stride_time
    model = HumanModel()
    gait = from_data(model, long_lab["kinematics.mot"], moments=long_lab["id.sto"])
    cycle = gait.solver["cycle"]
    assert cycle["found_from"].endswith("(kinematics)") and cycle["start_s"] == 0.0
    assert gait.stride_time == pytest.approx(period, abs=1.5 / RATE)
    start = 0.2 * period
    started = from_data(model, long_lab["kinematics.mot"], moments=long_lab["id.sto"], start=start)
    assert started.solver["cycle"]["start_s"] == start
    assert started.stride_time == pytest.approx(period, abs=1.5 / RATE)


def test_a_treadmill_trial_gives_the_moments_of_the_same_walk_overground(tmp_path):
    """On a treadmill the pelvis stays put and the feet move back with the belt; with the belt
    speed given, from_data moves the trial into the ground frame (x + v t), which changes no
    acceleration or force: the moments and the stride are those of the same walk overground (to
    rounding: the two files differ only in the x columns)."""
    time, q, loads, moments = recording()
    ground = write_lab_files(tmp_path / "ground", time, q, loads, moments)
    belt = q.copy()
    belt[:, NAMES.index("pelvis_tx")] -= SPEED * time
    moved = dict(loads)
    for side in ("r", "l"):
        moved[f"ground_force_{side}_px"] = loads[f"ground_force_{side}_px"] - SPEED * time
    treadmill = write_lab_files(tmp_path / "treadmill", time, belt, moved, moments)
    model = HumanModel()
    over, on = (from_data(model, f["kinematics.mot"], grf=f["grf.mot"], external_loads=f["loads.xml"], speed=SPEED)
                for f in (ground, treadmill))
    assert "treadmill" in on.solver and "treadmill" not in over.solver
    assert on.stride_length == pytest.approx(over.stride_length, rel=1e-9)
    assert np.max(np.abs(on.moments - over.moments)) <= 1e-8 * np.max(np.abs(over.moments))


def test_the_tutorials_sample_angle_file_is_its_generators_output_and_reads_as_one_cycle():
    """examples/sample_angles.csv is what examples/make_sample_angles.py writes (it cannot go stale),
    and it reads as the tracking tutorial says: right leg only, in degrees, the normative adult's
    stride time at 1.2 m/s, knee flexion negative, no speed column."""
    import runpy
    from pathlib import Path

    from walkassist.gait.problems.track import read_angle_data

    examples = Path(__file__).parents[2] / "examples"
    generator = runpy.run_path(str(examples / "make_sample_angles.py"))
    assert (examples / "sample_angles.csv").read_text(encoding="utf-8") == generator["sample_angles_text"]()
    data = read_angle_data(examples / "sample_angles.csv")
    gait = normative(HumanModel(1.70, 70.0), 1.2)
    assert data.speed is None and sorted(data.angles) == ["ankle_angle_r", "hip_flexion_r", "knee_angle_r"]
    assert data.stride_time == pytest.approx(gait.stride_time, abs=1e-5)  # times written to 10 us
    assert np.mean(data.angles["knee_angle_r"]) < 0
    knee = gait.q[:, list(gait.model.coordinate_names).index("knee_angle_r")]
    np.testing.assert_allclose(data.angles["knee_angle_r"], knee, atol=np.radians(1e-3))  # written to 0.001 deg
