"""``handling performance``: the tractive effort–speed diagram and the gradeability."""

from __future__ import annotations

import argparse
import math
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..report.text import table
from ..units import to_shown
from .arguments import (add_vehicle_argument, add_vehicle_options, number_list, one_or_list, print_json, progress,
                        vehicles_from_args)

if TYPE_CHECKING:
    from ..limits.performance import PerformanceResult
    from ..vehicle import Vehicle


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "performance", help="tractive effort against speed (engine and adhesion limits, resistances) and gradeability",
        description="Straight driving per vehicle speed: the largest tractive effort the ground gives (adhesion) and "
                    "the powertrain drives (engine power through the transmission, top peripheral speed), the "
                    "motion resistance and the aerodynamic drag on level ground, and the steepest grade with a "
                    "straight steady state (trims of the full model on the grade) with what stops a steeper one. "
                    "SI in JSON and CSV.")
    add_vehicle_argument(parser)
    add_vehicle_options(parser)
    parser.add_argument("--speed", type=number_list, default=number_list("1:18:1"),
                        help="vehicle speeds, m/s (> 0): a list or start:stop:step (default 1:18:1)")
    parser.add_argument("--json", action="store_true", help="print the diagram as JSON (SI)")
    parser.add_argument("--csv", metavar="FILE", help="write the diagram as CSV (SI units in the column names)")
    parser.add_argument("--plot", metavar="FILE", help="draw the diagram and the gradeability (.png, .pdf, .svg)")
    parser.set_defaults(func=run)


#: CSV columns (SI units in the names)
COLUMNS = ["vehicle", "speed_m_s", "adhesion_effort_N", "engine_effort_N", "available_effort_N", "motion_resistance_N",
           "aerodynamic_drag_N", "gradeability_rad", "grade_limited_by"]


def run(args: argparse.Namespace) -> int:
    from ..limits.performance import performance
    from ..report.figures import check_figure_path
    from ..tabular import write_csv

    if args.plot:
        check_figure_path(args.plot)
    vehicles = vehicles_from_args(args)
    results = [performance(vehicle, args.speed) for vehicle in progress(args, vehicles, "vehicles")]
    if args.csv:
        rows = [row for result in results for row in result.rows()]
        keys = ["speed", "adhesion_effort", "engine_effort", "available_effort", "motion_resistance",
                "aerodynamic_drag", "gradeability"]
        columns = [np.array([result.vehicle for result in results for _ in result.rows()], dtype=object)]
        columns += [np.array([math.nan if row[k] is None else row[k] for row in rows], dtype=float) for k in keys]
        columns.append(np.array([row["grade_limited_by"] for row in rows], dtype=object))
        write_csv(args.csv, COLUMNS, columns)
        args.kept_on_interrupt = f"the diagram is written to {args.csv}" + ("; no figure was written" if args.plot else "")
    if args.json:
        print_json(args, one_or_list([result.to_dict() for result in results]), "the diagram is")
    elif args.csv:
        print(f"wrote {args.csv}")
    else:
        for vehicle, result in zip(vehicles, results):
            _print(vehicle, result)
        args.kept_on_interrupt = "the diagram is printed" + ("; no figure was written" if args.plot else "")
    if args.plot:
        from ..report.performance import performance_figure

        performance_figure(results, args.plot)
        if not args.json:
            print(f"wrote {args.plot}")
    failed = [result for result in results if not result.success]
    for result in failed:
        print(f"handling performance: {result.message}", file=sys.stderr)
    return 1 if failed else 0


def _print(vehicle: Vehicle, result: PerformanceResult) -> None:
    """The diagram of one vehicle as a table, in the units a person reads."""
    print(f"{result.vehicle} on {result.ground}, straight" + ("" if vehicle.powertrain else
                                                             " (no powertrain: the engine limit is not checked)"))
    shown = []
    for row in result.rows():
        grade = row["gradeability"]
        shown.append([f"{row['speed']:.4g}"] + [
            "—" if row[k] is None else f"{to_shown('tractive_effort', row[k]):.4g}"
            for k in ("adhesion_effort", "engine_effort", "motion_resistance", "aerodynamic_drag")] + [
            "—" if grade is None else f"{to_shown('grade', grade):.3g}",
            "—" if grade is None else f"{100 * math.tan(grade):.3g}", row["grade_limited_by"].replace("_", " ")])
    print(table(["V [m/s]", "adhesion [kN]", "engine [kN]", "motion resistance [kN]", "drag [kN]",
                 "gradeability [deg]", "[%]", "steeper grade limited by"], shown))
