"""How a part of the model declares what it adds: named quantities with their SI units.

The hull (:mod:`handling.model.hull`: states and vehicle-level outputs), the contacts
(:mod:`handling.model.contacts`: per-contact outputs) and the drivelines
(:mod:`handling.model.drivelines`: their trim unknowns) each declare theirs as :class:`Variable`
tuples in their own module; :class:`~handling.model.VehicleModel` takes its names, units and
order from them. What bounds a steady state's validity is declared the same way, by its owner: a
:class:`Margin` (a reason code and the contact it concerns) with its expression, ≥ 0 inside the
model's validity, and for a code of a part's own its :class:`Reason` (the texts results show).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass


@dataclass(frozen=True)
class Variable:
    """A named quantity of the model: its ``name``, SI ``unit`` and what it is."""

    name: str
    unit: str
    description: str


@dataclass(frozen=True)
class Margin:
    """A validity margin of a steady state: the ``reason`` code a state failing it gets, the
    ``contact`` it concerns (None for the vehicle) and, for a part's margin, the ``output`` that
    holds it (≥ 0 inside the model's validity). ``kinematic``: the margin is a function of the
    steady state's kinematics alone (not of forces the solver has yet to balance), so its value at
    a first guess is that of the state asked for."""

    reason: str
    contact: str | None = None
    output: str | None = None
    kinematic: bool = False

    @property
    def named_output(self) -> str:
        """:attr:`output`, which a part's margin names (:func:`~handling.model.parts.declared_margins`
        refuses one without)."""
        if self.output is None:
            raise ValueError(f"the margin {self.reason!r} names no output that holds it")
        return self.output


@dataclass(frozen=True)
class Reason:
    """What a reason code of a part's own means: the ``text`` of a result's message and the few
    words (``short``) of a table's status column."""

    code: str
    text: str
    short: str


def names(variables: Iterable[Variable]) -> tuple[str, ...]:
    """The names of ``variables``, in order."""
    return tuple(v.name for v in variables)


def units(variables: Iterable[Variable]) -> dict[str, str]:
    """``{name: unit}`` of ``variables``."""
    return {v.name: v.unit for v in variables}


__all__ = ["Margin", "Reason", "Variable", "names", "units"]
