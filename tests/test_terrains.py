"""Soft-ground terrain files: the shipped seven against Wong's table, the loader, every class of
bad input, and the ``handling terrains`` command."""

import argparse
import dataclasses
import json
import math
import re
import tomllib
from importlib import resources

import pytest

from handling.errors import TerrainError, VehicleError
from handling.cli import main
from handling.cli import terrains as terrains_command
from handling.vehicle import vehicle_from_dict, with_terrain
from handling.vehicle.terrain import TERRAIN_PARAMETERS, TERRAIN_UNITS, Terrain, load_terrain, shipped_terrains

# J. Y. Wong, Theory of Ground Vehicles, Bekker and Mohr-Coulomb values, in the table's units:
# name: (n, k_c kN/m^(n+1), k_phi kN/m^(n+2), c kPa, phi deg, K m)
TABLE = {
    "dry_sand": (1.1, 0.99, 1528.43, 1.04, 28.0, 0.02),
    "sandy_loam": (0.7, 5.27, 1515.04, 1.72, 29.0, 0.02),
    "clayey_soil": (0.5, 13.19, 692.15, 4.14, 13.0, 0.02),
    "heavy_clay": (0.13, 12.70, 1555.95, 68.95, 34.0, 0.006),
    "lean_clay": (0.2, 16.43, 1724.69, 68.95, 20.0, 0.006),
    "lete_sand": (0.79, 102.0, 5301.0, 1.3, 31.1, 0.012),
    "snow": (1.6, 4.37, 196.72, 1.03, 19.7, 0.03),
}
#: the terrains whose K is Wong's own value; the others' K is a typical one
K_GIVEN = {"lete_sand"}


def shipped_text(name="dry_sand") -> str:
    return (resources.files("handling.vehicle") / "terrains" / f"{name}.toml").read_text(encoding="utf-8")


def shipped_data(name="dry_sand") -> dict:
    return tomllib.loads(shipped_text(name))


def write_toml(path, data: dict):
    """A flat TOML file of ``data`` (strings, numbers, booleans)."""
    lines = [f"{key} = {json.dumps(value)}" for key, value in data.items()]
    path.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return path


def test_units_cover_the_parameters_and_the_dataclass_fields():
    assert set(TERRAIN_UNITS) == set(TERRAIN_PARAMETERS)
    fields = [f.name for f in dataclasses.fields(Terrain)]
    assert fields == ["name", *TERRAIN_PARAMETERS, "description", "source"]


def test_shipped_terrains_in_table_order():
    assert shipped_terrains() == list(TABLE)


@pytest.mark.parametrize("name", list(TABLE))
def test_shipped_terrain_equals_the_table_in_si(name):
    n, k_c, k_phi, c, phi, k = TABLE[name]
    terrain = load_terrain(name)
    assert terrain.name == name and terrain.source == f"shipped:{name}"
    assert terrain.sinkage_exponent == pytest.approx(n, rel=1e-12)
    assert terrain.cohesive_modulus == pytest.approx(k_c * 1e3, rel=1e-12)
    assert terrain.frictional_modulus == pytest.approx(k_phi * 1e3, rel=1e-12)
    assert terrain.cohesion == pytest.approx(c * 1e3, rel=1e-12)
    assert terrain.friction_angle == pytest.approx(math.radians(phi), abs=1e-6)
    assert terrain.shear_deformation_modulus == pytest.approx(k, rel=1e-12)
    assert "Wong" in terrain.description and "Theory of Ground Vehicles" in terrain.description
    text = shipped_text(name)
    assert f"({phi:g} deg)" in text, "the degrees belong in a comment"
    if name in K_GIVEN:
        assert "typical" not in terrain.description and f"K = {k * 100:g} cm" in terrain.description
    else:
        assert "typical" in terrain.description and "gives none" in terrain.description
        k_line = next(line for line in text.splitlines() if line.startswith("shear_deformation_modulus"))
        assert "typical" in k_line.partition("#")[2]


def test_name_is_case_insensitive_and_cached():
    assert load_terrain("DRY_SAND") is load_terrain("dry_sand")
    terrain = load_terrain("snow")
    assert load_terrain(terrain) is terrain


def test_path_loads_the_same_as_the_name(tmp_path, monkeypatch):
    path = tmp_path / "mine.toml"
    path.write_text(shipped_text("lete_sand"), encoding="utf-8")
    by_path = load_terrain(path)
    assert by_path == load_terrain("lete_sand") and by_path.source == str(path)
    assert by_path.description == load_terrain("lete_sand").description
    assert load_terrain("mine.toml", base=tmp_path) == by_path
    assert load_terrain(str(path), base=tmp_path / "elsewhere") == by_path  # absolute: base ignored
    monkeypatch.chdir(tmp_path)
    assert load_terrain("mine.toml") == by_path


def test_a_byte_order_mark_is_accepted(tmp_path):
    path = tmp_path / "bom.toml"
    path.write_bytes(b"\xef\xbb\xbf" + shipped_text("snow").encode("utf-8"))
    assert load_terrain(path) == load_terrain("snow")


def test_to_dict_has_the_file_keys_and_round_trips(tmp_path):
    terrain = load_terrain("heavy_clay")
    data = terrain.to_dict()
    assert list(data) == ["name", "description", *TERRAIN_PARAMETERS]
    assert data == shipped_data("heavy_clay")
    assert load_terrain(write_toml(tmp_path / "again.toml", data)) == terrain


_DELETE = object()

BAD = [
    # (description, key, value, key named in the message, words in the message)
    ("unknown key", "colour", "brown", "terrain.colour", "unknown key"),
    ("missing key", "cohesion", _DELETE, "terrain.cohesion", "missing"),
    ("missing name", "name", _DELETE, "terrain.name", "missing"),
    ("string for a number", "frictional_modulus", "stiff", "terrain.frictional_modulus", "must be a number"),
    ("boolean for a number", "cohesion", True, "terrain.cohesion", "must be a number"),
    ("friction angle in degrees", "friction_angle", 28.0, "terrain.friction_angle", "did you give degrees?"),
    ("negative friction angle", "friction_angle", -0.1, "terrain.friction_angle", "radians"),
    ("n = 3", "sinkage_exponent", 3.0, "terrain.sinkage_exponent", "(3 - n)"),
    ("n > 3", "sinkage_exponent", 3.5, "terrain.sinkage_exponent", "(3 - n)"),
    ("n = 0", "sinkage_exponent", 0.0, "terrain.sinkage_exponent", "[0.1, 3)"),
    ("K = 0", "shear_deformation_modulus", 0.0, "terrain.shear_deformation_modulus", "> 0"),
    ("K < 0", "shear_deformation_modulus", -0.02, "terrain.shear_deformation_modulus", "> 0"),
    ("negative cohesion", "cohesion", -1.0e3, "terrain.cohesion", ">= 0"),
    ("negative cohesive modulus", "cohesive_modulus", -1.0, "terrain.cohesive_modulus", ">= 0"),
    ("empty name", "name", " ", "terrain.name", "non-empty"),
    ("description not a string", "description", 3, "terrain.description", "string"),
]


@pytest.mark.parametrize("description,key,value,named,words", BAD, ids=[b[0] for b in BAD])
def test_bad_terrain_file_names_the_file_and_the_key(tmp_path, description, key, value, named, words):
    data = shipped_data("dry_sand")
    if value is _DELETE:
        del data[key]
    else:
        data[key] = value
    path = write_toml(tmp_path / "bad.toml", data)
    with pytest.raises(VehicleError) as info:
        load_terrain(path)
    message = str(info.value)
    assert isinstance(info.value, TerrainError) and message.startswith(f"terrain file '{path}'")
    assert info.value.key == named and f"'{named}'" in message
    assert str(path) in message and words in message


def test_a_bad_terrain_named_in_a_vehicle_file_or_on_the_command_line_names_the_terrain_file(tmp_path, capsys):
    path = write_toml(tmp_path / "bad.toml", dict(shipped_data("dry_sand"), cohesion=-1.0))
    expected = f"terrain file '{path}': key 'terrain.cohesion': must be >= 0"
    with pytest.raises(TerrainError, match=re.escape(expected)):
        with_terrain("8rwtv", path)
    vehicle = tomllib.loads((resources.files("handling.vehicle") / "shipped" / "8rwtv.toml").read_text())
    vehicle["ground"] = {"law": "bekker_janosi", "terrain": str(path), "rolling_resistance": 0.02,
                         "rolling_resistance_speed": 0.001}
    with pytest.raises(TerrainError, match=re.escape(expected)):
        vehicle_from_dict(vehicle, source="my_vehicle.toml")
    assert main(["trim", "--vehicle", "8rwtv", "--terrain", str(path), "--radius", "50", "--speed", "3"]) == 2
    assert expected in capsys.readouterr().err


def test_both_moduli_zero_rejected_but_either_alone_allowed(tmp_path):
    data = shipped_data("dry_sand")
    for key in ("cohesive_modulus", "frictional_modulus"):
        alone = dict(data, **{key: 0.0})
        assert getattr(load_terrain(write_toml(tmp_path / f"{key}.toml", alone)), key) == 0.0
    path = write_toml(tmp_path / "none.toml", dict(data, cohesive_modulus=0.0, frictional_modulus=0))
    with pytest.raises(VehicleError, match="both zero") as info:
        load_terrain(path)
    assert "cohesive_modulus" in str(info.value) and "frictional_modulus" in str(info.value)
    assert str(path) in str(info.value)


def test_zero_cohesion_and_friction_angle_are_valid():
    terrain = dataclasses.replace(load_terrain("dry_sand"), cohesion=0, friction_angle=0)
    assert terrain.cohesion == 0.0 and terrain.friction_angle == 0.0
    assert isinstance(terrain.cohesion, float)


def test_unknown_name_lists_the_shipped_terrains(tmp_path):
    for bad in ("moon_dust", tmp_path / "absent.toml", tmp_path):
        with pytest.raises(VehicleError, match="no such terrain") as info:
            load_terrain(bad)
        assert str(bad) in str(info.value)
        assert all(name in str(info.value) for name in TABLE)


def test_malformed_toml_and_non_utf8_files(tmp_path):
    broken = tmp_path / "broken.toml"
    broken.write_text("name = 'x'\nn = [1,\n")
    with pytest.raises(VehicleError, match="not valid TOML"):
        load_terrain(broken)
    latin = tmp_path / "latin.toml"
    latin.write_bytes(shipped_text().replace("Dry sand", "Sable sec \xe0 gros grain").encode("latin-1"))
    with pytest.raises(VehicleError, match="UTF-8"):
        load_terrain(latin)
    with pytest.raises(VehicleError, match="shipped name"):
        load_terrain(3.0)


def test_terrain_is_frozen_and_replace_validates_again():
    terrain = load_terrain("sandy_loam")
    with pytest.raises(dataclasses.FrozenInstanceError):
        terrain.cohesion = 0.0
    wetter = dataclasses.replace(terrain, cohesion=2.5e3)
    assert wetter.cohesion == 2.5e3 and wetter != terrain
    assert dataclasses.replace(terrain, description="other", source="x") == terrain  # not parameters
    with pytest.raises(VehicleError, match="did you give degrees") as info:
        dataclasses.replace(terrain, friction_angle=29.0)
    assert info.value.key == "terrain.friction_angle"
    with pytest.raises(VehicleError) as info:
        dataclasses.replace(terrain, sinkage_exponent="0.7")
    assert info.value.key == "terrain.sinkage_exponent"


# --------------------------------------------------------------------------- the command


def parse(argv):
    parser = argparse.ArgumentParser(prog="handling")
    terrains_command.register(parser.add_subparsers(dest="command"))
    return parser.parse_args(argv)


def test_listing_is_a_table_with_units(capsys):
    assert terrains_command.run(argparse.Namespace(show=None, json=False)) == 0
    lines = capsys.readouterr().out.splitlines()
    header = lines[0]
    for title in ("name", "n [-]", "k_c [kN/m^(n+1)]", "k_phi [kN/m^(n+2)]", "c [kPa]", "phi [deg]", "K [m]"):
        assert title in header
    assert [line.split()[0] for line in lines[1:]] == list(TABLE)
    for line in lines[1:]:
        name, *cells = line.split()
        assert [float(cell) for cell in cells] == pytest.approx(TABLE[name], rel=1e-5)


def test_listing_as_json_is_si_with_degrees(capsys):
    args = parse(["terrains", "--json"])
    assert args.func(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert [item["name"] for item in data] == list(TABLE)
    for item in data:
        assert set(item) == {"name", "description", *TERRAIN_PARAMETERS, "friction_angle_deg"}
        n, k_c, k_phi, c, phi, k = TABLE[item["name"]]
        assert item["cohesive_modulus"] == pytest.approx(k_c * 1e3, rel=1e-12)
        assert item["frictional_modulus"] == pytest.approx(k_phi * 1e3, rel=1e-12)
        assert item["cohesion"] == pytest.approx(c * 1e3, rel=1e-12)
        assert item["friction_angle_deg"] == pytest.approx(phi, abs=1e-4)
        assert math.radians(item["friction_angle_deg"]) == pytest.approx(item["friction_angle"], rel=1e-12)


def test_show_json(capsys):
    args = parse(["terrains", "--show", "dry_sand", "--json"])
    assert args.func(args) == 0
    data = json.loads(capsys.readouterr().out)
    assert set(data) == {"name", "description", *TERRAIN_PARAMETERS, "friction_angle_deg"}
    assert data["name"] == "dry_sand" and data["friction_angle_deg"] == pytest.approx(28.0, abs=1e-4)
    assert data["frictional_modulus"] == pytest.approx(1528.43e3, rel=1e-12)


def test_show_text_is_toml_of_the_file_keys(tmp_path, capsys):
    source = tmp_path / "mine.toml"
    source.write_text(shipped_text("lean_clay"), encoding="utf-8")
    assert terrains_command.run(argparse.Namespace(show=str(source), json=False)) == 0
    out = capsys.readouterr().out
    assert "(20 deg)" in out
    data = tomllib.loads(out)
    assert list(data) == ["name", "description", *TERRAIN_PARAMETERS]
    assert load_terrain(write_toml(tmp_path / "shown.toml", data)) == load_terrain("lean_clay")


def test_show_of_a_bad_name_raises_for_main_to_report():
    with pytest.raises(VehicleError, match="no such terrain"):
        terrains_command.run(argparse.Namespace(show="moon_dust", json=False))


def test_main_reports_a_bad_terrain_file_as_bad_input(tmp_path, capsys):
    """Through the real ``handling`` command."""
    import importlib

    cli_main = importlib.import_module("handling.cli.main")
    path = write_toml(tmp_path / "hot.toml", dict(shipped_data("snow"), friction_angle=19.7))
    assert cli_main.main(["terrains", "--show", str(path)]) == 2
    err = capsys.readouterr().err
    assert "terrain.friction_angle" in err and "degrees" in err and str(path) in err and "Traceback" not in err
    assert cli_main.main(["terrains"]) == 0
    assert "lete_sand" in capsys.readouterr().out
