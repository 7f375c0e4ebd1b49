"""Steady-state trims: equilibrium, the linear n-axle limit, symmetry, failures."""

import dataclasses
import math

import numpy as np
import pytest

from handling import SpecificationError, TrimError, load_vehicle
from handling.trim import Trimmer, trim
from thesis_vehicles import thesis

from conftest import SHIPPED, free_rolling_stiffness


@pytest.fixture(scope="module")
def trimmers():
    return {name: Trimmer(name) for name in SHIPPED}


def scaled_equilibrium(model, result):
    xdot = np.array(model.f(result.x, result.u, model.p)).ravel()
    veh = model.vehicle
    weight = veh.hull.mass * veh.environment.gravity
    return max(abs(veh.hull.mass * xdot[0]) / weight, abs(veh.hull.mass * xdot[1]) / weight,
               abs(veh.hull.yaw_inertia * xdot[2]) / (weight * veh.axles.span))


@pytest.mark.parametrize("name", SHIPPED)
def test_every_trim_of_the_thesis_matrix_is_an_equilibrium(trimmers, name):
    trimmer = trimmers[name]
    results = trimmer.sweep(radius=[15.0, 100.0, 1000.0], speed=[3.0, 7.0, 10.0], progress=False)
    assert len(results) == 9
    solved = [r for r in results if r.success]
    # only the tightest turn can fail: the locked-drive ASWV cannot hold 15 m at 7 and 10 m/s
    # (docs/decisions.md D7) nor, with its 35° lock, at 3 m/s; the skid steerers' engines do not
    # give the power of 15 m at 10 m/s
    assert all(r.spec["radius"] == 15.0 for r in results if not r.success) and len(solved) >= 6
    for result in solved:
        assert scaled_equilibrium(trimmer.model, result) < 1e-9
        assert result.residual < 1e-9
        assert result.outputs["radius"] == pytest.approx(result.spec["radius"], rel=1e-9)
        assert result.outputs["speed"] == pytest.approx(result.spec["speed"], rel=1e-9)
    for result in results:
        if not result.success:
            assert result.state is None and result.inputs is None and result.outputs is None
            with pytest.raises(TrimError):
                _ = result.steering_input


def linear_reference(vehicle, radius, speed):
    """Steering input of the linear n-axle model (docs/design.md §6), linearised about straight
    driving at the drive slip s0 that overcomes the rolling resistance and drag.

    Per contact the flexible pad gives, at longitudinal slip s0 and zero lateral slip,
    the lateral (secant) stiffness k_y = peak mu Fz (1 - exp(-E s0))/s0 and the longitudinal
    (tangent) stiffness k_x = peak mu Fz E exp(-E s0). Slips: s_y = v_c (1 - s0)/u,
    s_R - s_L = (1 - s0)(dV/Vp - r t/u) (skid) or -(1 - s0) r t/u (one wheel speed).
    """
    n = vehicle.axle_count
    m = vehicle.hull.mass
    t, x = vehicle.hull.track_width, np.array(vehicle.axles.positions)
    mu, peak, shape = vehicle.ground.friction, vehicle.ground.peak[0], vehicle.ground.shape[0]
    s0, fz, k_y, k_x = free_rolling_stiffness(vehicle, speed)
    C, S, Q = 2 * n * k_y, 2 * k_y * x.sum(), 2 * k_y * (x ** 2).sum()
    Kx = n * k_x                                               # one side
    kappa = 1.0 / radius
    u = speed                                                  # |beta| < 1e-3 here
    r = u * kappa
    if vehicle.steering == "skid":
        v = -r * (m * u ** 2 + S * (1 - s0)) / (C * (1 - s0))
        # yaw: -(1-s0)/u (S v + Q r) + Kx (1-s0)(dV/Vp - r t/u) t/2 = 0 ; sigma = dV/Vp
        return r * t / u + 2 * (S * v + Q * r) / (u * Kx * t)
    # Ackermann, axle 1 steered, one peripheral speed for every wheel (locked drive)
    Fx0 = 2 * peak * mu * fz * (1 - math.exp(-shape * s0))   # straight-driving traction of axle 1
    P, Rk = 2 * k_y, 2 * k_y * x[0]
    a = (1 - s0)
    matrix = np.array([[a * P + Fx0, -a * C / u], [a * Rk + x[0] * Fx0, -a * S / u]])
    rhs = np.array([m * u * r + a * S * r / u, a * Q * r / u + Kx * a * r * t ** 2 / (2 * u)])
    delta, _ = np.linalg.solve(matrix, rhs)
    return delta


@pytest.mark.parametrize("name", SHIPPED)
def test_linear_regime_matches_the_linear_n_axle_model(trimmers, name):
    trimmer = trimmers[name]
    for radius, speed in ((2000.0, 1.0), (5000.0, 2.0)):
        result = trimmer.solve(radius=radius, speed=speed).check()
        expected = linear_reference(trimmer.vehicle, radius, speed)
        assert result.steering_input == pytest.approx(expected, rel=0.01)
    if trimmer.vehicle.steering == "ackermann":
        # the yaw damping of the locked drive (Q_eff) is essential: the published form (Q, not
        # Q_eff) gives delta = L_eq / R = span / R for three equal axles, 42 % less
        published = trimmer.vehicle.axles.span / 5000.0
        assert result.steering_input > 1.3 * published


@pytest.mark.parametrize("name", SHIPPED)
def test_right_turn_is_the_exact_mirror_of_the_left(trimmers, name):
    trimmer = trimmers[name]
    left = trimmer.solve(radius=50.0, speed=6.0).check()
    right = trimmer.solve(radius=-50.0, speed=6.0).check()
    assert right.steering_input == pytest.approx(-left.steering_input, rel=1e-9)
    assert right.state["v"] == pytest.approx(-left.state["v"], rel=1e-9)
    assert right.state["r"] == pytest.approx(-left.state["r"], rel=1e-12)
    names = trimmer.model.input_names
    if trimmer.vehicle.steering == "skid":
        assert right.inputs[names[0]] == pytest.approx(left.inputs[names[1]], rel=1e-9)
    for c in trimmer.model.contact_names:
        mirror = c[:-1] + ("R" if c[-1] == "L" else "L")
        assert right.outputs[f"Fz_{c}"] == pytest.approx(left.outputs[f"Fz_{mirror}"], rel=1e-9)
        assert right.outputs[f"Fy_{c}"] == pytest.approx(-left.outputs[f"Fy_{mirror}"], rel=1e-12, abs=1e-9)


def test_sswv_equals_6rwtv_and_more_road_wheels_need_less_input(trimmers):
    """The thesis's SSWV and 6RWTV are the same equations (three axles of the same loads and law);
    with the 6RWTV's suspension in roll (and its wheel-centre height) the SSWV is the 6RWTV again."""
    a = Trimmer(thesis("sswv")).solve(radius=100.0, speed=7.0).check()
    b = Trimmer(thesis("6rwtv")).solve(radius=100.0, speed=7.0).check()
    tracked = load_vehicle("6rwtv")
    # the unsprung masses at the same height (the rolling radius: the wheels' and the sprockets' differ)
    rolling = [Trimmer(dataclasses.replace(thesis(name), suspension=tracked.suspension, axles=dataclasses.replace(
        thesis(name).axles, rolling_radius=tracked.axles.rolling_radius))).solve(radius=100.0, speed=7.0).check()
        for name in ("sswv", "6rwtv")]
    assert rolling[0].steering_input == rolling[1].steering_input
    assert rolling[0].outputs["roll_angle"] == rolling[1].outputs["roll_angle"] > 0
    assert a.steering_input == b.steering_input and a.inputs["wheel_speed_left"] == b.inputs["track_speed_left"]
    sigma = {n: trimmers[n].solve(radius=100.0, speed=7.0).check().steering_input for n in ("6rwtv", "8rwtv", "10rwtv")}
    assert sigma["10rwtv"] < sigma["8rwtv"] < sigma["6rwtv"]


def test_turn_beyond_the_friction_limit_fails_clearly():
    result = trim("8rwtv", radius=10.0, speed=15.0)
    assert not result.success and result.state is None
    assert "22.50 m/s^2" in result.message and "7.38 m/s^2" in result.message
    with pytest.raises(TrimError, match="lateral acceleration"):
        result.check()


def test_turn_just_past_what_the_ground_gives_names_saturated_contacts():
    result = trim(thesis("8rwtv"), radius=15.0, speed=10.5)       # asks 7.35 < 7.38 but needs traction too
    assert not result.success
    assert "friction" in result.message and "%" in result.message
    closest = result.closest
    assert closest is not None and closest.success and closest.radius > 15.0


def test_a_failed_trim_s_json_holds_its_nearest_steady_state(capsys):
    """The command's JSON and TrimResult.to_dict carry the failure's ``closest`` as the Python result
    has it (its spec, inputs, state — another operating point); ``null`` on success."""
    import json

    from handling.cli import main

    result = trim(thesis("8rwtv"), radius=15.0, speed=10.5)
    assert main(["trim", "--vehicle", "8rwtv", "--thesis", "--radius", "15", "--speed", "10.5", "--json"]) == 1
    data = json.loads(capsys.readouterr().out)
    assert not data["success"] and data["closest"]["success"]
    assert data["closest"]["steering_input"] == pytest.approx(result.closest.steering_input, rel=1e-12)
    assert data["closest"]["inputs"] == pytest.approx(result.closest.inputs, rel=1e-12)
    assert data["closest"] == result.to_dict()["closest"] and "outputs" not in data["closest"]
    assert trim(thesis("8rwtv"), radius=100.0, speed=7.0).to_dict()["closest"] is None


def test_point_turn_trim():
    result = trim(thesis("6rwtv"), track_speed_left=-7.0, track_speed_right=7.0).check()
    assert abs(result.state["u"]) < 1e-9 and abs(result.state["v"]) < 1e-9
    assert 0 < result.yaw_rate < 14.0 / 2.72
    loads = [result.outputs[f"Fz_{c}"] for c in ("1L", "1R", "2L", "2R", "3L", "3R")]
    assert max(loads) - min(loads) < 1e-6


def test_other_specifications_reproduce_the_constant_radius_trim(trimmers):
    trimmer = trimmers["8rwtv"]
    base = trimmer.solve(radius=60.0, speed=6.0).check()
    by_inputs = trimmer.solve(track_speed_left=base.inputs["track_speed_left"],
                              track_speed_right=base.inputs["track_speed_right"]).check()
    by_sigma = trimmer.solve(steering_input=base.steering_input, mean_speed_input=base.outputs["mean_speed_input"]).check()
    by_accel = trimmer.solve(lateral_acceleration=base.lateral_acceleration, speed=6.0).check()
    by_yaw = trimmer.solve(yaw_rate=base.yaw_rate, radius=60.0).check()
    for other in (by_inputs, by_sigma, by_accel, by_yaw):
        assert other.radius == pytest.approx(60.0, rel=1e-12)
        assert other.speed == pytest.approx(6.0, rel=1e-12)
    aswv = trimmers["aswv"]
    base = aswv.solve(radius=80.0, speed=5.0).check()
    again = aswv.solve(steer_angle=base.inputs["steer_angle"], wheel_speed=base.inputs["wheel_speed"]).check()
    assert again.radius == pytest.approx(80.0, rel=1e-12)


@pytest.mark.parametrize("spec,match", [
    ({"radius": 100.0}, "exactly two"),
    ({"radius": 100.0, "speed": 7.0, "yaw_rate": 0.1}, "exactly two"),
    ({"radius": 100.0, "curvature": 0.01}, "twice"),
    ({"radius": 0.0, "speed": 3.0}, "point turn"),
    ({"speed": -2.0, "radius": 50.0}, "speed must be > 0"),
    ({"radius": 100.0, "velocity": 7.0}, "unknown trim quantity"),
    ({"radius": "far", "speed": 7.0}, "must be a number"),
    ({"radius": 1e-310, "speed": 3.0}, "too small: its curvature 1/R is not a finite number"),
])
def test_bad_specifications_name_what_to_fix(spec, match):
    with pytest.raises(SpecificationError, match=match):
        trim("8rwtv", **spec)


def test_sweep_reports_failures_and_keeps_the_rest(trimmers):
    results = trimmers["8rwtv"].sweep(radius=[15.0], speed=[3.0, 7.0, 11.0, 4.0], progress=False)
    assert [r.success for r in results] == [True, True, False, True]
    assert results[2].message.startswith("no steady state")
    assert results[3].speed == pytest.approx(4.0)


def test_result_to_dict_has_the_documented_keys(trimmers):
    data = trimmers["10rwtv"].solve(radius=100.0, speed=7.0).check().to_dict()
    for key in ("vehicle", "radius", "speed", "steering_input", "yaw_rate", "sideslip", "lateral_acceleration",
                "inputs", "wheels", "residual", "success"):
        assert key in data
    assert len(data["wheels"]) == 10
    assert set(data["wheels"][0]) >= {"axle", "side", "normal_force", "longitudinal_force", "lateral_force",
                                      "slip", "slip_angle"}
    assert math.isclose(sum(w["normal_force"] for w in data["wheels"]), 30000 * 9.81, rel_tol=1e-12)


def test_a_warm_start_at_a_specified_speed_is_kept_by_the_batched_pass():
    """A march from 1 to 1.5 m/s on 15 m: the speed is specified, so the batched pass keeps the root
    Newton finds from the previous trim (the speed trust region applies only where the
    specification leaves the speed free) — the same root the trim finds from its own guess."""
    trimmer = Trimmer("8rwtv")
    start = trimmer.solve(radius=15.0, speed=1.0)
    guess = np.concatenate([start.x[:3], start.u])
    warm = trimmer.run(trimmer.specification({"radius": 15.0, "speed": 1.5}), guess, robust=False)
    assert warm.success[0] and warm.solved_by[0] == "batch"
    cold = trimmer.solve(radius=15.0, speed=1.5)
    assert np.allclose(warm.w[:, 0], np.concatenate([cold.x[:3], cold.u]), rtol=1e-9, atol=1e-12)


def test_a_turn_just_past_the_tightest_one_is_not_followed_100_percent_of_the_way():
    """Just beyond the ASWV's fold on 15 m (4.6147 m/s) the continuation stops at 99.9x % of the way:
    the message rounds that share down, never to a "100%" that contradicts its failure."""
    result = Trimmer(thesis("aswv")).solve(radius=15.0, speed=4.62)
    assert not result.success
    assert "only 99.9% of the way" in result.message and "100%" not in result.message.split("contacts")[0]


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_one_point_gets_one_reason_however_it_is_asked(name):
    """Issue 28: (R = 20 m, r = 360 deg/s) said 'none even for straight driving at this speed input'
    (no speed input was given) where (R = 20 m, V = r R) said friction_limit; 1e-6 m/s said 'check
    the vehicle parameters' where the solver had converged (on a state at rest's rounding level)."""
    trimmer = Trimmer(name)
    yaw_rate = 2 * math.pi
    by_yaw_rate = trimmer.solve(radius=20.0, yaw_rate=yaw_rate)
    by_speed = trimmer.solve(radius=20.0, speed=20.0 * yaw_rate)
    assert by_yaw_rate.reason == by_speed.reason == "friction_limit"
    assert "yaw rate" in by_yaw_rate.message and "speed input" not in by_yaw_rate.message
    slow = [trimmer.solve(radius=100.0, speed=1e-6), trimmer.solve(radius=100.0, yaw_rate=1e-8),
            trimmer.solve(curvature=0.01, lateral_acceleration=1e-14)]
    for result in slow:
        assert result.reason == "at_rest", result.message
        assert "rounding level" in result.message and "check the vehicle" not in result.message
    assert "speed asked for" in slow[0].message and "imply" in slow[1].message
    assert trimmer.solve(radius=100.0, speed=1e-4).success  # slow, but told from rest


def test_straight_driving_that_has_no_steady_state_is_said_in_the_quantities_given():
    """On a 40 deg climb the 8RWTV (mu about 0.75) cannot drive straight: the message names the
    speed given, or the speed the radius and yaw rate imply, and never a speed input not given."""
    import dataclasses

    from handling import load_vehicle

    vehicle = load_vehicle("8rwtv")
    trimmer = Trimmer(dataclasses.replace(vehicle, environment=dataclasses.replace(vehicle.environment,
                                                                                   grade=math.radians(40.0))))
    given = trimmer.solve(radius=100.0, speed=5.0)
    implied = trimmer.solve(radius=100.0, yaw_rate=0.05)
    assert given.reason == implied.reason == "no_steady_state"
    assert "straight driving at 5 m/s" in given.message and "speed input" not in given.message
    assert "at 5 m/s (the speed the turn asked for implies)" in implied.message
    assert "speed input" not in implied.message


def test_trim_keeps_its_engine_between_calls_and_forgets_it_with_the_caches():
    """A loop of trim() calls builds the vehicle's engine once (handling.trim.trimmer._ENGINES);
    handling.clear_caches() empties it; the answers are the same either way."""
    import sys

    import handling

    front = sys.modules["handling.trim.trimmer"]  # (handling.trim.trimmer is also the function's name)

    handling.clear_caches()
    assert not front._ENGINES
    first = trim("8rwtv", radius=100.0, speed=7.0)
    engines = dict(front._ENGINES)
    again = trim("8rwtv", radius=100.0, speed=7.0)
    assert len(engines) == 1 and dict(front._ENGINES) == engines  # the same engine, not a second
    assert again.inputs == first.inputs and again.message == first.message
    handling.clear_caches()
    assert not front._ENGINES
    assert trim("8rwtv", radius=100.0, speed=7.0).inputs == first.inputs
