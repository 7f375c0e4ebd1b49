"""Property-based tests: whatever the input, a clean answer — never a traceback.

Hypothesis generates command lines, vehicle files, sweep specifications and input tables, mostly
near the valid ones (a key dropped, a value of the wrong type or sign, a bad unit, garbage bytes).
The properties: every command exits 0, 1 or 2 and never prints a traceback; every loader returns
its object or raises the package's own error (a ``ValueError``), nothing else. CI runs a sample
(``max_examples`` below); ``pytest -m slow tests/test_properties.py`` runs a hundred times more.
"""

import copy
import math
import tomllib
from importlib import resources

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from handling import VehicleError, load_vehicle
from handling.cli import main
from handling.errors import SpecificationError
from handling.simulate import read_input_table
from handling.sweep import parse_spec
from handling.vehicle import vehicle_from_dict

SAMPLE = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
MANY = settings(max_examples=4000, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])

NUMBERS = st.one_of(st.sampled_from(["0", "-1", "1e3", "inf", "-inf", "nan", "abc", "", "1:5:1", "5:1:1", "1:2:0",
                                     "-15,-100", "3,7", "1e400", "0x10", "1,,2", "-", "--", "2:3", "1:3:0.5"]),
                    st.floats(allow_nan=True, allow_infinity=True).map(repr),
                    st.integers(-10**6, 10**6).map(str))
VEHICLES = st.sampled_from(["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv", "nosuch", "", "/", "/dev/null", "-x"])
TRIM_OPTIONS = ["--radius", "--speed", "--track-speed", "--wheel-speed", "--steer-angle", "--sigma", "--yaw-rate",
                "--lateral-acceleration", "--grade", "--max-points", "--steering-input"]
FLAGS = ["--json", "--contacts", "--table", "--quiet", "--no-progress", "--bogus", "-h"]


@st.composite
def trim_commands(draw):
    argv = ["trim"]
    if draw(st.booleans()):
        argv += ["--vehicle", draw(VEHICLES)]
    for option in draw(st.lists(st.sampled_from(TRIM_OPTIONS), max_size=4)):
        argv += [option] + ([draw(NUMBERS)] if draw(st.integers(0, 9)) else [])
    argv += draw(st.lists(st.sampled_from(FLAGS), max_size=2))
    return argv + ["--max-points", "30"]


@st.composite
def other_commands(draw):
    command = draw(st.sampled_from(["vehicles", "stability", "simulate", "sweep", "report", "fly", ""]))
    argv = [command] if command else []
    if command == "vehicles":
        argv += draw(st.sampled_from([[], ["--show", draw(VEHICLES)], ["--json"], ["--show", "aswv", "--json"]]))
    elif command == "stability":
        argv += ["--vehicle", draw(VEHICLES), "--radius", draw(NUMBERS), "--speed", draw(NUMBERS)]
        argv += draw(st.sampled_from([[], ["--json"], ["--tolerance", draw(NUMBERS)], ["--top", draw(NUMBERS)]]))
    elif command == "simulate":
        argv += ["--vehicle", draw(VEHICLES), "--maneuver",
                 draw(st.sampled_from(["point-turn", "step-steer", "ramp", "constant-radius", "table", "dance"]))]
        for option in draw(st.lists(st.sampled_from(
                ["--speed", "--track-speed", "--wheel-speed", "--radius", "--step-angle", "--step-sigma", "--sigma",
                 "--steer-angle", "--step", "--ramp-time", "--start", "--method", "--step-size", "--rate",
                 "--input-table", "--table", "--plot", "--direction"]), max_size=3)):
            value = {"--method": draw(st.sampled_from(["rk", "cvodes", "euler"])),
                     "--input-table": draw(st.sampled_from(["/dev/null", "nosuch.csv", "/"])),
                     "--table": draw(st.sampled_from(["/dev/null", "nosuch.csv"])),
                     "--plot": draw(st.sampled_from(["out.xyz", "/nosuch/out.png", "out.png"])),
                     "--step-size": draw(st.sampled_from(["1e-9", "0", "-1", "0.01", "abc"])),
                     "--rate": draw(st.sampled_from(["1e9", "0", "10", "x"])),
                     "--direction": draw(st.sampled_from(["left", "up"]))}.get(option, draw(NUMBERS))
            argv += [option, value]
        argv += ["--duration", draw(st.sampled_from(["0.5", "-1", "1e12", "abc", "2"]))]
    elif command == "sweep":
        argv += [draw(st.sampled_from(["/dev/null", "nosuch.toml", "/"])), "--out",
                 draw(st.sampled_from(["/dev/null/x", "out", "/"]))]
        argv += draw(st.sampled_from([[], ["--dry-run"], ["--scheduler", "not a url"], ["--threads", "0"]]))
    elif command == "report":
        argv += draw(st.sampled_from([["--out", "/dev/null/x"], ["--vehicle", "nosuch", "--out", "r"],
                                      ["--tolerance", "-1", "--out", "r"], []]))
    return argv


def _clean_exit(argv, capsys):
    status = main(argv)
    captured = capsys.readouterr()
    assert status in (0, 1, 2), (argv, status, captured.err)
    assert "Traceback" not in captured.err and "internal error" not in captured.err, (argv, captured.err)


@SAMPLE
@given(argv=trim_commands())
def test_trim_command_lines_exit_cleanly(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _clean_exit(argv, capsys)


@SAMPLE
@given(argv=other_commands())
def test_other_command_lines_exit_cleanly(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _clean_exit(argv, capsys)


# ----------------------------------------------------------------------------- vehicle files
BASE = tomllib.loads((resources.files("handling.vehicle") / "shipped" / "aswv.toml").read_text())
VALUES = st.one_of(st.none(), st.booleans(), st.integers(-5, 10**6), st.floats(allow_nan=True, allow_infinity=True),
                   st.text(max_size=8), st.lists(st.floats(-10, 10), max_size=6), st.dictionaries(st.text(max_size=4),
                                                                                                   st.integers(),
                                                                                                   max_size=2))


@st.composite
def vehicle_dicts(draw):
    data = copy.deepcopy(BASE)
    for _ in range(draw(st.integers(1, 4))):
        section = draw(st.sampled_from([None, "hull", "axles", "ground", "environment"]))
        table = data if section is None else data.setdefault(section, {})
        if not isinstance(table, dict):
            continue
        keys = list(table) or ["x"]
        key = draw(st.sampled_from(keys + ["unknown", "count", "span", "positions", "driveline", "description"]))
        if draw(st.booleans()) and key in table:
            del table[key]
        else:
            table[key] = draw(VALUES)
    return data


def _loads(data):
    try:
        vehicle = vehicle_from_dict(data, "generated.toml")
    except VehicleError as error:
        assert "generated.toml" in str(error)
        return None
    assert vehicle.axle_count >= 2 and math.isfinite(vehicle.hull.mass)
    return vehicle


@SAMPLE
@given(data=vehicle_dicts())
def test_vehicle_files_load_or_name_their_problem(data):
    _loads(data)


@SAMPLE
@given(raw=st.one_of(st.binary(max_size=300), st.text(max_size=300).map(lambda t: t.encode("utf-8", "replace")),
                     st.sampled_from([b"\xef\xbb\xbf" + (resources.files("handling.vehicle") / "shipped" /
                                                         "8rwtv.toml").read_bytes(), b"name = 7", b"[hull]\nmass = -1"])))
def test_vehicle_file_bytes_load_or_name_their_problem(raw, tmp_path_factory):
    path = tmp_path_factory.mktemp("v") / "v.toml"
    path.write_bytes(raw)
    try:
        load_vehicle(path)
    except VehicleError as error:
        assert str(path) in str(error)


# ----------------------------------------------------------------------------- sweep specifications
SPEC = {"vehicle": "8rwtv", "outputs": ["steering_input"], "vary": {"cg_height": [0.9, 1.1]},
        "points": {"radius": [15.0, 100.0], "speed": [3.0, 7.0]}}


@st.composite
def spec_dicts(draw):
    data = copy.deepcopy(SPEC)
    for _ in range(draw(st.integers(1, 3))):
        where = draw(st.sampled_from([None, "vary", "points"]))
        table = data if where is None else data.get(where)
        if not isinstance(table, dict):
            continue
        key = draw(st.sampled_from(list(table) + ["chunk_size", "description", "count", "shape[1]", "friction",
                                                  "axles.count", "steering_input", "mean_speed_input", "nonsense"]))
        if draw(st.booleans()) and key in table:
            del table[key]
        else:
            table[key] = draw(st.one_of(VALUES, st.sampled_from(["1:3:1", "3:1:1", "0.5:0.9:0.1", "a:b:c"]),
                                        st.just({"start": 1, "stop": 1e12, "step": 1e-3})))
    return data


@SAMPLE
@given(data=spec_dicts())
def test_sweep_specifications_parse_or_name_their_problem(data):
    try:
        spec = parse_spec(data, source="generated.toml")
    except SpecificationError as error:
        assert "generated.toml" in str(error)
        return
    assert spec.total_points >= 1 and spec.chunks()


# ----------------------------------------------------------------------------- input tables
@SAMPLE
@given(text=st.one_of(st.binary(max_size=200),
                      st.lists(st.lists(st.sampled_from(["t", "time", "track_speed_left", "track_speed_right", "0",
                                                         "1.5", "-2", "nan", "x", ""]), min_size=1, max_size=4),
                               min_size=1, max_size=6).map(lambda rows: "\n".join(",".join(r) for r in rows).encode())))
def test_input_tables_read_or_name_their_problem(text, tmp_path_factory):
    path = tmp_path_factory.mktemp("t") / "inputs.csv"
    path.write_bytes(text)
    try:
        columns = read_input_table(path)
    except SpecificationError as error:
        assert "inputs.csv" in str(error)
        return
    assert columns and all(len(table.times) == len(table.values) for table in columns.values())


@pytest.mark.slow
@MANY
@given(argv=st.one_of(trim_commands(), other_commands()))
def test_many_command_lines_exit_cleanly(argv, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _clean_exit(argv, capsys)
