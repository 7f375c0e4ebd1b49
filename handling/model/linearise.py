"""Exact linearisation of the vehicle model at an operating point.

:func:`linearise` differentiates the model graph (``VehicleModel.f`` and ``VehicleModel.outputs``)
with CasADi at a state and input, giving the state-space matrices

.. math::
    \\delta\\dot x = A\\,\\delta x + B\\,\\delta u, \\qquad \\delta y = C\\,\\delta x + D\\,\\delta u

in the body-frame states x = (u, v, r) (and the states of the model's parts,
:mod:`handling.model.parts`), the vehicle's two inputs and every named output, with the
modes of A (eigenvalues, natural frequencies, damping ratios, time constants) and whether the
operating point is asymptotically stable. The derivatives are exact (automatic differentiation of
the same graph the trim solves), never finite differences. The Jacobian Function is built once per
model and cached.

The ground-position states X, Y, ψ are left out: they do not feed back into (u, v, r) on a level,
uniform ground (the equations of motion do not contain them), so they only add three zero
eigenvalues — pure integrators of the path — that say nothing about the handling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Protocol

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecificationError
from ..typing import FloatArray
from .graph import VehicleModel
from .hull import STATE_NAMES
from .linear import finite_or_none
from .options import SX_OPTIONS
from .registry import Request, model_function

#: The hull's states of the handling dynamics that the linearisation keeps (see the module
#: docstring); a model's parts add theirs (``VehicleModel.linear_state_names``).
LINEAR_STATES = ("u", "v", "r")
LINEAR_STATE_UNITS = ("m/s", "m/s", "rad/s")


class TrimLike(Protocol):
    """A trim's result as :func:`linearise_trim` reads it (:class:`handling.trim.TrimResult`, a layer above)."""

    @property
    def x(self) -> FloatArray: ...
    @property
    def u(self) -> FloatArray: ...
    def check(self) -> object: ...


def _linear_rows(model: VehicleModel) -> list[int]:
    """The rows of the model state that the linearisation keeps, in ``linear_state_names`` order."""
    return [model.state_names.index(name) for name in model.linear_state_names]


def jacobian_function(model: VehicleModel, compiled: bool = False) -> ca.Function:
    """The Function ``(x, u, p) -> (A, B, C, D, xdot, y)`` of a model (built once per model).

    ``x`` is the full state of the model (X, Y, ψ only enter as values; the matrices are taken
    with respect to ``model.linear_state_names``: u, v, r and the parts' states). ``compiled``
    returns it compiled to C (:mod:`handling.model.compiled`, cached on disk).

    Notes
    -----
    ẋ and y are the model form G(a, x, u) at the accelerations a*(x, u) that the load loop
    ρ(a, x, u) = 0 solves (:class:`~handling.model.VehicleModel`). Their Jacobians are
    ∂G/∂z − ∂G/∂a (∂ρ/∂a)⁻¹ ∂ρ/∂z at a* (z the states and inputs; the implicit-function
    theorem): first derivatives of the graph only, where differentiating the loop's Newton steps
    takes the derivatives of their Jacobian ∂ρ/∂a too — a graph of less than half the size (the
    10RWTV: 19 439 instructions instead of 43 078), the same numbers to rounding wherever the loop
    is solved (one step solves the affine loop of firm ground exactly). With open differentials,
    whose speed differences the loop solves too (:meth:`VehicleModel.form_at
    <handling.model.VehicleModel.form_at>` is None), the loop's steps are differentiated.
    """
    return model_function(model, *jacobian_request(model), compiled=compiled)


def jacobian_request(model: VehicleModel) -> Request:
    """The memo key and the build of :func:`jacobian_function`'s Function (for
    :func:`~handling.model.registry.compiled_model_functions`)."""
    def build() -> ca.Function:
        x = ca.SX.sym("x", len(model.state_names))
        u_in = ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.parameter_names))
        rows = _linear_rows(model)
        form = model.form_at
        if form is not None:
            return _implicit_jacobians(model, form, x, u_in, p, rows)
        full = model.f(x, u_in, p)
        xdot = ca.vertcat(*[full[k] for k in rows])
        y = model.outputs(x, u_in, p)
        states = ca.vertcat(*[x[k] for k in rows])
        return ca.Function(
            "handling_jacobians", [x, u_in, p],
            [ca.jacobian(xdot, states), ca.jacobian(xdot, u_in), ca.jacobian(y, states), ca.jacobian(y, u_in),
             xdot, y],
            ["x", "u", "p"], ["A", "B", "C", "D", "xdot", "y"])

    return ("jacobians",), build


def _implicit_jacobians(model: VehicleModel, form: ca.Function, x: ca.SX, u_in: ca.SX, p: ca.SX,
                        rows: list[int]) -> ca.Function:
    """:func:`jacobian_function`'s Function by the implicit-function theorem on the load loop (its
    Notes): ``form`` is :attr:`VehicleModel.form_at`.

    The derivative of G along each state or input z_j is taken with the accelerations moving
    along da/dz_j = −(∂ρ/∂a)⁻¹ ∂ρ/∂z_j, one forward direction each — G(a + S (z − z₀), z) at
    z₀ = z, S = da/dz — rather than ∂G/∂z and ∂G/∂a combined afterwards: the same numbers, and
    C code that compiles in less than half the time (every column finished where it is
    computed)."""
    states = ca.vertcat(*[x[k] for k in rows])
    z = ca.vertcat(states, u_in)
    a = ca.SX.sym("a", 2)
    slope = ca.SX.sym("S", 2, z.numel())
    at = ca.SX.sym("z0", z.numel())
    xdot_a, y_a = form(a + ca.mtimes(slope, z - at), x, u_in, p)
    value = ca.vertcat(*[xdot_a[k] for k in rows], y_a)
    along = ca.Function("jacobians_along", [a, slope, at, x, u_in, p], [value, ca.jacobian(value, z)], SX_OPTIONS)
    loop = model.load_loop(a, x, u_in, p)
    loop_jacobians = ca.Function("load_loop_jacobians", [a, x, u_in, p], [ca.jacobian(loop, a), ca.jacobian(loop, z)],
                                 SX_OPTIONS)
    accel = model.accelerations(x, u_in, p)
    rho_a, rho_z = loop_jacobians(accel, x, u_in, p)
    value, total = along(accel, -ca.solve(rho_a, rho_z), z, x, u_in, p)
    n, m = len(rows), states.numel()
    return ca.Function("handling_jacobians", [x, u_in, p],
                       [total[:n, :m], total[:n, m:], total[n:, :m], total[n:, m:], value[:n], value[n:]],
                       ["x", "u", "p"], ["A", "B", "C", "D", "xdot", "y"], SX_OPTIONS)


@dataclass(frozen=True)
class Mode:
    """One eigenvalue of A and what it means.

    Attributes
    ----------
    eigenvalue : complex
        λ, 1/s.
    natural_frequency : float
        ω_n = ``|λ|``, rad/s.
    damping_ratio : float
        ζ = −Re λ / ``|λ|`` (1 for a stable real mode, < 0 for a growing one).
    time_constant : float
        τ = −1/Re λ, s: the time in which the mode (or its envelope) decays by 1/e; negative for
        a growing mode (its e-folding time), inf for Re λ = 0.
    oscillatory : bool
        Im λ ≠ 0 (one of a complex pair).
    """

    eigenvalue: complex
    natural_frequency: float
    damping_ratio: float
    time_constant: float
    oscillatory: bool

    @classmethod
    def of(cls, eigenvalue: complex) -> "Mode":
        """The mode of one eigenvalue.

        Notes
        -----
        Second-order-system identities: :math:`\\lambda = -\\zeta\\omega_n \\pm i\\omega_n
        \\sqrt{1-\\zeta^2}`, so :math:`\\omega_n = |\\lambda|` and
        :math:`\\zeta = -\\operatorname{Re}\\lambda/|\\lambda|`; the decay time constant is
        :math:`\\tau = 1/(\\zeta\\omega_n) = -1/\\operatorname{Re}\\lambda`.
        """
        lam = complex(eigenvalue)
        magnitude = abs(lam)
        damping = -lam.real / magnitude if magnitude > 0 else 1.0
        tau = -1.0 / lam.real if lam.real != 0 else math.inf
        return cls(lam, magnitude, damping, tau, abs(lam.imag) > 1e-12 * max(magnitude, 1e-300))

    def to_dict(self) -> dict[str, Any]:
        return {"eigenvalue": [self.eigenvalue.real, self.eigenvalue.imag],
                "natural_frequency": self.natural_frequency, "damping_ratio": self.damping_ratio,
                "time_constant": finite_or_none(self.time_constant), "oscillatory": self.oscillatory}


@dataclass
class Linearisation:
    """State-space model of the handling dynamics at one operating point.

    Attributes
    ----------
    vehicle : str
    state_names : list of str
        ``["u", "v", "r"]`` (m/s, m/s, rad/s), then the states of the model's parts.
    input_names : list of str
        The vehicle's inputs (``steer_angle``, ``wheel_speed`` or the two side speeds), SI.
    output_names : list of str
        Every named output of the model, in the order of the rows of C and D.
    state, inputs : numpy.ndarray
        The operating point: the states of ``state_names`` and the two inputs.
    A, B, C, D : numpy.ndarray
        ∂ẋ/∂x (3×3 without parts), ∂ẋ/∂u (3×2), ∂y/∂x, ∂y/∂u, exact.
    xdot : numpy.ndarray
        ẋ at the point (zero at a trim; a linearisation away from equilibrium is still exact,
        but its modes describe the local flow, not the stability of a steady state).
    modes : list of Mode
        One per eigenvalue of A, in order of decreasing real part (the least stable first).
    stable : bool
        All Re λ < 0: small disturbances of (u, v, r) die out.
    """

    vehicle: str
    state_names: list[str]
    input_names: list[str]
    output_names: list[str]
    state: np.ndarray
    inputs: np.ndarray
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    xdot: np.ndarray
    outputs: np.ndarray
    modes: list[Mode] = field(default_factory=list)
    stable: bool = False

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A, 1/s, least stable first."""
        return np.array([m.eigenvalue for m in self.modes])

    @property
    def damping_ratios(self) -> np.ndarray:
        return np.array([m.damping_ratio for m in self.modes])

    @property
    def natural_frequencies(self) -> np.ndarray:
        return np.array([m.natural_frequency for m in self.modes])

    @property
    def time_constants(self) -> np.ndarray:
        return np.array([m.time_constant for m in self.modes])

    def index(self, name: str) -> tuple[str, int]:
        """("state" | "input" | "output", position) of a named signal."""
        for kind, names in (("state", self.state_names), ("input", self.input_names),
                            ("output", self.output_names)):
            if name in names:
                return kind, names.index(name)
        raise SpecificationError(f"unknown signal {name!r}: not a state, input or output of the model")

    def matrix(self, of: str, by: str) -> float:
        """One entry of A, B, C or D by names, e.g. ``matrix("r", "steer_angle")`` = ∂ṙ/∂δ."""
        kind_of, i = self.index(of)
        kind_by, j = self.index(by)
        if kind_by == "output" or kind_of == "input":
            raise SpecificationError("differentiate a state or output with respect to a state or input")
        if kind_of == "state":
            return float((self.A if kind_by == "state" else self.B)[i, j])
        return float((self.C if kind_by == "state" else self.D)[i, j])

    def steady_state_gain(self, of: str, by: str) -> float:
        """Steady-state (zero-frequency) gain of a state or output for a step of one input.

        Notes
        -----
        Setting δẋ = 0: :math:`\\delta x = -A^{-1}B\\,\\delta u`, so the gain matrix is
        :math:`G(0) = -A^{-1}B` for the states and :math:`D - C A^{-1} B` for the outputs.
        For a bicycle model the yaw-rate row is the r/δ of docs/design.md §6.
        """
        kind_of, i = self.index(of)
        kind_by, j = self.index(by)
        if kind_by != "input":
            raise SpecificationError(f"{by!r} is not an input")
        response = -np.linalg.solve(self.A, self.B[:, j])
        if kind_of == "state":
            return float(response[i])
        if kind_of == "output":
            return float(self.C[i] @ response + self.D[i, j])
        raise SpecificationError(f"{of!r} is an input, not a response")

    def characteristic_polynomial(self) -> np.ndarray:
        """Coefficients of det(λI − A), highest power first (leading 1)."""
        return np.real(np.poly(self.A))

    def to_dict(self, outputs: bool = False) -> dict[str, Any]:
        """JSON-ready dict: point, A, B, modes, stability (C and D with ``outputs=True``)."""
        data: dict[str, Any] = {
            "vehicle": self.vehicle, "state_names": self.state_names, "input_names": self.input_names,
            "state": self.state.tolist(), "inputs": self.inputs.tolist(),
            "A": self.A.tolist(), "B": self.B.tolist(),
            "eigenvalues": [[float(l.real), float(l.imag)] for l in self.eigenvalues],
            "modes": [m.to_dict() for m in self.modes], "stable": self.stable,
        }
        if outputs:
            data.update({"output_names": self.output_names, "C": _clean_matrix(self.C),
                         "D": _clean_matrix(self.D)})
        return data


def _clean_matrix(matrix: FloatArray) -> list[list[float | None]]:
    return [[finite_or_none(v) for v in row] for row in matrix]


def decays(eigenvalues: ArrayLike) -> NDArray[np.bool_]:
    """Whether every mode decays: all real parts < 0 (over the last axis, for stacks of points)."""
    return np.all(np.real(eigenvalues) < 0.0, axis=-1)


def linearise(model: VehicleModel, x: ArrayLike, u: ArrayLike, p: ArrayLike | None = None, *,
              compiled: bool = False) -> Linearisation:
    """Exact Jacobians and modes of a model at a state and input.

    Parameters
    ----------
    model : VehicleModel
    x : array_like
        The full model state (``model.state_names``), or a steady state's (u, v, r) or
        (u, v, r, X, Y, ψ), whose parts' states are then taken at their steady values
        (``model.steady_state``), SI.
    u : array_like
        The two inputs, ordered as ``model.input_names``.
    p : array_like, optional
        Parameter vector (default: the model's own vehicle).
    compiled : bool
        Evaluate the Jacobians with the Function compiled to C (same numbers to rounding).

    Returns
    -------
    Linearisation

    Notes
    -----
    A = ∂f/∂x and B = ∂f/∂u of the equations of motion (thesis 3.1–3.24; docs/design.md §4) by
    CasADi's automatic differentiation, including the exactly-resolved load/acceleration loop
    (the loads follow a perturbation). Modes: eigenvalues of A (see :meth:`Mode.of`).
    """
    x = np.asarray(x, dtype=float).ravel()
    hull = len(STATE_NAMES)
    if x.size not in {len(LINEAR_STATES), hull, len(model.state_names)}:
        sizes = sorted({len(LINEAR_STATES), hull, len(model.state_names)})
        raise SpecificationError(f"x must have {', '.join(map(str, sizes[:-1]))} or {sizes[-1]} elements, "
                                 f"got {x.size}")
    u = np.asarray(u, dtype=float).ravel()
    if u.size != len(model.input_names):
        raise SpecificationError(f"u must have {len(model.input_names)} elements, got {u.size}")
    p = model.p if p is None else np.asarray(p, dtype=float).ravel()
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(u))):
        raise SpecificationError("the operating point must be finite")
    if x.size < len(model.state_names) or x.size == len(LINEAR_STATES):  # a steady state's: parts at steady values
        x = np.concatenate([x, np.zeros(len(model.state_names) - x.size)])
        if model.parts:
            x = np.array(model.steady_state(x, u, p)).ravel()
    a, b, c, d, xdot, y = (np.array(value) for value in jacobian_function(model, compiled)(x, u, p))
    eigenvalues = np.linalg.eigvals(a)
    order = np.lexsort((-np.abs(eigenvalues.imag), -eigenvalues.real))
    modes = [Mode.of(eigenvalues[k]) for k in order]
    stable = bool(decays(eigenvalues))
    return Linearisation(vehicle=model.vehicle.name, state_names=list(model.linear_state_names),
                         input_names=list(model.input_names), output_names=list(model.output_names),
                         state=x[_linear_rows(model)].copy(), inputs=u.copy(), A=a, B=b, C=c, D=d,
                         xdot=xdot.ravel(), outputs=y.ravel(), modes=modes, stable=stable)


def linearise_trim(result: TrimLike, model: VehicleModel, p: ArrayLike | None = None) -> Linearisation:
    """Linearise at a successful trim (a :class:`~handling.trim.TrimResult`)."""
    result.check()
    return linearise(model, result.x, result.u, p)


def stable_states(model: VehicleModel, w: ArrayLike, p: ArrayLike, *,
                  compiled: bool | None = None) -> NDArray[np.bool_]:
    """Whether each steady state decays back to itself: (N,) bool for the trim unknowns
    w = (u, v, r, input_1, input_2) of N points (False where w is not finite).

    Notes
    -----
    The eigenvalues of A = ∂f/∂(u, v, r) at each point (:func:`jacobian_function`, mapped over the
    points), stable when every real part is negative (:func:`decays`) — the rule of
    :class:`Linearisation` and of :func:`handling.limits.equilibria`.
    """
    from .evaluate import evaluate_points

    layout = model.trim_layout
    w = np.asarray(w, dtype=float).reshape(layout.base, -1)
    n = w.shape[1]
    finite = np.isfinite(w).all(axis=0)
    out = np.zeros(n, dtype=bool)
    if not finite.any():
        return out
    x = layout.x(w[:, finite])
    def build() -> ca.Function:  # A alone, dense, for the zero-copy evaluation of many points
        xs, us = ca.SX.sym("x", len(model.state_names)), ca.SX.sym("u", len(model.input_names))
        ps = ca.SX.sym("p", len(model.parameter_names))
        at = model.steady_state(xs, us, ps)  # the parts' states at their steady values
        return ca.Function("handling_state_matrix", [xs, us, ps],
                           [ca.densify(jacobian_function(model)(at, us, ps)[0])], ["x", "u", "p"], ["A"])

    function = model_function(model, ("state_matrix",), build, compiled=compiled)
    A = evaluate_points(model, function, ("state_matrix", function.is_a("External")),
                        [x, layout.inputs(w[:, finite]), np.asarray(p, float)], 1)[0]
    states = len(model.linear_state_names)
    stacks = A.reshape(states, -1, states).transpose(1, 0, 2)  # point k: columns 3k .. 3k + 2 (no parts)
    out[finite] = decays(np.linalg.eigvals(stacks))
    return out


def quasi_steady_output_jacobian(model: VehicleModel, lin: Linearisation, p: ArrayLike | None = None) -> FloatArray:
    r"""∂y/∂(u, v, r) at a linearisation's point with the parts' states following their steady
    values (:mod:`handling.model.parts`): the steady sense of the output Jacobian, in which a
    contact's cornering stiffness is read. Without parts, the first three columns of C.

    Notes
    -----
    :math:`C_{qs} = C_{uvr} + C_{parts}\,\partial x_{parts}^{ss}/\partial(u, v, r)`, the last factor
    the exact Jacobian of ``model.steady_state``.
    """
    hull = [lin.state_names.index(name) for name in LINEAR_STATES]
    if not model.parts:
        return lin.C[:, hull]
    parts = [k for k, name in enumerate(lin.state_names) if name not in LINEAR_STATES]

    def build() -> ca.Function:
        x = ca.SX.sym("x", len(model.state_names))
        u_in = ca.SX.sym("u", len(model.input_names))
        ps = ca.SX.sym("p", len(model.parameter_names))
        steady = model.steady_state(x, u_in, ps)
        rows = [model.state_names.index(lin.state_names[k]) for k in parts]
        return ca.Function("steady_state_jacobian", [x, u_in, ps],
                           [ca.densify(ca.jacobian(ca.vertcat(*[steady[k] for k in rows]), x[:len(LINEAR_STATES)]))],
                           ["x", "u", "p"], ["J"])

    p = model.p if p is None else np.asarray(p, dtype=float).ravel()
    x = np.concatenate([lin.state[hull], np.zeros(len(model.state_names) - len(LINEAR_STATES))])
    jacobian = np.array(model_function(model, ("steady_state_jacobian",), build)(x, lin.inputs, p))
    return lin.C[:, hull] + lin.C[:, parts] @ jacobian
