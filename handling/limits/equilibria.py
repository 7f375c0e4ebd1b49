"""Every steady state at one operating point, and which of them lie on the branch from straight driving.

:func:`equilibria` finds the roots of the trim equations at a radius and speed within the model's
validity (the acceptance rule of :mod:`handling.trim.acceptance`) by *deflation* (Farrell, Birkisson
and Funke 2015): Newton on M(z) G(z), M(z) = Π_k (1 + 1/‖S⁻¹(z − z_k)‖²), which keeps every root
z_k already found from attracting the iteration again, started from a grid of steering inputs and
sideslips across the validity range, from the trim and from the states where the branch connected
to straight driving crosses the radius. That branch is traced at the speed by continuation
(:class:`~handling.limits.continuation.Branch`) through its folds until it returns to straight
driving or ends at a validity limit; a root is *connected* when it is one of its crossings.
Each root is linearised on the model graph (eigenvalues of ∂f/∂(u, v, r); stable when every real
part is negative).

Deflation with a finite set of starts finds the roots it finds: a root that no start reaches is
missed (more starts: ``starts``). Connected roots are found by construction (the crossings).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from .. import interrupts
from ..model.linearise import linearise
from ..inputs import as_float
from ..numbers import count, finite, positive
from ..errors import SpecificationError, TrimError
from ..model import VehicleModel
from ..trim import TrimEngine, Trimmer, TrimResult
from ..trim.acceptance import REASONS, verify
from ..trim.connected import Traces, connected_branch
from ..trim.residual import robust_residual, robust_start
from ..trim.spec import Specification
from ..trim.validity import steady_outputs
from ..trim.branch_equations import KEYS, scales, unknown_count
from ..typing import FloatArray
from ..units import to_shown, to_si
from ..vehicle import SteeringKind
from ..vehicle.files import VehicleLike

#: most roots one deflated solve keeps away from
DEFLATION_SLOTS = 12
#: two roots closer than this (scaled max norm) are one
SAME_ROOT = 1e-6
#: the default start grid: steering inputs across the range by sideslips (deg)
SIDESLIPS_DEG = (-40.0, -15.0, 0.0, 15.0, 40.0)
STEERING_STARTS = 9


@dataclass
class Equilibrium:
    """One steady state at the point.

    Attributes
    ----------
    steering_input : float
        δ (rad) or σ.
    sideslip : float
        rad.
    stable : bool
        Every eigenvalue of the linearised (u, v, r) dynamics has a negative real part.
    connected : bool
        On the branch of steady states connected to straight driving at this speed.
    eigenvalues : list of complex
    inputs : dict
        The vehicle's inputs (SI).
    state : dict
        u, v, r.
    wheel_slip : float
        The largest ``|s_x|`` of any contact (a spinning or locked wheel or track).
    """

    steering_input: float
    sideslip: float
    stable: bool
    connected: bool
    eigenvalues: list
    inputs: dict
    state: dict
    wheel_slip: float

    def to_dict(self) -> dict:
        return {"steering_input": self.steering_input, "sideslip": self.sideslip, "stable": self.stable,
                "connected": self.connected, "eigenvalues": [[float(e.real), float(e.imag)] for e in self.eigenvalues],
                "inputs": dict(self.inputs), "state": dict(self.state), "wheel_slip": self.wheel_slip}


@dataclass
class EquilibriaResult:
    """Every steady state found at (radius, speed), the connected ones first."""

    vehicle: str
    radius: float
    speed: float
    equilibria: list = field(default_factory=list)

    @property
    def success(self) -> bool:
        return bool(self.equilibria)

    @property
    def connected(self) -> list:
        return [e for e in self.equilibria if e.connected]

    @property
    def message(self) -> str:
        if not self.equilibria:
            return (f"{self.vehicle}: no steady state at R = {self.radius:g} m, V = {self.speed:g} m/s within the "
                    "model's validity")
        stable = sum(e.stable for e in self.equilibria)
        return (f"{self.vehicle} at R = {self.radius:g} m, V = {self.speed:g} m/s: {len(self.equilibria)} steady "
                f"state(s), {len(self.connected)} connected to straight driving, {stable} stable")

    def to_dict(self) -> dict:
        return {"vehicle": self.vehicle, "radius": self.radius, "speed": self.speed, "success": self.success,
                "message": self.message, "equilibria": [e.to_dict() for e in self.equilibria]}


def _deflated_solver(model: VehicleModel, slots: int) -> ca.Function:
    """Newton on the deflated trim residual: ``(z0, [c, p, roots, mask, scale]) -> z``."""
    def build() -> ca.Function:
        n = unknown_count(model)
        z = ca.SX.sym("z", n)
        c, p = ca.SX.sym("c", 2), ca.SX.sym("p", len(model.parameter_names))
        roots, mask, scale = ca.SX.sym("roots", n, slots), ca.SX.sym("mask", slots), ca.SX.sym("scale", n)
        G = robust_residual(model, KEYS)(z, ca.vertcat(c, p))
        factor: ca.SX | int = 1
        for k in range(slots):
            distance = ca.sumsqr((z - roots[:, k]) / scale)
            factor = factor * (1 + mask[k] / distance)
        residual = ca.Function("deflated", [z, ca.vertcat(c, p, ca.vec(roots), mask, scale)], [factor * G])
        return ca.rootfinder("trim_deflated", "newton", residual,
                             {"abstol": 1e-10, "abstolStep": 1e-14, "max_iter": 60, "line_search": True,
                              "error_on_fail": False, "show_eval_warnings": False})

    return model.function(("trim_deflated", slots), build)


def equilibria(vehicle: VehicleLike, radius: float, speed: float, *, starts: int = STEERING_STARTS,
               trimmer: TrimEngine | None = None) -> EquilibriaResult:
    """Every steady state found at a radius and speed (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    radius : float
        m, signed (+ left); not 0 and finite (straight driving: ``inf`` is accepted too).
    speed : float
        m/s, > 0.
    starts : int
        Steering inputs of the start grid (each with :data:`SIDESLIPS_DEG`).
    trimmer : Trimmer, optional

    Returns
    -------
    EquilibriaResult
        The connected roots first (by steering input), then the others.
    """
    engine = trimmer if trimmer is not None else Trimmer(vehicle)
    radius = as_float(radius, "radius", infinite=True)  # booleans, strings, huge integers, NaN refused by name
    starts = count(starts, "starts", none=False)
    if radius == 0:
        raise SpecificationError(f"radius must be non-zero (a turn on the spot has no speed), got {radius!r}")
    speed = positive(speed, "speed")
    curvature = 0.0 if math.isinf(radius) else 1.0 / finite(radius, "radius")
    model, p = engine.model, engine.p
    n = unknown_count(model)
    scale = scales(model, "curvature", speed)[:n]
    c = np.array([curvature, speed])
    spec = Specification(KEYS, c[:, None], KEYS, c[:, None])
    found: list[np.ndarray] = []

    def accept(z: FloatArray | None) -> bool:
        if z is None or not np.all(np.isfinite(z)):
            return False
        G = np.array(robust_residual(model, KEYS)(z, np.concatenate([c, p]))).ravel()
        residual = float(np.max(np.abs(G)))
        y = _outputs(model, z, p)
        code = verify(model, engine.options, spec, model.trim_layout.steady(z)[:, None], np.array([residual]), y[:, None],
                      np.array([1.0]))[0]
        if code != "ok":
            return False
        if any(np.max(np.abs((z - other) / scale)) < SAME_ROOT for other in found):
            return False
        found.append(z)
        return True

    connected = _crossings(engine, curvature, speed)
    for z in connected:
        accept(z)
    result = engine.solve(radius=radius, speed=speed)
    if result.success:
        state, inputs, _ = result.solution()
        w = np.array([state["u"], state["v"], state["r"], *[inputs[name] for name in model.input_names]])
        accept(_newton(model, robust_start(model, w, p), c, p, found, scale))
    for guess in _starts(engine, curvature, speed, starts):
        accept(_newton(model, robust_start(model, guess, p), c, p, found, scale))
    out = []
    for z in found:
        is_connected = any(np.max(np.abs((z - other) / scale)) < SAME_ROOT for other in connected)
        layout = model.trim_layout
        lin = linearise(model, layout.model_state(model, z, p), layout.inputs(z), p)
        y = model.output_dict(_outputs(model, z, p))
        state, inputs = layout.named(z)
        out.append(Equilibrium(
            steering_input=float(model.steering.steering_input(*layout.inputs(z))),
            sideslip=float(math.atan2(state["v"], state["u"])),
            stable=bool(lin.stable), connected=is_connected, eigenvalues=[complex(e) for e in lin.eigenvalues],
            inputs=inputs, state=state,
            wheel_slip=float(max(abs(y[f"sx_{c_}"]) for c_ in model.contact_names))))
    out.sort(key=lambda e: (not e.connected, abs(e.steering_input)))
    return EquilibriaResult(engine.vehicle.name, radius, speed, out)


def _outputs(model: VehicleModel, z: FloatArray, p: FloatArray) -> FloatArray:
    return np.array(steady_outputs(model, z, p)).ravel()


def _newton(model: VehicleModel, z0: FloatArray, c: FloatArray, p: FloatArray, found: list[FloatArray],
            scale: FloatArray) -> FloatArray | None:
    """A root of the deflated system from z0 (None if it did not converge)."""
    n = unknown_count(model)
    slots = DEFLATION_SLOTS
    roots = np.zeros((n, slots))
    mask = np.zeros(slots)
    for k, z in enumerate(found[-slots:]):
        roots[:, k], mask[k] = z, 1.0
    q = np.concatenate([c, p, roots.T.ravel(), mask, scale])
    with interrupts.solver_call() as call:
        z = np.array(_deflated_solver(model, slots)(z0, q)).ravel()
    return None if call.failed else z


def _starts(engine: TrimEngine, curvature: float, speed: float, count: int) -> list[np.ndarray]:
    """First guesses w over steering inputs and sideslips."""
    kind = engine.vehicle.steering_kind
    limit = kind.steering_limit(engine.options.max_steer_angle)
    guesses = []
    for steering in np.linspace(-limit, limit, count):
        for beta in to_si("sideslip", SIDESLIPS_DEG):
            u, v = speed * math.cos(beta), speed * math.sin(beta)
            inputs = np.array(kind.inputs(steering, speed), dtype=float).ravel()
            guesses.append(np.array([u, v, curvature * speed, *inputs]))
    return guesses


def _crossings(engine: TrimEngine, curvature: float, speed: float) -> list[np.ndarray]:
    """The states where the branch connected to straight driving at ``speed`` has ``curvature``: the
    branch every trim's certificate traces (:class:`handling.trim.connected.Traces`), polished at
    each crossing."""
    begun = connected_branch(engine.vehicle, engine.model, engine.p, engine.options, engine.linear, "speed", speed)
    if begun is None:  # no straight driving the branch equations hold: no branch to follow
        return []
    branch, start = begun
    if curvature == 0:
        return [start[:-1]]
    path = Traces(engine).path("speed", speed, math.copysign(1.0, curvature))
    out = []
    for a, b in zip(path[:-1], path[1:]):
        if (a[-1] - curvature) * (b[-1] - curvature) <= 0 and a[-1] != b[-1]:
            share = (curvature - a[-1]) / (b[-1] - a[-1])
            guess = a + share * (b - a)
            guess[-1] = curvature
            try:
                Y = branch.polish(guess)
            except TrimError:  # this crossing could not be polished: skip it
                continue
            if abs(Y[-1] - curvature) <= 1e-12 * max(1.0, abs(curvature)):
                out.append(Y[:-1])
    return out


@dataclass
class BranchCheck:
    """What :func:`check_trim` found at a trim's point.

    Attributes
    ----------
    result : TrimResult
        The trim on the branch connected to straight driving (the trim itself when it is there;
        the connected steady state when the solver had found another; a failure with reason
        ``not_connected`` when no steady state there is connected).
    stable, connected : bool or None
        Of ``result`` (None when it failed).
    other_steady_states : list of Equilibrium
        The other valid steady states at the point.
    replaced : bool
        Whether the solver's root was off the branch and has been replaced.
    """

    result: TrimResult
    stable: bool | None
    connected: bool | None
    other_steady_states: list[Equilibrium]
    replaced: bool = False

    def to_dict(self) -> dict:
        return {"stable": self.stable, "connected": self.connected,
                "other_steady_states": [{k: v for k, v in e.to_dict().items()
                                         if k in ("steering_input", "sideslip", "stable", "connected", "inputs")}
                                        for e in self.other_steady_states]}


def check_trim(trimmer: TrimEngine, result: TrimResult) -> BranchCheck:
    """The steady states at a trim's radius and speed, and whether the trim is the connected one
    (``handling trim --equilibria``). A trim that failed for a reason other than ``not_connected``
    is returned as it is; one that failed with it (its root had no certificate,
    :mod:`handling.trim.connected`) gets the search too, which finds connected roots beyond the
    reach of the trim's homotopies."""
    if not result.success and not (result.reason == "not_connected" and {"radius", "speed"} <= set(result.spec)):
        return BranchCheck(result, None, None, [])
    if result.success:
        outputs = result.solution()[2]
        radius, speed = outputs["radius"], outputs["speed"]
    else:
        radius, speed = result.spec["radius"], result.spec["speed"]
    found = equilibria(trimmer.vehicle, radius, speed, trimmer=trimmer)
    model = trimmer.model
    scale = model.trim_layout.steady(scales(model, "curvature", speed))
    mine = []
    if result.success:
        state, inputs, _ = result.solution()
        w = np.array([state["u"], state["v"], state["r"], *[inputs[name] for name in model.input_names]])

        def same(e: Equilibrium) -> bool:
            other = np.array([e.state["u"], e.state["v"], e.state["r"], *[e.inputs[k] for k in model.input_names]])
            return np.max(np.abs((w - other) / scale)) < 1e-6

        mine = [e for e in found.equilibria if same(e)]
    if mine and mine[0].connected:
        others = [e for e in found.equilibria if e is not mine[0]]
        kept = result if result.connected else dataclasses.replace(result, connected=True)
        return BranchCheck(kept, mine[0].stable, True, others)
    connected = found.connected
    if not connected:
        failed = _not_connected(result, found, model.steering)
        return BranchCheck(failed, None, None, found.equilibria)
    chosen = connected[0]
    guess = [chosen.state["u"], chosen.state["v"], chosen.state["r"], *[chosen.inputs[k] for k in model.input_names]]
    again = trimmer.solve(guess=guess, continuation=False, **result.spec)
    if not again.success:
        return BranchCheck(_not_connected(result, found, model.steering), None, None, found.equilibria)
    others = [e for e in found.equilibria if e is not chosen]
    return BranchCheck(dataclasses.replace(again, connected=True), chosen.stable, True, others, replaced=True)


def _not_connected(result: TrimResult, found: EquilibriaResult, kind: SteeringKind) -> TrimResult:
    shown = ", ".join(f"{kind.equation(e.steering_input)} ({'stable' if e.stable else 'unstable'}, sideslip "
                      f"{to_shown('sideslip', e.sideslip):.1f} deg)" for e in found.equilibria) or "none"
    message = (f"{REASONS['not_connected']}; the "
               f"steady states found here are {shown} (see 'handling equilibria')")
    return dataclasses.replace(result, success=False, reason="not_connected", message=message, state=None,
                               inputs=None, outputs=None, connected=None,
                               closest=result if result.success else result.closest)
