"""The contacts' relaxation (handling.model.relaxation, ``axles.relaxation_length``): trims unchanged
through every door, the lag's rows of the exact Jacobian, a step steer whose lateral acceleration
builds up instead of jumping (and honest step metrics without it), and the frequency response's
high-frequency roll-off."""

import dataclasses
import json
import math

import numpy as np
import pytest

from handling import ModelOptions, VehicleModel, load_vehicle
from handling.batch import batch_trim
from handling.cli import main
from handling.errors import VehicleError
from handling.model.linearise import linearise
from handling.simulate import step_steer
from handling.stability.frequency import frequency_response
from handling.trim import Trimmer
from handling.vehicle import vehicle_from_dict
from test_track_relaxation import saturated


def lagged(name, length=None):
    """The shipped vehicle without its powertrain, with its relaxation length (or ``length``)."""
    vehicle = load_vehicle(name).without_powertrain()
    return vehicle if length is None else dataclasses.replace(
        vehicle, axles=dataclasses.replace(vehicle.axles, relaxation_length=length))


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_trims_are_the_same_with_and_without_the_lag(name):
    """In a steady state the relaxed slips are the kinematic ones: the single trim and the batch
    give the same inputs and outputs to rounding, with the lag's states at the kinematic slips."""
    with_lag, without = lagged(name), lagged(name).with_parts(lag=False)
    assert with_lag.axles.relaxation_length is not None
    one, two = (Trimmer(v).solve(radius=60.0, speed=10.0).check() for v in (with_lag, without))
    assert one.steering_input == pytest.approx(two.steering_input, rel=1e-13)
    for contact in ("1L", "1R", "2R"):
        assert one.outputs[f"lateral_slip_{contact}"] == pytest.approx(one.outputs[f"sy_{contact}"], rel=1e-13)
        assert one.outputs[f"Fy_{contact}"] == pytest.approx(two.outputs[f"Fy_{contact}"], rel=1e-11)
    batch = batch_trim(with_lag, radius=[60.0], speed=[10.0])
    assert batch.steering_input[0] == pytest.approx(one.steering_input, rel=1e-13)


def test_the_lag_rows_of_the_jacobian_are_minus_the_transport_speed_over_the_length():
    """∂ṡ'_k/∂s'_k = −|V_p,k|_ε/σ_i exactly (the speed at which the tyre's elements pass through the
    contact: the wheel's r ω, not the hub's u_w — they differ by the drive's slip), nothing between
    the contacts (each lags on its own)."""
    vehicle = lagged("aswv", (0.6, 0.8, 0.8))
    model = VehicleModel(vehicle)
    trim = Trimmer(vehicle).solve(radius=60.0, speed=10.0).check()
    lin = linearise(model, trim.x, trim.u)
    rows = [lin.state_names.index(f"lateral_slip_{c}") for c in model.contact_names]
    out = trim.outputs
    for k, (row, contact) in enumerate(zip(rows, model.contact_names)):
        axle = int(contact[0])
        u_c = out["speed"] * math.cos(out["sideslip"]) - trim.state["r"] * (1.36 if contact.endswith("L") else -1.36)
        u_w = u_c * math.cos(out[f"delta_{contact}"]) + (out["speed"] * math.sin(out["sideslip"]) + trim.state["r"]
                                                         * vehicle.axles.positions[axle - 1]) * math.sin(out[f"delta_{contact}"])
        passing = math.hypot(out[f"Vp_{contact}"], ModelOptions().speed_scale)  # the graph's smoothed |V_p|
        length = saturated((0.6, 0.8, 0.8)[axle - 1], vehicle, trim, contact)  # shorter as the slip saturates
        assert length < (0.6, 0.8, 0.8)[axle - 1] * (1 - 1e-3)
        assert lin.A[row, row] == pytest.approx(-passing / length, rel=1e-12)
        slip = out[f"sx_{contact}"]
        assert 1e-5 < abs(slip) < 0.05 and abs(abs(u_w) - passing) > 1e-6 * passing  # V_p is not u_w here
        assert all(lin.A[row, other] == 0.0 for other in rows if other != row)


def test_a_step_steer_builds_the_lateral_acceleration_over_the_relaxation_length(capsys):
    """ASWV, 2° at 10 m/s: with 0.7 m the lateral acceleration rises (rise time positive, about the
    front tyres' σ/V = 0.07 s); without a relaxation length it jumps with the input and the time
    metrics are null with the reason, in the result and in the command's JSON."""
    lag = step_steer(lagged("aswv"), speed=10.0, step=math.radians(2.0), duration=6.0)
    metrics = lag.metrics["lateral_acceleration"]
    assert 0.02 < metrics["rise_time"] < 0.2 and metrics["response_time"] > 0 and not metrics["reasons"]
    instant = step_steer(lagged("aswv").as_thesis(), speed=10.0, step=math.radians(2.0), duration=6.0)
    metrics = instant.metrics["lateral_acceleration"]
    assert math.isnan(metrics["rise_time"]) and "without lag" in metrics["reasons"]["rise_time"]
    assert metrics["gain"] == pytest.approx(lag.metrics["lateral_acceleration"]["gain"], rel=1e-3)  # same steady state
    assert main(["simulate", "--vehicle", "aswv", "--thesis", "--maneuver", "step-steer", "--speed", "10",
                 "--step-angle", "2", "--json"]) == 0
    data = json.loads(capsys.readouterr().out.split("\ntime histories")[0])
    assert data["metrics"]["lateral_acceleration"]["time_to_63_percent"] is None
    assert "relaxation_length" in data["metrics"]["lateral_acceleration"]["reasons"]["time_to_63_percent"]


def test_the_lag_rolls_the_lateral_acceleration_off_at_high_frequency():
    """Without a relaxation length the ASWV's lateral acceleration has a direct feed-through of the
    steer angle (its gain at 5 Hz above the steady state's); with 0.7 m it falls below, and the
    phase at 1 Hz lags by more."""
    instant, lag = (frequency_response(v, speed=10.0) for v in (lagged("aswv").with_parts(lag=False), lagged("aswv")))
    a, b = instant.responses["lateral_acceleration"], lag.responses["lateral_acceleration"]
    assert a.gain[-1] > abs(a.steady_state_gain) and b.gain[-1] < abs(b.steady_state_gain)
    assert b.phase_1hz_deg < a.phase_1hz_deg
    assert b.steady_state_gain == pytest.approx(a.steady_state_gain, rel=1e-9)


def test_the_key_loads_round_trips_and_names_a_bad_value():
    data = load_vehicle("8rwtv").to_dict()
    assert data["axles"]["relaxation_length"] == "contact" and vehicle_from_dict(data) == load_vehicle("8rwtv")
    numeric = dict(data, axles={**data["axles"], "relaxation_length": 1.0})
    assert vehicle_from_dict(numeric).to_dict()["axles"]["relaxation_length"] == [1.0] * 4
    assert vehicle_from_dict(numeric).structure != load_vehicle("8rwtv").structure  # another graph
    for value, needle in ((-0.1, "millimetres"), (1e-5, "millimetres"), ([1.0, 1.0], "has 2 values for 4 axles"),
                          ("long", "or \"contact\""), (["contact"] * 4, "number")):
        with pytest.raises(VehicleError, match=needle) as info:
            vehicle_from_dict(dict(data, axles={**data["axles"], "relaxation_length": value}), "bad.toml")
        assert info.value.key.startswith("axles.relaxation_length")
    assert np.all(np.array(load_vehicle("aswv").axles.relaxation_length) == 0.7)
    tyres = load_vehicle("aswv").to_dict()
    with pytest.raises(VehicleError, match="carcass") as info:  # a tyre's length is not its contact's
        vehicle_from_dict(dict(tyres, axles={**tyres["axles"], "relaxation_length": "contact"}), "bad.toml")
    assert info.value.key == "axles.relaxation_length"
    bare = {**data["axles"], "relaxation_length": "Contact"}
    del bare["contact_length"], bare["contact_width"]
    with pytest.raises(VehicleError, match="contact_length") as info:
        vehicle_from_dict(dict(data, axles=bare), "bad.toml")
    assert info.value.key == "axles.relaxation_length"


def _bicycle(lengths=None):
    from test_step_response import BICYCLE

    data = {**BICYCLE, "axles": {**BICYCLE["axles"], **({} if lengths is None else {"relaxation_length": lengths})}}
    return vehicle_from_dict(data, "bicycle")


def _bicycle_transfer(frequency_hz, speed, lengths=None):
    """The yaw rate per steer angle of the linear two-axle model, written out (tests/test_step_response.py's
    A and b), with a first-order lag of each axle's slip angle over σ_i when ``lengths`` are given:
    ẏ_i = (u/σ_i)(α_i − y_i), α_1 = (v + x_1 r)/u − δ, α_2 = (v + x_2 r)/u, the forces −C_i y_i."""
    from test_step_response import INERTIA, MASS, TRACK, X1, X2, linear_model

    a, b = linear_model(speed)
    if lengths is not None:
        c1 = b[0] * MASS                                # C_1 from b, C_2 from the v-row of A
        c2 = -(a[0, 0] * MASS * speed) - c1
        cx_term = -a[1, 1] * INERTIA - (c1 * X1 ** 2 + c2 * X2 ** 2) / speed   # C_x t²/(2u), the drive's damping
        s1, s2 = lengths
        k1, k2 = speed / s1, speed / s2
        a = np.array([[0.0, -speed, -c1 / MASS, -c2 / MASS],
                      [0.0, -cx_term / INERTIA, -X1 * c1 / INERTIA, -X2 * c2 / INERTIA],
                      [k1 / speed, k1 * X1 / speed, -k1, 0.0],
                      [k2 / speed, k2 * X2 / speed, 0.0, -k2]])
        b = np.array([0.0, 0.0, -k1, 0.0])
    gains = [np.linalg.solve(2j * math.pi * f * np.eye(len(b)) - a, b)[1] for f in frequency_hz]
    return np.array(gains)


@pytest.mark.parametrize("lengths", [None, (0.6, 0.9)])
def test_the_bicycle_model_s_yaw_rate_transfer_function_is_the_package_s(lengths):
    """The linear two-axle model (linear law, no load transfer, no resistances) at 15 m/s straight: the
    package's frequency response of the yaw rate equals the closed form's within 1e-6 in gain and
    phase, without and with relaxation lengths (the lag's sign convention: the force follows the slip)."""
    from test_step_response import SPEED

    frequencies = np.geomspace(0.05, 5.0, 25)
    response = frequency_response(_bicycle(lengths), speed=SPEED, frequency_hz=frequencies)
    exact = _bicycle_transfer(frequencies, SPEED, lengths)
    yaw = response.responses["yaw_rate"]
    assert np.allclose(yaw.gain, np.abs(exact), rtol=1e-6)
    phase = np.degrees(np.unwrap(np.angle(exact)))
    assert np.allclose(yaw.phase_deg, phase, atol=1e-6 * 57.3)


def test_a_relaxation_length_of_zero_is_the_model_without_the_lag():
    """σ = 0 on every axle: no states, and a step steer's time histories are those without the key,
    sample for sample; σ = 0 on one axle lags only the other's contacts."""
    off, none = _bicycle((0.0, 0.0)), _bicycle()
    assert VehicleModel(off).state_names == VehicleModel(none).state_names
    runs = [step_steer(v, speed=15.0, step=0.002, duration=3.0) for v in (off, none)]
    assert np.array_equal(runs[0].states["r"], runs[1].states["r"])
    assert np.array_equal(runs[0].outputs["lateral_acceleration"], runs[1].outputs["lateral_acceleration"])
    assert [n for n in VehicleModel(_bicycle((0.0, 0.8))).state_names if n.startswith("lateral_slip")] == \
        ["lateral_slip_2L", "lateral_slip_2R"]



@pytest.mark.parametrize("name", ["8rwtv", "aswv"])
def test_on_soft_ground_the_lag_leaves_the_trims_and_lags_each_contact(name):
    """On sandy loam a wheel's law sees the relaxed slip and a track share's law along the contact the
    relaxed lateral velocity at its centre: the trims are those without the lag, and the lag's rows
    of the Jacobian are −|V_p|_ε/σ(s) on the diagonal, nothing between contacts."""
    from handling.vehicle import with_terrain

    vehicle = with_terrain(lagged(name, {"8rwtv": 1.0}.get(name)), "sandy_loam")
    one, two = (Trimmer(v).solve(radius=60.0, speed=5.0).check() for v in (vehicle, vehicle.with_parts(lag=False)))
    assert one.steering_input == pytest.approx(two.steering_input, rel=1e-12)
    model = VehicleModel(vehicle)
    lin = linearise(model, one.x, one.u)
    rows = [k for k, n in enumerate(lin.state_names) if n.startswith("lateral_slip_")]
    assert len(rows) == 2 * vehicle.axle_count
    for row in rows:
        contact = lin.state_names[row].rsplit("_", 1)[1]
        sigma = saturated(vehicle.axles.relaxation_length[0], vehicle, one, contact)
        passing = math.hypot(one.outputs[f"Vp_{contact}"], ModelOptions().speed_scale)
        assert -lin.A[row, row] == pytest.approx(passing / sigma, rel=1e-10)
        assert all(lin.A[row, other] == 0.0 for other in rows if other != row)
