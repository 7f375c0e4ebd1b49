"""``handling simulate``: time simulation of a named maneuver, to CSV and a response plot."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SpecificationError
from ..simulate import MANEUVERS, SimulationOptions, simulator
from ..simulate import courses
from ..simulate.simulator import check_steering
from ..vehicle import ACKERMANN, SKID, steering_kind
from ..report.figures import check_figure_path
from ..report.text import UNDEFINED, json_safe, number, tidy_values
from ..units import to_shown
from ..tabular import stack_tables, write_csv
from .arguments import (add_vehicle_argument, add_vehicle_options, finite_number, non_negative_number, one_or_list,
                        positive_number, progress, vehicles_from_args)

if TYPE_CHECKING:
    from collections.abc import Mapping
    from typing import Any
    from ..simulate import SimulationResult
    from ..vehicle import Vehicle

#: maneuver -> options it uses (beyond --vehicle, --duration and the output options)
_USES = {
    "point-turn": {"track_speed_left", "track_speed_right", "wheel_speed_left", "wheel_speed_right", "ramp_time"},
    "constant-radius": {"radius", "speed", "start", "transition"},
    "inner-track-slowdown": {"speed", "start", "slowdown_time", "fraction", "direction"},
    "ramp": {"track_speed", "wheel_speed", "speed", "steer_angle", "sigma", "speed_ramp", "steering_ramp"},
    "step-steer": {"speed", "step_angle", "step_sigma", "start", "ramp_time"},
    "sine-sweep": {"speed", "amplitude", "frequency", "start"},
    "table": {"input_table", "speed"},
}
_OPTIONAL = ("radius", "speed", "track_speed", "wheel_speed", "step_angle", "step_sigma", "steer_angle", "sigma",
             "amplitude", "frequency",
             "start", "transition", "ramp_time", "slowdown_time", "fraction", "direction", "speed_ramp",
             "steering_ramp", "input_table", "track_speed_left", "track_speed_right", "wheel_speed_left",
             "wheel_speed_right")
#: a skid steerer's side speeds (a point turn's: equal and opposite, as trim takes them)
_SIDES = ("track_speed_left", "track_speed_right", "wheel_speed_left", "wheel_speed_right")
#: closed-loop maneuvers and the options they use
CLOSED_LOOP = {"lane-change": {"course", "speed", "mirror"}, "path": {"path_file", "speed"},
               "circle": {"radius", "speed"}}
COURSES = {"iso3888-1": courses.iso3888_1, "iso3888-2": courses.iso3888_2}
#: the steering options, by what they hold: the step of a step steer, the final input of the ramp
_STEERING = {"step_angle": ACKERMANN.step_option, "step_sigma": SKID.step_option, "steer_angle": ACKERMANN.option,
             "sigma": SKID.option}


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the ``simulate`` parser to the CLI's sub-parsers.

    Parameters
    ----------
    sub : argparse._SubParsersAction
        The ``handling`` command's sub-parsers.
    """
    parser = sub.add_parser(
        "simulate", help="time simulation of a maneuver (CSV and response plot)",
        description="Integrate the vehicle model through a named maneuver and write the time histories "
                    "(CSV) and a response figure (PNG). SI units, except the steer angles of Ackermann vehicles, "
                    "which are in degrees here (--step-angle, --steer-angle); skid steerers take sigma "
                    "(--step-sigma, --sigma).")
    add_vehicle_argument(parser)
    parser.add_argument("--maneuver", required=True, choices=sorted([*MANEUVERS, *CLOSED_LOOP]),
                        help="open loop: point-turn (skid steerers), constant-radius, inner-track-slowdown (skid), "
                             "ramp (speed ramp, then steering ramp, from rest), step-steer, table (inputs from CSV); "
                             "closed loop (a driver follows a path): lane-change (--course), path (--path FILE), "
                             "circle (--radius)")
    parser.add_argument("--course", choices=sorted(COURSES), help="lane-change: iso3888-1 (double lane change) or "
                        "iso3888-2 (obstacle avoidance), scaled with the vehicle's overall width")
    parser.add_argument("--path", dest="path_file", metavar="FILE",
                        help="path: CSV with columns X, Y (m) and optionally speed (m/s)")
    parser.add_argument("--driver", default="preview",
                        help="closed loop: preview (the shipped preview driver), a driver file (TOML; see README), "
                             "or optimal (the model-predictive driver whose horizon is the whole course, within "
                             "the preview driver's steering limits)")
    parser.add_argument("--mirror", action="store_true", help="lane-change: the mirror-image course (right first)")
    parser.add_argument("--find-max-speed", action="store_true",
                        help="lane-change, path: the highest entry speed at which the course is passed (bisection)")
    parser.add_argument("--duration", type=positive_number, help="simulated time, s (default: the maneuver's)")
    parser.add_argument("--amplitude", type=finite_number,
                        help="sine-sweep: the steering input's amplitude, degrees of steer angle (Ackermann) or sigma "
                             "(skid steerers; default 0.005 rad, or 0.005)")
    parser.add_argument("--frequency", metavar="LOW:HIGH",
                        help="sine-sweep: the sweep's frequencies, Hz (default 0.1:3)")
    parser.add_argument("--rate", type=positive_number, default=100.0, help="output sample rate, Hz (default 100)")
    parser.add_argument("--radius", type=finite_number, help="constant-radius: turn radius, m (+ left, - right)")
    parser.add_argument("--speed", type=positive_number,
                        help="vehicle speed, m/s (constant-radius, inner-track-slowdown and step-steer start at "
                             "straight driving at this speed; ramp: reach about this speed)")
    parser.add_argument("--track-speed", type=positive_number,
                        help="tracked vehicles: mean track speed (V_left + V_right)/2, m/s (ramp: the final one)")
    parser.add_argument("--wheel-speed", type=positive_number,
                        help="wheeled vehicles: wheel peripheral speed (Ackermann) or mean of both sides (skid), m/s "
                             "(ramp: the final one)")
    for side in ("left", "right"):
        parser.add_argument(f"--track-speed-{side}", type=finite_number,
                            help=f"point-turn, tracked vehicles: the {side} track's speed, m/s (both sides, equal and "
                                 "opposite: -7 and 7 turns left; default -7 and 7)")
        parser.add_argument(f"--wheel-speed-{side}", type=finite_number,
                            help=f"point-turn, skid-steered wheeled vehicles: the {side} side's wheel speed, m/s")
    parser.add_argument(f"--{ACKERMANN.step_option}", dest="step_angle", type=finite_number, metavar="DEG",
                        help="step-steer, Ackermann vehicles: size of the steer-angle step, degrees (default 1.146)")
    parser.add_argument(f"--{SKID.step_option}", dest="step_sigma", type=finite_number, metavar="SIGMA",
                        help="step-steer, skid steerers: size of the sigma step (default 0.02)")
    parser.add_argument(f"--{ACKERMANN.option}", dest="steer_angle", type=finite_number, metavar="DEG",
                        help="ramp, Ackermann vehicles: final steer angle, degrees")
    parser.add_argument(f"--{SKID.option}", dest="sigma", type=finite_number, metavar="SIGMA",
                        help="ramp, skid steerers: final sigma")
    parser.add_argument("--step", dest="old_step", help=argparse.SUPPRESS)
    parser.add_argument("--steering-input", dest="old_steering_input", help=argparse.SUPPRESS)
    parser.add_argument("--direction", choices=("left", "right"), help="turn direction (default left)")
    parser.add_argument("--start", type=non_negative_number,
                        help="time at which the input change starts, s (default 1)")
    parser.add_argument("--transition", type=non_negative_number,
                        help="constant-radius: time to ramp from straight to turn inputs, s (default 1; 0 = step)")
    parser.add_argument("--ramp-time", type=non_negative_number,
                        help="step-steer: rise time of the step, s (default 0); point-turn: spin-up time, s")
    parser.add_argument("--slowdown-time", type=non_negative_number,
                        help="inner-track-slowdown: length of the slowdown, s (3)")
    parser.add_argument("--fraction", type=finite_number, help="inner-track-slowdown: final inner speed fraction (0.5)")
    parser.add_argument("--speed-ramp", type=_pair, metavar="START,LENGTH",
                        help="ramp: start and length of the speed ramp, s (default 0,5)")
    parser.add_argument("--steering-ramp", type=_pair, metavar="START,LENGTH",
                        help="ramp: start and length of the steering ramp, s (default 10,5)")
    parser.add_argument("--input-table", metavar="FILE",
                        help="table: CSV with a column t (s) and one column per input (SI: m/s, rad, sigma)")
    # the old names, whose meaning differed from the same option of other commands: refused with the new
    parser.add_argument("--table", dest="old_table", help=argparse.SUPPRESS)
    parser.add_argument("--method", choices=("cvodes", "rk", "collocation"), default="cvodes",
                        help="integrator: cvodes (variable-step BDF, default), rk (fixed-step RK4), "
                             "collocation (fixed-step implicit Radau)")
    parser.add_argument("--integrator-tolerance", type=positive_number,
                        help="cvodes relative and absolute tolerance (default 1e-10)")
    parser.add_argument("--tolerance", dest="old_tolerance", help=argparse.SUPPRESS)
    parser.add_argument("--step-size", type=positive_number, help="fixed-step methods: step, s (default 0.001)")
    parser.add_argument("--csv", metavar="FILE", help="write the time histories as CSV to FILE (- for standard output)")
    parser.add_argument("--plot", metavar="FILE", help="write the response figure to FILE (PNG)")
    parser.add_argument("--json", action="store_true", help="print the summary as JSON")
    add_vehicle_options(parser)
    parser.set_defaults(func=run)


def _pair(text: str) -> tuple[float, float]:
    parts = text.split(",")
    try:
        values = tuple(float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be START,LENGTH in s") from None
    if len(values) != 2 or not all(math.isfinite(v) and v >= 0 for v in values):
        raise argparse.ArgumentTypeError(f"{text!r} must be two non-negative numbers START,LENGTH in s")
    return values


def _maneuver_arguments(args: argparse.Namespace, vehicle: Vehicle) -> dict[str, Any]:
    """The keyword arguments of the maneuver function, in SI."""
    maneuver = args.maneuver
    kind = vehicle.steering_kind
    if args.old_step is not None:
        raise SpecificationError(f"--step is not an option any more: its unit changed with the vehicle. The "
                                 f"{vehicle.name} is {kind.name}-steered: give --{kind.step_option} "
                                 f"({kind.quantity} {kind.symbol} in {kind.display_unit})")
    if args.old_steering_input is not None:
        raise SpecificationError(f"--steering-input is not an option any more: its unit changed with the vehicle. "
                                 f"The {vehicle.name} is {kind.name}-steered: give --{kind.option} "
                                 f"({kind.quantity} {kind.symbol} in {kind.display_unit})")
    for name, option in _STEERING.items():
        if getattr(args, name) is not None:
            kind.check_option(option)
            check_steering(kind, kind.from_display(getattr(args, name)), f"--{option} {getattr(args, name):g}")
    given = {name for name in _OPTIONAL if getattr(args, name) is not None}
    unused = sorted(given - _USES[maneuver])
    if maneuver == "point-turn" and not kind.point_turn:
        raise SpecificationError(f"the {vehicle.name} is Ackermann-steered; a point turn needs a skid steerer "
                                 "(SSWV, 6RWTV, 8RWTV, 10RWTV)")
    if maneuver == "point-turn" and {"track_speed", "wheel_speed", "direction"} & given:
        flags = " and ".join("--" + n.replace("_", "-") for n in vehicle.input_names) if not kind.steers_wheels \
            else "--track-speed-left and --track-speed-right"
        raise SpecificationError(f"a point turn holds the sides at equal and opposite speeds: give {flags} (e.g. -7 "
                                 "and 7 turns left), as in trim; --track-speed/--wheel-speed is the mean speed, 0 in "
                                 "a point turn")
    if unused:
        raise SpecificationError(
            f"--{unused[0].replace('_', '-')} does not apply to the {maneuver} maneuver; it takes "
            + ", ".join("--" + u.replace("_", "-") for u in sorted(_USES[maneuver])))
    tracked = vehicle.contact == "track"
    if args.track_speed is not None and not tracked:
        raise SpecificationError(f"the {vehicle.name} has no tracks; use --wheel-speed")
    if args.wheel_speed is not None and tracked:
        raise SpecificationError(f"the {vehicle.name} is tracked; use --track-speed")
    peripheral = args.track_speed if args.track_speed is not None else args.wheel_speed
    kwargs: dict = {}
    if args.duration is not None:
        kwargs["duration"] = args.duration
    if maneuver == "point-turn":
        kwargs.update(_point_turn_sides(args, vehicle))
    elif maneuver == "ramp":
        if peripheral is not None and args.speed is not None:
            raise SpecificationError("give either --speed (vehicle speed) or the final --track-speed/--wheel-speed")
        if peripheral is not None:
            kwargs["speed_input"] = peripheral
        final = args.steer_angle if args.steer_angle is not None else args.sigma
        if final is not None:
            kwargs["steering_input"] = kind.from_display(final)
        if args.speed_ramp is not None:
            kwargs["speed_ramp"] = args.speed_ramp
        if args.steering_ramp is not None:
            kwargs["steering_ramp"] = args.steering_ramp
    elif maneuver == "step-steer":
        step = args.step_angle if args.step_angle is not None else args.step_sigma
        if step is not None:
            kwargs["step"] = kind.from_display(step)
    elif maneuver == "sine-sweep":
        if args.amplitude is not None:
            kwargs["amplitude"] = kind.from_display(args.amplitude)
        if args.frequency is not None:
            pieces = args.frequency.split(":")
            try:
                kwargs["low"], kwargs["high"] = (float(p) for p in pieces)
            except ValueError:
                raise SpecificationError(f"--frequency {args.frequency!r}: give the sweep as LOW:HIGH in Hz "
                                         "(e.g. 0.1:3)") from None
    elif maneuver == "table":
        if args.input_table is None:
            raise SpecificationError("the table maneuver needs --input-table FILE")
        kwargs["table"] = args.input_table
    for name in ("radius", "start", "transition", "ramp_time", "slowdown_time", "fraction", "direction"):
        if getattr(args, name) is not None:
            kwargs[name] = getattr(args, name)
    if args.speed is not None and maneuver != "ramp":
        kwargs["speed"] = args.speed
    return kwargs


def _point_turn_sides(args: argparse.Namespace, vehicle: Vehicle) -> dict[str, Any]:
    """A point turn's ``track_speed`` and ``direction`` from the side speeds (equal and opposite;
    none given: the maneuver's default, -7 and 7 m/s)."""
    given = {name: getattr(args, name) for name in _SIDES if getattr(args, name) is not None}
    flags = " and ".join("--" + n.replace("_", "-") for n in vehicle.input_names)
    for name in given:
        if name not in vehicle.input_names:
            raise SpecificationError(f"--{name.replace('_', '-')}: the {vehicle.name}'s sides are {flags}")
    if not given:
        return {}
    if len(given) != 2:
        raise SpecificationError(f"a point turn needs both sides' speeds: {flags} (equal and opposite, e.g. -7 and 7)")
    left, right = (given[name] for name in vehicle.input_names)
    if not (right != 0 and math.isclose(left, -right, rel_tol=1e-12, abs_tol=0.0)):
        raise SpecificationError(f"a point turn holds the sides at equal and opposite speeds, got {left:g} and "
                                 f"{right:g} m/s; for other side speeds use --maneuver table, or trim them with "
                                 f"'handling trim {' '.join('--' + n.replace('_', '-') + ' V' for n in vehicle.input_names)}'")
    return {"track_speed": abs(right), "direction": "left" if right > 0 else "right"}


def _refuse_old_names(args: argparse.Namespace) -> None:
    """``--table`` and ``--tolerance`` meant other things here than in trim and stability."""
    if args.old_table is not None:
        raise SpecificationError("simulate's input table is --input-table FILE (--table prints every row in trim)")
    if args.old_tolerance is not None:
        raise SpecificationError("simulate's integrator tolerance is --integrator-tolerance (--tolerance is the "
                                 "neutral band of stability and report)")


def _options(args: argparse.Namespace) -> SimulationOptions:
    values = {"method": args.method}
    if args.integrator_tolerance is not None:
        if args.method != "cvodes":
            raise SpecificationError("--integrator-tolerance applies to the cvodes method; fixed-step methods take "
                                     "--step-size")
        values["relative_tolerance"] = values["absolute_tolerance"] = args.integrator_tolerance
    if args.step_size is not None:
        if args.method == "cvodes":
            raise SpecificationError("--step-size applies to the fixed-step methods rk and collocation")
        values["step"] = args.step_size
    return SimulationOptions(**values)


def run(args: argparse.Namespace) -> int:
    """Run ``handling simulate``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        0 if the maneuver ran to the end (and a course was passed), 1 if it stopped early (its
        partial time histories and figure are still written) or a course was not passed. Bad input raises
        :class:`~handling.errors.SpecificationError` (exit status 2 from :func:`handling.cli.main`).

    Notes
    -----
    Steering inputs on the command line are degrees for the Ackermann vehicle (δ) and σ = ΔV/V̄
    for skid steerers; everything else, and the CSV, is SI.
    """
    _refuse_old_names(args)
    vehicles = vehicles_from_args(args)
    if args.plot:
        check_figure_path(args.plot)
    open_loop = args.maneuver not in CLOSED_LOOP
    if open_loop:
        for name in ("course", "path_file", "find_max_speed", "mirror"):
            if getattr(args, name):
                raise SpecificationError(f"--{name.replace('_file', '').replace('_', '-')} is for the closed-loop "
                                         "maneuvers (lane-change, path, circle)")
    # every vehicle's options checked before any runs
    arguments = [_maneuver_arguments(args, vehicle) if open_loop else {} for vehicle in vehicles]
    runs = []  # (result, JSON record, exit status) per vehicle
    for vehicle, kwargs in progress(args, list(zip(vehicles, arguments)), "vehicles"):
        plot = per_vehicle_path(args.plot, vehicle.name) if args.plot and len(vehicles) > 1 else args.plot
        runs.append(_open_loop(args, vehicle, plot, kwargs) if open_loop else _closed_loop(args, vehicle, plot))
    if args.csv:
        results = [result for result, _, _ in runs]
        if len(results) == 1:
            results[0].to_csv(args.csv)
        else:  # one file, a vehicle column first (handling.tabular.stack_tables)
            write_csv(args.csv, *stack_tables("vehicle", [(r.vehicle, r.names, [np.asarray(r[name], dtype=float)
                                                                                 for name in r.names]) for r in results]))
        print(f"time histories: {args.csv}", file=sys.stderr if args.json else sys.stdout)
    if args.json:
        print(json.dumps(one_or_list([record for _, record, _ in runs]), indent=2, allow_nan=False))
    return max(status for _, _, status in runs)


def per_vehicle_path(path: str, vehicle: str) -> str:
    """``path`` with the vehicle's name before its suffix (``out.png`` -> ``out_8RWTV.png``): each
    vehicle's figure of a command run on several."""
    import pathlib

    target = pathlib.Path(path)
    return str(target.with_name(f"{target.stem}_{vehicle}{target.suffix}"))


def _open_loop(args: argparse.Namespace, vehicle: Vehicle, plot: str | None,
               kwargs: dict[str, Any]) -> tuple[SimulationResult, dict[str, Any], int]:
    """One vehicle through an open-loop maneuver with the maneuver's ``kwargs``
    (:func:`_maneuver_arguments`): its result, JSON record and exit status (the summary printed
    unless ``--json``)."""
    options = _options(args)
    sim = simulator(vehicle)
    if args.maneuver == "ramp" and args.speed is not None:
        if not (math.isfinite(args.speed) and args.speed > 0):
            raise SpecificationError(f"--speed must be > 0 m/s, got {args.speed:g}")
        straight = sim.trim(radius=math.inf, speed=args.speed)
        kwargs["speed_input"] = float(straight.solution()[2]["mean_speed_input"])
    result = MANEUVERS[args.maneuver](sim, rate=args.rate, options=options, **kwargs)
    if plot and len(result.t):
        from ..report.response import plot_response

        plot_response(result, plot)
    summary = tidy_values(result.summary()) if len(result.t) else {}
    record = {"vehicle": result.vehicle, "maneuver": result.maneuver, "success": result.success,
              "message": result.message, "final": json_safe(summary), "metrics": json_safe(result.metrics)}
    if not args.json:
        _print_summary(result, summary)
    if plot and len(result.t):
        print(f"response figure: {plot}", file=sys.stderr if args.json else sys.stdout)
    if not result.success:
        print(f"handling simulate: {result.vehicle}: {result.message}", file=sys.stderr)
        return result, record, 1
    return result, record, 0


def _closed_loop(args: argparse.Namespace, vehicle: Vehicle,
                 plot: str | None) -> tuple[SimulationResult, dict[str, Any], int]:
    """``--maneuver lane-change|path|circle``: a driver follows the course (handling.simulate.closed_loop)."""
    from ..simulate.closed_loop import find_max_speed, follow, reach_of, run_duration
    from ..simulate.driver import load_driver
    from ..simulate.optimal import find_max_speed_optimal, optimal_run

    maneuver = args.maneuver
    given = {name for name in (*_OPTIONAL, "course", "path_file") if getattr(args, name, None) not in (None, False)}
    unused = sorted(given - CLOSED_LOOP[maneuver])
    if unused:
        raise SpecificationError(f"--{unused[0].replace('_file', '').replace('_', '-')} does not apply to "
                                 f"--maneuver {maneuver}")
    optimal = args.driver == "optimal"
    driver = load_driver("preview" if optimal else args.driver)
    if optimal and maneuver == "circle":
        raise SpecificationError("the optimal driver is for courses with lanes (lane-change, path)")
    if maneuver == "lane-change":
        if args.course is None:
            raise SpecificationError("--maneuver lane-change needs --course iso3888-1 or iso3888-2")
        width = vehicle.hull.overall_width
        if width is None:
            raise SpecificationError(f"the {vehicle.name}'s file has no [hull] overall_width: the course is scaled "
                                     "with it")
        course = COURSES[args.course](width, mirror=args.mirror)
    elif maneuver == "path":
        if args.path_file is None:
            raise SpecificationError("--maneuver path needs --path FILE.csv (columns X, Y and optionally speed)")
        course = courses.read_path(args.path_file)
    else:
        if args.radius is None:
            raise SpecificationError("--maneuver circle needs --radius R (m, + left)")
        if args.find_max_speed:
            raise SpecificationError("--find-max-speed is for courses with lanes (lane-change, path)")
        if args.speed is None:
            raise SpecificationError("--maneuver circle needs --speed V (m/s)")
        # the circle is built only as far as the run can reach (a 100 km circle is not built whole
        # for a 5 s run)
        length = courses.LEAD_IN + 2 * math.pi * abs(args.radius)
        duration = run_duration(length / args.speed, args.duration, args.rate)
        course = courses.circle(args.radius, length=reach_of(args.speed, duration, driver))
    speed = args.speed
    if speed is None and course.path.speed is not None:
        speed = float(course.path.speed[0])  # the path's own speed at its start
    if optimal and (args.duration is not None or args.rate != 100.0):
        raise SpecificationError("the optimal driver's run lasts until the end of the course at 100 Hz; leave out "
                                 "--duration and --rate")
    if args.find_max_speed:
        search = find_max_speed_optimal if optimal else find_max_speed
        found = search(vehicle, course, driver=driver, progress=False if args.quiet else None)
        result, extra = found["run"], {"max_speed": found["max_speed"], "speeds_tried": found["tried"]}
    else:
        if speed is None:
            raise SpecificationError(f"--maneuver {maneuver} needs --speed V (m/s), or --find-max-speed")
        if optimal:
            result = optimal_run(vehicle, course, speed, driver=driver)
        else:
            result = follow(vehicle, course, speed, driver=driver, duration=args.duration, rate=args.rate,
                            to_end=not (maneuver == "circle" and args.duration is not None))
        extra = {}
    if plot and len(result.t):
        from ..report.course import course_figure

        course_figure(result, course, vehicle, plot)
    metrics = {**{k: v for k, v in result.metrics.items()}, **extra}
    record = {"vehicle": result.vehicle, "maneuver": result.maneuver, "course": course.name,
              "driver": "optimal" if optimal else driver.name, "success": result.success, "message": result.message,
              "metrics": json_safe(metrics)}
    if not args.json:
        print(f"{result.vehicle}: {result.maneuver}")
        print(f"  {result.message}")
        if "max_speed" in extra:
            top = extra["max_speed"]
            print(f"  highest passing entry speed: {'none (not even the lowest tried)' if top is None else f'{top:.2f} m/s'}")
        print(f"  passed: {'yes' if metrics['passed'] else 'no'}; lanes left: "
              f"{', '.join(v['lane'] + ' (' + v['side'] + ')' for v in metrics['boundary_violations']) or 'none'}; "
              f"max path error {metrics['max_path_error']:.3g} m, max a_y {metrics['max_lateral_acceleration']:.3g} "
              f"m/s^2, max yaw rate {to_shown('max_yaw_rate', metrics['max_yaw_rate']):.3g} deg/s, max sideslip "
              f"{to_shown('max_sideslip', metrics['max_sideslip']):.3g} deg")
        if "max_ltr" in metrics:
            print("  " + roll_summary(metrics))
    if plot and len(result.t):
        print(f"course figure: {plot}", file=sys.stderr if args.json else sys.stdout)
    if not result.success and "max_speed" not in extra:
        print(f"handling simulate: {result.vehicle}: {result.message}", file=sys.stderr)
        return result, record, 1
    # what was asked for does not hold (exit 1, as trim's point without a steady state): the course
    # not passed, or no entry speed that passes it
    if "max_speed" in extra and extra["max_speed"] is None:
        print(f"handling simulate: {result.vehicle}: no entry speed tried passes {course.name}", file=sys.stderr)
        return result, record, 1
    if "max_speed" not in extra and not metrics["passed"]:
        left = ", ".join(v["lane"] + " (" + v["side"] + ")" for v in metrics["boundary_violations"]) or "none"
        print(f"handling simulate: {result.vehicle}: {course.name} not passed at {speed:g} m/s (lanes left: {left})",
              file=sys.stderr)
        return result, record, 1
    return result, record, 0


def roll_summary(metrics: dict) -> str:
    """The roll model's metrics of a run in a line: the largest LTR and roll angle, the wheels that
    lifted (when first, for how long)."""
    lifts = ", ".join(f"{lift['contact']} at {lift['time']:.2f} s for {lift['duration']:.2f} s"
                      for lift in metrics["wheel_lift"]) or "none"
    return (f"max load transfer ratio {metrics['max_ltr']:.3g}, max roll angle "
            f"{to_shown('max_roll_angle', metrics['max_roll_angle']):.3g} deg; wheels lifted: {lifts}")


def _print_summary(result: SimulationResult, summary: Mapping[str, Any]) -> None:
    print(f"{result.vehicle}: {result.maneuver}")
    print(f"  {result.message}")
    if summary:
        radius = number(summary["radius"], 4)
        print(f"  at t = {summary['t']:g} s: V = {number(summary['speed'], 4)} m/s, u = {number(summary['u'], 4)} m/s, "
              f"v = {number(summary['v'], 4)} m/s, r = {number(to_shown('yaw_rate', summary['r']), 4)} deg/s, "
              f"R = {radius}{' m' if radius not in ('∞', '−∞', UNDEFINED) else ''}, "
              f"sideslip = {number(to_shown('sideslip', summary['sideslip']), 3)} deg, "
              f"a_y = {number(summary['lateral_acceleration'], 4)} m/s^2")
        print(f"  position X = {number(summary['X'], 5)} m, Y = {number(summary['Y'], 5)} m, heading = "
              f"{number(to_shown('psi', summary['psi']), 5)} deg; torques left/right = {number(summary['torque_left'], 5)} / "
              f"{number(summary['torque_right'], 5)} N m")
    for name in ("yaw_rate", "lateral_acceleration"):
        metrics = result.metrics.get(name)
        if isinstance(metrics, dict) and "rise_time" in metrics:  # a step response's
            kind = steering_kind(result.steering)
            # in the units a person reads: deg/s of yaw rate, per degree of δ or per unit σ
            gain = metrics["gain"] * (to_shown(name, 1.0) if name == "yaw_rate" else 1.0) / kind.to_display(1.0)
            unit = "deg/s" if name == "yaw_rate" else "m/s^2"
            per = "deg" if kind.display_unit == "deg" else kind.gain_unit
            def seconds(key: str) -> str:
                value = metrics[key]
                return f"{value:.4g} s" if math.isfinite(value) else ("— (no lag)" if key in metrics.get("reasons", {})
                                                                       else "—")
            print(f"  {name.replace('_', ' ')} step response: gain {gain:.4g} {unit} per {per}, "
                  f"response time (90 %) {seconds('response_time')}, rise time {seconds('rise_time')}, "
                  f"peak response time {seconds('peak_response_time')}, overshoot "
                  f"{100 * metrics['overshoot']:.3g} %")
            if metrics.get("reasons"):
                print(f"    {next(iter(metrics['reasons'].values()))}")
    if "max_ltr" in result.metrics:
        print("  " + roll_summary(result.metrics))
    if "amplitude" in result.metrics and "yaw_rate" in result.metrics:  # a sine sweep's estimate
        estimate = result.metrics["yaw_rate"]
        frequencies, gains = estimate["frequency_hz"], estimate["gain"]
        picks = sorted({0, len(frequencies) // 2, len(frequencies) - 1}) if frequencies else []
        print("  yaw-rate gain estimated from the sweep (H1, per unit steering input): "
              + ", ".join(f"{gains[k]:.4g} at {frequencies[k]:.3g} Hz" for k in picks)
              + (f"; coherence at least {min(estimate['coherence']):.3g}" if frequencies else ""))
    for key in ("final_radius", "radius_error"):
        if key in result.metrics and key == "radius_error":
            print(f"  radius vs the trim of {result.metrics['target_radius']:g} m: "
                  f"{100 * result.metrics['radius_error']:+.3g} %")
