"""The sprung mass in roll as a part of the model: roll angle and rate, the load transfer of each
axle, wheel lift-off and rollover (a vehicle file's ``[suspension]``,
:class:`handling.vehicle.suspension.Suspension`).

:class:`RollPart` is switched on by the vehicle file (:func:`handling.model.powertrain.vehicle_parts`).
It declares its states (``roll_angle``, ``roll_rate``), its parameters, what it does to the
contacts (each axle's suspension moment and transfer arm, which
:class:`~handling.model.contacts.ContactLoads` turns into the axle's load transfer, held at the
axle's load when its inner wheel lifts; roll steer), its outputs (roll gradient, load transfer
ratios, the static rollover threshold and stability factor) and its margin (``rollover``), which
replaces the rigid model's ``lift_off``: one wheel in the air is carried and reported, the
vehicle refused only when every wheel of the inner side has lifted. docs/design.md §15 gives
the equations.

Notes
-----
The sprung mass m_s = m − Σ m_u,i rolls by φ (ISO 8855: + right side down, so + in a left turn)
about the roll axis, h' below its centre of gravity (Gillespie, *Fundamentals of Vehicle
Dynamics*, ch. 7 on suspensions, ch. 9 on rollover; Segel's yaw-roll model):

.. math::
    (I_{xs} + m_s h'^2)\\ddot\\varphi = m_s h'(a_s + g_n\\varphi) - \\sum_i M_i,\\qquad
    t\\,\\Delta F_i = M_i + G_i a_s,

a_s = a_y + g cos θ sin θ_c the lateral specific force, g_n = g cos θ cos θ_c, M_i = K_φ,i φ + C_φ,i φ̇
the suspension's moment (K_φ,i = ½ k_i t² + K_arb,i, C_φ,i = ½ c_i t²) while the axle's wheels are
on the ground, G_i = m_s,i h_rc,i + m_u,i h_u (the axle's static share of the sprung mass at its roll
centre, its unsprung mass at the wheel centres h_u = the rolling radius). |ΔF_i| ≤ W_i: an axle
whose inner wheel has lifted carries its whole load on the outer wheel, and M_i = t ΔF_i − G_i a_s.
An Ackermann vehicle's wheels steer by ε_i φ (roll steer), a wheeled vehicle's lean by γ_i = κ_i φ
(roll camber) and their tyres push with −C_γ F_z γ (camber thrust, through the force law:
:func:`~handling.model.physics.camber_slip`; not on soft ground, whose wheel laws have no camber).
Limits: small roll angles (sin φ ≈ φ), the body's roll acceleration does not react on the lateral
motion (Segel's m_s h' φ̈ in the lateral balance), the roll axis is the sprung mass's (h' from the
mass-weighted roll-centre heights), the wheels' own stiffness is rigid.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca

from ..typing import Value
from ..vehicle import Vehicle
from ..vehicle.suspension import Suspension
from . import physics
from .contacts import ContactKinematics
from .declarations import Margin, Reason, Variable
from .force_laws import LAWS
from .parts import ModelPart, PartContext

ROLLOVER = Reason("rollover", "the lateral force (the turn's, and the cross slope's share of gravity) reaches the "
                  "static rollover threshold: every wheel of one side (inside the turn, or uphill) would lift off "
                  "(the vehicle's [suspension] roll model)", "rollover")


def _wheel_loads(context: PartContext, longitudinal_acceleration: Value) -> list[Value]:
    """The wheel loads before the lateral transfer that the assembly gives a part (PartContext.wheel_loads)."""
    if context.wheel_loads is None:
        raise TypeError("the roll model needs the wheel loads of the model's assembly (PartContext.wheel_loads)")
    return context.wheel_loads(longitudinal_acceleration)


@dataclass(frozen=True)
class RollPart(ModelPart):
    """The sprung mass in roll on the suspensions of ``suspension`` (one value per axle)."""

    suspension: Suspension
    axle_count: int
    steers_wheels: bool
    tyres: bool

    def states(self, contact_names: tuple[str, ...]) -> tuple[Variable, ...]:
        return (Variable("roll_angle", "rad", "the sprung mass's roll angle, + right side down"),
                Variable("roll_rate", "rad/s", "its rate"))

    def parameters(self) -> tuple[tuple[Variable, float], ...]:
        s = self.suspension
        entries = [(Variable("roll_inertia", "kg m^2", "I_xs of the sprung mass"), s.roll_inertia)]
        for key, unit in (("unsprung_mass", "kg"), ("roll_centre_height", "m"), ("anti_roll_stiffness", "N m/rad"),
                          ("damping", "N s/m"), ("roll_steer", "rad/rad"), ("roll_camber", "rad/rad"),
                          ("camber_stiffness", "1/rad")):
            name = "suspension_damping" if key == "damping" else key
            entries += [(Variable(f"{name}_{i + 1}", unit, key.replace("_", " ")), value)
                        for i, value in enumerate(getattr(s, key))]
        return tuple(entries)

    # ------------------------------------------------------------------ the roll model's quantities
    def _axles(self, context: PartContext) -> dict[str, Any]:
        """The roll model's per-axle and sprung-mass quantities (symbols of ``p``)."""
        par, n = context.parameters, self.axle_count
        t, g, mass = par["track_width"], par["gravity"], par["mass"]
        springs = [par[f"suspension_stiffness_{i + 1}"] for i in range(n)]
        positions = [par[f"position_{i + 1}"] for i in range(n)]
        unsprung = [par[f"unsprung_mass_{i + 1}"] for i in range(n)]
        centre = par["rolling_radius"]
        # each axle's static share of the mass (the springs' static loads on level ground), less its unsprung mass
        share = [2.0 * load / g for load in physics.heave_pitch_loads(mass * g, 0.0, positions, springs)]
        sprung_share = [m_i - m_u for m_i, m_u in zip(share, unsprung)]
        sprung = mass - sum(unsprung)
        sprung_height = (mass * par["cg_height"] - sum(unsprung) * centre) / sprung
        axis = sum(m_s * par[f"roll_centre_height_{i + 1}"] for i, m_s in enumerate(sprung_share)) / sprung
        arm = sprung_height - axis
        normal_gravity = g * ca.cos(par["grade"]) * ca.cos(par["cross_slope"])
        return {
            "stiffness": [physics.roll_stiffness(k, par[f"anti_roll_stiffness_{i + 1}"], t)
                          for i, k in enumerate(springs)],
            "damping": [physics.roll_stiffness(par[f"suspension_damping_{i + 1}"], 0.0, t) for i in range(n)],
            "arms": [m_s * par[f"roll_centre_height_{i + 1}"] + m_u * centre
                     for i, (m_s, m_u) in enumerate(zip(sprung_share, unsprung))],
            "rolling": sprung * arm, "toppling": sprung * normal_gravity * arm,
            "inertia": par["roll_inertia"] + sprung * arm * arm,
            "mass_height": mass * par["cg_height"], "track": t,
        }

    def _specific_force(self, lateral_acceleration: Value, context: PartContext) -> Value:
        par = context.parameters
        return physics.lateral_specific_force(lateral_acceleration, par["gravity"], par["grade"], par["cross_slope"])

    # ------------------------------------------------------------------ the part's hooks
    def contacts(self, contacts: list[ContactKinematics], states: ca.SX,
                 context: PartContext) -> list[ContactKinematics]:
        axles = self._axles(context)
        angle, rate = states[0], states[1]
        out = []
        for con in contacts:
            i = con.axle
            moment = axles["stiffness"][i] * angle + axles["damping"][i] * rate
            if self.steers_wheels:  # roll steer: the axle's wheels turn with the body's roll
                con = con.steered(con.angle + context.parameters[f"roll_steer_{i + 1}"] * angle, context)
            if self.tyres:  # roll camber: the wheels lean with the body, and their tyres give camber thrust
                con = con.with_camber(context.parameters[f"roll_camber_{i + 1}"] * angle,
                                      context.parameters[f"camber_stiffness_{i + 1}"])
            out.append(con.with_suspension(moment, axles["arms"][i]))
        return out

    def steady_states(self, contacts: list[ContactKinematics], context: PartContext) -> list[Value]:
        u, v, r = context.state
        axles = self._axles(context)
        wheel = _wheel_loads(context, -v * r)
        capacities = [load * axles["track"] for load in wheel]
        angle = physics.steady_roll_angle(self._specific_force(u * r, context), capacities, axles["stiffness"],
                                          axles["arms"], axles["rolling"], axles["toppling"], self.axle_count + 1)
        return [angle, 0.0 * angle]

    def dynamics(self, contacts: list[ContactKinematics], values: dict[str, Value], states: ca.SX,
                 context: PartContext) -> list[Value]:
        axles = self._axles(context)
        specific = self._specific_force(values["lateral_acceleration"], context)
        t = axles["track"]
        moments = [0.5 * t * (values[f"Fz_{i + 1}R"] - values[f"Fz_{i + 1}L"]) - axles["arms"][i] * specific
                   for i in range(self.axle_count)]
        roll_acceleration = (axles["rolling"] * specific + axles["toppling"] * states[0] - sum(moments)) \
            / axles["inertia"]
        return [states[1], roll_acceleration]

    def outputs(self, values: dict[str, Value], states: ca.SX, context: PartContext) -> list[tuple[Variable, Value]]:
        axles, par, n = self._axles(context), context.parameters, self.axle_count
        g = par["gravity"]
        left = [values[f"Fz_{i + 1}L"] for i in range(n)]
        right = [values[f"Fz_{i + 1}R"] for i in range(n)]
        total = sum(left) + sum(right)
        wheel = _wheel_loads(context, values["longitudinal_acceleration"])
        threshold = physics.rollover_threshold([load * axles["track"] for load in wheel], axles["stiffness"],
                                               axles["arms"], axles["rolling"], axles["toppling"],
                                               axles["mass_height"])
        specific = self._specific_force(values["lateral_acceleration"], context)
        side = ca.if_else(specific >= 0.0, 1.0, -1.0)
        slope = g * ca.cos(par["grade"]) * ca.sin(par["cross_slope"])
        out = [(Variable("roll_gradient", "rad s^2/m", "dφ/da_y with every wheel on the ground"),
                axles["rolling"] / (sum(axles["stiffness"]) - axles["toppling"])),
               (Variable("load_transfer_ratio", "-", "(ΣF_z,R − ΣF_z,L)/ΣF_z"),
                (sum(right) - sum(left)) / ca.fmax(total, 1e-9))]
        out += [(Variable(f"load_transfer_ratio_{i + 1}", "-", f"axle {i + 1}'s (F_z,R − F_z,L)/(F_z,R + F_z,L)"),
                 (right[i] - left[i]) / ca.fmax(right[i] + left[i], 1e-9)) for i in range(n)]
        out += [(Variable("rollover_threshold", "g", "the lateral acceleration of rollover toward the turn's outside"),
                 (threshold - side * slope) / g),
                (Variable("static_stability_factor", "-", "t/(2 h), the rigid vehicle's rollover threshold in g"),
                 axles["track"] / (2.0 * par["cg_height"])),
                (Variable("rollover_margin", "-", "(a_s,rollover − |a_s|)/g, ≥ 0 short of rollover"),
                 (threshold - ca.fabs(specific)) / g)]
        return out

    def margins(self, contact_names: tuple[str, ...]) -> tuple[Margin, ...]:
        # the steady state's lateral force and wheel loads follow from u, v, r: valid at any first guess
        return (Margin("rollover", None, "rollover_margin", kinematic=True),)

    def reasons(self) -> tuple[Reason, ...]:
        return (ROLLOVER,)

    def replaced_margins(self) -> tuple[str, ...]:
        return ("lift_off",)


def roll_part(vehicle: Vehicle) -> tuple[RollPart, ...]:
    """The roll part a vehicle file switches on (its ``[suspension]``), or none."""
    if vehicle.suspension is None:
        return ()
    return (RollPart(vehicle.suspension, vehicle.axle_count, vehicle.steering_kind.steers_wheels,
                     vehicle.contact == "tyre" and not LAWS[vehicle.ground.law].geometry),)


__all__ = ["ROLLOVER", "RollPart", "roll_part"]
