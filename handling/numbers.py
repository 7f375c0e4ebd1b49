"""Checks of plain values given to the package's functions (trim quantities, maneuver settings,
signal values, options): the one owner of the API's argument checks.

Each returns the value converted (a float, an array of floats, an int, a flag) or raises
:class:`~handling.errors.SpecificationError` naming the argument, what was given and what is
allowed. Numbers go through :func:`handling.inputs.as_float`, the check every reader of input
files uses too: booleans and strings are refused (``radius=True`` is not a radius), integers too
large for a float are refused by name (``10**400`` would raise ``OverflowError``), NaN is
refused. (Vehicle-file values have their own checks, which name the file and the key:
:mod:`handling.vehicle.checks`.)
"""

from __future__ import annotations

import math
from typing import Any, Literal, overload

import numpy as np

from .errors import SpecificationError
from .inputs import as_float


def _error(reason: str, name: str) -> SpecificationError:
    return SpecificationError(f"{name} {reason}")


def finite(value: Any, name: str) -> float:
    """A finite real number (booleans, strings and integers too large for a float refused)."""
    return as_float(value, name, _error)


def positive(value: Any, name: str) -> float:
    """A finite number > 0."""
    number = finite(value, name)
    if not number > 0:
        raise SpecificationError(f"{name} must be > 0, got {number:g}")
    return number


def non_negative(value: Any, name: str) -> float:
    """A finite number >= 0."""
    number = finite(value, name)
    if number < 0:
        raise SpecificationError(f"{name} must be >= 0, got {number:g}")
    return number


def real_array(value: Any, name: str) -> np.ndarray:
    """A number or a flat sequence of numbers as a 1-D float array (NaN and ±inf are kept: the
    caller decides what they mean, e.g. an infinite radius is straight driving).

    Booleans, strings, nested sequences and integers too large for a float are refused naming
    ``name`` and the offending element. A NumPy array of a numeric dtype is converted at once; any
    other sequence element by element only when it is not one (to find the element to name).
    """
    if isinstance(value, (str, bytes)):
        raise SpecificationError(f"{name} must be a number or a sequence of numbers, got {type(value).__name__} "
                                 f"{value!r:.60}")
    try:
        array = np.asarray(value)
    except (TypeError, ValueError, OverflowError):  # ragged sequences
        array = None
    if array is not None and array.dtype.kind in "fiu":
        array = np.atleast_1d(array.astype(float))
        if array.ndim != 1:
            raise SpecificationError(f"{name} must be a number or a flat sequence of numbers, got an array of "
                                     f"shape {array.shape}")
        return array
    items = [value] if array is not None and array.ndim == 0 and array.dtype.kind != "O" else None
    if items is None:
        try:
            items = list(value) if not np.isscalar(value) and hasattr(value, "__iter__") else [value]
        except TypeError:
            items = [value]
    out = np.empty(len(items))
    for k, item in enumerate(items):
        where = name if len(items) == 1 and items[0] is value else f"{name}[{k}]"
        if isinstance(item, (list, tuple, np.ndarray)):
            raise SpecificationError(f"{name} must be a number or a flat sequence of numbers (element {k} is a "
                                     "sequence)")
        out[k] = as_float(item, where, _error, infinite=True) if not _is_nan(item) else math.nan
    return out


def _is_nan(item: Any) -> bool:
    return isinstance(item, (float, np.floating)) and math.isnan(item)


@overload
def flag(value: Any, name: str, *, none: Literal[False]) -> bool: ...
@overload
def flag(value: Any, name: str, *, none: bool = True) -> bool | None: ...
def flag(value: Any, name: str, *, none: bool = True) -> bool | None:
    """``True``, ``False`` (Python or NumPy booleans) or, with ``none``, None — nothing else
    (``compiled="yes"`` would be truthy and ``compiled="no"`` too)."""
    if value is None and none:
        return None
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    allowed = "True, False or None" if none else "True or False"
    raise SpecificationError(f"{name} must be {allowed}, got {type(value).__name__} {value!r:.60}")


@overload
def count(value: Any, name: str, *, minimum: int = 1, none: Literal[False]) -> int: ...
@overload
def count(value: Any, name: str, *, minimum: int = 1, none: bool = True) -> int | None: ...
def count(value: Any, name: str, *, minimum: int = 1, none: bool = True) -> int | None:
    """A whole number >= ``minimum`` (Python or NumPy integers; booleans and floats refused), or
    None when ``none``."""
    if value is None and none:
        return None
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, np.integer)):
        raise SpecificationError(f"{name} must be a whole number >= {minimum}, got {type(value).__name__} "
                                 f"{value!r:.60}")
    if value < minimum:
        raise SpecificationError(f"{name} must be a whole number >= {minimum}, got {int(value)}")
    return int(value)
