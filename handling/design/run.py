"""Solve a design, write the vehicle file, and verify every target on the file written.

:func:`design` solves the :class:`~handling.design.problem.DesignProblem` of a specification; on
success it writes the designed vehicle as a vehicle file, loads that file back, trims every point
with the trim engine and computes every target there — a linear criterion by the stability
analysis (:func:`handling.stability.analyser`), anything else from the trim — so that the table
of targets before and after is what the file gives, not what the optimiser believed. A target
that cannot be met gives the closest design (least squares on the violations, the trims still
holding) and what stops it: the bounds and the validity margins active there.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any


from ..errors import VehicleError
from ..model.linear import LINEAR_QUANTITIES
from ..stability import analyser
from ..tabular import atomic_write, path_error
from ..trim import Trimmer
from ..vehicle import Vehicle, load_vehicle, vehicle_toml
from .problem import DesignProblem
from .spec import DesignSpec, Point, Target, read_spec

#: a verified target counts as met within this (absolute, or relative to the value)
MET = 1e-6


@dataclass
class TargetRow:
    """One target (or the objective) before and after."""

    quantity: str
    point: str
    wanted: str
    before: float
    after: float
    met: bool

    def to_dict(self) -> dict:
        return {"quantity": self.quantity, "point": self.point, "wanted": self.wanted,
                "before": _clean(self.before), "after": _clean(self.after), "met": self.met}


@dataclass
class DesignResult:
    """The outcome of :func:`design`.

    Attributes
    ----------
    success : bool
        Every target met, verified on the file written.
    message : str
    vehicle : Vehicle or None
        The design (the closest one when the targets cannot be met).
    parameters : dict
        Each free key: ``before`` and ``after`` (SI) and whether it ended at a bound.
    targets : list of TargetRow
    objective : TargetRow or None
    stopped_by : list of str
        The bounds and validity margins active at the design (why it goes no further).
    path : Path or None
        The vehicle file written (only on success).
    iterations : int
        IPOPT iterations.
    """

    success: bool
    message: str
    vehicle: Vehicle | None = None
    parameters: dict[str, Any] = field(default_factory=dict)
    targets: list[TargetRow] = field(default_factory=list)
    objective: TargetRow | None = None
    stopped_by: list[str] = field(default_factory=list)
    path: Path | None = None
    iterations: int = 0

    def to_dict(self) -> dict:
        return {"success": self.success, "message": self.message,
                "vehicle": None if self.vehicle is None else self.vehicle.name,
                "file": None if self.path is None else str(self.path), "parameters": self.parameters,
                "targets": [t.to_dict() for t in self.targets],
                "objective": None if self.objective is None else self.objective.to_dict(),
                "stopped_by": list(self.stopped_by), "iterations": self.iterations}


def _clean(value: float | None) -> float | None:
    return float(value) if value is not None and math.isfinite(value) else None


def _measure(vehicle: Vehicle, name: str, point: Point | None, free_values: Mapping[str, float]) -> float:
    """A quantity of the vehicle, measured the way a user would: trim, then the stability analysis."""
    if point is None:
        return float(free_values[name])
    result = Trimmer(vehicle).solve(radius=point.radius, speed=point.speed)
    if not result.success:
        return math.nan
    if name in LINEAR_QUANTITIES:
        return float(getattr(analyser(vehicle).at_trim(radius=point.radius, speed=point.speed,
                                                       sensitivities=False).check().linear, name))
    state, inputs, outputs = result.solution()
    if name in inputs:
        return float(inputs[name])
    if name in ("u", "v", "r"):
        return float(state[name])
    if name == "steering_input":
        return float(result.steering_input)
    return float(outputs[name])


def _met(target: Target, value: float) -> bool:
    if not math.isfinite(value):
        return False
    if target.value is not None:
        return abs(value - target.value) <= MET * max(1.0, abs(target.value))
    return target.lower - MET * max(1.0, abs(target.lower)) <= value <= target.upper + MET * max(1.0, abs(target.upper))


def design(spec: DesignSpec | str | os.PathLike[str], out: str | os.PathLike[str] | None = None) -> DesignResult:
    """Solve a design specification (a :class:`DesignSpec` or a path) and, on success, write the
    vehicle file ``out`` (default: nothing written) and verify it (see the module docstring)."""
    spec = read_spec(spec) if not isinstance(spec, DesignSpec) else spec
    problem = DesignProblem(spec)
    solution = problem.solve()
    closest = not solution.success
    if closest:
        solution = problem.solve(least_squares=True)
    try:
        vehicle = problem.vehicle_of(solution.xi)
    except VehicleError as error:  # the NLP left the file's own validity (e.g. a track shorter than its span)
        return DesignResult(False, f"the optimiser ended at parameters the vehicle file does not accept: {error}",
                            iterations=solution.iterations)
    path = None
    if out is not None and not closest:
        path = Path(out)
        try:
            with atomic_write(path, "w", "vehicle file") as handle:
                handle.write(vehicle_toml(vehicle, f"designed by 'handling design {spec.source}'"))
        except OSError as error:
            raise path_error(path, error) from None
        vehicle = load_vehicle(path)  # verify what was written
    before_values = {f.key: problem._value(f) for f in spec.free}
    after_values = {f.key: float(f.lower + (f.upper - f.lower) * solution.xi[k]) for k, f in enumerate(spec.free)}
    for f in spec.free:
        before_values.setdefault(f.name, before_values[f.key])
        after_values.setdefault(f.name, after_values[f.key])
    rows = []
    for t in spec.targets:
        where = t.point.describe() if t.point is not None else "parameter"
        before = _measure(spec.vehicle, t.quantity, t.point, before_values)
        after = _measure(vehicle, t.quantity, t.point, after_values)
        rows.append(TargetRow(t.quantity, where, t.wanted(), before, after, _met(t, after)))
    objective = None
    if spec.objective is not None:
        o = spec.objective
        where = o.point.describe() if o.point is not None else "parameter"
        objective = TargetRow(o.quantity, where, "minimise" if o.sense > 0 else "maximise",
                              _measure(spec.vehicle, o.quantity, o.point, before_values),
                              _measure(vehicle, o.quantity, o.point, after_values), True)
    stopped = [f"{f.key} at its {side} bound {f.lower if side == 'lower' else f.upper:g}"
               for f, side in solution.active_bounds]
    stopped += sorted({f"{m.reason.replace('_', ' ')}" + (f" of {m.contact}" if m.contact else "")
                       + f" at {spec.points[j].describe()}" for j, m in solution.active_margins})
    parameters = {f.key: {"before": before_values[f.key], "after": after_values[f.key],
                          "at_bound": any(f is b for b, _ in solution.active_bounds)} for f in spec.free}
    met = all(r.met for r in rows)
    if closest or not met:
        message = (f"the targets cannot be met within the bounds: the closest design (least squares) misses "
                   f"{', '.join(r.quantity for r in rows if not r.met) or 'none'}; stopped by "
                   f"{'; '.join(stopped) or 'the trim equations (no bound or margin active)'}")
        return DesignResult(False, message, vehicle, parameters, rows, objective, stopped, None, solution.iterations)
    message = (f"design found in {solution.iterations} IPOPT iterations; every target verified on "
               f"{path if path is not None else 'the designed vehicle'}")
    if stopped:
        message += f"; active: {'; '.join(stopped)}"
    return DesignResult(True, message, vehicle, parameters, rows, objective, stopped, path, solution.iterations)
