"""``handling traction``: drawbar pull against slip in straight driving (the terramechanics curve)."""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..model.traction import TractionResult, traction
from ..report.text import table
from .arguments import (add_vehicle_argument, add_vehicle_options, number_list, one_or_list, positive_number, print_json,
                        vehicles_from_args)

if TYPE_CHECKING:
    from ..vehicle import Vehicle


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "traction", help="drawbar pull, tractive effort, motion resistance and sinkage against slip",
        description="Straight driving under the static loads, every track or wheel at the peripheral speed "
                    "V_p and the vehicle at V = V_p (1 - i): per slip i the tractive effort (the shear "
                    "forces), the motion resistance (compaction plus the running gear's internal resistance on "
                    "soft ground, rolling resistance on firm ground), the drawbar pull (their difference) and the deepest sinkage. Vehicle totals, SI.")
    add_vehicle_argument(parser)
    add_vehicle_options(parser)
    parser.add_argument("--slip", type=number_list, default=number_list("0:1:0.05"),
                        help="slips i = 1 - V/V_p in [0, 1]: a list or start:stop:step (default 0:1:0.05)")
    parser.add_argument("--track-speed", type=positive_number,
                        help="tracked vehicles: the tracks' peripheral speed V_p, m/s (default 1)")
    parser.add_argument("--wheel-speed", type=positive_number,
                        help="wheeled vehicles: the wheels' peripheral speed V_p, m/s (default 1)")
    # --speed is the vehicle's speed in every other command: refused here with the right option
    parser.add_argument("--speed", dest="vehicle_speed", help=argparse.SUPPRESS)
    parser.add_argument("--json", action="store_true", help="print the curve as JSON (SI)")
    parser.add_argument("--csv", metavar="FILE", help="write the curve as CSV (SI units in the column names)")
    parser.add_argument("--plot", metavar="FILE", help="draw drawbar pull and sinkage against slip (.png, .pdf, .svg)")
    parser.set_defaults(func=run)


def _csv_name(name: str) -> str:
    unit = TractionResult.UNITS[name]
    return name if unit == "-" else f"{name}_{unit.replace('/', '_')}"


def _peripheral_speed(args: argparse.Namespace, vehicle: Vehicle) -> float:
    """V_p from ``--track-speed`` or ``--wheel-speed``, whichever the vehicle has (default 1 m/s)."""
    from ..errors import SpecificationError

    right, wrong = ("track_speed", "wheel_speed") if vehicle.contact == "track" else ("wheel_speed", "track_speed")
    flag = "--" + right.replace("_", "-")
    if args.vehicle_speed is not None:
        raise SpecificationError(f"traction takes the peripheral speed V_p of the {vehicle.name}'s "
                                 f"{'tracks' if right == 'track_speed' else 'wheels'}: {flag} (m/s); --speed is the "
                                 "vehicle's speed in the other commands")
    if getattr(args, wrong) is not None:
        raise SpecificationError(f"the {vehicle.name} has {'tracks' if right == 'track_speed' else 'wheels'}; use {flag}")
    value = getattr(args, right)
    return 1.0 if value is None else value


def run(args: argparse.Namespace) -> int:
    from ..report.figures import check_figure_path
    from ..tabular import write_csv

    if args.plot:
        check_figure_path(args.plot)
    vehicles = vehicles_from_args(args)
    results = [traction(vehicle, args.slip, _peripheral_speed(args, vehicle)) for vehicle in vehicles]
    if args.csv:
        vehicle_column = np.array([r.vehicle for r in results for _ in r.slip], dtype=object)
        write_csv(args.csv, ["vehicle"] + [_csv_name(name) for name in TractionResult.COLUMNS],
                  [vehicle_column] + [np.concatenate([np.asarray(getattr(r, name)) for r in results])
                                      for name in TractionResult.COLUMNS])
        args.kept_on_interrupt = f"the curve is written to {args.csv}" + ("; no figure was written" if args.plot else "")
    if args.json:
        print_json(args, one_or_list([result.to_dict() for result in results]), "the curve is")
    elif args.csv:
        print(f"wrote {args.csv}")
    else:
        for result in results:
            print(f"{result.vehicle} on {result.ground}, straight, static loads, V_p = {result.peripheral_speed:g} m/s")
            rows = [[f"{row['slip']:.3g}", f"{row['tractive_effort'] / 1e3:.4g}",
                     f"{row['compaction_resistance'] / 1e3:.4g}", f"{row['drawbar_pull'] / 1e3:.4g}",
                     f"{row['sinkage'] * 1e3:.4g}"] for row in result.rows()]
            print(table(["slip i [-]", "tractive effort [kN]", "motion resistance [kN]", "drawbar pull [kN]",
                         "sinkage [mm]"], rows))
        args.kept_on_interrupt = "the curve is printed" + ("; no figure was written" if args.plot else "")
    if args.plot:
        from ..report.traction import traction_figure

        traction_figure(results, args.plot)
        if not args.json:
            print(f"wrote {args.plot}")
    failed = [result for result in results if not result.success]
    for result in failed:  # say why the curve is not to be trusted (sunk too deep, non-finite forces)
        print(f"handling traction: {result.vehicle}: {result.message}", file=sys.stderr)
    return 1 if failed else 0
