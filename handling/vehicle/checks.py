"""Validators shared by the parameter dataclasses: each returns the checked value or raises
:class:`~handling.errors.VehicleError` naming the key and what is wrong."""

from __future__ import annotations

import functools
from importlib import resources
from typing import Any, Callable

from ..errors import VehicleError
from ..inputs import as_float

#: A per-axle parameter: one value for every axle, or one per axle from the front.
PerAxle = float | tuple[float, ...]


def number(value: Any, key: str) -> float:
    """A finite real number (booleans, strings and integers too large for a float refused;
    :func:`handling.inputs.as_float`)."""
    return as_float(value, key, VehicleError)


def positive(value: Any, key: str) -> float:
    """A finite number > 0."""
    value = number(value, key)
    if value <= 0.0:
        raise VehicleError(f"must be > 0, got {value:g}", key)
    return value


def within(value: Any, key: str, low: float, high: float | None, why: str, unit: str = "") -> float:
    """A finite number in ``[low, high]`` (``high`` None: no upper bound); the message names the
    accepted range and ``why`` it is the range (the physical reason)."""
    value = number(value, key)
    if not value >= low or (high is not None and not value <= high):
        unit = " " + unit if unit else ""
        accepted = f"in [{low:g}, {high:g}]{unit}" if high is not None else f"at least {low:g}{unit}"
        if low > 0 and not value > 0:
            accepted = f"> 0 ({accepted})"
        raise VehicleError(f"must be {accepted}, got {value:g}: {why}", key)
    return value


#: Physical bounds of vehicle-file values whose tiny values would otherwise reach the model
#: (where products of loads and stiffnesses underflow to zero and divide): key -> (low, high,
#: unit, reason). The reason is the message's: why nothing outside the range is a vehicle.
BOUNDS = {
    "hull.mass": (1.0, None, "kg", "a mass below 1 kg is not a vehicle (the lightest ground robots weigh "
                                   "a few kg; the shipped vehicles 30 000 kg)"),
    "environment.gravity": (0.1, 100.0, "m/s^2", "from small moons (Ceres 0.28) to beyond Jupiter (24.8); "
                                                 "Earth's is 9.78-9.83"),
    "ground.friction": (1e-3, None, "", "no ground is that slippery (wet ice is about 0.05); below a "
                                        "thousandth of the load the ground gives less force than the "
                                        "rolling resistance takes, and the forces underflow"),
    "axles.suspension_stiffness": (1.0, None, "N/m", "per wheel; the static loads depend on the ratios of "
                                                     "the stiffnesses only, but softer than 1 N/m their "
                                                     "products underflow (real suspensions are 1e4-1e6 N/m)"),
}

#: Smallest value of a strictly positive force-law parameter (factors, slips, stiffnesses per unit
#: load): no measured law has one below it, and below it the small-slip stiffness (their product)
#: of a light vehicle underflows.
LAW_MINIMUM = 1e-9


def bounded(value: Any, key: str) -> float:
    """A value of :data:`BOUNDS` (``key`` may carry a per-axle suffix ``[i]``)."""
    low, high, unit, why = BOUNDS[key.split("[")[0]]
    return within(value, key, low, high, why, unit)


def law_positive(value: Any, key: str) -> float:
    """A strictly positive force-law parameter: at least :data:`LAW_MINIMUM` (``ground.friction``
    its physical bound of :data:`BOUNDS`)."""
    if key.split("[")[0] in BOUNDS:
        return bounded(value, key)
    if key in ("ground.sinkage_exponent", "ground.shear_deformation_modulus"):
        return positive(value, key)  # their ranges: handling.vehicle.terrain.check_soil
    return within(value, key, LAW_MINIMUM, None, "no force law has a positive parameter (a factor, a slip, "
                                                 "a stiffness per unit load) that small; below it the forces "
                                                 "underflow")


def non_negative(value: Any, key: str) -> float:
    """A finite number >= 0."""
    value = number(value, key)
    if value < 0.0:
        raise VehicleError(f"must be >= 0, got {value:g}", key)
    return value


def text(value: Any, key: str, empty: bool = True) -> str:
    """A string (``empty=False``: with something in it)."""
    if not isinstance(value, str):
        raise VehicleError(f"must be a string, got {type(value).__name__} {value!r}", key)
    if not empty and not value.strip():
        raise VehicleError("must be a non-empty string", key)
    return value


def per_axle_value(value: Any, key: str, check: Callable[[Any, str], float]) -> PerAxle:
    """A scalar (same on every axle) or a list with one value per axle (its length is checked
    against the axle count by :class:`~handling.vehicle.Vehicle`)."""
    if isinstance(value, (list, tuple)):
        if len(value) == 0:
            raise VehicleError("an empty list; give one number, or one per axle", key)
        return tuple(check(item, f"{key}[{i + 1}]") for i, item in enumerate(value))
    return check(value, key)


def per_axle(value: PerAxle, count: int) -> tuple[float, ...]:
    """Broadcast a per-axle parameter (scalar or tuple) to one value per axle."""
    if isinstance(value, tuple):
        return value
    return (float(value),) * count


@functools.lru_cache(maxsize=None)
def shipped_names(folder: str, order: tuple[str, ...]) -> tuple[str, ...]:
    """The names of the TOML files shipped in ``handling/vehicle/<folder>/``: those of ``order``
    first, in that order, then any others alphabetically."""
    names = [p.name[:-5] for p in (resources.files("handling.vehicle") / folder).iterdir() if p.name.endswith(".toml")]
    rank = {name: k for k, name in enumerate(order)}
    return tuple(sorted(names, key=lambda n: (rank.get(n, len(rank)), n)))
