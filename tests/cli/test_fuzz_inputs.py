"""Input fuzzing: malformed joint-angle files and wrong command-line arguments are input errors.

Every case must end in :class:`walkassist.errors.InputError` (Python) or exit status 2 with exactly
one stderr line naming the file (and line/column) or the field, the value and what is allowed:
never a traceback, never an output folder, never a solve. The solver and the device optimizers are
replaced by a tripwire (``no_solver``), so an input that slips through fails the test at once
instead of starting a solve; ``test_the_valid_base_files_reach_the_tripwire`` shows that the
unmutated files do get that far, i.e. that every rejection below is caused by its mutation.
"""

import json
import math
import shutil
import subprocess
import sys
from dataclasses import dataclass, field, replace

import numpy as np
import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import walkassist.optimize.placement
import walkassist.optimize.stiffness
from walkassist import HumanModel
from walkassist.cli import cli
from walkassist.errors import InputError
from walkassist.gait import track
from walkassist.gait.data.synthetic import synthetic_gait
from walkassist.gait.nlp import collocation
from walkassist.gait.problems.track import MIN_DATA_FRAMES, TRACKABLE

MODEL = HumanModel()
REQUIRED = ("hip_flexion_r", "knee_angle_r", "ankle_angle_r")
#: Few examples per property, no deadline: the whole file runs in well under a minute.
FUZZ = settings(max_examples=60, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


class SolverReached(AssertionError):
    """An invalid input got past validation to a solve or an optimization."""


@pytest.fixture(autouse=True)
def no_solver(monkeypatch):
    """Trip on the first step of every solve (the collocation problem) and device optimization."""
    def tripwire(*args, **kwargs):
        raise SolverReached("an input reached the solver")

    monkeypatch.setattr(collocation.HalfCycleProblem, "__init__", tripwire)
    monkeypatch.setattr(collocation.HalfCycleProblem, "solve", tripwire)  # NLPs built earlier are reused
    monkeypatch.setattr(walkassist.optimize.placement, "BatchObjective", tripwire)
    monkeypatch.setattr(walkassist.optimize.stiffness, "BatchObjective", tripwire)


# ---------------------------------------------------------------------------- data files
@dataclass
class DataFile:
    """A joint-angle file as text cells, so that mutations know the line of every cell.

    ``fmt`` is ``"mot"`` (tab-separated, ``inDegrees`` header) or ``"csv"`` (optional ``# units:``).
    """

    fmt: str
    labels: list
    rows: list
    in_degrees: bool
    units: list | None = None
    extra_header: list = field(default_factory=list)

    def header(self) -> list:
        if self.fmt == "mot":
            return ["angles", "version=1", f"nRows={len(self.rows)}", f"nColumns={len(self.labels)}",
                    f"inDegrees={'yes' if self.in_degrees else 'no'}", *self.extra_header, "endheader"]
        return ["# joint angles", *([f"# units: {','.join(self.units)}"] if self.units else [])]

    @property
    def sep(self) -> str:
        return "\t" if self.fmt == "mot" else ","

    def label_line(self) -> int:
        """1-based line number of the column labels."""
        return len(self.header()) + 1

    def line_of(self, row: int) -> int:
        """1-based line number of data row ``row`` (0-based)."""
        return self.label_line() + 1 + row

    def text(self) -> str:
        lines = [*self.header(), self.sep.join(self.labels), *(self.sep.join(r) for r in self.rows)]
        return "\n".join(lines) + "\n"

    def write(self, directory, stem="angles"):
        path = directory / f"{stem}.{self.fmt}"
        path.write_text(self.text(), encoding="utf-8")
        return path

    def drop_column(self, label: str) -> "DataFile":
        k = self.labels.index(label)
        return replace(self, labels=[x for j, x in enumerate(self.labels) if j != k],
                       rows=[[x for j, x in enumerate(r) if j != k] for r in self.rows],
                       units=None if self.units is None else [x for j, x in enumerate(self.units) if j != k])


def curves(frames=51, stride_time=1.05, speed=1.2):
    """One plausible cycle (rad, m): enough to be read, never solved."""
    time = np.linspace(0.0, stride_time, frames)
    phase = 2 * np.pi * time / stride_time
    return time, {"pelvis_tx": speed * time, "pelvis_tilt": 0.03 * np.sin(2 * phase),
                  "hip_flexion_r": 0.35 * np.cos(phase), "knee_angle_r": -0.5 * (1 - np.cos(phase - 0.5)),
                  "ankle_angle_r": 0.15 * np.sin(phase)}


def data_file(fmt="mot", degrees=True, written_in_degrees=None, frames=51, stride_time=1.05, speed=1.2,
              angle_scale=1.0, units=True) -> DataFile:
    """A valid file (unless told otherwise): angles written in degrees when ``written_in_degrees``
    (default: as declared by ``degrees``), times ``angle_scale``."""
    written_in_degrees = degrees if written_in_degrees is None else written_in_degrees
    time, columns = curves(frames, stride_time, speed)
    values = [time]
    for name, v in columns.items():
        if name != "pelvis_tx":
            v = angle_scale * (np.degrees(v) if written_in_degrees else v)
        values.append(v)
    rows = [[repr(float(x)) for x in row] for row in zip(*values)]
    labels = ["time", *columns]
    unit_list = None
    if fmt == "csv" and (units or degrees):
        unit_list = ["s", "m", *(["deg" if degrees else "rad"] * (len(labels) - 2))]
    return DataFile(fmt, labels, rows, degrees, unit_list)


FORMATS = [("mot", True), ("mot", False), ("csv", True), ("csv", False)]
formats = st.sampled_from(FORMATS)


def assert_rejected(path, *needles):
    """``track`` raises a one-line InputError naming ``path`` and every needle, and
    ``walkassist track PATH`` prints exactly that line, exits 2 and writes no output folder."""
    with pytest.raises(InputError) as caught:
        track(MODEL, path)
    message = str(caught.value)
    assert "\n" not in message and str(path) in message, message
    for needle in needles:
        assert needle in message, (needle, message)
    out = path.parent / "out"
    result = CliRunner().invoke(cli, ["track", str(path), "--out", str(out)], catch_exceptions=False)
    assert result.exit_code == 2, result.output
    assert result.stderr == f"error: {' '.join(message.split())}\n"
    assert "Traceback" not in result.output and not out.exists()
    return caught.value


@pytest.mark.parametrize("fmt,degrees", FORMATS)
def test_the_valid_base_files_reach_the_tripwire(tmp_path, fmt, degrees):
    path = data_file(fmt, degrees).write(tmp_path)
    with pytest.raises(SolverReached):
        track(MODEL, path)
    with pytest.raises(SolverReached):
        CliRunner().invoke(cli, ["track", str(path), "--out", str(tmp_path / "out")], catch_exceptions=False)
    assert not (tmp_path / "out").exists()


NON_FINITE = ["nan", "NaN", "-nan", "inf", "-inf", "+inf", "Infinity", "1e999", "-1e400"]


@FUZZ
@given(formats, st.integers(0, 50), st.integers(0, 5), st.sampled_from(NON_FINITE))
def test_a_non_finite_cell_is_named_by_line_and_column(tmp_path, fmt_degrees, row, column, token):
    data = data_file(*fmt_degrees)
    data.rows[row][column] = token
    assert_rejected(data.write(tmp_path), f"line {data.line_of(row)}, column {data.labels[column]!r}",
                    f"= {token!r}", "a finite number")


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


# Letters, marks, digits, punctuation, symbols and spaces: no separators and no line breaks.
cell_text = st.text(st.characters(categories=["L", "M", "N", "P", "S", "Zs"], exclude_characters=",\t"),
                    max_size=12).filter(lambda s: not _is_float(s))


@FUZZ
@given(formats, st.integers(0, 50), st.integers(0, 5), cell_text)
def test_a_cell_that_is_not_a_number_is_named_by_line_and_column(tmp_path, fmt_degrees, row, column, token):
    data = data_file(*fmt_degrees)
    data.rows[row][column] = token
    assert_rejected(data.write(tmp_path), f"line {data.line_of(row)}, column {data.labels[column]!r}",
                    f"= {token.strip()!r}", "a number")


@FUZZ
@given(formats, st.integers(1, 50), st.sampled_from(["duplicate", "earlier"]), st.floats(1e-6, 5.0))
def test_duplicate_or_decreasing_time_is_named_by_line(tmp_path, fmt_degrees, row, kind, step):
    data = data_file(*fmt_degrees)
    previous = float(data.rows[row - 1][0])
    data.rows[row][0] = repr(previous if kind == "duplicate" else previous - step)
    error = assert_rejected(data.write(tmp_path), f"line {data.line_of(row)}, column 'time'", "strictly increasing")
    assert ("duplicate" in str(error.value)) == (kind == "duplicate")


@FUZZ
@given(formats, st.permutations(range(51)))
def test_shuffled_frames_are_rejected_at_the_first_step_back_in_time(tmp_path, fmt_degrees, order):
    data = data_file(*fmt_degrees)
    if list(order) == sorted(order):
        order = list(reversed(order))
    data.rows = [data.rows[k] for k in order]
    first = next(k for k in range(1, len(order)) if order[k] < order[k - 1])
    assert_rejected(data.write(tmp_path), f"line {data.line_of(first)}, column 'time'", "strictly increasing")


@FUZZ
@given(formats, st.integers(0, MIN_DATA_FRAMES - 1))
def test_too_few_frames_or_a_header_only(tmp_path, fmt_degrees, frames):
    data = data_file(*fmt_degrees)
    data.rows = data.rows[:frames]
    assert_rejected(data.write(tmp_path), f"'{frames} data rows'", f"at least {MIN_DATA_FRAMES} rows")


other_names = st.from_regex(r"[a-z][a-z0-9_]{0,15}", fullmatch=True).filter(
    lambda s: s not in TRACKABLE and s not in ("time", "pelvis_tx", "pelvis_ty"))


@FUZZ
@given(formats, st.sampled_from(REQUIRED), st.one_of(st.none(), other_names))
def test_a_missing_or_misnamed_required_column_is_named(tmp_path, fmt_degrees, column, new_name):
    data = data_file(*fmt_degrees)
    if new_name is None:
        data = data.drop_column(column)
    else:
        data.labels[data.labels.index(column)] = new_name
    assert_rejected(data.write(tmp_path), f"columns = '{column}'", "hip_flexion_r, knee_angle_r and ankle_angle_r")


@FUZZ
@given(formats, st.one_of(other_names, st.sampled_from(["", "t", "Time_s", "frame"])))
def test_a_first_column_that_is_not_time(tmp_path, fmt_degrees, name):
    data = data_file(*fmt_degrees)
    data.labels[0] = name
    assert_rejected(data.write(tmp_path), f"line {data.label_line()}, column 1", "'time' as the first column")


@FUZZ
@given(formats, st.integers(1, 5), st.integers(1, 5))
def test_a_duplicate_column_name(tmp_path, fmt_degrees, source, target):
    data = data_file(*fmt_degrees)
    if source == target:
        target = source % 5 + 1
    data.labels[target] = data.labels[source]
    assert_rejected(data.write(tmp_path), f"line {data.label_line()}", f"column {data.labels[source]!r} twice")


@FUZZ
@given(formats, st.integers(0, 50), st.booleans())
def test_a_row_with_a_field_too_many_or_too_few(tmp_path, fmt_degrees, row, extra):
    data = data_file(*fmt_degrees)
    data.rows[row] = data.rows[row] + ["0.0"] if extra else data.rows[row][:-1]
    assert_rejected(data.write(tmp_path), f"line {data.line_of(row)}", f"'{6 + (1 if extra else -1)} fields'",
                    "6 fields")


@FUZZ
@given(st.sampled_from(["mot", "csv"]), st.floats(0.05, 2.0))
def test_radians_where_degrees_are_declared(tmp_path, fmt, scale):
    """``inDegrees=yes`` (or unit deg) with angles of about a radian."""
    data = data_file(fmt, degrees=True, written_in_degrees=False, angle_scale=scale)
    declared = "inDegrees=yes" if fmt == "mot" else "unit deg"
    assert_rejected(data.write(tmp_path), "look like radians", f"under {declared}")


@FUZZ
@given(st.sampled_from(["mot", "csv"]), st.booleans(), st.floats(0.2, 3.0))
def test_degrees_where_radians_are_declared(tmp_path, fmt, units, scale):
    """``inDegrees=no``, unit rad, or a CSV without units (SI) with angles in degrees."""
    data = data_file(fmt, degrees=False, written_in_degrees=True, angle_scale=scale, units=units)
    assert_rejected(data.write(tmp_path), "rad' is invalid", "within +-pi rad", "looks like degrees")


@FUZZ
@given(formats, st.one_of(st.floats(0.01, 0.49), st.floats(2.51, 100.0)))
def test_a_time_span_that_is_not_one_gait_cycle(tmp_path, fmt_degrees, stride_time):
    data = data_file(*fmt_degrees, stride_time=stride_time)
    assert_rejected(data.write(tmp_path), "time span", "one gait cycle of 0.5-2.5 s")


@FUZZ
@given(formats, st.one_of(st.floats(-50.0, 0.69), st.floats(1.81, 50.0)))
def test_a_speed_from_pelvis_tx_out_of_range_names_the_file(tmp_path, fmt_degrees, speed):
    data = data_file(*fmt_degrees, speed=speed)
    assert_rejected(data.write(tmp_path), "speed from pelvis_tx", "0.7-1.8 m/s")


units_text = st.from_regex(r"[A-Za-z/^ ]{0,8}", fullmatch=True)


@FUZZ
@given(st.integers(1, 5), units_text, st.booleans())
def test_csv_units_that_are_not_angles_or_lengths(tmp_path, column, unit, degrees):
    data = data_file("csv", degrees=degrees)
    allowed = {"m"} if data.labels[column] == "pelvis_tx" else {"deg", "degree", "degrees", "rad", "radian", "radians"}
    if unit.strip().lower() in allowed:
        unit = "furlong"
    data.units[column] = unit
    assert_rejected(data.write(tmp_path), f"column {data.labels[column]!r}: unit = {unit.strip()!r}",
                    "m (a translation)" if data.labels[column] == "pelvis_tx" else "rad or deg (an angle)")


@FUZZ
@given(st.integers(0, 9))
def test_a_units_line_of_the_wrong_length(tmp_path, count):
    data = data_file("csv")
    if count == len(data.labels):
        count = 0
    data.units = data.units[:count] if count < len(data.units) else data.units + ["m"] * (count - len(data.units))
    if not data.units:
        data.units = ["s"]
    assert_rejected(data.write(tmp_path), f"line 2 = '{len(data.units)} units'", f"{len(data.labels)} units")


@FUZZ
@given(st.sampled_from(["mot", "csv", "sto"]), st.binary(max_size=3000))
def test_random_bytes(tmp_path, suffix, content):
    path = tmp_path / f"garbage.{suffix}"
    path.write_bytes(content)
    assert_rejected(path)


@FUZZ
@given(st.sampled_from(["mot", "csv"]), st.text(max_size=400))
def test_random_text(tmp_path, suffix, content):
    path = tmp_path / f"text.{suffix}"
    path.write_text(content, encoding="utf-8", errors="surrogatepass")
    assert_rejected(path)


CORPUS = {
    "empty file": ("csv", "", ["'an empty file'"]),
    "blank lines only": ("mot", "\n \n\t\n", ["'an empty file'"]),
    "header only (csv)": ("csv", "# units: s,rad\ntime,hip_flexion_r\n", ["'0 data rows'"]),
    "header only (mot)": ("mot", "a\ninDegrees=yes\nendheader\ntime\thip_flexion_r\n", ["'0 data rows'"]),
    "no endheader": ("mot", data_file("mot").text().replace("endheader\n", ""), ["no 'endheader' line"]),
    "nothing after endheader": ("mot", "a\ninDegrees=yes\nendheader\n", ["no column labels"]),
    "inDegrees=maybe": ("mot", data_file("mot").text().replace("inDegrees=yes", "inDegrees=maybe"),
                        ["line 5, inDegrees = 'maybe'", "'yes' or 'no'"]),
    "nRows wrong": ("mot", data_file("mot").text().replace("nRows=51", "nRows=50"), ["line 3, nrows = 50", "51"]),
    "nColumns not a number": ("mot", data_file("mot").text().replace("nColumns=6", "nColumns=six"),
                              ["line 4, ncolumns = 'six'", "a whole number"]),
    "semicolon separated": ("csv", data_file("csv").text().replace(",", ";"), ["'time' as the first column"]),
    "NUL bytes": ("csv", "time,hip_flexion_r\n0\x00,1\n", ["binary content"]),
    "Latin-1 text": ("csv", None, ["undecodable byte"]),
    "knee positive in flexion": ("mot", None, ["knee_angle_r", "negative in flexion"]),
    "unknown suffix": ("txt", data_file("mot").text(), ["suffix .txt", "a .mot, .sto or .csv file"]),
}


@pytest.mark.parametrize("name", list(CORPUS))
def test_corpus_of_malformed_files(tmp_path, name):
    suffix, text, needles = CORPUS[name]
    path = tmp_path / f"case.{suffix}"
    if name == "Latin-1 text":
        path.write_bytes(data_file("csv").text().replace("joint angles", "Gelenkwinkel für Björn").encode("latin-1"))
    elif name == "knee positive in flexion":
        data = data_file("mot")
        k = data.labels.index("knee_angle_r")
        for row in data.rows:
            row[k] = repr(-float(row[k]))
        path.write_text(data.text())
    else:
        path.write_text(text, encoding="utf-8")
    assert_rejected(path, *needles)


# ---------------------------------------------------------------------------- CLI arguments
@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """A valid angle file and a valid (synthetic, seeded) gait folder, shared by the CLI tests."""
    root = tmp_path_factory.mktemp("inputs")
    data_file("mot").write(root)
    synthetic_gait(HumanModel(), 1.3, frames=41, seed=3).save(root / "gait")
    return root


def run_cli(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def assert_one_line(result, *needles):
    assert result.exit_code == 2, (result.exit_code, result.output)
    lines = result.stderr.splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert "Traceback" not in result.output
    return lines[0]


#: (command words before the option, option, allowed range of the number).
NUMBER_OPTIONS = [
    (["model"], "--height", (1.4, 2.1)), (["model"], "--mass", (35.0, 150.0)),
    (["gait"], "--speed", (0.7, 1.8)), (["gait", "--speed", "1.3"], "--height", (1.4, 2.1)),
    (["gait", "--speed", "1.3"], "--mass", (35.0, 150.0)),
    (["track", "{angles}"], "--speed", (0.7, 1.8)), (["track", "{angles}"], "--height", (1.4, 2.1)),
    (["track", "{angles}"], "--mass", (35.0, 150.0)),
    (["optimize-placement", "--gait", "{gait}"], "--stiffness", (0.0, math.inf)),
]


def _command(words, inputs):
    return [w.format(angles=inputs / "angles.mot", gait=inputs / "gait") for w in words]


def _outside(low, high):
    below = st.floats(max_value=low, exclude_max=True, allow_infinity=True, allow_nan=False)
    above = st.floats(min_value=high, exclude_min=True, allow_infinity=True, allow_nan=False)
    return st.one_of(below, above, st.just(math.nan)) if math.isfinite(high) else st.one_of(below, st.just(math.nan),
                                                                                              st.just(math.inf))


@FUZZ
@given(st.sampled_from(NUMBER_OPTIONS).flatmap(lambda o: st.tuples(st.just(o), _outside(*o[2]))))
def test_numbers_out_of_range_nan_or_inf(tmp_path, inputs, option_value):
    (words, option, (low, _)), value = option_value
    text = repr(value)
    out = tmp_path / "out"
    line = assert_one_line(run_cli(*_command(words, inputs), f"{option}={text}", "--out", out),
                           f"error: {option.lstrip('-')} = {text} is invalid: ")
    assert f"{low:g}" in line.split("is invalid: ")[1]
    assert not out.exists()


INTEGER_OPTIONS = [(["optimize-placement", "--gait", "{gait}"], "--seed"), (["reproduce"], "--jobs")]


@FUZZ
@given(st.sampled_from([(w, o, float) for w, o, _ in NUMBER_OPTIONS] + [(w, o, int) for w, o in INTEGER_OPTIONS]),
       st.text(st.characters(exclude_categories=["Cs"]), max_size=10))
def test_non_numbers_for_numeric_options(tmp_path, inputs, command, text):
    words, option, kind = command
    try:
        kind(text)
    except ValueError:
        pass
    else:
        text = text + "x"
    out = tmp_path / "out"
    assert_one_line(run_cli(*_command(words, inputs), f"{option}={text}", "--out", out),
                    f"Invalid value for '{option}'", "is not a valid")
    assert not out.exists()


@FUZZ
@given(st.integers(max_value=0))
def test_jobs_below_one(tmp_path, jobs):
    out = tmp_path / "out"
    assert_one_line(run_cli("reproduce", f"--jobs={jobs}", "--out", out), "--jobs", str(jobs), "x>=1")
    assert not out.exists()


def _gait_copy(inputs, tmp_path, edit):
    folder = tmp_path / "g"
    shutil.copytree(inputs / "gait", folder)
    edit(folder)
    return folder


def _other_mass(path):
    meta = json.loads(path.read_text())
    meta["model"]["mass_kg"] = 71.0
    return meta


NOT_GAIT_FOLDERS = {
    "empty folder": (lambda f: [p.unlink() for p in f.iterdir()], ["missing files gait.json"]),
    "states.csv missing": (lambda f: (f / "states.csv").unlink(), ["missing files states.csv"]),
    "gait.json not JSON": (lambda f: (f / "gait.json").write_text("{speed: 1.3"), ["gait.json line 1, column 2"]),
    "gait.json of another format": (lambda f: (f / "gait.json").write_text('{"format": "walkassist placement"}'),
                                    ["gait.json: format = 'walkassist placement'"]),
    "gait.json binary": (lambda f: (f / "gait.json").write_bytes(b"\xff\xfe\x00garbage"), ["binary content"]),
    "moments.csv one row": (lambda f: (f / "moments.csv").write_text(
        "\n".join((f / "moments.csv").read_text().splitlines()[:4]) + "\n"), ["moments.csv = '1 data rows'"]),
    "model.osim not XML": (lambda f: (f / "model.osim").write_text("<OpenSimDocument>"), ["model.osim line"]),
    "another body in gait.json": (lambda f: (f / "gait.json").write_text(json.dumps(_other_mass(f / "gait.json"))),
                                  ["gait.json: model", "differ from the rebuilt model in bodies"]),
}


@pytest.mark.parametrize("name", list(NOT_GAIT_FOLDERS))
def test_a_gait_folder_that_is_not_a_gait_folder(tmp_path, inputs, name):
    edit, needles = NOT_GAIT_FOLDERS[name]
    folder = _gait_copy(inputs, tmp_path, edit)
    out = tmp_path / "out"
    assert_one_line(run_cli("optimize-placement", "--gait", folder, "--out", out), *needles)
    assert_one_line(run_cli("optimize-stiffness", "--gait", folder, "--placement", folder, "--out", out),
                    "placement.json")
    assert not out.exists()


def _busy_folder(tmp_path):
    folder = tmp_path / "busy"
    folder.mkdir()
    (folder / "thesis.tex").write_text("precious")
    return folder


@pytest.mark.parametrize("args,needles", [
    (["track", "{tmp}/missing.csv", "--out", "{tmp}/o"], ["'DATA'", "missing.csv", "does not exist"]),
    (["track", "{tmp}", "--out", "{tmp}/o"], ["'DATA'", "is a directory"]),
    (["track", "{angles}"], ["Missing option '--out'"]),
    (["track", "--out", "{tmp}/o"], ["Missing argument 'DATA'"]),
    (["track", "{angles}", "{angles}", "--out", "{tmp}/o"], ["unexpected extra argument"]),
    (["track", "{angles}", "--out", ""], ["'--out'", "an empty path"]),
    (["track", "{angles}", "--out", "{busy}"], ["--out ", "busy = 'a folder with files and no gait.json'", "a new or empty directory"]),
    (["track", "{angles}", "--out", "{angles}"], ["'--out'", "is a file"]),
    (["gait", "--speed", "1.3", "--out", "{busy}"], ["busy = 'a folder with files and no gait.json'", "a gait folder (with gait.json)"]),
    (["gait", "--speed", "1.3"], ["Missing option '--out'"]),
    (["gait", "--out", "{tmp}/o"], ["Missing option '--speed'"]),
    (["gait", "--speed", "1.3", "--sped", "1.3", "--out", "{tmp}/o"], ["No such option '--sped'"]),
    (["gait", "--speed", "1.3", "--restarts", "-1", "--out", "{tmp}/o"], ["'--restarts'", "-1", "0<=x<=100"]),
    (["gait", "--speed", "1.3", "--restarts", "many", "--out", "{tmp}/o"], ["'--restarts'", "'many'"]),
    (["model", "--out", ""], ["an empty path"]),
    (["model", "--height", "1.7", "--height", "tall", "--out", "{tmp}/o"], ["'tall'"]),
    (["optimize-placement", "--gait", "{tmp}/none", "--out", "{tmp}/o"], ["'--gait'", "does not exist"]),
    (["optimize-placement", "--gait", "{angles}", "--out", "{tmp}/o"], ["'--gait'", "is a file"]),
    (["optimize-placement", "--gait", "{gait}", "--out", "{busy}"], ["busy = 'a folder with files and no placement.json'", "a placement folder"]),
    (["optimize-placement", "--gait", "{gait}", "--stiffness", "-1", "--out", "{tmp}/o"], ["stiffness = -1.0"]),
    (["optimize-placement", "--out", "{tmp}/o"], ["Missing option '--gait'"]),
    (["optimize-stiffness", "--gait", "{gait}", "--out", "{tmp}/o"], ["Missing option '--placement'"]),
    (["optimize-stiffness", "--gait", "{gait}", "--placement", "{tmp}/none.json", "--out", "{tmp}/o"],
     ["'--placement'", "does not exist"]),
    (["optimize-stiffness", "--gait", "{gait}", "--placement", "{gait}", "--out", "{tmp}/o"],
     ["placement = ", "placement.json", "an existing placement.json"]),
    (["optimize-stiffness", "--gait", "{gait}", "--placement", "{angles}", "--out", "{tmp}/o"],
     ["angles.mot line 1, column 1", "valid JSON"]),
    (["optimize-stiffness", "--gait", "{gait}", "--placement", "{gait}/gait.json", "--out", "{tmp}/o"],
     ["gait.json"]),
    (["optimize-stiffness", "--gait", "{gait}", "--placement", "{gait}/gait.json", "--out", "{busy}"],
     ["busy = 'a folder with files and no stiffness.json'", "a stiffness folder"]),
    (["reproduce", "--config", "{tmp}/none.toml", "--out", "{tmp}/o"], ["none.toml", "cannot read"]),
    (["reproduce", "--config", "{angles}", "--out", "{tmp}/o"], ["angles.mot"]),
    (["reproduce", "--config", "{gait}", "--out", "{tmp}/o"], ["cannot read the configuration file"]),
    (["reproduce", "--out", "{angles}"], ["'--out'", "is a file"]),
    (["reproduce", "--jobs", "two", "--out", "{tmp}/o"], ["'--jobs'", "'two'"]),
    (["config", "--check", "{tmp}/none.toml"], ["none.toml", "cannot read"]),
    (["config", "--check", "{gait}/model.osim"], ["model.osim"]),
    (["config", "--show", "--check", "{angles}"], ["exactly one of --show or --check"]),
    (["config", "--bogus"], ["No such option '--bogus'"]),
    (["no-such-command"], ["No such command 'no-such-command'"]),
])
def test_wrong_arguments_to_every_command(tmp_path, inputs, args, needles):
    busy = _busy_folder(tmp_path)
    words = [a.format(tmp=tmp_path, angles=inputs / "angles.mot", gait=inputs / "gait", busy=busy) for a in args]
    assert_one_line(run_cli(*words), *needles)
    assert not (tmp_path / "o").exists()
    assert sorted(p.name for p in busy.iterdir()) == ["thesis.tex"]


@pytest.mark.parametrize("case", ["empty data", "binary data", "nan data", "bad speed", "not a gait folder"])
def test_a_real_process_prints_one_line_and_exits_2(tmp_path, case):
    """Without the tripwire: the inputs are invalid, so nothing is solved in the child either."""
    bad = tmp_path / "bad.csv"
    if case == "empty data":
        bad.write_bytes(b"")
    elif case == "binary data":
        bad.write_bytes(bytes(np.random.default_rng(6).integers(0, 256, 2000, dtype=np.uint8)))
    else:
        data = data_file("csv")
        data.rows[7][2] = "nan"
        data.write(tmp_path, "bad")
    args = {"bad speed": ["gait", "--speed", "0.2"], "not a gait folder": ["optimize-placement", "--gait", tmp_path]}
    command = args.get(case, ["track", bad])
    result = subprocess.run([sys.executable, "-m", "walkassist.cli", *map(str, command), "--out", str(tmp_path / "o")],
                            capture_output=True, text=True, timeout=120, check=False)
    assert result.returncode == 2, result.stderr
    assert len(result.stderr.splitlines()) == 1 and result.stderr.startswith("error: ")
    assert "Traceback" not in result.stderr and result.stdout == ""
    assert not (tmp_path / "o").exists()
