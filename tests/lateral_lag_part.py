"""A part of the model in one module: a first-order lag of every contact's lateral slip.

The example of docs/design.md §13.4 ("how to add a part"), built here as the test of the parts
architecture (tests/test_parts.py): nothing in the package knows this module. It is a toy — one
relaxation length for every contact, the lag acting on the slip the force law sees — not the
relaxation model of a tyre or a track.

Notes
-----
Each contact's lateral slip s_y' follows the kinematic slip s_y over the relaxation length σ
(the single-point contact with relaxation length; Pacejka, *Tyre and Vehicle Dynamics*, ch. 7):

.. math:: \\dot s_y' = \\frac{|u_w|_\\varepsilon}{\\sigma}\\,(s_y - s_y'),

and the force law sees s_y' and the slip angle that goes with it, α' = atan2(s_y' |V_p|_ε,
|u_w|_ε) (sliding slips: s_y = v_w/|V_p|_ε, α = atan2(v_w, |u_w|_ε)). In a steady state
s_y' = s_y, so every trim is the model's without the part.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca

from handling.errors import SpecificationError
from handling.model.declarations import Variable
from handling.model.force_laws import LAWS
from handling.model.parts import ModelPart
from handling.model.physics import smooth_abs


@dataclass(frozen=True)
class LateralLag(ModelPart):
    """A first-order lag of the contacts' lateral slip over ``relaxation_length`` (m)."""

    relaxation_length: float

    def __post_init__(self):
        if not self.relaxation_length > 0:
            raise SpecificationError(f"relaxation_length must be > 0 m, got {self.relaxation_length!r}")

    def check(self, vehicle) -> None:
        if LAWS[vehicle.ground.law].geometry:
            raise SpecificationError(f"the lateral lag acts on point contacts; {vehicle.ground.law} acts along the "
                                     "contact")

    def states(self, contact_names):
        return tuple(Variable(f"lagged_lateral_slip_{c}", "-", f"lateral slip the force law sees at {c}")
                     for c in contact_names)

    def parameters(self):
        return ((Variable("relaxation_length", "m", "length over which the lateral slip builds up"),
                 self.relaxation_length),)

    def contacts(self, contacts, states, context):
        if context.slip != "sliding":
            raise SpecificationError("the lateral lag is written for sliding slips (ModelOptions(slip='sliding'))")
        eps = context.speed_scale
        return [replace(con, s_y=states[k], slip_angle=ca.atan2(states[k] * smooth_abs(con.peripheral, eps),
                                                                 smooth_abs(con.u_w, eps)))
                for k, con in enumerate(contacts)]

    def derivatives(self, contacts, states, context):
        length = context.parameters["relaxation_length"]
        return [smooth_abs(con.u_w, context.speed_scale) / length * (con.s_y - states[k])
                for k, con in enumerate(contacts)]

    def steady_states(self, contacts, context):
        return [con.s_y for con in contacts]
