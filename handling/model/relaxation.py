"""The contacts' force build-up as a part of the model: each contact's lateral slip relaxes toward
the kinematic one over a relaxation length (a vehicle file's ``axles.relaxation_length``).

:class:`Relaxation` is switched on by the vehicle file (:func:`handling.model.powertrain.vehicle_parts`).
Its states are the lateral slips the force laws see, one per contact (``lateral_slip_<contact>``);
in a steady state they equal the kinematic slips, so every trim is the model's without the part,
while the transients and the linearisation gain one first-order lag per contact.

Notes
-----
The single-point contact with relaxation length (Pacejka, *Tyre and Vehicle Dynamics*, 3rd ed. 2012,
§7.2): the contact's lateral deflection builds up as the contact rolls, so the lateral slip the
force law sees, s_y', follows the kinematic one, s_y = v_w/|V_p|, over the relaxation length σ_i of
the axle:

.. math:: \\dot s_y' = \\frac{|u_w|_\\varepsilon}{\\sigma_i}\\,(s_y - s_y'),

a time constant σ_i/|u_w| (0.07 s for a 0.7 m tyre at 10 m/s); the force law sees s_y' and the slip
angle α' = atan2(s_y' |V_p|_ε, |u_w|_ε) that goes with it (with the thesis's slips, whose s_y is
tan α, α' = atan s_y'). The longitudinal slip is not lagged (a
driven wheel's or a track's longitudinal slip is set by its speed, whose own lag is the drive's).
On soft ground a wheel's law sees the relaxed slip as on firm ground, and the laws along a track's
contact (:mod:`handling.model.soft_ground`) see the relaxed lateral velocity at the share's centre
(``ContactKinematics.lateral_velocity``, s_y'|V_p|_ε), the yaw rate's part along the share as it is;
the relaxation length is the file's on every ground (the soil's shear deformation modulus does not
set it).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca

from .declarations import Variable
from .parts import ModelPart
from .physics import smooth_abs


@dataclass(frozen=True)
class Relaxation(ModelPart):
    """First-order build-up of every contact's lateral slip over its axle's ``lengths`` (m; an axle
    of length 0 keeps its kinematic slips and has no states)."""

    lengths: tuple

    def _lagged(self, contacts) -> list:
        """The contacts of the axles with a relaxation length (> 0), in order."""
        return [con for con in contacts if self.lengths[con.axle] > 0]

    def states(self, contact_names):
        return tuple(Variable(f"lateral_slip_{c}", "-", f"the lateral slip the force law sees at {c} (relaxed)")
                     for c in contact_names if self.lengths[int(c[:-1]) - 1] > 0)

    def parameters(self):
        return tuple((Variable(f"relaxation_length_{i + 1}", "m", f"axle {i + 1}'s relaxation length"), length)
                     for i, length in enumerate(self.lengths) if length > 0)

    def contacts(self, contacts, states, context):
        eps, out, k = context.speed_scale, [], 0
        for con in contacts:
            if self.lengths[con.axle] > 0:
                if context.slip != "sliding":  # the thesis's slips: s_y is the tangent of the slip angle
                    con = replace(con, s_y=states[k], slip_angle=ca.atan(states[k]))
                else:
                    lateral = states[k] * smooth_abs(con.peripheral, eps)  # the relaxed v_w
                    con = replace(con, s_y=states[k], slip_angle=ca.atan2(lateral, smooth_abs(con.u_w, eps)),
                                  lateral_velocity=lateral)
                k += 1
            out.append(con)
        return out

    def derivatives(self, contacts, states, context):
        par, eps = context.parameters, context.speed_scale
        return [smooth_abs(con.u_w, eps) / par[f"relaxation_length_{con.axle + 1}"] * (con.s_y - states[k])
                for k, con in enumerate(self._lagged(contacts))]

    def steady_states(self, contacts, context):
        return [con.s_y for con in self._lagged(contacts)]


def relaxation_part(vehicle) -> tuple:
    """The relaxation part a vehicle file switches on (``axles.relaxation_length``), or none."""
    lengths = vehicle.axles.relaxation_length
    if lengths is None or not any(lengths):
        return ()
    return (Relaxation(tuple(lengths)),)


__all__ = ["Relaxation", "relaxation_part"]
