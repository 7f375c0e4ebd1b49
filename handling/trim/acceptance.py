"""What a verified steady state is: the one rule, used by every door.

:func:`verify` decides, for solved points, whether each is the steady state that was asked for;
:func:`precheck` decides, before solving, the points that cannot have one. The single trim, the
batched and compiled pass, sweeps, the stability analysis and the command line all call these
two, so one point gets one answer — the same success, the same reason and the same numbers —
whichever door it comes through.

A point is a verified steady state when

1. the solver converged: every unknown is finite and the scaled residual of the equations of
   motion and of the specification (:mod:`handling.trim.residual`) is at most
   ``TrimOptions.tolerance``;
2. no wheel has lifted off (the rigid load transfer of the model does not hold past lift-off); a
   vehicle with suspensions in roll (:mod:`handling.model.roll`) carries a lifted wheel, and its
   limit is rollover instead (item 6);
3. the vehicle moves: a state at rest (V and r both at rounding level) is not a turn;
4. it travels in the direction asked for: forward, unless a negative speed input (the mean
   speed input, or the side speeds) asks for driving backwards — then backwards, and the result
   says so; a turn on the spot (side speeds of zero mean) has no direction;
5. an Ackermann vehicle stays within the model's validity: its steer angle within
   ``TrimOptions.max_steer_angle`` (60°) and no wheel spinning or locked beyond
   ``TrimOptions.max_wheel_slip`` (|s_x| ≤ 0.5) — the locked drive's power-slide equilibria are
   not turns the steer angle holds;
6. every limit a model part sets holds (its margins, :mod:`handling.model.parts`, with its own
   reason codes: :func:`reason_text`);
7. on soft ground no wheel sinks deeper than its radius (Bekker's rigid-wheel theory holds for
   sinkages well below the radius; deeper, the hub and the belly plough the soil and the
   vehicle is immobilised — not modelled), and no track deeper than the hull's ground clearance
   (the belly would rest on the soil: belly drag, not modelled).

A verified root is then returned only with a certificate that it lies on the branch of steady
states connected to straight driving (:mod:`handling.trim.connected`); without one the point
fails with reason ``not_connected``.

Before solving, a point fails at once, with its reason, when its lateral acceleration is beyond
what the force law can give on any axle (a certain bound), when it can only be held driving
backwards without a speed input asking for that (a lateral acceleration against the yaw rate or
the curvature), or when its speed input is zero with a steering input, or the speed it asks for
(given, or implied by two turning quantities) is below :data:`SLOWEST_SPEED` (at rest).

Each outcome has a short code (:data:`REASONS`), the same in every result, row and JSON object.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Iterable, Mapping

import numpy as np

from ..model import VehicleModel, soft_ground
from ..typing import FloatArray
from ..model.force_laws import LAWS, law_parameters
from ..tabular import object_column
from ..vehicle import Vehicle
from .options import TrimOptions
from .spec import Specification, implied_direction

#: Outcome code -> what it means (the message of a result adds the numbers of the point).
REASONS = {
    "ok": "steady state found and verified against the equations of motion",
    "not_converged": "the solver did not converge to a steady state",
    "friction_limit": "the turn asks for more lateral acceleration than the ground can give",
    "no_steady_state": "the turn cannot be held in steady state (the ground saturates or the input cannot hold it)",
    "lift_off": "a wheel lifts off; the model's load transfer does not hold past lift-off",
    "steer_limit": "the only steady state found needs a steer angle beyond the validity limit",
    "wheel_spin": "the only steady state found needs a wheel to spin or lock (a power slide)",
    "at_rest": "the vehicle stands still: that is not a turn",
    "reverse": "the turn can only be held driving backwards, which no speed input asks for",
    "wrong_direction": "the solver found a state driving the other way",
    "interrupted": "the run was interrupted before this point was solved",
    "too_deep": ("a wheel sinks deeper than its radius, or a track deeper than the hull's ground clearance: the "
                 "vehicle is immobilised (outside the soft-ground model)"),
    "not_connected": "no steady state found here is on the branch connected to straight driving",
}

#: Outcome code -> a few words for a table's status column.
SHORT_REASONS = {
    "ok": "ok", "not_converged": "no convergence", "friction_limit": "beyond friction limit",
    "no_steady_state": "saturates", "lift_off": "wheel lift-off", "steer_limit": "beyond steer limit",
    "wheel_spin": "wheel spin", "too_deep": "sinks too deep", "not_connected": "off the branch",
    "at_rest": "at rest", "reverse": "only backwards", "wrong_direction": "wrong direction",
    "interrupted": "interrupted",
}

#: Speed and yaw rate below which a state counts as at rest (m/s, rad/s): rounding level.
REST_SPEED = 1e-6
REST_YAW_RATE = 1e-6
#: The slowest speed a point may ask for (m/s): a state ten times the rest speed is told from rest
#: whatever its sideslip within ±84° (u > REST_SPEED); slower points fail before solving, at rest.
SLOWEST_SPEED = 10 * REST_SPEED


def verify(model: VehicleModel, options: TrimOptions, spec: Specification, w: np.ndarray, residual: np.ndarray,
           y: np.ndarray, direction: np.ndarray | None = None) -> np.ndarray:
    """The outcome code of every solved point (``"ok"`` for a verified steady state).

    Parameters
    ----------
    model : VehicleModel
        The graph the points were solved on (its outputs name the rows of ``y``).
    options : TrimOptions
    spec : Specification
        The N points.
    w : numpy.ndarray
        (5, N) the solver's (u, v, r, input_1, input_2).
    residual : numpy.ndarray
        (N,) scaled residual at w (max norm).
    y : numpy.ndarray
        (n_outputs, N) every model output at w (``lift_off`` > 0.5: a wheel has lifted off;
        ``sx_<contact>``: the longitudinal slips).
    direction : numpy.ndarray, optional
        (N,) the direction of travel asked for (default :func:`~handling.trim.spec.implied_direction`).

    Returns
    -------
    numpy.ndarray of str
        (N,) codes of :data:`REASONS`, checked in the order of the module docstring.
    """
    w = np.asarray(w, dtype=float).reshape(model.trim_layout.base, -1)
    residual = np.asarray(residual, dtype=float).ravel()
    y = np.asarray(y, dtype=float).reshape(len(model.output_names), -1)
    kind = model.steering
    # a part that carries a lifted wheel (the roll model) replaces the lift-off check by its own margin
    lift_off = y[model.output_index("lift_off")] if "lift_off" not in model.replaced_margins \
        else np.zeros(y.shape[1])
    if direction is None:
        direction = implied_direction(model.vehicle, spec)[0]
    n = w.shape[1]
    codes = object_column(n, "ok")
    with np.errstate(invalid="ignore"):
        converged = np.all(np.isfinite(w), axis=0) & np.isfinite(residual) & (residual <= options.tolerance)
        u, v, r = w[0], w[1], w[2]
        rest = (np.hypot(u, v) < REST_SPEED) & (np.abs(r) < REST_YAW_RATE)
        wrong = (direction != 0) & ~(direction * u > REST_SPEED)
        layout = model.trim_layout
        steer = np.asarray(kind.beyond_limit(layout.input(w, 0), layout.input(w, 1), options.max_steer_angle),
                           dtype=bool)
        spin = np.zeros(n, dtype=bool)
        if kind.limits_wheel_slip:
            slips = y[model.slip_rows]
            spin = np.max(np.abs(slips), axis=0) > options.max_wheel_slip
        deep = np.zeros(n, dtype=bool)
        rows = model.sinkage_rows
        if rows.size:
            deep = np.max(y[rows], axis=0) > sinkage_limit(model)
        beyond = y[model.part_margin_rows] < 0
        if beyond.any():  # the parts' own limits, checked after the model's
            for margin, failed in zip(reversed(model.part_margins), beyond[::-1]):
                codes[failed] = margin.reason
    checks = np.array([deep, spin, steer, wrong, rest, lift_off > 0.5, ~converged])
    if checks.any():
        for code, failed in zip(("too_deep", "wheel_spin", "steer_limit", "wrong_direction", "at_rest", "lift_off",
                                 "not_converged"), checks):
            codes[failed] = code  # the last assignment (the first check of the list in the docstring) wins
    return codes


def success_message(w: FloatArray) -> str:
    """The message of a verified steady state ``w`` (it says so when the state drives backwards,
    as a negative speed input asks)."""
    return REASONS["ok"] + (" (driving backwards, as the negative speed input asks)" if w[0] < 0 else "")


def sinkage_limit(model: VehicleModel) -> float:
    """The deepest valid sinkage on soft ground, m (:func:`handling.model.soft_ground.sinkage_limit`
    at the model's parameters)."""
    return float(soft_ground.sinkage_limit(model.vehicle.contact, dict(zip(model.parameter_names, model.p))))


def reason_text(model: VehicleModel, code: str) -> str:
    """What the reason ``code`` means: :data:`REASONS`, or the model part's own that declares it."""
    return REASONS[code] if code in REASONS else model.part_reasons[code].text


def short_reason(model: VehicleModel, code: str) -> str:
    """A few words for ``code`` in a table's status column: :data:`SHORT_REASONS`, or the part's own
    (the code itself for one neither knows)."""
    if code in SHORT_REASONS:
        return SHORT_REASONS[code]
    return model.part_reasons[code].short if code in model.part_reasons else code


def precheck(vehicle: Vehicle, spec: Specification) -> tuple[np.ndarray, np.ndarray, list[str | None]]:
    """Points that cannot have a steady state, decided before solving.

    Returns
    -------
    codes : numpy.ndarray of str
        (N,) ``"ok"`` for points to solve, else the reason code.
    direction : numpy.ndarray
        (N,) the direction of travel each point asks for.
    messages : list
        (N,) the message of each failed point (None for the others).
    """
    n = len(spec)
    codes = object_column(n, "ok")
    messages: list[str | None] = [None] * n
    open_ = np.ones(n, dtype=bool)  # not yet refused (the first reason found stands)

    def refuse(mask: np.ndarray, code: str, message: Callable[[int], str]) -> None:
        if mask.any():
            for k in np.flatnonzero(mask & open_):
                codes[k], messages[k], open_[k] = code, message(int(k)), False

    direction, by_input = implied_direction(vehicle, spec)
    keys = set(spec.keys)
    col = spec.fixed  # of the quantities given (asked for only where they are)
    # the steering input is undefined without motion
    if "steering_input" in keys and ("mean_speed_input" in keys or keys & set(vehicle.input_names)):
        refuse(by_input & (direction == 0), "at_rest", lambda k: (
            "no steady turn: at a mean speed input of 0 the vehicle stands still, whatever the steering "
            "input (it needs motion); a turn on the spot is trimmed with the two side speeds"))
    if set(vehicle.input_names) <= keys:
        first, second = col(vehicle.input_names[0]), col(vehicle.input_names[1])
        refuse((first == 0) & (second == 0), "at_rest", lambda k: (
            f"no steady turn: both side speeds are 0 and the vehicle stands still ({REASONS['at_rest']})"))
    # a speed at the rounding level of rest: the state found would be indistinguishable from rest
    speed = speed_asked(spec)
    if speed is None and "mean_speed_input" in keys:  # a speed input at that level: as slow
        speed = np.abs(col("mean_speed_input"))
    if speed is not None:
        asked_for = ("the speed asked for" if "speed" in keys else "the mean speed input" if "mean_speed_input" in keys
                     else "the speed these quantities imply")
        slow = speed
        refuse(slow < SLOWEST_SPEED, "at_rest", lambda k: (
            f"no steady turn: {asked_for}, {slow[k]:.3g} m/s, is at the rounding level of a vehicle "
            f"at rest (below {SLOWEST_SPEED:g} m/s) ({REASONS['at_rest']}); ask for a faster turn"))
    refuse((direction < 0) & ~by_input, "reverse", lambda k: (
        f"no steady state driving forward: {_backwards_reason(spec, k)}; only driving backwards "
        "could hold it, and no negative speed input asks for that"))
    with np.errstate(all="ignore"):
        demand = _lateral_acceleration_asked(spec)
    limit, coefficient = friction_limit(vehicle)
    if demand is not None:
        asked, how, change = demand
        refuse(asked > limit, "friction_limit", lambda k: (
            f"no steady state: the turn asks for a lateral acceleration of {asked[k]:.2f} m/s^2 "
            f"({how(k)}), but the ground gives at most {limit:.2f} m/s^2 (the {vehicle.ground.law} "
            f"law's largest force per unit load {coefficient:g} * g {vehicle.environment.gravity:g}); "
            f"choose {change}"))
    return codes, direction, messages


def friction_limit(vehicle: Vehicle) -> tuple[float, float]:
    """The largest lateral acceleration the ground can give, m/s², and the force law's largest
    force per unit load it comes from: max over axles of ``(|F|/F_z)_max`` times g cos θ."""
    return _friction_limit(vehicle)


@functools.lru_cache(maxsize=64)  # vehicles are frozen: asked once per vehicle, not once per trim
def _friction_limit(vehicle: Vehicle) -> tuple[float, float]:
    coefficient = max(force_limits(vehicle))
    return coefficient * vehicle.environment.gravity * math.cos(vehicle.environment.grade), coefficient


def force_limits(vehicle: Vehicle) -> list[float]:
    """The largest |F|/F_z of each axle's force law (inf for the linear law)."""
    law = LAWS[vehicle.ground.law]
    return [law.limit(law_parameters(vehicle, i)) for i in range(vehicle.axle_count)]


def friction_utilisation(vehicle: Vehicle, contact_names: Iterable[str],
                         outputs: Mapping[str, float]) -> dict[str, float]:
    """|F|/(μ_max F_z) of every contact at a steady state with ``outputs`` (``{name: value}``):
    the share of its force law's largest force it uses (0 for the linear law, which has none; 1 for
    a contact without load)."""
    capacities = force_limits(vehicle)
    share = {}
    for contact in contact_names:
        capacity = capacities[int(contact[:-1]) - 1] * outputs[f"Fz_{contact}"]
        force = math.hypot(outputs[f"Fx_{contact}"], outputs[f"Fy_{contact}"])
        share[contact] = force / capacity if capacity > 0 and math.isfinite(capacity) else (
            0.0 if math.isinf(capacity) else 1.0)
    return share


def utilisation_text(utilisation: dict[str, float], count: int = 4) -> str:
    """The ``count`` most used contacts, ``"1L 100%, 1R 99%"``, highest first."""
    ranked = sorted(utilisation.items(), key=lambda item: -item[1])[:count]
    return ", ".join(f"{name} {100 * share:.0f}%" for name, share in ranked)


def _lateral_acceleration_asked(spec: Specification) -> tuple[FloatArray, Callable[[int], str], str] | None:
    """(N,) the lateral acceleration every point asks for, how (for the message) and what to change
    (in the quantities given), or None where the pair does not fix it."""
    keys, col = set(spec.keys), spec.fixed
    if {"speed", "curvature"} <= keys:
        speed, curvature = col("speed"), col("curvature")
        with np.errstate(divide="ignore"):
            return speed ** 2 * np.abs(curvature), lambda k: (
                f"V^2/R = {speed[k]:g}^2 / {1 / abs(curvature[k]):g}" if curvature[k] else "straight"), \
                "a larger radius or a lower speed"
    if "lateral_acceleration" in keys:
        return np.abs(col("lateral_acceleration")), lambda k: "as specified", "a lower lateral acceleration"
    if {"speed", "yaw_rate"} <= keys:
        return col("speed") * np.abs(col("yaw_rate")), lambda k: "V r", "a lower speed or yaw rate"
    if {"curvature", "yaw_rate"} <= keys:  # V = r R: the same point as (R, V) gets the same bound
        yaw_rate, curvature = col("yaw_rate"), col("curvature")
        return yaw_rate ** 2 / np.abs(curvature), lambda k: (
            f"V^2/R with V = r R = {abs(yaw_rate[k] / curvature[k]):g} m/s on R = {1 / abs(curvature[k]):g} m"), \
            "a larger radius or a lower yaw rate"
    return None


def speed_asked(spec: Specification) -> np.ndarray | None:
    """(N,) the speed V every point implies before solving — given, or from two turning quantities
    (V = r/κ, a_y/r, √(a_y/κ)) — or None where the pair does not fix it."""
    keys, col = set(spec.keys), spec.fixed
    with np.errstate(divide="ignore", invalid="ignore"):
        if "speed" in keys:
            return col("speed")
        if {"curvature", "yaw_rate"} <= keys:
            return np.abs(col("yaw_rate") / col("curvature"))
        if {"lateral_acceleration", "yaw_rate"} <= keys:
            return np.abs(col("lateral_acceleration") / col("yaw_rate"))
        if {"curvature", "lateral_acceleration"} <= keys:
            return np.sqrt(np.abs(col("lateral_acceleration") / col("curvature")))
    return None


def _backwards_reason(spec: Specification, k: int) -> str:
    point = spec.canonical_point(k)
    if "lateral_acceleration" in point and "yaw_rate" in point:
        a, r = point["lateral_acceleration"], point["yaw_rate"]
        return (f"a lateral acceleration of {a:g} m/s^2 with a yaw rate of {r:g} rad/s means u = a_y/r = "
                f"{a / r:.3g} m/s")
    turning = {key: value for key, value in point.items() if key in ("curvature", "yaw_rate", "lateral_acceleration")}
    listed = " and ".join(f"{key} {value:g}" for key, value in turning.items())
    return f"{listed} have opposite signs"
