"""The limits of a vehicle's steady states: per speed the tightest radius, per radius the highest speed.

:func:`limits` starts each branch at a verified trim — straight driving at the speed, or the
radius at :data:`START_SPEED` — follows it (:class:`~handling.limits.continuation.Branch`) and
reports its farthest point: the fold with the largest curvature (or speed), or the end of the
branch where that lies beyond every fold (a validity margin, or the asymptote of a saturated
ground). At that point the steady state is known exactly, so the tightest radius, the highest
lateral acceleration V²/R and the highest yaw rate V/R at a speed are one point, with its
steering input, its inputs, the contacts that saturate there and why the branch goes no farther.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SpecificationError
from ..numbers import finite, positive, real_array
from ..trim import Trimmer, TrimResult
from ..trim.acceptance import friction_utilisation
from ..trim.branch_equations import SATURATED, limit_text, limited_by
from ..trim.engine import progress_bar
from ..trim.options import TrimOptions
from ..trim.residual import robust_start
from ..typing import FloatArray
from ..vehicle.files import VehicleLike
from .continuation import Branch, BranchEnd

#: the speed at which a branch along speed starts on its radius, m/s
START_SPEED = 1.0
#: the highest speed a branch along speed is followed to, m/s
MAX_SPEED = 100.0


@dataclass
class LimitPoint:
    """The farthest steady state of one branch.

    Attributes
    ----------
    success : bool
        False when the branch could not be started or followed (``message`` says why); the
        numbers are then NaN — never a state that was not verified.
    message : str
    vehicle : str
    speed, radius : float
        The steady state at the limit (m/s, m; the radius signed, + left).
    lateral_acceleration : float
        a_y = v̇ + u r there, m/s²: the body-axis lateral acceleration (ISO 8855), the model's output
        — at the limits' 30-80° of sideslip well below V²/R.
    centripetal_acceleration, yaw_rate : float
        V²/R = V r (m/s², towards the centre of the turn) and V/R (rad/s) there.
    steering_input : float
        δ (rad) or σ there.
    inputs : dict
        The vehicle's inputs there (SI).
    sideslip : float
        rad.
    limited_by : str
        A key of :data:`LIMITED_BY`.
    saturated_contacts : list of str
        Contacts using at least :data:`SATURATED` of their friction, most used first.
    utilisation : dict
        ``|F|/(μ_max F_z)`` of every contact.
    exact : bool
        Whether the limit was located on its own equations (False: the last verified state
        before it, within one continuation step).
    folds : int
        Turning points passed on the way.
    engine_power : float
        The engine power the state at the limit needs, W (NaN for a vehicle without a powertrain).
    load_transfer_ratio, rollover_threshold : float
        The roll model's LTR there (1 at rollover) and its static rollover threshold, in g (NaN
        for the rigid load transfer): at a limit the ground sets, how far rollover was.
    """

    success: bool
    message: str
    vehicle: str
    speed: float = math.nan
    radius: float = math.nan
    lateral_acceleration: float = math.nan
    centripetal_acceleration: float = math.nan
    yaw_rate: float = math.nan
    steering_input: float = math.nan
    inputs: dict = field(default_factory=dict)
    sideslip: float = math.nan
    limited_by: str = ""
    saturated_contacts: list = field(default_factory=list)
    utilisation: dict = field(default_factory=dict)
    exact: bool = False
    folds: int = 0
    engine_power: float = math.nan
    load_transfer_ratio: float = math.nan
    rollover_threshold: float = math.nan

    def to_dict(self, mode: str) -> dict:
        """JSON-ready (SI; None where undefined): per speed (``mode="speed"``) or per radius (``"radius"``)."""
        def clean(value: float) -> float | None:
            return float(value) if math.isfinite(value) else None

        head = ({"speed": clean(self.speed), "tightest_radius": clean(abs(self.radius))} if mode == "speed"
                else {"radius": clean(abs(self.radius)), "max_speed": clean(self.speed)})
        return {"vehicle": self.vehicle, "success": self.success, "message": self.message, **head,
                "max_lateral_acceleration": clean(abs(self.lateral_acceleration)),
                "max_centripetal_acceleration": clean(abs(self.centripetal_acceleration)),
                "max_yaw_rate": clean(abs(self.yaw_rate)), "steering_input": clean(self.steering_input),
                "limited_by": self.limited_by, "saturated_contacts": list(self.saturated_contacts),
                "sideslip": clean(self.sideslip), "inputs": dict(self.inputs), "utilisation": dict(self.utilisation),
                "engine_power": clean(self.engine_power), "load_transfer_ratio": clean(self.load_transfer_ratio),
                "rollover_threshold": clean(self.rollover_threshold), "exact": self.exact, "folds": self.folds}


@dataclass
class LimitsResult:
    """The limits of one vehicle over speeds (``mode="speed"``) or radii (``"radius"``)."""

    vehicle: str
    ground: str
    mode: str
    points: list

    @property
    def success(self) -> bool:
        return all(point.success for point in self.points)

    @property
    def message(self) -> str:
        failed = [p for p in self.points if not p.success]
        what = "speeds" if self.mode == "speed" else "radii"
        if not failed:
            return f"{self.vehicle}: limits at {len(self.points)} {what}"
        return f"{self.vehicle}: no limit at {len(failed)} of {len(self.points)} {what}: {failed[0].message}"

    def to_dict(self) -> dict:
        return {"vehicle": self.vehicle, "ground": self.ground, "success": self.success, "message": self.message,
                "limits": [point.to_dict(self.mode) for point in self.points]}


def limits(vehicle: VehicleLike, speeds: ArrayLike | None = None, radii: ArrayLike | None = None, *,
           direction: str = "left", options: TrimOptions | None = None, trimmer: Trimmer | None = None,
           progress: bool | None = False) -> LimitsResult:
    """The limits of the branch of steady states connected to straight driving.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    speeds : sequence of float, optional
        m/s (> 0): for each, the tightest radius of the branch from straight driving at that speed.
    radii : sequence of float, optional
        m (> 0, or signed; the sign is ignored — see ``direction``): for each, the highest speed
        of the branch from :data:`START_SPEED` on that radius. Exactly one of ``speeds`` and
        ``radii``.
    direction : {"left", "right"}
        The sense of the turns (the shipped vehicles are symmetric: the same limits).
    options : TrimOptions, optional
        The validity limits (steer angle, wheel slip) — those of the trims.
    trimmer : Trimmer, optional
        Reuse a trimmer of the vehicle.
    progress : bool or None
        A progress bar on stderr over the speeds or radii (None: when stderr is a terminal).

    Returns
    -------
    LimitsResult

    Raises
    ------
    SpecificationError
        For a bad speed, radius or direction, or both or neither of ``speeds`` and ``radii``.

    Notes
    -----
    Steady states at a fixed speed are the roots of the trim equations G(z, κ) = 0 with the
    curvature free (docs/design.md §11): a one-parameter branch, followed by pseudo-arclength
    continuation from κ = 0. The tightest radius is 1/κ at the branch's largest curvature — a
    fold (solved on the extended system G = 0, G_z φ = 0, cᵀφ = 1), the point where a validity
    margin of :mod:`handling.trim.acceptance` reaches zero (solved with that margin as the
    last equation), or the asymptote of a saturated ground (within 0.1 %). Along speed at a fixed
    radius likewise. a_y = V²/R and r = V/R at the same point.
    """
    if (speeds is None) == (radii is None):
        raise SpecificationError("give either speeds (for the tightest radius at each) or radii (for the highest "
                                 "speed on each), not both")
    if direction not in ("left", "right"):
        raise SpecificationError(f"direction must be 'left' or 'right', got {direction!r}")
    sign = 1.0 if direction == "left" else -1.0
    engine = trimmer if trimmer is not None else Trimmer(vehicle, options=options)
    mode = "speed" if speeds is not None else "radius"
    values = [positive(v, "speed") for v in real_array(speeds, "speeds")] if speeds is not None else [
        _radius(r) for r in real_array(radii, "radii")]
    bar = progress_bar(len(values), progress if len(values) > 1 else False, "speeds" if mode == "speed" else "radii")
    points = []
    try:
        for value in values:
            points.append(_limit_at_speed(engine, value, sign) if mode == "speed"
                          else _limit_on_radius(engine, value, sign))
            bar.update(1)
    finally:
        bar.close()
    return LimitsResult(engine.vehicle.name, engine.vehicle.ground.label, mode, points)


#: Yaw rates below this (rad/s) at a limit are rounding noise of straight driving.
STRAIGHT_YAW_RATE = 1e-12


def _radius(value: object) -> float:
    """|R|: finite, or inf for straight driving (the top speed)."""
    value = abs(float(value)) if isinstance(value, (int, float)) and math.isinf(value) else abs(finite(value, "radius"))
    if value == 0:
        raise SpecificationError("radius 0 is a turn on the spot: it has no speed limit to find; give a radius > 0")
    return value


def _start(engine: Trimmer, radius: float, speed: float) -> tuple[FloatArray | None, TrimResult]:
    """z of a verified trim (radius, speed), or the failed trim result."""
    result = engine.solve(radius=radius, speed=speed)
    if not result.success:
        return None, result
    state, inputs, _ = result.solution()
    w = np.array([state["u"], state["v"], state["r"], *[inputs[name] for name in engine.model.input_names]])
    # the robust path's unknowns, polished on the branch equations (the speed differences of open
    # differentials are solved there, not taken from the trim)
    return robust_start(engine.model, w, engine.p), result


def _limit_at_speed(engine: Trimmer, speed: float, sign: float) -> LimitPoint:
    z, result = _start(engine, math.inf, speed)
    name = engine.vehicle.name
    if z is None:
        return LimitPoint(False, f"no limit at {speed:g} m/s: even straight driving has no steady state "
                                 f"({result.message})", name, speed=speed)
    branch = Branch(engine.model, engine.p, "curvature", speed, engine.options)
    span = float(engine.vehicle.axles.positions[0] - engine.vehicle.axles.positions[-1])
    start = branch.polish(np.concatenate([z, [0.0]]))
    end = branch.follow(start, sign, bound=1e3 / span)
    point = _point(engine, branch, end, sign, f"at {speed:g} m/s")
    point.speed = speed  # the speed the branch holds (its equation holds it to rounding), or the one asked
    return point


def _limit_on_radius(engine: Trimmer, radius: float, sign: float) -> LimitPoint:
    z, result = _start(engine, sign * radius, START_SPEED)
    name = engine.vehicle.name
    if z is None:
        return LimitPoint(False, f"no limit on {radius:g} m: there is no steady state even at {START_SPEED:g} m/s "
                                 f"({result.message})", name, radius=sign * radius)
    branch = Branch(engine.model, engine.p, "speed", sign / radius, engine.options)
    start = branch.polish(np.concatenate([z, [START_SPEED]]))
    end = branch.follow(start, 1.0, bound=MAX_SPEED)
    point = _point(engine, branch, end, 1.0, f"on {radius:g} m" if math.isfinite(radius) else "driving straight")
    point.radius = sign * radius
    return point


def _point(engine: Trimmer, branch: Branch, end: BranchEnd, sign: float, where: str) -> LimitPoint:
    """The farthest verified point of the branch, described."""
    name = engine.vehicle.name
    candidates = [(sign * fold.Y[-1], "fold", fold.Y, fold.exact) for fold in end.folds]
    if end.kind not in ("returned", "stalled"):
        candidates.append((sign * end.Y[-1], end.kind, end.Y, end.exact))
    if not candidates:
        return LimitPoint(False, f"no limit {where}: the continuation stalled after {end.steps} steps without "
                                 "reaching the end of the branch (a smaller step or another start may help)", name)
    _, kind, Y, exact = max(candidates, key=lambda c: c[0])
    z = Y[:-1]
    model = engine.model
    layout = model.trim_layout
    out = model.output_dict(np.array(layout.outputs(model, z, engine.p)).ravel())
    utilisation = friction_utilisation(engine.vehicle, model.contact_names, out)
    saturated = sorted((c for c, u in utilisation.items() if u >= SATURATED), key=lambda c: -utilisation[c])
    limit = limited_by(kind, utilisation)
    speed = float(math.hypot(z[0], z[1]))
    yaw_rate = float(z[2]) if abs(z[2]) > STRAIGHT_YAW_RATE else 0.0  # straight driving: rounding noise is none
    radius = speed / yaw_rate if yaw_rate else math.inf
    kind_of = model.steering
    state, inputs = layout.named(z)
    steering = float(kind_of.steering_input(*layout.inputs(z)))
    text = (f"{name} {where}: R = {abs(radius):.4g} m, V = {speed:.4g} m/s, V²/R = {speed * abs(yaw_rate):.3g} m/s^2 "
            f"(body a_y {abs(out['lateral_acceleration']):.3g}), "
            f"{kind_of.equation(steering)}; limited by {limit.replace('_', ' ')} "
            f"({limit_text(model, limit)})")
    return LimitPoint(True, text, name, speed=speed, radius=radius, lateral_acceleration=float(out["lateral_acceleration"]),
                      centripetal_acceleration=speed * yaw_rate,
                      yaw_rate=yaw_rate, steering_input=steering,
                      inputs=inputs, sideslip=float(math.atan2(state["v"], state["u"])), limited_by=limit, saturated_contacts=saturated,
                      utilisation=utilisation, exact=bool(exact), folds=len(end.folds),
                      engine_power=float(out.get("engine_power", math.nan)),
                      load_transfer_ratio=float(out.get("load_transfer_ratio", math.nan)),
                      rollover_threshold=float(out.get("rollover_threshold", math.nan)))
