"""``handling vehicles``: list the shipped vehicles, or show one's resolved parameters."""

from __future__ import annotations

import argparse
import json

from ..report.text import json_safe
from ..vehicle import load_vehicle, shipped_vehicles, vehicle_toml


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("vehicles", help="list the shipped vehicles or show one",
                            description="List the shipped vehicles, or show the resolved parameters of "
                                        "one (a shipped name or a TOML path).")
    parser.add_argument("--show", metavar="NAME", help="a shipped vehicle name or a path to a TOML file")
    parser.add_argument("--json", action="store_true", help="print the parameters as JSON (same keys as the file)")
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.show is None:
        rows = []
        for name in shipped_vehicles():
            vehicle = load_vehicle(name)
            rows.append((name, vehicle.name, vehicle.steering, vehicle.contact, str(vehicle.axle_count)))
        if args.json:
            print(json.dumps([dict(zip(("name", "display_name", "steering", "contact", "axles"), r)) for r in rows],
                             indent=2))
            return 0
        width = max(len(r[0]) for r in rows)
        print(f"{'name'.ljust(width)}  display  steering   contact  axles")
        for r in rows:
            print(f"{r[0].ljust(width)}  {r[1].ljust(7)}  {r[2].ljust(9)}  {r[3].ljust(7)}  {r[4]}")
        return 0
    vehicle = load_vehicle(args.show)
    if args.json:
        print(json.dumps(json_safe(vehicle.to_dict()), indent=2, allow_nan=False))
        return 0
    print(vehicle_toml(vehicle), end="")
    return 0
