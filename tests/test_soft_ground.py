"""Soft ground (Bekker–Wong) and the distributed Coulomb law of Merritt and Steeds, checked against
closed forms: a track of length l and width b under uniform pressure (Wong 4.2, 4.4, 4.9), the
rigid wheel (Wong 2.52, 2.55, 2.57), the turning moment μWl/4 of a uniformly loaded track and its
μ_t = μ, the motion resistance (compaction plus the running gear's internal resistance), the
sinkage limits (a wheel's radius, a hull's ground clearance), mirror turns, the firm-ground limit,
and the convergence of the quadrature along the track."""

import dataclasses
import json
import math

import numpy as np
import pytest

from handling import VehicleError, load_vehicle
from handling.cli import main
from handling.model import ModelOptions, VehicleModel
from handling.model.traction import traction
from handling.trim import Trimmer
from handling.vehicle import Ground, load_terrain, vehicle_from_dict, with_terrain
from thesis_vehicles import thesis

TERRAINS = ["dry_sand", "sandy_loam", "clayey_soil", "snow", "lete_sand"]


def still_air(vehicle):
    """No drag, so that straight driving leaves the static (uniform) loads."""
    return dataclasses.replace(vehicle, environment=dataclasses.replace(vehicle.environment, air_density=0.0))


def internal(vehicle, load, speed, eps=0.01):
    """The running gear's internal resistance F_z (f_r + k_r V) at the speed V smoothed by ε = 0.01 m/s
    (thesis 3.18; ModelOptions.speed_scale)."""
    ground = vehicle.ground
    return load * (ground.rolling_resistance + ground.rolling_resistance_speed * np.hypot(speed, eps))


def soil(name):
    t = load_terrain(name)
    return (t.sinkage_exponent, t.cohesive_modulus, t.frictional_modulus, t.cohesion, t.friction_angle,
            t.shear_deformation_modulus)


@pytest.mark.parametrize("terrain", TERRAINS)
def test_a_uniformly_loaded_track_has_the_closed_form_sinkage_compaction_and_tractive_effort(terrain):
    vehicle = still_air(with_terrain("8rwtv", terrain))
    n, kc, kphi, c, phi, K = soil(terrain)
    b, l = vehicle.axles.contact_width, vehicle.axles.contact_length
    W = vehicle.weight / 2  # per track
    modulus = kc / b + kphi
    z0 = (W / (b * l) / modulus) ** (1 / n)
    compaction = b * modulus * z0 ** (n + 1) / (n + 1)
    slips = np.array([0.02, 0.05, 0.1, 0.2, 0.3])
    result = traction(vehicle, slips, peripheral_speed=10.0)
    effort = 2 * (b * l * c + W * math.tan(phi)) * (1 - K / (slips * l) * (1 - np.exp(-slips * l / K)))
    np.testing.assert_allclose(result.sinkage, z0, rtol=1e-12)
    # the motion resistance: both ruts' compaction plus the tracks' internal resistance at V = V_p (1 - i)
    motion = 2 * compaction + internal(vehicle, 2 * W, 10.0 * (1 - slips))
    np.testing.assert_allclose(result.compaction_resistance, motion, rtol=1e-12)
    # Gauss-Legendre along the track, 8 points per road wheel's share: measured 2e-6 at i = 0.05
    np.testing.assert_allclose(result.tractive_effort, effort, rtol=2e-5)
    np.testing.assert_allclose(result.drawbar_pull, result.tractive_effort - result.compaction_resistance, rtol=1e-12)


def test_the_quadrature_along_the_track_converges():
    """At high slip the shear builds up within a few K of the front, the hardest case for the rule;
    in a turn the sliding direction turns along the track. Both converge with the points."""
    base = still_air(with_terrain("10rwtv", "sandy_loam"))
    slips = np.array([0.5, 1.0])
    efforts, steering = [], []
    for points in (8, 16, 32):
        options = ModelOptions(terrain_points=points)
        efforts.append(traction(base, slips, 2.0, model_options=options).tractive_effort)
        trimmer = Trimmer(base, model=VehicleModel(base, options))
        steering.append(trimmer.solve(radius=30.0, speed=5.0).check().steering_input)
    # the documented default (ModelOptions.terrain_points = 8) is within 1e-4 (measured 7e-5 at i = 1, the
    # worst case; the bound is the documentation's, not ten times the measurement); 16 points: 3e-11
    # (32 points as the converged reference)
    assert np.max(np.abs(efforts[0] / efforts[2] - 1)) < 1e-4
    assert np.max(np.abs(efforts[1] / efforts[2] - 1)) < 1e-9
    assert abs(steering[0] / steering[2] - 1) < 1e-9   # measured 3e-11: the turn's integrand is smooth
    assert abs(steering[1] / steering[2] - 1) < 1e-13


@pytest.mark.parametrize("terrain", ["dry_sand", "sandy_loam", "clayey_soil"])
def test_a_rigid_wheel_has_the_closed_form_sinkage_compaction_and_traction(terrain):
    vehicle = still_air(with_terrain(thesis("aswv"), terrain))
    n, kc, kphi, c, phi, K = soil(terrain)
    b, D = vehicle.axles.contact_width, vehicle.axles.wheel_diameter
    model = VehicleModel(vehicle)
    slip, speed = 0.2, 10.0
    state, inputs = np.array([speed * (1 - slip), 0, 0, 0, 0, 0]), np.array([0.0, speed])
    shear, load, resistance, sinkage = (np.array(v).ravel() for v in model.traction_forces(state, inputs, model.p))
    z0 = (3 * load / ((3 - n) * (kc + b * kphi) * math.sqrt(D))) ** (2 / (2 * n + 1))
    length = D / 2 * np.arccos(1 - 2 * z0 / D)
    capacity = b * length * c + load * math.tan(phi)
    slip_model = slip * speed / math.hypot(speed, 0.01)  # the sliding slip over |V_p| smoothed by eps = 0.01 m/s
    expected = capacity * (1 - K / (slip_model * length) * (1 - np.exp(-slip_model * length / K)))
    np.testing.assert_allclose(sinkage, z0, rtol=1e-12)
    np.testing.assert_allclose(shear, expected, rtol=1e-13)
    # the three wheels of a side run in one rut: under equal loads only the first compacts it; every
    # wheel adds its tyre's internal losses F_z (f_r + k_r V)
    modulus = kc / b + kphi
    rut = b * modulus * z0[0] ** (n + 1) / (n + 1)
    compaction = np.array([[rut, rut], [0, 0], [0, 0]])
    np.testing.assert_allclose(resistance.reshape(3, 2), compaction + internal(vehicle, load, state[0]).reshape(3, 2),
                               rtol=1e-12, atol=1e-9)


def test_merritt_steeds_track_turning_moment_is_mu_w_l_over_4():
    """A uniformly loaded track spinning about its centre with no longitudinal sliding: every element
    carries μ q against its lateral sliding r x, so the moment of the two tracks is μ W l/4."""
    base = still_air(thesis("8rwtv"))
    ground = Ground(law="merritt_steeds", friction=0.7, smoothing_slip=1e-6, rolling_resistance=0.0,
                    rolling_resistance_speed=0.0)
    vehicle = dataclasses.replace(base, ground=ground)
    model = VehicleModel(vehicle)
    r, half = 0.5, vehicle.hull.track_width / 2
    y = dict(zip(model.output_names, np.array(model.outputs([0, 0, r, 0, 0, 0], [-r * half, r * half],
                                                            model.p)).ravel()))
    expected = 0.7 * vehicle.weight * vehicle.axles.contact_length / 4
    assert y["turning_moment"] == pytest.approx(expected, rel=1e-10)  # smoothed at s0 = 1e-6: measured 2e-12
    assert abs(y["lateral_acceleration"]) < 1e-9 and abs(y["longitudinal_acceleration"]) < 1e-9
    # μ_t = 4 M_T/(W l) with l the track's contact length (thesis 2.8, Wong) is then μ itself; divided by
    # the axle span (3.9 m, not 4.5 m) it would read 0.81
    assert vehicle.axles.contact_length != vehicle.axles.span
    assert y["lateral_friction_coefficient"] == pytest.approx(0.7, rel=1e-10)


def test_mu_t_divides_by_the_track_contact_length_on_soft_ground_and_by_the_span_on_point_contacts():
    """The issue's point (8RWTV, dry sand, 15 m, 3 m/s: 0.480 with the span, 0.416 with l = 4.5 m), by hand
    from the trim's own turning moment; on firm ground the flexible pad loads the road wheels (the
    thesis's concentrated loads), so L is the span over which they stand."""
    for vehicle, length in [(with_terrain("8rwtv", "dry_sand"), 4.5), (load_vehicle("8rwtv"), 3.9)]:
        out = Trimmer(vehicle).solve(radius=15.0, speed=3.0).check().outputs
        expected = 4 * out["turning_moment"] / (vehicle.weight * length)
        assert out["lateral_friction_coefficient"] == pytest.approx(expected, rel=1e-12)
        if vehicle.ground.law == "bekker_janosi":
            assert out["lateral_friction_coefficient"] == pytest.approx(0.416, abs=1e-3)


@pytest.mark.parametrize("name", ["8rwtv", "aswv"])
def test_soft_ground_motion_resistance_is_the_compaction_plus_the_internal_resistance(name):
    """Straight driving in still air (uniform static loads): the trim's motion resistance is the closed-form
    compaction of the two ruts (a track: Wong 4.4; a rigid wheel: 2.55, 2.57) plus the firm-ground part
    W (f_r + k_r V) of the same vehicle, which it therefore exceeds (it used to replace it: 1.95 kN
    against 6.18 kN for the 8RWTV)."""
    speed = 5.0
    soft = still_air(with_terrain(name, "dry_sand"))
    firm = still_air(load_vehicle(name))
    n, kc, kphi, *_ = soil("dry_sand")
    b, W = soft.axles.contact_width, soft.weight
    if soft.contact == "track":
        k = kc / b + kphi
        z = (W / 2 / (b * soft.axles.contact_length) / k) ** (1 / n)
    else:
        k = kc / b + kphi
        D = soft.axles.wheel_diameter
        z = (3 * (W / 6) / ((3 - n) * (kc + b * kphi) * math.sqrt(D))) ** (2 / (2 * n + 1))
    compaction = 2 * b * k * z ** (n + 1) / (n + 1)
    firm_part = internal(firm, W, speed)
    along = speed / math.hypot(speed, 0.01)  # each acts against the rolling direction u_w/|u_w|_ε
    soft_out = Trimmer(soft).solve(curvature=0.0, speed=speed).check().outputs
    firm_out = Trimmer(firm).solve(curvature=0.0, speed=speed).check().outputs
    assert firm_out["rolling_resistance"] == pytest.approx(firm_part * along, rel=1e-12)
    assert soft_out["rolling_resistance"] == pytest.approx((compaction + firm_part) * along, rel=1e-12)
    assert soft_out["rolling_resistance"] >= firm_out["rolling_resistance"] + 0.99 * compaction


def snow_sinkage(vehicle):
    """Static sinkage of a uniformly loaded track on snow, (p/k)^(1/n) with p = W/(2 b l) (Wong 4.2)."""
    n, kc, kphi, *_ = soil("snow")
    b, l = vehicle.axles.contact_width, vehicle.axles.contact_length
    return (vehicle.weight / (2 * b * l) / (kc / b + kphi)) ** (1 / n)


def test_tracks_sunk_deeper_than_the_hull_clearance_are_refused_naming_sinkage_and_clearance(capsys):
    vehicle = with_terrain("8rwtv", "snow")
    z = snow_sinkage(vehicle)
    assert z == pytest.approx(0.521, abs=1e-3) and vehicle.hull.ground_clearance == 0.45
    for radius, speed in [(100.0, 3.0), (470.0, 1.3)]:
        result = Trimmer(vehicle).solve(radius=radius, speed=speed)
        assert not result.success and result.reason == "too_deep"
        assert f"the tracks sink {z:.3g} m" in result.message and "ground clearance 0.45 m" in result.message
    pull = traction(vehicle, [0.2])
    assert not pull.success and "ground clearance 0.45 m" in pull.message
    assert main(["traction", "--vehicle", "8rwtv", "--terrain", "snow", "--slip", "0.2"]) == 1
    assert "ground clearance 0.45 m" in capsys.readouterr().err  # the command says why, too
    assert traction(still_air(vehicle), [0.2]).sinkage[0] == pytest.approx(z, rel=1e-12)
    # the clearance decides it: with a higher belly the same tracks are valid
    higher = dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, ground_clearance=1.01 * z))
    assert Trimmer(higher).solve(radius=100.0, speed=3.0).success
    assert traction(higher, [0.2]).success


def test_the_track_sinkage_limit_is_a_margin_of_the_limits_and_trims_on_either_side_agree():
    """A clearance 2 % above the straight-driving sinkage: the load transfer of a turn sinks the outer
    track to it, the limits' continuation ends there (too_deep), and trims 0.1 % either side succeed
    and fail."""
    from handling.limits import limits

    base = with_terrain("8rwtv", "dry_sand")
    n, kc, kphi, *_ = soil("dry_sand")
    b, l = base.axles.contact_width, base.axles.contact_length
    straight = (base.weight / (2 * b * l) / (kc / b + kphi)) ** (1 / n)
    vehicle = dataclasses.replace(base, hull=dataclasses.replace(base.hull, ground_clearance=1.02 * straight))
    point = limits(vehicle, speeds=[5.0]).points[0]
    assert point.success and point.limited_by == "too_deep" and point.exact
    trimmer = Trimmer(vehicle)
    inside, outside = (trimmer.solve(radius=point.radius * f, speed=5.0) for f in (1.001, 0.999))
    assert inside.success and max(v for k, v in inside.outputs.items() if k.startswith("sinkage_")) \
        == pytest.approx(1.02 * straight, rel=1e-3)
    assert not outside.success and outside.reason == "too_deep" and "ground clearance" in outside.message


def test_the_ground_clearance_is_a_key_of_tracked_vehicles_needed_on_soft_ground():
    tracked = load_vehicle("8rwtv").to_dict()
    del tracked["hull"]["ground_clearance"]
    assert vehicle_from_dict(tracked).hull.ground_clearance is None  # firm ground: no sinkage, not needed
    soft = json.loads(json.dumps(tracked))
    soft["ground"] = {"law": "bekker_janosi", "terrain": "snow", "rolling_resistance": 0.02,
                      "rolling_resistance_speed": 0.001}
    with pytest.raises(VehicleError, match="hull.ground_clearance") as info:
        vehicle_from_dict(soft)
    assert "missing" in str(info.value) and "soft ground" in str(info.value)
    wheeled = load_vehicle("aswv").to_dict()
    wheeled["hull"]["ground_clearance"] = 0.45
    with pytest.raises(VehicleError, match="hull.ground_clearance") as info:
        vehicle_from_dict(wheeled)
    assert "radius" in str(info.value)
    bad = load_vehicle("8rwtv").to_dict()
    bad["hull"]["ground_clearance"] = -0.1
    with pytest.raises(VehicleError, match="hull.ground_clearance"):
        vehicle_from_dict(bad)


@pytest.mark.parametrize("name,terrain", [("8rwtv", "sandy_loam"), ("aswv", "dry_sand")])
def test_soft_ground_turns_mirror(name, terrain):
    trimmer = Trimmer(with_terrain(name, terrain))
    left, right = trimmer.solve(radius=60.0, speed=4.0).check(), trimmer.solve(radius=-60.0, speed=4.0).check()
    assert right.steering_input == pytest.approx(-left.steering_input, rel=1e-12)
    for contact in trimmer.model.contact_names:
        mirror = contact[:-1] + ("R" if contact[-1] == "L" else "L")
        assert right.outputs[f"sinkage_{contact}"] == pytest.approx(left.outputs[f"sinkage_{mirror}"], rel=1e-12)
        assert right.outputs[f"Fy_{contact}"] == pytest.approx(-left.outputs[f"Fy_{mirror}"], rel=1e-12, abs=1e-9)


@pytest.mark.parametrize("name,terrain", [("8rwtv", "sandy_loam"), ("aswv", "dry_sand"), ("6rwtv", "clayey_soil")])
def test_soft_ground_trims_are_equilibria_of_the_model_graph(name, terrain):
    """The trims solve the steady form of the equations (loads at the steady accelerations); on soft
    ground its load loop is not affine and the model's f solves it with Newton steps: the trims
    are roots of f too, and its accelerations are the steady ones, to 1e-9."""
    trimmer = Trimmer(with_terrain(name, terrain))
    model, weight = trimmer.model, trimmer.vehicle.hull.mass * trimmer.vehicle.environment.gravity
    solved = 0
    for radius, speed in [(60.0, 4.0), (-30.0, 2.0), (200.0, 6.0)]:
        result = trimmer.solve(radius=radius, speed=speed)
        if not result.success:
            continue
        solved += 1
        xdot = np.array(model.f(result.x, result.u, trimmer.p)).ravel()
        assert np.max(np.abs(trimmer.vehicle.hull.mass * xdot[:2] / weight)) < 1e-9
        a = np.array(model.accelerations(result.x, result.u, trimmer.p)).ravel()
        u, v, r = result.x[:3]
        assert a == pytest.approx([-v * r, u * r], abs=1e-9 * 9.81)
    assert solved >= 2


def test_very_stiff_soil_without_cohesion_approaches_coulomb_friction_tan_phi():
    """k_φ → ∞ leaves no sinkage and no compaction, K → 0 saturates the shear at once: the Janosi
    law becomes Coulomb friction μ = tan φ along the track, the Merritt/Steeds law."""
    base = still_air(load_vehicle("8rwtv"))
    mu = 0.7
    stiff = Ground(law="bekker_janosi", sinkage_exponent=1.0, cohesive_modulus=0.0, frictional_modulus=1e13,
                   cohesion=0.0, friction_angle=math.atan(mu), shear_deformation_modulus=1e-5,
                   rolling_resistance=0.0, rolling_resistance_speed=0.0)
    coulomb = Ground(law="merritt_steeds", friction=mu, smoothing_slip=1e-6, rolling_resistance=0.0,
                     rolling_resistance_speed=0.0)
    soft, firm = dataclasses.replace(base, ground=stiff), dataclasses.replace(base, ground=coulomb)
    pull = traction(soft, [0.3], 5.0)
    # the closed form is K/(i l) = 7e-6 below mu, in a layer of a few K = 10 um at the front that the
    # quadrature does not sample: the rule gives mu itself
    assert pull.tractive_effort[0] / soft.weight == pytest.approx(mu, rel=1e-5)
    assert pull.sinkage[0] < 1e-7 and pull.compaction_resistance[0] < 1e-3 * soft.weight * 1e-3
    turn_soft = Trimmer(soft).solve(radius=50.0, speed=5.0).check()
    turn_firm = Trimmer(firm).solve(radius=50.0, speed=5.0).check()
    assert turn_soft.steering_input == pytest.approx(turn_firm.steering_input, rel=5e-9)  # measured 4e-10


def test_vehicle_files_name_the_terrain_or_give_it_inline(tmp_path):
    data = load_vehicle("10rwtv").to_dict()
    data["ground"] = {"law": "bekker_janosi", "terrain": "lete_sand", "rolling_resistance": 0.02,
                      "rolling_resistance_speed": 0.001}
    named = vehicle_from_dict(data)
    assert named.ground.terrain == "lete_sand" and named == with_terrain("10rwtv", "lete_sand")
    inline = json.loads(json.dumps(named.to_dict()))
    assert vehicle_from_dict(inline) == named
    both = json.loads(json.dumps(data))
    both["ground"]["cohesion"] = 100.0  # not lete_sand's
    with pytest.raises(VehicleError, match="not both"):
        vehicle_from_dict(both)
    no_width = json.loads(json.dumps(data))
    del no_width["axles"]["contact_width"]
    with pytest.raises(VehicleError, match="axles.contact_width"):
        vehicle_from_dict(no_width)
    wheeled = load_vehicle("aswv").to_dict()
    wheeled["ground"] = {"law": "merritt_steeds", "friction": 0.7, "smoothing_slip": 0.01, "rolling_resistance": 0.02,
                         "rolling_resistance_speed": 0.001}
    with pytest.raises(VehicleError, match="track"):
        vehicle_from_dict(wheeled)
    short = json.loads(json.dumps(data))
    short["axles"]["contact_length"] = 3.0
    with pytest.raises(VehicleError, match="at least the axle span"):
        vehicle_from_dict(short)


def test_wheels_sunk_beyond_their_radius_are_refused_with_the_reason():
    trimmer = Trimmer(with_terrain("aswv", "snow"))
    result = trimmer.solve(radius=100.0, speed=3.0)
    assert not result.success and result.reason == "too_deep" and "radius" in result.message
    assert not traction(with_terrain("aswv", "snow"), [0.2]).success


def test_traction_and_terrain_on_the_command_line(tmp_path, capsys):
    assert main(["traction", "--vehicle", "8rwtv", "--terrain", "dry_sand", "--slip", "0:1:0.25", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["ground"] == "dry_sand" and [row["slip"] for row in data["rows"]] == [0, 0.25, 0.5, 0.75, 1.0]
    assert all(row["drawbar_pull"] == pytest.approx(row["tractive_effort"] - row["compaction_resistance"])
               for row in data["rows"])
    csv_path, plot = tmp_path / "pull.csv", tmp_path / "pull.png"
    assert main(["traction", "--vehicle", "aswv", "--terrain", "sandy_loam", "--csv", str(csv_path),
                 "--plot", str(plot)]) == 0
    assert csv_path.read_text().splitlines()[0] == ("vehicle,slip,tractive_effort_N,compaction_resistance_N,drawbar_pull_N,"
                                                    "sinkage_m")
    assert plot.stat().st_size > 10_000
    assert main(["traction", "--vehicle", "8rwtv", "--slip", "1.5"]) == 2
    capsys.readouterr()
    # the peripheral speed by the contact's name (--speed is the vehicle's elsewhere); --json and --csv together
    assert main(["traction", "--vehicle", "8rwtv", "--terrain", "dry_sand", "--slip", "0.2", "--track-speed", "3",
                 "--json", "--csv", str(csv_path)]) == 0
    both = json.loads(capsys.readouterr().out)
    assert both["peripheral_speed"] == 3.0 and len(csv_path.read_text().splitlines()) == 2
    for argv, needle in ((["--speed", "3"], "--track-speed (m/s); --speed is the vehicle's"),
                         (["--wheel-speed", "3"], "has tracks; use --track-speed")):
        assert main(["traction", "--vehicle", "8rwtv", *argv]) == 2
        assert needle in capsys.readouterr().err
    assert main(["trim", "--vehicle", "8rwtv", "--terrain", "clayey_soil", "--radius", "50", "--speed", "4",
                 "--json"]) == 0
    trimmed = json.loads(capsys.readouterr().out)
    record = trimmed[0] if isinstance(trimmed, list) else trimmed
    assert record["success"] and record["outputs"]["sinkage_1L"] > 0
    assert main(["trim", "--vehicle", "8rwtv", "--terrain", "nosuch", "--radius", "50", "--speed", "4"]) == 2
    assert "no such terrain" in capsys.readouterr().err
    assert main(["stability", "--vehicle", "6rwtv", "--terrain", "sandy_loam", "--radius", "100", "--speed", "5"]) == 0


def test_a_transient_on_soft_ground_settles_in_the_trim_of_the_same_graph(tmp_path, capsys):
    """``simulate --terrain``: from straight driving into the trimmed inputs of 50 m at 4 m/s on
    sandy loam, the integration (cvodes, a different solver) ends in the rootfinder's steady state —
    radius, the sinkage of every contact and the roll angle. With the tracks' two lags the slowest
    mode is the hull's surge on its tracks' shear (−0.39 ± 10.5j /s at this point: the relaxation
    model's light damping at low speed), hence 60 s, and the shares' lags as short as σ/|V_p| = 2 ms
    where the soil is sheared past K (stiff: the radius to 1e-7, against 1e-9 without them)."""
    csv_path = tmp_path / "turn.csv"
    assert main(["simulate", "--vehicle", "8rwtv", "--terrain", "sandy_loam", "--maneuver", "constant-radius",
                 "--radius", "50", "--speed", "4", "--duration", "60", "--json", "--csv", str(csv_path)]) == 0
    summary = json.loads(capsys.readouterr().out.split("\ntime histories")[0])
    assert summary["success"] and abs(summary["metrics"]["radius_error"]) < 1e-7
    header, *rows = [line.split(",") for line in csv_path.read_text().splitlines()]
    final = dict(zip(header, map(float, rows[-1])))
    trim = Trimmer(with_terrain("8rwtv", "sandy_loam")).solve(radius=50.0, speed=4.0)
    sinkages = [name for name in header if name.startswith("sinkage_")]
    assert len(sinkages) == 8 and all(final[name] > 0 for name in sinkages)
    # cvodes tolerance 1e-10; settled to e^(-0.39 * 60) = 7e-11 of the start by 60 s, the stiff lags
    # leaving 1e-8
    for name in sinkages:
        assert final[name] == pytest.approx(trim.outputs[name], rel=1e-7)
    assert final["roll_angle"] == pytest.approx(trim.outputs["roll_angle"], rel=1e-6)


def test_the_report_takes_a_terrain_and_names_its_ground(capsys):
    """``report --terrain`` goes through the same vehicle_from_args as every command (a bad terrain is
    refused before any computation); the report's header names each vehicle's ground (the firm-ground
    report of tests/test_stability.py shows the law, Ground.label the terrain)."""
    assert main(["report", "--vehicle", "8rwtv", "--terrain", "nosuch", "--out", "unused", "--quick"]) == 2
    assert "no such terrain" in capsys.readouterr().err
    assert with_terrain("8rwtv", "sandy_loam").ground.label == "sandy_loam"
    assert load_vehicle("8rwtv").ground.label == "flexible_pad"
