"""Closed-loop maneuvers: a path-following driver in the model graph, one integration per run.

:func:`follow` builds the vehicle, the driver and the path into one ODE and integrates it with
CVODES. The augmented state is the model's (u, v, r, X, Y, ψ), the path coordinate s of the
vehicle's projection on the path, the steering system's output a (δ or σ) and the integral of
the speed error. With the path's position p(s), heading ψ_p(s) and curvature κ_p(s) (splines on
arc length):

* lateral error e = −(X − x_p) sin ψ_p + (Y − y_p) cos ψ_p (+ left of the path) and
  ṡ = (Ẋ cos ψ_p + Ẏ sin ψ_p)/(1 − κ_p e) (the projection follows the vehicle);
* the aim point p(s + L_a), L_a = max(V T_p, L_min), at lateral offset y_a and distance d in the
  vehicle's frame: the aimed curvature κ_c = 2 y_a/d² (pure pursuit);
* the commanded steering input k L_eq (1 + K V²) κ_c — the linear model's steady-state input for
  that curvature (docs/design.md §6; 1 + K V² held above 0.2 past an oversteerer's critical
  speed), within the steering limit (the trims' steer-angle limit, or |σ| ≤ 2: the inner side
  at rest), and ȧ = (a_c − a)/τ within the rate limit;
* the mean speed input f V_ref + k_p (V_ref − V) + k_i ∫(V_ref − V) dt, f the straight-driving
  ratio of speed input to speed at V_ref (from the trim), V signed by u (reverse is negative);
  held ≥ 0 — the driver brakes at most to a standstill of the wheels or tracks, never drives in
  reverse to follow a forward path — with the integral held meanwhile (no wind-up).

Beyond the path's end the aim point continues the path at its final curvature (a circle stays a
circle), so that it never closes in on the end point. The run starts in the straight-driving trim
at the path's start and ends when s reaches the end of the path (or at the time limit); the
splines are built only as far as the run can reach (:func:`reach_of`). :func:`course_metrics`
checks the footprint against the lanes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Mapping
from typing import Any

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .. import interrupts
from ..errors import SpecificationError
from ..model import LinearCriteria, ModelOptions, VehicleModel
from ..numbers import positive
from ..trim import TrimResult
from ..typing import FloatArray
from ..vehicle import Vehicle
from ..vehicle.files import VehicleLike
from .courses import Course, Path
from .driver import PreviewDriver, load_driver
from .options import MAX_DURATION
from .metrics import roll_metrics
from .result import SimulationResult
from .simulator import Simulator, as_simulator

#: the integration's tolerances and the output rate, Hz
TOLERANCE, RATE = 1e-8, 100.0
#: extra time beyond the path's length at its speeds (or the reference speed), s
TIME_MARGIN = 5.0
#: the stretch at a path's end whose mean curvature the preview continues with beyond the end, m
END_STRETCH = 5.0

#: the driver's states after the model's: how far along the path, the steering system's output
#: (the steering input it applies) and the speed error's integral
DRIVER_STATES = ("path_progress", "steering_input", "speed_integral")


def _spline(name: str, s: ArrayLike, values: ArrayLike) -> ca.Function:
    """The cubic interpolating (not-a-knot) B-spline of ``values`` on ``s``, as a Function of s.

    Its coefficients come from SciPy (a banded solve, linear in the samples) and CasADi evaluates
    it: the same spline as ``casadi.interpolant(..., "bspline", ...)``, whose own fit took 13 s for
    the 144 000 samples of a 36 km path (and ignored Ctrl-C meanwhile)."""
    from scipy.interpolate import make_interp_spline  # here: SciPy's import costs a command that needs no path 0.3-0.7 s

    fit = make_interp_spline(np.asarray(s, dtype=float), np.asarray(values, dtype=float), k=3)
    x = ca.MX.sym("s")
    return ca.Function(name, [x], [ca.bspline(x, ca.DM(fit.c), [fit.t.tolist()], [3], 1, {})])


def _end_curvature(path: Path) -> float:
    """The path's curvature over its last metres (the turn it continues with beyond its end)."""
    back = min(END_STRETCH, 0.5 * path.length)
    return float((path.heading[-1] - np.interp(path.length - back, path.s, path.heading)) / back)


def _beyond(x_end: ca.MX, y_end: ca.MX, heading_end: ca.MX, curvature_end: float, b: ca.MX) -> tuple[ca.MX, ca.MX]:
    """The point ``b`` (≥ 0, symbolic) beyond the end of a path that continues at its end's
    curvature: straight on, or round the circle of that curvature."""
    if abs(curvature_end) < 1e-9:
        return x_end + b * ca.cos(heading_end), y_end + b * ca.sin(heading_end)
    turned = heading_end + curvature_end * b
    return (x_end + (ca.sin(turned) - ca.sin(heading_end)) / curvature_end,
            y_end - (ca.cos(turned) - ca.cos(heading_end)) / curvature_end)


def reach_of(speed: float, duration: float, driver: PreviewDriver) -> float:
    """The farthest along a path that a run of ``duration`` s at about ``speed`` m/s can need: the
    distance at 1.5 × the speed plus the driver's preview there (m); the splines are built over
    no more (a circle of 100 km is not built whole for a 5 s run)."""
    fast = 1.5 * speed
    return fast * duration + max(fast * driver.preview_time, driver.minimum_preview) + 10.0


def _closed_loop(sim: Simulator, course: Course, driver: PreviewDriver, speed: float,
                 built: float) -> tuple[dict[str, ca.MX], ca.Function, TrimResult]:
    """The augmented ODE ``(xa, p) -> xdot`` and the inputs ``(xa, p) -> u`` of one run, the path
    built up to arc length ``built`` (m)."""
    model, vehicle = sim.model, sim.vehicle
    kind = vehicle.steering_kind
    path = course.path
    linear = LinearCriteria.static(vehicle)
    straight = sim.trim(radius=math.inf, speed=speed)
    ratio = float(straight.solution()[2]["mean_speed_input"]) / speed
    keep = path.s <= built
    keep[: np.searchsorted(path.s, built, side="right") + 1] = True  # one sample past ``built``
    s_built = path.s[keep]
    end = float(s_built[-1])
    x_of, y_of = _spline("path_x", s_built, path.x[keep]), _spline("path_y", s_built, path.y[keep])
    heading_of = _spline("path_heading", s_built, path.heading[keep])
    curvature_of = _spline("path_k", s_built, path.curvature[keep])
    speed_of = _spline("path_speed", s_built, path.speed[keep]) if path.speed is not None else None
    names = model.state_names
    n = len(names)
    xa = ca.MX.sym("xa", n + len(DRIVER_STATES))
    p = ca.MX.sym("p", len(sim.p))
    x, s, a, integral = xa[:n], xa[n], xa[n + 1], xa[n + 2]
    u, v, psi = x[names.index("u")], x[names.index("v")], x[names.index("psi")]
    X, Y = x[names.index("X")], x[names.index("Y")]
    V = ca.sqrt(u * u + v * v + 1e-12)
    forward = ca.if_else(u >= 0, V, -V)  # the speed along the vehicle's heading: reverse is negative
    inside = ca.fmin(ca.fmax(s, 0.0), end)
    heading_p = heading_of(inside)
    error = -(X - x_of(inside)) * ca.sin(heading_p) + (Y - y_of(inside)) * ca.cos(heading_p)
    reach = ca.fmax(V * driver.preview_time, driver.minimum_preview)
    aim = ca.fmin(inside + reach, end)
    # beyond its end the path continues at its final curvature (a circle stays a circle, a straight
    # run-out straight): the aim point never closes in on the end point, whose nearness would make
    # the pure-pursuit curvature 2 y_a/d² grow without bound
    x_aim, y_aim = _beyond(x_of(aim), y_of(aim), heading_of(aim), _end_curvature(path) if end == path.length
                           else 0.0, ca.fmax(inside + reach - end, 0.0))
    dx, dy = x_aim - X, y_aim - Y
    lateral = -dx * ca.sin(psi) + dy * ca.cos(psi)
    aimed = 2 * lateral / ca.fmax(dx * dx + dy * dy, 1e-6)
    gain = linear.equivalent_wheelbase * ca.fmax(1 + linear.stability_factor * V * V, 0.2)
    limit = kind.steering_limit(sim.trim_options.max_steer_angle)
    command = ca.fmin(ca.fmax(driver.steering_gain * gain * aimed, -limit), limit)
    rate = driver.steering_rate_limit(kind)
    steer_rate = ca.fmin(ca.fmax((command - a) / driver.steering_time_constant, -rate), rate)
    reference = speed_of(inside) if speed_of is not None else speed
    speed_error = reference - forward
    wanted = ratio * reference + driver.speed_gain * speed_error + driver.speed_integral_gain * integral
    # the driver brakes at most to a standstill of the wheels or tracks (mean speed input 0): it
    # never selects reverse drive to follow a forward path; while braking that hard the integral
    # holds (no wind-up)
    mean = ca.fmax(wanted, 0.0)
    integrating = ca.if_else(ca.logic_and(wanted <= 0, speed_error < 0), 0.0, speed_error)
    inputs = ca.vertcat(*kind.inputs(a, mean))
    xdot = model.f(x, inputs, p)
    xdot_X, xdot_Y = xdot[names.index("X")], xdot[names.index("Y")]
    s_dot = (xdot_X * ca.cos(heading_p) + xdot_Y * ca.sin(heading_p)) / ca.fmax(
        1 - curvature_of(inside) * error, 0.2)
    ode = ca.vertcat(xdot, s_dot, steer_rate, integrating)
    extras = ca.Function("extras", [xa, p], [inputs, error, command, reference], ["xa", "p"],
                         ["u", "path_error", "steering_command", "speed_reference"])
    return {"x": xa, "p": p, "ode": ode}, extras, straight


def path_time(path: Path, speed: float) -> float:
    """Time to drive ``path`` at its own speeds (or at ``speed`` where it has none), s."""
    if path.speed is None:
        return path.length / speed
    ds = np.diff(path.s)
    return float(np.sum(ds / (0.5 * (path.speed[1:] + path.speed[:-1]))))


def run_duration(path_time: float, duration: float | None, rate: float) -> float:
    """A closed-loop run's duration, s: ``duration``, or by default ``path_time`` plus
    :data:`TIME_MARGIN`; refused beyond the simulator's :data:`~handling.simulate.options.MAX_DURATION`
    or a million output samples."""
    if duration is None:
        duration = path_time + TIME_MARGIN
        if not duration <= MAX_DURATION:  # an infinite one too
            raise SpecificationError(f"driving the whole path takes {duration:.6g} s, longer than the "
                                     f"{MAX_DURATION:g} s one simulation may take; give a shorter --duration (or a "
                                     "shorter path, or drive it faster)")
    duration = positive(duration, "duration")
    if duration > MAX_DURATION:
        raise SpecificationError(f"a closed-loop run of {duration:.6g} s is longer than the {MAX_DURATION:g} s one "
                                 "simulation may take; give a shorter --duration")
    if duration * rate > 1e6:
        raise SpecificationError(f"{duration:g} s at {rate:g} Hz is more than a million samples; lower --rate "
                                 "or give a shorter --duration")
    return duration


def follow(vehicle: VehicleLike | VehicleModel | Simulator, course: Course, speed: float, *,
           driver: PreviewDriver | str | os.PathLike[str] = "preview", duration: float | None = None,
           rate: float = RATE, to_end: bool = True, model_options: ModelOptions | None = None) -> SimulationResult:
    """Drive ``course`` in closed loop from straight driving at ``speed`` (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    course : Course
        :mod:`handling.simulate.courses`.
    speed : float
        Entry (and reference) speed, m/s; a path with its own speeds overrides the reference.
    driver : PreviewDriver, str or path-like
        :func:`~handling.simulate.driver.load_driver`.
    duration : float, optional
        s; default the time to drive the path at its speeds (or at ``speed``) plus
        :data:`TIME_MARGIN`. The path is built only as far as a run of this length can reach
        (:func:`reach_of`).
    rate : float
        Output samples per second.
    to_end : bool
        The run succeeds only if it reaches the end of the path (True), or also if it drives the
        whole ``duration`` without reaching it (False: a circle driven for a time).

    Returns
    -------
    SimulationResult
        States, the inputs applied, every model output plus ``path_progress``, ``path_error``,
        ``steering_command`` and ``speed_reference``; ``metrics`` from :func:`course_metrics`.
    """
    sim = as_simulator(vehicle, model_options)
    speed, rate = positive(speed, "speed"), positive(rate, "rate")
    driver = load_driver(driver)
    path = course.path
    duration = run_duration(path_time(path, speed), duration, rate)
    fastest = max(speed, float(np.max(path.speed))) if path.speed is not None else speed
    dae, extras, straight = _closed_loop(sim, course, driver, speed, reach_of(fastest, duration, driver))
    kind = sim.vehicle.steering_kind
    names = sim.model.state_names
    n = len(names)
    start = straight.x
    start[[names.index("X"), names.index("Y"), names.index("psi")]] = path.x[0], path.y[0], path.heading[0]
    x0 = np.concatenate([start, [0.0, float(kind.steering_input(*straight.u)), 0.0]])
    times = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    rows = [x0]  # the states at the output times
    message, success = "", True
    chunk = 1.0  # s: integrated piece by piece, so that a failure keeps what was finished
    integrators = {}
    k = 0
    while k < len(times) - 1:
        stop = min(k + int(round(chunk * rate)), len(times) - 1)
        grid = times[k:stop + 1] - times[k]
        key = len(grid)
        if key not in integrators:
            integrators[key] = ca.integrator("closed_loop", "cvodes", dae, 0.0, grid[1:].tolist(),
                                             {"abstol": TOLERANCE, "reltol": TOLERANCE, "max_num_steps": 100000,
                                              "disable_internal_warnings": True, "show_eval_warnings": False})
        with interrupts.solver_call() as call:
            out = integrators[key](x0=rows[-1], p=sim.p)
        if call.failed:
            success, message = False, f"the integration failed at t = {times[k]:.3f} s ({str(call.error).splitlines()[0]})"
            break
        piece = np.array(out["xf"]).T
        if not np.all(np.isfinite(piece)):
            success, message = False, f"the states became non-finite after t = {times[k]:.3f} s"
            break
        rows.extend(piece)
        k = stop
        if piece[-1, n] >= path.length - 1e-9:
            break
    states = np.array(rows)
    ends = np.flatnonzero(states[:, n] >= path.length - 1e-9)
    if ends.size:
        states = states[: ends[0] + 1]
    count = len(states)
    t = times[:count]
    parameters = np.tile(sim.p[:, None], count)
    applied, error, command, reference = (np.array(v) for v in extras.map(count)(states.T, parameters))
    y = np.array(sim.model.outputs.map(count)(states[:, :n].T, applied, parameters))
    end = sim.validity_end(y, t)  # the model's load transfer: a lifted wheel (rigid) or rollover (roll model)
    if end is not None:
        count = end[0] + 1
        states, t, applied, error, command, reference, y = (states[:count], t[:count], applied[:, :count],
                                                            error[..., :count], command[..., :count],
                                                            reference[..., :count], y[:, :count])
        success, message = False, f"{course.name} at {speed:g} m/s with the {driver.name} driver: {end[1]}"
    outputs = {name: y[i] for i, name in enumerate(sim.model.output_names)}
    # the steering input is the steering system's output a: the same number as the model's output
    # wherever the mean speed input is positive, and still defined when a skid steerer brakes both
    # sides to a standstill (σ = ΔV/V̄ is 0/0 there)
    outputs.update(steering_input=states[:, n + 1], path_progress=states[:, n], path_error=error.ravel(),
                   steering_command=command.ravel(), speed_reference=reference.ravel())
    reached = bool(ends.size) and end is None
    if success and not reached and not to_end:
        message = (f"drove {t[-1]:.2f} s of {course.name} at {speed:g} m/s with the {driver.name} driver (s = "
                   f"{states[-1, n]:.1f} m)")
    elif success and not reached:
        success, message = False, (f"the end of the path was not reached in {duration:g} s (s = "
                                   f"{states[-1, n]:.1f} of {path.length:.1f} m)")
    elif success:
        message = f"drove {course.name} at {speed:g} m/s with the {driver.name} driver in {t[-1]:.2f} s"
    result = SimulationResult(
        success, message, sim.vehicle.name, f"{course.name}, {driver.name} driver, {speed:g} m/s", t,
        {name: states[:, i] for i, name in enumerate(names)},
        {name: applied[i] for i, name in enumerate(sim.model.input_names)}, outputs,
        stop_time=None if success else float(t[-1]), contact_names=list(sim.model.contact_names),
        steering=sim.vehicle.steering)
    result.metrics.update(course_metrics(result, course, sim.vehicle))
    return result


def footprint(x: FloatArray, y: FloatArray, heading: FloatArray, length: float, width: float,
              per_side: int = 9) -> tuple[FloatArray, FloatArray]:
    """Points along the outline of a length × width rectangle centred at (x, y), for every sample:
    arrays (samples, points) of X and Y."""
    edge = np.linspace(-0.5, 0.5, per_side)
    local = np.concatenate([np.c_[edge * length, np.full(per_side, width / 2)],
                            np.c_[edge * length, np.full(per_side, -width / 2)],
                            np.c_[np.full(per_side, length / 2), edge * width],
                            np.c_[np.full(per_side, -length / 2), edge * width]])
    c, s = np.cos(heading)[:, None], np.sin(heading)[:, None]
    X = x[:, None] + c * local[None, :, 0] - s * local[None, :, 1]
    Y = y[:, None] + s * local[None, :, 0] + c * local[None, :, 1]
    return X, Y


def course_metrics(result: SimulationResult, course: Course, vehicle: Vehicle) -> dict[str, Any]:
    """``passed`` (the run reached the end and the footprint stayed in every lane),
    ``boundary_violations`` (per lane touched: when first, which side and how far, m),
    ``max_path_error`` (m, from the reference path, over the lanes' stretch of a course),
    ``max_yaw_rate`` (rad/s), ``max_lateral_acceleration`` (the body-axis a_y = v̇ + u r, m/s²),
    ``max_sideslip`` (rad), ``steering_effort`` (RMS rate of the steering input, rad/s or 1/s),
    ``powertrain_limited`` (s: how long the engine or the steering drive gave less drive force
    than the governors asked for; None for a vehicle without a powertrain) and, with a roll model,
    ``max_ltr``, ``max_roll_angle`` and ``wheel_lift`` (:func:`~handling.simulate.metrics.roll_metrics`)."""
    states, outputs = result.states, result.outputs
    violations = []
    if course.lanes:
        hull = vehicle.hull
        if hull.overall_length is None or hull.overall_width is None:
            raise SpecificationError(f"the {vehicle.name}'s file has no footprint: a course needs [hull] "
                                     "overall_length and overall_width (m)")
        X, Y = footprint(states["X"], states["Y"], states["psi"], hull.overall_length, hull.overall_width)
        for lane in course.lanes:
            inside = (X >= lane.start) & (X <= lane.end)
            over_left = np.where(inside, Y - lane.left, -np.inf).max(axis=1)
            over_right = np.where(inside, lane.right - Y, -np.inf).max(axis=1)
            depth = np.maximum(over_left, over_right)
            hits = np.flatnonzero(depth > 0)
            if hits.size:
                k = hits[0]
                violations.append({"lane": lane.name, "time": float(result.t[k]),
                                   "side": "left" if over_left[hits].max() >= over_right[hits].max() else "right",
                                   "depth": float(depth[hits].max())})
    t = result.t
    effort = float(np.sqrt(np.mean(np.gradient(outputs["steering_input"], t) ** 2))) if len(t) > 2 else math.nan
    error = np.abs(outputs["path_error"])
    if course.lanes:  # the error that matters: between the first lane's start and the last lane's end
        within = (states["X"] >= course.lanes[0].start) & (states["X"] <= course.lanes[-1].end)
        error = error[within] if within.any() else error
    return {"passed": bool(result.success and not violations), "boundary_violations": violations,
            "max_path_error": float(np.max(error)) if error.size else math.nan,
            "max_yaw_rate": float(np.max(np.abs(states["r"]))),
            "max_lateral_acceleration": float(np.max(np.abs(outputs["lateral_acceleration"]))),
            "max_sideslip": float(np.max(np.abs(outputs["sideslip"]))), "steering_effort": effort,
            "powertrain_limited": _limited_time(t, outputs), **roll_metrics(t, outputs, result.contact_names)}


def _limited_time(t: FloatArray, outputs: Mapping[str, FloatArray]) -> float | None:
    """How long the drive was limited by the powertrain (``drive_power_fraction`` < 1), s."""
    if "drive_power_fraction" not in outputs:
        return None
    limited = np.asarray(outputs["drive_power_fraction"]) < 1 - 1e-9
    return float(np.sum(np.diff(t)[limited[1:]])) if len(t) > 1 else 0.0


def find_max_speed(vehicle: VehicleLike | VehicleModel | Simulator, course_of: Course | Callable[[Vehicle], Course], *,
                   driver: PreviewDriver | str | os.PathLike[str] = "preview", low: float = 2.0, high: float = 40.0,
                   tolerance: float = 0.1, scan: tuple[float, ...] | None = None,
                   model_options: ModelOptions | None = None, progress: bool | None = False) -> dict[str, Any]:
    """The highest entry speed at which ``course_of(vehicle)`` is passed, by bisection on the speed.

    ``course_of`` is a Course (or a function of the vehicle returning one). Returns ``max_speed``
    (m/s; None if not even ``low`` passes), the speeds tried with their outcomes, and the run at
    ``max_speed``. ``progress``: a bar on stderr over the runs (None: when stderr is a terminal).
    """
    sim = as_simulator(vehicle, model_options)
    course = course_of if isinstance(course_of, Course) else course_of(sim.vehicle)
    high = _highest_straight_speed(sim, low, high, tolerance)
    if scan:
        scan = tuple(v for v in scan if v <= high) or (low,)
    return highest_passing(lambda v, best: follow(sim, course, v, driver=driver), low, high, tolerance, scan=scan,
                           progress=progress)


def _highest_straight_speed(sim: Simulator, low: float, high: float, tolerance: float) -> float:
    """``high``, or where the vehicle has no straight steady state at ``high`` (its powertrain's
    top speed lies below), the highest entry speed that has one, by bisection to ``tolerance``:
    a course is entered from straight driving."""
    def straight(v: float) -> bool:
        return sim.trimmer.solve(radius=math.inf, speed=v).success

    if straight(high) or not straight(low):
        return high
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        low, high = (middle, high) if straight(middle) else (low, middle)
    return low


def highest_passing(trial: Callable[[float, SimulationResult | None], SimulationResult], low: float, high: float,
                    tolerance: float, try_high: bool = True, scan: tuple[float, ...] | None = None,
                    progress: bool | None = False) -> dict[str, Any]:
    """The highest entry speed that passes: ``trial(speed, best)`` runs the course (``best``: the
    fastest passing run so far, a warm start) and returns a run whose ``metrics["passed"]``
    decides. Without ``scan``, bisection from ``low`` (None when it does not pass) to ``high``
    (returned when it passes, ``try_high``). With ``scan`` (increasing speeds), every scan speed is
    run first — passing need not be monotone in speed — and the bisection refines between the
    highest passing one and the next. ``at_bound`` says the highest speed tried passed; every speed
    tried is listed with its outcome. ``progress``: a bar on stderr over the runs (about as many as
    the scan and the bisection's halvings; None: when stderr is a terminal)."""
    from ..trim.engine import progress_bar

    tried: list[dict[str, Any]] = []
    halvings = math.ceil(math.log2(max((high - low) / tolerance, 1.0)))
    bar = progress_bar(len(scan or ()) + 2 + halvings, progress, "runs")

    def passes(v: float, best: SimulationResult | None = None) -> SimulationResult:
        run = trial(v, best)
        tried.append({"speed": float(v), "passed": bool(run.metrics["passed"])})
        bar.update(1)
        return run

    try:
        return _highest_passing(passes, tried, low, high, tolerance, try_high, scan)
    finally:
        bar.close()


def _highest_passing(passes: Callable[..., SimulationResult], tried: list, low: float, high: float, tolerance: float,
                     try_high: bool, scan: tuple[float, ...] | None) -> dict[str, Any]:
    """:func:`highest_passing` with ``passes(speed, best)`` the trial that records each speed."""
    if scan:
        runs = []
        best = None
        for v in scan:
            run = passes(v, best)
            runs.append(run)
            if run.metrics["passed"]:
                best = run
        passing = [k for k, run in enumerate(runs) if run.metrics["passed"]]
        if not passing:
            return {"max_speed": None, "tried": tried, "run": runs[0], "at_bound": False}
        k = passing[-1]
        if k == len(scan) - 1:
            return {"max_speed": float(scan[k]), "tried": tried, "run": runs[k], "at_bound": True}
        low, high, best = scan[k], scan[k + 1], runs[k]
    else:
        best = passes(low)
        if not best.metrics["passed"]:
            return {"max_speed": None, "tried": tried, "run": best, "at_bound": False}
        if try_high:
            top = passes(high, best)
            if top.metrics["passed"]:
                return {"max_speed": high, "tried": tried, "run": top, "at_bound": True}
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        run = passes(middle, best)
        if run.metrics["passed"]:
            low, best = middle, run
        else:
            high = middle
    return {"max_speed": float(low), "tried": tried, "run": best, "at_bound": False}
