"""The parameter schema, YAML/preset resolution and the ``gear-vib`` CLI's handling of input.

The CLI tests run ``python -m gear_vib_node`` as a subprocess. Every bad-input case fails
during validation, before any simulation starts, so each call takes well under a second.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import pytest

from gear_vib_node.config.files import load_yaml
from gear_vib_node.config.keys import SCHEMA
from gear_vib_node.config.params import Params, suggest
from gear_vib_node.config.presets import DEFAULT_PRESET, PRESETS
from gear_vib_node.errors import ParamError
from gear_vib_node.schema.tree import flatten, parse_assignment, unflatten

EXIT_USAGE = 2
AMPS = "operating.speed_fluctuation_amplitudes"


# --- helpers ------------------------------------------------------------------------------


def run_cli(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    """Run ``python -m gear_vib_node ARGS`` and capture its output."""
    return subprocess.run(
        [sys.executable, "-m", "gear_vib_node", *args],
        capture_output=True,
        text=True,
        timeout=120,
        cwd=cwd,
    )


def simulate_must_fail(tmp_path: Path, *args: str, expected: tuple[str, ...] = ()) -> str:
    """Run ``simulate`` with bad input; check the failure contract and return stderr.

    Contract (cli.py): exit code 2, one clear line on stderr, no traceback, nothing written.
    """
    out = tmp_path / "x.npz"
    proc = run_cli("simulate", "--duration", "0.01", "--out", str(out), "--quiet", *args,
                   cwd=tmp_path)
    err = proc.stderr
    assert proc.returncode == EXIT_USAGE, (proc.returncode, err)
    assert "Traceback" not in err, err
    assert not out.exists()
    assert list(tmp_path.glob("x.npz*")) == []
    assert proc.stdout == ""
    for text in expected:
        assert text in err, f"{text!r} not in stderr: {err!r}"
    lines = err.strip().splitlines()
    assert len(lines) == 1, f"expected one error line on stderr, got {len(lines)}: {err!r}"
    assert lines[0].startswith("gear-vib: error: "), err
    return err


def write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


# --- 1. the schema ------------------------------------------------------------------------


@pytest.mark.parametrize("key", sorted(SCHEMA))
def test_schema_entry_is_complete(key: str) -> None:
    spec = SCHEMA[key]
    assert spec.key == key
    assert "." in key and all(part for part in key.split("."))
    assert isinstance(spec.description, str) and spec.description.strip()
    assert isinstance(spec.unit, str) and spec.unit.strip()
    value = spec.coerce(spec.default)
    spec.check(value)
    assert value == spec.default
    assert spec.range_text().strip()
    if spec.lo is not None and spec.hi is not None:
        assert spec.lo < spec.hi


def test_schema_defaults_are_consistent() -> None:
    params = Params.resolve()
    assert params.values == {k: p.default for k, p in SCHEMA.items()}


def test_ra_upper_bound_is_exclusive_and_printed() -> None:
    spec = SCHEMA["surface.ra_um"]
    assert "1.15455)" in spec.range_text()
    spec.check(1.154)
    for bad in (1.27 / 1.1, 1.1546, 1.2, -0.01):
        with pytest.raises(ParamError, match=r"surface\.ra_um"):
            spec.check(bad)


def test_fractal_dimension_bounds_are_open() -> None:
    spec = SCHEMA["surface.fractal_dimension"]
    assert spec.range_text() == "(1, 2)"
    spec.check(1.0001)
    spec.check(1.9999)
    for bad in (1.0, 2.0, math.nan, math.inf):
        with pytest.raises(ParamError, match=r"surface\.fractal_dimension"):
            spec.check(bad)


def test_parse_assignment() -> None:
    assert parse_assignment(" operating.speed_rpm = 1200 ") == ("operating.speed_rpm", "1200")
    assert parse_assignment("model.kind=a=b") == ("model.kind", "a=b")
    for bad in ("operating.speed_rpm", "=1200", ""):
        with pytest.raises(ParamError, match="key=value"):
            parse_assignment(bad)


def test_suggest_names_the_closest_key() -> None:
    assert "surface.ra_um" in suggest("surface.raa")
    assert "operating.speed_rpm" in suggest("speed_rpm")
    assert suggest("zzzzzz.qqqqqq") == ""


def test_flatten_unflatten_round_trip() -> None:
    values = Params.resolve().values
    tree = unflatten(values)
    assert tree["operating"]["speed_rpm"] == values["operating.speed_rpm"]
    assert flatten(tree) == values


# --- 2. YAML files ------------------------------------------------------------------------

NESTED = "operating:\n  speed_rpm: 1500\n"
ROS_WILDCARD = "/**:\n  ros__parameters:\n    operating:\n      speed_rpm: 1500\n"
ROS_NODE = "gear_vib_node:\n  ros__parameters:\n    operating:\n      speed_rpm: 1500\n"
DOTTED = "operating.speed_rpm: 1500\n"


@pytest.mark.parametrize(
    "text", [NESTED, ROS_WILDCARD, ROS_NODE, DOTTED],
    ids=["nested", "ros-wildcard", "ros-node-name", "dotted"],
)
def test_yaml_forms_resolve_speed(tmp_path: Path, text: str) -> None:
    path = write(tmp_path / "p.yaml", text)
    assert load_yaml(path) == {"operating.speed_rpm": 1500}
    params = Params.resolve(files=[path])
    assert params["operating.speed_rpm"] == 1500.0
    assert isinstance(params["operating.speed_rpm"], float)
    # Only the one key changed.
    defaults = Params.resolve().values
    changed = {k for k in defaults if params[k] != defaults[k]}
    assert changed == {"operating.speed_rpm"}


def test_ros_form_with_several_groups(tmp_path: Path) -> None:
    path = write(tmp_path / "p.yaml", (
        "/**:\n  ros__parameters:\n"
        "    operating:\n      speed_rpm: 1500\n      pinion_torque: 80\n"
        "    model:\n      kind: traditional\n      friction: false\n"
    ))
    params = Params.resolve(files=[path])
    assert params["operating.speed_rpm"] == 1500.0
    assert params["operating.pinion_torque"] == 80.0
    assert params["model.kind"] == "traditional"
    assert params["model.friction"] is False


def test_later_file_then_overrides_win(tmp_path: Path) -> None:
    first = write(tmp_path / "a.yaml", "operating:\n  speed_rpm: 1500\n  pinion_torque: 70\n")
    second = write(tmp_path / "b.yaml", ROS_NODE.replace("1500", "2000"))
    params = Params.resolve(files=[first, second])
    assert params["operating.speed_rpm"] == 2000.0
    assert params["operating.pinion_torque"] == 70.0
    params = Params.resolve(files=[second, first])
    assert params["operating.speed_rpm"] == 1500.0
    params = Params.resolve(files=[first, second], overrides={"operating.speed_rpm": "2500"})
    assert params["operating.speed_rpm"] == 2500.0
    assert params["operating.pinion_torque"] == 70.0


def test_file_wins_over_preset(tmp_path: Path) -> None:
    path = write(tmp_path / "p.yaml", "gear:\n  teeth_pinion: 31\n")
    params = Params.resolve(preset="feng_table1", files=[path])
    assert params["gear.teeth_pinion"] == 31
    assert params["gear.teeth_gear"] == 53


def test_cli_layering_files_then_set(tmp_path: Path) -> None:
    first = write(tmp_path / "a.yaml", NESTED)
    second = write(tmp_path / "b.yaml", ROS_WILDCARD.replace("1500", "1700"))
    proc = run_cli("params", "--format", "json", "--params-file", str(first),
                   "--params-file", str(second), "--set", "operating.pinion_torque=90")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["operating.speed_rpm"] == 1700.0
    assert data["operating.pinion_torque"] == 90.0
    proc = run_cli("params", "--format", "json", "--params-file", str(first),
                   "--params-file", str(second), "--set", "operating.speed_rpm=1900")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["operating.speed_rpm"] == 1900.0


def test_empty_yaml_file_changes_nothing(tmp_path: Path) -> None:
    path = write(tmp_path / "p.yaml", "# nothing here\n")
    assert load_yaml(path) == {}
    assert Params.resolve(files=[path]).values == Params.resolve().values


def test_unknown_key_in_yaml_file(tmp_path: Path) -> None:
    path = write(tmp_path / "p.yaml", "surface:\n  raa: 0.1\n")
    with pytest.raises(ParamError, match=r"surface\.raa") as info:
        Params.resolve(files=[path])
    assert "surface.ra_um" in str(info.value)


def test_yaml_top_level_must_be_a_mapping(tmp_path: Path) -> None:
    path = write(tmp_path / "p.yaml", "- 1\n- 2\n")
    with pytest.raises(ParamError, match="mapping"):
        load_yaml(path)


def test_empty_ros_parameters_block_is_a_clean_result(tmp_path: Path) -> None:
    """A ROS params file whose ``ros__parameters:`` is empty must not crash the loader:
    it either means "no changes" or is a ParamError, never an AttributeError."""
    path = write(tmp_path / "p.yaml", "/**:\n  ros__parameters:\n")
    try:
        loaded = load_yaml(path)
    except ParamError:
        return
    assert loaded == {}


# --- 3. presets ---------------------------------------------------------------------------


def test_feng_table1_preset() -> None:
    feng = Params.resolve(preset="feng_table1")
    assert feng["gear.teeth_pinion"] == 30
    assert feng["gear.teeth_gear"] == 53
    assert feng["gear.helix_angle_deg"] == 30.0
    default = Params.resolve()
    assert default["gear.teeth_pinion"] == 23
    assert default["gear.teeth_gear"] == 47
    assert default["gear.helix_angle_deg"] == 8.0


@pytest.mark.parametrize("name", sorted(PRESETS))
def test_every_preset_resolves(name: str) -> None:
    params = Params.resolve(preset=name)
    assert set(params.values) == set(SCHEMA)
    for key, value in PRESETS[name].items():
        assert params[key] == pytest.approx(value)


def test_default_preset_is_the_schema_defaults() -> None:
    assert Params.resolve(preset=DEFAULT_PRESET).values == Params.resolve().values


def test_unknown_preset_names_the_allowed_ones() -> None:
    with pytest.raises(ParamError) as info:
        Params.resolve(preset="no_such_preset")
    message = str(info.value)
    assert "no_such_preset" in message
    for name in PRESETS:
        assert name in message


# --- 4. bad input through the CLI ---------------------------------------------------------

BAD_SETS = [
    pytest.param(["surface.raa=0.1"], ("unknown parameter 'surface.raa'", "surface.ra_um"),
                 id="unknown-key"),
    pytest.param(["operating.speed_rpm=fast"], ("operating.speed_rpm", "'fast'", "(0, 30000]"),
                 id="wrong-type"),
    pytest.param(["surface.ra_um=1.2"], ("surface.ra_um: 1.2 ", "[0, 1.15455)"),
                 id="ra-above"),
    pytest.param(["surface.ra_um=1.1546"], ("surface.ra_um: 1.1546 ", "[0, 1.15455)"),
                 id="ra-boundary"),
    pytest.param(["surface.fractal_dimension=1"], ("surface.fractal_dimension: 1", "(1, 2)"),
                 id="fractal-d-low"),
    pytest.param(["surface.fractal_dimension=2.0"], ("surface.fractal_dimension: 2", "(1, 2)"),
                 id="fractal-d-high"),
    pytest.param(["operating.speed_rpm=0"], ("operating.speed_rpm: 0", "(0, 30000]"),
                 id="speed-zero"),
    pytest.param(["operating.speed_rpm=-100"], ("operating.speed_rpm: -100", "(0, 30000]"),
                 id="speed-negative"),
    pytest.param(["output.sample_rate_hz=0"], ("output.sample_rate_hz: 0", "[1, 1e+06]"),
                 id="sample-rate-zero"),
    pytest.param(["operating.speed_fluctuation_hz=10", f"{AMPS}=[0.1,-0.05]"],
                 (AMPS, "-0.05", "[0, 0.5)"), id="negative-amplitude"),
    pytest.param(["operating.speed_rpm"], ("operating.speed_rpm", "key=value"),
                 id="no-equals-sign"),
]


@pytest.mark.parametrize(("sets", "expected"), BAD_SETS)
def test_cli_rejects_bad_set(tmp_path: Path, sets: list[str], expected: tuple[str, ...]) -> None:
    args = [a for s in sets for a in ("--set", s)]
    simulate_must_fail(tmp_path, *args, expected=expected)


def test_cli_rejects_malformed_yaml_file(tmp_path: Path) -> None:
    path = write(tmp_path / "bad.yaml", "operating: [1, 2\n  speed: :")
    simulate_must_fail(tmp_path, "--params-file", str(path),
                       expected=(str(path), "malformed YAML"))


def test_cli_rejects_missing_params_file(tmp_path: Path) -> None:
    path = tmp_path / "does_not_exist.yaml"
    simulate_must_fail(tmp_path, "--params-file", str(path), expected=(str(path),))


def test_cli_rejects_out_of_range_value_in_file(tmp_path: Path) -> None:
    path = write(tmp_path / "p.yaml", ROS_WILDCARD.replace("1500", "-5"))
    simulate_must_fail(tmp_path, "--params-file", str(path),
                       expected=("operating.speed_rpm: -5", "(0, 30000]"))


@pytest.mark.parametrize("option", ["--duration", "--transient"])
def test_cli_rejects_negative_time(tmp_path: Path, option: str) -> None:
    simulate_must_fail(tmp_path, option, "-1", expected=(option, "-1"))


def test_cli_rejects_zero_duration(tmp_path: Path) -> None:
    simulate_must_fail(tmp_path, "--duration", "0", expected=("--duration", "(0, 1e+06]"))


# --- 5. gear-vib params -------------------------------------------------------------------


def test_params_table_lists_every_key() -> None:
    proc = run_cli("params")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    first_words = {line.split()[0] for line in proc.stdout.splitlines() if line.strip()}
    for key in SCHEMA:
        assert key in proc.stdout
        assert key in first_words
    header, *rows = proc.stdout.strip().splitlines()
    assert header.split()[:5] == ["key", "value", "unit", "live", "range"]
    assert len(rows) == len(SCHEMA)


def test_params_json_round_trips() -> None:
    proc = run_cli("params", "--format", "json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert set(data) == set(SCHEMA)
    assert data == Params.resolve().values
    again = Params.resolve(overrides=data)
    assert again.values == data


def test_params_json_with_preset() -> None:
    proc = run_cli("params", "--preset", "feng_table1", "--format", "json")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data["gear.teeth_pinion"] == 30
    assert isinstance(data["gear.teeth_pinion"], int)
    assert data["gear.teeth_gear"] == 53
    assert data["gear.helix_angle_deg"] == 30.0
    assert Params.resolve(overrides=data).values == Params.resolve(preset="feng_table1").values


def test_params_yaml_output_is_a_params_file(tmp_path: Path) -> None:
    proc = run_cli("params", "--preset", "feng_table1", "--format", "yaml")
    assert proc.returncode == 0, proc.stderr
    path = write(tmp_path / "p.yaml", proc.stdout)
    assert Params.resolve(files=[path]).values == Params.resolve(preset="feng_table1").values


def test_params_rejects_bad_set() -> None:
    proc = run_cli("params", "--set", "surface.ra_um=1.2")
    assert proc.returncode == EXIT_USAGE
    assert "surface.ra_um" in proc.stderr and "1.15455" in proc.stderr
    assert "Traceback" not in proc.stderr
    assert proc.stdout == ""


# --- 6. JSON round trip -------------------------------------------------------------------


@pytest.mark.parametrize(
    "params",
    [
        Params.resolve(),
        Params.resolve(preset="feng_table1"),
        Params.resolve(overrides={"operating.speed_fluctuation_hz": 12.5,
                                  AMPS: [0.1, 0.05], "model.kind": "traditional",
                                  "model.gravity": False, "surface.fractal_n_high": 5}),
    ],
    ids=["default", "feng_table1", "overrides"],
)
def test_to_json_from_json_round_trip(params: Params) -> None:
    text = params.to_json()
    assert list(json.loads(text)) == sorted(params.values)
    back = Params.from_json(text)
    assert back == params
    assert back.values == params.values
    assert back.to_json() == text


def test_from_json_revalidates() -> None:
    data = json.loads(Params.resolve().to_json())
    data["operating.speed_rpm"] = 0.0
    with pytest.raises(ParamError, match=r"operating\.speed_rpm"):
        Params.from_json(json.dumps(data))


# --- 7. list values -----------------------------------------------------------------------


def test_list_value_from_set_string() -> None:
    params = Params.resolve(overrides=dict([
        parse_assignment("operating.speed_fluctuation_hz=10"),
        parse_assignment(f"{AMPS}=[0.1,0.05]"),
    ]))
    amps = params[AMPS]
    assert amps == [0.1, 0.05]
    assert all(type(a) is float for a in amps)


@pytest.mark.parametrize(
    ("raw", "expected"),
    [("[0.1, 0.05]", [0.1, 0.05]), ("0.2", [0.2]), ("[0, 0.25]", [0.0, 0.25]),
     ([0, 0.3], [0.0, 0.3]), (0.1, [0.1]), ("", []), ("[]", [])],
)
def test_list_value_forms(raw: object, expected: list[float]) -> None:
    params = Params.resolve(overrides={"operating.speed_fluctuation_hz": 10.0, AMPS: raw})
    assert params[AMPS] == expected
    assert all(type(a) is float for a in params[AMPS])


def test_list_value_through_cli() -> None:
    proc = run_cli("params", "--format", "json", "--set", "operating.speed_fluctuation_hz=10",
                   "--set", f"{AMPS}=[0.1,0.05]")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)[AMPS] == [0.1, 0.05]


def test_list_value_from_yaml_file(tmp_path: Path) -> None:
    path = write(tmp_path / "p.yaml", (
        "operating:\n  speed_fluctuation_hz: 10\n"
        "  speed_fluctuation_amplitudes: [0.1, 0.05]\n"
    ))
    assert Params.resolve(files=[path])[AMPS] == [0.1, 0.05]


@pytest.mark.parametrize("raw", ["[0.1,-0.05]", "-0.1", [-0.01]])
def test_negative_amplitude_rejected(raw: object) -> None:
    with pytest.raises(ParamError, match=AMPS) as info:
        Params.resolve(overrides={"operating.speed_fluctuation_hz": 10.0, AMPS: raw})
    assert "[0, 0.5)" in str(info.value)


@pytest.mark.parametrize("raw", ["[0.1, fast]", "[0.1, [0.2]]", "[0.1,", "{a: 1}"])
def test_malformed_list_value_is_a_param_error(raw: str) -> None:
    """Anything that is not a list of numbers is a ParamError naming the key, whatever the
    reason (a non-number element, a nested list, unparseable text)."""
    with pytest.raises(ParamError, match=AMPS):
        Params.resolve(overrides={"operating.speed_fluctuation_hz": 10.0, AMPS: raw})


def test_cli_rejects_unparseable_list_value(tmp_path: Path) -> None:
    simulate_must_fail(tmp_path, "--set", "operating.speed_fluctuation_hz=10",
                       "--set", f"{AMPS}=[0.1,", expected=(AMPS, "[0.1,"))
