"""The hull: the planar rigid body, its states and its own outputs, declared with their units.

The model's state vector is the hull's states in the order declared here (:data:`STATES`), and
the vehicle-level outputs (:data:`OUTPUTS`) follow the contacts' own (declared in
:mod:`handling.model.contacts`) in the order declared here. Every other module takes names, units
and order from these declarations (:class:`~handling.model.VehicleModel` ``state_names``,
``output_names``, ``output_units``).
"""

from __future__ import annotations

import casadi as ca

from ..typing import Value
from .declarations import Variable, names


#: the hull's states (thesis 3.1–3.5): body velocities of the CG, yaw rate, and the ground pose
STATES = (
    Variable("u", "m/s", "longitudinal velocity of the CG, body x"),
    Variable("v", "m/s", "lateral velocity of the CG, body y"),
    Variable("r", "rad/s", "yaw rate"),
    Variable("X", "m", "ground position x"),
    Variable("Y", "m", "ground position y"),
    Variable("psi", "rad", "heading, yaw angle"),
)

#: the unit of the steering input is the steering kind's (rad for δ, - for σ)
STEERING_UNIT = "the steering kind's"

#: the vehicle-level outputs, in the order of ``y`` after the contacts' (docs/design.md §4)
OUTPUTS = (
    Variable("speed", "m/s", "V = √(u² + v²)"),
    Variable("sideslip", "rad", "β = atan2(v, u)"),
    Variable("radius", "m", "R = V/r (3.45)"),
    Variable("curvature", "1/m", "κ = r/V, exact above the speed scale (0.01 m/s); r/0.01 below it"),
    Variable("longitudinal_acceleration", "m/s^2", "a_x = u̇ − v r"),
    Variable("lateral_acceleration", "m/s^2", "a_y = v̇ + u r, body y"),
    Variable("yaw_acceleration", "rad/s^2", "ṙ"),
    Variable("steering_input", STEERING_UNIT, "δ or σ"),
    Variable("mean_speed_input", "m/s", "the wheel speed, or the mean of the sides' speeds"),
    Variable("torque_left", "N m", "sprocket (or wheel) torque of the left side"),
    Variable("torque_right", "N m", "sprocket (or wheel) torque of the right side"),
    Variable("power_left", "W", "drive power of the left side"),
    Variable("power_right", "W", "drive power of the right side"),
    Variable("turning_moment", "N m", "the moment resisting the turn"),
    Variable("lateral_friction_coefficient", "-", "μ_t = 4 M / (m g L) (thesis 2.8)"),
    Variable("rolling_resistance", "N", "motion resistance of every contact"),
    Variable("aerodynamic_drag", "N", "drag"),
    Variable("lift_off", "-", "1 where a contact's load before the clamp is negative"),
)

def direction_margin(u: Value, v: Value) -> list[tuple[str, None, Value]]:
    """``[("wrong_direction", None, u/V)]``: forward travel, > 0 while the hull moves forward
    (V smoothed at 1e-9 m/s; symbols or numbers)."""
    return [("wrong_direction", None, u / ca.fmax(ca.sqrt(u ** 2 + v ** 2), 1e-9))]


#: The hull's six state names, in the order of the state vector: ``u, v, r, X, Y, psi``.
STATE_NAMES = names(STATES)
#: The SI unit of each of :data:`STATE_NAMES`.
STATE_UNITS = tuple(v.unit for v in STATES)

__all__ = ["OUTPUTS", "STATES", "STATE_NAMES", "STATE_UNITS", "STEERING_UNIT", "direction_margin"]
