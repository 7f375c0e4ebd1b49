"""The contacts of the model: where each wheel or track share is, how it moves, what it carries.

A vehicle of n axles has 2n contacts (``1L``, ``1R``, …, front first, left first). For each,
:func:`contact_kinematics` gives a :class:`ContactKinematics` — its position, wheel angle,
peripheral speed, velocity in the wheel frame and slips, all independent of the loads — and
:class:`ContactLoads` turns accelerations into every contact's :class:`ContactForces`: the
normal load (heave, pitch and roll transfer on the springs), the shear forces of the force law
(or of the soft-ground laws), the motion resistance, in the wheel and the body frame. Records,
not dictionaries of names: a misspelt field is an error where it is written.

Every relation is one of :mod:`handling.model.physics`, written with CasADi operations, so the
records hold symbols in the graph and numbers alike.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any, Protocol

import casadi as ca

from ..typing import Value
from ..vehicle import Vehicle
from . import physics
from .declarations import Variable
from .force_laws import LAWS
from .soft_ground import Shares, soft_ground_forces


class Motion(Protocol):
    """What :meth:`ContactKinematics.steered` reads of the hull's motion: a part's context
    (:class:`~handling.model.parts.PartContext`)."""

    @property
    def state(self) -> tuple[Value, Value, Value]: ...
    @property
    def slip(self) -> str: ...
    @property
    def speed_scale(self) -> float: ...


class Settings(Protocol):
    """What :class:`ContactLoads` reads of the model's options (:class:`~handling.model.options.ModelOptions`)."""

    @property
    def speed_scale(self) -> float: ...
    @property
    def slip_scale(self) -> float: ...
    @property
    def terrain_points(self) -> int: ...


@dataclass(frozen=True)
class ContactKinematics:
    """One contact's place and motion (symbols of the graph).

    Attributes
    ----------
    axle : int
        0-based axle index, front first.
    side : float
        +1 left, −1 right.
    x, y : Value
        Position from the centre of gravity, m (x forward, y left).
    angle : Value
        Wheel angle δ, rad (0 where not steered).
    peripheral : Value
        Peripheral speed V_p, m/s.
    u_w, v_w : Value
        Contact point velocity in the wheel frame, m/s.
    s_x, s_y : Value
        Longitudinal and lateral slip.
    u_slip : Value
        The rolling speed the slips refer to (wheel frame with sliding slips, body frame with
        the thesis's), m/s — the open differentials' kinematic split.
    slip_angle : Value
        α, rad.
    suspension_moment : Value or None
        The roll moment the axle's suspension puts on the sprung mass before any wheel lifts,
        K_φ,i φ + C_φ,i φ̇, N m (the roll part's, :mod:`handling.model.roll`; None: the rigid
        load transfer of the thesis).
    transfer_arm : Value or None
        G_i, the axle's load-transfer moment per unit lateral specific force that does not roll the
        body (its share of the sprung mass at the roll centre, its unsprung mass at the wheel
        centres), kg m (with ``suspension_moment``).
    inclination, camber_stiffness : Value or None
        The wheel's inclination to the ground, rad (+ leaning to the right: about the x axis, like
        the body's roll), and its tyre's camber thrust per unit load and inclination, 1/rad (the
        roll part's roll camber; None: upright).
    lateral_velocity : Value or None
        The lateral velocity at the contact's centre that the laws along a track's contact see
        (soft ground), m/s: the relaxed one of :mod:`handling.model.relaxation` (None: the
        kinematic v + r x).
    longitudinal_sliding : Value or None
        The longitudinal sliding speed u_w − V_p that the laws along a track's contact see (soft
        ground), m/s: the relaxed one of :mod:`handling.model.relaxation` (None: the kinematic).
    """

    axle: int
    side: float
    x: Value
    y: Value
    angle: Value
    peripheral: Value
    u_w: Value
    v_w: Value
    s_x: Value
    s_y: Value
    u_slip: Value
    slip_angle: Value
    suspension_moment: Value | None = None
    transfer_arm: Value | None = None
    inclination: Value | None = None
    camber_stiffness: Value | None = None
    lateral_velocity: Value | None = None
    longitudinal_sliding: Value | None = None

    def steered(self, angle: Value, context: Motion) -> "ContactKinematics":
        """The contact with its wheel turned to ``angle`` (the velocities in the wheel frame, the
        slips and the slip angle recomputed; ``context``: the part context's state and slip)."""
        u, v, r = context.state
        u_c, v_c = physics.contact_point_velocity(u, v, r, self.x, self.y)
        u_w, v_w = physics.to_wheel_frame(u_c, v_c, angle)
        if context.slip == "sliding":
            s_x, s_y = physics.sliding_slip(u_w, v_w, self.peripheral, context.speed_scale)
        else:
            s_x, s_y = physics.thesis_slip(u_c, v_c, angle, self.peripheral)
        return replace(self, angle=angle, u_w=u_w, v_w=v_w, s_x=s_x, s_y=s_y,
                       u_slip=u_w if context.slip == "sliding" else u_c,
                       slip_angle=physics.slip_angle(u_w, v_w, context.speed_scale))

    def with_suspension(self, moment: Value, arm: Value) -> "ContactKinematics":
        """The contact on an axle whose suspension puts ``moment`` on the rolling sprung mass, with
        the transfer arm ``arm`` (:mod:`handling.model.roll`)."""
        return replace(self, suspension_moment=moment, transfer_arm=arm)

    def with_camber(self, inclination: Value, stiffness: Value) -> "ContactKinematics":
        """The contact of a wheel leaning by ``inclination`` whose tyre gives ``stiffness`` of camber
        thrust per unit load and inclination (:mod:`handling.model.roll`)."""
        return replace(self, inclination=inclination, camber_stiffness=stiffness)

    def substituted(self, symbols: ca.SX, values: ca.SX) -> "ContactKinematics":
        """The record with ``symbols`` replaced by ``values`` wherever they enter (the open
        differentials' solved speed differences: the speed and the slips, and what a part of the
        model makes depend on them)."""
        keys = [f.name for f in fields(self) if isinstance(getattr(self, f.name), ca.SX)
                and ca.depends_on(getattr(self, f.name), symbols)]
        if not keys:
            return self
        changed: dict[str, Any] = dict(zip(keys, ca.substitute([getattr(self, key) for key in keys], [symbols],
                                                               [values])))
        return replace(self, **changed)


@dataclass(frozen=True)
class ContactForces:
    """One contact's load and forces.

    Attributes
    ----------
    load, linear_load : Value
        Normal load F_z, N, and before the clamp at zero (negative past lift-off).
    f_x, f_y : Value
        Shear forces in the wheel frame, N.
    f_roll : Value
        Motion resistance along the rolling direction, N (negative: opposing).
    resistance : Value
        Its magnitude, N (≥ 0).
    f_xb, f_yb : Value
        f_x + f_roll and f_y in the body frame, N.
    m_z : Value
        Yaw moment about the contact point, N m (a track share's; 0 for a wheel).
    sinkage : Value or None
        m, on soft ground only.
    """

    load: Value
    linear_load: Value
    f_x: Value
    f_y: Value
    f_roll: Value
    resistance: Value
    f_xb: Value
    f_yb: Value
    m_z: Value
    sinkage: Value | None


#: the fields of :class:`ContactForces`, in order
FORCE_FIELDS = tuple(f.name for f in fields(ContactForces))

#: every contact's outputs, named ``<name>_<contact>`` (``Fz_1L``), in the order of ``y``
#: (docs/design.md §4); ``sinkage`` on soft ground only
OUTPUTS = (
    Variable("Fz", "N", "normal load"),
    Variable("Fx", "N", "longitudinal shear force, wheel frame"),
    Variable("Fy", "N", "lateral shear force, wheel frame"),
    Variable("sx", "-", "longitudinal slip"),
    Variable("sy", "-", "lateral slip"),
    Variable("alpha", "rad", "slip angle"),
    Variable("Vp", "m/s", "peripheral speed"),
    Variable("delta", "rad", "wheel angle"),
    Variable("sinkage", "m", "sinkage (soft ground)"),
)


def output_values(con: ContactKinematics, fc: ContactForces) -> tuple[Value | None, ...]:
    """The values of :data:`OUTPUTS` for one contact, in order (None where it has none)."""
    return (fc.load, fc.f_x, fc.f_y, con.s_x, con.s_y, con.slip_angle, con.peripheral, con.angle, fc.sinkage)


def contact_kinematics(positions: Sequence[Value], track: Value, angles: Sequence[Value], peripheral: Sequence[Value],
                       u: Value, v: Value, r: Value, slip: str, speed_scale: float) -> list[ContactKinematics]:
    """The :class:`ContactKinematics` of the 2n contacts (front first, left first).

    Notes
    -----
    Contact point velocity u − r y, v + r x (thesis 3.6–3.7), turned into the wheel frame by δ;
    slips by the ``slip`` definition (``"sliding"``: docs/decisions.md D1, or the thesis's 3.8–3.11)
    and the slip angle α = atan2(v_w, |u_w|) smoothed by ε.
    """
    contacts = []
    for i, position in enumerate(positions):
        for j, side in enumerate((1.0, -1.0)):
            c = 2 * i + j
            y_side = 0.5 * side * track
            u_c, v_c = physics.contact_point_velocity(u, v, r, position, y_side)
            u_w, v_w = physics.to_wheel_frame(u_c, v_c, angles[c])
            if slip == "sliding":
                s_x, s_y = physics.sliding_slip(u_w, v_w, peripheral[c], speed_scale)
            else:
                s_x, s_y = physics.thesis_slip(u_c, v_c, angles[c], peripheral[c])
            contacts.append(ContactKinematics(
                axle=i, side=side, x=position, y=y_side, angle=angles[c], peripheral=peripheral[c], u_w=u_w, v_w=v_w,
                s_x=s_x, s_y=s_y, u_slip=u_w if slip == "sliding" else u_c,
                slip_angle=physics.slip_angle(u_w, v_w, speed_scale)))
    return contacts


class ContactLoads:
    """The contacts' loads and forces for given accelerations, and the sums over them.

    Parameters
    ----------
    vehicle : Vehicle
        For the force law and the contact kind.
    contacts : list of ContactKinematics
    par : dict
        The model's parameter symbols by name.
    state : tuple
        (u, v, r) symbols.
    options : ModelOptions
    drag, grade_force : Value
        The aerodynamic drag and the grade's force along the body, N.
    speed_smooth : Value
        The smoothed speed |V| ≈ √(V² + ε²), m/s (the graph's one node of it).
    """

    def __init__(self, vehicle: Vehicle, contacts: list[ContactKinematics], par: dict[str, Value],
                 state: tuple[Value, Value, Value], options: Settings, drag: Value, speed_smooth: Value) -> None:
        self.vehicle, self.contacts, self.par, self.options = vehicle, contacts, par, options
        self.u, self.v, self.r = state
        self.drag = drag
        self.grade_force, self.slope_force = physics.gravity_along_body(par["mass"], par["gravity"], par["grade"],
                                                                         par["cross_slope"])
        n = vehicle.axle_count
        self.positions = [par[f"position_{i + 1}"] for i in range(n)]
        self.springs = [par[f"suspension_stiffness_{i + 1}"] for i in range(n)]
        self.law = LAWS[vehicle.ground.law]
        self.axle_law = [dict({name: par[name] for name in self.law.scalar}, slip_scale=options.slip_scale,
                              **{name: par[f"{name}_{i + 1}"] for name in self.law.per_axle}) for i in range(n)]
        self.speed_smooth = speed_smooth

    def loads(self, accel: ca.SX | ca.DM,
              contacts: list[ContactKinematics] | None = None) -> tuple[list[Value], list[Value]]:
        """The normal loads at the accelerations (a_x, a_y), clamped at zero, and before the clamp
        (with the kinematics ``contacts``, default the model's).

        Notes
        -----
        Heave and pitch on the springs (docs/decisions.md D2; thesis 3.25–3.33), then the lateral
        transfer of each axle at the lateral specific force a_y + g cos θ sin θ_c: rigid, m a_s h/t
        shared by the spring rates (3.34–3.36), or — where the contacts carry a suspension moment
        (:mod:`handling.model.roll`) — that of the roll model, held at the axle's load when its
        inner wheel lifts (:func:`~handling.model.physics.axle_load_transfer`).
        """
        contacts = self.contacts if contacts is None else contacts
        par = self.par
        wheel = wheel_loads(par, self.positions, self.springs, accel[0], self.drag)
        specific = physics.lateral_specific_force(accel[1], par["gravity"], par["grade"], par["cross_slope"])
        if contacts[0].suspension_moment is None:
            transfer = physics.lateral_load_transfer(par["mass"], par["cg_height"], specific, par["track_width"],
                                                     self.springs)
            linear = [wheel[con.axle] - con.side * transfer[con.axle] for con in contacts]
            clamped: list[Value] = [ca.fmax(load, 0.0) for load in linear]
            return clamped, linear
        loads: list[Value] = []
        linear = []
        for con in contacts:
            moment, arm = con.suspension_moment, con.transfer_arm
            if moment is None or arm is None:
                raise TypeError("a contact on a rolling suspension has its moment and its transfer arm "
                                "(ContactKinematics.with_suspension)")
            held, free = physics.axle_load_transfer(moment, arm, specific, par["track_width"], wheel[con.axle])
            loads.append(ca.fmax(wheel[con.axle] - con.side * held, 0.0))
            linear.append(wheel[con.axle] - con.side * free)
        return loads, linear

    def forces(self, accel: ca.SX | ca.DM, contacts: list[ContactKinematics] | None = None,
               shares: Shares | None = None) -> list[ContactForces]:
        """Every contact's :class:`ContactForces` at the accelerations ``accel`` (with the
        kinematics ``contacts``, default the model's); with ``shares``, the tracks' shares kept
        there (:class:`~handling.model.soft_ground.Shares`)."""
        contacts = self.contacts if contacts is None else contacts
        par, opts, law = self.par, self.options, self.law
        eps = opts.speed_scale
        loads, linear_loads = self.loads(accel, contacts)
        if law.geometry:  # along the track, or in the rut (handling.model.soft_ground)
            soft = soft_ground_forces(self.vehicle.ground.law, self.vehicle.contact, contacts, loads, self.u, self.v,
                                      self.r, par, self.positions, eps, opts.slip_scale, opts.terrain_points,
                                      law.function, shares)
        result = []
        for k, (con, load, linear_load) in enumerate(zip(contacts, loads, linear_loads)):
            if law.geometry:
                ground = soft[k]
                f_x, f_y, f_roll, resistance, m_z, sinkage = (ground.f_x, ground.f_y, ground.f_roll,
                                                              ground.resistance, ground.m_z, ground.sinkage)
            else:
                s_y, alpha = con.s_y, con.slip_angle
                if con.inclination is not None and con.camber_stiffness is not None:  # camber thrust as the lateral slip that gives it
                    shift = physics.camber_slip(con.inclination, con.camber_stiffness,
                                                law.stiffness(self.axle_law[con.axle])[1])
                    s_y, alpha = s_y + shift, alpha + shift
                f_x, f_y = law.function(con.s_x, s_y, alpha, load, self.axle_law[con.axle])
                f_roll = physics.rolling_resistance(load, con.u_w, self.speed_smooth, par["rolling_resistance"],
                                                    par["rolling_resistance_speed"], eps)
                resistance = load * (par["rolling_resistance"] + par["rolling_resistance_speed"] * self.speed_smooth)
                m_z, sinkage = 0.0, None
            f_xb, f_yb = physics.to_body_frame(f_x + f_roll, f_y, con.angle)
            result.append(ContactForces(load=load, linear_load=linear_load, f_x=f_x, f_y=f_y, f_roll=f_roll,
                                        resistance=resistance, f_xb=f_xb, f_yb=f_yb, m_z=m_z, sinkage=sinkage))
        return result

    def loop_residual(self, forces: Sequence[ContactForces], accel: ca.SX | ca.DM) -> ca.SX:
        """m a − ΣF for the accelerations ``accel`` and the contact forces evaluated there
        (thesis 3.1–3.2 with the drag, the grade and the cross slope)."""
        mass = self.par["mass"]
        sum_x = sum(fc.f_xb for fc in forces) + self.drag + self.grade_force
        sum_y = sum(fc.f_yb for fc in forces) + self.slope_force
        return ca.vertcat(mass * accel[0] - sum_x, mass * accel[1] - sum_y)

    def yaw_moment(self, forces: Sequence[ContactForces]) -> Value:
        """M_z of the contact forces about the centre of gravity (thesis 3.3)."""
        return sum(con.x * fc.f_yb - con.y * fc.f_xb + fc.m_z for con, fc in zip(self.contacts, forces))


def wheel_loads(par: Mapping[str, Value], positions: Sequence[Value], springs: Sequence[Value],
                longitudinal_acceleration: Value, drag: Value) -> list[Value]:
    """The load on each wheel of every axle before the lateral transfer (the side average), N:
    heave and pitch on the springs at the longitudinal acceleration, with the drag, the grade and
    the cross slope (:func:`~handling.model.physics.heave_pitch_loads`)."""
    mass, h, g, grade = par["mass"], par["cg_height"], par["gravity"], par["grade"]
    moment = physics.pitch_moment(mass, h, longitudinal_acceleration, drag, g, grade)
    return physics.heave_pitch_loads(physics.normal_weight(mass, g, grade, par["cross_slope"]), moment, positions,
                                     springs)


def lift_off_margins(linear_loads: Iterable[Value], weight: Value,
                     contact_names: Iterable[str]) -> list[tuple[str, str | None, Value]]:
    """``[("lift_off", contact, F_z/(m g)), ...]``: every contact's normal load per unit weight
    before the clamp at zero (linear load transfer, negative past lift-off), ≥ 0 while it is on
    the ground (symbols or numbers)."""
    return [("lift_off", contact, load / weight) for contact, load in zip(contact_names, linear_loads)]


__all__ = ["FORCE_FIELDS", "OUTPUTS", "ContactForces", "ContactKinematics", "ContactLoads", "contact_kinematics", "lift_off_margins", "wheel_loads",
           "output_values"]
