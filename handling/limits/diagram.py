"""The steady states along the steering input: the bifurcation picture and the handling diagram.

:func:`steady_state_diagram` traces two branches of steady states connected to straight driving
(:class:`~handling.limits.continuation.Branch`, through their folds until they return to straight
driving or end at a validity limit) and linearises the dynamics at every point (eigenvalues of
∂f/∂(u, v, r) at the point's inputs):

* **along the steering input at a fixed mean speed input** — the inputs a driver holds. Here the
  steady states are the roots of f(x, u) = 0 at fixed u, so a turning point of the steering input
  is a saddle-node bifurcation: one eigenvalue of A passes through zero there (det A = 0; the
  fold is located on the extended system and tested against the linearisation). Stable and
  unstable segments, the folds and the changes of stability show how a vehicle goes from neutral
  to oversteer to a spin;
* **at a fixed speed** — the handling diagram (Pacejka, *Tyre and Vehicle Dynamics* §1.3): the
  lateral acceleration V²/R against L_eq/R − δ, where L_eq is the low-speed steering input per
  curvature of the linear model (the wheelbase of a two-axle car; about B for a skid steerer), so
  that a neutral vehicle stays on the vertical axis, an understeerer moves left of it and an
  oversteerer right. For skid steerers σ takes the place of δ. The tightest turn at that speed
  (the limit of :func:`~handling.limits.limits`) is where its curvature is largest.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import dataclass

import numpy as np

from ..model import LinearCriteria
from ..model.linearise import linearise
from ..trim import Trimmer
from ..trim.residual import robust_start
from ..typing import FloatArray
from ..vehicle.files import VehicleLike
from .continuation import Branch, BranchEnd



@dataclass
class Trace:
    """One branch, point by point (arrays along it).

    Attributes
    ----------
    steering_input, curvature, speed, lateral_acceleration, sideslip : numpy.ndarray
        rad or -, 1/m, m/s, V²/R in m/s², rad.
    least_damped : numpy.ndarray
        The largest real part of the eigenvalues, 1/s.
    stable : numpy.ndarray of bool
    folds : list of dict
        The turning points of the free quantity, located on the extended system: ``steering_input``,
        ``curvature``, ``speed``, ``lateral_acceleration``, ``least_damped`` (the eigenvalue nearest
        zero's real part) and ``exact``.
    stability_changes : list of int
        Indices after which ``stable`` changes.
    tightest : int
        Index of the largest |curvature|.
    end : str
        Why the trace ends.
    """

    steering_input: np.ndarray
    curvature: np.ndarray
    speed: np.ndarray
    lateral_acceleration: np.ndarray
    sideslip: np.ndarray
    least_damped: np.ndarray
    stable: np.ndarray
    folds: list
    stability_changes: list
    tightest: int
    end: str

    def to_dict(self) -> dict:
        return {name: (value.tolist() if isinstance(value, np.ndarray) else value)
                for name, value in self.__dict__.items()}


@dataclass
class SteadyStateDiagram:
    """The steady states of one vehicle along the steering input, from straight driving at ``speed``.

    Attributes
    ----------
    vehicle, symbol : str
    speed : float
        m/s: the speed held by ``at_speed``, and of the straight driving ``along_input`` starts from
        (at that straight run's mean speed input).
    equivalent_wheelbase : float
        L_eq, m.
    along_input : Trace
        Along the steering input at a fixed mean speed input (the bifurcation picture).
    at_speed : Trace
        At the fixed speed (the handling diagram).
    """

    vehicle: str
    speed: float
    symbol: str
    equivalent_wheelbase: float
    along_input: Trace
    at_speed: Trace

    @property
    def handling_abscissa(self) -> np.ndarray:
        """L_eq/R − steering input along ``at_speed`` (rad or -), the abscissa of the handling diagram."""
        return self.equivalent_wheelbase * self.at_speed.curvature - self.at_speed.steering_input

    def to_dict(self) -> dict:
        return {"vehicle": self.vehicle, "speed": self.speed, "equivalent_wheelbase": self.equivalent_wheelbase,
                "along_input": self.along_input.to_dict(), "at_speed": self.at_speed.to_dict()}


def steady_state_diagram(vehicle: VehicleLike, speed: float, *, direction: str = "left", trimmer: Trimmer | None = None,
                         max_points: int = 400) -> SteadyStateDiagram:
    """Both traces of the module docstring from straight driving at ``speed``; at most
    ``max_points`` points of each are linearised."""
    engine = trimmer if trimmer is not None else Trimmer(vehicle)
    sign = 1.0 if direction == "left" else -1.0
    model, p = engine.model, engine.p
    kind = model.steering
    state, inputs, _ = engine.solve(radius=math.inf, speed=speed).check().solution()
    w = np.array([state["u"], state["v"], state["r"], *[inputs[name] for name in model.input_names]])
    z = robust_start(model, w, p)
    mean = float(kind.mean_speed_input(*model.trim_layout.inputs(w)))
    along = Branch(model, p, "steering_input", mean, engine.options)
    limit = kind.diagram_bound()
    end = along.follow(along.polish(np.concatenate([z, [0.0]])), sign, bound=limit, return_share=0.0,
                       max_step=0.02)
    along_trace = _trace(engine, along, end, sign, max_points)
    at = Branch(model, p, "curvature", speed, engine.options)
    end = at.follow(at.polish(np.concatenate([z, [0.0]])), sign, bound=1e3, return_share=0.0, max_step=0.02)
    at_trace = _trace(engine, at, end, sign, max_points)
    linear = LinearCriteria.static(engine.vehicle)
    return SteadyStateDiagram(engine.vehicle.name, float(speed), kind.symbol, float(linear.equivalent_wheelbase),
                              along_trace, at_trace)


def _describe(engine: Trimmer, Y: FloatArray) -> tuple[float, float, float, float, float]:
    """Steering input, curvature, speed and the least damped eigenvalue's real part at Y."""
    model, p = engine.model, engine.p
    lin = linearise(model, model.trim_layout.model_state(model, Y, p), model.trim_layout.inputs(Y), p)
    speed = math.hypot(Y[0], Y[1])
    return (float(model.steering.steering_input(*model.trim_layout.inputs(Y))), Y[2] / speed, speed,
            max(e.real for e in lin.eigenvalues), min(abs(e) for e in lin.eigenvalues))


def _trace(engine: Trimmer, branch: Branch, end: BranchEnd, sign: float, max_points: int) -> Trace:
    kept: Iterable[int] = range(len(end.path))
    if len(end.path) > max_points:
        kept = np.unique(np.linspace(0, len(end.path) - 1, max_points).astype(int))
    # the path with its exact folds in place (each after the step it was found on)
    points = sorted([((int(k), 0), end.path[k]) for k in kept]
                    + [((fold.after, 1), fold.Y) for fold in end.folds], key=lambda item: item[0])
    path = np.array([Y for _, Y in points])
    rows = np.array([_describe(engine, Y)[:4] for Y in path])
    steering, curvature, speed, least = rows.T
    stable = least < 0
    folds = []
    for fold in end.folds:
        s, k, v, re, nearest = _describe(engine, fold.Y)
        folds.append({"steering_input": s, "curvature": k, "speed": v, "lateral_acceleration": v * v * k,
                      "least_damped": re, "smallest_eigenvalue": nearest, "exact": fold.exact})
    changes = [k for k in range(len(stable) - 1) if stable[k] != stable[k + 1]]
    return Trace(steering, curvature, speed, speed ** 2 * curvature, np.arctan2(path[:, 1], path[:, 0]), least,
                 stable, folds, changes, int(np.argmax(sign * curvature)), end.kind)
