"""``handling report``: the stability-factor report (Markdown + PNG), vehicles side by side."""

from __future__ import annotations

import argparse
import math

from ..errors import SpecificationError
from ..stability import NEUTRAL_TOLERANCE
from ..vehicle import shipped_vehicles
from .arguments import add_vehicle_argument, add_vehicle_options, vehicle_from_args


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "report", help="write the stability-factor report (Markdown with PNG plots)",
        description="Analyse the vehicles (linear criteria at static conditions and at 100 m / 15 m at 7 m/s, "
                    "constant-radius sweeps at 15, 100 and 1000 m, gains at constant steering input 0.1) and "
                    "write stability_report.md with its PNG figures into --out.")
    add_vehicle_argument(parser, required=False, default="every shipped vehicle")
    parser.add_argument("--out", required=True, help="output directory (created if missing)")
    parser.add_argument("--quick", action="store_true", help="a reduced speed grid (for CI)")
    parser.add_argument("--tolerance", type=float, default=NEUTRAL_TOLERANCE,
                        help=f"neutral band of the static margin -S/(C L) (default {NEUTRAL_TOLERANCE:g})")
    parser.add_argument("--no-variant", action="store_true",
                        help="leave out the ASWV with shape exponents 12/10.7/9.4 (thesis Fig. 50)")
    add_vehicle_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..report.stability import write_report

    if not math.isfinite(args.tolerance) or args.tolerance < 0:
        raise SpecificationError(f"--tolerance must be a finite number >= 0, got {args.tolerance:g}")
    vehicles = [vehicle_from_args(args, name) for name in (args.vehicle or shipped_vehicles())]
    written: list = []
    try:
        report = write_report(vehicles, args.out, quick=args.quick, tolerance=args.tolerance,
                              variant=not args.no_variant, written=written,
                              progress=False if getattr(args, "quiet", False) else None)
    except KeyboardInterrupt:
        if written:  # the figures are complete files; the report that refers to them is not written
            args.kept_on_interrupt = (f"{len(written)} figures were written ({', '.join(p.name for p in written)} in "
                                      f"{args.out}); stability_report.md was not")
        raise
    args.kept_on_interrupt = f"the report and its {len(report.figures)} figures are written to {args.out}"
    print(f"wrote {report.markdown}")
    for path in report.figures:
        print(f"wrote {path}")
    return 0
