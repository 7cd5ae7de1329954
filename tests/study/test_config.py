"""Study configuration: the paper's defaults, round trips, hashing, and one-line errors for bad files."""

import math
import re

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from walkassist.errors import InputError
from walkassist.study.config import (
    ConfigError,
    config_hash,
    default_config,
    default_config_text,
    load_config,
    parse_config,
    to_toml,
)

BASE = default_config_text()


def test_default_is_the_papers_setup():
    """Guzelbulut et al. 2023: 170 cm, 70 kg; speeds 0.9-1.5 m/s; placement at 1.3 m/s."""
    config = default_config()
    assert config.model.height_m == 1.70 and config.model.mass_kg == 70.0
    assert config.gait.speeds_m_s == [0.9, 1.1, 1.3, 1.5]
    assert config.placement.speed_m_s == 1.3
    assert config.gait.nodes == 50
    assert config.report.formats == ["png", "pdf"]


def test_default_text_round_trip():
    assert parse_config(default_config_text()) == default_config()
    assert parse_config(to_toml(default_config())) == default_config()


def test_modified_config_round_trip_keeps_contact_overrides():
    text = BASE.replace("[model.contact]\n", "[model.contact]\nfriction = 0.6\nexponent = 2\n")
    config = parse_config(text)
    assert config.model.contact.friction == 0.6
    assert parse_config(to_toml(config)) == config
    assert config.model.human_model().contact.friction == 0.6
    assert config.model.human_model().contact.exponent == 2.0


def test_hash_ignores_formatting_and_tracks_values():
    reordered = """
report.formats = [ "png",   "pdf" ]
transfer.enabled = true
codesign.prior_weights = []
codesign.enabled = false
codesign.shared = false
codesign.band_pairs = 1
[stiffness]
bounds_N_per_m = [0, 5e4]
[placement]
landscape_resolution = 20
stiffness_N_per_m = 5e3
speed_m_s = 1.30
[gait]
continuation = false
tracking_weight = 1e3
load_rate_weight = 1.0
support_rate_weight = 10
midpoint_weight = 1e2
torque_rate_weight = 1e-2
acceleration_weight = 0.001
effort_weight = 1e-1
tolerance = 0.000001
max_iterations = 3000
nodes = 50
speeds_m_s = [0.90, 1.10, 1.30, 1.50]
source = "predicted"
[model]
mtp_damping_N_m_s_per_rad = 2.0
mtp_stiffness_N_m_per_rad = 25.0
toes = false
trunk_com_angle_deg = 5.4
lumbar_angle_deg = 11.5
mass_kg = 70
height_m = 1.70
"""
    assert config_hash(parse_config(reordered)) == config_hash(default_config())
    changed = parse_config(BASE.replace("nodes = 50", "nodes = 51"))
    assert config_hash(changed) != config_hash(default_config())
    assert config_hash(changed, ("model",)) == config_hash(default_config(), ("model",))
    assert config_hash(changed, ("gait",)) != config_hash(default_config(), ("gait",))


# (description, text, key path the message must name, value text the message must contain)
BAD = [
    ("string height", BASE.replace("height_m = 1.7", 'height_m = "1.7"'), "model.height_m", "'1.7'"),
    ("height too small", BASE.replace("height_m = 1.7", "height_m = 1.2"), "model.height_m", "1.2"),
    ("mass NaN", BASE.replace("mass_kg = 70.0", "mass_kg = nan"), "model.mass_kg", "nan"),
    ("mass inf", BASE.replace("mass_kg = 70.0", "mass_kg = inf"), "model.mass_kg", "inf"),
    ("speed out of range", BASE.replace("1.3, 1.5]", "1.3, 2.5]"), "gait.speeds_m_s[3]", "2.5"),
    ("speed as string", BASE.replace("0.9, 1.1", '"fast", 1.1'), "gait.speeds_m_s[0]", "'fast'"),
    ("no speeds", BASE.replace("[0.9, 1.1, 1.3, 1.5]", "[]"), "gait.speeds_m_s", "[]"),
    ("former step-1 seed", BASE.replace("landscape_resolution", "seed = 2023\nlandscape_resolution"), "placement.seed",
     "2023"),
    ("continuation not a bool", BASE.replace("continuation = false", 'continuation = "yes"'), "gait.continuation",
     "'yes'"),
    ("duplicate speeds", BASE.replace("0.9, 1.1", "1.1, 1.1"), "gait.speeds_m_s", "1.1"),
    ("nodes float", BASE.replace("nodes = 50", "nodes = 50.0"), "gait.nodes", "50.0"),
    ("nodes bool", BASE.replace("nodes = 50", "nodes = true"), "gait.nodes", "True"),
    ("nodes too many", BASE.replace("nodes = 50", "nodes = 401"), "gait.nodes", "401"),
    ("unknown key", BASE.replace("nodes = 50", "nodes = 50\nnode = 3"), "gait.node", "node"),
    ("unknown section", BASE + "\n[extra]\nx = 1\n", "extra", "extra"),
    ("unknown contact key", BASE.replace("[model.contact]\n", "[model.contact]\nfrict = 1.0\n"),
     "model.contact.frict", "frict"),
    ("negative friction", BASE.replace("[model.contact]\n", "[model.contact]\nfriction = -1.0\n"),
     "model.contact.friction", "-1.0"),
    ("missing key", BASE.replace("tolerance = 1e-6\n", ""), "gait.tolerance", "missing"),
    ("missing section", BASE.replace("[report]", "[reprot]"), "report", "missing"),
    ("section is a number", "report = 3\n" + BASE.replace("[report]\nformats", "[x]\nformats"), "report", "3"),
    ("placement speed not predicted", BASE.replace("speed_m_s = 1.3", "speed_m_s = 1.2"),
     "placement.speed_m_s", "1.2"),
    ("zero stiffness", BASE.replace("stiffness_N_per_m = 5000.0", "stiffness_N_per_m = 0.0"),
     "placement.stiffness_N_per_m", "0.0"),
    ("former step-1 restarts", BASE.replace("landscape_resolution", "restarts = 4\nlandscape_resolution"),
     "placement.restarts", "restarts = 4 is invalid"),
    ("bounds reversed", BASE.replace("[0.0, 50000.0]", "[500.0, 100.0]"), "stiffness.bounds_N_per_m", "500.0"),
    ("bounds three values", BASE.replace("[0.0, 50000.0]", "[0.0, 1.0, 2.0]"), "stiffness.bounds_N_per_m", "2.0"),
    ("bad format", BASE.replace('"pdf"]', '"jpg"]'), "report.formats[1]", "'jpg'"),
]


@pytest.mark.parametrize("text,field,value", [case[1:] for case in BAD], ids=[case[0] for case in BAD])
def test_bad_config_one_line_naming_file_key_and_value(text, field, value):
    with pytest.raises(ConfigError) as info:
        parse_config(text, "study.toml")
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith("study.toml: ")
    assert re.search(rf"(^|[\s:]){re.escape(field)}( |$)", message), message
    assert value in message
    assert isinstance(info.value, InputError)


def test_toml_syntax_error_names_the_line():
    text = BASE.replace("nodes = 50", "nodes = ")
    line = text.split("\n").index("nodes = ") + 1
    with pytest.raises(ConfigError, match=rf"^study.toml: invalid TOML: .*line {line}\b"):
        parse_config(text, "study.toml")


def test_empty_file_names_the_first_missing_section(tmp_path):
    path = tmp_path / "empty.toml"
    path.write_text("")
    with pytest.raises(ConfigError, match=r"empty.toml: model is missing; required: a \[model\] table"):
        load_config(path)


def test_binary_garbage_and_missing_file(tmp_path):
    garbage = tmp_path / "garbage.toml"
    garbage.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(ConfigError, match="garbage.toml: .*(UTF-8|binary)"):
        load_config(garbage)
    nul = tmp_path / "nul.toml"
    nul.write_bytes(b"[model]\x00\x00")
    with pytest.raises(ConfigError, match="nul.toml: binary data"):
        load_config(nul)
    with pytest.raises(ConfigError, match="absent.toml: cannot read"):
        load_config(tmp_path / "absent.toml")


@settings(derandomize=True, max_examples=60, deadline=None)
@given(st.floats(allow_nan=True, allow_infinity=True))
def test_height_accepted_exactly_in_range(height):
    text = BASE.replace("height_m = 1.7", f"height_m = {_toml_float(height)}")
    if math.isfinite(height) and 1.40 <= height <= 2.10:
        assert parse_config(text).model.height_m == height
    else:
        with pytest.raises(ConfigError, match=r"model\.height_m = .* is invalid: .*1\.40-2\.10 m"):
            parse_config(text)


def _toml_float(value: float) -> str:
    if math.isnan(value):
        return "nan"
    if math.isinf(value):
        return "inf" if value > 0 else "-inf"
    return repr(value)


def test_device_defaults_match_the_optimizers():
    """One documented default for the step-1 stiffness and step-2 range, whether via the config or the API."""
    optimize = pytest.importorskip("walkassist.optimize")
    assert default_config().placement.stiffness_N_per_m == optimize.DEFAULT_STIFFNESS_N_PER_M
    assert tuple(default_config().stiffness.bounds_N_per_m) == optimize.stiffness.STIFFNESS_BOUNDS_N_PER_M
