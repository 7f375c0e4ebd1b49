"""Parts of the model that bring states of their own: the declaration every such part makes.

The hull (:mod:`handling.model.hull`), the contacts (:mod:`handling.model.contacts`), the
drivelines (:mod:`handling.model.drivelines`) and the steering kinds
(:mod:`handling.vehicle.steering`) are the model's fixed parts. A :class:`ModelPart` is one more,
switched on by a model option (``ModelOptions(parts=(part, ...))``): it declares in its own module
its states, its parameters and what it does to the contacts, and the assembly
(:mod:`handling.model.graph`) makes the rest —

* the model state is the hull's six states followed by every part's states, in the order of
  ``ModelOptions.parts`` (:attr:`VehicleModel.state_names <handling.model.VehicleModel>`); the
  state derivative ``f`` gets the part's :meth:`~ModelPart.derivatives`;
* every part state is also an output of the same name (so a trim reports its steady value);
* the parameter vector ``p`` ends with the part's :meth:`~ModelPart.parameters` (named, so
  sensitivities and variants reach them);
* the steering kind maps the inputs as the part makes them to the contacts
  (:meth:`~ModelPart.inputs`: a drive whose speeds follow the commanded ones), and the force laws
  see the contacts as the part makes them (:meth:`~ModelPart.contacts`); the part's derivatives
  may use the model's outputs so far (:meth:`~ModelPart.dynamics`, the contacts' forces);
* the steady forms — what every trim, stiffness and linear criterion is computed on — hold the
  part's states at their :meth:`~ModelPart.steady_states`, so a trim solves the same unknowns as
  without the part; ``VehicleModel.steady_state`` ``(x, u, p) -> x`` gives the model state of a
  steady state (the part's states at their steady values) for the doors that start a transient or
  a linearisation there;
* the linearisation keeps the part's states beside (u, v, r)
  (:attr:`VehicleModel.linear_state_names <handling.model.VehicleModel>`);
* the part's own :meth:`~ModelPart.outputs` follow the model's (in the steady forms, at the
  steady states);
* its :meth:`~ModelPart.margins` — each an output that is ≥ 0 inside the validity the part
  bounds, with a reason code the part explains (:meth:`~ModelPart.reasons`) — join the validity
  margins every steady state is accepted by (:mod:`handling.trim.acceptance`) and every branch
  of steady states ends at (:mod:`handling.trim.validity`).

A part without states (only outputs and margins: a limit the vehicle's hardware sets) declares
none and leaves :meth:`~ModelPart.derivatives` and :meth:`~ModelPart.steady_states` alone.

Nobody else knows the length or the order of the state vector. docs/design.md §13.4 walks
through a part from its module to a test.
"""

from __future__ import annotations

from collections.abc import Callable, Container, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca

from ..errors import SpecificationError
from ..typing import Value
from ..vehicle import Vehicle
from .contacts import ContactKinematics
from .declarations import Margin, Reason, Variable


@dataclass(frozen=True)
class PartContext:
    """What the assembly hands a part: the graph's symbols a relation may need.

    Attributes
    ----------
    parameters : dict
        The parameter symbols by name (the vehicle's and every part's).
    state : tuple
        The hull's (u, v, r) symbols.
    inputs : Any
        The vehicle's two inputs (symbol).
    speed_scale : float
        ε of the smoothed magnitudes, m/s (:class:`~handling.model.options.ModelOptions`).
    slip : str
        The slip definition, ``"sliding"`` or ``"thesis"`` (``ModelOptions.slip``).
    contact_names : tuple of str
        ``1L``, ``1R``, … in the order of the contacts.
    wheel_loads : callable
        ``wheel_loads(a_x)``: the load on each wheel of every axle before the lateral transfer,
        at the longitudinal acceleration a_x (:func:`handling.model.contacts.wheel_loads`).
    """

    parameters: dict[str, Any]
    state: tuple[Value, Value, Value]
    inputs: ca.SX
    speed_scale: float
    slip: str
    contact_names: tuple[str, ...]
    wheel_loads: Callable[[Value], list[Value]] | None = None


@dataclass(frozen=True)
class ModelPart:
    """A part of the model with states of its own (subclass it as a frozen dataclass whose fields
    are the part's settings; see the module docstring for what the assembly does with it).

    A subclass with states declares :meth:`states` and writes :meth:`derivatives` and
    :meth:`steady_states`; the other hooks have defaults (no change, none, any vehicle).
    """

    def check(self, vehicle: Vehicle) -> None:
        """Raise :class:`~handling.errors.SpecificationError` for a vehicle the part cannot be part of."""

    def states(self, contact_names: tuple[str, ...]) -> tuple[Variable, ...]:
        """The part's states, :class:`~handling.model.declarations.Variable` s, in order (none
        by default)."""
        return ()

    def parameters(self) -> tuple[tuple[Variable, float], ...]:
        """``((Variable, value), ...)``: the part's own entries of ``p`` (SI)."""
        return ()

    def inputs(self, inputs: ca.SX, states: ca.SX, context: PartContext) -> ca.SX:
        """The vehicle's two inputs as the steering kind maps them to the contacts, given the part's
        ``states`` (default: the inputs as commanded). A part that changes them (a drive whose
        peripheral speeds follow the commanded ones) gives the commanded inputs back at its
        :meth:`steady_states`."""
        return inputs

    def contacts(self, contacts: list[ContactKinematics], states: ca.SX,
                 context: PartContext) -> list[ContactKinematics]:
        """The contacts' :class:`~handling.model.contacts.ContactKinematics` as the force laws see
        them, given the part's ``states`` (a column of symbols, in the declared order)."""
        return contacts

    def derivatives(self, contacts: list[ContactKinematics], states: ca.SX, context: PartContext) -> list[Value]:
        """The time derivatives of the part's states (one expression per state, in order), with
        ``contacts`` the contacts' kinematics before any part changed them."""
        return []

    def dynamics(self, contacts: list[ContactKinematics], values: dict[str, Value], states: ca.SX,
                 context: PartContext) -> list[Value]:
        """The time derivatives of the part's states where they depend on the model's outputs so far
        (``values`` by name: the contacts' forces and speeds, the hull's outputs); by default
        :meth:`derivatives`."""
        return self.derivatives(contacts, states, context)

    def steady_states(self, contacts: list[ContactKinematics], context: PartContext) -> list[Value]:
        """The part's states in a steady state (where :meth:`derivatives` vanish), as expressions
        of the kinematics ``contacts`` (before any part changed them)."""
        return []

    def outputs(self, values: dict[str, Value], states: ca.SX, context: PartContext) -> list[tuple[Variable, Value]]:
        """``[(Variable, expression), ...]``: the part's own outputs, from ``values`` (every
        output the model has so far, by name: the contacts', the hull's, the parts' states) and
        its ``states`` (in the steady forms, their steady values)."""
        return []

    def margins(self, contact_names: tuple[str, ...]) -> tuple[Margin, ...]:
        """The part's validity margins, :class:`~handling.model.declarations.Margin` s naming
        the output (one of :meth:`outputs`) that is ≥ 0 inside the validity the part bounds."""
        return ()

    def reasons(self) -> tuple[Reason, ...]:
        """The :class:`~handling.model.declarations.Reason` of every reason code the part's
        margins give."""
        return ()

    def replaced_margins(self) -> tuple[str, ...]:
        """The codes of the model's own validity margins that no longer bound the model with the
        part (a roll model that carries a lifted wheel replaces ``lift_off`` by its ``rollover``)."""
        return ()


def check_parts(parts: object) -> tuple[ModelPart, ...]:
    """``parts`` as a tuple of :class:`ModelPart` instances (the option's validation)."""
    if not isinstance(parts, tuple):
        raise SpecificationError(f"parts must be a tuple of model parts, got {type(parts).__name__}")
    for part in parts:
        if not isinstance(part, ModelPart):
            raise SpecificationError(f"{part!r} is not a model part (a subclass of handling.model.parts.ModelPart)")
    return parts


def declared_margins(parts: Iterable[ModelPart], contact_names: Sequence[str],
                     output_names: Container[str]) -> tuple[tuple[Margin, ...], dict[str, Reason]]:
    """Every part's margins, in the order of ``parts``, and ``{code: Reason}`` of their reason
    codes; refuses a margin on an output the model does not have, a code its part does not
    explain and a code two parts explain differently."""
    margins: list[Margin] = []
    reasons: dict[str, Reason] = {}
    for part in parts:
        explained: dict[str, Reason] = {}
        for reason in part.reasons():
            if not isinstance(reason, Reason):
                raise SpecificationError(f"{type(part).__name__}.reasons must give Reasons, got {reason!r}")
            if reasons.get(reason.code, reason) != reason:
                raise SpecificationError(f"the reason code {reason.code!r} is explained by two parts differently; "
                                         "give each part's reasons their own codes")
            explained[reason.code] = reason
        for margin in part.margins(tuple(contact_names)):
            if not isinstance(margin, Margin) or margin.output is None:
                raise SpecificationError(f"{type(part).__name__}.margins must give Margins naming an output, "
                                         f"got {margin!r}")
            if margin.output not in output_names:
                raise SpecificationError(f"{type(part).__name__}'s margin {margin.reason!r} names the output "
                                         f"{margin.output!r}, which the model does not have; declare it in "
                                         "the part's outputs")
            if margin.reason not in explained:
                raise SpecificationError(f"{type(part).__name__}'s margin code {margin.reason!r} has no Reason; "
                                         "declare it in the part's reasons")
            margins.append(margin)
        reasons.update(explained)
    return tuple(margins), reasons


def declared_states(parts: Iterable[ModelPart],
                    contact_names: Sequence[str]) -> list[tuple[ModelPart, tuple[Variable, ...]]]:
    """Each part with its declared states; refuses a state declared twice."""
    declared, seen = [], set()
    for part in parts:
        states = tuple(part.states(tuple(contact_names)))
        for variable in states:
            if not isinstance(variable, Variable):
                raise SpecificationError(f"{type(part).__name__}.states must give Variables, got {variable!r}")
            if variable.name in seen:
                raise SpecificationError(f"the state {variable.name!r} is declared twice; give the parts' states "
                                         "distinct names")
            seen.add(variable.name)
        declared.append((part, states))
    return declared


__all__ = ["ModelPart", "PartContext", "check_parts", "declared_margins", "declared_states"]
