"""``handling limits``: the tightest steady radius per speed, or the highest steady speed per radius."""

from __future__ import annotations

import argparse
import math
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SpecificationError
from ..report.text import table
from ..units import to_shown, to_si
from .arguments import add_vehicle_argument, add_vehicle_options, number_list, print_json, vehicles_from_args

if TYPE_CHECKING:
    from ..trim import Trimmer
    from ..vehicle import Vehicle


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "limits", help="tightest steady radius per speed (or highest speed per radius), and what limits it",
        description="Follows the branch of steady states connected to straight driving (pseudo-arclength "
                    "continuation on the trim equations) to its farthest point: a fold, a validity limit "
                    "(lift-off, steer angle, wheel spin, sinkage) or the asymptote of a saturated ground. Per "
                    "speed: the tightest radius, the highest lateral acceleration V^2/R and yaw rate V/R there, "
                    "the steering input, the saturated contacts and what limits the turn.")
    add_vehicle_argument(parser)
    add_vehicle_options(parser)
    axis = parser.add_mutually_exclusive_group(required=True)
    axis.add_argument("--speed", type=number_list, help="speeds, m/s (> 0): a list or start:stop:step")
    axis.add_argument("--radius", type=number_list, help="radii, m (> 0): the highest steady speed on each")
    parser.add_argument("--direction", choices=["left", "right"], default="left", help="sense of the turns")
    parser.add_argument("--grade", type=float, metavar="DEG",
                        help="road grade, degrees (+ uphill; default: the vehicle's): with --radius inf the top "
                             "speed on the grade")
    parser.add_argument("--max-sideslip", type=float, metavar="DEG",
                        help="cap the envelope at this sideslip, degrees (a controllability limit rather than the "
                             "last steady state)")
    parser.add_argument("--max-yaw-rate", type=float, metavar="DEG/S", help="cap the envelope at this yaw rate, deg/s")
    parser.add_argument("--json", action="store_true", help="print the limits as JSON (SI)")
    parser.add_argument("--csv", metavar="FILE", help="write the limits as CSV (SI units in the column names)")
    parser.add_argument("--plot", metavar="FILE", help="draw the envelope of every vehicle side by side")
    parser.set_defaults(func=run)


#: CSV columns per mode (SI units in the names)
COLUMNS = {
    "speed": ["vehicle", "speed_m_s", "tightest_radius_m", "max_lateral_acceleration_m_s2",
              "max_centripetal_acceleration_m_s2", "max_yaw_rate_rad_s",
              "steering_input", "sideslip_rad", "engine_power_W", "load_transfer_ratio", "rollover_threshold_g",
              "limited_by", "saturated_contacts", "success"],
    "radius": ["vehicle", "radius_m", "max_speed_m_s", "max_lateral_acceleration_m_s2",
               "max_centripetal_acceleration_m_s2", "max_yaw_rate_rad_s",
               "steering_input", "sideslip_rad", "engine_power_W", "load_transfer_ratio", "rollover_threshold_g",
               "limited_by", "saturated_contacts", "success"],
}


def _check(values: list[float], name: str, straight: bool = False) -> list[float]:
    for value in values:
        if not (value > 0 and (math.isfinite(value) or straight)):
            also = " (or inf: driving straight, the top speed)" if straight else ""
            raise SpecificationError(f"--{name} {value:g}: every {name} must be a finite number > 0{also}")
    return values


def _trimmer(vehicle: Vehicle, args: argparse.Namespace) -> Trimmer | None:
    """The trims the limits are followed on: with the controllability caps of ``--max-sideslip``
    and ``--max-yaw-rate`` as a model part (:mod:`handling.model.controllability`); None
    without caps."""
    from ..model import ModelOptions
    from ..model.controllability import ControllabilityLimit
    from ..trim import Trimmer

    caps = {}
    for option, key, name in (("--max-sideslip", "max_sideslip", "sideslip"), ("--max-yaw-rate", "max_yaw_rate", "yaw_rate")):
        value = getattr(args, key)
        if value is not None:
            if not (math.isfinite(value) and value > 0):
                raise SpecificationError(f"{option} {value:g}: must be a finite number > 0")
            if key == "max_sideslip" and not value < 90:
                raise SpecificationError(f"{option} {value:g}: a sideslip cap is in degrees, below 90")
            caps[key] = float(to_si(name, value))
    if not caps:
        return None
    return Trimmer(vehicle, ModelOptions(parts=(ControllabilityLimit(**caps),)))


def run(args: argparse.Namespace) -> int:
    from ..limits import limits
    from ..report.figures import check_figure_path
    from ..tabular import write_csv

    if args.plot:
        check_figure_path(args.plot)
    speeds = _check(args.speed, "speed") if args.speed is not None else None
    radii = _check(args.radius, "radius", straight=True) if args.radius is not None else None
    vehicles = vehicles_from_args(args)
    quiet = getattr(args, "quiet", False)
    results = [limits(vehicle, speeds=speeds, radii=radii, direction=args.direction, trimmer=_trimmer(vehicle, args),
                      progress=False if quiet else None) for vehicle in vehicles]
    mode = results[0].mode
    if args.csv:
        rows = [p.to_dict(mode) for r in results for p in r.points]
        head = "speed" if mode == "speed" else "radius"
        other = "tightest_radius" if mode == "speed" else "max_speed"
        keys = ["vehicle", head, other, "max_lateral_acceleration", "max_centripetal_acceleration", "max_yaw_rate",
                "steering_input", "sideslip",
                "engine_power", "load_transfer_ratio", "rollover_threshold", "limited_by", "saturated_contacts",
                "success"]
        columns = []
        for k in keys:
            values = [(" ".join(row[k]) if k == "saturated_contacts" else row[k]) for row in rows]
            values = [math.nan if value is None else value for value in values]
            columns.append(np.array(values, dtype=object if k in ("vehicle", "limited_by", "saturated_contacts")
                                    else float if k != "success" else bool))
        write_csv(args.csv, COLUMNS[mode], columns)
        args.kept_on_interrupt = f"the limits are written to {args.csv}" + ("; no figure was written" if args.plot else "")
    if args.json:
        print_json(args, {"limits": [row for r in results for row in r.to_dict()["limits"]],
                          "vehicles": [{"vehicle": r.vehicle, "ground": r.ground} for r in results]}, "the limits are")
    elif args.csv:
        print(f"wrote {args.csv}")
    else:
        for result in results:
            kind = vehicles[results.index(result)].steering_kind
            print(f"{result.vehicle} on {result.ground}, {args.direction} turns"
                  + ("" if vehicles[results.index(result)].powertrain else
                     " (no powertrain: the engine, the drive's top speed and the steering drive are not checked)"))
            first = ["V [m/s]", "tightest R [m]"] if mode == "speed" else ["R [m]", "highest V [m/s]"]
            rows = []
            for p in result.points:
                if not p.success:
                    asked = p.speed if mode == "speed" else abs(p.radius)
                    rows.append([f"{asked:.4g}" if math.isfinite(asked) else "—", "—", "—", "—", "—", "—", "—", "—", "—",
                                 p.message])
                    continue
                a, b = (p.speed, abs(p.radius)) if mode == "speed" else (abs(p.radius), p.speed)
                rows.append([f"{a:.4g}", f"{b:.4g}", f"{abs(p.centripetal_acceleration):.3g}",
                             f"{abs(p.lateral_acceleration):.3g}",
                             f"{to_shown('yaw_rate', abs(p.yaw_rate)):.3g}", kind.format(p.steering_input),
                             f"{to_shown('sideslip', p.sideslip):.2f}",
                             f"{to_shown('engine_power', p.engine_power):.4g}" if math.isfinite(p.engine_power) else "—",
                             f"{p.load_transfer_ratio:.3f}" if math.isfinite(p.load_transfer_ratio) else "—",
                             f"{p.limited_by.replace('_', ' ')}" + (f" ({', '.join(p.saturated_contacts)})"
                                                                    if p.saturated_contacts else "")])
            print(table([*first, "V²/R [m/s^2]", "a_y (body) [m/s^2]", "yaw rate [deg/s]", f"{kind.symbol} at the limit", "sideslip [deg]",
                         "engine [kW]", "LTR [-]", "limited by (saturated contacts)"], rows))
        args.kept_on_interrupt = "the limits are printed" + ("; no figure was written" if args.plot else "")
    if args.plot:
        from ..report.limits import envelope_figure

        envelope_figure(results, args.plot)
        if not args.json:
            print(f"wrote {args.plot}")
    return 0 if all(r.success for r in results) else 1
