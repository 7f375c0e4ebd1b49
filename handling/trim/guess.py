"""The first guess of a trim: kinematics and the linear n-axle model at static loads.

One function, :func:`initial_guess`, for every kind of specification and any number of points
(arrays throughout); the single trim, the batch, sweeps and the CLI all start from it.
"""

from __future__ import annotations

import numpy as np

from ..model import LinearCriteria
from ..typing import FloatArray
from ..vehicle import SteeringKind, Vehicle
from .spec import Specification

#: Speed assumed where a specification fixes none (two turning quantities that do not determine
#: one, e.g. a steering input and a curvature), m/s.
FALLBACK_SPEED = 5.0
#: Speed below which the linear model's steering per curvature is taken at this value, m/s.
LOW_SPEED = 0.1


def initial_guess(vehicle: Vehicle, linear: LinearCriteria, spec: Specification, direction: np.ndarray) -> np.ndarray:
    """Guesses w = (u, v, r, input_1, input_2) for every point, (5, N).

    Parameters
    ----------
    vehicle : Vehicle
    linear : LinearCriteria
        The linear model at static loads (:meth:`LinearCriteria.static`).
    spec : Specification
    direction : numpy.ndarray
        (N,) the direction of travel each point asks for (+1, −1, 0;
        :func:`handling.trim.spec.implied_direction`).

    Notes
    -----
    The speed comes from the specification (or from the relations V = r/κ, V² = a_y/κ,
    u = a_y/r, the mean speed input, one side's speed beside σ or beside a turning quantity —
    :func:`_speed_from_one_side`), the curvature likewise (κ = r/V, a_y/V², or a steering
    input through the linear steering per curvature L_eq (1 + K V²)); then the linear model gives
    the sideslip β = (β/κ) κ and the steering input, and the drive slip against rolling resistance
    the mean speed input (docs/design.md §6). Inputs that are specified are used as they are. A
    turn on the spot (side speeds of opposite sign and zero mean) starts at u = v = 0 with half
    the kinematic yaw rate.
    """
    with np.errstate(all="ignore"):  # absurd specifications (1e300 m/s) give absurd guesses, not warnings
        return _guess(vehicle, linear, spec, direction)


def _guess(vehicle: Vehicle, linear: LinearCriteria, spec: Specification, direction: np.ndarray) -> np.ndarray:
    kind = vehicle.steering_kind
    names = vehicle.input_names
    n = len(spec)
    col = spec.fixed  # of the quantities given (the branches below ask for those only)
    given = [name for name in names if name in spec.keys]
    speed = spec.column("speed")
    if speed is None:
        if "mean_speed_input" in spec.keys:
            speed = np.abs(col("mean_speed_input"))
        elif len(given) == 2:
            speed = np.abs(kind.mean_speed_input(col(names[0]), col(names[1])))
        elif len(given) == 1 and "steering_input" in spec.keys:
            sigma, known = col("steering_input"), col(given[0])
            # V_L = V(1 - sigma/2), V_R = V(1 + sigma/2), solved for V
            half = (1 - 0.5 * sigma) if given[0] == names[0] else (1 + 0.5 * sigma)
            with np.errstate(divide="ignore", invalid="ignore"):
                speed = np.abs(known / half)
        elif set(spec.keys) == {"curvature", "yaw_rate"}:
            speed = np.abs(col("yaw_rate") / col("curvature"))
        elif set(spec.keys) == {"curvature", "lateral_acceleration"}:
            with np.errstate(divide="ignore", invalid="ignore"):
                speed = np.sqrt(np.abs(col("lateral_acceleration") / col("curvature")))
        elif set(spec.keys) == {"yaw_rate", "lateral_acceleration"}:
            with np.errstate(divide="ignore", invalid="ignore"):
                speed = np.abs(col("lateral_acceleration") / col("yaw_rate"))
        elif len(given) == 1 and np.all(kind.inputs(1.0, 0.0)[names.index(given[0])] == 0.0):
            speed = _speed_from_one_side(kind, linear, spec, given[0], names.index(given[0]))
        else:
            speed = np.full(n, FALLBACK_SPEED)
        speed = np.where(np.isfinite(speed), speed, FALLBACK_SPEED)
    per_curvature = linear.steering_per_curvature(np.maximum(speed, LOW_SPEED))
    curvature = _turning_curvature(spec, speed)
    if curvature is None:
        with np.errstate(divide="ignore", invalid="ignore"):
            if "steering_input" in spec.keys:
                curvature = col("steering_input") / per_curvature
            elif len(given) == 2:
                curvature = kind.steering_input(col(names[0]), col(names[1])) / per_curvature
            else:
                curvature = np.zeros(n)
    if "curvature" not in spec.keys:  # derived: a zero speed gives no turn to guess
        curvature = np.where(np.isfinite(curvature), curvature, 0.0)
    beta = linear.sideslip_per_curvature(speed) * curvature
    forward = np.where(direction < 0, -1.0, 1.0)
    u, v, r = forward * speed * np.cos(beta), speed * np.sin(beta), speed * curvature
    steering = np.where(direction < 0, 0.0, linear.steering_per_curvature(speed) * curvature)
    if "steering_input" in spec.keys:
        steering = col("steering_input")
    mean = forward * speed * (1.0 + linear.drive_slip)
    if "mean_speed_input" in spec.keys:
        mean = col("mean_speed_input")
    first, second = (np.full(n, value, dtype=float) if np.ndim(value) == 0 else np.array(value, dtype=float)
                     for value in kind.inputs(steering, mean))
    if len(given) == 2:
        first, second = col(names[0]).copy(), col(names[1]).copy()
        spin = direction == 0  # a turn on the spot: yaw rate about half the kinematic value
        u, v = np.where(spin, 0.0, u), np.where(spin, 0.0, v)
        r = np.where(spin, 0.5 * (second - first) / vehicle.hull.track_width, r)
    elif len(given) == 1:
        difference = second - first
        if given[0] == names[0]:
            first = col(names[0])
            second = first + difference
        else:
            second = col(names[1])
            first = second - difference
    return np.array([u, v, r, first, second], dtype=float)


def _turning_curvature(spec: Specification, speed: FloatArray) -> FloatArray | None:
    """The curvature a specification's turning quantity gives at ``speed`` — itself, κ = r/V or
    κ = a_y/V² — or None where it holds none of them."""
    curvature = spec.column("curvature")
    if curvature is not None:
        return curvature
    with np.errstate(divide="ignore", invalid="ignore"):
        if "yaw_rate" in spec.keys:
            return spec.fixed("yaw_rate") / speed
        if "lateral_acceleration" in spec.keys:
            return spec.fixed("lateral_acceleration") / speed ** 2
    return None


def _speed_from_one_side(kind: SteeringKind, linear: LinearCriteria, spec: Specification, name: str, index: int,
                         iterations: int = 6) -> np.ndarray:
    """The speed V at which one side's speed input takes the value given beside a turning quantity.

    Notes
    -----
    V_side = V (1 + s)(1 ∓ σ/2), with the drive slip s and σ = L_eq (1 + K V²) κ of the linear
    model, κ from the turning quantity at V (κ = r/V, a_y/V²): a fixed point from
    V = |V_side|/(1 + s), exact at once in straight driving. (The fallback speed put a straight
    start at 0.77 m/s on one side at 5 m/s, where Newton's method did not converge.)
    """
    known = np.abs(spec.fixed(name))
    speed = known / (1.0 + linear.drive_slip)
    for _ in range(iterations):
        turning = _turning_curvature(spec, speed)
        if turning is None:  # pragma: no cover - the caller gives a turning quantity beside the side's speed
            raise TypeError("a side's speed is given beside a turning quantity here")
        curvature = np.where(np.isfinite(turning), turning, 0.0)
        steering = linear.steering_per_curvature(np.maximum(speed, LOW_SPEED)) * curvature
        side = np.abs(np.asarray(kind.inputs(steering, speed * (1.0 + linear.drive_slip))[index], dtype=float))
        with np.errstate(divide="ignore", invalid="ignore"):
            speed = np.where(side > 0, speed * known / side, speed)
    return speed
