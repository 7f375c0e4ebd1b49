"""The sweep specification: a base vehicle, the parameters to vary, the operating points, the outputs.

:func:`load_spec` reads a TOML file and :func:`parse_spec` a dict into a validated, frozen
:class:`SweepSpec`; every mistake is a :class:`~handling.errors.SpecificationError` naming the
file and the key. Parameters are named by their vehicle-file keys (``cg_height``,
``ground.friction``, ``axles.count``, ...), their values given as lists or ``start:stop:step``
ranges; each variant of the cross product is validated as a vehicle before anything runs. The
specification cuts itself into :class:`Chunk` s (one variant, a block of its points), the unit
of work of :mod:`handling.sweep`.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
import pathlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .. import __version__
from ..errors import SpecificationError, VehicleError
from ..inputs import read_toml
from ..model import shared_model
from ..trim.spec import Specification
from ..vehicle import SteeringKind, Vehicle, load_vehicle, shipped_vehicles, with_terrain
from ..vehicle.files import part_switches
from .variations import (Setting, Variation, check_values, spec_error, suggest, terrain_reference, values_of, variants_of,
                         variations_of)

#: What to install for the Dask part.
INSTALL_HINT = 'pip install "handling[distributed]"'

#: Outputs kept when the specification names none (minus the point quantities themselves).
DEFAULT_OUTPUTS = ("steering_input", "mean_speed_input", "speed", "radius", "sideslip", "lateral_acceleration",
                   "torque_left", "torque_right", "power_left", "power_right", "turning_moment",
                   "lateral_friction_coefficient")

#: Outputs from the stability analysis at each trim (:mod:`handling.stability`), with their meaning.
STABILITY_OUTPUTS = {
    "classification": "understeer / neutral / oversteer from the static margin -S/(C L)",
    "S": "Bayar's S = sum x_i C_i at the trim, N m/rad",
    "K": "stability factor K (K_skid for skid steering; with the drive's yaw damping), s^2/m^2",
    "static_margin": "-S/(C L), dimensionless",
}

#: Outputs taken from the trimmed state and inputs rather than from the model's output vector.
STATE_OUTPUTS = ("yaw_rate", "residual")

#: Points per chunk when the specification does not say.
DEFAULT_CHUNK_SIZE = 4096

#: Default limits of one sweep (raised with ``handling sweep --max-variants/--max-points``): variants.
MAX_VARIANTS = 10_000
#: Default limits of one sweep (raised with ``handling sweep --max-variants/--max-points``): points.
MAX_POINTS = 100_000_000
#: Most points in one chunk.
MAX_CHUNK_SIZE = 100_000
#: Points checked at a time when the point grid is read (through the checks of a trim).
_CHECK_BLOCK = 1 << 20

_TOP_KEYS = ("vehicle", "terrain", "powertrain", "roll", "lag", "vary", "points", "outputs", "chunk_size", "description")
_POINT_QUANTITIES = ("radius", "speed", "curvature", "yaw_rate", "lateral_acceleration",
                     "mean_speed_input")




@dataclass(frozen=True)
class Chunk:
    """One unit of work: one variant and a contiguous block of its points.

    Attributes
    ----------
    index : int
        Position in the sweep (file ``chunk-{index:06d}-…``).
    variant : int
        Index of the variant.
    start, stop : int
        The block of points, as indices into the variant's flattened point grid (first point
        quantity outer).
    """

    index: int
    variant: int
    start: int
    stop: int

    @property
    def size(self) -> int:
        return self.stop - self.start


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep specification (build it with :func:`load_spec` or :func:`parse_spec`).

    Attributes
    ----------
    source : str
        The file it came from (or ``"<memory>"``).
    vehicle : Vehicle
        The base vehicle.
    variations : tuple of Variation
        The varied parameters; the variants are their cross product, first one outer.
    variants : tuple of Vehicle
        Every variant, validated.
    point_keys : pair of str
        The two operating-point quantities.
    point_axes : pair of tuple of float
        Their values; the points of each variant are the cross product, first one outer.
    outputs : tuple of str
        The outputs kept (the point quantities are columns already and not repeated).
    chunk_size : int
        Points per chunk at most.
    description : str
    """

    source: str
    vehicle: Vehicle
    variations: tuple[Variation, ...]
    variants: tuple[Vehicle, ...]
    point_keys: tuple[str, str]
    point_axes: tuple[tuple[float, ...], tuple[float, ...]]
    outputs: tuple[str, ...]
    chunk_size: int
    description: str = ""
    available: tuple[tuple[tuple, frozenset], ...] = field(default=(), repr=False)

    # ------------------------------------------------------------------ derived
    def model_outputs(self, variant: int) -> tuple[str, ...]:
        """The outputs that come from the model's output vector for one variant (its structure
        may lack some, e.g. ``Fz_5L`` on a four-axle variant: those columns are NaN)."""
        names = dict(self.available).get(self.variants[variant].structure, frozenset())
        return tuple(name for name in self.outputs if name in names)

    @property
    def points_per_variant(self) -> int:
        return len(self.point_axes[0]) * len(self.point_axes[1])

    @property
    def total_points(self) -> int:
        return len(self.variants) * self.points_per_variant

    def variant_values(self, variant: int) -> dict[str, Setting]:
        """The varied parameters of one variant, ``{key: value}``."""
        counts = [len(v.values) for v in self.variations]
        indices = np.unravel_index(variant, counts) if counts else ()
        return {v.key: v.values[int(i)] for v, i in zip(self.variations, indices)}

    def chunks(self) -> list[Chunk]:
        """Every chunk of the sweep, in order."""
        chunks: list[Chunk] = []
        per = self.points_per_variant
        for variant in range(len(self.variants)):
            for start in range(0, per, self.chunk_size):
                chunks.append(Chunk(len(chunks), variant, start, min(start + self.chunk_size, per)))
        return chunks

    def columns(self) -> list[tuple[str, str]]:
        """The columns of every result file: ``(name, kind)`` with kind int/float/bool/str."""
        columns = [("variant", "int"), ("point", "int")]
        columns += [(v.key, v.kind) for v in self.variations]
        columns += [(key, "float") for key in self.point_keys]
        columns += [("success", "bool"), ("reason", "str")]
        columns += [(name, "str" if name == "classification" else "float") for name in self.outputs]
        columns += [("message", "str")]
        return columns

    def canonical(self) -> dict[str, Any]:
        """Everything that determines the results, as plain data (hashed by :attr:`hash`)."""
        return {
            "format": "handling-sweep/1",
            "handling": __version__,
            "vehicle": self.vehicle.to_dict(),
            "vary": [[v.dotted, list(v.values)] for v in self.variations],
            "points": [[key, list(axis)] for key, axis in zip(self.point_keys, self.point_axes)],
            "outputs": list(self.outputs),
            "chunk_size": self.chunk_size,
        }

    @property
    def hash(self) -> str:
        """SHA-256 of :meth:`canonical` (the package version included)."""
        text = json.dumps(self.canonical(), sort_keys=True, allow_nan=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def describe(self) -> str:
        """One line: what is swept."""
        vary = " × ".join(f"{len(v.values)} {v.key}" for v in self.variations) or "the base vehicle only"
        points = " × ".join(f"{len(a)} {k}" for k, a in zip(self.point_keys, self.point_axes))
        chunks = len(self.variants) * math.ceil(self.points_per_variant / self.chunk_size)
        return (f"{self.vehicle.name}: {_plural(len(self.variants), 'variant')} ({vary}) × "
                f"{_plural(self.points_per_variant, 'point')} ({points}) = {_plural(self.total_points, 'trim')} "
                f"in {_plural(chunks, 'chunk')}")


def _plural(count: int, noun: str) -> str:
    return f"{count} {noun}" + ("" if count == 1 else "s")


def show_value(value: object) -> str:
    """A varied value as the summary lines show it (``1.1``, ``4``, ``open``)."""
    return f"{value:g}" if isinstance(value, (int, float)) else str(value)


def load_spec(path: str | os.PathLike, *, max_variants: int = MAX_VARIANTS, max_points: int = MAX_POINTS,
              terrain: str | None = None, powertrain: bool = True, roll: bool = True, lag: bool = True) -> SweepSpec:
    """Read and validate a sweep specification file.

    The file (TOML, SI units as in the vehicle files)::

        vehicle = "8rwtv"            # a shipped name, or a vehicle file (relative to this file)
        terrain = "dry_sand"         # optional: on a soft terrain (handling terrains), or a terrain file
        powertrain = false           # optional: the vehicle without its powertrain and steering lock
        roll = false                 # optional: without its suspensions in roll (the rigid load transfer)
        lag = false                  # optional: without its contacts' relaxation lengths
        outputs = ["steering_input", "torque_left", "torque_right", "classification", "S", "K"]
        chunk_size = 4096            # points per chunk (optional)

        [vary]                       # vehicle-file keys; the variants are the cross product
        cg_height = [0.9, 1.1, 1.3]            # a list
        friction = {start = 0.5, stop = 0.9, step = 0.1}   # a range, stop included
        track_width = "2.4:3.0:0.2"            # the same as a string
        "axles.count" = [3, 4, 5]              # dotted keys work too; the span is kept
        "shape[1]" = [10.7, 12.0]              # one axle of a per-axle key
        terrain = ["dry_sand", "snow"]         # soft terrains (each replaces the vehicle's ground)

        [points]                     # two quantities; every variant gets their cross product
        radius = [15.0, 100.0]       # m, + left (inf = straight)
        speed = "1:10:1"             # m/s

    Raises
    ------
    SpecificationError
        For a malformed file; the message names the file and the key.
    """
    path = pathlib.Path(path)
    data = read_toml(path, SpecificationError, "sweep specification")
    return parse_spec(data, source=str(path), base_dir=path.parent, max_variants=max_variants, max_points=max_points,
                      terrain=terrain, powertrain=powertrain, roll=roll, lag=lag)


def parse_spec(data: dict[str, Any], source: str = "<memory>", base_dir: str | os.PathLike | None = None, *,
               max_variants: int = MAX_VARIANTS, max_points: int = MAX_POINTS, terrain: str | None = None,
               powertrain: bool = True, roll: bool = True, lag: bool = True) -> SweepSpec:
    """Validate a parsed sweep specification (the contents of the TOML file as a dict).

    Parameters
    ----------
    data : dict
        As in :func:`load_spec`.
    source : str
        Named in error messages.
    base_dir : path-like, optional
        Folder that a relative vehicle path is taken from (default: the working directory).
    max_variants, max_points : int
        Largest number of variants and of trims (variants × points) accepted; the sizes are
        computed from the lists and ranges before any variant is built.
    terrain : str, optional
        A soft terrain for the base vehicle (``handling sweep --terrain``), in place of the
        specification's ``terrain`` key.
    powertrain : bool
        False: the vehicle without its powertrain and steering lock (``handling sweep
        --no-powertrain``, or the specification's ``powertrain = false``).
    roll : bool
        False: the vehicle without its suspensions in roll (``--no-roll``, ``roll = false``).
    lag : bool
        False: without its contacts' relaxation lengths (``--no-lag``, ``lag = false``).

    Raises
    ------
    SpecificationError
        Naming the key: unknown top-level keys, an unknown, ambiguous or repeated vary key, a
        bad list or range, values that make an invalid vehicle, missing or extra point
        quantities, unknown outputs, a bad chunk size.
    """
    if not isinstance(data, dict):
        raise spec_error(source, None, "the top level must be a table of keys")
    for key in data:
        if key not in _TOP_KEYS:
            hint = suggest(key, _TOP_KEYS)
            raise spec_error(source, key, f"unknown key{hint}; allowed at the top level: {', '.join(_TOP_KEYS)}")
    vehicle = _base_vehicle(data, source, base_dir)
    switches = part_switches(data, lambda key, reason: spec_error(source, key, reason))
    vehicle = vehicle.with_parts(switches["powertrain"] and powertrain, switches["roll"] and roll,
                                 switches["lag"] and lag)
    ground = terrain if terrain is not None else data.get("terrain")
    if ground is not None:
        if not isinstance(ground, str) or not ground.strip():
            raise spec_error(source, "terrain", f"must be a terrain name (handling terrains) or a file path, got {ground!r}")
        try:
            vehicle = with_terrain(vehicle, terrain_reference(ground, base_dir))
        except VehicleError as error:
            raise spec_error(source, "terrain", str(error)) from None
    variations = variations_of(data.get("vary", {}), vehicle, source, base_dir)
    point_keys, point_axes = _points(data, vehicle, source)
    count = math.prod(len(v.values) for v in variations)
    total = count * len(point_axes[0]) * len(point_axes[1])
    if count > max_variants:
        raise spec_error(source, "vary", f"{count:,} variants ({' x '.join(str(len(v.values)) for v in variations)}) is "
                                     f"more than the limit of {max_variants:,}; vary fewer values, or raise the "
                                     "limit (handling sweep --max-variants N)")
    if total > max_points:
        raise spec_error(source, None, f"{total:,} trims ({count:,} variants x {len(point_axes[0]) * len(point_axes[1]):,} "
                                   f"points) is more than the limit of {max_points:,}; sweep fewer points, or raise "
                                   "the limit (handling sweep --max-points N)")
    check_values(vehicle, variations, source)  # only now: the sizes are within the limits
    _check_points(vehicle, point_keys, point_axes, source)
    variants = variants_of(vehicle, variations, source)
    chunk_size = data.get("chunk_size", DEFAULT_CHUNK_SIZE)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or not 1 <= chunk_size <= MAX_CHUNK_SIZE:
        raise spec_error(source, "chunk_size", f"must be an integer in 1..{MAX_CHUNK_SIZE} (points per chunk; a chunk is "
                                           f"held in memory: its columns, 8 bytes each a point), got {chunk_size!r}")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise spec_error(source, "description", f"must be a string, got {description!r}")
    outputs, available = _outputs(data, variants, point_keys, source)
    return SweepSpec(source=source, vehicle=vehicle, variations=variations, variants=variants,
                     point_keys=point_keys, point_axes=point_axes, outputs=outputs, chunk_size=chunk_size,
                     description=description, available=available)


def _base_vehicle(data: Mapping[str, Any], source: str, base_dir: str | os.PathLike[str] | None) -> Vehicle:
    if "vehicle" not in data:
        raise spec_error(source, "vehicle", f"missing: name the base vehicle ({', '.join(shipped_vehicles())}) "
                                        "or a vehicle file")
    reference = data["vehicle"]
    if not isinstance(reference, str) or not reference.strip():
        raise spec_error(source, "vehicle", f"must be a shipped vehicle name or a file path, got {reference!r}")
    candidate = reference
    if reference.lower() not in shipped_vehicles() and base_dir is not None:
        relative = pathlib.Path(base_dir) / reference
        if not pathlib.Path(reference).is_absolute() and relative.is_file():
            candidate = str(relative)
    try:
        return load_vehicle(candidate)
    except VehicleError as error:
        raise spec_error(source, "vehicle", str(error)) from None


def steering_key(kind: SteeringKind) -> str:
    """The name of the steering input in a specification: ``steer_angle`` (rad) for Ackermann
    vehicles, ``sigma`` for skid steerers (the names of the command-line options)."""
    return kind.option.replace("-", "_")


def _points(data: Mapping[str, Any], vehicle: Vehicle,
            source: str) -> tuple[tuple[str, str], tuple[tuple[float, ...], tuple[float, ...]]]:
    if "points" not in data:
        raise spec_error(source, "points", "missing: give a table [points] with two quantities, e.g. radius and speed")
    table = data["points"]
    if not isinstance(table, dict):
        raise spec_error(source, "points", "must be a table [points] with two quantities, e.g. radius and speed")
    kind = vehicle.steering_kind
    steering = steering_key(kind)
    allowed = list(dict.fromkeys(list(_POINT_QUANTITIES) + [steering] + list(vehicle.input_names)))
    for key in table:
        if key == "steering_input" or key in ("sigma", "steer_angle") and key != steering:
            raise spec_error(source, f"points.{key}", f"name the steering input by its unit: the {vehicle.name} is "
                                                  f"{kind.name}-steered, so write '{steering}' ({kind.quantity} "
                                                  f"{kind.symbol}, {kind.unit}; SI as everywhere in a specification)")
        if key not in allowed:
            raise spec_error(source, f"points.{key}", f"unknown quantity{suggest(key, allowed)}; choose two of: "
                                                  f"{', '.join(allowed)}")
    if len(table) != 2:
        raise spec_error(source, "points", f"needs exactly two quantities (got {', '.join(table) or 'none'}); "
                                       f"e.g. radius and speed, or {steering} and speed")
    first, second = table  # exactly two
    if {first, second} == {"radius", "curvature"}:
        raise spec_error(source, "points", "radius and curvature are the same quantity; give two different ones")
    return (first, second), (values_of(table[first], f"points.{first}", source),
                             values_of(table[second], f"points.{second}", source))


def _check_points(vehicle: Vehicle, keys: tuple[str, str], axes: Sequence[Sequence[float]], source: str) -> None:
    """Every point of the grid through the checks of ``handling trim`` (:meth:`Specification.of
    <handling.trim.spec.Specification.of>`, their one owner), a block at a time: a point that a trim
    would refuse (a zero or vanishing radius, a speed that is not > 0, ...) is refused here, naming
    the point, rather than failing its chunk on every run."""
    first, second = (np.asarray(axis, dtype=float) for axis in axes)
    rows = max(1, _CHECK_BLOCK // second.size)
    for start in range(0, first.size, rows):
        outer = first[start:start + rows]
        for inner_start in range(0, second.size, _CHECK_BLOCK):
            inner = second[inner_start:inner_start + _CHECK_BLOCK]
            try:
                Specification.of(vehicle, {keys[0]: np.repeat(outer, inner.size), keys[1]: np.tile(inner, outer.size)})
            except SpecificationError as error:
                key = next((f"points.{k}" for k in keys if str(error).startswith(k + " ")), "points")
                raise spec_error(source, key, f"{error} (every point of a sweep must be one that handling trim "
                                          "accepts)") from None


def _outputs(data: Mapping[str, Any], variants: Sequence[Vehicle], point_keys: Sequence[str],
             source: str) -> tuple[tuple[str, ...], tuple[tuple[tuple[Any, ...], frozenset[str]], ...]]:
    structures: dict[tuple[Any, ...], Vehicle] = {}
    for variant in variants:
        structures.setdefault(variant.structure, variant)
    model_names: set[str] = set()
    input_names: set[str] = set()
    available = []
    for structure, variant in structures.items():
        names = shared_model(variant).output_names
        available.append((structure, frozenset(names)))
        model_names.update(names)
        input_names.update(variant.input_names)
    raw = data.get("outputs")
    if raw is None:
        outputs = [name for name in DEFAULT_OUTPUTS if name in model_names]
    else:
        if not isinstance(raw, list) or not raw or not all(isinstance(n, str) for n in raw):
            raise spec_error(source, "outputs", f"must be a non-empty list of output names, got {raw!r}")
        known = model_names | input_names | set(STATE_OUTPUTS) | set(STABILITY_OUTPUTS)
        outputs = []
        for name in raw:
            if name not in known:
                raise spec_error(source, "outputs", f"unknown output {name!r}{suggest(name, known)}; choose among the "
                                                "model outputs (steering_input, torque_left, Fz_1L, ...), the "
                                                f"inputs ({', '.join(sorted(input_names))}), "
                                                f"{', '.join(STATE_OUTPUTS)} and {', '.join(STABILITY_OUTPUTS)}")
            if name in outputs:
                raise spec_error(source, "outputs", f"{name!r} is listed twice")
            outputs.append(name)
    outputs = [name for name in outputs if name not in point_keys]
    return tuple(outputs), tuple(available)
