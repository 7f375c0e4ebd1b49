"""``handling trim``: the steady-state inputs that hold turns, for one point or a grid.

Every point goes through the trim engine's batched, compiled pipeline (the same as
:func:`handling.batch.batch_trim` and :func:`handling.trim.trim`); the table, the CSV and the
JSON are written from the whole batch at once.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SpecificationError
from ..trim.spec import RUN_CHUNK
from ..model.linearise import stable_states
from ..report.text import json_safe
from ..report.trims import (SCREENFUL, contact_table, grid_summary, json_records, summary_table, table_outputs,
                             write_trims_csv)
from ..trim import TrimBatch, TrimEngine
from ..trim.engine import compile_for, progress_bar
from ..units import to_si
from ..vehicle import ACKERMANN, SKID
from .arguments import Ordered, add_vehicle_argument, add_vehicle_options, count, finite_number, number_list, vehicles_from_args

if TYPE_CHECKING:
    from collections.abc import Sequence
    from typing import Any
    from ..limits import BranchCheck
    from ..model import VehicleModel
    from ..trim import Specification
    from ..vehicle import SteeringKind, Vehicle

#: Most points one command trims unless ``--max-points`` says otherwise (a point keeps the outputs its
#: table shows, about 0.4 kB; every output, about 1.2 kB, for JSON or a table of every point).
MAX_POINTS = 1_000_000

#: CLI option -> trim quantity (an option takes its quantity in the unit :mod:`handling.units`
#: shows it in: degrees for the steer angle, deg/s for the yaw rate, SI otherwise)
_QUANTITIES = {
    "radius": "radius",
    "speed": "speed",
    "track_speed": "mean_speed_input",
    "wheel_speed": "mean_speed_input",
    "steer_angle": "steering_input",
    "sigma": "steering_input",
    "yaw_rate": "yaw_rate",
    "lateral_acceleration": "lateral_acceleration",
    # a skid steerer's two inputs held (a point turn: --track-speed-left -7 --track-speed-right 7)
    "track_speed_left": "track_speed_left",
    "track_speed_right": "track_speed_right",
    "wheel_speed_left": "wheel_speed_left",
    "wheel_speed_right": "wheel_speed_right",
}
#: the options of a skid steerer's side speeds
_SIDES = ("track_speed_left", "track_speed_right", "wheel_speed_left", "wheel_speed_right")
#: failed points listed one by one on stderr before the rest are counted
LISTED_FAILURES = 10
#: most points ``--equilibria`` searches
MAX_EQUILIBRIA = 1000
#: points trimmed per block of a grid: on an interrupt the finished blocks are written (the engine's
#: chunk: the command's blocks are the chunks of TrimEngine.run, one answer for one grid)
BLOCK = RUN_CHUNK


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "trim", help="steady-state steering input for given turns",
        description="Solve steady-state turns: give exactly two of the quantities below, each a "
                    "list (15,100,1000) or a range start:stop:step (stop included); the cross "
                    "product is trimmed, the first option given the outer loop. Radius is signed: + left, - right, inf straight. A grid larger than "
                    f"a screen ({SCREENFUL} points) prints a summary unless --table is given.")
    add_vehicle_argument(parser)
    parser.add_argument("--radius", type=number_list, action=Ordered, help="turn radius R, m (+ left, - right, inf = straight)")
    parser.add_argument("--speed", type=number_list, action=Ordered, help="vehicle speed V, m/s")
    parser.add_argument("--track-speed", type=number_list, action=Ordered,
                        help="tracked vehicles: mean track speed (V_left + V_right)/2, m/s, instead of --speed")
    parser.add_argument("--wheel-speed", type=number_list, action=Ordered,
                        help="wheeled vehicles: wheel peripheral speed (Ackermann) or mean of both sides (skid), m/s")
    parser.add_argument(f"--{ACKERMANN.option}", dest="steer_angle", type=number_list, action=Ordered, metavar="DEG",
                        help="Ackermann-steered vehicles: steer angle delta, degrees")
    parser.add_argument(f"--{SKID.option}", dest="sigma", type=number_list, action=Ordered,
                        help="skid steerers: skid-steering input sigma = (V_R - V_L)/((V_R + V_L)/2), -")
    parser.add_argument("--steering-input", dest="steering_input", help=argparse.SUPPRESS)
    for side in ("left", "right"):
        parser.add_argument(f"--track-speed-{side}", type=number_list, action=Ordered,
                            help=f"skid-steered tracked vehicles: the {side} track's speed, m/s (both sides given: "
                                 "the inputs held, e.g. a point turn -7 and 7)")
        parser.add_argument(f"--wheel-speed-{side}", type=number_list, action=Ordered,
                            help=f"skid-steered wheeled vehicles: the {side} side's wheel speed, m/s")
    parser.add_argument("--yaw-rate", type=number_list, action=Ordered, help="yaw rate, deg/s")
    parser.add_argument("--lateral-acceleration", type=number_list, action=Ordered, help="lateral acceleration, m/s^2")
    parser.add_argument("--grade", type=finite_number, help="road grade, degrees (+ uphill; default: the vehicle's)")
    parser.add_argument("--json", action="store_true",
                        help="print JSON (one object, or a list for several points; SI units, null where undefined)")
    parser.add_argument("--csv", metavar="FILE", help="write one CSV row per point to FILE (SI units in the names)")
    parser.add_argument("--contacts", action="store_true",
                        help="per-contact tables for every point, and per-contact columns in the CSV")
    parser.add_argument("--table", action="store_true", help=f"print every point even beyond {SCREENFUL}")
    parser.add_argument("--quiet", action="store_true", help="print nothing on stdout (errors still on stderr)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    parser.add_argument("--max-points", type=count, default=MAX_POINTS,
                        help=f"refuse grids larger than this (default {MAX_POINTS:,})")
    parser.add_argument("--equilibria", action="store_true",
                        help="with --radius and --speed: find every steady state at each point (about 0.2 s per "
                             "point), say whether the trim is stable and on the branch connected to straight "
                             "driving, and return that branch's state (see 'handling equilibria')")
    add_vehicle_options(parser)
    parser.set_defaults(func=run)


def _axes(args: argparse.Namespace, vehicle: Vehicle) -> list[tuple[str, list[float]]]:
    kind = vehicle.steering_kind
    if args.steering_input is not None:
        raise SpecificationError(f"--steering-input is not an option any more: its unit changed with the vehicle. "
                                 f"The {vehicle.name} is {kind.name}-steered: give --{kind.option} "
                                 f"({kind.quantity} {kind.symbol} in {kind.display_unit})")
    for option, given in ((ACKERMANN.option, args.steer_angle), (SKID.option, args.sigma)):
        if given is not None:
            kind.check_option(option)
    if args.track_speed is not None and vehicle.contact != "track":
        raise SpecificationError(f"the {vehicle.name} has no tracks; use --wheel-speed")
    if args.wheel_speed is not None and vehicle.contact == "track":
        raise SpecificationError(f"the {vehicle.name} is tracked; use --track-speed")
    for option in _SIDES:
        if getattr(args, option) is not None and option not in vehicle.input_names:
            flag = "--" + option.replace("_", "-")
            if kind.steers_wheels:
                raise SpecificationError(f"{flag}: the {vehicle.name} steers its wheels and drives them at one speed; "
                                         f"hold its inputs with --{kind.option} and --wheel-speed")
            raise SpecificationError(f"{flag}: the {vehicle.name}'s sides are {' and '.join(vehicle.input_names)}; give "
                                     + " and ".join("--" + n.replace("_", "-") for n in vehicle.input_names))
    order = [name for name in getattr(args, "order", None) or [] if getattr(args, name) is not None]
    chosen = [(opt, getattr(args, opt)) for opt in order]
    if len(chosen) != 2:
        names = ", ".join("--" + o.replace("_", "-") for o, _ in chosen) or "none"
        sides = " or both side speeds (" + ", ".join("--" + n.replace("_", "-") for n in vehicle.input_names) + ")" \
            if not kind.steers_wheels else ""
        raise SpecificationError(
            f"give exactly two of --radius, --speed, --track-speed/--wheel-speed, --{kind.option}, --yaw-rate, "
            f"--lateral-acceleration{sides} (got {names}); e.g. --radius 100 --speed 7")
    axes = []
    for option, values in chosen:
        axes.append((_QUANTITIES[option], [to_si(option, v) for v in values]))
    if axes[0][0] == axes[1][0]:
        raise SpecificationError("--track-speed/--wheel-speed and another speed input are the same quantity")
    return axes


def _keep_on_interrupt(args: argparse.Namespace, batch: TrimBatch, kind: SteeringKind, model: VehicleModel,
                       what: str) -> None:
    """Write every row of ``batch`` (the unfinished ones with reason ``interrupted``) to ``--csv``
    and say so, or say how many points finished when there is no ``--csv``."""
    trims = [*getattr(args, "trimmed", []), (batch, kind, model.output_units)]  # the vehicles finished before too
    finished = sum(int(np.sum(b.reasons != "interrupted")) for b, _, _ in trims)
    total = sum(len(b) for b, _, _ in trims)
    if args.csv:
        write_trims_csv(args.csv, trims, contacts=args.contacts)
        args.kept_on_interrupt = (f"all {total} rows are written to {args.csv}: the {finished} points {what} with "
                                  f"their results, the other {total - finished} with reason 'interrupted'")
    else:
        args.kept_on_interrupt = f"{finished} of {total} points had been {what} (none written: no --csv)"


def _solve_in_blocks(args: argparse.Namespace, engine: TrimEngine, spec: Specification, kind: SteeringKind,
                     model: VehicleModel) -> TrimBatch:
    """The grid in blocks of :data:`BLOCK` points; on Ctrl-C or SIGTERM every row is written to
    ``--csv`` — the finished points with their results, the rest with reason ``interrupted`` —
    and the interrupt passed on, so that the command says so and exits 130."""
    done = []
    # a grid that is only written as a table keeps the outputs the table shows (the others are there on
    # demand); one printed in full, as JSON or searched further keeps every output
    shown = args.json or args.table or args.equilibria or len(spec) <= SCREENFUL
    keep = None if shown else table_outputs(model.output_names, args.contacts)
    bar = progress_bar(len(spec), None if not args.no_progress and len(spec) > BLOCK else False, "trims")
    try:
        for start in range(0, len(spec), BLOCK):
            block = spec.subset(np.arange(start, min(start + BLOCK, len(spec))))
            done.append(engine.run(block, progress=False, outputs=keep))
            bar.update(len(block))
    except KeyboardInterrupt as stop:
        partial = getattr(stop, "partial", None)
        if partial is not None:
            done.append(partial)
        solved = sum(len(b) for b in done)
        if solved < len(spec):
            done.append(engine.unfinished(spec.subset(np.arange(solved, len(spec))), keep))
        _keep_on_interrupt(args, TrimBatch.concatenate(done), kind, model, "trimmed")
        raise
    finally:
        bar.close()
    return done[0] if len(done) == 1 else TrimBatch.concatenate(done)


def _branch_checks(args: argparse.Namespace, engine: TrimEngine, batch: TrimBatch,
                   kind: SteeringKind) -> list[BranchCheck]:
    """:func:`handling.limits.check_trim` at every point; the batch takes the connected states.
    On Ctrl-C or SIGTERM the points checked are kept, the others become ``interrupted`` (their
    trim is not what the search would have given), and every row is written to ``--csv``."""
    from ..limits import check_trim

    checks: list[BranchCheck] = []
    try:
        for k in range(len(batch)):
            check = check_trim(engine, batch.point(k))
            if check.replaced or check.result.reason == "not_connected":
                batch.set_point(k, check.result)
            checks.append(check)
    except KeyboardInterrupt:
        rest = np.arange(len(checks), len(batch))
        unchecked = engine.unfinished(batch.spec.subset(rest))
        for j, k in enumerate(rest.tolist()):
            batch.set_point(k, unchecked.point(j))
            batch.closest.pop(k, None)
        _keep_on_interrupt(args, batch, kind, engine.model, "searched")
        raise
    return checks


def _branch_table(spec: Specification, checks: Sequence[BranchCheck], kind: SteeringKind) -> str:
    from ..report.text import table

    rows = []
    for k, check in enumerate(checks):
        if check.stable is None:
            rows.append([spec.describe(k), "—", "—", "—"])
            continue
        others = "; ".join(f"{kind.format(e.steering_input)} ({'stable' if e.stable else 'unstable'}, "
                           f"{'connected' if e.connected else 'isolated'})" for e in check.other_steady_states)
        rows.append([spec.describe(k), "yes" if check.stable else "no",
                     "yes" + (" (replaced the solver's root)" if check.replaced else ""), others or "none"])
    return table(["point", "stable", "connected", "other steady states"], rows)


#: What the output says of a vehicle without a powertrain.
NO_POWERTRAIN = ("no powertrain (none in the vehicle file, or --no-powertrain): the engine power, the peripheral speeds and the steering "
                 "drive are not checked (only the ground and the model's validity limit a steady state)")


def _trim(args: argparse.Namespace, vehicle: Vehicle,
          axes: list[tuple[str, list[float]]]) -> tuple[TrimEngine, TrimBatch, list[BranchCheck] | None]:
    """Every point of the grid ``axes`` (:func:`_axes`) on ``vehicle`` (with ``--equilibria`` the
    branch checks): the engine, the batch and the checks (None without)."""
    kind = vehicle.steering_kind
    (outer_name, outer), (inner_name, inner) = axes
    size = len(outer) * len(inner)
    if size > args.max_points:
        raise SpecificationError(f"the grid has {len(outer):,} x {len(inner):,} = {size:,} points, more than the limit "
                                 f"of {args.max_points:,}; ask for fewer points, or raise the limit with --max-points "
                                 "N (about 0.4 kB of memory per point, 1.2 kB with --json), or run a sweep (handling sweep), which is "
                                 "written chunk by chunk")
    engine = TrimEngine(vehicle, max_points=max(args.max_points, 1))  # --max-points is the engine's bound too
    spec = engine.specification({outer_name: np.repeat(outer, len(inner)), inner_name: np.tile(inner, len(outer))})
    if args.equilibria and {outer_name, inner_name} != {"radius", "speed"}:
        raise SpecificationError("--equilibria needs the points as --radius and --speed")
    if args.equilibria and size > MAX_EQUILIBRIA:
        raise SpecificationError(f"--equilibria on {size:,} points would take about {0.2 * size:.0f} s; it is for "
                                 f"up to {MAX_EQUILIBRIA} points (one steady-state search each)")
    batch = _solve_in_blocks(args, engine, spec, kind, engine.model)
    checks = _branch_checks(args, engine, batch, kind) if args.equilibria else None
    return engine, batch, checks


def _json_records(engine: TrimEngine, batch: TrimBatch,
                  checks: Sequence[BranchCheck] | None) -> list[dict[str, Any]]:
    """The points of one vehicle as JSON records, with their stability and (``--equilibria``)
    the other steady states."""
    records = json_records(batch, engine.vehicle.steering_kind)
    stable = stable_states(engine.model, batch.w, engine.p, compiled=compile_for(len(batch), None))
    for k, record in enumerate(records):
        record["vehicle"] = engine.vehicle.name
        # stable: the linearisation at the steady state; other_steady_states: searched with --equilibria only
        record.update(stable=bool(stable[k]) if batch.success[k] else None, other_steady_states=None)
        if checks is not None:
            record.update(checks[k].to_dict())
    return records


def _print_trims(args: argparse.Namespace, engine: TrimEngine, batch: TrimBatch,
                 checks: Sequence[BranchCheck] | None, written: Sequence[str]) -> None:
    """One vehicle's points as a table (a summary beyond a screenful), per contact for one point."""
    vehicle, model, spec = engine.vehicle, engine.model, batch.spec
    kind = vehicle.steering_kind
    print(f"{vehicle.name}: steady-state trims ({kind.name} steering, {vehicle.contact} contact)")
    if len(batch) <= SCREENFUL or args.table:
        print(summary_table(batch, kind, model))
        if checks is not None:
            print(_branch_table(spec, checks, kind))
        if len(batch) == 1 or args.contacts:
            for k in np.flatnonzero(batch.success):
                result = batch.point(int(k))
                print(f"\n{spec.describe(int(k))}: per contact (axle from the front, L/R; forces in the wheel frame)")
                print(contact_table(result))
        for path in written:
            print(f"wrote {path}")
    else:
        print(grid_summary(batch, kind, written))
    if vehicle.powertrain is None:
        print(NO_POWERTRAIN)


def run(args: argparse.Namespace) -> int:
    vehicles = vehicles_from_args(args)
    grids = [_axes(args, vehicle) for vehicle in vehicles]  # every vehicle's options checked before any is trimmed
    args.trimmed = []  # (batch, steering kind, output units) of every vehicle finished, for an interrupt
    trimmed = []
    for vehicle, axes in zip(vehicles, grids):
        engine, batch, checks = _trim(args, vehicle, axes)
        trimmed.append((engine, batch, checks))
        args.trimmed.append((batch, vehicle.steering_kind, engine.model.output_units))
    written = []
    if args.csv:
        write_trims_csv(args.csv, args.trimmed, contacts=args.contacts)
        written.append(args.csv)
        args.kept_on_interrupt = f"every point was finished and written to {args.csv}"
    if args.quiet:
        pass
    elif args.json:
        records = [record for engine, batch, checks in trimmed for record in _json_records(engine, batch, checks)]
        print(json.dumps(json_safe(records[0] if len(records) == 1 else records), indent=2, allow_nan=False))
    else:
        for k, (engine, batch, checks) in enumerate(trimmed):  # the files written named after the last
            _print_trims(args, engine, batch, checks, written if k == len(trimmed) - 1 else [])
    failures = 0
    for engine, batch, _ in trimmed:
        failed = batch.failures()
        failures += len(failed)
        where = f"{engine.vehicle.name}, " if len(trimmed) > 1 else ""
        for k in failed[:LISTED_FAILURES]:
            print(f"handling trim: {where}{batch.spec.describe(k)}: {batch.messages[k]}", file=sys.stderr)
        if len(failed) > LISTED_FAILURES:
            print(f"handling trim: {where}... and {len(failed) - LISTED_FAILURES} more points without a steady state "
                  "(each with its reason in the CSV or JSON)", file=sys.stderr)
    if failures:
        total = sum(len(batch) for _, batch, _ in trimmed)
        print(f"handling trim: {failures} of {total} points have no steady state", file=sys.stderr)
        return 1
    return 0
