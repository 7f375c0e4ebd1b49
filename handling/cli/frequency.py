"""``handling frequency-response``: gain and phase of the handling against steering frequency (ISO 7401)."""

from __future__ import annotations

import argparse
import json
import math
import sys
from typing import TYPE_CHECKING

import numpy as np

from ..errors import SpecificationError
from ..report.text import json_safe, table
from ..stability.frequency import DEFAULT_FREQUENCIES, DEFAULT_POINTS, frequency_grid, frequency_response, shown_gain
from ..tabular import write_csv
from .arguments import add_vehicle_argument, add_vehicle_options, number, progress, vehicles_from_args

if TYPE_CHECKING:
    from collections.abc import Sequence
    from ..stability.frequency import FrequencyResponse


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "frequency-response", help="gain and phase of yaw rate, lateral acceleration, sideslip and roll per steering "
                                   "input against frequency (ISO 7401)",
        description="Trim a steady state (straight running with --radius inf, the ISO 7401 case) and evaluate the "
                    "exact linearisation there: the gain and phase of the yaw rate, the lateral acceleration, the "
                    "sideslip and (with a roll model) the roll angle per unit steering input over a frequency range, "
                    "and their characteristic values: steady-state gain, resonance frequency and peak ratio, -3 dB "
                    "bandwidth, the phase at 1 Hz and its time lag.")
    add_vehicle_argument(parser)
    parser.add_argument("--radius", type=number, default=math.inf,
                        help="turn radius R, m (+ left, - right; default inf: straight running)")
    parser.add_argument("--speed", type=number, required=True, help="vehicle speed V, m/s")
    parser.add_argument("--frequency", metavar="LOW:HIGH", default=None,
                        help=f"frequency range, Hz (default {DEFAULT_FREQUENCIES[0]:g}:{DEFAULT_FREQUENCIES[1]:g}), "
                             "logarithmic")
    parser.add_argument("--points", type=int, default=DEFAULT_POINTS,
                        help=f"frequencies in the range (default {DEFAULT_POINTS})")
    parser.add_argument("--json", action="store_true", help="print the result as JSON (SI; gains per unit input)")
    parser.add_argument("--csv", metavar="FILE", help="write gain and phase per frequency as CSV")
    parser.add_argument("--plot", metavar="FILE", help="draw the Bode figure of every vehicle")
    add_vehicle_options(parser)
    parser.set_defaults(func=run)


def _range(text: str | None) -> tuple[float, float]:
    """``--frequency LOW:HIGH`` in Hz (default :data:`DEFAULT_FREQUENCIES`)."""
    if text is None:
        return DEFAULT_FREQUENCIES
    pieces = text.split(":")
    if len(pieces) != 2:
        raise SpecificationError(f"--frequency {text!r}: give the range as LOW:HIGH in Hz (e.g. 0.05:5)")
    try:
        low, high = (float(p) for p in pieces)
    except ValueError:
        raise SpecificationError(f"--frequency {text!r}: LOW and HIGH must be numbers in Hz") from None
    return low, high


def run(args: argparse.Namespace) -> int:
    if not (math.isfinite(args.speed) and args.speed > 0):
        raise SpecificationError(f"--speed must be a finite speed > 0 m/s, got {args.speed:g}")
    if args.radius == 0 or math.isnan(args.radius):
        raise SpecificationError("--radius must be non-zero (inf: straight running); a turn on the spot has no "
                                 "steering frequency response here")
    frequencies = frequency_grid(*_range(args.frequency), points=args.points)
    results = [frequency_response(vehicle, radius=args.radius, speed=args.speed, frequency_hz=frequencies)
               for vehicle in progress(args, vehicles_from_args(args), "vehicles")]
    failed = [r for r in results if not r.success]
    if args.json:
        data = [r.to_dict() for r in results]
        print(json.dumps(json_safe(data[0] if len(data) == 1 else data), indent=2, allow_nan=False))
    else:
        for result in results:
            if result.success:
                print(summary(result))
    if args.csv:
        _write_csv(args.csv, [r for r in results if r.success])
        print(f"wrote {args.csv}", file=sys.stderr if args.json else sys.stdout)
    if args.plot:
        from ..report.frequency import bode_figure

        bode_figure(results, args.plot)
        print(f"wrote {args.plot}", file=sys.stderr if args.json else sys.stdout)
    for result in failed:
        print(f"handling frequency-response: {result.vehicle}: {result.message}", file=sys.stderr)
    return 1 if failed else 0


def summary(result: FrequencyResponse) -> str:
    """The characteristic values of every response, one row each, in the units a person reads."""
    rows = []
    for name, response in result.responses.items():
        factor, unit = shown_gain(name, result.steering_unit)

        def f(value: float, digits: int = 4) -> str:
            return f"{value:.{digits}g}" if math.isfinite(value) else "—"
        rows.append([name.replace("_", " "), f"{factor * response.steady_state_gain:.4g} {unit}",
                     f(response.resonance_frequency), f(response.peak_ratio, 3), f(response.bandwidth),
                     f(response.phase_1hz_deg, 3), f(response.time_lag_1hz, 3)])
    lag = result.yaw_to_lateral_lag
    return (f"{result.vehicle}: {result.message}\n"
            + table(["response", "steady-state gain", "resonance [Hz]", "peak ratio", "bandwidth -3 dB [Hz]",
                     "phase at 1 Hz [deg]", "time lag at 1 Hz [s]"], rows)
            + (f"\nlateral acceleration lags the yaw rate by {lag:.3g} s at 1 Hz" if math.isfinite(lag) else ""))


def _write_csv(path: str, results: Sequence[FrequencyResponse]) -> None:
    names, columns = ["vehicle", "frequency_hz"], []
    vehicles = np.concatenate([[r.vehicle] * r.frequency_hz.size for r in results])
    columns += [vehicles.astype(object), np.concatenate([r.frequency_hz for r in results])]
    responses = [n for n in ("yaw_rate", "lateral_acceleration", "sideslip", "roll_angle")
                 if any(n in r.responses for r in results)]
    for name in responses:
        for part in ("gain", "phase_deg"):
            names.append(f"{name}_{part}")
            columns.append(np.concatenate([getattr(r.responses[name], part) if name in r.responses
                                           else np.full(r.frequency_hz.size, np.nan) for r in results]))
    write_csv(path, names, columns)
