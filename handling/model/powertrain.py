"""The powertrain as a part of the model: what a state asks of the engine and of the steering
drive, and the limits they set (a vehicle file's ``[powertrain]``,
:class:`handling.vehicle.powertrain.Powertrain`).

Two parts switched on by the vehicle file (:func:`vehicle_parts`): :class:`PowertrainPart`
(engine power, the top peripheral speed, the steering drive; its states are the drive's
peripheral speeds, which follow the commanded ones as far as the engine allows) and
:class:`SteeringLock` (an Ackermann vehicle's steering lock, no states). Each declares its parameters, outputs, validity margins and reason codes
(:mod:`handling.model.parts`), so every door — the single trim, the batch, the sweeps, the
limits, the stability analysis and the design problem — refuses a state the powertrain cannot
hold with the reason it gives, through the one acceptance rule.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import casadi as ca

from ..typing import Value
from ..vehicle import Vehicle
from ..vehicle.powertrain import Powertrain
from .contacts import ContactKinematics
from .declarations import Margin, Reason, Variable
from .parts import ModelPart, PartContext
from .relaxation import relaxation_part
from .roll import roll_part

ENGINE_POWER = Reason("engine_power", "the state needs more power than the engine gives (the powertrain's "
                      "max_power, through its transmission efficiency)", "beyond engine power")
SPROCKET_SPEED = Reason("sprocket_speed", "a track or a wheel would run faster than the drive's top peripheral "
                        "speed (the powertrain's max_peripheral_speed)", "beyond top drive speed")
STEERING_DRIVE = Reason("steering_drive", "the steering drive would have to carry more power than it is rated for "
                        "(the powertrain's max_steering_power)", "beyond steering drive")
STEER_LOCK = Reason("steer_lock", "a steered wheel would have to turn beyond the steering lock (the vehicle's "
                    "axles.max_steer_angle)", "beyond steering lock")


def _sides(contact_names: Iterable[str]) -> tuple[list[str], list[str]]:
    """The left and the right side's contacts (``1L``, ``2L``, ...; ``1R``, ...)."""
    return ([c for c in contact_names if c.endswith("L")], [c for c in contact_names if c.endswith("R")])


def side_powers(force_left: Value, speed_left: Value, force_right: Value, speed_right: Value) -> tuple[Value, Value]:
    """The power of the main drive and of the steering path of a skid steerer.

    Parameters
    ----------
    force_left, force_right
        Each side's total shear force ΣF_x, N.
    speed_left, speed_right
        Each side's peripheral speed, m/s.

    Returns
    -------
    main, steering
        P_main = (F_L + F_R)(V_L + V_R)/2 and P_steer = (F_R − F_L)(V_R − V_L)/2, W; their sum is
        the sides' power F_L V_L + F_R V_R.

    Notes
    -----
    A double-differential or hydrostatic steering transmission drives the mean speed through the
    main path and the speed difference through the steering path (Wong, *Theory of Ground
    Vehicles*, ch. 7, regenerative steering): the main path carries the sum of the forces at the
    mean speed, the steering path the difference of the forces at the half speed difference.
    """
    main = 0.5 * (force_left + force_right) * (speed_left + speed_right)
    steering = 0.5 * (force_right - force_left) * (speed_right - speed_left)
    return main, steering


def engine_power(power_left: Value, power_right: Value, main: Value | None, steering: Value | None, drive: str | None,
                 par: Mapping[str, Any]) -> tuple[Value, Value | None]:
    """(engine power, steering-drive power), W, of a state with the sides' powers given.

    Notes
    -----
    With the transmission efficiency η_t and, for a regenerative steering drive, the steering
    path's η_s:

    - no steering drive (Ackermann, every wheel driven from one shaft): P_e = max(P_L + P_R, 0)/η_t;
    - ``regenerative``: P_e = (max(P_main, 0) + |P_steer|/η_s)/η_t, the steering drive carrying
      |P_steer| (the slower side's power goes to the faster one through it);
    - ``braked`` (clutch and brake): P_e = (max(P_L, 0) + max(P_R, 0))/η_t, the brake of a side
      that runs against its ground force dissipating max(−P_L, 0) + max(−P_R, 0).

    A state that needs no power (downhill) asks nothing of the engine; its braking is not
    modelled as the engine's.
    """
    efficiency = par["transmission_efficiency"]
    if drive is None:
        return ca.fmax(power_left + power_right, 0) / efficiency, None
    if drive == "regenerative":
        if main is None or steering is None:
            raise TypeError("a regenerative drive's power is that of its main and its steering path")
        carried = ca.fabs(steering)
        return (ca.fmax(main, 0) + carried / par["steering_efficiency"]) / efficiency, carried
    dissipated = ca.fmax(-power_left, 0) + ca.fmax(-power_right, 0)
    return (ca.fmax(power_left, 0) + ca.fmax(power_right, 0)) / efficiency, dissipated


@dataclass(frozen=True)
class PowertrainPart(ModelPart):
    """The engine, the top peripheral speed and the steering drive of a vehicle file's
    ``[powertrain]`` (see the module docstring).

    Notes
    -----
    States: the drive's peripheral speeds V_s — each side's of a skid steerer, the wheel-speed
    input's of an Ackermann vehicle — which the steering kind maps to the contacts in place of the
    commanded ones. The governors ask the mean speed to follow the commanded one (clipped to the
    top peripheral speed) with the time constant τ, and a skid steerer's speed difference the
    commanded one with τ_s (its steering drive): rates a_s. With the driveline's equivalent mass
    m_d that is the drive force F_d,s = F_s + m_d a_s, F_s the ground's shear force on that side.
    The engine gives the fraction λ = 1/max(1, P_e(F_d)/P_max, P_steer(F_d)/P_steer,max) of it
    (:func:`engine_power` at the demanded forces), so m_d dV_s/dt = λ F_d,s − F_s: while the power
    allows, first-order lags; beyond it the drive slows as far as the power falls short. In a
    steady state V_s = V_cmd,s and F_d = F_s, so the trims are those of the model without the part.
    """

    powertrain: Powertrain

    @property
    def skid(self) -> bool:
        """Whether both inputs are side speeds (a steering drive), or one is the wheel speed."""
        return self.powertrain.steering_drive is not None

    def states(self, contact_names: tuple[str, ...]) -> tuple[Variable, ...]:
        if self.skid:
            return (Variable("peripheral_speed_left", "m/s", "the left side's drive peripheral speed"),
                    Variable("peripheral_speed_right", "m/s", "the right side's drive peripheral speed"))
        return (Variable("peripheral_speed", "m/s", "the drive's wheel peripheral speed"),)

    def inputs(self, inputs: ca.SX, states: ca.SX, context: PartContext) -> ca.SX:
        return ca.vertcat(states[0], states[1]) if self.skid else ca.vertcat(inputs[0], states[0])

    def steady_states(self, contacts: list[ContactKinematics], context: PartContext) -> list[Value]:
        u = context.inputs
        return [u[0], u[1]] if self.skid else [u[1]]

    def _rates(self, states: ca.SX, context: PartContext) -> list[Value]:
        """The governors' demanded rates of the drive's speeds."""
        par = context.parameters
        top = par["max_peripheral_speed"]
        commanded = [ca.fmin(ca.fmax(context.inputs[k], -top), top) for k in ((0, 1) if self.skid else (1,))]
        if not self.skid:
            return [(commanded[0] - states[0]) / par["speed_response_time"]]
        mean = (0.5 * (commanded[0] + commanded[1]) - 0.5 * (states[0] + states[1])) / par["speed_response_time"]
        difference = ((commanded[1] - commanded[0]) - (states[1] - states[0])) / par["steering_response_time"]
        return [mean - 0.5 * difference, mean + 0.5 * difference]

    def _drive(self, values: dict[str, Value], states: ca.SX,
               context: PartContext) -> tuple[Value, list[Value], list[Value]]:
        """(λ, the governors' demanded rates, the ground's forces), one per drive state."""
        par, names = context.parameters, context.contact_names
        rates = self._rates(states, context)
        mass = par["driveline_inertia"]
        if self.skid:
            sides = _sides(names)
            forces = [sum(values[f"Fx_{c}"] for c in side) for side in sides]
            demand = [f + mass * rate for f, rate in zip(forces, rates)]
            main, steering = side_powers(demand[0], states[0], demand[1], states[1])
            engine, load = engine_power(demand[0] * states[0], demand[1] * states[1], main, steering,
                                        self.powertrain.steering_drive, par)
            share = ca.fmax(ca.fmax(1, engine / par["max_power"]), load / par["max_steering_power"])
        else:
            forces = [sum(values[f"Fx_{c}"] for c in names)]
            wheels = values["power_left"] + values["power_right"] + mass * rates[0] * states[0]
            engine, _ = engine_power(wheels, 0, None, None, None, par)
            share = ca.fmax(1, engine / par["max_power"])
        return 1 / share, rates, forces

    def dynamics(self, contacts: list[ContactKinematics], values: dict[str, Value], states: ca.SX,
                 context: PartContext) -> list[Value]:
        lam, rates, forces = self._drive(values, states, context)
        mass = context.parameters["driveline_inertia"]
        return [(lam * (f + mass * rate) - f) / mass for f, rate in zip(forces, rates)]

    def parameters(self) -> tuple[tuple[Variable, float], ...]:
        pt = self.powertrain
        own = [(Variable("max_power", "W", "the engine's maximum net power"), pt.max_power),
               (Variable("transmission_efficiency", "-", "engine to sprockets or wheels"), pt.transmission_efficiency),
               (Variable("max_peripheral_speed", "m/s", "the drive's top peripheral speed"), pt.max_peripheral_speed),
               (Variable("driveline_inertia", "kg", "the rotating driveline's equivalent mass"), pt.driveline_inertia),
               (Variable("speed_response_time", "s", "the main drive's speed time constant"), pt.speed_response_time)]
        if pt.steering_response_time is not None:
            own.append((Variable("steering_response_time", "s", "the steering drive's time constant"),
                        pt.steering_response_time))
        if pt.steering_efficiency is not None:
            own.append((Variable("steering_efficiency", "-", "of the regenerative steering path"),
                        pt.steering_efficiency))
        if pt.max_steering_power is not None:
            own.append((Variable("max_steering_power", "W", "the steering drive's rating"), pt.max_steering_power))
        return tuple(own)

    def outputs(self, values: dict[str, Value], states: ca.SX, context: PartContext) -> list[tuple[Variable, Value]]:
        par, names = context.parameters, context.contact_names
        left, right = _sides(names)
        force_left = sum(values[f"Fx_{c}"] for c in left)
        force_right = sum(values[f"Fx_{c}"] for c in right)
        main, steering = side_powers(force_left, values[f"Vp_{left[0]}"], force_right, values[f"Vp_{right[0]}"])
        drive = self.powertrain.steering_drive
        engine, steering_load = engine_power(values["power_left"], values["power_right"], main, steering, drive, par)
        top = par["max_peripheral_speed"]
        out = [(Variable("engine_power", "W", "the engine power the state needs"), engine),
               (Variable("engine_power_margin", "-", "1 - engine power / max_power"), 1 - engine / par["max_power"])]
        for side, contacts in (("left", left), ("right", right)):
            fastest = ca.mmax(ca.fabs(ca.vertcat(*[values[f"Vp_{c}"] for c in contacts])))
            out.append((Variable(f"peripheral_speed_margin_{side}", "-",
                                 f"1 - the {side} side's fastest peripheral speed / max_peripheral_speed"),
                        1 - fastest / top))
        out.append((Variable("drive_power_fraction", "-", "the share of the drive force the governors ask for "
                                                          "that the engine gives (1: not limited)"),
                    self._drive(values, states, context)[0]))
        if steering_load is not None:
            out += [(Variable("steering_drive_power", "W", "the power the steering drive carries (regenerative) or "
                              "its brake dissipates (braked)"), steering_load),
                    (Variable("steering_drive_margin", "-", "1 - steering drive power / max_steering_power"),
                     1 - steering_load / par["max_steering_power"])]
        return out

    def margins(self, contact_names: tuple[str, ...]) -> tuple[Margin, ...]:
        out = [Margin(ENGINE_POWER.code, output="engine_power_margin"),
               Margin(SPROCKET_SPEED.code, output="peripheral_speed_margin_left"),
               Margin(SPROCKET_SPEED.code, output="peripheral_speed_margin_right")]
        if self.powertrain.steering_drive is not None:
            out.append(Margin(STEERING_DRIVE.code, output="steering_drive_margin"))
        return tuple(out)

    def reasons(self) -> tuple[Reason, ...]:
        return (ENGINE_POWER, SPROCKET_SPEED) + ((STEERING_DRIVE,) if self.powertrain.steering_drive else ())


@dataclass(frozen=True)
class SteeringLock(ModelPart):
    """An Ackermann vehicle's steering lock: no steered wheel turns beyond ``max_steer_angle``
    (rad) either way."""

    max_steer_angle: float
    steered: tuple

    def parameters(self) -> tuple[tuple[Variable, float], ...]:
        return ((Variable("steer_lock", "rad", "the steering lock"), self.max_steer_angle),)

    def _contacts(self, contact_names: Iterable[str]) -> list[str]:
        return [c for c in contact_names if int(c[:-1]) in self.steered]

    def outputs(self, values: dict[str, Value], states: ca.SX, context: PartContext) -> list[tuple[Variable, Value]]:
        lock = context.parameters["steer_lock"]
        return [(Variable(f"steer_lock_margin_{c}", "rad", f"steering lock - |wheel angle| at {c}"),
                 lock - ca.fabs(values[f"delta_{c}"])) for c in self._contacts(context.contact_names)]

    def margins(self, contact_names: tuple[str, ...]) -> tuple[Margin, ...]:
        return tuple(Margin(STEER_LOCK.code, contact=c, output=f"steer_lock_margin_{c}")
                     for c in self._contacts(contact_names))

    def reasons(self) -> tuple[Reason, ...]:
        return (STEER_LOCK,)


def vehicle_parts(vehicle: Vehicle) -> tuple[ModelPart, ...]:
    """The parts a vehicle file switches on: its suspensions in roll (:mod:`handling.model.roll`),
    its contacts' relaxation lengths (:mod:`handling.model.relaxation`), its powertrain and its
    steering lock."""
    parts = [*roll_part(vehicle), *relaxation_part(vehicle)]
    if vehicle.powertrain is not None:
        parts.append(PowertrainPart(vehicle.powertrain))
    if vehicle.axles.max_steer_angle is not None:
        parts.append(SteeringLock(vehicle.axles.max_steer_angle, vehicle.axles.steered))
    return tuple(parts)
