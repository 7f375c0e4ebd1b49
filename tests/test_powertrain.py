"""The powertrain and the steering lock (handling.model.powertrain): what a steady state asks of
the engine, the drive's top speed and the steering drive, and the limits they set — checked
against closed forms of straight driving, identities of the sides' powers, and the limits'
own margins, through every door."""

import dataclasses
import json
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from handling import load_vehicle, sweep
from handling.batch import batch_trim
from handling.cli import main
from handling.errors import VehicleError
from handling.limits import limits
from handling.trim import Trimmer
from handling.vehicle import Powertrain, vehicle_from_dict, vehicle_toml
from thesis_vehicles import powertrain_demand, thesis


def straight_demand(vehicle, speed):
    """Straight driving on level ground, written out: every contact at F_z = m g/(2n) (centred
    CG, equal springs; no pitch transfer in a steady state, the drag acting at the CG), the
    shear force ΣF_x = (f_r + k_r V) m g + ½ ρ A C_d V² shared in proportion to the loads, so
    each contact's flexible-pad slip s solves peak μ (1 − e^(−E s)) m g = ΣF_x (thesis 2.9), and
    the peripheral speed V_p = V/(1 − s) (s = (V_p − u)/V_p). Returns (ΣF_x, V_p)."""
    m, g = vehicle.hull.mass, vehicle.environment.gravity
    ground, hull = vehicle.ground, vehicle.hull
    force = m * g * (ground.rolling_resistance + ground.rolling_resistance_speed * speed) \
        + 0.5 * vehicle.environment.air_density * hull.frontal_area * hull.drag_coefficient * speed ** 2
    slip = -math.log(1 - force / (ground.peak[0] * ground.friction * m * g)) / ground.shape[0]
    return force, speed / (1 - slip)


def test_the_top_speed_is_where_the_engine_power_or_the_drive_speed_runs_out():
    """ASWV: η_t P_max = ΣF_x V_p (its engine limits); 8RWTV: V_p = the top peripheral speed."""
    aswv = load_vehicle("aswv")
    pt = aswv.powertrain
    closed = brentq(lambda v: np.prod(straight_demand(aswv, v)) - pt.transmission_efficiency * pt.max_power, 5, 40)
    point = limits(aswv, radii=[math.inf]).points[0]
    assert point.limited_by == "engine_power" and point.exact
    assert point.speed == pytest.approx(closed, rel=1e-6)
    assert point.engine_power == pytest.approx(pt.max_power, rel=1e-9)
    tracked = load_vehicle("8rwtv")
    closed = brentq(lambda v: straight_demand(tracked, v)[1] - tracked.powertrain.max_peripheral_speed, 5, 40)
    point = limits(tracked, radii=[math.inf]).points[0]
    assert point.limited_by == "sprocket_speed" and point.speed == pytest.approx(closed, rel=1e-6)
    assert point.inputs["track_speed_left"] == pytest.approx(tracked.powertrain.max_peripheral_speed, rel=1e-9)


def test_a_turn_just_within_the_engine_holds_and_just_beyond_fails_through_every_door(tmp_path, capsys):
    """The 8RWTV at 10 m/s: its tightest radius is where the engine power reaches P_max; 0.5 %
    wider is a steady state with a margin left, 0.5 % tighter fails with engine_power, the same in
    the single trim, the batch, a sweep row and the command's JSON."""
    point = limits("8rwtv", speeds=[10.0]).points[0]
    assert point.limited_by == "engine_power" and point.engine_power == pytest.approx(447e3, rel=1e-9)
    radii = [1.005 * point.radius, 0.995 * point.radius]
    single = [Trimmer("8rwtv").solve(radius=r, speed=10.0) for r in radii]
    assert single[0].success and 0 < single[0].outputs["engine_power_margin"] < 0.02
    assert single[1].reason == "engine_power" and "more power than the engine gives" in single[1].message
    batch = batch_trim("8rwtv", radius=radii, speed=[10.0])
    assert list(batch.reasons) == ["ok", "engine_power"] and batch.messages[1] == single[1].message
    sweep.run_sweep({"vehicle": "8rwtv", "points": {"radius": radii, "speed": [10.0]},
                     "outputs": ["steering_input", "engine_power"]}, tmp_path / "out", progress=False)
    rows = sweep.read_results(tmp_path / "out").to_pylist()
    assert [r["reason"] for r in rows] == ["ok", "engine_power"]
    assert rows[0]["engine_power"] == pytest.approx(single[0].outputs["engine_power"], rel=1e-9)
    assert main(["trim", "--vehicle", "8rwtv", "--radius", ",".join(map(repr, radii)), "--speed", "10", "--json"]) == 1
    records = json.loads(capsys.readouterr().out)
    assert [r["reason"] for r in records] == ["ok", "engine_power"]
    assert records[0]["engine_power"] == pytest.approx(single[0].outputs["engine_power"], rel=1e-9)


@pytest.mark.parametrize("name, radius, speed", [("8rwtv", 100.0, 7.0), ("6rwtv", 25.0, 5.0), ("aswv", 60.0, 8.0)])
def test_the_engine_power_is_what_the_sides_forces_and_speeds_ask(name, radius, speed):
    """The outputs against the relations written out in tests/thesis_vehicles.py from the
    contacts' forces and speeds; the trim is the thesis's own (a stateless part changes no state)."""
    rigid = load_vehicle(name).without_suspension()  # the thesis's load transfer, with the powertrain
    shipped, bare = Trimmer(rigid).solve(radius=radius, speed=speed), Trimmer(thesis(name)).solve(radius=radius, speed=speed)
    assert shipped.success and bare.success
    assert shipped.steering_input == pytest.approx(bare.steering_input, rel=1e-12)
    demand = powertrain_demand(load_vehicle(name), shipped.outputs)
    assert shipped.outputs["engine_power"] == pytest.approx(demand["engine_power"], rel=1e-12)
    if "steering_power" in demand:
        assert shipped.outputs["steering_drive_power"] == pytest.approx(demand["steering_power"], rel=1e-12, abs=1e-9)


def braked(name):
    vehicle = load_vehicle(name)
    drive = dataclasses.replace(vehicle.powertrain, steering_drive="braked", steering_efficiency=None)
    return dataclasses.replace(vehicle, name=f"{vehicle.name} braked", powertrain=drive)


def test_a_braked_steer_dissipates_the_inner_sides_power_and_wastes_what_regeneration_saves():
    """Clutch and brake: the brake dissipates the slower side's (negative) power, the engine gives
    the faster side's; regenerative: the slower side's power passes to the faster one, less the
    steering path's loss (Wong, ch. 7): P_e,braked − P_e,regen = (|P_L| − |P_steer|(1/η_s − 1))/η_t."""
    turn = dict(radius=30.0, speed=5.0)
    brake = Trimmer(braked("8rwtv")).solve(**turn).check().outputs
    regen = Trimmer("8rwtv").solve(**turn).check().outputs
    assert brake["power_left"] < 0 < brake["power_right"]
    assert brake["steering_drive_power"] == pytest.approx(-brake["power_left"], rel=1e-12)
    pt = load_vehicle("8rwtv").powertrain
    assert brake["engine_power"] == pytest.approx(brake["power_right"] / pt.transmission_efficiency, rel=1e-12)
    # the power balance: what the engine gives through the transmission, less the brake, drives both sides
    assert pt.transmission_efficiency * brake["engine_power"] - brake["steering_drive_power"] == pytest.approx(
        brake["power_left"] + brake["power_right"], rel=1e-12)
    steer = regen["steering_drive_power"]
    saved = (-regen["power_left"] - steer * (1 / pt.steering_efficiency - 1)) / pt.transmission_efficiency
    assert brake["engine_power"] - regen["engine_power"] == pytest.approx(saved, rel=1e-9)
    assert saved > 0.3 * brake["engine_power"]  # in a tight turn the brake wastes much of it


@pytest.mark.parametrize("name", ["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"])
def test_the_envelope_with_the_powertrain_lies_inside_the_ground_s(name):
    speeds = [1.0, 3.0, 7.0, 12.0]
    with_pt, ground = limits(name, speeds=speeds), limits(thesis(name), speeds=speeds)
    for a, b in zip(with_pt.points, ground.points):
        assert a.success and b.success
        assert abs(a.radius) >= abs(b.radius) * (1 - 1e-9), (a.message, b.message)
    for a, b in zip(limits(name, radii=[30.0, 100.0]).points, limits(thesis(name), radii=[30.0, 100.0]).points):
        assert a.speed <= b.speed * (1 + 1e-9)


def test_each_limit_of_the_powertrain_ends_the_envelope_at_its_value():
    """At the limit the margin is zero: the 6RWTV at 1 m/s turns as tight as its steering drive
    carries (P_steer = max_steering_power); the ASWV at 1 m/s as its steering lock allows."""
    point = limits("6rwtv", speeds=[1.0]).points[0]
    assert point.limited_by == "steering_drive"
    at = Trimmer("6rwtv").solve(radius=1.001 * point.radius, speed=1.0).check()
    assert at.outputs["steering_drive_power"] == pytest.approx(225e3, rel=5e-3)
    assert Trimmer("6rwtv").solve(radius=0.999 * point.radius, speed=1.0).reason == "steering_drive"
    lock = load_vehicle("aswv").axles.max_steer_angle
    point = limits("aswv", speeds=[1.0]).points[0]
    assert point.limited_by == "steer_lock"
    inside = Trimmer("aswv").solve(radius=1.002 * point.radius, speed=1.0).check()
    # 0.2 % wider: the inner wheel within 0.5 % of the lock (δ falls about as fast as the radius grows)
    assert lock * (1 - 5e-3) < max(abs(inside.outputs[f"delta_{c}"]) for c in ("1L", "1R")) < lock
    assert Trimmer("aswv").solve(radius=0.998 * point.radius, speed=1.0).reason == "steer_lock"


def test_with_a_sideslip_cap_no_limit_has_more_sideslip(capsys):
    """The 6RWTV's ground limit at low speed lies beyond 70° of sideslip (the thesis's model);
    capped at 10°, every limit has at most 10°, and those the cap ends have exactly 10°."""
    argv = ["limits", "--vehicle", "6rwtv", "--speed", "1,3,10,18", "--thesis", "--json"]
    assert main(argv) == 0
    free = json.loads(capsys.readouterr().out)["limits"]
    assert max(abs(math.degrees(p["sideslip"])) for p in free) > 60
    assert main([*argv, "--max-sideslip", "10"]) == 0
    capped = json.loads(capsys.readouterr().out)["limits"]
    assert all(abs(math.degrees(p["sideslip"])) <= 10 + 1e-9 for p in capped)
    ended = [p for p in capped if p["limited_by"] == "max_sideslip"]
    assert ended and all(abs(math.degrees(p["sideslip"])) == pytest.approx(10, rel=1e-9) for p in ended)
    assert main([*argv, "--max-yaw-rate", "20"]) == 0
    capped = json.loads(capsys.readouterr().out)["limits"]
    assert all(math.degrees(p["max_yaw_rate"]) <= 20 + 1e-9 for p in capped)


def test_a_vehicle_without_a_powertrain_says_so_and_keeps_the_thesis_s_answers(capsys):
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "15", "--speed", "10", "--thesis"]) == 0
    out = capsys.readouterr().out
    assert "no powertrain" in out and "not checked" in out
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "15", "--speed", "10"]) == 1
    captured = capsys.readouterr()
    assert "engine" in captured.out and "more power than the engine gives" in captured.err


@pytest.mark.parametrize("table, key, needle", [
    ({"max_power": -1.0, "transmission_efficiency": 0.8, "max_peripheral_speed": 18.0, "driveline_inertia": 3e3, "speed_response_time": 0.5}, "powertrain.max_power", "> 0"),
    ({"max_power": 4e5, "transmission_efficiency": 1.5, "max_peripheral_speed": 18.0, "driveline_inertia": 3e3, "speed_response_time": 0.5},
     "powertrain.transmission_efficiency", "efficiency"),
    ({"max_power": 4e5, "transmission_efficiency": 0.8, "driveline_inertia": 3e3, "speed_response_time": 0.5},
     "powertrain.max_peripheral_speed", "missing"),
    ({"max_power": 4e5, "transmission_efficiency": 0.8, "max_peripheral_speed": 18.0, "driveline_inertia": 3e3, "speed_response_time": 0.5}, "powertrain.steering_drive",
     "steering_drive"),
    ({"max_power": 4e5, "transmission_efficiency": 0.8, "max_peripheral_speed": 18.0, "driveline_inertia": 3e3, "speed_response_time": 0.5, "steering_drive": "hydraulic",
      "max_steering_power": 1e5, "steering_response_time": 0.1}, "powertrain.steering_drive", "regenerative"),
    ({"max_power": 4e5, "transmission_efficiency": 0.8, "max_peripheral_speed": 18.0, "driveline_inertia": 3e3, "speed_response_time": 0.5, "steering_drive": "regenerative",
      "max_steering_power": 1e5, "steering_response_time": 0.1}, "powertrain.steering_efficiency", "missing"),
    ({"max_power": 4e5, "transmission_efficiency": 0.8, "max_peripheral_speed": 18.0, "driveline_inertia": 3e3, "speed_response_time": 0.5, "gears": 6},
     "powertrain.gears", "unknown key"),
])
def test_a_bad_powertrain_names_its_key(table, key, needle):
    data = load_vehicle("8rwtv").to_dict()
    data["powertrain"] = table
    with pytest.raises(VehicleError) as info:
        vehicle_from_dict(data)
    assert info.value.key == key and needle in str(info.value)


def test_a_wheeled_vehicle_s_powertrain_and_lock_load_round_trip_and_refuse_a_steering_drive():
    aswv = load_vehicle("aswv")
    assert aswv.powertrain == Powertrain(340e3, 0.85, 29.2, 3000.0, 0.5) and aswv.axles.max_steer_angle == pytest.approx(0.611)
    assert vehicle_from_dict(aswv.to_dict()) == aswv
    assert "[powertrain]" in vehicle_toml(aswv) and "max_steer_angle" in vehicle_toml(aswv)
    data = aswv.to_dict()
    data["powertrain"] = dict(data["powertrain"], steering_drive="braked", max_steering_power=1e5,
                              steering_response_time=0.1)
    with pytest.raises(VehicleError) as info:
        vehicle_from_dict(data)
    assert info.value.key == "powertrain.steering_drive"
    data = load_vehicle("8rwtv").to_dict()
    data["axles"]["max_steer_angle"] = 0.6
    with pytest.raises(VehicleError) as info:
        vehicle_from_dict(data)
    assert info.value.key == "axles.max_steer_angle"
    bare = aswv.without_powertrain()
    assert bare.powertrain is None and bare.axles.max_steer_angle is None and bare.structure != aswv.structure


# ------------------------------------------------------------------ straight-line performance
def test_the_tractive_effort_limits_and_the_gradeability_against_their_closed_forms():
    """8RWTV, flexible pad on every road wheel, straight: ΣF_x = peak μ W (1 − e^(−E s)) with the
    slip s = (V_p − V)/V_p the same on every contact (thesis 2.9). The adhesion limit is that at
    the search's largest slip; the engine limit F solves F V/(1 − s(F)) = η_t P_max; on a grade θ
    the steepest steady state has F = W sin θ + W cos θ (f_r + k_r V) + ½ρ A C_d V² with
    s(F) = −ln(1 − F/(peak μ W cos θ))/E (the loads sum to W cos θ), to the bisection's 1e-4 rad."""
    from handling.limits.performance import SLIPS, performance

    vehicle = load_vehicle("8rwtv")
    pt, ground, hull = vehicle.powertrain, vehicle.ground, vehicle.hull
    weight, grip = vehicle.weight, ground.peak[0] * ground.friction
    speeds = [3.0, 10.0]
    result = performance(vehicle, speeds)
    assert result.success and result.adhesion_effort == pytest.approx(
        grip * weight * (1 - math.exp(-ground.shape[0] * SLIPS[-1])), rel=1e-9)
    for k, speed in enumerate(speeds):
        def slip(force, cos=1.0):
            return -math.log(1 - force / (grip * weight * cos)) / ground.shape[0]

        engine = brentq(lambda f: f * speed / (1 - slip(f)) - pt.transmission_efficiency * pt.max_power,
                        1.0, 0.999 * grip * weight)
        # to the model's smoothing of |V_p| (ε = 0.01 m/s: ε²/2V_p² = 6e-6 at 3 m/s) and of the slip
        assert result.engine_effort[k] == pytest.approx(engine, rel=1e-5)
        drag = 0.5 * vehicle.environment.air_density * hull.frontal_area * hull.drag_coefficient * speed ** 2

        def power_left(theta):
            force = weight * (math.sin(theta) + math.cos(theta) * (ground.rolling_resistance
                                                                   + ground.rolling_resistance_speed * speed)) + drag
            if force >= grip * weight * math.cos(theta):
                return -pt.max_power  # beyond the ground's adhesion: no power suffices
            return pt.transmission_efficiency * pt.max_power - force * speed / (1 - slip(force, math.cos(theta)))

        steepest = brentq(power_left, 0.0, 0.7)
        assert result.grade_limited_by[k] == "engine_power"
        assert steepest - 1e-4 <= result.gradeability[k] <= steepest + 1e-9


def test_the_performance_command_writes_json_csv_and_a_figure(tmp_path, capsys):
    assert main(["performance", "--vehicle", "aswv", "--speed", "2,8", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["speed"] for r in rows] == [2.0, 8.0] and all(r["available_effort"] > 0 for r in rows)
    assert main(["performance", "--vehicle", "6rwtv", "--speed", "2,8", "--csv", str(tmp_path / "p.csv"),
                 "--plot", str(tmp_path / "p.png")]) == 0
    header = (tmp_path / "p.csv").read_text().splitlines()[0]
    assert header.startswith("vehicle,speed_m_s,adhesion_effort_N,engine_effort_N") and (tmp_path / "p.png").stat().st_size > 10_000
    capsys.readouterr()
    assert main(["performance", "--vehicle", "8rwtv", "--speed", "5", "--thesis"]) == 0
    assert "no powertrain" in capsys.readouterr().out
    assert main(["performance", "--vehicle", "8rwtv", "--speed", "0"]) == 2
    assert "speeds > 0" in capsys.readouterr().err


# ------------------------------------------------------------------ the drive in transients
def test_the_drive_speeds_follow_their_commands_with_the_governors_time_constants():
    """While the power allows, the mean of the sides' speeds follows its command with τ and their
    difference with τ_s: V(t) = V_end + (V_0 − V_end) e^(−t/τ) (the governors' first-order lags;
    independent of the ground, since the drive force is the ground's plus m_d times the rate)."""
    from handling.simulate import Simulator, Step

    vehicle = load_vehicle("8rwtv")
    sim = Simulator(vehicle)
    start = sim.trim(radius=math.inf, speed=5.0)
    v0 = start.inputs["track_speed_left"]
    inputs = {"track_speed_left": Step(v0, v0 + 0.5, 1.0), "track_speed_right": Step(v0, v0 + 0.9, 1.0)}
    run = sim.run(inputs, 3.0, start).check()
    tau, tau_s = vehicle.powertrain.speed_response_time, vehicle.powertrain.steering_response_time
    assert np.min(run.outputs["drive_power_fraction"]) == 1.0
    after = run.t > 1.0
    t = run.t[after] - 1.0
    mean = 0.5 * (run.states["peripheral_speed_left"] + run.states["peripheral_speed_right"])[after]
    difference = (run.states["peripheral_speed_right"] - run.states["peripheral_speed_left"])[after]
    assert mean == pytest.approx(v0 + 0.7 * (1 - np.exp(-t / tau)), abs=1e-6)
    assert difference == pytest.approx(0.4 * (1 - np.exp(-t / tau_s)), abs=1e-6)


@pytest.mark.parametrize("name, limit", [("aswv", "engine_power"), ("8rwtv", "sprocket_speed")])
def test_a_straight_run_at_full_power_settles_at_the_top_speed(name, limit):
    """Commanded beyond the top speed, the drive runs at full power (ASWV: η_t P_max = ΣF_x V_p,
    the closed form of straight driving) or at its top peripheral speed (8RWTV) and the vehicle
    settles at the top speed of the steady states."""
    from handling.simulate import Constant, Simulator

    vehicle = load_vehicle(name)
    sim = Simulator(vehicle)
    pt = vehicle.powertrain
    if limit == "engine_power":
        top = brentq(lambda v: np.prod(straight_demand(vehicle, v)) - pt.transmission_efficiency * pt.max_power, 5, 40)
    else:
        top = brentq(lambda v: straight_demand(vehicle, v)[1] - pt.max_peripheral_speed, 5, 40)
    start = sim.trim(radius=math.inf, speed=top - 0.5)
    inputs = {n: Constant(30.0 if n == "wheel_speed" else 25.0) for n in sim.model.input_names}
    if name == "aswv":
        inputs = {"steer_angle": Constant(0.0), "wheel_speed": Constant(30.0)}
    run = sim.run(inputs, 240.0, start).check()
    assert run.final("speed") == pytest.approx(top, rel=1e-4)
    if limit == "engine_power":
        assert run.outputs["drive_power_fraction"][-1] < 0.99
        assert run.outputs["engine_power"][-1] == pytest.approx(pt.max_power, rel=1e-4)
    else:
        assert run.final(sim.model.state_names[-1]) == pytest.approx(pt.max_peripheral_speed, rel=1e-9)


def test_from_rest_the_engine_power_limits_the_acceleration():
    """From rest to 10 m/s the governors ask for more than the engine gives: the drive is
    limited (λ < 1) while the power the ground takes stays within the engine's — with forces that
    follow the slips at once; with the tracks' shear building up over their relaxation lengths the
    ground's force lags the drive's speed, and the ground takes more than the engine only while the
    driveline slows (its inertia giving back its energy) — and the vehicle still gets there."""
    from handling.simulate import Constant, simulate

    pt = load_vehicle("8rwtv").powertrain
    inputs = {"track_speed_left": Constant(10.0), "track_speed_right": Constant(10.0)}
    run = simulate(load_vehicle("8rwtv").with_parts(lag=False), inputs, 60.0).check()
    assert np.min(run.outputs["drive_power_fraction"]) < 0.9
    assert np.max(run.outputs["engine_power"]) <= pt.max_power * (1 + 1e-6)
    assert run.final("speed") == pytest.approx(10.0, rel=0.02)
    lagged = simulate("8rwtv", inputs, 60.0).check()
    assert np.min(lagged.outputs["drive_power_fraction"]) < 0.9
    drive = lagged.states["peripheral_speed_left"] + lagged.states["peripheral_speed_right"]
    slowing = np.gradient(drive, lagged.t) < 0  # central differences of the 0.01 s samples
    over = lagged.outputs["engine_power"] > pt.max_power * (1 + 1e-3)  # the excess beyond what they resolve
    assert over.any() and np.all(slowing[over])  # comes from the driveline's kinetic energy
    assert lagged.final("speed") == pytest.approx(10.0, rel=0.02)
    plain = simulate(thesis("8rwtv"), {"track_speed_left": Constant(10.0), "track_speed_right": Constant(10.0)},
                     60.0).check()
    at = int(np.searchsorted(run.t, 5.0))
    assert run.outputs["speed"][at] < plain.outputs["speed"][at]  # the thesis's model accelerates without an engine


def test_a_course_says_how_long_the_powertrain_limited_the_drive():
    from handling.simulate import courses
    from handling.simulate.closed_loop import follow

    course = courses.iso3888_1(load_vehicle("8rwtv").hull.overall_width)
    shipped = follow("8rwtv", course, 8.0).metrics
    assert shipped["passed"] and shipped["powertrain_limited"] == 0.0  # 8 m/s asks less than the engine gives
    assert follow(thesis("8rwtv"), course, 8.0).metrics["powertrain_limited"] is None


def test_the_top_speed_on_a_grade_is_where_the_gradeability_reaches_that_grade(capsys):
    """Two ways to one answer: the steepest grade at 10 m/s (bisection on trims) and the top speed
    on that grade (continuation in speed) — to the bisection's 1e-4 rad, about 0.01 m/s here."""
    from handling.limits.performance import performance

    grade = performance("8rwtv", [10.0]).gradeability[0]
    assert main(["limits", "--vehicle", "8rwtv", "--radius", "inf", "--grade", repr(math.degrees(grade)),
                 "--json"]) == 0
    top = json.loads(capsys.readouterr().out)["limits"][0]
    assert top["limited_by"] == "engine_power" and top["max_speed"] == pytest.approx(10.0, abs=0.02)
    assert main(["limits", "--vehicle", "8rwtv", "--radius", "inf", "--grade", "50"]) == 2
    assert "|grade| < 45" in capsys.readouterr().err
    assert main(["stability", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7"]) == 0
    assert "Powertrain: engine" in capsys.readouterr().out
    assert main(["stability", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--thesis"]) == 0
    assert "Powertrain: none" in capsys.readouterr().out


def test_performance_on_a_soil_the_vehicle_sinks_into_says_so(capsys):
    assert main(["performance", "--vehicle", "8rwtv", "--terrain", "snow", "--speed", "2"]) == 1
    captured = capsys.readouterr()
    assert "immobilised" in captured.err and "Traceback" not in captured.err
    assert main(["limits", "--vehicle", "8rwtv", "--speed", "5", "--max-sideslip", "100"]) == 2
    assert "degrees, below 90" in capsys.readouterr().err
