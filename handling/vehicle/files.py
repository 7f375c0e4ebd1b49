"""Vehicle files: the one loader.

A vehicle is described in a TOML file (keys in the README's "Vehicle files"); the five thesis
vehicles ship inside the package (``handling/vehicle/shipped/``). :func:`load_vehicle` accepts a
shipped name, a path or a :class:`~handling.vehicle.Vehicle` and returns a validated vehicle;
:func:`vehicle_from_dict` builds one from parsed contents. Every problem raises
:class:`~handling.errors.VehicleError` naming the file, the key and the reason.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Callable, Iterable
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any, TypeAlias

from ..errors import TerrainError, VehicleError
from ..inputs import parse_toml, read_toml
from .checks import positive, shipped_names
from .laws import LAW_PARAMETERS
from .parameters import MAX_AXLES, Axles, Environment, Ground, Hull, Vehicle
from .powertrain import Powertrain
from .suspension import Suspension
from .terrain import TERRAIN_PARAMETERS, Terrain, load_terrain

_TOP_KEYS = {"name", "steering", "contact", "driveline", "description", "hull", "axles", "ground", "environment",
             "powertrain", "suspension"}
_SECTION_KEYS = {
    "hull": {f.name for f in dataclasses.fields(Hull)},
    "axles": {"positions", "count", "span", "suspension_stiffness", "rolling_radius", "steered", "ackermann",
              "contact_width", "contact_length", "wheel_diameter", "max_steer_angle", "relaxation_length",
              "longitudinal_relaxation_length"},
    "ground": {f.name for f in dataclasses.fields(Ground)},
    "environment": {f.name for f in dataclasses.fields(Environment)},
}
_OPTIONAL = {"hull": {"overall_length", "overall_width", "ground_clearance"},
             "axles": {"positions", "count", "span", "steered", "ackermann", "contact_width", "contact_length",
                       "wheel_diameter", "max_steer_angle", "relaxation_length",
                       "longitudinal_relaxation_length"},
             "ground": set(LAW_PARAMETERS) | {"terrain"},
             "environment": {"cross_slope"}}
def file_keys() -> frozenset[str]:
    """Every numeric-or-not key of a vehicle file's sections (``[hull]``, ``[axles]``, ``[ground]``,
    ``[environment]``, ``[suspension]``, ``[powertrain]``), without the section."""
    keys = set().union(*_SECTION_KEYS.values(), LAW_PARAMETERS)
    return frozenset(keys | {f.name for cls in (Suspension, Powertrain) for f in dataclasses.fields(cls)})


#: the order in which the shipped vehicles are listed (the thesis's)
_SHIPPED_ORDER = ("aswv", "sswv", "6rwtv", "8rwtv", "10rwtv")
#: What every function taking a vehicle accepts (:func:`load_vehicle`): a :class:`Vehicle`, a
#: shipped vehicle's name or the path of a vehicle file.
VehicleLike: TypeAlias = Vehicle | str | Path


def _shipped_folder() -> Traversable:
    return resources.files("handling.vehicle") / "shipped"


def shipped_vehicles() -> list[str]:
    """Names of the vehicles that ship with the package (``aswv``, ``sswv``, ``6rwtv``, ...)."""
    return list(shipped_names("shipped", _SHIPPED_ORDER))


def _axle_positions(section: dict[str, Any]) -> tuple[float, ...]:
    has_positions = "positions" in section
    has_count = "count" in section or "span" in section
    if has_positions and has_count:
        raise VehicleError("give either 'positions' or 'count' + 'span', not both", "axles.positions")
    if has_positions:
        value = section["positions"]
        if not isinstance(value, list):
            raise VehicleError("must be a list of axle positions in m, front first", "axles.positions")
        return tuple(value)
    if "count" not in section or "span" not in section:
        missing = "count" if "count" not in section else "span"
        raise VehicleError("missing: give 'positions', or 'count' and 'span'", f"axles.{missing}")
    count = section["count"]
    if isinstance(count, bool) or not isinstance(count, int) or count < 2:
        raise VehicleError(f"must be an integer >= 2, got {count!r}", "axles.count")
    if count > MAX_AXLES:
        raise VehicleError(f"must be at most {MAX_AXLES} (the model grows with the axle count and trims would take "
                           f"minutes each), got {count}", "axles.count")
    span = positive(section["span"], "axles.span")
    return tuple(span / 2 - i * span / (count - 1) for i in range(count))


def vehicle_from_dict(data: dict[str, Any], source: str = "<memory>") -> Vehicle:
    """Build a validated :class:`Vehicle` from the parsed contents of a vehicle file.

    Raises
    ------
    VehicleError
        For unknown, missing or mistyped keys and non-physical values; the message names the
        source, the key and the reason.
    """
    try:
        if not isinstance(data, dict):
            raise VehicleError("the top level must be a table of keys")
        for key in data:
            if key not in _TOP_KEYS:
                raise VehicleError(f"unknown key; allowed at the top level: {', '.join(sorted(_TOP_KEYS))}", key)
        for key in ("name", "steering", "contact", "hull", "axles", "ground", "environment"):
            if key not in data:
                raise VehicleError("missing", key)
        for key in ("name", "steering", "contact", "description"):
            if key in data and not isinstance(data[key], str):
                raise VehicleError(f"must be a string, got {type(data[key]).__name__} {data[key]!r}", key)
        if "driveline" in data and not isinstance(data["driveline"], str):
            raise VehicleError(f"must be a string, \"locked\" or \"open\", got {data['driveline']!r}", "driveline")
        sections = {}
        for section, allowed in _SECTION_KEYS.items():
            table = data[section]
            if not isinstance(table, dict):
                raise VehicleError(f"must be a table [{section}]", section)
            for key in table:
                if key not in allowed:
                    raise VehicleError(f"unknown key; allowed in [{section}]: {', '.join(sorted(allowed))}",
                                       f"{section}.{key}")
            for key in sorted(allowed - _OPTIONAL.get(section, set())):
                if key not in table:
                    raise VehicleError("missing", f"{section}.{key}")
            sections[section] = table
        axles_table = dict(sections["axles"])
        positions = _axle_positions(axles_table)
        axles = Axles(positions=positions,
                      suspension_stiffness=axles_table["suspension_stiffness"],
                      rolling_radius=axles_table["rolling_radius"],
                      steered=axles_table.get("steered", ()),
                      ackermann=axles_table.get("ackermann"),
                      contact_width=axles_table.get("contact_width"),
                      contact_length=axles_table.get("contact_length"),
                      wheel_diameter=axles_table.get("wheel_diameter"),
                      max_steer_angle=axles_table.get("max_steer_angle"),
                      relaxation_length=axles_table.get("relaxation_length"),
                      longitudinal_relaxation_length=axles_table.get("longitudinal_relaxation_length"))
        ground_table = dict(sections["ground"])
        if not isinstance(ground_table["law"], str):
            raise VehicleError(f"must be a string, got {ground_table['law']!r}", "ground.law")
        if "terrain" in ground_table:
            ground_table.update(_terrain_parameters(ground_table, source))
        return Vehicle(name=data["name"], steering=data["steering"], contact=data["contact"],
                       hull=Hull(**sections["hull"]), axles=axles, ground=Ground(**ground_table),
                       environment=Environment(**sections["environment"]), driveline=data.get("driveline"),
                       powertrain=_powertrain(data.get("powertrain")),
                       suspension=_suspension(data.get("suspension")),
                       description=data.get("description", ""), source=source)
    except TerrainError:
        raise  # it names its own file
    except VehicleError as error:
        raise error.with_source(source) from None


def _optional_table(table: Any, section: str, cls: type[Powertrain | Suspension],
                    required: Iterable[str]) -> dict[str, Any] | None:
    """An optional table (``[powertrain]``, ``[suspension]``) checked for unknown and missing keys
    against the dataclass ``cls`` (``required`` its keys a table must give), or None if absent."""
    if table is None:
        return None
    if not isinstance(table, dict):
        raise VehicleError(f"must be a table [{section}]", section)
    allowed = {f.name for f in dataclasses.fields(cls)}
    for key in table:
        if key not in allowed:
            raise VehicleError(f"unknown key; allowed in [{section}]: {', '.join(sorted(allowed))}", f"{section}.{key}")
    for key in required:
        if key not in table:
            raise VehicleError("missing", f"{section}.{key}")
    return table


def _powertrain(table: Any) -> Powertrain | None:
    """The ``[powertrain]`` table (optional) as a :class:`Powertrain`."""
    table = _optional_table(table, "powertrain", Powertrain, ("max_power", "transmission_efficiency",
                                                              "max_peripheral_speed", "driveline_inertia",
                                                              "speed_response_time"))
    if table is None:
        return None
    if "steering_drive" in table and not isinstance(table["steering_drive"], str):
        raise VehicleError(f"must be a string, got {table['steering_drive']!r}", "powertrain.steering_drive")
    return Powertrain(**table)

#: the specifications' switches of the parts a vehicle file switches on (sweep and design
#: specifications: ``powertrain = false``, ``roll = false``), with what false leaves out
PART_SWITCHES = {"powertrain": "the vehicle without its powertrain and steering lock",
                 "roll": "the vehicle without its suspensions in roll: the rigid load transfer",
                 "lag": "the vehicle without its contacts' relaxation lengths: forces that follow the slips at once"}


def part_switches(data: dict[str, Any], error: Callable[[str, str], Exception]) -> dict[str, bool]:
    """``{"powertrain": bool, "roll": bool, "lag": bool}`` of a specification's :data:`PART_SWITCHES` (true where
    absent); ``error(key, reason)`` makes the exception for a value that is not true or false."""
    switches = {}
    for key, meaning in PART_SWITCHES.items():
        value = data.get(key, True)
        if not isinstance(value, bool):
            raise error(key, f"must be true or false (false: {meaning}), got {value!r}")
        switches[key] = value
    return switches


def _suspension(table: Any) -> Suspension | None:
    """The ``[suspension]`` table (optional) as a :class:`Suspension`."""
    required = sorted({f.name for f in dataclasses.fields(Suspension)} - set(Suspension.OPTIONAL))
    table = _optional_table(table, "suspension", Suspension, required)
    return None if table is None else Suspension(**table)

def _terrain_parameters(ground: dict[str, Any], source: str) -> dict[str, Any]:
    """The six soil parameters of the terrain a ``[ground]`` table names (relative paths from the
    vehicle file's folder), and its name."""
    name = ground["terrain"]
    if not isinstance(name, str):
        raise VehicleError(f"must be a terrain name or a path to a terrain file, got {name!r}", "ground.terrain")
    base = None if source.startswith(("shipped:", "<")) else Path(source).parent
    terrain = load_terrain(name, base)
    values = {key: getattr(terrain, key) for key in TERRAIN_PARAMETERS}
    # the parameters may stand beside the name (as a vehicle's to_dict writes them) only if they are its own
    differ = [key for key in TERRAIN_PARAMETERS if key in ground and ground[key] != values[key]]
    if differ:
        raise VehicleError(f"give the terrain or its parameters, not both: {', '.join(differ)} given with it "
                           f"differ from those of {terrain.name!r}", "ground.terrain")
    return {**values, "terrain": terrain.name}


def with_terrain(vehicle: str | Path | Vehicle, terrain: str | Path | Terrain, base: Path | None = None) -> Vehicle:
    """The vehicle on a soft terrain: its ground law replaced by ``bekker_janosi`` with the
    terrain's soil (a :class:`~handling.vehicle.terrain.Terrain`, a shipped name or a path).

    The contact geometry comes from the vehicle's ``[axles]`` (``contact_width`` and
    ``contact_length`` or ``wheel_diameter``), a tracked hull's ``ground_clearance`` from
    ``[hull]``; the rolling-resistance coefficients are kept as the running gear's internal
    resistance, to which the soil's compaction resistance adds (docs/design.md §10).

    Raises
    ------
    VehicleError
        For a bad terrain, or a vehicle without the contact geometry (naming the missing key).
    """
    vehicle = load_vehicle(vehicle)
    terrain = load_terrain(terrain, base)
    ground = Ground(law="bekker_janosi", rolling_resistance=vehicle.ground.rolling_resistance,
                    rolling_resistance_speed=vehicle.ground.rolling_resistance_speed, terrain=terrain.name,
                    **{key: getattr(terrain, key) for key in TERRAIN_PARAMETERS})
    try:
        return dataclasses.replace(vehicle, ground=ground)
    except TerrainError:
        raise
    except VehicleError as error:
        raise error.with_source(vehicle.source) from None


def load_vehicle(name_or_path: VehicleLike) -> Vehicle:
    """Load a vehicle: a shipped name (``"8rwtv"``, case-insensitive) or a path to a TOML file.

    A :class:`Vehicle` passes through unchanged, so every API function accepts all three.

    Raises
    ------
    VehicleError
        If the name is neither shipped nor an existing file, the file cannot be read, the TOML is
        malformed, or the description is invalid.
    """
    if isinstance(name_or_path, Vehicle):
        return name_or_path
    if not isinstance(name_or_path, (str, Path)):
        raise VehicleError(f"a vehicle is a shipped name, a TOML path or a Vehicle, got "
                           f"{type(name_or_path).__name__}")
    text_name = str(name_or_path)
    shipped = shipped_vehicles()
    if text_name.lower() in shipped and not Path(text_name).suffix:
        return _shipped(text_name.lower())
    path = Path(text_name)
    try:
        exists = path.is_file()
    except (OSError, ValueError) as error:  # a name the file system cannot hold (NUL, too long)
        raise VehicleError(f"is not a usable path: {error}", source=text_name) from None
    if not exists:
        what = "a folder, not a file" if path.is_dir() else "not an existing TOML file"
        raise VehicleError(f"no such vehicle: not one of the shipped vehicles ({', '.join(shipped)}) and {what}",
                           source=text_name)
    return vehicle_from_dict(read_toml(path, VehicleError, "vehicle file"), text_name)


@functools.lru_cache(maxsize=None)
def _shipped(name: str) -> Vehicle:
    """A shipped vehicle, parsed once per process (vehicles are frozen, so one object serves all)."""
    resource = _shipped_folder() / f"{name}.toml"
    source = f"shipped:{name}"
    return vehicle_from_dict(parse_toml(resource.read_text(encoding="utf-8"), VehicleError, "vehicle file", source),
                             source)


def _toml_string(text: str, key: str) -> str:
    """A TOML basic string of ``text``, ASCII only: quotes, backslashes and control characters
    escaped, other non-ASCII characters as ``\\uXXXX`` or, outside the Basic Multilingual Plane,
    ``\\UXXXXXXXX`` (JSON's surrogate pairs are not valid TOML)."""
    if any(0xD800 <= ord(char) <= 0xDFFF for char in text):  # a lone surrogate: no TOML string holds it
        raise VehicleError("holds a lone surrogate (a character that is not valid Unicode), which no vehicle file "
                           "can hold; give it as valid Unicode text", key)
    return '"' + _ascii(text.replace("\\", "\\\\").replace('"', '\\"')) + '"'


def _ascii(text: str) -> str:
    """``text`` with every character outside printable ASCII as a TOML escape (``\\u00E9``)."""
    return "".join(char if 0x20 <= ord(char) < 0x7F else f"\\u{ord(char):04X}" if ord(char) <= 0xFFFF
                   else f"\\U{ord(char):08X}" for char in text)


def _toml_value(value: Any, key: str) -> str:
    if isinstance(value, str):
        return _toml_string(value, key)
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v, key) for v in value) + "]"
    return repr(float(value)) if isinstance(value, float) else repr(value)


def vehicle_toml(vehicle: str | Path | Vehicle, comment: str | None = None) -> str:
    """The vehicle as the text of a vehicle file (its resolved keys, :meth:`Vehicle.to_dict`; a
    shipped terrain by name), readable by :func:`load_vehicle`; ``comment`` as a first line."""
    data = load_vehicle(vehicle).to_dict()
    lines = [f"# {_ascii(comment)}"] if comment else []  # one line, whatever the comment holds
    for key in ("name", "description", "steering", "contact", "driveline"):
        if key in data:
            lines.append(f"{key} = {_toml_value(data[key], key)}")
    for section in ("hull", "axles", "ground", "environment", "powertrain", "suspension"):
        if section not in data:
            continue
        lines += ["", f"[{section}]"]
        lines += [f"{key} = {_toml_value(value, f'{section}.{key}')}" for key, value in data[section].items()]
    return "\n".join(lines) + "\n"
