"""What a sweep varies: the vehicle-file keys, their values, and the variants they make.

:func:`variations_of` reads the ``[vary]`` table of a sweep specification (lists, ranges
``start:stop:step`` or ``{start, stop, step}``, names for the choice keys — the driveline, a
terrain) into :class:`Variation` s without building a vehicle, so that the sizes are known first;
:func:`check_values` then validates each value alone on the base vehicle and :func:`variants_of`
builds the cross product, each variant validated by the vehicle loader. A per-axle key
(``shape[1]``) and the same key for every axle (``shape``) may both be varied: the whole key is
set first and the axle's own value wins, in whichever order they are listed. Used by
:mod:`handling.sweep.spec`.
"""

from __future__ import annotations

import dataclasses
import difflib
import itertools
import math
import pathlib
import os
import re
from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np

from ..errors import SpecificationError, VehicleError
from ..inputs import as_float
from ..vehicle import Environment, Ground, Hull, Vehicle, vehicle_from_dict
from ..vehicle.parameters import MAX_AXLES
from ..vehicle.suspension import Suspension

_INTEGER_KEYS = {("axles", "count")}
#: keys of a section whose values are names: a terrain (shipped name or file) replaces the ground
_CHOICE_KEYS = {("ground", "terrain")}
#: a swept value: a number, or a choice's name (a driveline, a terrain)
Setting = float | int | str
#: top-level vehicle-file keys that take one of a few strings (varied as a list of them)
_CHOICES = tuple(name for name in ("driveline",) if name in {f.name for f in dataclasses.fields(Vehicle)})


def parameter_sections() -> dict[str, tuple[str, ...]]:
    """Every vehicle-file key that a sweep may vary, with the section(s) it lives in."""
    table: dict[str, list[str]] = {}
    names = {
        "hull": [f.name for f in dataclasses.fields(Hull)],
        "axles": ["count", "span", "suspension_stiffness", "rolling_radius", "ackermann", "contact_width",
                  "contact_length", "wheel_diameter", "relaxation_length",
                  "longitudinal_relaxation_length"],
        "ground": [f.name for f in dataclasses.fields(Ground) if f.name != "law"],
        "environment": [f.name for f in dataclasses.fields(Environment)],
        "suspension": [f.name for f in dataclasses.fields(Suspension)],
    }
    for section, keys in names.items():
        for key in keys:
            table.setdefault(key, []).append(section)
    for key in _CHOICES:  # top-level choices of the vehicle file (section "")
        table.setdefault(key, []).append("")
    return {key: tuple(sections) for key, sections in table.items()}


PARAMETERS = parameter_sections()


@dataclass(frozen=True)
class Variation:
    """One varied vehicle parameter.

    Attributes
    ----------
    key : str
        The key as written in the specification (also the column name), e.g. ``cg_height``,
        ``ground.friction`` or ``shape[1]``.
    section, name : str
        Where it lives in a vehicle file (``hull``, ``cg_height``).
    axle : int or None
        For ``name[i]``: the 1-based axle whose value is varied (the others keep theirs).
    values : tuple
        The values swept, in order (SI, as in the vehicle file).
    """

    key: str
    section: str
    name: str
    axle: int | None
    values: tuple[Setting, ...]

    @property
    def dotted(self) -> str:
        """The key in full: ``hull.cg_height``, ``ground.shape[1]``, ``driveline``."""
        prefix = f"{self.section}." if self.section else ""
        return prefix + self.name + (f"[{self.axle}]" if self.axle else "")

    @property
    def integer(self) -> bool:
        return (self.section, self.name) in _INTEGER_KEYS

    @property
    def kind(self) -> str:
        """Column kind: ``int``, ``float`` or ``str`` (a choice such as the driveline or the terrain)."""
        return "str" if self.choice else "int" if self.integer else "float"

    @property
    def choice(self) -> bool:
        """The values are names (the driveline, a terrain), not numbers."""
        return not self.section or (self.section, self.name) in _CHOICE_KEYS


def spec_error(source: str, key: str | None, reason: str) -> SpecificationError:
    where = f"sweep specification {source!r}: "
    return SpecificationError(where + (f"key '{key}': " if key else "") + reason)


def suggest(word: str, choices: Iterable[str]) -> str:
    close = difflib.get_close_matches(word, list(choices), n=1)
    return f" (did you mean '{close[0]}'?)" if close else ""


def resolve_key(key: str, source: str) -> tuple[str, str, int | None]:
    """``cg_height`` / ``hull.cg_height`` / ``shape[2]`` -> (section, name, axle)."""
    match = re.fullmatch(r"\s*([A-Za-z_][A-Za-z0-9_.]*)\s*(?:\[\s*(\d+)\s*\])?\s*", key)
    if match is None:
        raise spec_error(source, f"vary.{key}", "is not a vehicle-file key (write e.g. cg_height, hull.cg_height "
                                            "or shape[1] for one axle)")
    name, axle = match.group(1), int(match.group(2)) if match.group(2) else None
    if axle is not None and axle < 1:
        raise spec_error(source, f"vary.{key}", "axle indices start at 1 (the front axle)")
    if "." in name:
        section, _, bare = name.partition(".")
        if bare not in PARAMETERS or section not in PARAMETERS[bare]:
            known = sorted(f"{s}.{k}" if s else k for k, sections in PARAMETERS.items() for s in sections)
            raise spec_error(source, f"vary.{key}", f"unknown vehicle parameter{suggest(name, known)}; a sweep "
                                                f"varies the numeric keys of [hull], [axles], [ground] and "
                                                "[environment]")
        return section, bare, axle
    if name not in PARAMETERS:
        raise spec_error(source, f"vary.{key}", f"unknown vehicle parameter{suggest(name, PARAMETERS)}; one of: "
                                            f"{', '.join(sorted(PARAMETERS))}")
    sections = PARAMETERS[name]
    if sections == ("",) and axle is not None:
        raise spec_error(source, f"vary.{key}", "is a choice for the whole vehicle; it has no axle index")
    if len(sections) > 1:
        raise spec_error(source, f"vary.{key}", f"is ambiguous: write {' or '.join(f'{s}.{name}' for s in sections)}")
    return sections[0], name, axle


def _number(value: Any, key: str, source: str, integer: bool = False) -> float | int:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise spec_error(source, key, f"values must be numbers, got {type(value).__name__} {value!r}")
    # too large for a float, or NaN: refused naming the key (infinities pass: an infinite radius is straight)
    number = as_float(value, key, lambda reason, name: spec_error(source, name, f"values {reason}"), infinite=True)
    if integer:
        if not number.is_integer():
            raise spec_error(source, key, f"values must be integers, got {value!r}")
        return int(value)
    return number


def _range(start: Any, stop: Any, step: Any, key: str, source: str, integer: bool = False) -> list[float | int]:
    start, stop, step = (_number(v, key, source) for v in (start, stop, step))
    if not all(map(math.isfinite, (start, stop, step))):
        raise spec_error(source, key, "a range needs finite start, stop and step")
    if step == 0 or (stop - start) * step < 0:
        raise spec_error(source, key, f"bad range {start:g}:{stop:g}:{step:g}: the step must be non-zero and lead "
                                  "from start to stop (stop included)")
    count = int(math.floor((stop - start) / step + 1e-9)) + 1
    if count > 1_000_000:
        raise spec_error(source, key, f"the range {start:g}:{stop:g}:{step:g} has {count} values; at most 1000000")
    # 12 significant digits: 0.1 + 2 * 0.1 is the 0.3 the engineer wrote, not 0.30000000000000004
    values = [float(f"{v:.12g}") for v in start + step * np.arange(count)]
    if integer:
        return [_number(round(v, 9), key, source, integer=True) for v in values]
    return values


def values_of(raw: Any, key: str, source: str, integer: bool = False) -> tuple[float | int, ...]:
    """A list of numbers, a ``{start, stop, step}`` table, or a ``"start:stop:step"`` string
    (comma-separated items of either kind)."""
    if isinstance(raw, dict):
        missing = [k for k in ("start", "stop", "step") if k not in raw]
        extra = [k for k in raw if k not in ("start", "stop", "step")]
        if extra:
            raise spec_error(source, f"{key}.{extra[0]}", "unknown key in a range; give start, stop and step")
        if missing:
            raise spec_error(source, f"{key}.{missing[0]}", "missing: a range needs start, stop and step "
                                                        "(stop included)")
        values = _range(raw["start"], raw["stop"], raw["step"], key, source, integer)
    elif isinstance(raw, str):
        values = []
        for item in raw.split(","):
            item = item.strip()
            if not item:
                raise spec_error(source, key, f"empty item in {raw!r}")
            if ":" in item:
                pieces = item.split(":")
                if len(pieces) != 3:
                    raise spec_error(source, key, f"bad range {item!r}: write start:stop:step")
                try:
                    numbers = [float(p) for p in pieces]
                except ValueError:
                    raise spec_error(source, key, f"bad range {item!r}: start, stop and step must be numbers") from None
                start, stop, step = numbers
                values += _range(start, stop, step, key, source, integer)
            else:
                try:
                    number = float(item)
                except ValueError:
                    raise spec_error(source, key, f"{item!r} is not a number or a range start:stop:step") from None
                values.append(_number(number, key, source, integer))
    elif isinstance(raw, (list, tuple)):
        if any(isinstance(v, (list, tuple, dict)) for v in raw):
            raise spec_error(source, key, "give a flat list of numbers (for one axle of a per-axle key, vary "
                                      "'name[i]', e.g. 'shape[1]')")
        values = [_number(v, key, source, integer) for v in raw]
    elif isinstance(raw, (int, float)) and not isinstance(raw, bool):
        values = [_number(raw, key, source, integer)]
    else:
        raise spec_error(source, key, f"must be a list of numbers, a range {{start, stop, step}} or a "
                                  f"'start:stop:step' string, got {type(raw).__name__} {raw!r}")
    if not values:
        raise spec_error(source, key, "has no values")
    seen = set()
    for value in values:
        if value in seen:
            raise spec_error(source, key, f"the value {value!r} is listed twice")
        seen.add(value)
    return tuple(values)


def terrain_reference(name: str, base_dir: str | os.PathLike[str] | None) -> str:
    """A terrain name as given, or a terrain file relative to the specification's folder."""
    if base_dir is not None and not pathlib.Path(name).is_absolute() and (pathlib.Path(base_dir) / name).is_file():
        return str(pathlib.Path(base_dir) / name)
    return name


def variations_of(vary: Any, vehicle: Vehicle, source: str,
                  base_dir: str | os.PathLike[str] | None = None) -> tuple[Variation, ...]:
    if not isinstance(vary, dict):
        raise spec_error(source, "vary", "must be a table [vary] of vehicle-file keys and their values")
    variations: list[Variation] = []
    seen: dict[str, str] = {}
    base = vehicle.to_dict()
    for key, raw in vary.items():
        section, name, axle = resolve_key(key, source)
        dotted = f"{section}.{name}" + (f"[{axle}]" if axle else "")
        if dotted in seen:
            raise spec_error(source, f"vary.{key}", f"varies the same parameter as '{seen[dotted]}'")
        seen[dotted] = key
        if axle is not None:
            current = base.get(section, {}).get(name)
            if not isinstance(current, list):
                raise spec_error(source, f"vary.{key}", f"'{section}.{name}' is not a per-axle key of "
                                                    f"{vehicle.name}; vary it without an axle index")
            if axle > len(current):
                raise spec_error(source, f"vary.{key}", f"{vehicle.name} has {len(current)} axles; axle {axle} "
                                                    "does not exist")
        values: tuple[Setting, ...]
        if not section or (section, name) in _CHOICE_KEYS:
            values = _choices(raw, f"vary.{key}", source)
            if (section, name) == ("ground", "terrain"):
                values = tuple(terrain_reference(value, base_dir) for value in values)
        else:
            values = values_of(raw, f"vary.{key}", source, integer=(section, name) in _INTEGER_KEYS)
        if (section, name) == ("axles", "count"):  # before any vehicle is built: a huge count would hang
            for value in values:
                if isinstance(value, (int, float)) and value > MAX_AXLES:
                    raise spec_error(source, f"vary.{key}", f"{value} axles is more than a vehicle may have "
                                                        f"(at most {MAX_AXLES}: the model grows with the axle "
                                                        "count and each trim would take minutes)")
        variations.append(Variation(key=key, section=section, name=name, axle=axle, values=values))
    return tuple(variations)


def check_values(vehicle: Vehicle, variations: tuple[Variation, ...], source: str) -> None:
    """Each value of each variation alone on the base vehicle: the first invalid one is refused
    naming its key (before the cross product is built). With one variation the cross product is
    these vehicles: :func:`variants_of` checks them, naming the key the same way."""
    if len(variations) < 2:
        return
    for variation in variations:
        for value in variation.values:
            _apply(vehicle, [(variation, value)], source, key_for_error=f"vary.{variation.key}")


def _choices(raw: Any, key: str, source: str) -> tuple[str, ...]:
    """A list of strings (or one string) for a choice key such as the driveline."""
    values = [raw] if isinstance(raw, str) else raw
    if not isinstance(values, (list, tuple)) or not values or not all(isinstance(v, str) for v in values):
        raise spec_error(source, key, f"must be a list of strings (e.g. [\"locked\", \"open\"]), got {raw!r}")
    if len(set(values)) != len(values):
        raise spec_error(source, key, "a value is listed twice")
    return tuple(values)


def _uniform(values: list[Any], key: str, source: str, vehicle: Vehicle, why: str) -> Any:
    if len(set(values)) != 1:
        raise spec_error(source, why, f"cannot change the axle count of {vehicle.name}: its {key} differs per axle "
                                  f"({values}); give it one value in the vehicle file, or do not vary the count")
    return values[0]


def _apply(vehicle: Vehicle, assignment: Sequence[tuple[Variation, Setting]], source: str,
           key_for_error: str | None = None) -> Vehicle:
    """The base vehicle with some parameters set (validated by the vehicle loader)."""
    data = vehicle.to_dict()
    layout: dict[str, Setting] = {}
    axles = len(data["axles"]["positions"])
    # a key for every axle first, then one axle's value (``shape`` then ``shape[1]``), whatever the order
    for variation, value in sorted(assignment, key=lambda item: item[0].axle is not None):
        if variation.section == "axles" and variation.name in ("count", "span"):
            layout[variation.name] = value
        elif (variation.section, variation.name) == ("ground", "terrain"):  # the soil law on that terrain
            data["ground"] = {"law": "bekker_janosi", "terrain": value,
                              "rolling_resistance": data["ground"]["rolling_resistance"],
                              "rolling_resistance_speed": data["ground"]["rolling_resistance_speed"]}
        elif not variation.section:
            data[variation.name] = value
        elif variation.axle is not None:
            current = data[variation.section][variation.name]
            values = list(current) if isinstance(current, (list, tuple)) else [current] * axles
            values[variation.axle - 1] = value
            data[variation.section][variation.name] = values
        else:
            data[variation.section][variation.name] = value
    if layout:
        positions = data["axles"]["positions"]
        count = int(layout.get("count", len(positions)))
        front, rear = positions[0], positions[-1]
        if "span" in layout:
            span = layout["span"]
            if not (isinstance(span, float) and span > 0):
                key = key_for_error or "vary.span"
                raise spec_error(source, key, f"the span must be > 0 m, got {span!r}")
            if front == -rear:
                front, rear = span / 2, -span / 2
            else:  # keep the layout's proportions about the CG
                scale = span / (front - rear)
                front, rear = front * scale, rear * scale
        del data["axles"]["positions"]
        if front == -rear:  # a CG-centred layout: exactly as a file with count and span
            data["axles"]["count"] = count
            data["axles"]["span"] = front - rear
        elif count < 2:
            data["axles"]["positions"] = [front]
        else:
            data["axles"]["positions"] = [front - i * (front - rear) / (count - 1) for i in range(count)]
        if count != len(positions):
            why = key_for_error or "vary.count"
            axles = data["axles"]
            axles["suspension_stiffness"] = _uniform(axles["suspension_stiffness"], "axles.suspension_stiffness",
                                                     source, vehicle, why)
            for key in ("relaxation_length", "longitudinal_relaxation_length"):
                if isinstance(axles.get(key), list):  # "contact" follows the count
                    axles[key] = _uniform(axles[key], f"axles.{key}", source, vehicle, why)
            for section in ("ground", "suspension"):
                for name, value in list(data.get(section, {}).items()):
                    if isinstance(value, list):
                        data[section][name] = _uniform(value, f"{section}.{name}", source, vehicle, why)
    label = ", ".join(f"{v.key} = {value!r}" for v, value in assignment)
    try:
        return vehicle_from_dict(data, f"{vehicle.source} with {label}")
    except VehicleError as error:
        key = key_for_error or "vary"
        raise spec_error(source, key, f"{label} makes an invalid vehicle: key '{error.key}': {error.reason}") from None


def variants_of(vehicle: Vehicle, variations: tuple[Variation, ...], source: str) -> tuple[Vehicle, ...]:
    if not variations:
        return (vehicle,)
    variants = []
    key = f"vary.{variations[0].key}" if len(variations) == 1 else None
    for combination in itertools.product(*(v.values for v in variations)):
        variants.append(_apply(vehicle, list(zip(variations, combination)), source, key_for_error=key))
    return tuple(variants)
