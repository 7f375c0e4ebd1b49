"""The trim equations on the model graph, and the Functions that solve them.

For one pair of specified quantities (canonical keys, :mod:`handling.trim.spec`) the residual
``g(w, q)`` stacks the three scaled equilibrium equations of ``f`` and the two specification
equations, with w = (u, v, r, input_1, input_2) and q = (the two specified values, p). Three
Functions are built on it, once per model and keys (memoised on the model,
:func:`handling.model.model_function`):

* :func:`point_function` — ``(w0, c, p) -> (w, residual, y)``: CasADi's ``fast_newton`` (no line
  search; code-generatable, unlike ``newton``) from w0, then the scaled residual at the root and
  every model output there. The batched pass maps it over many points and may compile it to C.
* :func:`robust_solvers` — CasADi's ``newton`` with line search, for the robust path, with a
  shorter version for continuation steps; its residual and Jacobian compiled to C with the run
  (:func:`robust_functions`).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model import VehicleModel, model_function
from ..model.registry import Request, compiled_model_functions
from ..model.options import SX_OPTIONS
from ..typing import Value
from .options import CONTINUATION_MAX_ITER

def trim_residual(model: VehicleModel, keys: tuple[str, str]) -> ca.Function:
    """``residual(w, q)`` of the trim for canonical ``keys`` (see the module docstring).

    Notes
    -----
    Equilibrium (docs/design.md §5): m u̇/(m g), m v̇/(m g), I_z ṙ/(m g L) of the steady form
    :attr:`VehicleModel.f_steady <handling.model.VehicleModel>` at w with X = Y = ψ = 0 — the
    forces at the loads of the steady accelerations a = (−v r, u r), no load loop; its roots are
    those of f (for open differentials, whose speed differences f solves inside, of f itself). Specification equations, each scaled to be of order one: speed V − V*; the
    curvature L (r − κ* V)/max(V, 1); the yaw rate L (r − r*)/max(V, 1); the lateral
    acceleration (u r − a*)/g; the steering input as the steering kind writes it
    (:meth:`~handling.vehicle.SteeringKind.steering_residual`); the mean speed input; an input
    of the vehicle by name.
    """
    return model.function(("trim_residual", keys), lambda: _build_residual(model, keys))


def _equations(model: VehicleModel, keys: tuple[str, str], w: ca.SX, c: ca.SX, p: ca.SX, xdot: ca.SX) -> list[Value]:
    """The scaled equilibrium and specification equations at w for the state derivative ``xdot``."""
    kind, layout = model.steering, model.trim_layout
    par = {name: p[i] for i, name in enumerate(model.parameter_names)}
    weight = par["mass"] * par["gravity"]
    span = par["position_1"] - par[f"position_{model.axle_count}"]
    equations: list[Value] = [par["mass"] * xdot[0] / weight, par["mass"] * xdot[1] / weight,
                              par["yaw_inertia"] * xdot[2] / (weight * span)]
    speed = ca.sqrt(w[0] ** 2 + w[1] ** 2)
    for k, key in enumerate(keys):
        target = c[k]
        if key == "speed":
            equations.append(speed - target)
        elif key == "curvature":
            equations.append(span * (w[2] - target * speed) / ca.fmax(speed, 1.0))
        elif key == "yaw_rate":
            equations.append(span * (w[2] - target) / ca.fmax(speed, 1.0))
        elif key == "lateral_acceleration":
            equations.append((w[0] * w[2] - target) / par["gravity"])
        elif key == "steering_input":
            equations.append(kind.steering_residual(layout.input(w, 0), layout.input(w, 1), target))
        elif key == "mean_speed_input":
            equations.append(kind.mean_speed_input(layout.input(w, 0), layout.input(w, 1)) - target)
        else:  # one of the vehicle's inputs by name (the specification checked it)
            equations.append(w[layout.index(key)] - target)
    return equations


def _build_residual(model: VehicleModel, keys: tuple[str, str]) -> ca.Function:
    layout = model.trim_layout
    w = ca.SX.sym("w", layout.base)
    c = ca.SX.sym("c", 2)
    p = ca.SX.sym("p", len(model.parameter_names))
    # the steady form (with open differentials f itself, which solves their speed differences
    # inside: split_residual is the trim's form there, this one its check)
    xdot = model.f_steady(layout.x(w), layout.inputs(w), p)
    q = ca.vertcat(c, p)
    return ca.Function("trim_residual", [w, q], [ca.vertcat(*_equations(model, keys, w, c, p, xdot))],
                       ["w", "q"], ["residual"], SX_OPTIONS)


def split_residual(model: VehicleModel, keys: tuple[str, str]) -> ca.Function:
    """``residual(z, q)`` of the trim of a vehicle with open differentials, with the axles' half
    speed differences d among the unknowns: z = (u, v, r, input_1, input_2, d_1 … d_n).

    Notes
    -----
    The equations of :func:`trim_residual` on the graph with d given
    (:attr:`VehicleModel.trim_form <handling.model.VehicleModel>`), and per axle the equal-torque
    condition F_x,L,i − F_x,R,i = 0 scaled by the weight m g — the condition the model graph
    otherwise solves by unrolled iterations (:class:`~handling.model.differential.OpenDifferentials`).
    A root of this system is a root of :func:`trim_residual` (the same equations; tested), and
    its graph is a fraction of the size: the batched trim compiles in seconds.
    """
    def build() -> ca.Function:
        layout = model.trim_layout
        z = ca.SX.sym("z", layout.size)
        c = ca.SX.sym("c", 2)
        p = ca.SX.sym("p", len(model.parameter_names))
        x, inputs, split = layout.x(z), layout.inputs(z), layout.split(z)
        weight = p[model.parameter_names.index("mass")] * p[model.parameter_names.index("gravity")]
        form = model.trim_form
        equations = _equations(model, keys, z, c, p, form.steady(x, inputs, split, p))
        equations.append(form.gap(x, inputs, split, p) / weight)  # the driveline's own (none for most)
        return ca.Function("trim_split_residual", [z, ca.vertcat(c, p)], [ca.vertcat(*equations)], ["z", "q"],
                           ["residual"], SX_OPTIONS)

    return model.function(("trim_split_residual", keys), build)


def nan_aware_max_norm(values: ca.SX) -> ca.SX:
    """max |values|, and NaN if any value is NaN (CasADi's ``norm_inf`` and ``fmax`` drop NaNs: a
    residual that could not be evaluated must never read as zero)."""
    finite = ca.fabs(ca.sum1(values)) < ca.inf  # false for NaN (and for an overflow)
    return ca.if_else(finite, ca.norm_inf(values), float("nan"))


def point_function(model: VehicleModel, keys: tuple[str, str], max_iter: int, compiled: bool | None) -> ca.Function:
    """The fused trim of one point, ``(w0, c, p) -> (w, residual, y)``: compiled to C
    (``compiled=True``), on CasADi's virtual machine (False), or compiled only if it already is,
    in this process or in the disk cache (None).

    ``fast_newton`` from w0 on :func:`trim_residual` (with open differentials on
    :func:`split_residual`, the speed differences starting from the kinematic split), the scaled
    residual (max norm) at the root and every model output ``y`` there. Callers must check the result
    (:func:`handling.trim.acceptance.verify`): an iterate that did not converge comes out as it is.
    """
    def build() -> ca.Function:
        layout = model.trim_layout  # open differentials: their speed differences are unknowns too
        shares = share_residual(model, keys)  # the tracks' shares as calls (None: the graph as it is)
        residual = robust_residual(model, keys) if shares is None else shares.residual
        w0 = ca.SX.sym("w0", layout.base)
        c = ca.SX.sym("c", 2)
        p = ca.SX.sym("p", len(model.parameter_names))
        settings: dict[str, bool | float | ca.Function] = {"max_iter": int(max_iter), "abstol": 1e-13,
                                                           "abstolStep": 1e-15, "error_on_fail": False}
        if shares is not None:
            settings["jacobian_function"] = shares.jacobian
        newton = ca.rootfinder("trim_fast", "fast_newton", residual, settings)
        q = ca.vertcat(c, p)
        z = newton(layout.start(model, w0, p), q)
        w = layout.steady(z)
        if shares is None:
            scaled = nan_aware_max_norm(residual(z, q))
            y = layout.outputs(model, z, p)
        else:  # one call of each share at the root, for the residual and the outputs
            forces = shares.forces(z, p)
            scaled = nan_aware_max_norm(shares.given(z, q, forces))
            y = shares.outputs(z, p, forces)
        return ca.Function(f"trim_point_{'_'.join(keys)}_{max_iter}", [w0, c, p], [w, scaled, y],
                           ["w0", "c", "p"], ["w", "residual", "y"], SX_OPTIONS)

    return model_function(model, ("trim_point", keys, int(max_iter)), build, compiled=compiled)


@dataclass(frozen=True)
class ShareResidual:
    """The trim residual g of :func:`trim_residual` on the model's
    :class:`~handling.model.drivelines.ShareForm` (:func:`share_residual`).

    Attributes
    ----------
    residual : casadi.Function
        ``(w, q) -> g``, each share's forces a call of its Function.
    jacobian : casadi.Function
        ``(w, q) -> (∂g/∂w, g)``: the exact Jacobian, by the chain rule through each share's own
        (one call per share of a Function that gives its forces and their derivatives): what
        ``fast_newton`` takes as its ``jacobian_function``.
    given : casadi.Function
        ``(w, q, S) -> g`` for the shares' forces S (3 × m).
    forces : casadi.Function
        ``(w, p) -> S``: every share's forces, one call each.
    outputs : casadi.Function
        ``(w, p, S) -> y``: every model output of the steady state w with the shares' forces S (at
        the steady accelerations: :attr:`ShareForm.outputs <handling.model.drivelines.ShareForm>`).
    linear_loads : casadi.Function
        ``(w, p) -> load``: the normal loads before the clamp at zero there.
    """

    residual: ca.Function
    jacobian: ca.Function
    given: ca.Function
    forces: ca.Function
    outputs: ca.Function
    linear_loads: ca.Function


def share_residual(model: VehicleModel, keys: tuple[str, str]) -> ShareResidual | None:
    """The trim residual with the tracks' shares as calls (:class:`ShareResidual`), or None where
    the model keeps none apart (no law along the tracks; open differentials, whose trim solves on
    :func:`split_residual`).

    Notes
    -----
    The residual is :func:`trim_residual`'s: the same equations, each share's forces S_i = F(k_i)
    of its quadrature's values k_i(w). Its Jacobian is ∂g/∂w + Σ_i ∂g/∂S_i ∂F/∂k_i ∂k_i/∂w: the
    graph's own derivatives with S held (∂g/∂w, ∂g/∂S and ∂k/∂w, the quadratures not in it) and
    each share's ∂F/∂k with respect to the entries of k that depend on w, from one Function that
    gives F and ∂F/∂k in one pass — exact, as the derivative of the whole graph is, and the same to
    rounding. Where the graph writes every share's quadrature and its five derivatives out, the
    code generated from this holds the quadrature twice (F, and F with ∂F/∂k): the soft-ground
    trim point compiles in a fifth of the time, and runs faster (the 10RWTV on sandy loam: 0.2 MB of
    C instead of 0.8 MB, 48 µs a point instead of 56).
    """
    form, layout = model.share_form, model.trim_layout
    if form is None or layout.has_split:
        return None

    def build() -> ShareResidual:
        count = form.count
        w = ca.SX.sym("w", layout.base)
        q = ca.SX.sym("q", 2 + len(model.parameter_names))
        c, p = q[:2], q[2:]
        x, inputs = layout.x(w), layout.inputs(w)
        given_forces = ca.SX.sym("S", 3, count)
        g = ca.vertcat(*_equations(model, keys, w, c, p, form.steady(x, inputs, p, given_forces)))
        given = ca.Function("trim_residual_given_shares", [w, q, given_forces], [g], ["w", "q", "S"], ["residual"],
                            SX_OPTIONS)
        held = ca.Function("trim_residual_shares_held", [w, q, given_forces],
                           [g, ca.jacobian(g, w), ca.jacobian(g, ca.vec(given_forces))], SX_OPTIONS)
        k = form.inputs(x, inputs, p)  # a column per share
        size = k.size1()
        k_w = ca.jacobian(ca.vec(k), w)
        columns = sorted({row % size for row in k_w.sparsity().row()})  # the entries of k that move with w
        local = form.share_jacobian(columns)
        values, derivatives = zip(*[local(k[:, i]) for i in range(count)])
        value, g_w, g_s = held(w, q, ca.horzcat(*values))
        rows = [size * i + column for i in range(count) for column in columns]
        jacobian = g_w + ca.mtimes(g_s, ca.mtimes(ca.diagcat(*derivatives), k_w[rows, :]))
        point = [ca.SX.sym("w", layout.base), ca.SX.sym("p", len(model.parameter_names))]  # (w, p)
        state = (layout.x(point[0]), layout.inputs(point[0]), point[1])  # (x, u, p) there
        return ShareResidual(
            residual=ca.Function("trim_residual_shares", [w, q], [given(w, q, form.forces(k))], ["w", "q"],
                                 ["residual"], SX_OPTIONS),
            jacobian=ca.Function("trim_residual_shares_jacobian", [w, q], [jacobian, value], ["w", "q"],
                                 ["jac", "residual"], SX_OPTIONS),
            given=given,
            forces=ca.Function("trim_share_forces", point, [form.forces(form.inputs(*state))], ["w", "p"], ["S"],
                               SX_OPTIONS),
            outputs=ca.Function("trim_outputs_shares", [*point, given_forces], [form.outputs(*state, given_forces)],
                                ["w", "p", "S"], ["y"], SX_OPTIONS),
            linear_loads=ca.Function("trim_linear_loads_steady", point, [form.linear_loads(*state)], ["w", "p"],
                                     ["load"], SX_OPTIONS))

    return model.function(("trim_share_residual", keys), build)


def robust_residual(model: VehicleModel, keys: tuple[str, str]) -> ca.Function:
    """The residual the robust path solves: :func:`split_residual` for open differentials (the
    unknowns z are w and the speed differences), else :func:`trim_residual` (z = w)."""
    return split_residual(model, keys) if model.trim_layout.has_split else trim_residual(model, keys)


def robust_start(model: VehicleModel, w: np.ndarray, p: np.ndarray) -> np.ndarray:
    """The robust path's unknowns z for a guess w: w, and with open differentials the kinematic
    split of the speed differences at w."""
    return model.trim_layout.start(model, w, p)


def robust_jacobian(model: VehicleModel, keys: tuple[str, str]) -> ca.Function:
    """``(z, q) -> (jac, residual)``: the exact Jacobian ∂g/∂z of :func:`robust_residual` and g
    itself, what CasADi's ``newton`` takes as its ``jacobian_function``."""
    def build() -> ca.Function:
        residual = robust_residual(model, keys)
        z, q = ca.SX.sym("z", residual.size1_in(0)), ca.SX.sym("q", residual.size1_in(1))
        g = residual(z, q)
        return ca.Function(f"{residual.name()}_jacobian", [z, q], [ca.jacobian(g, z), g], ["z", "q"],
                           ["jac", "residual"], SX_OPTIONS)

    return model.function(("robust_jacobian", keys), build)


def robust_functions(model: VehicleModel, keys: tuple[str, str],
                     compiled: bool | None) -> tuple[ca.Function, ca.Function]:
    """``(residual, jacobian)`` of :func:`robust_residual` and :func:`robust_jacobian`, compiled
    to C as :func:`~handling.model.model_function` decides for ``compiled`` (True: compiled, the
    two C compilers side by side; None: each compiled only if it already is; False: CasADi's
    virtual machine — the same graph and the same numbers to rounding)."""
    requests: list[Request] = [(("robust_residual", keys), lambda: robust_residual(model, keys)),
                               (("robust_jacobian", keys), lambda: robust_jacobian(model, keys))]
    if compiled:
        residual, jacobian = compiled_model_functions(model, requests)
    else:
        residual, jacobian = (model_function(model, key, build, compiled=compiled) for key, build in requests)
    return residual, jacobian


def robust_solvers(model: VehicleModel, keys: tuple[str, str], max_iter: int,
                   compiled: bool | None = False) -> tuple[ca.Function, ca.Function]:
    """Newton with line search on :func:`robust_residual`: ``(solver, step)``, where ``step`` has
    at most :data:`CONTINUATION_MAX_ITER` iterations (continuation steps start close to the root: a
    few iterations converge, or the step was too long and is halved).

    The solver evaluates the residual and its exact Jacobian (:func:`robust_jacobian`) compiled to
    C where ``compiled`` asks for it (:func:`robust_functions`): a Newton solve that finds no root
    takes up to ``max_iter`` iterations, each with a line search of dozens of residual evaluations,
    at about 7 µs each on the virtual machine for the open-differential ASWV and under 1 µs compiled.
    """
    residual, jacobian = robust_functions(model, keys, compiled)
    kinds = tuple(f.class_name() == "External" for f in (residual, jacobian))

    def build(iterations: int) -> Callable[[], ca.Function]:
        settings: dict[str, bool | float | ca.Function] = {
            "abstol": 1e-13, "abstolStep": 1e-15, "max_iter": int(iterations), "line_search": True,
            "error_on_fail": False, "show_eval_warnings": False, "regularity_check": True,
            "jacobian_function": jacobian}
        return lambda: ca.rootfinder("trim", "newton", residual, settings)

    solver = model.function(("trim_newton", keys, int(max_iter), kinds), build(max_iter))
    steps = min(int(max_iter), CONTINUATION_MAX_ITER)
    step = model.function(("trim_newton", keys, steps, kinds), build(steps))
    return solver, step


def steady_outputs_function(model: VehicleModel) -> ca.Function:
    """``(w, p) -> y``: every model output at the steady state w = (u, v, r, input_1, input_2).

    The model graph's outputs at the hull state (u, v, r) with its parts' states at their steady
    values (``VehicleModel.steady_state``); open differentials' speed differences are solved inside
    the graph, as :func:`trim_residual` has them. The robust path's outputs, and a batch's outputs
    computed on demand (:class:`~handling.trim.outputs.OutputSource`); equal to the fused point's
    ``y`` to rounding (4e-13 of the value measured with open differentials, ``tests/test_driveline.py``).
    """
    def build() -> ca.Function:
        layout = model.trim_layout
        w = ca.SX.sym("w", layout.base)
        p = ca.SX.sym("p", len(model.parameter_names))
        x, u = layout.x(w), layout.inputs(w)
        state = model.steady_state(x, u, p) if model.parts else x
        return ca.Function("steady_outputs", [w, p], [model.outputs(state, u, p)], ["w", "p"], ["y"], SX_OPTIONS)

    return model.function(("steady_outputs",), build)
