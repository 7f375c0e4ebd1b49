"""``handling terrains``: list the shipped soft-ground terrains, or show one's parameters."""

from __future__ import annotations

import argparse
import json
from typing import TYPE_CHECKING

from ..report.text import json_safe
from ..units import label, to_shown
from ..vehicle.terrain import TERRAIN_UNITS, load_terrain, shipped_terrains

if TYPE_CHECKING:
    from collections.abc import Iterable
    from typing import Any
    from ..vehicle import Terrain

#: the columns of the listing: header (in the unit shown, :mod:`handling.units`) and key
_COLUMNS = (
    ("n [-]", "sinkage_exponent"),
    (label("cohesive_modulus", "k_c"), "cohesive_modulus"),
    (label("frictional_modulus", "k_phi"), "frictional_modulus"),
    (label("cohesion", "c"), "cohesion"),
    (label("friction_angle", "phi"), "friction_angle"),
    ("K [m]", "shear_deformation_modulus"),
)


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser("terrains", help="list the shipped soft-ground terrains or show one",
                            description="List the shipped soft-ground terrains (Bekker, Mohr-Coulomb and "
                                        "Janosi-Hanamoto parameters), or show the parameters of one (a "
                                        "shipped name or a TOML path).")
    parser.add_argument("--show", metavar="NAME|FILE", help="a shipped terrain name or a path to a TOML file")
    parser.add_argument("--json", action="store_true",
                        help="print JSON (SI units, same keys as the file, plus friction_angle_deg)")
    parser.set_defaults(func=run)


def _entry(terrain: Terrain) -> dict[str, Any]:
    """A terrain's file keys (SI) and its friction angle in degrees."""
    data = terrain.to_dict()
    data["friction_angle_deg"] = to_shown("friction_angle", terrain.friction_angle)
    return data


def _table(terrains: Iterable[Terrain]) -> None:
    rows = [[t.name] + [f"{to_shown(key, getattr(t, key)):g}" for _, key in _COLUMNS] for t in terrains]
    header = ["name"] + [title for title, _ in _COLUMNS]
    widths = [max(len(cell) for cell in column) for column in zip(header, *rows)]
    for row in [header] + rows:
        cells = [row[0].ljust(widths[0])] + [cell.rjust(w) for cell, w in zip(row[1:], widths[1:])]
        print("  ".join(cells).rstrip())


def run(args: argparse.Namespace) -> int:
    if args.show is None:
        terrains = [load_terrain(name) for name in shipped_terrains()]
        if args.json:
            print(json.dumps(json_safe([_entry(t) for t in terrains]), indent=2, allow_nan=False))
        else:
            _table(terrains)
        return 0
    terrain = load_terrain(args.show)
    if args.json:
        print(json.dumps(json_safe(_entry(terrain)), indent=2, allow_nan=False))
        return 0
    for key, value in terrain.to_dict().items():
        line = f"{key} = {json.dumps(value) if isinstance(value, str) else repr(value)}"
        if key in TERRAIN_UNITS:
            line += f"  # {TERRAIN_UNITS[key]}"
        if key == "friction_angle":
            line += f" ({to_shown(key, value):.4g} deg)"
        print(line)
    return 0
