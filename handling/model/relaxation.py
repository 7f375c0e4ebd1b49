"""The contacts' force build-up as a part of the model: each contact's lateral slip, and where the
file asks for it its longitudinal slip, relaxes toward the kinematic one over a relaxation length
(a vehicle file's ``axles.relaxation_length`` and ``axles.longitudinal_relaxation_length``).

:class:`Relaxation` is switched on by the vehicle file (:func:`handling.model.powertrain.vehicle_parts`).
Its states are the slips the force laws see, one per contact and direction
(``lateral_slip_<contact>``, then ``longitudinal_slip_<contact>``); in a steady state they equal
the kinematic slips, so every trim is the model's without the part, while the transients and the
linearisation gain one first-order lag per contact and direction.

Notes
-----
The single-point contact with relaxation length (Pacejka, *Tyre and Vehicle Dynamics*, 3rd ed. 2012,
§7.2): the contact's deflection builds up as the contact rolls, so the slip the force law sees,
s', follows the kinematic one (s_y = v_w/|V_p|, s_x = (V_p − u_w)/|V_p|) over the relaxation
length σ_i of the axle in that direction:

.. math:: \\dot s_y' = \\frac{|V_p|_\\varepsilon}{\\sigma_i}\\,(s_y - s_y'), \\qquad
          \\dot s_x' = \\frac{|V_p|_\\varepsilon}{\\sigma_{x,i}}\\,(s_x - s_x'),

the speed |V_p|_ε at which the contact's elements pass through it (:func:`transport_speed`; |u_w|_ε
for the thesis's lateral slip tan α), a time constant σ_i/|V_p| (0.07 s for a 0.7 m tyre at
10 m/s); with s = v_s/|V_p|_ε this is ẏ = v_s − |V_p|_ε y/σ for the deflection y = σ s' (Pacejka's
single-point contact with the contact's own speed): it grows with the sliding velocity itself, so
a track spinning on the spot builds its shear. The force law sees s_y' and the slip
angle α' = atan2(s_y' |V_p|_ε, |u_w|_ε) that goes with it (with the thesis's slips, whose s_y is
tan α, α' = atan s_y'), and s_x'. A tyre's longitudinal length is its own (Pacejka §7.2: the ratio
of its longitudinal slip stiffness to its carcass's longitudinal stiffness, shorter than the
lateral); for a track the longitudinal shear renews along the contact as the lateral does.
On soft ground a wheel's law sees the relaxed slips as on firm ground, and the laws along a track's
contact (:mod:`handling.model.soft_ground`) see the relaxed lateral velocity at the share's centre
(``ContactKinematics.lateral_velocity``, s_y'|V_p|_ε), the yaw rate's part along the share as it
is, and the relaxed longitudinal sliding speed (``ContactKinematics.longitudinal_sliding``,
−s_x'|V_p|_ε).

*From the contact geometry* (``"contact"``, tracks): a track element under a road wheel has
carried its shear since it touched down, so the share's relaxation length is half its elements'
mean distance from the entry of the track's ground contact (the front while the track runs
rearward under the hull, V_p > 0; the rear in reverse) — on firm ground each element weighted
alike (:func:`handling.model.physics.share_relaxation_length`), on the Bekker–Janosi soil each
weighted by the soil's shear stiffness in that direction at its shear displacement, which the
shear deformation modulus K sets (:func:`handling.model.terramechanics.shear_relaxation_lengths`;
the length then depends on the operating point, and in a steady state only its value there enters
the linearisation, since s' = s).
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass, replace
from typing import Any

import casadi as ca

from ..typing import Value
from ..vehicle import CONTACT_RELAXATION, LAW_SCHEMAS, PerAxle, Vehicle
from . import terramechanics
from .contacts import ContactKinematics
from .declarations import Variable
from .force_laws import LAWS, law_parameters
from .parts import ModelPart, PartContext
from .physics import share_relaxation_length, smooth_abs
from .soft_ground import share_bounds

#: Gauss–Legendre points per share for the soil-weighted relaxation length, graded toward the entry:
#: where the soil is sheared past K a boundary layer about K/|s| deep carries the weight (16 points:
#: 6e-4 of the dense renewal in an 8 mm layer, under 1e-5 elsewhere; tests/test_track_relaxation.py)
RELAXATION_POINTS = 16
#: the two directions: (the state's prefix, the parameter's prefix, the slip's name)
DIRECTIONS = {"lateral": ("lateral_slip", "relaxation_length", "lateral"),
              "longitudinal": ("longitudinal_slip", "longitudinal_relaxation_length", "longitudinal")}


def _relaxes(value: float | str) -> bool:
    return value == CONTACT_RELAXATION if isinstance(value, str) else value > 0


@dataclass(frozen=True)
class Relaxation(ModelPart):
    """First-order build-up of the contacts' slips: ``lateral`` and ``longitudinal`` hold one
    entry per axle, a length in m (0: that axle's slip in that direction is kinematic, no state)
    or ``"contact"`` (a track's share, from the contact geometry).

    ``contact_length`` is the track's length on the ground (m; for ``"contact"``), a parameter of
    the part unless the force law has it already (``own_length`` False); ``soil`` whether the law
    is ``bekker_janosi`` (the soil-weighted lengths); ``saturation`` per axle ``(1/s_sat,x, 1/s_sat,y)``,
    the law's small-slip stiffness over its limit (:func:`saturated_length`; empty: none)."""

    lateral: tuple
    longitudinal: tuple = ()
    contact_length: float | None = None
    own_length: bool = True
    soil: bool = False
    saturation: tuple = ()

    def _values(self, direction: str) -> tuple:
        values = self.lateral if direction == "lateral" else self.longitudinal
        return values or (0.0,) * len(self.lateral)

    def lags(self, direction: str, axle: int) -> bool:
        """Whether the contacts of ``axle`` (0-based) relax in ``direction``."""
        return _relaxes(self._values(direction)[axle])

    def _lagged(self, contacts: Iterable[ContactKinematics]) -> list[tuple[str, ContactKinematics]]:
        """``(direction, contact)`` of every relaxing slip, in the order of the states."""
        return [(d, con) for d in DIRECTIONS for con in contacts if self.lags(d, con.axle)]

    def states(self, contact_names: tuple[str, ...]) -> tuple[Variable, ...]:
        return tuple(Variable(f"{DIRECTIONS[d][0]}_{c}", "-", f"the {d} slip the force law sees at {c} (relaxed)")
                     for d in DIRECTIONS for c in contact_names if self.lags(d, int(c[:-1]) - 1))

    def parameters(self) -> tuple[tuple[Variable, float], ...]:
        own = [(Variable(f"{DIRECTIONS[d][1]}_{i + 1}", "m", f"axle {i + 1}'s {d} relaxation length"), value)
               for d in DIRECTIONS for i, value in enumerate(self._values(d))
               if value != CONTACT_RELAXATION and value > 0]
        for i, (inverse_x, inverse_y) in enumerate(self.saturation):
            if self.lags("lateral", i) or self.lags("longitudinal", i):
                own += [(Variable(f"relaxation_saturation_{a}_{i + 1}", "-", f"axle {i + 1}'s 1/s_sat in {a}: the law's "
                                  "small-slip stiffness over its limit"), value)
                        for a, value in (("x", inverse_x), ("y", inverse_y))]
        if self.own_length and CONTACT_RELAXATION in (*self.lateral, *self.longitudinal):
            own.append((Variable("relaxation_contact_length", "m", "the track's length on the ground (its shares' "
                                 "relaxation lengths)"), self.contact_length))
        return tuple(own)

    def contacts(self, contacts: list[ContactKinematics], states: ca.SX,
                 context: PartContext) -> list[ContactKinematics]:
        eps = context.speed_scale
        index = {(d, id(con)): k for k, (d, con) in enumerate(self._lagged(contacts))}
        out = []
        for con in contacts:
            lateral, longitudinal = index.get(("lateral", id(con))), index.get(("longitudinal", id(con)))
            scale = smooth_abs(con.peripheral, eps) if context.slip == "sliding" else con.peripheral
            changes: dict[str, Any] = {}
            if lateral is not None:
                s_y = seen_slip(states[lateral], con.s_y, transport_speed(con, "lateral", context))
                changes.update(s_y=s_y)
                if context.slip != "sliding":  # the thesis's slips: s_y is the tangent of the slip angle
                    changes.update(slip_angle=ca.atan(s_y))
                else:
                    velocity = s_y * scale  # the relaxed v_w
                    changes.update(slip_angle=ca.atan2(velocity, smooth_abs(con.u_w, eps)), lateral_velocity=velocity)
            if longitudinal is not None:
                s_x = seen_slip(states[longitudinal], con.s_x, transport_speed(con, "longitudinal", context))
                changes.update(s_x=s_x, longitudinal_sliding=-s_x * scale)  # u_w − V_p, relaxed
            out.append(replace(con, **changes) if changes else con)
        return out

    def lengths(self, con: ContactKinematics, context: PartContext) -> dict[str, Value]:
        """σ of the contact ``con`` in each direction it relaxes in, m (symbols of the graph)."""
        par = context.parameters
        out = {d: par[f"{DIRECTIONS[d][1]}_{con.axle + 1}"] for d in DIRECTIONS
               if self.lags(d, con.axle) and self._values(d)[con.axle] != CONTACT_RELAXATION}
        if len(out) == sum(self.lags(d, con.axle) for d in DIRECTIONS):
            return out
        positions = [par[f"position_{i + 1}"] for i in range(len(self.lateral))]
        length = par["relaxation_contact_length" if self.own_length else "contact_length"]
        low, high, front, rear = share_bounds(con.axle, positions, length)
        if not self.soil:
            geometric = share_relaxation_length(low, high, ca.if_else(con.peripheral >= 0, front, rear))
            return {d: out.get(d, geometric) for d in DIRECTIONS}
        # the soil's stiffness at the kinematic shear displacements (in a steady state the relaxed ones)
        u, v, r = context.state
        nodes, weights = terramechanics.gauss_legendre(RELAXATION_POINTS)
        soil = terramechanics.shear_relaxation_lengths(u - r * con.y - con.peripheral, v, r, con.peripheral, low, high,
                                                       front, rear, par["shear_deformation_modulus"], nodes, weights,
                                                       context.speed_scale)
        return {d: out.get(d, value) for d, value in zip(DIRECTIONS, soil)}

    def derivatives(self, contacts: list[ContactKinematics], states: ca.SX, context: PartContext) -> list[Value]:
        lagged, lengths = self._lagged(contacts), {}
        rates: list[Value] = []
        relaxed = {(d, id(con)): states[k] for k, (d, con) in enumerate(lagged)}
        for k, (d, con) in enumerate(lagged):
            if id(con) not in lengths:
                lengths[id(con)] = self.lengths(con, context)
                if self.saturation:  # the deflection bounded where the contact slides
                    par, axle = context.parameters, con.axle + 1
                    slips = (relaxed.get(("longitudinal", id(con)), con.s_x), relaxed.get(("lateral", id(con)), con.s_y))
                    inverses = (par[f"relaxation_saturation_x_{axle}"], par[f"relaxation_saturation_y_{axle}"])
                    lengths[id(con)] = {key: saturated_length(value, slips, inverses)
                                        for key, value in lengths[id(con)].items()}
            kinematic = con.s_y if d == "lateral" else con.s_x
            rates.append(transport_speed(con, d, context) / lengths[id(con)][d] * (kinematic - states[k]))
        return rates

    def steady_states(self, contacts: list[ContactKinematics], context: PartContext) -> list[Value]:
        return [con.s_y if d == "lateral" else con.s_x for d, con in self._lagged(contacts)]


#: Below this speed of its elements through it (m/s) a contact's force blends back to the one its
#: kinematic slip gives (:func:`seen_slip`): at standstill the relaxation model is an undamped spring
LOW_SPEED = 1.0


def seen_slip(relaxed: Value, kinematic: Value, speed: Value) -> Value:
    """The slip the force law sees: the relaxed one, blended toward the kinematic one below
    :data:`LOW_SPEED` — s' + w (s − s'), w = ½ (1 + cos(π V/V_low)) for V < V_low, else 0.

    Notes
    -----
    With s = v_s/|V_p| the relaxed slip is a spring (the deflection σ s', stiffness C/σ) in series
    with the sliding, whose resistance C/|V_p| grows without bound as |V_p| → 0: at walking speed
    and below the model is an undamped spring, and a vehicle braked to a standstill of its tracks
    rocks on it, a driver holding 0.3 m/s hunts between 0 and 0.8 m/s. Pacejka's remedy for the
    single-point contact at low speed (*Tyre and Vehicle Dynamics*, the transient model's damping below
    V_low that vanishes smoothly above it): here the force law sees the kinematic slip at
    standstill, the relaxed one from V_low (1 m/s) on, with the cosine between; w and its
    derivative vanish at V_low, so every linearisation above it is the relaxation model's.
    """
    ratio = speed / LOW_SPEED
    weight = ca.if_else(ratio < 1.0, 0.5 * (1.0 + ca.cos(math.pi * ca.fmin(ratio, 1.0))), 0.0)
    return relaxed + weight * (kinematic - relaxed)


def saturated_length(length: Value, slips: tuple[Value, Value], inverses: tuple[Value, Value]) -> Value:
    """σ/(1 + q), q = |(s_x'/s_sat,x, s_y'/s_sat,y)|: the relaxation length at the relaxed slips.

    Parameters
    ----------
    length : float or symbol
        σ at small slip, m.
    slips : (s_x', s_y')
        The relaxed slips (the kinematic one in a direction that does not relax).
    inverses : (1/s_sat,x, 1/s_sat,y)
        The law's small-slip stiffness over its limit (0: a law without a limit, the linear one).

    Notes
    -----
    Where the contact slides its deflection stops growing (the brush model's sliding zone): with
    σ/(1 + q) the stored deflection σ s'/(1 + q) never exceeds σ s_sat, the deflection at which
    the law's initial stiffness would reach its limit, while at small slip σ is the file's (or
    the contact geometry's) — the relaxation length decreasing with the slip as the tangent
    stiffness does (Pacejka, *Tyre and Vehicle Dynamics*, §7.2). Without it a contact whose
    elements stop passing through it (a track braked to a standstill) kept its deflection, and the
    force with it, for as long as it stood: the hull sprang back. q is smoothed at 0
    (√(q² + η²) − η, η = 1e-6) so that straight running keeps an exact Jacobian.
    """
    q = (slips[0] * inverses[0]) ** 2 + (slips[1] * inverses[1]) ** 2
    return length / (1.0 + ca.sqrt(q + 1e-12) - 1e-6)


def transport_speed(con: ContactKinematics, direction: str, context: PartContext) -> Value:
    """The speed at which the contact's deflection renews, m/s: |V_p|_ε, at which its elements pass
    through the contact (a track's laying speed, a wheel's rolling speed) — with the slip s = v_s/|V_p|_ε
    (the sliding slips) σ ṡ' = v_s − |V_p|_ε s': the deflection grows with the sliding velocity and
    decays as the elements leave, so a track spinning on the spot builds its shear — and |u_w|_ε for
    the thesis's lateral slip tan α, whose reference speed it is."""
    if context.slip != "sliding" and direction == "lateral":
        return smooth_abs(con.u_w, context.speed_scale)
    return smooth_abs(con.peripheral, context.speed_scale)


def relaxation_part(vehicle: Vehicle) -> tuple[Relaxation, ...]:
    """The relaxation part a vehicle file switches on (``axles.relaxation_length``,
    ``axles.longitudinal_relaxation_length``), or none."""
    if not vehicle.axles.lags:
        return ()
    n = vehicle.axle_count

    def per_axle(value: PerAxle | str | None) -> tuple[float | str, ...]:
        if value is None:
            return (0.0,) * n
        if isinstance(value, str):  # "contact"
            return (value,) * n
        return value if isinstance(value, tuple) else (value,) * n

    law = vehicle.ground.law
    saturation = []
    for axle in range(n):
        par = law_parameters(vehicle, axle)
        stiffness, limit = LAWS[law].stiffness(par), LAWS[law].limit(par)
        saturation.append(tuple(0.0 if math.isinf(limit) else float(k) / limit for k in stiffness))
    return (Relaxation(per_axle(vehicle.axles.relaxation_length),
                       per_axle(vehicle.axles.longitudinal_relaxation_length),
                       contact_length=vehicle.axles.contact_length, own_length=not LAW_SCHEMAS[law].geometry,
                       soil=law == "bekker_janosi", saturation=tuple(saturation)),)


__all__ = ["DIRECTIONS", "LOW_SPEED", "RELAXATION_POINTS", "Relaxation", "relaxation_part", "saturated_length",
           "seen_slip", "transport_speed"]
