"""The interface units: SI inside, and the one table of what a person is shown instead.

The package computes, stores and writes (JSON, CSV, the Python API) in SI units only. Where a
person reads a number — a printed table, a message, a figure's axis, a command-line option —
some quantities are shown in another unit: angles in degrees, forces in kN, sinkage in mm. This
module is the one place that says which quantity is shown in which unit and by which factor;
nothing else in the package converts between degrees and radians (``tests/test_architecture.py``
checks it) or writes its own unit table.

Each :class:`Unit` is one kind of quantity (an angle, an angular rate, a force, ...) with its SI
unit, the unit shown, the factor between them and the quantity names of that kind;
:func:`to_shown`, :func:`to_si`, :func:`shown_unit` and :func:`label` look a quantity up by name
and work on floats and NumPy arrays alike. A name not in the table is shown in SI (factor 1)::

    >>> to_shown("sideslip", 0.1)          # rad -> deg
    5.729577951308233
    >>> to_si("grade", 60.0)               # deg -> rad
    1.0471975511965976
    >>> label("yaw_rate")
    'yaw rate [deg/s]'
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, overload

import numpy as np

from .typing import FloatArray, Quantity

__all__ = ["ANGLE", "ANGULAR_RATE", "COHESIVE_MODULUS", "CORNERING_STIFFNESS", "FORCE", "FRICTIONAL_MODULUS", "POWER",
           "QUANTITY_UNITS", "ROLL_GRADIENT", "SINKAGE", "STANDARD_GRAVITY", "STRESS", "TORQUE", "UNITS", "Unit", "label",
           "shown_unit", "to_shown", "to_si", "unit_of"]


@dataclass(frozen=True)
class Unit:
    """A kind of quantity and the unit a person sees it in.

    Attributes
    ----------
    kind : str
        What the quantities are (``"angle"``, ``"angular rate"``, ``"force"``, ...).
    si : str
        The SI unit the package computes in (``"rad"``).
    shown : str
        The unit a person reads (``"deg"``).
    factor : float
        Shown value per SI value (180/π for degrees, 1e-3 for kN).
    inverse : float
        SI value per shown value (π/180 for degrees, 1e3 for kN). Given beside ``factor`` rather
        than computed from it, so that both directions are the products the package has always
        computed: ``x * (180/π)`` as :func:`math.degrees` and ``x * (π/180)`` as
        :func:`math.radians`; where one of the two is a whole number (1e3 N per kN, 1e3 mm per
        m) the conversion divides or multiplies by that one, which is exact in binary.
    quantities : tuple of str
        The quantity names of this kind (outputs, states, parameters, CLI options).
    """

    kind: str
    si: str
    shown: str
    factor: float
    inverse: float
    quantities: tuple[str, ...]

    def __post_init__(self) -> None:
        if not math.isclose(self.factor * self.inverse, 1.0, rel_tol=1e-15):
            raise ValueError(f"the {self.kind} factors {self.factor!r} and {self.inverse!r} are not reciprocal")

    def to_shown(self, value: Quantity) -> Quantity:
        """``value`` (SI: a float or an array) in the shown unit."""
        # an exact power of ten (1e3 N per kN) divides: x / 1e3 is correctly rounded, x * 1e-3 is not
        return value / self.inverse if float(self.inverse).is_integer() else value * self.factor

    def to_si(self, value: Quantity) -> Quantity:
        """``value`` (shown unit: a float or an array) in SI."""
        return value / self.factor if float(self.factor).is_integer() else value * self.inverse


#: Angles: degrees at the interface (steer angles, sideslips, slip angles, the heading, grades,
#: the terrain's friction angle).
ANGLE = Unit("angle", "rad", "deg", 180.0 / math.pi, math.pi / 180.0, (
    "angle", "sideslip", "max_sideslip", "slip_angle", "alpha", "steer_angle", "delta", "grade", "cross_slope",
    "friction_angle", "psi", "heading", "roll_angle", "max_roll_angle", "phase"))
#: Angular rates: degrees per second (the yaw rate).
ANGULAR_RATE = Unit("angular rate", "rad/s", "deg/s", 180.0 / math.pi, math.pi / 180.0, (
    "yaw_rate", "max_yaw_rate", "roll_rate"))
#: Standard gravity, m/s², the g of a roll gradient in degrees per g.
STANDARD_GRAVITY = 9.80665
#: The roll gradient, roll angle per lateral acceleration: degrees per standard g (9.80665 m/s²), as
#: roll gradients are quoted.
ROLL_GRADIENT = Unit("roll gradient", "rad s^2/m", "deg/g", 180.0 / math.pi * STANDARD_GRAVITY,
                     math.pi / 180.0 / STANDARD_GRAVITY, ("roll_gradient",))
#: Forces: kN (contact forces, drawbar pull, tractive effort).
FORCE = Unit("force", "N", "kN", 1e-3, 1e3, (
    "force", "normal_force", "longitudinal_force", "lateral_force", "Fz", "Fx", "Fy", "drawbar_pull",
    "tractive_effort", "longitudinal_stiffness"))
#: Torques and moments: kN m (sprocket and wheel torques).
TORQUE = Unit("torque", "N m", "kN m", 1e-3, 1e3, ("torque", "torque_left", "torque_right"))
#: Powers: kW (the sides' and the engine's power, the steering drive's).
POWER = Unit("power", "W", "kW", 1e-3, 1e3, ("power", "power_left", "power_right", "engine_power", "max_power",
                                            "steering_drive_power", "max_steering_power"))
#: Cornering stiffness, force per radian of slip angle: kN/rad.
CORNERING_STIFFNESS = Unit("cornering stiffness", "N/rad", "kN/rad", 1e-3, 1e3, (
    "cornering_stiffness", "cornering_stiffness_effective"))
#: Sinkage into soft ground: mm.
SINKAGE = Unit("sinkage", "m", "mm", 1e3, 1e-3, ("sinkage",))
#: Stresses: kPa (the terrain's cohesion).
STRESS = Unit("stress", "Pa", "kPa", 1e-3, 1e3, ("cohesion",))
#: The terrain's Bekker cohesive modulus: kN/m^(n+1).
COHESIVE_MODULUS = Unit("cohesive modulus", "N/m^(n+1)", "kN/m^(n+1)", 1e-3, 1e3, ("cohesive_modulus",))
#: The terrain's Bekker frictional modulus: kN/m^(n+2).
FRICTIONAL_MODULUS = Unit("frictional modulus", "N/m^(n+2)", "kN/m^(n+2)", 1e-3, 1e3, ("frictional_modulus",))

#: Every kind shown in another unit than SI.
UNITS: tuple[Unit, ...] = (ANGLE, ANGULAR_RATE, ROLL_GRADIENT, FORCE, TORQUE, POWER, CORNERING_STIFFNESS, SINKAGE, STRESS,
                           COHESIVE_MODULUS, FRICTIONAL_MODULUS)
#: The kind of each quantity name in the table.
QUANTITY_UNITS: dict[str, Unit] = {name: unit for unit in UNITS for name in unit.quantities}
if len(QUANTITY_UNITS) != sum(len(unit.quantities) for unit in UNITS):  # pragma: no cover - a table error
    raise ValueError("a quantity name is listed under two kinds")


#: A contact's name, the tail of a per-contact output's name: axle number and side (``1L``).
_CONTACT = re.compile(r"[0-9]+[LR]")


def unit_of(name: str) -> Unit | None:
    """The :class:`Unit` of the quantity ``name``, or None for a quantity shown in SI.

    Parameters
    ----------
    name : str
        A quantity name (``"sideslip"``); a per-contact output such as ``"Fz_1L"`` or
        ``"alpha_2R"`` (a contact is named by its axle and side) is looked up by its prefix.

    Returns
    -------
    Unit or None
    """
    unit = QUANTITY_UNITS.get(name)
    prefix, _, contact = name.rpartition("_")
    if unit is None and _CONTACT.fullmatch(contact):
        unit = QUANTITY_UNITS.get(prefix)
    return unit


@overload
def to_shown(name: str, value: float) -> float: ...
@overload
def to_shown(name: str, value: FloatArray | Sequence[float]) -> FloatArray: ...
def to_shown(name: str, value: float | FloatArray | Sequence[float]) -> float | FloatArray:
    """The SI ``value`` of the quantity ``name`` in the unit a person reads.

    Parameters
    ----------
    name : str
        A quantity name (see :func:`unit_of`).
    value : float or array_like
        The value in SI.

    Returns
    -------
    float or numpy.ndarray
        The value in the shown unit (unchanged for a quantity shown in SI).
    """
    unit = unit_of(name)
    number: Any = value if np.isscalar(value) or isinstance(value, np.ndarray) else np.asarray(value, dtype=float)
    return number if unit is None else unit.to_shown(number)


@overload
def to_si(name: str, value: float) -> float: ...
@overload
def to_si(name: str, value: FloatArray | Sequence[float]) -> FloatArray: ...
def to_si(name: str, value: float | FloatArray | Sequence[float]) -> float | FloatArray:
    """The ``value`` of the quantity ``name`` given in its shown unit, in SI.

    Parameters
    ----------
    name : str
        A quantity name (see :func:`unit_of`).
    value : float or array_like
        The value in the shown unit (degrees for an angle).

    Returns
    -------
    float or numpy.ndarray
        The value in SI (unchanged for a quantity shown in SI).
    """
    unit = unit_of(name)
    number: Any = value if np.isscalar(value) or isinstance(value, np.ndarray) else np.asarray(value, dtype=float)
    return number if unit is None else unit.to_si(number)


def shown_unit(name: str, si: str = "") -> str:
    """The unit the quantity ``name`` is shown in (``si`` for a quantity shown in SI)."""
    unit = unit_of(name)
    return si if unit is None else unit.shown


def label(name: str, text: str | None = None) -> str:
    """A header or axis label: ``text`` (default: ``name`` with spaces) and the shown unit.

    Parameters
    ----------
    name : str
        A quantity name in the table (see :func:`unit_of`).
    text : str, optional
        What the quantity is called in the label (``"torque L"``).

    Returns
    -------
    str
        ``"yaw rate [deg/s]"``.

    Raises
    ------
    KeyError
        For a quantity not in the table (its SI unit is the model's: ask the model).
    """
    unit = unit_of(name)
    if unit is None:
        raise KeyError(f"{name!r} is not in the units table")
    return f"{name.replace('_', ' ') if text is None else text} [{unit.shown}]"
