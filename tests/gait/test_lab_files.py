"""Lab files as labs write them, without a solve: readers as tolerant as OpenSim's, events from
the raw plate forces, the completion of a stance off the plates, and the wording of Eq. 2 changes.

The trials made from predicted gaits (one solve) are in ``test_lab_trials.py``; these tests use
small files written here and the normative gait, whose ground reactions have no centre of
pressure of their own (it is constructed as in ``test_data.py``).
"""

import numpy as np
import pytest

from walkassist.core.labels import change_label, reduction_words
from walkassist.errors import InputError
from walkassist.formats import read_mot, resolve_datafile, write_external_loads, write_mot
from walkassist.gait.data.events import (MIN_STANCE_S, complete_uncovered, foot_events, uncovered_intervals, unsupported_intervals)


# ------------------------------------------------------------------------------ readers
def _table_text(rows=20, sep="\t"):
    t = np.arange(rows) * 0.01
    lines = ["grf", "version=1", f"nRows={rows}", "nColumns=3", "inDegrees=no", "endheader",
             sep.join(["time", "ground_force_vx", "ground_force_vy"])]
    lines += [sep.join(repr(float(v)) for v in (ti, 10.0 * ti, 700.0 + ti)) for ti in t]
    return lines


@pytest.mark.parametrize("ending", ["\n", "\r\n"])
def test_trailing_tabs_and_crlf_read_as_the_clean_file(tmp_path, ending):
    """A tab after every line's last field (header and rows) and CRLF endings, as several writers
    leave them: the same table as the clean file, bit for bit."""
    clean = tmp_path / "clean.mot"
    clean.write_text("\n".join(_table_text()) + "\n")
    messy = tmp_path / "messy.mot"
    messy.write_bytes((ending.join(line + "\t" for line in _table_text()) + ending).encode())
    a, b = read_mot(clean), read_mot(messy)
    assert a.labels == b.labels and np.array_equal(a.data, b.data)


def test_an_empty_cell_within_the_columns_is_still_an_error(tmp_path):
    """Only fields after the last column are dropped: a missing value names its line and column."""
    lines = _table_text()
    lines[9] = lines[9].rsplit("\t", 1)[0] + "\t"
    path = tmp_path / "a.mot"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError, match=r"line 10, column 'ground_force_vy' = ''"):
        read_mot(path)


def test_the_older_header_style_reads(tmp_path):
    """SIMM / OpenSim 3 motion headers: ``datacolumns N`` and ``datarows N`` lines (checked like
    nColumns and nRows), a ``range`` line, space-separated columns."""
    rows = [f"{0.01 * k:.2f} {k * 1.5:.3f} {-k:.1f}" for k in range(12)]
    text = "\n".join(["trial", "datacolumns 3", "datarows 12", "range 0 0.11", "endheader",
                      "time knee_angle_r hip_flexion_r", *rows]) + "\n"
    (tmp_path / "old.mot").write_text(text)
    table = read_mot(tmp_path / "old.mot", ["knee_angle_r"], check_degrees=False)
    assert table.data.shape == (12, 3) and table.column("knee_angle_r")[2] == 3.0
    (tmp_path / "bad.mot").write_text(text.replace("datarows 12", "datarows 13"))
    with pytest.raises(InputError, match="line 3, nrows"):
        read_mot(tmp_path / "bad.mot", check_degrees=False)


def test_a_windows_datafile_path_is_found_by_its_name_next_to_the_xml(tmp_path):
    """The path of the machine that wrote the ExternalLoads does not exist here; the file of that
    name next to the XML is used, and one line says so; if neither exists, the message says that
    --grf gives the file."""
    written = r"C:\Users\lab\Trials\GRF_gait_15.mot"
    write_external_loads(tmp_path / "loads.xml", written)
    with pytest.raises(InputError) as missing:
        resolve_datafile(tmp_path / "loads.xml", written)
    assert "GRF_gait_15.mot" in str(missing.value) and "--grf" in str(missing.value)
    write_mot(tmp_path / "GRF_gait_15.mot", [0.0, 0.01], {"a": [1.0, 2.0]}, in_degrees=False)
    path, note = resolve_datafile(tmp_path / "loads.xml", written)
    assert path == tmp_path / "GRF_gait_15.mot"
    assert "\n" not in note and written in note and "next to the ExternalLoads file" in note
    assert resolve_datafile(tmp_path / "loads.xml", "GRF_gait_15.mot") == (path, None)


# ------------------------------------------------------------------------------- events
def _stance_signal(time, starts, length, peak=800.0):
    """A half-sine vertical force of ``length`` s from each start."""
    force = np.zeros_like(time)
    for s in starts:
        inside = (time >= s) & (time <= s + length)
        force[inside] = peak * np.sin(np.pi * (time[inside] - s) / length)
    return force


def test_events_are_the_threshold_crossings_of_the_raw_force(rng):
    """Heel strikes and toe-offs where the half sine crosses 20 N (analytic, to the
    interpolation between 1 kHz samples), a stance cut by the file's start without a measured
    heel strike, noise around the threshold merged, and a short touch not a stance."""
    time = np.arange(0.0, 2.5, 0.001)
    length, peak = 0.62, 800.0
    force = _stance_signal(time, [-0.3, 0.9], length, peak)
    touch = (time > 2.0) & (time < 2.0 + 0.5 * MIN_STANCE_S)
    force[touch] = 60.0
    force += 2.0 * rng.standard_normal(len(time)) * (force < 25.0) * (force > 15.0)
    events = foot_events(time, force)
    delay = length / np.pi * np.arcsin(20.0 / peak)
    assert len(events.stances) == 2 and not events.stances[0].heel_strike_measured
    assert events.heel_strikes == pytest.approx([0.9 + delay], abs=2e-3)
    assert events.toe_offs == pytest.approx([-0.3 + length - delay, 0.9 + length - delay], abs=2e-3)


@pytest.mark.parametrize("first_above_n, measured", [(7e-8, True), (-7e-8, True), (5.0, False)])
def test_a_file_that_starts_on_the_threshold_starts_at_a_heel_strike(first_above_n, measured):
    """A predicted gait's files start where the right foot's force equals 20 N to the solver's
    tolerance, on either side: that is a measured heel strike at the first sample; a file that
    starts 5 N above it was cut inside the stance (no heel strike). The same at the end."""
    time = np.linspace(0.0, 1.0, 101)
    force = (20.0 + first_above_n + 600.0 * np.sin(np.pi * time / 0.62)) * (time < 0.62)
    events = foot_events(time, force)
    assert events.stances[0].heel_strike_measured == measured
    if measured:
        assert events.heel_strikes == pytest.approx([0.0], abs=1e-9)
    mirrored = foot_events(time, force[::-1])
    assert mirrored.stances[-1].toe_off_measured == measured


def test_a_stance_off_the_plates_is_completed_exactly_from_the_next_stride():
    """A periodic foot whose first stance fell off the plate: the gap is found where the same
    foot's measured stance one stride later says it must be, and completing it gives back the
    force and the moment of the full signal (the point of application moved back by the
    stride): to rounding, away from the gap's two boundary samples."""
    period, stride, length = 1.05, 1.37, 0.62
    time = np.arange(-0.6, 1.9, 0.001)
    starts = [-0.525, 0.525]
    fy = _stance_signal(time, starts, length)
    fx = 0.2 * _stance_signal(time, starts, length) * np.cos(2 * np.pi * time / period)
    stance_index = np.floor((time + 0.525) / period)  # 0 for the first stance, 1 for the next
    cop = 0.3 + stride * stance_index + 0.25 * np.mod(time + 0.525, period) / length
    full_force, full_moment = np.column_stack([fx, fy]), cop * fy
    measured = time > 0.3
    force, moment = full_force * measured[:, None], full_moment * measured
    events = {"l": foot_events(time, force[:, 1])}
    t0 = 0.0
    gaps = uncovered_intervals(events, t0, period)
    assert [(g.side, g.strides) for g in gaps] == [("l", 1)]
    delay = length / np.pi * np.arcsin(20.0 / 800.0)
    assert gaps[0].start == pytest.approx(t0) and gaps[0].end == pytest.approx(-0.525 + length - delay, abs=1e-3)
    completed_force, completed_moment = complete_uncovered(time, force, moment, gaps, period, stride)
    inside = (time >= t0 + 0.002) & (time <= 0.3)
    np.testing.assert_allclose(completed_force[inside], full_force[inside], atol=1e-6 * 800)
    np.testing.assert_allclose(completed_moment[inside], full_moment[inside], atol=1e-6 * 800 * 3)


def test_a_foot_on_no_plate_at_all_is_found_by_the_other_foots_forces():
    """Walking has no flight: where the measured feet carry under a quarter of the body weight
    together, a foot stands off the plates."""
    time = np.arange(0.0, 1.0, 0.001)
    right = _stance_signal(time, [0.0], 0.6, 800.0)
    holes = unsupported_intervals(time, right, 700.0)
    assert len(holes) >= 1
    assert holes[-1][0] == pytest.approx(0.6 - 0.6 / np.pi * np.arcsin(0.25 * 700 / 800), abs=2e-3)
    assert holes[-1][1] == pytest.approx(time[-1])


# ------------------------------------------------------------------------------ wording
@pytest.mark.parametrize("value,digits,words,label", [
    (1.024, 2, "1.02 % less", "-1.0 %"),
    (-1.024, 2, "adds 1.02 %", "+1.0 %"),
    (-0.004, 2, "unchanged (0.00 %)", "+0.0 %"),
    (12.34, 1, "12.3 % less", "-12.3 %"),
])
def test_a_negative_reduction_is_said_as_an_increase(value, digits, words, label):
    assert reduction_words(value, digits) == words
    assert change_label(value) == label


# ------------------------------------------------------------------ coordinate names
def test_a_rajagopal_knee_positive_in_flexion_reads_as_gait2392s(tmp_path):
    """Rajagopal and Lai-Arnold models' knee_angle is positive in flexion; their files carry a
    knee_angle_r_beta column. Such a file gives the gait of the gait2392-convention file (knee
    negated), and says so; a file naming the knee otherwise is refused naming what it has."""
    from tests.gait.test_data import NAMES, TRANSLATIONS, recording, write_lab_files

    from walkassist import HumanModel
    from walkassist.gait import from_data

    time, q, loads, moments = recording()
    usual = write_lab_files(tmp_path / "gait2392", time, q, loads, moments)
    angles = {n: q[:, k] if n in TRANSLATIONS else np.degrees(q[:, k]) for k, n in enumerate(NAMES)}
    for side in ("r", "l"):
        angles[f"knee_angle_{side}"] = -angles[f"knee_angle_{side}"]
        angles[f"knee_angle_{side}_beta"] = angles[f"knee_angle_{side}"]
    write_mot(tmp_path / "rajagopal.mot", time, angles, in_degrees=True)
    model = HumanModel()
    a = from_data(model, usual["kinematics.mot"], external_loads=usual["loads.xml"])
    b = from_data(model, tmp_path / "rajagopal.mot", external_loads=usual["loads.xml"])
    np.testing.assert_allclose(b.q, a.q, atol=1e-12)
    assert any("positive in flexion" in line for line in b.solver["read"])
    renamed = {("knee_flexion_r" if n == "knee_angle_r" else n): v for n, v in angles.items() if "beta" not in n}
    write_mot(tmp_path / "renamed.mot", time, renamed, in_degrees=True)
    with pytest.raises(InputError) as err:
        from_data(model, tmp_path / "renamed.mot", external_loads=usual["loads.xml"])
    assert "knee_angle_r missing; found knee_flexion_r" in str(err.value) and "Rajagopal" in str(err.value)
