"""The validity margins of a steady state, as one symbolic Function on the trim graph.

Each margin is ≥ 0 inside the model's validity (the rules of :mod:`handling.trim.acceptance` as
smooth functions of the trim unknowns), and each is declared by the part that sets it: the
contacts' normal loads per unit weight (:func:`handling.model.contacts.lift_off_margins`,
unclamped, so smooth through lift-off), the steering kind's steer limit and wheel slips
(:meth:`SteeringKind.margins <handling.vehicle.steering.SteeringKind.margins>`), the sinkage of
wheels and tracks on soft ground (:func:`handling.model.soft_ground.sinkage_margins`), every
model part's own (:meth:`ModelPart.margins <handling.model.parts.ModelPart.margins>`) and the
hull's forward travel u/V (:func:`handling.model.hull.direction_margin`), last. Continuation
(:mod:`handling.limits`), design (:mod:`handling.design`) and the homotopy of every trim
(:mod:`handling.trim.homotopy`) all use these.
"""

from __future__ import annotations

from typing import Any, overload

import casadi as ca

from ..model import VehicleModel
from ..model.contacts import lift_off_margins
from ..model.declarations import Margin
from ..model.hull import direction_margin
from ..model.soft_ground import sinkage_limit, sinkage_margins
from ..typing import FloatArray, Symbolic, Value, Vector
from .options import TrimOptions

#: the reason code of the hull's forward-travel margin, the one a trim's homotopy leaves to the end
DIRECTION = "wrong_direction"


def margins(model: VehicleModel, options: TrimOptions) -> tuple[Margin, ...]:
    """The validity margins of ``model``'s steady states, in the order of :func:`margin_values`."""
    def build() -> tuple[Margin, ...]:
        z, p = ca.SX.sym("z", model.trim_layout.size), ca.SX.sym("p", len(model.parameter_names))
        return tuple(_declared(model, options, z, p)[0])

    return model.function(("validity_margins", options.max_steer_angle, options.max_wheel_slip), build)


@overload
def steady_outputs(model: VehicleModel, z: ca.SX, p: ca.SX) -> ca.SX: ...
@overload
def steady_outputs(model: VehicleModel, z: FloatArray, p: FloatArray) -> ca.DM: ...
def steady_outputs(model: VehicleModel, z: Vector, p: Vector) -> Symbolic:
    """Every model output at the trim unknowns z (with open differentials, their speed differences too)."""
    return model.trim_layout.outputs(model, z, p)


def margin_values(model: VehicleModel, options: TrimOptions, z: ca.SX, p: ca.SX,
                  y: ca.SX | None = None, loads: ca.SX | None = None) -> list[Value]:
    """The margins of :func:`margins` at z (symbols or numbers; ``y`` the outputs there and
    ``loads`` the normal loads before the clamp, if known).

    Notes
    -----
    Normal load F_z/(m g) of every contact (linear load transfer, unclamped); for Ackermann
    vehicles δ_max ∓ δ and s_max ∓ s_x of every contact (docs/decisions.md D6 and D14); on soft
    ground (R − z)/R of every wheel's sinkage z, (c − z)/c of every track's, c the hull's ground
    clearance (§10); the parts' margins (outputs of theirs); u/V.
    """
    return _declared(model, options, z, p, y, loads)[1]


def _declared(model: VehicleModel, options: TrimOptions, z: ca.SX, p: ca.SX, y: ca.SX | None = None,
              loads: ca.SX | None = None) -> tuple[list[Margin], list[Value]]:
    """The margins every owner declares at z, and their values, in order."""
    y = steady_outputs(model, z, p) if y is None else y
    par = {name: p[i] for i, name in enumerate(model.parameter_names)}
    layout, names = model.trim_layout, model.contact_names
    loads = layout.linear_loads(model, z, p) if loads is None else loads
    declared = lift_off_margins([loads[k] for k in range(len(names))], par["mass"] * par["gravity"], names) \
        if "lift_off" not in model.replaced_margins else []
    slips = {contact: y[model.output_index(f"sx_{contact}")] for contact in names}
    declared += model.steering.margins(layout.input(z, 0), layout.input(z, 1), slips, options.max_steer_angle,
                                       options.max_wheel_slip)
    if model.sinkage_rows.size:
        declared += sinkage_margins([y[row] for row in model.sinkage_rows],
                                    sinkage_limit(model.vehicle.contact, par), names)
    pairs = [(Margin(reason, contact), value) for reason, contact, value in declared]
    pairs += [(margin, y[model.output_index(margin.named_output)]) for margin in model.part_margins]
    pairs += [(Margin(reason, contact), value) for reason, contact, value in direction_margin(z[0], z[1])]
    return [margin for margin, _ in pairs], [value for _, value in pairs]
