"""Design by optimisation (handling.design): each of the README's examples is checked with tools
that do not share the optimiser — the stability analysis and trims of the vehicle file written,
trims of nearby designs (a minimum is lower than its neighbours; a lift-off limit is where the
trims start failing), the limits of the designed vehicle — and an impossible target is reported
with the closest design and the bound that stops it."""

import dataclasses
import json

import pytest

from handling import load_vehicle
from handling.cli import main
from handling.design import design, spec_from_dict
from handling.limits import limits
from handling.stability import analyser
from handling.trim import Trimmer

NEUTRAL = {"vehicle": "8rwtv", "vary": {"shape[1]": [8.0, 14.0]},
           "targets": [{"quantity": "static_margin", "radius": 100.0, "speed": 7.0, "value": 0.0}]}
LIFT = {"vehicle": "8rwtv", "powertrain": False, "roll": False, "lag": False, "vary": {"cg_height": [0.5, 3.0]}, "hold": [{"radius": 15.0, "speed": 10.0}],
        "objective": {"maximise": "cg_height"}}
POWER = {"vehicle": "6rwtv", "vary": {"positions[1]": [1.2, 2.6], "positions[2]": [-0.7, 0.7],
                                      "positions[3]": [-2.6, -1.2]},
         "objective": {"minimise": "power_right", "radius": 15.0, "speed": 5.0}}


def with_hull(vehicle, **changes):
    return dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, **changes))


def test_the_shape_exponent_that_makes_the_8rwtv_neutral(tmp_path):
    out = tmp_path / "neutral.toml"
    result = design(spec_from_dict(NEUTRAL), out=out)
    assert result.success and result.path == out
    written = load_vehicle(out)
    margin = analyser(written).at_trim(radius=100.0, speed=7.0, sensitivities=False).check().linear.static_margin
    assert abs(margin) < 1e-8  # the stability analysis of the file, not the optimiser's number
    assert result.targets[0].after == margin and result.targets[0].before < -0.01
    assert written.ground.shape[0] == result.parameters["shape[1]"]["after"]
    assert written.ground.shape[1:] == load_vehicle("8rwtv").ground.shape[1:]


def test_the_cg_height_at_which_a_wheel_first_lifts_off_at_15_m_and_10_m_s():
    result = design(spec_from_dict(LIFT))
    assert result.success and any("lift off" in s for s in result.stopped_by)
    height = result.parameters["cg_height"]["after"]
    base = load_vehicle("8rwtv").as_thesis()  # the design left the powertrain and the roll model out
    below = Trimmer(with_hull(base, cg_height=height - 1e-3)).solve(radius=15.0, speed=10.0)
    above = Trimmer(with_hull(base, cg_height=height + 1e-3)).solve(radius=15.0, speed=10.0)
    assert below.success and above.reason == "lift_off"
    # the same height from the limits: at 10 m/s its tightest radius is 15 m, ended by a lift-off
    point = limits(with_hull(base, cg_height=height), speeds=[10.0]).points[0]
    assert point.limited_by == "lift_off" and point.radius == pytest.approx(15.0, rel=1e-6)


def test_the_axle_positions_that_minimise_the_outer_sprocket_power():
    result = design(spec_from_dict(POWER))
    assert result.success
    after = {key: v["after"] for key, v in result.parameters.items()}
    assert result.parameters["positions[1]"]["at_bound"] and result.parameters["positions[3]"]["at_bound"]
    base = load_vehicle("6rwtv")

    def power(first, middle, last):
        vehicle = dataclasses.replace(base, axles=dataclasses.replace(base.axles, positions=(first, middle, last)))
        return Trimmer(vehicle).solve(radius=15.0, speed=5.0).check().outputs["power_right"]

    best = power(after["positions[1]"], after["positions[2]"], after["positions[3]"])
    assert best == pytest.approx(result.objective.after, rel=1e-9) and best < 0.6 * result.objective.before
    step = 0.01
    assert power(after["positions[1]"], after["positions[2]"] + step, after["positions[3]"]) > best
    assert power(after["positions[1]"], after["positions[2]"] - step, after["positions[3]"]) > best
    assert power(after["positions[1]"] + step, after["positions[2]"], after["positions[3]"]) > best  # into the bounds
    assert power(after["positions[1]"], after["positions[2]"], after["positions[3]"] - step) > best


def test_a_target_that_cannot_be_met_gives_the_closest_design_and_what_stops_it(tmp_path):
    spec = dict(NEUTRAL, vary={"shape[1]": [10.0, 10.5]})
    out = tmp_path / "never.toml"
    result = design(spec_from_dict(spec), out=out)
    assert not result.success and not out.exists()
    assert result.parameters["shape[1]"]["after"] == pytest.approx(10.0) and result.parameters["shape[1]"]["at_bound"]
    assert "shape[1] at its lower bound 10" in result.message and not result.targets[0].met


def test_design_on_the_command_line(tmp_path, capsys):
    spec = tmp_path / "neutral.toml"
    spec.write_text('vehicle = "8rwtv"\n[vary]\n"shape[1]" = [8.0, 14.0]\n[[targets]]\nquantity = "static_margin"\n'
                    'radius = 100.0\nspeed = 7.0\nvalue = 0.0\n')
    out = tmp_path / "new.toml"
    assert main(["design", str(spec), "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] and data["file"] == str(out) and data["targets"][0]["met"]
    assert main(["vehicles", "--show", str(out)]) == 0
    assert "shape = [" in capsys.readouterr().out


@pytest.mark.parametrize("text, fragment", [
    ('vehicle = "8rwtv"\n[vary]\ncg_height = [2.0, 1.0]\n[objective]\nmaximise = "cg_height"\n', "below the upper"),
    ('vehicle = "8rwtv"\n[vary]\nnosuch = [0, 1]\n[objective]\nmaximise = "cg_height"\n', "cannot be designed"),
    ('vehicle = "8rwtv"\n[vary]\n"shape[9]" = [8, 12]\n[objective]\nmaximise = "cg_height"\n', "axle 9"),
    ('vehicle = "8rwtv"\n[vary]\ncg_height = [1, 2]\n[[targets]]\nquantity = "grip"\nradius = 10.0\nspeed = 5.0\n'
     'value = 1.0\n', "unknown quantity"),
    ('vehicle = "8rwtv"\n[vary]\ncg_height = [1, 2]\n[[targets]]\nquantity = "static_margin"\nradius = 100.0\n'
     'value = 0.0\n', "needs radius and speed"),
    ('vehicle = "8rwtv"\n[vary]\ncg_height = [1, 2]\n', "at least one [[targets]]"),
    ('vehicle = "8rwtv"\ncolour = "green"\n[vary]\ncg_height = [1, 2]\n', "unknown key"),
    ('vehicle = "8rwtv"\n[vary]\ncg_height = [1, 2]\n[[hold]]\nradius = 5.0\nspeed = 15.0\n[objective]\n'
     'maximise = "cg_height"\n', "has no steady state at R = 5 m"),
    ('vehicle = "8rwtv"\n[vary\n', "not valid TOML"),
    ('vehicle = "8rwtv"\n[vary]\ncg_height = [1, 2]\n[[targets]]\nquantity = ["static_margin", "S"]\n'
     'radius = 100.0\nspeed = 7.0\nvalue = 0.0\n', "key 'targets[1].quantity': must be the name of one quantity"),
    ('vehicle = "8rwtv"\n[vary]\ncg_height = [1, 2]\n[objective]\nminimise = ["power_right"]\nradius = 15.0\n'
     'speed = 5.0\n', "key 'objective.minimise': must be the name of one quantity"),
])
def test_a_bad_design_specification_is_refused_with_its_key_and_status_2(tmp_path, capsys, text, fragment):
    spec = tmp_path / "spec.toml"
    spec.write_text(text)
    assert main(["design", str(spec), "--out", str(tmp_path / "x.toml")]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err and str(spec) in err


NAMES = ["Trak \U0001F69C", "Müller's \"8RWTV\" \\ 2", "tab\there\x7f\x01", "漢字 𝔘"]


@pytest.mark.parametrize("name", NAMES)
def test_a_vehicle_file_written_reads_back_whatever_its_name_holds(name):
    """Characters outside the Basic Multilingual Plane, quotes, backslashes and control characters:
    vehicle_toml writes valid TOML escapes (JSON's surrogate pairs are not), so the file reads back."""
    from handling.inputs import parse_toml
    from handling.vehicle import vehicle_from_dict, vehicle_toml

    vehicle = dataclasses.replace(load_vehicle("8rwtv"), name=name, description=name)
    text = vehicle_toml(vehicle, f"designed from {name}\nsecond line")
    assert text.isascii() and text.count("\n") == len(text.splitlines())
    again = vehicle_from_dict(parse_toml(text, ValueError, "vehicle file", "x"), "x")
    assert again.name == name and again.description == name
    assert again == vehicle  # every other key as well


def test_design_writes_a_file_that_reads_back_when_the_name_is_outside_the_bmp(tmp_path, capsys):
    from importlib import resources

    shipped = resources.files("handling.vehicle").joinpath("shipped/8rwtv.toml").read_text(encoding="utf-8")
    assert '"8RWTV"' in shipped
    (tmp_path / "tractor.toml").write_text(shipped.replace('"8RWTV"', '"Trak \U0001F69C"'), encoding="utf-8")
    spec = tmp_path / "neutral.toml"
    spec.write_text('vehicle = "tractor.toml"\n[vary]\n"shape[1]" = [8.0, 14.0]\n[[targets]]\n'
                    'quantity = "static_margin"\nradius = 100.0\nspeed = 7.0\nvalue = 0.0\n', encoding="utf-8")
    out = tmp_path / "e.toml"
    assert main(["design", str(spec), "--out", str(out)]) == 0
    written = load_vehicle(out)
    assert written.name == "Trak \U0001F69C"
    assert abs(analyser(written).at_trim(radius=100.0, speed=7.0, sensitivities=False).check().linear.static_margin) \
        < 1e-8
