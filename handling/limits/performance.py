"""Straight-line performance: the tractive effort–speed diagram and the gradeability.

For each vehicle speed V on level ground, from the model graph's contact forces under the
static loads (``VehicleModel.traction_forces``, the terramechanics of :mod:`handling.model.traction`
on soft ground), every track or wheel at the peripheral speed V_p = V/(1 − i) over slips i:

- the adhesion limit, the largest tractive effort ΣF_x the ground gives at that speed;
- the engine limit, the largest tractive effort the powertrain can drive: ΣF_x V_p ≤ η_t P_max
  and V_p ≤ the top peripheral speed (Wong, *Theory of Ground Vehicles*, ch. 3: the
  constant-power hyperbola, here with the slip the ground needs);
- the motion resistance (rolling, or compaction and internal resistance on soft ground) and the
  aerodynamic drag ½ρ A C_d V².

The gradeability at V is the steepest grade with a straight steady state at that speed — trims of
the full model on the grade (its loads, slips, powertrain and validity), by bisection — and what
stops a steeper one.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SpecificationError
from ..model.evaluate import evaluate
from ..model.registry import shared_model
from ..model.traction import straight_state
from ..numbers import real_array
from ..model import VehicleModel
from ..trim import Trimmer, TrimResult
from ..typing import FloatArray
from ..vehicle import Vehicle, load_vehicle
from ..vehicle.files import VehicleLike

#: the slips over which the tractive effort is searched at each speed
SLIPS = np.linspace(0.0, 0.95, 96)
#: the gradeability's bisection stops at this grade interval, rad
GRADE_TOLERANCE = 1e-4
#: the steepest grade a vehicle file takes (|θ| < π/4), less a margin
STEEPEST = math.pi / 4 - 1e-3


@dataclass
class PerformanceResult:
    """The tractive effort–speed diagram and the gradeability of one vehicle (SI, per speed).

    Attributes
    ----------
    success, message
    vehicle, ground : str
    speed : numpy.ndarray
        Vehicle speeds V, m/s.
    adhesion_effort, engine_effort : numpy.ndarray
        The largest tractive effort the ground gives, and the largest the powertrain drives
        (inf for a vehicle without a powertrain; 0 beyond its top peripheral speed), N.
    motion_resistance, aerodynamic_drag : numpy.ndarray
        N, on level ground.
    gradeability : numpy.ndarray
        The steepest grade with a straight steady state, rad (NaN: none even on level ground).
    grade_limited_by : list of str
        The reason a steeper grade has no steady state.
    """

    success: bool
    message: str
    vehicle: str
    ground: str
    speed: np.ndarray
    adhesion_effort: np.ndarray
    engine_effort: np.ndarray
    motion_resistance: np.ndarray
    aerodynamic_drag: np.ndarray
    gradeability: np.ndarray
    grade_limited_by: list = field(default_factory=list)

    COLUMNS = ("speed", "adhesion_effort", "engine_effort", "motion_resistance", "aerodynamic_drag", "gradeability")
    UNITS = {"speed": "m/s", "adhesion_effort": "N", "engine_effort": "N", "motion_resistance": "N",
             "aerodynamic_drag": "N", "gradeability": "rad"}

    @property
    def available_effort(self) -> np.ndarray:
        """min(adhesion, engine), N."""
        return np.minimum(self.adhesion_effort, self.engine_effort)

    def rows(self) -> list[dict[str, Any]]:
        def clean(value: float) -> float | None:
            return float(value) if math.isfinite(value) else None

        return [{**{name: clean(getattr(self, name)[k]) for name in self.COLUMNS},
                 "available_effort": clean(self.available_effort[k]), "grade_limited_by": self.grade_limited_by[k]}
                for k in range(self.speed.size)]

    def to_dict(self) -> dict[str, Any]:
        return {"success": self.success, "message": self.message, "vehicle": self.vehicle, "ground": self.ground,
                "units": dict(self.UNITS, available_effort="N"), "rows": self.rows()}


def performance(vehicle: VehicleLike, speeds: ArrayLike, *, gradeability: bool = True) -> PerformanceResult:
    """The tractive effort–speed diagram and (with ``gradeability``) the gradeability of
    ``vehicle`` at ``speeds`` (m/s, > 0); see the module docstring.

    Notes
    -----
    At speed V and slip i every contact runs at V_p = V/(1 − i) with the hull at u = V under the
    static loads; the tractive effort is ΣF_x of the force law (or the soil's shear), the motion
    resistance the contacts' resistances. The engine limit is the largest ΣF_x over the slips with
    ΣF_x V_p ≤ η_t P_max and V_p ≤ V_p,max, solved to rounding where the power bound is active.
    """
    vehicle = load_vehicle(vehicle)
    grid = real_array(speeds, "speeds")
    if grid.size == 0 or not np.all(np.isfinite(grid) & (grid > 0)):
        raise SpecificationError("give speeds > 0 m/s (a list or start:stop:step)")
    model = shared_model(vehicle)
    p = model.parameters(vehicle)
    rows = [_at_speed(vehicle, model, p, float(v)) for v in grid]
    adhesion, engine, resistance = (np.array(column) for column in zip(*rows))
    hull, air = vehicle.hull, vehicle.environment.air_density
    drag = 0.5 * air * hull.frontal_area * hull.drag_coefficient * grid ** 2
    grades, reasons = np.full(grid.size, np.nan), [""] * grid.size
    if gradeability:
        for k, v in enumerate(grid):
            grades[k], reasons[k] = steepest_grade(vehicle, float(v))
    finite = bool(np.all(np.isfinite(resistance)))
    mobile = bool(np.all(np.isfinite(adhesion)))
    message = (f"{vehicle.name} on {vehicle.ground.label}: tractive effort and gradeability at {grid.size} speeds"
               if finite and mobile else
               f"{vehicle.name} on {vehicle.ground.label}: immobilised — it sinks deeper than its wheels' radius or "
               "its hull's ground clearance, outside the soil model" if finite else
               "the force law gave non-finite forces; check the ground parameters")
    finite = finite and mobile
    return PerformanceResult(finite, message, vehicle.name, vehicle.ground.label, grid.copy(), adhesion, engine,
                             resistance, drag, grades, reasons)


def _at_speed(vehicle: Vehicle, model: VehicleModel, p: FloatArray, speed: float) -> tuple[float, float, float]:
    """(adhesion limit, engine limit, motion resistance) at ``speed``."""
    kind = vehicle.steering_kind

    def forces(slip: float) -> tuple[float, float, float]:
        peripheral = speed / (1.0 - slip)
        inputs = np.array(kind.inputs(0.0, peripheral), dtype=float)
        state = straight_state(model, speed, inputs, p)
        shear, _, resistance, _ = evaluate(model.traction_forces, [state, inputs, p])
        return float(np.sum(shear)), float(np.sum(resistance)), peripheral

    table = [forces(i) for i in SLIPS]
    effort = np.array([t[0] for t in table])
    if not _mobile(vehicle, model, p, speed):
        return math.nan, math.nan, table[0][1]
    adhesion = float(effort.max())
    resistance = table[0][1]
    pt = vehicle.powertrain
    if pt is None:
        return adhesion, math.inf, resistance
    power = pt.transmission_efficiency * pt.max_power
    feasible = [k for k, (f, _, vp) in enumerate(table) if f * vp <= power and vp <= pt.max_peripheral_speed]
    if not feasible:
        return adhesion, 0.0, resistance
    best = max(feasible, key=lambda k: effort[k])
    following = best + 1
    if following < SLIPS.size and following not in feasible and effort[following] > effort[best] \
            and table[following][2] <= pt.max_peripheral_speed:  # the power bound is active between them
        def surplus(slip: float) -> float:  # the drive's power beyond the engine's
            force, _, peripheral = forces(slip)
            return force * peripheral - power

        from scipy.optimize import brentq  # here: SciPy's import is deferred to where it is used

        slip = brentq(surplus, SLIPS[best], SLIPS[following], xtol=1e-14)
        return adhesion, forces(slip)[0], resistance
    return adhesion, float(effort[best]), resistance


def _mobile(vehicle: Vehicle, model: VehicleModel, p: FloatArray, speed: float) -> bool:
    """Whether the vehicle stands on the ground rather than in it: the static sinkage within a
    wheel's radius or a track's hull clearance (soft ground; :mod:`handling.model.soft_ground`)."""
    inputs = np.array(vehicle.steering_kind.inputs(0.0, speed), dtype=float)
    sinkage = np.asarray(evaluate(model.traction_forces, [straight_state(model, speed, inputs, p), inputs, p])[3])
    if not sinkage.size or not np.any(sinkage):
        return True
    diameter = vehicle.axles.wheel_diameter
    limit = (vehicle.hull.ground_clearance if vehicle.contact == "track" else
             None if diameter is None else 0.5 * diameter)
    return bool(limit is None or np.max(sinkage) <= limit)


def steepest_grade(vehicle: Vehicle, speed: float) -> tuple[float, str]:
    """The steepest grade (rad) with a straight steady state at ``speed``, and the reason a
    steeper one has none; (NaN, reason) when even the level road has none."""
    def trial(grade: float) -> TrimResult:
        environment = dataclasses.replace(vehicle.environment, grade=grade)
        return Trimmer(dataclasses.replace(vehicle, environment=environment)).solve(radius=math.inf, speed=speed)

    level = trial(0.0)
    if not level.success:
        return math.nan, level.reason
    steepest = trial(STEEPEST)
    if steepest.success:
        return STEEPEST, "none"
    low, high, reason = 0.0, STEEPEST, steepest.reason
    while high - low > GRADE_TOLERANCE:
        middle = 0.5 * (low + high)
        result = trial(middle)
        if result.success:
            low = middle
        else:
            high, reason = middle, result.reason
    return low, reason
