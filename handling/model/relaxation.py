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
(``ContactKinematics.lateral_velocity``, s_y'|V_p|_ε), the yaw rate's part along the share as it is.

*From the contact geometry* (``relaxation_length = "contact"``, tracks: :class:`ContactRelaxation`):
a track element under a road wheel has carried its shear since it touched down, so the share's
relaxation length is half its elements' mean distance from the entry of the track's ground contact
(the front while the track runs rearward under the hull, V_p > 0; the rear in reverse) — on firm
ground each element weighted alike (:func:`handling.model.physics.share_relaxation_length`), on the
Bekker–Janosi soil each weighted by the soil's shear stiffness at its shear displacement, which the
shear deformation modulus K sets (:func:`handling.model.terramechanics.shear_relaxation_length`;
the length then depends on the operating point, and in a steady state only its value there enters
the linearisation, since s_y' = s_y).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import casadi as ca

from ..vehicle import CONTACT_RELAXATION, LAW_SCHEMAS
from . import terramechanics
from .declarations import Variable
from .parts import ModelPart
from .physics import share_relaxation_length, smooth_abs
from .soft_ground import share_bounds

#: Gauss–Legendre points per share for the soil-weighted relaxation length: the entry's share has a
#: boundary layer about K/|s| deep where the soil is sheared past K (16 points: 3e-5 of the dense
#: renewal there, 1e-7 elsewhere; tests/test_track_relaxation.py)
RELAXATION_POINTS = 16


@dataclass(frozen=True)
class Relaxation(ModelPart):
    """First-order build-up of every contact's lateral slip over its axle's ``lengths`` (m; an axle
    of length 0 keeps its kinematic slips and has no states)."""

    lengths: tuple

    def lags(self, axle: int) -> bool:
        """Whether the contacts of ``axle`` (0-based) relax (a length > 0)."""
        return self.lengths[axle] > 0

    def _lagged(self, contacts) -> list:
        """The contacts that relax, in order."""
        return [con for con in contacts if self.lags(con.axle)]

    def states(self, contact_names):
        return tuple(Variable(f"lateral_slip_{c}", "-", f"the lateral slip the force law sees at {c} (relaxed)")
                     for c in contact_names if self.lags(int(c[:-1]) - 1))

    def parameters(self):
        return tuple((Variable(f"relaxation_length_{i + 1}", "m", f"axle {i + 1}'s relaxation length"), length)
                     for i, length in enumerate(self.lengths) if length > 0)

    def contacts(self, contacts, states, context):
        eps, out, k = context.speed_scale, [], 0
        for con in contacts:
            if self.lags(con.axle):
                if context.slip != "sliding":  # the thesis's slips: s_y is the tangent of the slip angle
                    con = replace(con, s_y=states[k], slip_angle=ca.atan(states[k]))
                else:
                    lateral = states[k] * smooth_abs(con.peripheral, eps)  # the relaxed v_w
                    con = replace(con, s_y=states[k], slip_angle=ca.atan2(lateral, smooth_abs(con.u_w, eps)),
                                  lateral_velocity=lateral)
                k += 1
            out.append(con)
        return out

    def length(self, con, contacts, context):
        """σ of the contact ``con``, m (a symbol of the graph)."""
        return context.parameters[f"relaxation_length_{con.axle + 1}"]

    def derivatives(self, contacts, states, context):
        eps = context.speed_scale
        return [smooth_abs(con.u_w, eps) / self.length(con, contacts, context) * (con.s_y - states[k])
                for k, con in enumerate(self._lagged(contacts))]

    def steady_states(self, contacts, context):
        return [con.s_y for con in self._lagged(contacts)]


@dataclass(frozen=True)
class ContactRelaxation(Relaxation):
    """Every share of a track relaxes over a length from the contact geometry
    (``relaxation_length = "contact"``): on firm ground half its mean distance from the entry of
    the ground contact, on the ``bekker_janosi`` soil weighted by the soil's shear stiffness.

    ``contact_length`` is the track's length on the ground (m), a parameter of the part unless the
    force law has it already (``own_length``); ``soil`` whether the law is ``bekker_janosi``."""

    contact_length: float = 0.0
    own_length: bool = True
    soil: bool = False

    def lags(self, axle: int) -> bool:
        return True

    def parameters(self):
        return ((Variable("relaxation_contact_length", "m", "the track's length on the ground (its shares' "
                          "relaxation lengths)"), self.contact_length),) if self.own_length else ()

    def length(self, con, contacts, context):
        par = context.parameters
        positions = [par[f"position_{i + 1}"] for i in range(len(self.lengths))]
        length = par["relaxation_contact_length" if self.own_length else "contact_length"]
        low, high, front, rear = share_bounds(con.axle, positions, length)
        if not self.soil:
            return share_relaxation_length(low, high, ca.if_else(con.peripheral >= 0, front, rear))
        # the soil's stiffness at the kinematic shear displacements (in a steady state the relaxed ones)
        u, v, r = context.state
        nodes, weights = terramechanics.gauss_legendre(RELAXATION_POINTS)
        return terramechanics.shear_relaxation_length(u - r * con.y - con.peripheral, v, r, con.peripheral,
                                                      low, high, front, rear, par["shear_deformation_modulus"],
                                                      nodes, weights, context.speed_scale)


def relaxation_part(vehicle) -> tuple:
    """The relaxation part a vehicle file switches on (``axles.relaxation_length``), or none."""
    if not vehicle.axles.lags:
        return ()
    n = vehicle.axle_count
    if vehicle.axles.relaxation_length == CONTACT_RELAXATION:
        law = vehicle.ground.law
        return (ContactRelaxation((0.0,) * n, contact_length=vehicle.axles.contact_length,
                                  own_length=not LAW_SCHEMAS[law].geometry, soil=law == "bekker_janosi"),)
    return (Relaxation(tuple(vehicle.axles.relaxation_length)),)


__all__ = ["ContactRelaxation", "Relaxation", "relaxation_part", "RELAXATION_POINTS"]
