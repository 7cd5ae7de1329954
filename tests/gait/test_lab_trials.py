"""Overground trials made from predicted gaits, cut to two force plates, read back as a lab would.

Each trial is :func:`walkassist.gait.data.lab_trial.overground_trial` of a predicted gait: 1.8
cycles from 30 % before a right heel strike, kinematics at 100 Hz, two plates at 1 kHz, plate 1
under the right foot's stance from that heel strike and plate 2 under the next left stance, so
that each foot has one stance on a plate and the cycle holds the left push-off before plate 2
(0-7 % of the cycle) off the plates. The files are written as the failing files of real trials
were: trailing tabs, a Windows datafile path, no ``--osim`` for an OpenSim model's pelvis origin, a
wrong mass. A trial whose plates hold every stance (:func:`all_stances_on_plates`) is the
reference for what the data route should give on the same samples.

One 30-node prediction (``test_gait.solved``) serves the failures; the acceptance on Eq. 2 and
step 1 uses the default 50-node prediction (``test_gait.full_resolution``), as
``walkassist gait --speed 1.3`` writes it: the coarse gait's 17 ms node spacing is too coarse for
the 100 Hz resampling of a lab trial (measured 2026-12-23: +1.6 % Eq. 2 without any filter, on
the trial with every stance on a plate, against +0.5 % for the 50-node gait).
"""

import functools
import json
import shutil

import numpy as np
import pytest

from tests.gait.test_data import SUBJECT_OSIM
from walkassist import HumanModel
from walkassist.cli import main
from walkassist.gait import Gait, from_data, validate
from walkassist.gait.data.events import foot_events
from walkassist.gait.data.lab_trial import OvergroundTrial, Plate, overground_trial, write_opensim_trial

pytestmark = pytest.mark.slow

#: The hip centre in the pelvis frame of the subject model of OpenSim's gait10dof18musc example, m.
SUBJECT_HIP = (-0.0724, -0.0677)


def coarse() -> Gait:
    from tests.gait.test_gait import solved

    return solved()[2]


@functools.lru_cache(maxsize=None)
def two_plate(gait_key: str = "coarse") -> OvergroundTrial:
    return overground_trial(coarse() if gait_key == "coarse" else default_mesh())


def default_mesh() -> Gait:
    from tests.gait.test_gait import full_resolution

    return full_resolution()


def all_stances_on_plates(trial: OvergroundTrial) -> OvergroundTrial:
    """The same trial with one plate per foot that measures every stance (the reference)."""
    from walkassist.gait.data.lab_trial import _foot_loads_at

    gait = trial.gait
    phase = trial.first_phase + trial.force_time / gait.stride_time
    loads = _foot_loads_at(gait, phase, gait.q[0, 0] + gait.stride_length * phase)
    plates = tuple(Plate((-np.inf, np.inf), side, *loads[side]) for side in ("r", "l"))
    return OvergroundTrial(gait, trial.time, trial.q, trial.force_time, plates, trial.first_phase)


def run(capsys, *args):
    code = main([str(a) for a in args])
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def read(files, model=None, **options) -> Gait:
    return from_data(model or coarse().model, files["kinematics"], external_loads=files["external_loads"], **options)


# ------------------------------------------------------------------ the seven failures
def test_grf_with_trailing_tabs_and_crlf_reads_as_the_clean_file(tmp_path):
    """Failure 1: a GRF file whose every line ends in a tab (and CRLF): the same gait, bit for bit."""
    trial = two_plate()
    clean = write_opensim_trial(trial, tmp_path / "clean")
    messy = write_opensim_trial(trial, tmp_path / "messy", trailing_tabs=True, line_ending="\r\n")
    raw = (tmp_path / "messy" / "grf.mot").read_bytes()
    assert raw.count(b"\t\r\n") == raw.count(b"\n") == len(raw.splitlines())
    a, b = read(clean), read(messy)
    for name in ("time", "q", "moments"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_a_windows_datafile_path_uses_the_file_next_to_the_xml(tmp_path, capsys):
    """Failure 2: ``<datafile>`` holds another machine's Windows path; the file of that name next
    to the XML is read, and one line says so."""
    trial = two_plate()
    files = write_opensim_trial(trial, tmp_path, datafile=r"C:\Users\lab\Desktop\GRF_gait_15.mot")
    shutil.move(files["grf"], tmp_path / "GRF_gait_15.mot")
    code, stdout, stderr = run(capsys, "gait", "--from-data", files["kinematics"], "--external-loads",
                               files["external_loads"], "--out", tmp_path / "out")
    assert code == 0, stderr
    notes = [line for line in stderr.splitlines() if line.startswith("note: ")]
    assert len(notes) == 1 and "GRF_gait_15.mot next to the ExternalLoads file" in notes[0]
    assert Gait.load(tmp_path / "out").solver["grf"] == str(tmp_path / "GRF_gait_15.mot")


def test_one_contact_per_foot_starts_the_cycle_at_the_plates_heel_strike(tmp_path, capsys):
    """Failure 3: with one right-foot contact in the GRF the cycle starts at it (not at the first
    frame), ends a stride later where the right leg's angles return (to 2 ms: the return is
    refined between 100 Hz frames), nothing claims a start was assumed, and the right leg's angles
    are the prediction's (r > 0.995: the 6 Hz filter; measured 2026-12-23, ankle 0.9987)."""
    trial = two_plate()
    gait = trial.gait
    files = write_opensim_trial(trial, tmp_path)
    code, stdout, stderr = run(capsys, "gait", "--from-data", files["kinematics"], "--external-loads",
                               files["external_loads"], "--out", tmp_path / "out")
    assert code == 0 and "assumed a right-foot" not in stderr + stdout and "give --start" not in stderr + stdout
    measured = Gait.load(tmp_path / "out")
    cycle = measured.solver["cycle"]
    plate = trial.plates[0]
    heel_strike = foot_events(trial.force_time, plate.force[:, 1]).heel_strikes[0]
    assert cycle["start_s"] == pytest.approx(heel_strike, abs=1e-12)
    assert cycle["found_from"].startswith("ground reaction forces (right-foot heel strike)")
    assert measured.stride_time == pytest.approx(gait.stride_time, abs=2e-3)
    names = gait.model.coordinate_names
    pct = np.linspace(0.0, 100.0, 101)
    for joint in ("hip_flexion_r", "knee_angle_r", "ankle_angle_r"):
        k = names.index(joint)
        ours = np.interp(pct, 100 * measured.time / measured.stride_time, measured.q[:, k])
        theirs = np.interp(pct, 100 * gait.time / gait.stride_time, gait.q[:, k])
        assert np.corrcoef(ours, theirs)[0, 1] > 0.995, joint


def test_the_push_off_off_the_plates_is_completed_from_the_next_stride(tmp_path):
    """Failure 4: the left push-off at the start of the cycle is on no plate. It is completed from
    the left stance on plate 2 one stride later (said in one line and in the gait), which gives
    the gait of the same trial with every stance on a plate: Eq. 2 within 1 % (measured
    2026-12-23: 0.43 %; the two cycles' ends differ by 0.5 ms, from the kinematics against from the
    next heel strike) and residual forces within 1 % of body weight RMS of it. Read without the completion (the left force held
    at 0 there, as before), Eq. 2 and the vertical residual are far off (measured 2026-12-23:
    Eq. 2 -6 %, residual 0.2 body weights RMS), and a warning says so."""
    trial = two_plate()
    weight = trial.gait.model.mass * trial.gait.model.gravity
    measured = read(write_opensim_trial(trial, tmp_path / "two"))
    reference = read(write_opensim_trial(all_stances_on_plates(trial), tmp_path / "all"))
    completed = measured.solver["completed"]
    assert [(c["foot"], c["from_strides"]) for c in completed] == [("foot_l", 1)]
    assert completed[0]["start_s"] == pytest.approx(measured.solver["cycle"]["start_s"])
    assert 0.03 < (completed[0]["end_s"] - completed[0]["start_s"]) / measured.stride_time < 0.15
    assert any(w.startswith("completed from periodicity") and "foot_l" in w for w in measured.solver["warnings"])
    assert measured.objective == pytest.approx(reference.objective, rel=0.01)
    rms = lambda g: np.sqrt(np.mean(g.moments[:, :2] ** 2, axis=0)) / weight  # noqa: E731
    assert np.all(np.abs(rms(measured) - rms(reference)) < 0.01)
    import walkassist.gait.data.lab as data

    def no_completion(loads, events, t0, period, stride, only_leg, weight):
        return loads, []

    original = data._covered_loads
    try:
        data._covered_loads = no_completion
        uncompleted = read(write_opensim_trial(trial, tmp_path / "two"))
    finally:
        data._covered_loads = original
    assert abs(uncompleted.objective / reference.objective - 1.0) > 0.03
    assert rms(uncompleted)[1] > 0.10
    assert any("pelvis residual forces" in w for w in uncompleted.solver["warnings"])


def test_a_foot_on_no_plate_is_refused_or_analysed_through_the_covered_leg(tmp_path):
    """Failure 4, the other case: only the right foot on a plate. The left stances are nowhere in
    the trial, so the data route refuses, naming the interval; ``only_leg="r"`` analyses the right
    leg from its own plate and mirrors it, which for this left/right-symmetric prediction gives the
    Eq. 2 of the trial with every stance on a plate within 1 %."""
    one = overground_trial(coarse(), plates=(("r", 0.0),))
    files = write_opensim_trial(one, tmp_path / "one")
    from walkassist.errors import InputError

    with pytest.raises(InputError) as refused:
        read(files)
    message = str(refused.value)
    assert "\n" not in message and "% of the cycle" in message and "foot_l" in message and "--only-leg" in message
    right = read(files, only_leg="r")
    reference = read(write_opensim_trial(all_stances_on_plates(one), tmp_path / "all"))
    assert right.objective == pytest.approx(reference.objective, rel=0.01)
    names = right.model.coordinate_names
    later = np.mod(right.time + 0.5 * right.stride_time, right.stride_time)
    for joint in ("hip_flexion", "knee_angle", "ankle_angle"):
        np.testing.assert_allclose(right.moments[:, names.index(f"{joint}_l")],
                                   np.interp(later, right.time, right.moments[:, names.index(f"{joint}_r")]), atol=1e-9)
    assert "foot_r's loads only" in right.solver["only_leg"]


def test_without_osim_a_warning_names_the_hip_centre_and_osim_fixes_it(tmp_path, capsys):
    """Failure 5: kinematics of a model whose pelvis origin is 7 cm from the hips, read without
    --osim: a warning names --osim (the residual moment is several times what the typical OpenSim
    hip centre gives); with --osim, no warning and the Eq. 2 of the hip-centred files (0.5 %)."""
    trial = two_plate()
    centred = read(write_opensim_trial(trial, tmp_path / "centred"))
    files = write_opensim_trial(trial, tmp_path / "origin", hip_in_pelvis=SUBJECT_HIP)
    (tmp_path / "subject.osim").write_text(SUBJECT_OSIM % SUBJECT_HIP)
    code, _, stderr = run(capsys, "gait", "--from-data", files["kinematics"], "--external-loads",
                          files["external_loads"], "--out", tmp_path / "a")
    assert code == 0 and "give --osim SUBJECT.osim" in stderr
    code, _, stderr = run(capsys, "gait", "--from-data", files["kinematics"], "--external-loads",
                          files["external_loads"], "--osim", tmp_path / "subject.osim", "--out", tmp_path / "b")
    assert code == 0 and "--osim" not in stderr and "pelvis residual moment" not in stderr
    assert Gait.load(tmp_path / "b").objective == pytest.approx(centred.objective, rel=5e-3)


def test_a_wrong_mass_is_named_with_the_mass_the_plates_imply(tmp_path):
    """Failure 5, the mass: the plates carry the body's weight on average over a cycle; read on an
    85 kg body the files of a 70 kg one say so, and name about 70 kg (2 %: the filter and the
    gating at 20 N remove a little impulse)."""
    trial = two_plate()
    files = write_opensim_trial(trial, tmp_path)
    assert not any("average over the cycle" in w for w in read(files).solver.get("warnings", []))
    heavy = read(files, model=HumanModel(1.70, 85.0))
    line = next(w for w in heavy.solver["warnings"] if "average over the cycle" in w)
    implied = float(line.split("mass is about ")[1].split(" kg")[0])
    assert implied == pytest.approx(70.0, rel=0.02) and "--mass" in line


def test_stance_comes_from_the_raw_forces_not_the_filtered(tmp_path):
    """Failure 6: the predicted gait read back through its own grf.mot at 6 Hz has the stance of
    its raw forces (the 20 N crossings, interpolated between frames), within 2 points of the
    prediction's own count of frames above 20 N (the frames are 1.6 % of the cycle apart), and not
    the stance of its filtered forces, whose ringing moves the crossings (measured 2026-12-23: 61.7 %
    against 56.4 % from the raw crossings and 55.0 % from the prediction's frames)."""
    gait = coarse()
    gait.save(tmp_path / "g")
    measured = from_data(gait.model, tmp_path / "g" / "kinematics.mot", grf=tmp_path / "g" / "grf.mot",
                         external_loads=tmp_path / "g" / "external_loads.xml")
    events = foot_events(gait.time, gait.foot_force("r")[:, 1])
    raw = sum(min(s.end, gait.stride_time) - max(s.start, 0.0) for s in events.stances) / gait.stride_time
    assert measured.stance_fraction == pytest.approx(raw, abs=1e-9)
    assert abs(measured.stance_fraction - gait.stance_fraction) < 0.02
    assert validate(measured).metric("stance_percent").value == pytest.approx(100 * raw, abs=1e-7)


def test_a_negative_reduction_reads_adds(tmp_path, capsys):
    """Failure 7: a design that raises Eq. 2, worn on a gait, says how much it adds."""
    from walkassist.optimize import evaluate_design

    gait = coarse()
    worse = {"u1": 0.45, "v1_m": 0.05, "u2": 0.7, "v2_m": 0.05, "d_s": -1.0, "stiffness_N_per_m": 2.0e4}
    from walkassist.device import Design

    evaluation = evaluate_design(gait, Design(worse["u1"], worse["v1_m"], worse["u2"], worse["v2_m"], worse["d_s"],
                                              worse["stiffness_N_per_m"]))
    assert evaluation.reduction_pct < 0
    last = evaluation.table().splitlines()[-1]
    assert f"adds {-evaluation.reduction_pct:.2f} %" in last and "less" not in last


# ------------------------------------------------------------------------- acceptance
def test_a_two_plate_trial_gives_the_predicted_gaits_eq2_and_step1_design(tmp_path):
    """A two-plate trial of the default predicted gait, read with default options: Eq. 2 within
    2 % of the prediction's (measured 2026-12-23: +0.49 %), and step 1 on it finds the same pair
    of bodies with the same band signs (the sign of v at each end) as step 1 on the prediction."""
    from walkassist.optimize import optimize_placement

    gait = default_mesh()
    trial = two_plate("default")
    measured = read(write_opensim_trial(trial, tmp_path), model=gait.model)
    assert measured.objective == pytest.approx(gait.objective, rel=0.02)
    ours, theirs = (optimize_placement(g, stiffness=5000.0) for g in (measured, gait))
    # the same spring: the same two bodies, each end on the same side of its band (sign of v);
    # which end is called 1 does not matter
    ends = lambda p: {p.body1: np.sign(p.v1), p.body2: np.sign(p.v2)}  # noqa: E731
    assert ends(ours) == ends(theirs)


def test_a_synthetic_c3d_gives_back_the_predicted_angles_and_moments(tmp_path):
    """The C3D route on a C3D made from the prediction (markers from the body's kinematics, each
    plate's six analog channels from its contact forces): the joint angles within 0.5 deg RMS with
    the default options (measured 2026-12-23: at most 0.42 deg, the 6 Hz filter), and the joint
    moments within 3 % RMS of their range read without the filter (measured: at most 1.8 %; with
    the 6 Hz filter the prediction's heel-strike transients are smoothed, 2-11 %, as in the .mot
    route). The inverse kinematics fits the markers to the file's single precision."""
    from walkassist.gait.data.c3d import from_c3d
    from walkassist.gait.data.lab_trial import write_c3d_trial

    gait = coarse()
    path = write_c3d_trial(two_plate(), tmp_path / "trial.c3d")
    pct = np.linspace(0.0, 100.0, 201)

    def on_phase(g, values):
        return np.array([np.interp(pct, 100 * g.time / g.stride_time, c) for c in values.T]).T

    default = from_c3d(gait.model, path)
    assert default.solver["inverse_kinematics"]["max_marker_error_m"] < 1e-6
    angles = np.degrees(np.sqrt(np.mean((on_phase(default, default.q[:, 3:]) - on_phase(gait, gait.q[:, 3:])) ** 2,
                                        axis=0)))
    assert np.all(angles < 0.5), angles
    unfiltered = from_c3d(gait.model, path, cutoff_hz=None)
    ours, theirs = on_phase(unfiltered, unfiltered.moments[:, 3:]), on_phase(gait, gait.moments[:, 3:])
    relative = np.sqrt(np.mean((ours - theirs) ** 2, axis=0)) / np.ptp(theirs, axis=0)
    assert np.all(relative < 0.03), relative


def test_several_trials_through_the_cli_give_a_mean_gait_with_its_spread(tmp_path, capsys):
    """Two trials of one subject (the same prediction started at two phases, one written with
    trailing tabs) through --from-data twice, and as C3D through a folder: OUT is the validated mean
    gait, OUT/trials/ each trial, OUT/trials.json the SD per point; identical cycles have zero spread
    and their mean is either of them (Eq. 2 within 0.5 %)."""
    from walkassist.gait.data.lab_trial import write_c3d_trial

    gait = coarse()
    first = write_opensim_trial(two_plate(), tmp_path / "a")
    second = write_opensim_trial(overground_trial(gait, first_phase=-0.4), tmp_path / "b", trailing_tabs=True)
    out = tmp_path / "mean"
    code, stdout, stderr = run(capsys, "gait", "--from-data", first["kinematics"], "--external-loads",
                               first["external_loads"], "--from-data", second["kinematics"], "--external-loads",
                               second["external_loads"], "--out", out)
    assert code == 0, stderr
    assert "mean of 2 trials" in stdout and sorted(p.name for p in (out / "trials").iterdir()) == ["1_ik", "2_ik"]
    spread = json.loads((out / "trials.json").read_text())
    assert len(spread["phase_percent"]) == 101
    assert max(spread["sd"]["q_knee_angle_r_deg_or_m"]) < 0.5
    assert Gait.load(out).objective == pytest.approx(Gait.load(out / "trials" / "1_ik").objective, rel=5e-3)
    folder = tmp_path / "c3d"
    write_c3d_trial(two_plate(), folder / "walk_01.c3d")
    write_c3d_trial(overground_trial(gait, first_phase=-0.4), folder / "walk_02.c3d")
    code, stdout, stderr = run(capsys, "gait", "--from-c3d", folder, "--out", tmp_path / "c3d_mean")
    assert code == 0, stderr
    assert sorted(p.name for p in (tmp_path / "c3d_mean" / "trials").iterdir()) == ["walk_01", "walk_02"]
