"""Hostile input (issue 28): every class of input that used to end in a traceback or an internal
error gives the reader's or the function's own error (a :mod:`handling.errors` class) naming the
key, or an honest answer — never another exception.

The classes, generated with hypothesis at any key of every kind of input file (vehicle, terrain,
sweep specification, design specification, driver file):

- integers too large for a float (valid TOML: TOML integers have no size limit);
- arrays nested deeper than any input needs (a ``RecursionError`` inside tomllib before);
- tiny but valid values (friction, mass, gravity 1e-300; a friction angle of 0; a sinkage exponent
  of 1e-9): refused by a physical bound that the message names, or handled by the model.

And the API's arguments (:mod:`handling.numbers`, the one owner of their checks).
"""

from __future__ import annotations

import copy
import json
import math
import re
import tomllib
import warnings
from importlib import resources

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from handling import load_vehicle
from handling.batch import batch_trim
from handling.design.spec import read_spec as read_design
from handling.errors import HandlingError, SpecificationError, TerrainError, VehicleError
from handling.inputs import MAX_DEPTH
from handling.limits import equilibria, limits
from handling.model.traction import traction
from handling.simulate import Constant, simulate
from handling.simulate.driver import load_driver
from handling.stability import StabilityAnalyser
from handling.sweep.spec import load_spec
from handling.trim import Trimmer, trim
from handling.trim.batch import BatchTrimmer
from handling.vehicle import vehicle_from_dict
from handling.vehicle.checks import BOUNDS
from handling.vehicle.files import with_terrain
from handling.vehicle.terrain import SINKAGE_EXPONENT_RANGE, load_terrain

FEW = settings(max_examples=12, deadline=None, derandomize=True,
               suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow])

# ----------------------------------------------------------------------------- the files


def _shipped(folder: str, name: str, package: str = "handling.vehicle") -> dict:
    return tomllib.loads((resources.files(package) / folder / f"{name}.toml").read_text(encoding="utf-8"))


SWEEP = {"vehicle": "8rwtv", "outputs": ["steering_input"], "chunk_size": 64,
         "vary": {"cg_height": [0.9, 1.1], "friction": {"start": 0.6, "stop": 0.8, "step": 0.1}},
         "points": {"radius": [15.0, 100.0], "speed": "3:7:1"}}
DESIGN = {"vehicle": "8rwtv", "vary": {"shape[1]": [8.0, 14.0]},
          "targets": [{"quantity": "static_margin", "radius": 100.0, "speed": 7.0, "value": 0.0}]}

#: kind -> (contents, reader, the reader's error class)
FILES = {
    "vehicle": (_shipped("shipped", "8rwtv"), load_vehicle, VehicleError),
    "vehicle_aswv": (_shipped("shipped", "aswv"), load_vehicle, VehicleError),
    "terrain": (_shipped("terrains", "dry_sand"), load_terrain, TerrainError),
    "sweep": (SWEEP, load_spec, SpecificationError),
    "design": (DESIGN, read_design, SpecificationError),
    "driver": (_shipped("drivers", "preview", "handling.simulate"), load_driver, SpecificationError),
}


def _key(name) -> str:
    return name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else json.dumps(name)


def toml_value(value) -> str:
    """A value as TOML (inline tables and arrays; enough for the test's files)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return "inf" if value == math.inf else "-inf" if value == -math.inf else repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, list):
        return "[" + ", ".join(toml_value(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{_key(k)} = {toml_value(v)}" for k, v in value.items()) + "}"
    raise TypeError(value)


def toml(data: dict) -> str:
    return "".join(f"{_key(k)} = {toml_value(v)}\n" for k, v in data.items())


def leaves(data, key: str = ""):
    """(path, dotted key as the reader names it) of every scalar leaf; list elements 1-based."""
    items = data.items() if isinstance(data, dict) else enumerate(data)
    for name, value in items:
        child = (f"{key}[{name + 1}]" if isinstance(data, list) else (f"{key}.{name}" if key else name))
        if isinstance(value, (dict, list)) and value:
            yield from ((((name,) + path), dotted) for path, dotted in leaves(value, child))
        else:
            yield (name,), child


def replaced(data, path, value):
    data = copy.deepcopy(data)
    node = data
    for name in path[:-1]:
        node = node[name]
    node[path[-1]] = value
    return data


LEAVES = {kind: list(leaves(contents)) for kind, (contents, _, _) in FILES.items()}
huge = st.integers(min_value=2**1024, max_value=10**4000) | st.integers(min_value=-10**4000, max_value=-2**1024)


def assert_names(error: Exception, cls: type, key: str | None):
    assert isinstance(error, cls), f"{type(error).__name__}: {error}"
    if key is not None:
        assert f"'{key}'" in str(error), str(error)


# ----------------------------------------------------------------------------- huge integers


@FEW
@given(data=st.data())
@pytest.mark.parametrize("kind", list(FILES))
def test_an_integer_too_large_for_a_float_at_any_key_is_the_readers_error_naming_it(kind, data, tmp_path):
    contents, reader, error = FILES[kind]
    path, key = data.draw(st.sampled_from(LEAVES[kind]), label="key")
    value = data.draw(huge, label="value")
    file = tmp_path / f"{kind}.toml"
    file.write_text(toml(replaced(contents, path, value)), encoding="utf-8")
    with pytest.raises(HandlingError) as info:
        reader(file)
    assert_names(info.value, error, key)
    assert "too large for a floating-point number" in str(info.value) and str(file) in str(info.value)


# ----------------------------------------------------------------------------- nesting


@FEW
@given(data=st.data())
@pytest.mark.parametrize("kind", list(FILES))
def test_arrays_nested_too_deeply_at_any_key_are_the_readers_error(kind, data, tmp_path):
    contents, reader, error = FILES[kind]
    path, key = data.draw(st.sampled_from(LEAVES[kind]), label="key")
    depth = data.draw(st.integers(MAX_DEPTH + 1, 60) | st.integers(1000, 20000), label="depth")
    marker = "NESTED-HERE"
    text = toml(replaced(contents, path, marker)).replace(json.dumps(marker), "[" * depth + "1" + "]" * depth)
    file = tmp_path / f"{kind}.toml"
    file.write_text(text, encoding="utf-8")
    with pytest.raises(HandlingError) as info:
        reader(file)
    # a moderate depth is found by the reader's walk, which names the key where the nest starts; a
    # depth beyond the parser's recursion is refused by the parser's limit, naming the file
    assert isinstance(info.value, error) and "nest" in str(info.value) and str(file) in str(info.value)
    if depth <= 60:
        top = re.sub(r"(\[\d+\])+$", "", key)
        assert f"'{top}'" in str(info.value), str(info.value)


# ----------------------------------------------------------------------------- tiny values

def _leaf(data, path):
    for name in path:
        data = data[name]
    return data


#: the vehicle files' strictly positive numbers
POSITIVE = {kind: [(path, key) for path, key in LEAVES[kind]
                   if type(_leaf(FILES[kind][0], path)) is float and _leaf(FILES[kind][0], path) > 0]
            for kind in ("vehicle", "vehicle_aswv")}
tiny = st.sampled_from([5e-324, 1e-300, 1e-100, 1e-30]) | st.floats(5e-324, 1e-12)


@FEW
@given(data=st.data())
@pytest.mark.parametrize("kind", ["vehicle", "vehicle_aswv"])
def test_a_tiny_positive_value_at_any_key_is_refused_by_its_bound_or_trims_honestly(kind, data):
    contents = FILES[kind][0]
    path, key = data.draw(st.sampled_from(POSITIVE[kind]), label="key")
    value = data.draw(tiny, label="value")
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)  # a division by an underflowed product warned first
        try:
            vehicle = vehicle_from_dict(replaced(contents, path, value), "tiny.toml")
        except VehicleError as error:
            assert error.key is not None and error.key.split("[")[0] in (key.split("[")[0], "axles.positions")
            return
        try:
            result = trim(vehicle, radius=100.0, speed=3.0)
        except HandlingError:  # a TrimError: the solver's own answer, with its reason
            return
    assert result.success in (True, False) and isinstance(result.reason, str)


TERRAIN_KEYS = ["sinkage_exponent", "cohesive_modulus", "frictional_modulus", "cohesion", "friction_angle",
                "shear_deformation_modulus"]


@settings(FEW, max_examples=6)
@given(key=st.sampled_from(TERRAIN_KEYS), value=tiny | st.just(0.0),
       vehicle=st.sampled_from(["8rwtv", "aswv"]))
def test_a_tiny_or_zero_soil_value_is_refused_by_its_bound_or_trims_honestly(key, value, vehicle):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        try:
            soft = with_terrain(vehicle, load_terrain_with(**{key: value}))
        except VehicleError as error:   # TerrainError for the terrain's keys, ground.* where driven on
            assert error.key in (f"terrain.{key}", "terrain.cohesive_modulus", "ground.cohesion"), error
            return
        try:
            result = trim(soft, radius=100.0, speed=3.0)
        except HandlingError:
            return
    assert isinstance(result.reason, str)


@pytest.mark.parametrize("key, section", [("friction", "ground"), ("mass", "hull"), ("gravity", "environment")])
def test_friction_mass_and_gravity_of_1e_300_are_refused_naming_the_accepted_range(key, section):
    data = replaced(FILES["vehicle"][0], (section, key), 1e-300)
    with pytest.raises(VehicleError) as info:
        vehicle_from_dict(data, "tiny.toml")
    low, high, unit, why = BOUNDS[f"{section}.{key}"]
    assert info.value.key == f"{section}.{key}"
    assert f"{low:g}" in str(info.value) and (high is None or f"{high:g}" in str(info.value)) and why in str(info.value)
    # the bound itself is accepted (a 1-kg vehicle without the shipped suspension's tonne of wheels)
    bound = {name: table for name, table in replaced(FILES["vehicle"][0], (section, key), low).items()
             if name != "suspension"}
    vehicle_from_dict(bound, "bound.toml")


def test_gravity_above_its_range_is_refused_and_the_moon_is_accepted():
    with pytest.raises(VehicleError, match=r"\[0.1, 100\]"):
        vehicle_from_dict(replaced(FILES["vehicle"][0], ("environment", "gravity"), 250.0))
    moon = vehicle_from_dict(replaced(FILES["vehicle"][0], ("environment", "gravity"), 1.62))
    assert moon.weight == pytest.approx(30000.0 * 1.62)


@pytest.mark.parametrize("value", [1e-9, 0.05, 1e-300])
def test_a_sinkage_exponent_below_the_measured_range_is_refused_by_name(value):
    low, high = SINKAGE_EXPONENT_RANGE
    with pytest.raises(TerrainError) as info:
        load_terrain_with(sinkage_exponent=value)
    assert info.value.key == "terrain.sinkage_exponent" and f"[{low:g}, {high:g})" in str(info.value)
    with pytest.raises(VehicleError) as info:  # given in a vehicle file's [ground] table: the same bound
        vehicle_from_dict(replaced(soft_vehicle_dict(), ("ground", "sinkage_exponent"), value))
    assert info.value.key == "ground.sinkage_exponent" and f"[{low:g}, {high:g})" in str(info.value)


def load_terrain_with(**values):
    import dataclasses
    return dataclasses.replace(load_terrain("lean_clay"), **values)


def soft_vehicle_dict() -> dict:
    data = copy.deepcopy(FILES["vehicle"][0])
    terrain = load_terrain("lean_clay")
    data["ground"] = {"law": "bekker_janosi", "rolling_resistance": 0.02, "rolling_resistance_speed": 0.001,
                      **{k: v for k, v in terrain.to_dict().items() if k not in ("name", "description")}}
    return data


def test_a_purely_cohesive_soil_friction_angle_0_has_the_closed_form_tractive_effort_and_trims():
    """phi = 0 (an undrained clay) was a ZeroDivisionError: its small-slip stiffness left cohesion
    out. At full slip the shear displacement is j = x along the track, and the tractive effort of
    both tracks is 2 b c (l - K (1 - exp(-l/K))) — cohesion alone (Janosi-Hanamoto)."""
    terrain = load_terrain_with(friction_angle=0.0)
    vehicle = with_terrain("8rwtv", terrain)
    b, l, c, K = (vehicle.axles.contact_width, vehicle.axles.contact_length, terrain.cohesion,
                  terrain.shear_deformation_modulus)
    pull = traction(vehicle, [1.0], 1.0)
    assert pull.tractive_effort[0] == pytest.approx(2 * b * c * (l - K * (1 - math.exp(-l / K))), rel=2e-3)
    result = trim(vehicle, radius=100.0, speed=3.0)
    assert result.success and result.reason == "ok"
    assert result.lateral_acceleration == pytest.approx(9.0 / 100.0, rel=1e-6)


def test_a_soil_without_cohesion_and_friction_is_refused_where_a_vehicle_drives_on_it():
    terrain = load_terrain_with(friction_angle=0.0, cohesion=0.0)   # as a terrain it is data
    with pytest.raises(VehicleError) as info:
        with_terrain("8rwtv", terrain)
    assert info.value.key == "ground.cohesion" and "neither cohesion nor friction" in str(info.value)


# ----------------------------------------------------------------------------- the API

INPUTS = {"track_speed_left": Constant(7.0), "track_speed_right": Constant(7.0)}
API = {
    "radius 10**400": (lambda: trim("8rwtv", radius=10**400, speed=7), "radius", "too large"),
    "guess of two": (lambda: trim("8rwtv", radius=100, speed=7, guess=[1, 2]), "guess", "five numbers"),
    "guess of text": (lambda: trim("8rwtv", radius=100, speed=7, guess="abcde"), "guess", "five numbers"),
    "radius of text": (lambda: trim("8rwtv", radius=["a", "b"], speed=7), "radius[0]", "must be a number"),
    "radius True": (lambda: trim("8rwtv", radius=True, speed=7), "radius", "bool"),
    "compiled 'yes'": (lambda: trim("8rwtv", radius=100, speed=7, compiled="yes"), "compiled", "True, False or None"),
    "threads 0": (lambda: Trimmer("8rwtv", threads=0), "threads", ">= 1"),
    "threads 2.5": (lambda: Trimmer("8rwtv", threads=2.5), "threads", "whole number"),
    "threads True": (lambda: BatchTrimmer("8rwtv", threads=True), "threads", "whole number"),
    "options a dict": (lambda: Trimmer("8rwtv", options={"x": 1}), "options", "TrimOptions"),
    "grid of text": (lambda: Trimmer("8rwtv").grid(radius=["a"], speed=[7]), "radius[0]", "must be a number"),
    "batch huge": (lambda: batch_trim("8rwtv", radius=[100, 10**400], speed=[7]), "radius[1]", "too large"),
    "batch keys": (lambda: BatchTrimmer("8rwtv", keys="radius"), "keys", "pair"),
    "simulate compiled": (lambda: simulate("8rwtv", INPUTS, 1.0, compiled="yes"), "compiled", "True or False"),
    "simulate 10**400 s": (lambda: simulate("8rwtv", INPUTS, 10**400), "duration", "too large"),
    "analyser compiled": (lambda: StabilityAnalyser("8rwtv", compiled="yes"), "compiled", "True or False"),
    "analyser tolerance": (lambda: StabilityAnalyser("8rwtv", tolerance=10**400), "tolerance", "too large"),
    "limits huge": (lambda: limits("8rwtv", speeds=[10**400]), "speeds[0]", "too large"),
    "limits True": (lambda: limits("8rwtv", speeds=True), "speeds", "bool"),
    "equilibria huge": (lambda: equilibria("8rwtv", 10**400, 5.0), "radius", "too large"),
    "equilibria True": (lambda: equilibria("8rwtv", True, 5.0), "radius", "bool"),
    "equilibria starts 0": (lambda: equilibria("8rwtv", 100.0, 5.0, starts=0), "starts", ">= 1"),
    "traction huge slip": (lambda: traction("8rwtv", [10**400]), "slips[0]", "too large"),
    "traction speed True": (lambda: traction("8rwtv", [0.1], True), "peripheral speed", "bool"),
}


@pytest.mark.parametrize("case", list(API))
def test_a_bad_argument_of_a_public_entry_point_is_a_specification_error_naming_it(case):
    call, name, words = API[case]
    with pytest.raises(SpecificationError) as info:
        call()
    message = str(info.value)
    assert message.startswith(f"{name} ") and words in message, message


@FEW
@given(value=huge | st.booleans() | st.text(max_size=5) | st.just(math.nan),
       key=st.sampled_from(["radius", "speed", "yaw_rate", "steering_input"]))
def test_any_non_number_in_a_trim_specification_is_refused_by_name(value, key):
    other = "speed" if key != "speed" else "radius"
    with pytest.raises(SpecificationError) as info:
        trim("8rwtv", **{key: value, other: 50.0})
    assert str(info.value).startswith(key)


def test_good_arguments_of_every_kind_still_work():
    """NumPy numbers and arrays, Python ints, a full guess: accepted (the checks refuse only what
    is not a number)."""
    assert trim("8rwtv", radius=np.int64(100), speed=7, compiled=np.bool_(False)).success
    assert trim("8rwtv", radius=100, speed=7.0, guess=[7.0, 0.0, 0.07, 6.85, 7.15]).success
    assert batch_trim("8rwtv", radius=np.array([100.0, 200.0]), speed=np.int64(7)).success.all()
    assert Trimmer("8rwtv", threads=np.int32(2)).threads == 2


@pytest.mark.parametrize("kind", list(FILES))
def test_an_integer_with_more_digits_than_python_converts_is_the_readers_error(kind, tmp_path):
    """tomllib itself raises ValueError on an integer of more than 4300 digits (Python's limit)."""
    contents, reader, error = FILES[kind]
    path, _ = LEAVES[kind][0]
    file = tmp_path / f"{kind}.toml"
    file.write_text(toml(replaced(contents, path, "HUGE")).replace('"HUGE"', "9" * 5000), encoding="utf-8")
    with pytest.raises(HandlingError) as info:
        reader(file)
    assert isinstance(info.value, error) and str(file) in str(info.value) and "SI units" in str(info.value)


# ----------------------------------------------------------------------------- sizes


def test_a_batch_beyond_the_default_maximum_is_refused_saying_how_to_raise_it():
    """10^7 points were accepted by default and allocated 7.3 GiB in the outputs' one array."""
    from handling.trim.spec import MAX_POINTS, Specification
    vehicle = load_vehicle("8rwtv")
    radius = np.full(MAX_POINTS + 1, 100.0)
    with pytest.raises(SpecificationError) as info:
        Specification.of(vehicle, {"radius": radius, "speed": 7.0})
    message = str(info.value)
    assert f"{MAX_POINTS + 1:,} points" in message and "max_points" in message and "sweep" in message
    assert len(Specification.of(vehicle, {"radius": radius, "speed": 7.0}, max_points=MAX_POINTS + 1)) == MAX_POINTS + 1
    with pytest.raises(SpecificationError, match="max_points"):
        BatchTrimmer("8rwtv", max_points=0)
    with pytest.raises(SpecificationError, match="more than 10 in one batch"):
        batch_trim("8rwtv", radius=np.linspace(20, 100, 11), speed=[7.0], max_points=10)


def test_a_batch_holds_its_results_and_bounded_temporaries_only(monkeypatch):
    """Peak memory (tracemalloc: NumPy's arrays are traced) of a 20 000-point trims-only batch
    (``outputs=[]``), solved 4096 points at a time: what it keeps is at most BATCH_BYTES a point
    (measured 128 bytes; every model output would be 1.2 kB more), and its peak at most what
    batch_memory says — the kept arrays and one chunk's passes with every output — so ten million
    points run within 2 GB (measured at 2x10^5 points of the 10RWTV: 128 bytes kept, 583 at peak
    with 65 536-point chunks)."""
    import tracemalloc
    import handling.trim.engine as engine_module
    from handling.trim.spec import BATCH_BYTES, batch_memory
    engine = BatchTrimmer("8rwtv", compiled=False)
    engine.solve(radius=[100.0], speed=[7.0])   # the graph and its Functions built before measuring
    monkeypatch.setattr(engine_module, "RUN_CHUNK", 4096)
    spec = engine.specification({"radius": np.repeat(np.geomspace(30, 1000, 200), 100),  # no point fails (a failed
                                 "speed": np.tile(np.linspace(1, 8, 100), 200)})         # one keeps its nearest state)
    tracemalloc.start()
    try:
        result = engine.run(spec, outputs=[])
        kept_now, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    n, outputs = len(result), len(engine.model.output_names)
    assert n == 20000 and result.success.all() and result.y.shape == (0, n)
    assert kept_now / n <= BATCH_BYTES, kept_now / n
    monkeypatch.setattr("handling.trim.spec.RUN_CHUNK", 4096)
    assert peak <= batch_memory(n, 0, outputs) + 2e6, (peak, batch_memory(n, 0, outputs))
    assert 8 * outputs > 5 * BATCH_BYTES  # what keeping every output would add: over five times as much


def test_a_run_beyond_the_memory_bound_is_refused_before_it_allocates(monkeypatch):
    """A run whose kept results would exceed MAX_BATCH_MEMORY is refused at once, saying how much
    and what to do (keep fewer outputs, a sweep, max_points); giving max_points lifts the bound,
    and with fewer outputs kept the same points run."""
    from handling.trim import TrimEngine
    import handling.trim.spec as spec_module
    engine = TrimEngine("8rwtv", compiled=False)
    spec = engine.specification({"radius": np.full(40, 100.0), "speed": np.linspace(1, 8, 40)})
    outputs = len(engine.model.output_names)
    monkeypatch.setattr(spec_module, "MAX_BATCH_MEMORY", spec_module.batch_memory(40, outputs, outputs) - 1)
    with pytest.raises(SpecificationError) as info:
        engine.run(spec)
    message = str(info.value)
    assert "40 points keeping" in message and "outputs=[...]" in message and "sweep" in message and "max_points" in message
    assert engine.run(spec, outputs=["steering_input"]).success.all()
    assert TrimEngine("8rwtv", compiled=False, max_points=40).run(spec).success.all()
    with pytest.raises(SpecificationError, match="unknown output 'steerin_input'"):
        engine.run(spec, outputs=["steerin_input"])
    with pytest.raises(SpecificationError, match="list of output names"):
        engine.run(spec, outputs="steering_input")


@pytest.mark.parametrize("section, key, value", [("ground", "friction", 1e-300), ("hull", "mass", 10**400),
                                                 ("environment", "gravity", 0.0)],
                         ids=["friction 1e-300", "mass 10**400", "gravity 0"])
def test_the_command_line_exits_2_naming_the_key_with_no_traceback(section, key, value, tmp_path, capsys):
    from handling.cli import main
    file = tmp_path / "bad.toml"
    file.write_text(toml(replaced(FILES["vehicle"][0], (section, key), value)), encoding="utf-8")
    assert main(["trim", "--vehicle", str(file), "--radius", "100", "--speed", "7"]) == 2
    err = capsys.readouterr().err
    assert f"key '{section}.{key}'" in err and str(file) in err and "Traceback" not in err
