"""``handling sweep``: a design-space sweep (vehicle variants × operating points), locally or on Dask."""

from __future__ import annotations

import argparse
import sys

from ..sweep import INSTALL_HINT, MAX_POINTS, MAX_VARIANTS, check_scheduler, load_spec, run_sweep, show_value
from .arguments import add_vehicle_options, count


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "sweep", help="trim the cross product of vehicle variants and operating points (locally or on Dask)",
        description="Sweep a design space: the specification (TOML) names the base vehicle, the vehicle-file "
                    "keys to vary ([vary]: lists, {start, stop, step} or 'start:stop:step'), two operating-point "
                    "quantities ([points], e.g. radius and speed) and the outputs; every variant is trimmed at "
                    "every point. Results go to FOLDER/ as one Parquet file per chunk (one variant and a block of "
                    "its points) plus _manifest.json; a run that is stopped and started again computes only the "
                    "chunks that are missing or damaged.")
    parser.add_argument("spec", metavar="SPEC.toml", help="the sweep specification")
    parser.add_argument("--out", required=True, metavar="FOLDER", help="output folder (created; continued if it "
                                                                       "holds this sweep already)")
    parser.add_argument("--scheduler", metavar="ADDRESS",
                        help=f"run on a Dask distributed cluster, e.g. tcp://host:8786 (needs {INSTALL_HINT})")
    parser.add_argument("--csv", nargs="?", const=True, default=False, metavar="FILE",
                        help="also write every row into one CSV file: FILE (- for standard output), or "
                             "FOLDER/_results.csv without a name")
    parser.add_argument("--threads", type=count, metavar="N",
                        help="threads of each chunk's batched trim (default: every core locally, 1 on Dask)")
    parser.add_argument("--overwrite", action="store_true",
                        help="replace the results of another specification in FOLDER")
    parser.add_argument("--dry-run", action="store_true", help="check the specification and show the plan; "
                                                               "solve nothing")
    parser.add_argument("--max-variants", type=count, default=MAX_VARIANTS,
                        help=f"refuse specifications with more variants (default {MAX_VARIANTS:,})")
    parser.add_argument("--max-points", type=count, default=MAX_POINTS,
                        help=f"refuse specifications with more trims, variants x points (default {MAX_POINTS:,})")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_vehicle_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.scheduler is not None:
        check_scheduler(args.scheduler)
    spec = load_spec(args.spec, max_variants=args.max_variants, max_points=args.max_points, terrain=args.terrain,
                     powertrain=not (args.no_powertrain or args.thesis), roll=not (args.no_roll or args.thesis),
                     lag=not (args.no_lag or args.thesis))
    print(spec.describe())
    if spec.variations:
        print("varied: " + "; ".join(f"{v.key} ({v.dotted}) = {', '.join(show_value(x) for x in v.values)}"
                                     for v in spec.variations))
    print("columns: " + ", ".join(name for name, _ in spec.columns()))
    if args.dry_run:
        return 0
    args.kept_on_interrupt = (f"the finished chunks are kept in {args.out}/ - run the same command again to compute "
                              "only the missing ones")
    result = run_sweep(spec, args.out, scheduler=args.scheduler, csv=args.csv,
                       progress=False if args.no_progress else None, threads=args.threads,
                       overwrite=args.overwrite)
    print(result.summary())
    for failure in result.failed:
        print(f"handling sweep: {failure.describe()}", file=sys.stderr)
    if result.failed:
        print(f"handling sweep: {result.message}", file=sys.stderr)
        return 1
    return 0
