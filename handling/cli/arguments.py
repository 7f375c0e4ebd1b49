"""Argument types and conventions shared by the commands."""

from __future__ import annotations

import argparse
import dataclasses
import math
import re
from typing import TYPE_CHECKING, TypeVar

import numpy as np

if TYPE_CHECKING:
    from collections.abc import Iterable, Iterator
    from typing import Any
    from ..vehicle import Vehicle
    from ..vehicle.files import VehicleLike

_T = TypeVar("_T")

#: Most values one list or range option may expand to (their product is checked by the command).
MAX_VALUES = 1_000_000

#: A value that starts with a minus sign and is a number, a list or a range: ``-15,-100``,
#: ``-1e3``, ``-100:-15:5``, ``-inf`` (argparse would take it for an option).
NEGATIVE_VALUE = re.compile(r"^-(\d|\.\d|inf\b|infinity\b)", re.IGNORECASE)


def number(text: str) -> float:
    """One number (``inf`` allowed, NaN refused), for argparse ``type=``."""
    text = text.strip()
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if math.isnan(value):
        raise argparse.ArgumentTypeError("NaN is not a value")
    return value


def finite_number(text: str) -> float:
    """One finite number."""
    value = number(text)
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"{text!r} must be finite")
    return value


def positive_number(text: str) -> float:
    """One finite number > 0."""
    value = finite_number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be > 0")
    return value


def non_negative_number(text: str) -> float:
    """One finite number >= 0."""
    value = finite_number(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 0")
    return value


def count(text: str) -> int:
    """A whole number >= 1."""
    try:
        value = int(text.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"{text!r} must be >= 1")
    return value


def range_count(start: float, stop: float, step: float) -> float:
    """How many values ``start:stop:step`` (stop included) has, computed without building them
    (``inf`` when there are more than a float can count, e.g. ``0:1e308:1e-308``)."""
    steps = (stop - start) / step
    return math.floor(steps + 1e-9) + 1 if math.isfinite(steps) else math.inf


def number_list(text: str) -> list[float]:
    """``"15,100,1000"``, ``"1:20:0.5"`` (start:stop:step, stop included) or a mix of both."""
    values: list[float] = []
    for part in text.split(","):
        if not part.strip():
            raise argparse.ArgumentTypeError(f"empty item in {text!r}")
        if ":" in part:
            pieces = part.split(":")
            if len(pieces) != 3:
                raise argparse.ArgumentTypeError(f"range {part!r} must be start:stop:step")
            start, stop, step = (number(p) for p in pieces)
            if not all(map(math.isfinite, (start, stop, step))):
                raise argparse.ArgumentTypeError(f"range {part!r} must have finite numbers")
            if step == 0 or (stop - start) * step < 0:
                raise argparse.ArgumentTypeError(
                    f"range {part!r}: the step must be non-zero and lead from start to stop")
            size = range_count(start, stop, step)
            if size + len(values) > MAX_VALUES:
                many = f"{size:,}" if math.isfinite(size) else "too many"
                raise argparse.ArgumentTypeError(f"range {part!r} has {many} values; at most {MAX_VALUES:,} in one "
                                                 "option (a larger step gives fewer)")
            # 12 significant digits: 0.1 + 2 * 0.1 is the 0.3 that was written
            values += [float(f"{v:.12g}") for v in start + step * np.arange(size)]
        else:
            values.append(number(part))
    return values


class Ordered(argparse.Action):
    """Stores the value and remembers the order in which such options were given
    (``namespace.order``), e.g. which of two grid axes is the outer one."""

    def __call__(self, parser: argparse.ArgumentParser, namespace: argparse.Namespace, values: Any,
                 option_string: str | None = None) -> None:
        setattr(namespace, self.dest, values)
        order = list(getattr(namespace, "order", None) or [])
        if self.dest in order:
            order.remove(self.dest)
        namespace.order = order + [self.dest]


def attach_negative_values(argv: list[str], value_options: set[str]) -> list[str]:
    """``--radius -15,-100`` -> ``--radius=-15,-100`` for options that take a value, so that a
    value starting with a minus sign (a right turn, a negative speed) is not taken for an option."""
    out: list[str] = []
    k = 0
    while k < len(argv):
        token = argv[k]
        if token in value_options and k + 1 < len(argv) and NEGATIVE_VALUE.match(argv[k + 1]):
            out.append(f"{token}={argv[k + 1]}")
            k += 2
            continue
        out.append(token)
        k += 1
    return out


def value_options(parser: argparse.ArgumentParser) -> set[str]:
    """Every option string of ``parser`` and its sub-parsers that takes a value."""
    found: set[str] = set()
    for action in parser._actions:  # argparse has no public accessor for its actions
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                found |= value_options(sub)
        elif action.option_strings and action.nargs != 0:
            found.update(action.option_strings)
    return found


#: Options that name a file a command writes, with an example name for the message.
OUTPUT_FILES = {"csv": "results.csv", "plot": "figure.png", "out": "new.toml"}
#: Commands whose ``--out`` names a folder.
FOLDER_OUTPUTS = ("report", "sweep")


def check_output_paths(args: argparse.Namespace) -> None:
    """Refuse an output option that names no file before anything is computed: an empty name
    (``--csv ''``), or a folder where a file is written (``--csv newdir/``, ``--plot .``); ``--csv -``
    (standard output) beside ``--json``, which writes there too.

    Raises
    ------
    PathError
        Naming the option, the value and what to give instead.
    """
    import os

    from ..errors import PathError

    from ..tabular import STANDARD_OUTPUT

    if getattr(args, "csv", None) == STANDARD_OUTPUT and getattr(args, "json", False):
        raise PathError("--csv - and --json both write to standard output; name a file for one of them, "
                        "e.g. --csv results.csv")
    for dest, example in OUTPUT_FILES.items():
        value = getattr(args, dest, None)
        if not isinstance(value, str) or (dest == "csv" and value == STANDARD_OUTPUT):
            continue  # not given, a flag (``sweep --csv``), or standard output
        option = f"--{dest} {value!r}"
        if dest == "out" and args.command in FOLDER_OUTPUTS:
            if not value.strip():
                raise PathError(f"{option}: the name is empty; name a folder, e.g. --out results")
            continue
        if not value.strip():
            raise PathError(f"{option}: the name is empty; name a file, e.g. --{dest} {example}")
        if value.endswith(tuple(sep for sep in (os.sep, os.altsep) if sep)) or os.path.isdir(value):
            folder = value.rstrip(os.sep + (os.altsep or ""))
            raise PathError(f"{option} names a folder; name a file, e.g. --{dest} "
                            f"{os.path.join(folder or os.sep, example)}")


def vehicle_list(text: str) -> list[str]:
    """``--vehicle NAME[,NAME...]``: shipped vehicle names or TOML paths, comma-separated, for
    argparse ``type=`` (an empty name refused)."""
    names = [part.strip() for part in text.split(",")]
    if not all(names):
        raise argparse.ArgumentTypeError(f"{text!r} has an empty vehicle name; give names or files separated by "
                                         "commas, e.g. 8rwtv,10rwtv")
    return names


def add_vehicle_argument(parser: argparse.ArgumentParser, required: bool = True, default: str = "") -> None:
    """``--vehicle NAME[,NAME...]``, the same in every command: one vehicle or several, each run in
    turn (:func:`vehicle_list`); ``default`` says what is run without it when not ``required``."""
    parser.add_argument("--vehicle", type=vehicle_list, required=required, default=None, metavar="NAME[,NAME...]",
                        help="shipped vehicle name(s) (see 'handling vehicles') or TOML path(s), comma-separated: "
                             "each vehicle in turn" + (f" (default: {default})" if default else ""))


def add_vehicle_options(parser: argparse.ArgumentParser) -> None:
    """``--terrain NAME|FILE``: drive on a soft terrain (``handling terrains`` lists them);
    ``--no-powertrain``: the vehicle without its powertrain and steering lock; ``--no-roll``: with
    the rigid load transfer (without its suspensions in roll); ``--no-lag``: without its contacts'
    relaxation lengths; ``--thesis``: all three, the thesis's model; ``--cross-slope``."""
    parser.add_argument("--terrain", metavar="NAME|FILE", default=None,
                        help="drive on a soft terrain instead of the vehicle's ground: a shipped terrain "
                             "(see 'handling terrains') or a terrain TOML file (Bekker-Janosi soil law)")
    parser.add_argument("--no-powertrain", action="store_true",
                        help="leave out the vehicle's [powertrain] and steering lock (the thesis's model: only the "
                             "ground and the model's validity limit a steady state)")
    parser.add_argument("--no-lag", action="store_true",
                        help="leave out the contacts' relaxation lengths (axles.relaxation_length): the forces follow "
                             "the slips at once, as in the thesis (trims are the same either way)")
    parser.add_argument("--thesis", action="store_true",
                        help="the thesis's model: --no-powertrain --no-roll --no-lag together")
    parser.add_argument("--cross-slope", type=float, metavar="DEG", default=None,
                        help="the ground's slope across the vehicle, degrees (+: the left side higher, so gravity "
                             "pulls to the right; default: the vehicle's environment.cross_slope, level)")
    parser.add_argument("--no-roll", action="store_true",
                        help="leave out the vehicle's [suspension]: the thesis's rigid load transfer, no roll angle, "
                             "and a wheel's lift-off ends the model's validity instead of rollover")


def on_slope(vehicle: Vehicle, grade: float | None = None, cross_slope: float | None = None) -> Vehicle:
    """The vehicle on the road grade ``grade`` and the cross slope ``cross_slope`` (degrees,
    ``--grade`` and ``--cross-slope``; None: the vehicle's own)."""
    from ..errors import SpecificationError
    from ..units import to_si

    slopes = {}
    for key, value in (("grade", grade), ("cross_slope", cross_slope)):
        if value is None:
            continue
        option = "--" + key.replace("_", "-")
        if not (math.isfinite(value) and abs(value) < 45):
            raise SpecificationError(f"{option} must be a slope in degrees with |{option[2:]}| < 45, got {value:g}")
        slopes[key] = float(to_si(key, value))
    return dataclasses.replace(vehicle, environment=dataclasses.replace(vehicle.environment, **slopes)) if slopes \
        else vehicle


def vehicle_from_args(args: argparse.Namespace, vehicle: VehicleLike | None = None) -> Vehicle:
    """The vehicle of ``--vehicle`` (or ``vehicle``) loaded, on ``--terrain`` when one is given,
    without its powertrain with ``--no-powertrain``, its suspensions in roll with ``--no-roll``, its
    contacts' relaxation lengths with ``--no-lag`` (all three: ``--thesis``),
    on ``--grade`` (where the command has it) and ``--cross-slope``."""
    from ..vehicle import load_vehicle, with_terrain

    if vehicle is None:
        (vehicle,) = args.vehicle if isinstance(args.vehicle, list) else [args.vehicle]
    vehicle = load_vehicle(vehicle)
    vehicle = vehicle.with_parts(powertrain=not (args.no_powertrain or args.thesis),
                                 roll=not (args.no_roll or args.thesis), lag=not (args.no_lag or args.thesis))
    vehicle = on_slope(vehicle, getattr(args, "grade", None), args.cross_slope)
    return vehicle if args.terrain is None else with_terrain(vehicle, args.terrain)


def vehicles_from_args(args: argparse.Namespace) -> list[Vehicle]:
    """Every vehicle of ``--vehicle`` as :func:`vehicle_from_args` loads it, in the order given."""
    return [vehicle_from_args(args, name) for name in args.vehicle]


def progress(args: argparse.Namespace, items: Iterable[_T], unit: str) -> Iterator[_T]:
    """``items`` one by one, with a progress bar on stderr while they run (tqdm, on a terminal
    only; none for a single item, with ``--quiet`` or ``--no-progress``)."""
    from ..trim.engine import progress_bar

    items = list(items)
    quiet = getattr(args, "quiet", False) or getattr(args, "no_progress", False)
    bar = progress_bar(len(items), False if quiet or len(items) < 2 else None, unit)
    try:
        for item in items:
            yield item
            bar.update(1)
    finally:
        bar.close()


def one_or_list(records: list[_T]) -> _T | list[_T]:
    """A command's JSON: the one record, or the list of them (several vehicles or points)."""
    return records[0] if len(records) == 1 else records


def print_json(args: argparse.Namespace, data: Any, what: str) -> None:
    """Print ``data`` as JSON (SI, null where undefined) — the command's one output on stdout; a
    ``--csv FILE`` written beside it is named on stderr. ``what``: the thing printed, for the
    interrupt message ("the curve is")."""
    import json
    import sys

    from ..report.text import json_safe

    print(json.dumps(json_safe(data), indent=2, allow_nan=False))
    args.kept_on_interrupt = f"{what} printed (JSON)" + ("; no figure was written" if args.plot else "")
    if args.csv:
        print(f"wrote {args.csv}", file=sys.stderr)
