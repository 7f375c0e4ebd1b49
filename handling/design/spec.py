"""A design specification: which vehicle parameters may change, within which bounds, what must hold
where, and what to minimise — read from TOML and checked before anything is solved.

.. code-block:: toml

    vehicle = "8rwtv"                 # a shipped name or a vehicle file (relative to this file)
    terrain = "dry_sand"              # optional: design on a soft terrain
    powertrain = false                # optional: the vehicle without its powertrain and steering lock
    roll = false                      # optional: without its suspensions in roll (the rigid load transfer)
    [vary]                            # vehicle-file keys with [lower, upper] bounds
    "shape[1]" = [8.0, 14.0]          # one axle's value ...
    cg_height = [0.8, 1.6]
    "positions[2]" = [0.0, 1.0]       # ... an axle position (1 = the front axle)
    [[hold]]                          # optional: turns the design must hold (a valid steady state)
    radius = 15.0
    speed = 10.0
    [[targets]]                       # what must hold, at which point
    quantity = "static_margin"        # a trim output, a linear criterion, an input or a parameter
    radius = 100.0
    speed = 7.0
    value = 0.0                       # or min = ... and/or max = ...
    [objective]                       # optional
    minimise = "power_right"          # or maximise = ...
    radius = 15.0                     # not for a parameter
    speed = 5.0

Every problem raises :class:`~handling.errors.SpecificationError` naming the file, the key and
what to do.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from ..errors import PathError, SpecificationError
from ..inputs import as_float, read_toml
from ..model import VehicleModel, shared_model
from ..model.linear import LINEAR_QUANTITIES
from ..vehicle import Vehicle, load_vehicle, with_terrain
from ..vehicle.files import VehicleLike, part_switches

#: keys of the top level, of a target and of the objective
TOP_KEYS = ("vehicle", "terrain", "powertrain", "roll", "lag", "vary", "hold", "targets", "objective", "description")
TARGET_KEYS = ("quantity", "radius", "speed", "value", "min", "max")
OBJECTIVE_KEYS = ("minimise", "maximise", "minimize", "maximize", "radius", "speed")
#: most operating points (targets and objective) one design may hold
MAX_POINTS = 20
#: vehicle-file keys a design may vary: file section and name (per-axle ones take [i])
SECTIONS = {
    "mass": "hull", "yaw_inertia": "hull", "cg_height": "hull", "track_width": "hull", "frontal_area": "hull",
    "drag_coefficient": "hull", "positions": "axles", "suspension_stiffness": "axles", "rolling_radius": "axles",
    "ackermann": "axles", "contact_width": "axles", "contact_length": "axles", "wheel_diameter": "axles",
    "rolling_resistance": "ground", "rolling_resistance_speed": "ground", "grade": "environment",
    "air_density": "environment", "cross_slope": "environment",
    # the suspensions in roll (a vehicle with a [suspension] table; the roll damping acts in transients only)
    "roll_inertia": "suspension", "unsprung_mass": "suspension", "roll_centre_height": "suspension",
    "anti_roll_stiffness": "suspension", "roll_steer": "suspension", "roll_camber": "suspension",
    "camber_stiffness": "suspension",
}


@dataclass(frozen=True)
class Free:
    """One free design parameter: the key as written, the entries of the model's ``p`` it sets
    (several for a per-axle key given without an index), and its bounds (SI)."""

    key: str
    section: str
    name: str
    axle: int | None
    entries: tuple[str, ...]
    lower: float
    upper: float


@dataclass(frozen=True)
class Point:
    radius: float
    speed: float

    def describe(self) -> str:
        return f"R = {self.radius:g} m, V = {self.speed:g} m/s"


@dataclass(frozen=True)
class Target:
    """``quantity`` at ``point`` (None for a parameter): = ``value``, or within [``lower``, ``upper``]."""

    quantity: str
    point: Point | None
    value: float | None
    lower: float
    upper: float

    def wanted(self) -> str:
        if self.value is not None:
            return f"= {self.value:g}"
        parts = ([f">= {self.lower:g}"] if math.isfinite(self.lower) else []) + (
            [f"<= {self.upper:g}"] if math.isfinite(self.upper) else [])
        return " and ".join(parts)


@dataclass(frozen=True)
class Objective:
    quantity: str
    point: Point | None
    sense: float  # +1 minimise, -1 maximise


@dataclass(frozen=True)
class DesignSpec:
    """A checked design specification (see the module docstring)."""

    vehicle: Vehicle
    free: tuple[Free, ...]
    targets: tuple[Target, ...]
    objective: Objective | None
    source: str
    hold: tuple[Point, ...] = ()

    @property
    def points(self) -> list[Point]:
        """The distinct operating points (held turns, targets, objective), in order of appearance."""
        seen = list(dict.fromkeys(self.hold))
        items: list[Target | Objective] = [*self.targets, *([self.objective] if self.objective else [])]
        for item in items:
            if item.point is not None and item.point not in seen:
                seen.append(item.point)
        return seen


def _error(source: str, key: str | None, reason: str) -> SpecificationError:
    return SpecificationError(f"design specification {source!r}: " + (f"key '{key}': " if key else "") + reason)


def quantities(model: VehicleModel) -> dict[str, str]:
    """Every quantity a target or the objective may name at a point, with what it is."""
    out = {name: "model output" for name in model.output_names}
    out.update({name: "linear criterion" for name in LINEAR_QUANTITIES})
    out.update({name: "input" for name in model.input_names})
    out.update({"u": "state", "v": "state", "r": "state", "steering_input": "steering input"})
    return out


def _number(value: Any, key: str, source: str) -> float:
    return as_float(value, key, lambda reason, name: _error(source, name, reason))


def _name(value: Any, key: str, source: str) -> str:
    """A quantity's name: one string (not a list: a target or the objective holds one quantity)."""
    if not isinstance(value, str):
        shown = repr(value) if len(repr(value)) <= 60 else repr(value)[:60] + "..."
        raise _error(source, key, f"must be the name of one quantity (a string, e.g. \"static_margin\"), got "
                                  f"{type(value).__name__} {shown}; give each quantity its own [[targets]] table")
    return value


def _point(table: Mapping[str, Any], key: str, source: str) -> Point:
    if "radius" not in table or "speed" not in table:
        raise _error(source, key, "needs radius and speed (the operating point, m and m/s)")
    radius, speed = _number(table["radius"], f"{key}.radius", source), _number(table["speed"], f"{key}.speed", source)
    if radius == 0:
        raise _error(source, f"{key}.radius", "must be non-zero (+ left, - right)")
    if speed <= 0:
        raise _error(source, f"{key}.speed", f"must be > 0 m/s, got {speed:g}")
    return Point(radius, speed)


def _free(key: str, bounds: Any, vehicle: Vehicle, model: VehicleModel, source: str) -> Free:
    match = re.fullmatch(r"\s*(?:(hull|axles|ground|environment|suspension)\.)?([a-z_]+)\s*(?:\[\s*(\d+)\s*\])?\s*", key)
    if match is None:
        raise _error(source, f"vary.{key}", "is not a vehicle-file key (e.g. cg_height, shape[1], positions[2])")
    name, axle = match.group(2), int(match.group(3)) if match.group(3) else None
    section = SECTIONS.get(name, "ground" if name in {n.rsplit("_", 1)[0] for n in model.parameter_names} | set(
        model.parameter_names) else None)
    if section is None or (match.group(1) and match.group(1) != section):
        raise _error(source, f"vary.{key}", f"cannot be designed: not a numeric parameter of the {vehicle.name}'s "
                                          f"model (its parameters: {', '.join(model.parameter_names)})")
    stem = "position" if name == "positions" else name
    n = vehicle.axle_count
    if axle is not None:
        if not 1 <= axle <= n:
            raise _error(source, f"vary.{key}", f"axle {axle} does not exist: the {vehicle.name} has axles 1 to {n}")
        entries: tuple[str, ...] = (f"{stem}_{axle}",)
    elif stem in model.parameter_names:
        entries = (stem,)
    else:
        entries = tuple(f"{stem}_{i + 1}" for i in range(n))
    missing = [e for e in entries if e not in model.parameter_names]
    if missing:
        raise _error(source, f"vary.{key}", f"is not a parameter of the {vehicle.name}'s model "
                                          f"(with its force law); its parameters: {', '.join(model.parameter_names)}")
    if name == "positions" and axle is None:
        raise _error(source, f"vary.{key}", "give one axle's position, positions[i] (1 = the front axle)")
    if not (isinstance(bounds, list) and len(bounds) == 2):
        raise _error(source, f"vary.{key}", f"must be [lower, upper], got {bounds!r}")
    lower, upper = (_number(b, f"vary.{key}", source) for b in bounds)
    if not lower < upper:
        raise _error(source, f"vary.{key}", f"the lower bound {lower:g} must be below the upper bound {upper:g}")
    return Free(key.strip(), section, name, axle, entries, lower, upper)


def design_model(vehicle: VehicleLike) -> VehicleModel:
    """The graph a design of ``vehicle`` is solved on (the registry's, shared with its trims)."""
    return shared_model(vehicle)


def read_spec(path: str | os.PathLike[str]) -> DesignSpec:
    """Read and check a design specification file (see the module docstring)."""
    path = Path(path)
    data = read_toml(path, SpecificationError, "design specification", unreadable=PathError)
    return spec_from_dict(data, str(path), path.parent)


def spec_from_dict(data: dict, source: str = "<dict>", base: Path | None = None) -> DesignSpec:
    """A :class:`DesignSpec` from the parsed contents of a specification file."""
    for key in data:
        if key not in TOP_KEYS:
            raise _error(source, key, f"unknown key; allowed: {', '.join(TOP_KEYS)}")
    if not isinstance(data.get("description", ""), str):
        raise _error(source, "description", f"must be a string, got {type(data['description']).__name__}")
    if "vehicle" not in data or not isinstance(data["vehicle"], str):
        raise _error(source, "vehicle", "missing: a shipped vehicle name or a vehicle file")
    name = data["vehicle"]
    candidate = (base or Path.cwd()) / name
    vehicle = load_vehicle(candidate if candidate.suffix == ".toml" and candidate.exists() else name)
    vehicle = vehicle.with_parts(**part_switches(data, lambda key, reason: _error(source, key, reason)))
    if "terrain" in data:
        vehicle = with_terrain(vehicle, data["terrain"], base)
    model = design_model(vehicle)
    vary = data.get("vary")
    if not isinstance(vary, dict) or not vary:
        raise _error(source, "vary", "missing: at least one parameter with [lower, upper] bounds")
    free = tuple(_free(key, bounds, vehicle, model, source) for key, bounds in vary.items())
    entries = [e for f in free for e in f.entries]
    if len(set(entries)) != len(entries):
        raise _error(source, "vary", "a parameter is given twice (per axle and for all axles?)")
    names = quantities(model)
    parameters = {f.key for f in free} | set(SECTIONS) | set(model.parameter_names)
    targets = []
    raw = data.get("targets", [])
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise _error(source, "targets", "must be a list of tables ([[targets]])")
    for k, table in enumerate(raw):
        key = f"targets[{k + 1}]"
        for item in table:
            if item not in TARGET_KEYS:
                raise _error(source, f"{key}.{item}", f"unknown key; allowed: {', '.join(TARGET_KEYS)}")
        if "quantity" not in table:
            raise _error(source, f"{key}.quantity", "missing: name the quantity that must hold (a model output, a "
                                                  "linear criterion, an input or a parameter)")
        quantity = _name(table["quantity"], f"{key}.quantity", source)
        point = None
        if quantity in names:
            point = _point(table, key, source)
        elif quantity not in parameters:
            raise _error(source, f"{key}.quantity", f"unknown quantity {quantity!r}: a model output, a linear "
                                                  f"criterion ({', '.join(LINEAR_QUANTITIES)}), an input or a "
                                                  "parameter")
        value = _number(table["value"], f"{key}.value", source) if "value" in table else None
        lower = _number(table["min"], f"{key}.min", source) if "min" in table else -math.inf
        upper = _number(table["max"], f"{key}.max", source) if "max" in table else math.inf
        if value is None and not (math.isfinite(lower) or math.isfinite(upper)):
            raise _error(source, key, "give value, or min and/or max")
        if value is not None and ("min" in table or "max" in table):
            raise _error(source, key, "give value or min/max, not both")
        if lower > upper:
            raise _error(source, key, f"min {lower:g} is above max {upper:g}")
        targets.append(Target(quantity, point, value, lower, upper))
    objective = None
    if "objective" in data:
        table = data["objective"]
        if not isinstance(table, dict):
            raise _error(source, "objective", "must be a table ([objective])")
        for item in table:
            if item not in OBJECTIVE_KEYS:
                raise _error(source, f"objective.{item}", "unknown key; allowed: minimise, maximise, radius, speed")
        senses = [k for k in ("minimise", "minimize", "maximise", "maximize") if k in table]
        if len(senses) != 1:
            raise _error(source, "objective", "give exactly one of minimise or maximise")
        quantity = _name(table[senses[0]], f"objective.{senses[0]}", source)
        if quantity in names:
            point = _point(table, "objective", source)
        elif quantity in parameters:
            point = None
        else:
            raise _error(source, f"objective.{senses[0]}", f"unknown quantity {quantity!r}")
        objective = Objective(quantity, point, 1.0 if senses[0].startswith("mini") else -1.0)
    if not targets and objective is None:
        raise _error(source, None, "give at least one [[targets]] or an [objective]")
    raw = data.get("hold", [])
    if not isinstance(raw, list) or not all(isinstance(t, dict) for t in raw):
        raise _error(source, "hold", "must be a list of tables ([[hold]] with radius and speed)")
    for k, table in enumerate(raw):
        for item in table:
            if item not in ("radius", "speed"):
                raise _error(source, f"hold[{k + 1}].{item}", "unknown key; allowed: radius, speed")
    hold = tuple(_point(table, f"hold[{k + 1}]", source) for k, table in enumerate(raw))
    spec = DesignSpec(vehicle, free, tuple(targets), objective, source, hold)
    if len(spec.points) > MAX_POINTS:
        raise _error(source, "targets", f"{len(spec.points)} operating points; at most {MAX_POINTS}")
    return spec
