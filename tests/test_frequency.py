"""The frequency response (handling.stability.frequency, ``handling frequency-response``): its
steady-state gains against finite differences of re-solved trims, its gain and phase against a
simulated sinusoidal steering input of small amplitude, and the command's JSON, CSV and figure
(the report's frequency section is checked with the report, in tests/test_stability.py)."""

import json
import math

import numpy as np
import pytest

from handling import load_vehicle
from handling.cli import main
from handling.simulate import Constant, Simulator, Sine
from handling.stability.frequency import frequency_grid, frequency_response
from handling.trim import Trimmer


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_the_steady_state_gains_are_those_of_re_solved_trims(name):
    """G(0) of the yaw rate and the lateral acceleration: the change of the trims' yaw rate and
    lateral acceleration per unit steering input at the mean speed input held (central differences)."""
    vehicle = load_vehicle(name).without_powertrain()
    result = frequency_response(vehicle, speed=10.0)
    assert result.success
    trim = result.trim
    kind = vehicle.steering_kind
    steering, mean = kind.steering_input(*trim.u), kind.mean_speed_input(*trim.u)
    trimmer, h = Trimmer(vehicle), 2e-5
    ends = [trimmer.solve(steering_input=steering + sign * h, mean_speed_input=mean).check() for sign in (1, -1)]
    yaw = (ends[0].state["r"] - ends[1].state["r"]) / (2 * h)
    lateral = (ends[0].outputs["lateral_acceleration"] - ends[1].outputs["lateral_acceleration"]) / (2 * h)
    assert result.responses["yaw_rate"].steady_state_gain == pytest.approx(yaw, rel=1e-6)
    assert result.responses["lateral_acceleration"].steady_state_gain == pytest.approx(lateral, rel=1e-6)
    # 0.05 Hz: nearly static (the tracks' rear shares relax over up to 2 m: 0.14 % off on the 8RWTV)
    assert result.responses["yaw_rate"].gain[0] == pytest.approx(abs(yaw), rel=3e-3)


@pytest.mark.parametrize("name, frequency", [("aswv", 0.8), ("8rwtv", 0.5)])
def test_gain_and_phase_are_those_of_a_simulated_small_sine(name, frequency):
    """A sine of the steering input, 1 % of the trim's, about straight running at 10 m/s: after the
    start-up transient, the least-squares amplitude and phase of the yaw rate are |G| and arg G."""
    vehicle = load_vehicle(name).without_powertrain()
    result = frequency_response(vehicle, speed=10.0, frequency_hz=[0.5 * frequency, frequency, 2 * frequency])
    trim = result.trim
    kind = vehicle.steering_kind
    amplitude = 1e-3  # rad of δ, or σ: small, the response linear to 1e-4
    mean = kind.mean_speed_input(*trim.u)
    run = Simulator(vehicle).run({"steering_input": Sine(amplitude, frequency), "mean_speed_input": Constant(mean)},
                                 duration=12.0 / frequency + 8.0, initial_state=trim, rate=50.0)
    assert run.success
    t, r = run.t, run.states["r"]
    late = t > t[-1] - 6.0 / frequency
    omega = 2 * math.pi * frequency
    basis = np.column_stack([np.sin(omega * t[late]), np.cos(omega * t[late]), np.ones(late.sum())])
    (a, b, _), *_ = np.linalg.lstsq(basis, r[late], rcond=None)
    response = result.responses["yaw_rate"]
    assert math.hypot(a, b) / amplitude == pytest.approx(response.gain[1], rel=2e-3)
    assert math.degrees(math.atan2(b, a)) == pytest.approx(response.phase_deg[1], abs=0.3)


def test_the_command_writes_json_csv_and_a_bode_figure(tmp_path, capsys):
    csv_path, png = tmp_path / "fr.csv", tmp_path / "bode.png"
    assert main(["frequency-response", "--vehicle", "aswv,8rwtv", "--speed", "10", "--frequency", "0.1:3",
                 "--points", "31", "--json", "--csv", str(csv_path), "--plot", str(png)]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [d["vehicle"] for d in data] == ["ASWV", "8RWTV"] and len(data[0]["frequency_hz"]) == 32  # and 1 Hz
    for d in data:
        assert set(d["responses"]) == {"yaw_rate", "lateral_acceleration", "sideslip", "roll_angle"}
        assert all(len(r["gain"]) == len(d["frequency_hz"]) for r in d["responses"].values())
    direct = frequency_response("aswv", speed=10.0, frequency_hz=frequency_grid(0.1, 3.0, 31))
    assert data[0]["responses"]["yaw_rate"]["bandwidth"] == pytest.approx(direct.responses["yaw_rate"].bandwidth,
                                                                          rel=1e-12)
    rows = csv_path.read_text().splitlines()
    assert rows[0].startswith("vehicle,frequency_hz,yaw_rate_gain,yaw_rate_phase_deg") and len(rows) == 1 + 64
    assert png.stat().st_size > 20_000
    assert main(["frequency-response", "--vehicle", "aswv", "--speed", "10"]) == 0
    assert "time lag at 1 Hz" in capsys.readouterr().out
    for argv, needle in ((["--speed", "10", "--frequency", "5:1"], "0 < low < high"),
                         (["--speed", "10", "--frequency", "abc"], "LOW:HIGH"),
                         (["--speed", "0"], "--speed"), (["--speed", "10", "--radius", "0"], "--radius")):
        assert main(["frequency-response", "--vehicle", "aswv", *argv]) == 2
        assert needle in capsys.readouterr().err
    assert main(["frequency-response", "--vehicle", "aswv", "--speed", "30", "--radius", "10"]) == 1
    assert "no" in capsys.readouterr().err


def test_a_small_sine_sweep_estimates_the_linearisation_s_response(capsys):
    """A logarithmic sweep of 0.002 rad, 0.05–4 Hz over 80 s, about straight running at 10 m/s: the
    estimate of the yaw rate's transfer function from the record's spectra is the exact
    linearisation's within 2 % in gain and 2° in phase over 0.1–2 Hz, with a coherence near 1 (the
    response is linear at this amplitude)."""
    from handling.simulate import sine_sweep

    vehicle = load_vehicle("aswv").without_powertrain()
    run = sine_sweep(vehicle, speed=10.0, amplitude=0.002, low=0.05, high=4.0, duration=83.0)
    assert run.success
    estimate = run.metrics["yaw_rate"]
    f = np.array(estimate["frequency_hz"])
    band = (f >= 0.1) & (f <= 2.0)
    linear = frequency_response(vehicle, speed=10.0, frequency_hz=f[band]).responses["yaw_rate"]
    assert band.sum() >= 100 and min(np.array(estimate["coherence"])[band]) > 0.95
    assert np.allclose(np.array(estimate["gain"])[band], linear.gain, rtol=0.02)
    assert np.allclose(np.array(estimate["phase_deg"])[band], linear.phase_deg, atol=2.0)
    assert main(["simulate", "--vehicle", "aswv", "--no-powertrain", "--maneuver", "sine-sweep", "--speed", "10",
                 "--amplitude", "0.1", "--frequency", "0.2:2", "--duration", "30"]) == 0
    assert "estimated from the sweep" in capsys.readouterr().out
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "sine-sweep", "--speed", "10",
                 "--frequency", "2:1"]) == 2
    assert "low < high" in capsys.readouterr().err


def test_a_large_sine_sweep_shows_where_the_response_is_no_longer_linear():
    """The 8RWTV at 10 m/s: a sweep of σ = 0.002 is the linearisation's (within 2 % in gain over
    0.1–2 Hz), one of σ = 0.1 — a lateral acceleration near the skid steerer's limit — is not (the
    saturating tracks: its gain falls short by more than 5 % over most of the band)."""
    from handling.simulate import sine_sweep

    vehicle = load_vehicle("8rwtv").without_powertrain()
    errors = {}
    for amplitude in (0.002, 0.1):
        run = sine_sweep(vehicle, speed=10.0, amplitude=amplitude, low=0.05, high=4.0, duration=83.0)
        assert run.success
        estimate = run.metrics["yaw_rate"]
        f = np.array(estimate["frequency_hz"])
        band = (f >= 0.1) & (f <= 2.0)
        linear = frequency_response(vehicle, speed=10.0, frequency_hz=f[band]).responses["yaw_rate"]
        errors[amplitude] = np.abs(np.array(estimate["gain"])[band] / linear.gain - 1)
    assert errors[0.002].max() < 0.02 and np.median(errors[0.1]) > 0.05
