"""Time simulation (issue 4): the integrated graph agrees with the trims, the linear model and
itself, and the CLI writes what it promises."""

import csv
import dataclasses
import json
import math
import shutil
from importlib import resources
from pathlib import Path

import casadi as ca
import numpy as np
import pytest


from handling.cli import main
from handling.errors import SimulationError, SpecificationError
from handling.simulate import (Constant, Ramp, Signal, SimulationOptions, Simulator, Sine, Step, Table,
                               constant_radius, inner_track_slowdown, point_turn, read_input_table,
                               speed_and_steering_ramp, step_response_metrics, step_steer)
from handling.vehicle import per_axle
from thesis_vehicles import thesis

SKID = ["sswv", "6rwtv", "8rwtv", "10rwtv"]
ALL = ["aswv"] + SKID


@pytest.fixture(scope="module")
def simulators(models):
    """One simulator per shipped vehicle, sharing the session's model graphs."""
    return {name: Simulator(models[name].vehicle, model=models[name]) for name in ALL}


def _max_state_difference(a, b, signs=None):
    signs = signs or {}
    return max(float(np.max(np.abs(a.states[k] - signs.get(k, 1.0) * b.states[k]))) for k in a.states)


# ------------------------------------------------------------------ trims and transients agree
@pytest.mark.parametrize("name, spec", [
    ("8rwtv", dict(radius=100.0, speed=7.0)),
    ("aswv", dict(radius=100.0, speed=7.0)),
    ("sswv", dict(radius=-15.0, speed=3.0)),
    ("10rwtv", dict(radius=1000.0, speed=10.0)),
    ("6rwtv", dict(track_speed_left=-1.0, track_speed_right=1.0)),  # a pivot turn the steering drive holds
])
def test_started_at_a_trim_with_its_inputs_the_simulation_stays_there(simulators, name, spec):
    sim = simulators[name]
    steady = sim.trim(**spec)
    inputs = {n: Constant(value) for n, value in zip(sim.model.input_names, steady.u)}
    result = sim.run(inputs, 20.0, steady).check()
    assert result.t[-1] == pytest.approx(20.0)
    for k, state in enumerate(("u", "v", "r")):
        drift = np.max(np.abs(result.states[state] - steady.x[k]))
        assert drift < 1e-6, f"{state} drifted by {drift:.3g}"
    # the heading turns at the trimmed yaw rate
    assert result.final("psi") == pytest.approx(20.0 * steady.x[2], rel=1e-12, abs=1e-12)


@pytest.mark.parametrize("name", ALL)
def test_constant_radius_from_straight_driving_converges_to_the_trimmed_radius(simulators, name):
    sim = simulators[name]
    result = constant_radius(sim, radius=100.0, speed=7.0, duration=20.0).check()
    assert abs(result.outputs["radius"][0]) > 1e6  # it really starts straight
    trimmed = sim.trim(radius=100.0, speed=7.0)
    final = result.final("radius")
    assert abs(final - trimmed.radius) / trimmed.radius < 0.005
    assert result.final("speed") == pytest.approx(7.0, rel=1e-9)  # settled: 20 s is many time constants
    assert result.metrics["final_radius"] == final


@pytest.mark.parametrize("name, speed", [("6rwtv", 7.0), ("sswv", 3.0), ("8rwtv", 10.0), ("10rwtv", 7.0)])
def test_point_turn_stays_on_the_spot_with_equal_loads_and_the_trimmed_yaw_rate(simulators, name, speed):
    sim = simulators[name]
    result = point_turn(sim, track_speed=speed, duration=20.0).check()
    assert np.max(np.abs(result.states["u"])) < 1e-9
    assert np.max(np.abs(result.states["v"])) < 1e-9
    assert np.max(np.abs(result.outputs["radius"][1:])) < 1e-6
    loads = np.array([result.outputs[f"Fz_{c}"] for c in result.contact_names])
    static = sim.vehicle.weight / len(result.contact_names)
    assert np.max(np.abs(loads - static)) < 1e-6 * static
    left, right = sim.model.input_names
    # the thesis's steady state: a pivot turn this fast asks more than the shipped steering drive
    # gives (the transient itself is open loop, as fast as the inputs say)
    steady = Simulator(thesis(name)).trim(**{left: -speed, right: speed})
    assert steady.x[2] > 0
    assert result.final("r") == pytest.approx(steady.x[2], rel=1e-6)
    # it is a transient: the yaw rate starts from rest
    assert result.states["r"][0] == 0.0


def test_point_turn_is_refused_for_the_ackermann_vehicle(simulators):
    with pytest.raises(SpecificationError, match="ASWV is Ackermann-steered; a point turn needs a skid steerer"):
        point_turn(simulators["aswv"], 7.0)


# ------------------------------------------------------------------ the linear regime
def _linear_yaw_time_constant(vehicle, speed, drive_slip=0.0):
    """τ_r = I_z V_p / Q_eff of docs/design.md §6 (S = 0), stiffnesses from the vehicle parameters.

    Per contact the flexible-pad law F = peak μ F_z (1 − exp(−E s)) at static loads; at a drive
    slip s0 the lateral (secant) stiffness is F(s0)/s0 and the longitudinal (tangent) one
    peak μ F_z E exp(−E s0); at s0 = 0 both are peak·E·μ·F_z. Q = Σ C_i x_i² (C_i per axle),
    Q_eff = Q + C_x t²/2 (C_x of one side). The yaw damping of a slip s_y = (v + r x)/V_p and
    s_x = (V_p − u + r y)/V_p is Q_eff/V_p, so τ_r = I_z V_p/Q_eff with V_p = V/(1 − s0).
    """
    n = vehicle.axle_count
    mass, g = vehicle.hull.mass, vehicle.environment.gravity
    x = np.array(vehicle.axles.positions)
    k = np.array(per_axle(vehicle.axles.suspension_stiffness, n))
    # static loads of a rigid body on springs, CG at x = 0: F_i = k_i (d + x_i γ), Σ F = m g, Σ x F = 0
    matrix = 2 * np.array([[k.sum(), (k * x).sum()], [(k * x).sum(), (k * x * x).sum()]])
    heave, pitch = np.linalg.solve(matrix, [mass * g, 0.0])
    load = k * (heave + x * pitch)
    peak = np.array(per_axle(vehicle.ground.peak, n)) * vehicle.ground.friction
    shape = np.array(per_axle(vehicle.ground.shape, n))
    if drive_slip > 0:
        lateral = peak * load * -np.expm1(-shape * drive_slip) / drive_slip
    else:
        lateral = peak * load * shape
    longitudinal = peak * load * shape * np.exp(-shape * drive_slip)
    axle_cornering = 2 * lateral
    S = np.sum(axle_cornering * x)
    Q = np.sum(axle_cornering * x * x)
    side_longitudinal = np.sum(longitudinal)
    q_eff = Q + side_longitudinal * vehicle.hull.track_width ** 2 / 2
    peripheral = speed / (1 - drive_slip)
    return vehicle.hull.yaw_inertia * peripheral / q_eff, S / np.sum(axle_cornering * np.abs(x))


def _drive_slip(vehicle, speed):
    """Straight running: Σ peak μ F_z (1 − exp(−E s0)) = W (f_r + k_r V) + ½ ρ A C_d V² (equal
    peak and E on every axle, so one s0 for every contact)."""
    peak = set(per_axle(vehicle.ground.peak, vehicle.axle_count))
    shape = set(per_axle(vehicle.ground.shape, vehicle.axle_count))
    assert len(peak) == len(shape) == 1
    peak, shape = peak.pop() * vehicle.ground.friction, shape.pop()
    drag = 0.5 * vehicle.environment.air_density * vehicle.hull.frontal_area * vehicle.hull.drag_coefficient * speed ** 2
    demand = (vehicle.ground.rolling_resistance + vehicle.ground.rolling_resistance_speed * speed
              + drag / vehicle.weight)
    return -math.log1p(-demand / peak) / shape


def _without_resistances(vehicle):
    return dataclasses.replace(
        vehicle, ground=dataclasses.replace(vehicle.ground, rolling_resistance=0.0, rolling_resistance_speed=0.0),
        hull=dataclasses.replace(vehicle.hull, drag_coefficient=0.0))


@pytest.mark.parametrize("name, resistances", [("8rwtv", False), ("aswv", False), ("6rwtv", False),
                                               ("8rwtv", True), ("aswv", True)])
def test_small_step_steer_settles_with_the_linear_yaw_time_constant(models, name, resistances):
    """With S = 0 (C_i ∝ F_z, symmetric layout) the yaw equation I_z ṙ = N_input − Q_eff r/V is
    independent of β, so r answers a step in σ or δ as a first-order lag of τ_r = I_z V/Q_eff.

    Without resistances the slips of straight running are zero and the static small-slip
    stiffnesses are exact. With the shipped rolling resistance and drag the vehicle runs at a
    drive slip s0 ≈ 0.3–0.6 %, which lowers the tangent stiffness by E s0 ≈ 3–6 % and makes the
    static formula 2.5–5 % off; the same formula at s0 (derived from the parameters) holds."""
    shipped = thesis(name)
    vehicle = shipped if resistances else _without_resistances(shipped)
    sim = Simulator(vehicle, model=models[name])
    speed, step, start = 10.0, 1e-5, 0.5
    result = step_steer(sim, speed=speed, step=step, duration=4.0, start=start, rate=1000.0).check()
    slip = _drive_slip(vehicle, speed) if resistances else 0.0
    assert slip == pytest.approx(result.outputs["sx_1L"][0], rel=3e-6, abs=1e-12)
    tau, balance = _linear_yaw_time_constant(vehicle, speed, slip)
    assert abs(balance) < 1e-12  # S = 0: the modes decouple
    after = result.t >= start
    time = result.t[after] - start
    change = result.states["r"][after] - result.states["r"][0]
    steady = change[-1]
    assert steady * step > 0
    normalised = change / steady
    # the 63.2 % time of a first-order lag is its time constant
    k = int(np.argmax(normalised >= 1 - math.exp(-1)))
    t63 = np.interp(1 - math.exp(-1), normalised[k - 1:k + 1], time[k - 1:k + 1])
    assert abs(t63 / tau - 1) < 0.02, f"63% time {t63:.5f} s vs linear tau {tau:.5f} s"
    assert result.metrics["yaw_rate"]["time_to_63_percent"] == pytest.approx(t63, rel=1e-5)
    # and the whole response is that lag
    assert np.max(np.abs(normalised - (1 - np.exp(-time / tau)))) < 0.02


# ------------------------------------------------------------------ numerical consistency
@pytest.mark.parametrize("maneuver", ["constant-radius", "ramp-from-rest", "step-steer-aswv", "point-turn"])
def test_halving_the_integrator_tolerances_changes_the_results_by_less_than_1e_6(simulators, maneuver):
    default = SimulationOptions()
    tighter = SimulationOptions(relative_tolerance=default.relative_tolerance / 2,
                                absolute_tolerance=default.absolute_tolerance / 2)
    runs = {
        "constant-radius": lambda o: constant_radius(simulators["8rwtv"], 15.0, 7.0, options=o),
        "ramp-from-rest": lambda o: speed_and_steering_ramp(simulators["6rwtv"], 7.0, 0.1, options=o),
        "step-steer-aswv": lambda o: step_steer(simulators["aswv"], 10.0, 0.02, options=o),
        "point-turn": lambda o: point_turn(simulators["10rwtv"], 10.0, options=o),
    }
    a, b = runs[maneuver](default).check(), runs[maneuver](tighter).check()
    assert _max_state_difference(a, b) < 1e-6
    weight = simulators["8rwtv"].vehicle.weight
    for name in ("Fx_1L", "Fy_1L", "Fz_1R"):  # forces to 1e-6 of the weight
        assert np.max(np.abs(a.outputs[name] - b.outputs[name])) < 1e-6 * weight


def test_halving_tolerances_is_not_trivially_identical(simulators):
    """The comparison above can fail: loose tolerances do change the results."""
    loose = SimulationOptions(relative_tolerance=1e-4, absolute_tolerance=1e-4)
    a = constant_radius(simulators["8rwtv"], 15.0, 7.0).check()
    b = constant_radius(simulators["8rwtv"], 15.0, 7.0, options=loose).check()
    assert _max_state_difference(a, b) > 1e-6


MIRROR = {"v": -1.0, "r": -1.0, "Y": -1.0, "psi": -1.0}


def test_mirrored_inputs_give_mirrored_trajectories_skid(simulators):
    sim = simulators["8rwtv"]
    left = inner_track_slowdown(sim, speed=8.0, direction="left").check()
    right = inner_track_slowdown(sim, speed=8.0, direction="right").check()
    assert abs(left.final("psi")) > 1.0  # a real turn
    # exact mirrors up to the integration error (the step sequences differ by rounding only)
    assert _max_state_difference(left, right, MIRROR) < 1e-7
    for contact in ("1L", "4L"):
        mirror = contact.replace("L", "R")
        assert np.max(np.abs(left.outputs[f"Fz_{contact}"] - right.outputs[f"Fz_{mirror}"])) < 1e-8 * sim.vehicle.weight
    assert np.max(np.abs(left.inputs["track_speed_left"] - right.inputs["track_speed_right"])) == 0.0


def test_mirrored_inputs_give_mirrored_trajectories_ackermann(simulators):
    sim = simulators["aswv"]
    left = step_steer(sim, speed=10.0, step=0.05).check()
    right = step_steer(sim, speed=10.0, step=-0.05).check()
    assert left.final("r") > 0.05
    # exact mirrors up to the integration error (the step sequences differ by rounding only)
    assert _max_state_difference(left, right, MIRROR) < 1e-7
    assert np.max(np.abs(left.outputs["Fy_1L"] + right.outputs["Fy_1R"])) < 1e-8 * sim.vehicle.weight


def test_fixed_step_methods_agree_with_cvodes(simulators):
    sim = simulators["6rwtv"]
    reference = constant_radius(sim, 100.0, 7.0, duration=5.0).check()
    rk4 = constant_radius(sim, 100.0, 7.0, duration=5.0, options=SimulationOptions(method="rk", step=2e-3)).check()
    radau = constant_radius(sim, 100.0, 7.0, duration=5.0,
                            options=SimulationOptions(method="collocation", step=1e-2)).check()
    assert _max_state_difference(reference, rk4) < 1e-6
    assert _max_state_difference(reference, radau) < 1e-4
    assert "rk" in rk4.message


def test_one_integrator_per_grid_and_inputs_is_built_and_reused(models):
    def integrators():
        return sum(1 for key in models["6rwtv"].memo_keys() if "integrator" in key)

    sim = Simulator(thesis("6rwtv"), model=models["6rwtv"])
    before = integrators()
    first = point_turn(sim, 7.0, duration=5.25)
    assert integrators() == before + 1
    again = point_turn(Simulator(thesis("6rwtv"), model=models["6rwtv"]), 7.0, duration=5.25)  # shared on the graph
    assert integrators() == before + 1
    assert _max_state_difference(first, again) == 0.0
    point_turn(sim, 3.0, duration=5.25)  # other inputs: one more
    assert integrators() == before + 2


# ------------------------------------------------------------------ inputs
def test_signals_are_the_functions_of_time_they_say():
    assert Step(1.0, 3.0, 2.0)([1.999, 2.0, 5.0]).tolist() == [1.0, 3.0, 3.0]
    ramp = Ramp(2.0, 4.0, 1.0, 2.0)
    assert ramp([0.0, 1.0, 1.5, 3.0, 9.0]).tolist() == pytest.approx([2.0, 2.0, 2.5, 4.0, 4.0])
    assert ramp.breakpoints == (1.0, 3.0)
    sine = Sine(amplitude=0.5, frequency=0.25, offset=1.0, start=1.0)
    assert sine([0.0, 1.0, 2.0, 3.0]).tolist() == pytest.approx([1.0, 1.0, 1.5, 1.0])
    table = Table((0.0, 1.0, 3.0), (0.0, 2.0, 1.0))
    assert table([-1.0, 0.5, 2.0, 7.0]).tolist() == pytest.approx([0.0, 1.0, 1.5, 1.0])
    with pytest.raises(SpecificationError, match="strictly increasing"):
        Table((0.0, 0.0), (1.0, 2.0))
    with pytest.raises(SpecificationError, match="finite"):
        Constant(math.nan)


def test_a_table_from_csv_reproduces_the_same_ramp(simulators, tmp_path):
    sim = simulators["6rwtv"]
    straight = sim.trim(radius=math.inf, speed=7.0)
    v0 = float(straight.u[0])
    path = tmp_path / "inputs.csv"
    path.write_text("t,track_speed_left,track_speed_right\n# slow the left track\n"
                    f"0,{v0!r},{v0!r}\n1,{v0!r},{v0!r}\n3,{0.5 * v0!r},{v0!r}\n")
    tables = read_input_table(path, sim.model.input_names)
    by_table = sim.run(tables, 6.0, straight).check()
    by_ramp = sim.run({"track_speed_left": Ramp(v0, 0.5 * v0, 1.0, 2.0), "track_speed_right": v0}, 6.0,
                      straight).check()
    assert abs(by_table.final("psi")) > 0.5
    # the two are integrated with separate CVODES runs at rtol = atol = 1e-10: agreement to the
    # integration error, 1e-8 on states of order 10
    assert _max_state_difference(by_table, by_ramp) < 1e-8
    with pytest.raises(SpecificationError, match="no column track_speed_right"):
        path.write_text("t,track_speed_left\n0,1\n")
        read_input_table(path, sim.model.input_names)


def test_the_table_maneuver_on_the_command_line_takes_input_table(tmp_path, capsys):
    """``--maneuver table --input-table FILE``; the old ``--table`` and ``--tolerance`` (which mean every
    row and the neutral band in trim and stability) are refused with the new names (exit 2)."""
    from handling.cli import main

    path = tmp_path / "inputs.csv"
    path.write_text("t,track_speed_left,track_speed_right\n0,5,5\n2,4,5\n")
    assert main(["simulate", "--vehicle", "6rwtv", "--maneuver", "table", "--input-table", str(path), "--json",
                 "--integrator-tolerance", "1e-8"]) == 0
    assert json.loads(capsys.readouterr().out)["success"]
    for old, new in (("--table", "--input-table"), ("--tolerance", "--integrator-tolerance")):
        assert main(["simulate", "--vehicle", "6rwtv", "--maneuver", "table", old, str(path)]) == 2
        assert new in capsys.readouterr().err


def test_a_sine_steer_is_integrated_as_a_smooth_input(simulators):
    """An input that is a function of t inside the graph: the yaw rate follows the sine at its
    frequency, and the sampled input is exactly the signal."""
    sim = simulators["aswv"]
    straight = sim.trim(radius=math.inf, speed=10.0)
    sine = Sine(amplitude=0.01, frequency=0.5)
    result = sim.run({"steering_input": sine, "mean_speed_input": float(straight.u[1])}, 10.0, straight).check()
    assert np.max(np.abs(result.inputs["steer_angle"] - 0.01 * np.sin(np.pi * result.t))) < 1e-15
    late = result.t >= 4.0
    spectrum = np.abs(np.fft.rfft(result.states["r"][late] - result.states["r"][late].mean()))
    frequencies = np.fft.rfftfreq(int(late.sum()), d=result.t[1] - result.t[0])
    assert frequencies[np.argmax(spectrum)] == pytest.approx(0.5, abs=0.2)


# ------------------------------------------------------------------ failures
class _BreaksAtTwoSeconds(Signal):
    """A track speed that becomes NaN at t = 2 s."""

    def expression(self, t, segment_time):
        return ca.if_else(t < 2.0, 7.0, ca.sqrt(-1.0 - t))


def test_a_simulation_that_hits_nan_stops_and_says_when_and_why(simulators):
    sim = simulators["6rwtv"]
    straight = sim.trim(radius=math.inf, speed=7.0)
    result = sim.run({"track_speed_left": 7.0, "track_speed_right": _BreaksAtTwoSeconds()}, 5.0, straight)
    assert not result.success
    assert result.stop_time == pytest.approx(2.0, abs=0.011)
    assert "non-finite" in result.message and "t = 2" in result.message
    assert 1.98 <= result.t[-1] <= 2.0
    assert all(np.all(np.isfinite(v)) for v in result.states.values())
    with pytest.raises(SimulationError):
        result.check()


def test_an_integrator_failure_stops_with_the_reason(simulators):
    sim = simulators["6rwtv"]
    straight = sim.trim(radius=math.inf, speed=7.0)
    result = sim.run({"track_speed_left": 7.0, "track_speed_right": 7.0}, 2.0, straight,
                     options=SimulationOptions(max_steps=10))
    assert not result.success
    assert "CV_TOO_MUCH_WORK" in result.message and "too many integrator steps" in result.message
    assert len(result.t) >= 1 and result.stop_time is not None


# ------------------------------------------------------------------ step-response metrics
def test_step_response_metrics_of_known_responses():
    t = np.linspace(0.0, 20.0, 200001)
    tau = 0.5
    first = np.where(t < 1.0, 0.0, 2.0 * (1 - np.exp(-(t - 1.0) / tau)))
    m = step_response_metrics(t, first, 1.0, 0.1, settle_window=1.0)
    assert m["gain"] == pytest.approx(20.0, rel=1e-6)
    assert m["time_to_63_percent"] == pytest.approx(tau, rel=1e-12)
    assert m["response_time"] == pytest.approx(tau * math.log(10), rel=1e-8)
    assert m["rise_time"] == pytest.approx(tau * math.log(9), rel=1e-8)
    assert m["overshoot"] == 0.0 and math.isnan(m["peak_response_time"])
    zeta, omega = 0.3, 4.0
    wd = omega * math.sqrt(1 - zeta ** 2)
    s = np.clip(t - 1.0, 0.0, None)
    second = 1 - np.exp(-zeta * omega * s) * (np.cos(wd * s) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * s))
    m = step_response_metrics(t, second, 1.0, 1.0, settle_window=1.0)
    assert m["overshoot"] == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)), rel=5e-9)
    assert m["peak_response_time"] == pytest.approx(math.pi / wd, rel=5e-8)
    assert m["settled"] == 1.0


def test_step_steer_reports_iso_7401_metrics(simulators):
    result = step_steer(simulators["10rwtv"], speed=10.0, step=0.02).check()
    yaw = result.metrics["yaw_rate"]
    assert yaw["gain"] == pytest.approx(result.final("r") / 0.02, rel=1e-10)
    assert 0 < yaw["rise_time"] < yaw["response_time"] < 2.0
    assert yaw["settled"] == 1.0
    assert set(result.metrics) >= {"yaw_rate", "lateral_acceleration", "sideslip", "step", "reference_time"}


# ------------------------------------------------------------------ results and the CLI
def test_result_gives_dict_like_access_and_writes_the_csv(simulators, tmp_path):
    result = point_turn(simulators["sswv"], 3.0, duration=2.0).check()
    assert result["t"] is result.t and result["r"] is result.states["r"]
    assert result["Fz_1L"] is result.outputs["Fz_1L"] and "wheel_speed_left" in result
    with pytest.raises(KeyError):
        result["nonsense"]
    path = tmp_path / "out.csv"
    result.to_csv(path)
    with open(path, newline="") as handle:
        rows = list(csv.reader(handle))
    assert rows[0][:9] == ["t", "u", "v", "r", "X", "Y", "psi", "wheel_speed_left", "wheel_speed_right"]
    assert len(rows) == len(result.t) + 1 == 202
    column = rows[0].index("Fz_3R")
    assert float(rows[-1][column]) == result.outputs["Fz_3R"][-1]


def test_cli_simulates_writes_csv_and_plot(tmp_path, capsys):
    csv_path, png_path = tmp_path / "out.csv", tmp_path / "out.png"
    status = main(["simulate", "--thesis", "--vehicle", "6rwtv", "--maneuver", "point-turn", "--track-speed-left", "-7",
                   "--track-speed-right", "7", "--duration", "3", "--csv", str(csv_path), "--plot", str(png_path)])
    assert status == 0
    header = csv_path.read_text().splitlines()[0].split(",")
    assert header[:7] == ["t", "u", "v", "r", "X", "Y", "psi"]
    assert header[7:9] == ["track_speed_left", "track_speed_right"]
    for name in ("Fz_1L", "Fx_1L", "Fy_1L", "sx_3R", "alpha_2L", "radius", "torque_left"):
        assert name in header
    assert len(csv_path.read_text().splitlines()) == 302
    assert png_path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "point turn" in capsys.readouterr().out


def test_cli_accepts_a_toml_path_and_degrees_for_the_ackermann_step(tmp_path, capsys):
    source = Path(str(resources.files("handling.vehicle") / "shipped" / "aswv.toml"))
    path = tmp_path / "my_aswv.toml"
    shutil.copy(source, path)
    csv_path = tmp_path / "step.csv"
    status = main(["simulate", "--vehicle", str(path), "--maneuver", "step-steer", "--speed", "10", "--step-angle",
                   "1", "--duration", "4", "--csv", str(csv_path)])
    assert status == 0
    with open(csv_path, newline="") as handle:
        rows = list(csv.DictReader(handle))
    assert float(rows[-1]["steer_angle"]) == pytest.approx(math.radians(1.0))
    assert "yaw rate step response" in capsys.readouterr().out


@pytest.mark.parametrize("argv, fragment", [
    (["--vehicle", "aswv", "--maneuver", "point-turn", "--wheel-speed", "7"],
     "the ASWV is Ackermann-steered; a point turn needs a skid steerer"),
    (["--vehicle", "6rwtv", "--maneuver", "point-turn", "--track-speed", "7"],
     "give --track-speed-left and --track-speed-right (e.g. -7 and 7 turns left), as in trim"),
    (["--vehicle", "sswv", "--maneuver", "point-turn", "--track-speed-left", "-7", "--track-speed-right", "7"],
     "the SSWV's sides are --wheel-speed-left and --wheel-speed-right"),
    (["--vehicle", "6rwtv", "--maneuver", "point-turn", "--track-speed-left", "-7"], "needs both sides' speeds"),
    (["--vehicle", "6rwtv", "--maneuver", "point-turn", "--track-speed-left", "-7", "--track-speed-right", "6"],
     "equal and opposite speeds, got -7 and 6 m/s"),
    (["--vehicle", "6rwtv", "--maneuver", "ramp", "--wheel-speed", "7"], "tracked; use --track-speed"),
    (["--vehicle", "6rwtv", "--maneuver", "point-turn", "--radius", "10"], "--radius does not apply"),
    (["--vehicle", "8rwtv", "--maneuver", "constant-radius", "--duration", "-1"], "'-1' must be > 0"),
    (["--vehicle", "6rwtv", "--maneuver", "step-steer", "--speed", "10", "--step", "2"], "--step-sigma"),
    (["--vehicle", "6rwtv", "--maneuver", "step-steer", "--speed", "10", "--step-angle", "2"], "use --step-sigma"),
    (["--vehicle", "aswv", "--maneuver", "step-steer", "--speed", "10", "--step-sigma", "0.1"], "use --step-angle"),
    (["--vehicle", "aswv", "--maneuver", "ramp", "--sigma", "0.1"], "use --steer-angle"),
    (["--vehicle", "8rwtv", "--maneuver", "point-turn", "--method", "rk", "--step-size", "1e-9"], "--step-size"),
    (["--vehicle", "8rwtv", "--maneuver", "somersault"], "invalid choice"),
    (["--vehicle", "nowhere.toml", "--maneuver", "step-steer"], "nowhere.toml"),
])
def test_cli_bad_arguments_give_one_line_and_a_nonzero_status(capsys, argv, fragment):
    status = main(["simulate", *argv])
    captured = capsys.readouterr()
    assert status == 2
    assert fragment in captured.err
    assert "Traceback" not in captured.err + captured.out


@pytest.mark.parametrize("option, value", [("--step-angle", "1e6"), ("--step-angle", "89"), ("--step-angle", "-61")])
def test_cli_refuses_steer_angles_beyond_the_trims_bound(capsys, option, value):
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "step-steer", "--speed", "5", option, value]) == 2
    err = capsys.readouterr().err
    assert f"{option} {float(value):g}" in err and "60°" in err and "Traceback" not in err


def test_every_simulation_applies_the_trims_steer_angle_bound(simulators):
    """One bound (TrimOptions.max_steer_angle) for trims and simulations: a step, a ramp, a table
    or a sine that reaches beyond it is refused before anything is integrated; within it runs."""
    from handling.trim.options import TrimOptions

    sim = simulators["aswv"]
    limit = TrimOptions().max_steer_angle
    assert limit == pytest.approx(math.radians(60.0))
    with pytest.raises(SpecificationError, match="validity bound"):
        step_steer(sim, speed=5.0, step=math.radians(89.0), duration=2.0)
    with pytest.raises(SpecificationError, match="validity bound"):
        speed_and_steering_ramp(sim, steering_input=-1.01 * limit)
    for signal in (Table((0.0, 1.0, 2.0), (0.0, 1.1 * limit, 0.0)), Sine(0.9 * limit, 1.0, offset=0.2 * limit)):
        with pytest.raises(SpecificationError, match="steer_angle"):
            sim.run({"steer_angle": signal, "wheel_speed": 5.0}, 1.0)
    assert sim.run({"steer_angle": Sine(0.5 * limit, 1.0, offset=0.4 * limit), "wheel_speed": 1.0}, 0.05).success
    # skid steering has no such bound: sigma = 3 (the inner side backwards) is a valid input
    assert simulators["8rwtv"].run({"steering_input": 3.0, "mean_speed_input": 1.0}, 0.05).success


def test_the_summary_shows_the_yaw_rate_in_degrees_as_every_table_does(capsys):
    """``handling simulate`` prints r in deg/s and the step-response gains per degree of δ (deg/s per
    deg is rad/s per rad: the same number) or per unit σ (57.3 times the SI number)."""
    from handling.cli import main

    for argv, per, factor in ((["--vehicle", "aswv", "--step-angle", "2"], "deg/s per deg", 1.0),
                              (["--vehicle", "8rwtv", "--step-sigma", "0.05"], "deg/s per unit sigma", 180 / math.pi)):
        assert main(["simulate", *argv, "--maneuver", "step-steer", "--speed", "10", "--duration", "4", "--json"]) == 0
        gain = json.loads(capsys.readouterr().out)["metrics"]["yaw_rate"]["gain"]
        assert main(["simulate", *argv, "--maneuver", "step-steer", "--speed", "10", "--duration", "4"]) == 0
        text = capsys.readouterr().out
        assert " deg/s, R = " in text and "rad/s" not in text
        assert f"gain {gain * factor:.4g} {per}" in text
