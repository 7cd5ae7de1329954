"""Numerical guards: NaN or inf in any array or stage output stops the run with a message saying
where it appeared; the failing stage leaves no folder; saved gaits with a NaN edited in do not load."""

import json
import math
import pickle

import numpy as np
import pytest
from click.testing import CliRunner

import walkassist.study
from walkassist import HumanModel
from walkassist.cli import cli
from walkassist.core.guards import check_finite, check_output_files
from walkassist.errors import InputError, NumericalError, WalkassistError
from walkassist.formats import read_table, write_table
from walkassist.gait import Gait
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.study.stages import MARKER, Stage, run_stages

COLUMNS = ["pelvis_tx", "hip_flexion_r", "knee_angle_r"]


# ---------------------------------------------------------------------------- check_finite
def test_check_finite_names_the_first_non_finite_column_row_time_and_value():
    time = np.linspace(0.0, 1.1, 50)
    values = np.zeros((50, 3))
    values[37, 1] = np.nan
    values[40, 2] = np.inf  # later in row-major order: not the one reported
    with pytest.raises(NumericalError) as caught:
        check_finite("stage 'gait_1.30'", "moments", values, COLUMNS, time)
    message = str(caught.value)
    assert message == (f"stage 'gait_1.30': non-finite value in moments column hip_flexion_r at row 37 "
                       f"(t = {time[37]:.3f} s): nan")
    assert caught.value.where == "stage 'gait_1.30'" and math.isnan(caught.value.value)


def test_check_finite_passes_finite_arrays_and_indexes_other_shapes():
    check_finite("here", "a", np.arange(12.0).reshape(3, 4))
    check_finite("here", "empty", np.zeros((0, 3)))
    with pytest.raises(NumericalError, match=r"here: non-finite value in v\[4\]: -inf"):
        check_finite("here", "v", [0.0, 1.0, 2.0, 3.0, -np.inf])
    with pytest.raises(NumericalError, match=r"column 2 at row 1: inf"):
        check_finite("here", "a", [[0.0, 0.0, 0.0], [0.0, 0.0, np.inf]])


def test_numerical_error_is_a_walkassist_error_and_pickles():
    error = NumericalError("stage 'x'", "a.csv column y at line 3", float("nan"))
    assert isinstance(error, WalkassistError) and not isinstance(error, InputError)
    copy = pickle.loads(pickle.dumps(error))
    assert type(copy) is NumericalError and str(copy) == str(error)
    assert (copy.where, copy.entry) == (error.where, error.entry) and math.isnan(copy.value)


# ---------------------------------------------------------------------------- stage boundary
def _csv_with(value, row=37, column="hip_flexion_r"):
    """A walkassist-style CSV (comment, units, header, 50 rows) with ``value`` at one cell."""
    time = np.linspace(0.0, 1.1, 50)
    data = np.zeros((50, len(COLUMNS)))
    data[row - 1, COLUMNS.index(column)] = value
    lines = ["# walkassist moments", "# units: s," + ",".join(["N"] + ["N m"] * (len(COLUMNS) - 1)),
             "time," + ",".join(COLUMNS)]
    lines += [",".join(repr(float(v)) for v in (t, *r)) for t, r in zip(time, data)]
    return "\n".join(lines) + "\n", time[row - 1]


def _nan_csv_stage(ctx):
    (ctx.out / "ok.json").write_text(json.dumps({"status": "Infeasible_Problem_Detected", "inf_pr": 1e-9}))
    (ctx.out / "moments.csv").write_text(_csv_with(float("nan"))[0])


def _nan_json_stage(ctx):
    (ctx.out / "sub").mkdir()
    (ctx.out / "sub" / "result.json").write_text(json.dumps({"designs": [{"k_N_per_m": 1.0},
                                                                         {"k_N_per_m": float("inf")}]}))


def _inf_mot_stage(ctx):
    (ctx.out / "grf.mot").write_text("grf\nversion=1\ninDegrees=no\nendheader\ntime\tground_force_r_vy\n"
                                     "0.0\t700.0\n0.5\t-inf\n1.0\t650.0\n")


def _clean_stage(ctx):
    text, _ = _csv_with(1.5)
    (ctx.out / "moments.csv").write_text(text)
    (ctx.out / "info.json").write_text(json.dumps({"solver": "IPOPT", "info": "inf_pr below tolerance",
                                                   "values": [1.0, 2.5]}))
    (ctx.out / "notes.txt").write_text("nan and inf in a text file are only words")
    (ctx.out / "device.csv").write_text("time,body,force_N\n0.0,infant_thigh,1.0\n1.0,nano_shank,2.0\n")


@pytest.mark.parametrize("jobs", [1, 2], ids=["1 job", "2 jobs"])
@pytest.mark.parametrize("function,needles", [
    (_nan_csv_stage, ["moments.csv column hip_flexion_r at line 40 (data row 37, t = 0.808 s): nan"]),
    (_nan_json_stage, ["sub/result.json at designs[1].k_N_per_m: inf"]),
    (_inf_mot_stage, ["grf.mot column ground_force_r_vy at line 7 (data row 2, t = 0.500 s): -inf"]),
], ids=["csv nan", "json inf", "mot -inf"])
def test_a_stage_writing_non_finite_numbers_fails_and_leaves_no_folder(tmp_path, function, needles, jobs):
    out = tmp_path / "run"
    stages = [Stage("first", _clean_stage), Stage("toy", function, upstream=("first",))]
    with pytest.raises(NumericalError) as caught:
        run_stages(stages, {}, out, progress="quiet", version="1", jobs=jobs)
    message = str(caught.value)
    assert message.startswith("stage 'toy': non-finite value in "), message
    for needle in needles:
        assert needle in message, (needle, message)
    assert sorted(p.name for p in out.iterdir()) == ["first"]  # no toy/, no .toy.tmp-*
    assert (out / "first" / MARKER).is_file()


def test_a_clean_stage_passes_the_scan(tmp_path):
    records = run_stages([Stage("clean", _clean_stage)], {}, tmp_path / "run", progress="quiet", version="1")
    assert records["clean"].status == "ran"
    assert sorted(p.name for p in (tmp_path / "run" / "clean").iterdir()) == sorted(
        [MARKER, "moments.csv", "info.json", "notes.txt", "device.csv"])


def test_the_csv_time_is_that_of_the_offending_row(tmp_path):
    text, t = _csv_with(float("-inf"), row=12, column="knee_angle_r")
    (tmp_path / "a.csv").write_text(text)
    with pytest.raises(NumericalError) as caught:
        check_output_files("here", tmp_path, ["a.csv"])
    assert f"a.csv column knee_angle_r at line 15 (data row 12, t = {t:.3f} s): -inf" in str(caught.value)


def _nan_builder(config):
    return [Stage("toy", _nan_csv_stage, upstream=("model",))]


def test_reproduce_with_a_nan_stage_is_one_line_exit_1_and_no_summary(tmp_path, monkeypatch):
    monkeypatch.setattr(walkassist.study, "STAGE_BUILDERS", (walkassist.study.model_stages, _nan_builder))
    out = tmp_path / "study"
    result = CliRunner().invoke(cli, ["reproduce", "--quiet", "--jobs", "1", "--out", str(out)],
                                catch_exceptions=False)
    assert result.exit_code == 1, result.output
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: stage 'toy': non-finite value in moments.csv"), lines
    assert "column hip_flexion_r at line 40" in lines[0] and "Traceback" not in result.output
    assert not (out / "toy").exists() and not (out / "summary.json").exists()
    assert not list(out.glob(".toy.*"))
    assert (out / "model" / MARKER).is_file()  # finished work is kept


# ---------------------------------------------------------------------------- loading
@pytest.fixture(scope="module")
def gait_folder(tmp_path_factory):
    """A saved synthetic (seeded, unsolved) gait."""
    folder = tmp_path_factory.mktemp("gait") / "gait"
    synthetic_gait(HumanModel(), 1.3, frames=41, seed=3).save(folder)
    return folder


def _edited_copy(source, tmp_path, file, edit):
    folder = tmp_path / "edited"
    folder.mkdir()
    for path in source.iterdir():
        (folder / path.name).write_bytes(path.read_bytes())
    lines = (folder / file).read_text().splitlines()
    edit(lines)
    (folder / file).write_text("\n".join(lines) + "\n")
    return folder


def _set_cell(lines, line_number, column, token, sep=","):
    labels = next(line for line in lines if line.startswith("time")).split(sep)
    fields = lines[line_number - 1].split(sep)
    fields[labels.index(column)] = token
    lines[line_number - 1] = sep.join(fields)


def test_the_saved_gait_itself_loads(gait_folder):
    assert isinstance(Gait.load(gait_folder), Gait)


@pytest.mark.parametrize("file,column,line,token", [
    ("moments.csv", "hip_flexion_r", 20, "nan"),
    ("states.csv", "qd_knee_angle_l", 9, "inf"),
    ("contact_forces.csv", "r_heel_Fy", 30, "-inf"),
    ("powers.csv", "ankle_angle_r", 5, "NaN"),
])
def test_load_gait_refuses_a_nan_edited_into_a_table(gait_folder, tmp_path, file, column, line, token):
    folder = _edited_copy(gait_folder, tmp_path, file, lambda lines: _set_cell(lines, line, column, token))
    with pytest.raises(InputError) as caught:
        Gait.load(folder)
    assert caught.value.field == f"{folder / file} line {line}, column {column!r}"
    assert caught.value.value == token and "finite" in caught.value.allowed


def test_load_gait_refuses_inf_in_kinematics_mot(gait_folder, tmp_path):
    folder = _edited_copy(gait_folder, tmp_path, "kinematics.mot",
                          lambda lines: _set_cell(lines, 12, "knee_angle_r", "inf", sep="\t"))
    with pytest.raises(InputError) as caught:
        Gait.load(folder)
    assert caught.value.field == f"{folder / 'kinematics.mot'} line 12, column 'knee_angle_r'"


def test_load_gait_refuses_nan_in_gait_json(gait_folder, tmp_path):
    def edit(lines):
        k = next(k for k, line in enumerate(lines) if '"speed_m_s"' in line)
        lines[k] = lines[k].split(":")[0] + ": NaN,"

    folder = _edited_copy(gait_folder, tmp_path, "gait.json", edit)
    with pytest.raises(InputError) as caught:
        Gait.load(folder)
    assert caught.value.field == f"{folder / 'gait.json'}: scalars.speed_m_s"
    assert math.isnan(caught.value.value)


def test_read_table_names_file_line_and_column_of_a_nan(tmp_path):
    write_table(tmp_path / "t.csv", [0.0, 0.5, 1.0], {"hip_flexion_r": [0.1, 0.2, 0.3]}, {"hip_flexion_r": "rad"}, "t")
    lines = (tmp_path / "t.csv").read_text().splitlines()
    lines[4] = "0.5,nan"
    (tmp_path / "t.csv").write_text("\n".join(lines) + "\n")
    with pytest.raises(InputError) as caught:
        read_table(tmp_path / "t.csv")
    assert str(caught.value).startswith(f"{tmp_path / 't.csv'} line 5, column 'hip_flexion_r' = 'nan' is invalid")
