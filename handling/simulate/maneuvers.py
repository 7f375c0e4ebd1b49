"""Named maneuvers of the thesis's chapter 4 and the step-response metrics (ISO 7401).

Each maneuver builds its input signals (:mod:`handling.signals`), often from trims of the same
graph, and runs them on a :class:`~handling.simulate.Simulator`; each returns a
:class:`~handling.simulate.SimulationResult` with maneuver-specific ``metrics``:

* :func:`point_turn` — turn on the spot from rest (thesis §4.2, Fig. 24, Table 2);
* :func:`constant_radius` — from straight driving into a trimmed turn (§4.3, Figs 35–44, Table 3);
* :func:`inner_track_slowdown` — Kitano and Kuma's maneuver (thesis §2.1.2);
* :func:`speed_and_steering_ramp` — a speed ramp, then a steering ramp, from rest (Fig. 51);
* :func:`step_steer` — an ISO 7401 step of the steering input, with :func:`step_response_metrics`;
* :func:`table_inputs` — inputs from a CSV table.

:data:`MANEUVERS` maps the CLI names (``handling simulate --maneuver``) to these functions.
Every name here is also importable from :mod:`handling.simulate`.
"""

from __future__ import annotations

import math
import os
from typing import Any, Callable, Mapping

import numpy as np

from ..errors import SpecificationError
from ..model import ModelOptions, VehicleModel
from ..numbers import finite, non_negative, positive
from .metrics import step_response_metrics, transfer_estimate
from .result import SimulationResult
from .signals import Chirp, Constant, Ramp, Signal, Table, read_input_table
from .simulator import HANDLING_INPUTS, Simulator, as_simulator
from ..vehicle.files import VehicleLike

__all__ = ["point_turn", "constant_radius", "inner_track_slowdown", "speed_and_steering_ramp", "sine_sweep", "step_steer",
           "step_response_metrics", "table_inputs", "MANEUVERS"]


def _skid_only(sim: Simulator, what: str) -> None:
    if not sim.vehicle.steering_kind.point_turn:
        raise SpecificationError(
            f"the {sim.vehicle.name} is Ackermann-steered; {what} needs a skid steerer "
            "(SSWV, 6RWTV, 8RWTV, 10RWTV)")


def _direction(direction: str) -> float:
    if direction not in ("left", "right"):
        raise SpecificationError(f"direction must be 'left' or 'right', got {direction!r}")
    return 1.0 if direction == "left" else -1.0


def point_turn(vehicle: VehicleLike | VehicleModel | Simulator, track_speed: float = 7.0, duration: float = 20.0, *,
               direction: str = "left", ramp_time: float = 0.0, model_options: ModelOptions | None = None,
               **run_options: Any) -> SimulationResult:
    """A point turn (turn on the spot) from rest: equal and opposite track or wheel speeds.

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
        A skid steerer (SSWV or a tracked vehicle).
    track_speed : float
        Peripheral speed V of each side, m/s (thesis Table 2: 3, 7, 10 m/s).
    duration : float
        s.
    direction : {"left", "right"}
        Left: the left side runs backwards at −V, the right forwards at +V (r > 0).
    ramp_time : float
        Time over which the speeds rise from 0 to ±V, s (0: applied at t = 0, as in the thesis).
    model_options : ModelOptions, optional
    **run_options
        See :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult
        ``metrics``: ``track_speed``, ``final_yaw_rate`` (rad/s).

    Raises
    ------
    SpecificationError
        For an Ackermann-steered vehicle, or non-positive speed.

    Notes
    -----
    Thesis §4.2, Fig. 24: u = v = 0, R = 0 and, with the CG at the geometric centre, equal normal
    loads on every wheel. The steady yaw rate comes from the yaw balance of the longitudinal
    and lateral pad forces, (F_x,R − F_x,L) t/2 = Σ x_i F_y,i, solved for r.
    """
    sim = as_simulator(vehicle, model_options)
    _skid_only(sim, "a point turn")
    speed = positive(track_speed, "track_speed")
    ramp_time = non_negative(ramp_time, "ramp_time")
    sign = _direction(direction)
    left, right = sim.model.input_names
    inputs = {left: Ramp(0.0, -sign * speed, 0.0, ramp_time) if ramp_time else Constant(-sign * speed),
              right: Ramp(0.0, sign * speed, 0.0, ramp_time) if ramp_time else Constant(sign * speed)}
    kind = "track" if sim.vehicle.contact == "track" else "wheel"
    result = sim.run(inputs, duration, None, maneuver=f"point turn, {direction}, {kind} speeds ±{speed:g} m/s",
                     **run_options)
    result.metrics.update({"track_speed": speed,
                           "final_yaw_rate": result.final("r") if len(result) else math.nan})
    return result


def constant_radius(vehicle: VehicleLike | VehicleModel | Simulator, radius: float = 100.0, speed: float = 7.0,
                    duration: float = 20.0, *, start: float = 1.0, transition: float = 1.0,
                    model_options: ModelOptions | None = None, **run_options: Any) -> SimulationResult:
    """From straight driving at ``speed`` into the trimmed inputs of a turn of ``radius``.

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    radius : float
        Turn radius R, m (+ left, − right; thesis Table 3: 15, 100, 1000 m).
    speed : float
        Vehicle speed V, m/s (3, 7, 10 m/s).
    duration : float
        s.
    start : float
        Time at which the inputs start to change, s.
    transition : float
        Time over which they change linearly from the straight-driving to the turn inputs, s
        (0: a step).
    model_options : ModelOptions, optional
    **run_options
        See :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult
        ``metrics``: ``target_radius``, ``target_speed``, ``trimmed_inputs``,
        ``final_radius``, ``radius_error`` (relative).

    Raises
    ------
    TrimError
        If either steady state does not exist.

    Notes
    -----
    Both input sets are trims of the same graph (thesis §4.3; docs/design.md §5): straight driving
    at V, and the constant-radius trim (R, V). The vehicle starts in the first; if the second is
    stable it converges to it, R = V/r → R_trim (thesis Figs 35–44).
    """
    sim = as_simulator(vehicle, model_options)
    radius, speed = finite(radius, "radius"), positive(speed, "speed")
    if radius == 0:
        raise SpecificationError("radius 0 is a point turn; use the point-turn maneuver")
    start, transition = non_negative(start, "start"), non_negative(transition, "transition")
    straight = sim.trim(radius=math.inf, speed=speed)
    turn = sim.trim(radius=radius, speed=speed)
    inputs = {name: Ramp(float(a), float(b), start, transition)
              for name, a, b in zip(sim.model.input_names, straight.u, turn.u)}
    result = sim.run(inputs, duration, straight, maneuver=f"constant radius {radius:g} m at {speed:g} m/s",
                     **run_options)
    final_radius = result.final("radius") if len(result) else math.nan
    result.metrics.update({"target_radius": radius, "target_speed": speed, "trimmed_inputs": dict(turn.solution()[1]),
                           "trimmed_radius": turn.radius, "final_radius": final_radius,
                           "radius_error": (final_radius - radius) / radius})
    return result


def inner_track_slowdown(vehicle: VehicleLike | VehicleModel | Simulator, speed: float = 8.0, duration: float = 15.0, *,
                         start: float = 1.0, slowdown_time: float = 3.0, fraction: float = 0.5, direction: str = "left",
                         model_options: ModelOptions | None = None, **run_options: Any) -> SimulationResult:
    """Kitano and Kuma's maneuver: from straight driving the inner track slows to half its speed.

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
        A skid steerer.
    speed : float
        Initial vehicle speed, m/s (Kitano and Kuma: 6, 8, 10 m/s).
    duration : float
        s.
    start : float
        Start of the slowdown, s.
    slowdown_time : float
        Duration of the linear slowdown, s (3 s).
    fraction : float
        Final inner-track speed as a fraction of its initial speed (0.5).
    direction : {"left", "right"}
        The turn direction; the inner track is on that side.
    model_options : ModelOptions, optional
    **run_options
        See :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult
        ``metrics``: ``initial_track_speed``, ``final_radius``, ``final_speed``.

    Notes
    -----
    Thesis §2.1.2 (Kitano and Kuma, J. Terramechanics 14(4), 1977, Fig. 3): both tracks start at
    the straight-driving trim speed for V; the inner one is ramped linearly to ``fraction`` of
    it over ``slowdown_time``; the outer one is held. Kitano and Kuma report a sharp drop of the
    radius (oversteer) above 8 m/s.
    """
    sim = as_simulator(vehicle, model_options)
    _skid_only(sim, "the inner-track slowdown")
    speed = positive(speed, "speed")
    fraction = finite(fraction, "fraction")
    if not 0 <= fraction < 1:
        raise SpecificationError(f"fraction must be in [0, 1), got {fraction:g}")
    start, slowdown_time = non_negative(start, "start"), non_negative(slowdown_time, "slowdown_time")
    sign = _direction(direction)
    straight = sim.trim(radius=math.inf, speed=speed)
    left, right = sim.model.input_names
    initial = float(np.mean(straight.u))
    inner, outer = (left, right) if sign > 0 else (right, left)
    inputs = {inner: Ramp(initial, fraction * initial, start, slowdown_time), outer: Constant(initial)}
    result = sim.run(inputs, duration, straight,
                     maneuver=f"inner-track slowdown to {fraction:g} at {speed:g} m/s, {direction}", **run_options)
    result.metrics.update({"initial_track_speed": initial,
                           "final_radius": result.final("radius") if len(result) else math.nan,
                           "final_speed": result.final("speed") if len(result) else math.nan})
    return result


def speed_and_steering_ramp(vehicle: VehicleLike | VehicleModel | Simulator, speed_input: float = 7.0,
                            steering_input: float = 0.1, duration: float = 30.0, *,
                            speed_ramp: tuple[float, float] = (0.0, 5.0),
                            steering_ramp: tuple[float, float] = (10.0, 5.0), model_options: ModelOptions | None = None,
                            **run_options: Any) -> SimulationResult:
    """From rest, a ramp of the speed input followed by a ramp of the steering input (Fig. 51).

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    speed_input : float
        Final mean speed input (wheel speed, or mean track speed), m/s.
    steering_input : float
        Final steering input: δ in rad (Ackermann) or σ = ΔV/V̄ (skid; + left).
    duration : float
        s.
    speed_ramp, steering_ramp : (start, duration)
        Start and length of each ramp, s.
    model_options : ModelOptions, optional
    **run_options
        See :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult
        ``metrics``: ``final_radius``, ``final_speed``, ``final_yaw_rate``.

    Notes
    -----
    The thesis drives each vehicle with such a pair of ramps (Fig. 51) and reads the steady
    turn at the end (Figs 52–53). With σ and the mean V̄, the sides run at V̄(1 ∓ σ/2).
    """
    sim = as_simulator(vehicle, model_options)
    speed_input = finite(speed_input, "speed_input")
    steering_input = finite(steering_input, "steering_input")
    (s0, s1), (d0, d1) = (_pair(speed_ramp, "speed_ramp"), _pair(steering_ramp, "steering_ramp"))
    inputs = {"steering_input": Ramp(0.0, steering_input, d0, d1),
              "mean_speed_input": Ramp(0.0, speed_input, s0, s1)}
    result = sim.run(inputs, duration, None,
                     maneuver=f"speed ramp to {speed_input:g} m/s, then steering ramp to "
                              f"{_steering_text(sim, steering_input)}", **run_options)
    if len(result):
        result.metrics.update({"final_radius": result.final("radius"), "final_speed": result.final("speed"),
                               "final_yaw_rate": result.final("r")})
    return result


def _steering_text(sim: Simulator, value: float) -> str:
    """A steering input for a label: degrees for a steer angle, σ for skid steering."""
    return sim.vehicle.steering_kind.equation(value)  # "δ = 2.254°", "σ = 0.1"


def _pair(value: Any, name: str) -> tuple[float, float]:
    try:
        start, length = value
    except (TypeError, ValueError):
        raise SpecificationError(f"{name} must be (start, duration) in s, got {value!r}") from None
    return non_negative(start, f"{name} start"), non_negative(length, f"{name} duration")


def step_steer(vehicle: VehicleLike | VehicleModel | Simulator, speed: float = 10.0, step: float | None = None,
               duration: float = 10.0, *, start: float = 1.0, ramp_time: float = 0.0,
               settle_window: float | None = None, model_options: ModelOptions | None = None,
               **run_options: Any) -> SimulationResult:
    """A step in the steering input from straight driving, at constant speed input (ISO 7401).

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    speed : float
        Initial vehicle speed, m/s; the speed input stays at its straight-driving trim value.
    step : float, optional
        Size of the step: δ in rad (Ackermann, default 0.02 rad) or σ (skid, default 0.02).
    duration : float
        s.
    start : float
        Time at which the step starts, s.
    ramp_time : float
        Rise time of the input itself, s (0: an ideal step; ISO 7401 asks for a steering-wheel
        ramp of 0.05–0.15 s).
    settle_window : float, optional
        Length of the final window that defines the steady state, s (default: the last 10 % of
        the time after the step).
    model_options : ModelOptions, optional
    **run_options
        See :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult
        ``metrics``: ``{"yaw_rate": {...}, "lateral_acceleration": {...}, "sideslip": {...}}``,
        each from :func:`step_response_metrics`, plus ``step`` and ``reference_time``.

    Notes
    -----
    ISO 7401:2011 (step input) and ISO 14791: times are measured from the instant at which the
    steering input reaches 50 % of its change, t_ref = start + ramp_time/2.
    """
    sim = as_simulator(vehicle, model_options)
    speed = positive(speed, "speed")
    if step is None:
        step = 0.02
    step = finite(step, "step")
    if step == 0:
        raise SpecificationError("step must be non-zero")
    start, ramp_time = non_negative(start, "start"), non_negative(ramp_time, "ramp_time")
    duration = positive(duration, "duration")
    if start + ramp_time >= duration:
        raise SpecificationError(f"the step (start {start:g} s + ramp {ramp_time:g} s) must end before the duration "
                                 f"{duration:g} s")
    straight = sim.trim(radius=math.inf, speed=speed)
    kind = sim.vehicle.steering_kind
    mean = float(kind.mean_speed_input(*straight.u))
    initial = float(kind.steering_input(*straight.u))
    inputs = {"steering_input": Ramp(initial, initial + step, start, ramp_time), "mean_speed_input": Constant(mean)}
    result = sim.run(inputs, duration, straight,
                     maneuver=f"step steer of {_steering_text(sim, step)} at {speed:g} m/s", **run_options)
    reference = start + 0.5 * ramp_time
    window = settle_window if settle_window is not None else 0.1 * (duration - start)
    result.metrics.update({"step": step, "reference_time": reference})
    if result.success:
        for name, key in (("yaw_rate", "r"), ("lateral_acceleration", "lateral_acceleration"),
                          ("sideslip", "sideslip")):
            result.metrics[name] = step_response_metrics(result.t, result[key], reference, step, start=start,
                                                         settle_window=window, corners=(start, start + ramp_time))
    return result


def sine_sweep(vehicle: VehicleLike | VehicleModel | Simulator, speed: float = 10.0, amplitude: float | None = None,
               duration: float = 43.0, *, low: float = 0.1, high: float = 3.0, start: float = 1.0, rate: float = 50.0,
               model_options: ModelOptions | None = None, **run_options: Any) -> SimulationResult:
    """A logarithmic sine sweep of the steering input about straight running, at constant speed
    input, and the transfer functions estimated from it (ISO 7401's frequency response, simulated).

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    speed : float
        m/s; the speed input stays at its straight-driving trim value.
    amplitude : float, optional
        Of the steering input: δ in rad (default 0.005) or σ (default 0.005).
    duration : float
        s: the sweep lasts from ``start`` to 2 s before the end.
    low, high : float
        The sweep's frequencies, Hz.
    start : float
        s.
    rate : float
        Output samples per second, Hz (at least 10 × ``high``).
    model_options : ModelOptions, optional
    **run_options
        See :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult
        ``metrics``: ``amplitude``, ``low``, ``high`` and, per response (``yaw_rate``,
        ``lateral_acceleration``, ``sideslip``, ``roll_angle`` where the model has it),
        :func:`~handling.simulate.metrics.transfer_estimate` per unit steering input from the
        whole record (the spectra's ratio). At a small amplitude it is the exact linearisation's frequency response
        (:func:`handling.stability.frequency.frequency_response`); at a larger one the
        nonlinearity shows as a gain that differs and a coherence below 1.
    """
    sim = as_simulator(vehicle, model_options)
    speed = positive(speed, "speed")
    amplitude = finite(0.005 if amplitude is None else amplitude, "amplitude")
    if amplitude == 0:
        raise SpecificationError("amplitude must be non-zero")
    low, high, rate = (positive(v, name) for v, name in ((low, "low"), (high, "high"), (rate, "rate")))
    start = non_negative(start, "start")
    sweep_time = positive(duration, "duration") - start - 2.0
    if sweep_time < 4.0 / low:
        raise SpecificationError(f"a sweep from {low:g} Hz needs at least {4.0 / low + start + 2.0:g} s (four periods "
                                 f"of its lowest frequency, the start and 2 s to settle), got a duration of {duration:g} s")
    if not low < high:
        raise SpecificationError(f"the sweep needs low < high, got {low:g} and {high:g} Hz")
    if rate < 10 * high:
        raise SpecificationError(f"the rate {rate:g} Hz must be at least ten times the highest frequency {high:g} Hz")
    straight = sim.trim(radius=math.inf, speed=speed)
    kind = sim.vehicle.steering_kind
    mean, initial = float(kind.mean_speed_input(*straight.u)), float(kind.steering_input(*straight.u))
    inputs = {"steering_input": Chirp(amplitude, low, high, sweep_time, offset=initial, start=start),
              "mean_speed_input": Constant(mean)}
    result = sim.run(inputs, start + sweep_time + 2.0, straight, rate=rate,
                     maneuver=f"sine sweep of {_steering_text(sim, amplitude)}, {low:g}-{high:g} Hz at {speed:g} m/s",
                     **run_options)
    result.metrics.update({"amplitude": amplitude, "low": low, "high": high})
    if result.success:  # the whole record: at the trim before the sweep, settled 2 s after it
        for name, key in (("yaw_rate", "r"), ("lateral_acceleration", "lateral_acceleration"), ("sideslip", "sideslip"),
                          ("roll_angle", "roll_angle")):
            if key == "roll_angle" and key not in result.outputs:
                continue
            result.metrics[name] = {k: v.tolist() for k, v in transfer_estimate(
                result.t, result["steering_input"], result[key], low, high).items()}
    return result


def table_inputs(vehicle: VehicleLike | VehicleModel | Simulator,
                 table: Mapping[str, Signal | float] | str | os.PathLike[str], duration: float | None = None, *,
                 speed: float | None = None, model_options: ModelOptions | None = None,
                 **run_options: Any) -> SimulationResult:
    """Inputs from a table (a CSV file or a mapping of names to :class:`Table`).

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    table : str, path-like or mapping
        A CSV file for :func:`read_input_table` (columns ``t`` and the model's input names, or
        ``steering_input`` and ``mean_speed_input``), or the signals themselves.
    duration : float, optional
        s; default: the last time in the table.
    speed : float, optional
        Start from straight driving at this vehicle speed (m/s); default: from rest.
    model_options : ModelOptions, optional
    **run_options
        See :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult
    """
    sim = as_simulator(vehicle, model_options)
    if isinstance(table, Mapping):
        signals = dict(table)
    else:
        columns = read_input_table(table)
        own = [n for n in sim.model.input_names if n in columns]
        handling = [n for n in HANDLING_INPUTS if n in columns]
        if len(own) == 2:
            signals = {n: columns[n] for n in own}
        elif len(handling) == 2:
            signals = {n: columns[n] for n in handling}
        else:
            raise SpecificationError(
                f"input table {str(table)!r} needs the columns {', '.join(sim.model.input_names)} or "
                f"{', '.join(HANDLING_INPUTS)} for the {sim.vehicle.name}; it has {', '.join(columns)}")
    if duration is None:
        ends = [s.times[-1] for s in signals.values() if isinstance(s, Table)]
        if not ends:
            raise SpecificationError("give the duration")
        duration = max(ends)
    initial = sim.trim(radius=math.inf, speed=positive(speed, "speed")) if speed is not None else None
    return sim.run(signals, duration, initial, maneuver="input table", **run_options)


#: Named maneuvers: CLI name -> function(vehicle, ...) -> SimulationResult.
MANEUVERS: dict[str, Callable[..., SimulationResult]] = {
    "point-turn": point_turn,
    "constant-radius": constant_radius,
    "inner-track-slowdown": inner_track_slowdown,
    "ramp": speed_and_steering_ramp,
    "step-steer": step_steer,
    "sine-sweep": sine_sweep,
    "table": table_inputs,
}
