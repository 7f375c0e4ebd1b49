"""``handling equilibria``: every steady state at a radius and speed, stable or not, connected or not."""

from __future__ import annotations

import argparse
import json
import math
from typing import TYPE_CHECKING

from ..errors import SpecificationError
from ..report.text import json_safe, table
from ..units import to_shown
from .arguments import add_vehicle_argument, add_vehicle_options, number_list, one_or_list, progress, vehicles_from_args

if TYPE_CHECKING:
    from ..limits import EquilibriaResult
    from ..vehicle import Vehicle


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "equilibria", help="every steady state at a radius and speed, with its stability and branch",
        description="Finds the steady states at one radius and speed within the model's validity by deflated "
                    "Newton from a grid of steering inputs and sideslips, and from the branch connected to "
                    "straight driving (traced by continuation at the speed); each with its steering input, "
                    "sideslip, eigenvalues, stability and whether it lies on that branch.")
    add_vehicle_argument(parser)
    add_vehicle_options(parser)
    parser.add_argument("--radius", type=number_list, required=True,
                        help="turn radius R, m (+ left, - right); a list or start:stop:step")
    parser.add_argument("--speed", type=number_list, required=True, help="vehicle speed V, m/s; a list or start:stop:step")
    parser.add_argument("--json", action="store_true", help="print the steady states as JSON (SI)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..limits import equilibria

    for radius in args.radius:
        if not math.isfinite(radius):
            raise SpecificationError(f"--radius {radius:g}: equilibria are searched on a finite radius (m, + left)")
    for speed in args.speed:
        if not (math.isfinite(speed) and speed > 0):
            raise SpecificationError(f"--speed {speed:g}: give a speed > 0 m/s")
    points = [(vehicle, radius, speed) for vehicle in vehicles_from_args(args) for radius in args.radius
              for speed in args.speed]
    results = [equilibria(vehicle, radius, speed) for vehicle, radius, speed in progress(args, points, "points")]
    if args.json:
        records = [json_safe(result.to_dict()) for result in results]
        print(json.dumps(one_or_list(records), indent=2, allow_nan=False))
    else:
        for (vehicle, _, _), result in zip(points, results):
            _print(result, vehicle)
    return 0 if all(result.success for result in results) else 1


def _print(result: EquilibriaResult, vehicle: Vehicle) -> None:
    print(result.message)
    kind = vehicle.steering_kind
    rows = []
    for e in result.equilibria:
        slowest = max(e.eigenvalues, key=lambda value: value.real)
        rows.append([kind.format(e.steering_input), f"{to_shown('sideslip', e.sideslip):.2f}", f"{e.wheel_slip:.3f}",
                     "yes" if e.stable else "no", "yes" if e.connected else "no",
                     f"{slowest.real:.3g}" + (f" ± {abs(slowest.imag):.3g}j" if slowest.imag else "")])
    if rows:
        print(table([f"{kind.symbol}", "sideslip [deg]", "largest |s_x|", "stable", "connected",
                     "least stable eigenvalue [1/s]"], rows))
