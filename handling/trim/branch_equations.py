"""The steady-state equations as a branch problem: Functions of Y = (z, λ) on the trim graph.

A branch of steady states at a fixed speed is the set of roots of G(z, κ) = 0, the trim
equations of :func:`handling.trim.residual.robust_residual` for the specified curvature κ and
speed V (z: the trim unknowns, with the half speed differences of open differentials), with κ
free; at a fixed radius the speed V is free instead. Y = (z, λ) stacks the unknowns and the free
quantity λ (κ or V). Built once per model and mode, with exact Jacobians from CasADi:

* :func:`branch_functions` — ``G(Y, fixed, p)``, ``dG/dY`` and the validity margins ``h(Y, fixed,
  p)`` (each ≥ 0 inside the model's validity: normal loads, the steer limit and wheel slips of
  Ackermann vehicles, the sinkage of wheels on soft ground, forward travel);
* :func:`corrector` — Newton on [G(Y) = 0; tᵀ S⁻¹(Y − Y_p) = 0], the pseudo-arclength corrector
  (Keller) in the scaled coordinates S⁻¹Y;
* :func:`fold_system` — Newton on the minimally extended system of a fold (Moore–Spence):
  [G(Y) = 0; G_z φ = 0; cᵀφ = 1], whose root is the turning point of λ on the branch;
* :func:`event_system` — Newton on [G(Y) = 0; eᵀh(Y) = level]: where a validity margin ends.

:data:`LIMITED_BY` and :func:`limited_by` name why a branch goes no farther, for the limits of
:mod:`handling.limits` and the ends of the sweeps of :mod:`handling.stability` alike.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..model import VehicleModel
from .options import TrimOptions
from .residual import robust_residual
from .validity import margin_values, margins

#: the free quantity λ of a branch -> (the trim's canonical specified pair, λ's place in it); the
#: other quantity of the pair is held fixed
MODES = {
    "curvature": (("curvature", "speed"), 0),                      # at a speed
    "speed": (("curvature", "speed"), 1),                          # on a radius
    "steering_input": (("mean_speed_input", "steering_input"), 1),  # at a mean speed input
    "mean_speed_input": (("mean_speed_input", "steering_input"), 0),  # at a steering input
}
KEYS = ("curvature", "speed")
_NEWTON = {"abstol": 1e-12, "abstolStep": 1e-15, "max_iter": 30, "line_search": True, "error_on_fail": False,
           "show_eval_warnings": False}


#: a contact using at least this share of its friction counts as saturated
SATURATED = 0.95
#: why a branch goes no farther, by code
LIMITED_BY = {
    "friction": "the ground saturates: a tighter turn (or a higher speed) has no steady state",
    "fold": "the steady states fold back (a turning point of the trim equations) before any contact saturates",
    "lift_off": "a wheel lifts off",
    "steer_limit": "the steer angle reaches the model's validity limit",
    "wheel_spin": "a wheel spins or locks beyond the model's validity limit (a power slide)",
    "too_deep": "a wheel sinks to its radius, or a track to the hull's ground clearance",
    "wrong_direction": "the vehicle stops moving forward",
    "none": "no limit within the range followed",
}


def limited_by(kind: str, utilisation: dict) -> str:
    """The :data:`LIMITED_BY` code of a branch end of ``kind`` (``"fold"``, ``"saturation"``,
    ``"bound"`` or a validity margin's reason) where the contacts use ``utilisation`` of their
    friction (:func:`~handling.trim.acceptance.friction_utilisation`): a fold or the saturation
    asymptote is *friction* where a contact is saturated (:data:`SATURATED`), else a plain fold."""
    if kind in ("fold", "saturation"):
        return "friction" if kind == "saturation" or any(u >= SATURATED for u in utilisation.values()) else "fold"
    return "none" if kind == "bound" else kind


def limit_text(model: VehicleModel, code: str) -> str:
    """What the :func:`limited_by` ``code`` means: :data:`LIMITED_BY`, or the text of the model
    part's own reason (:mod:`handling.model.parts`)."""
    return LIMITED_BY[code] if code in LIMITED_BY else model.part_reasons[code].text


def unknown_count(model: VehicleModel) -> int:
    """Trim unknowns z: (u, v, r, input_1, input_2) and, with open differentials, a speed difference per axle."""
    return model.trim_layout.size


def _split(model: VehicleModel, mode: str, Y: ca.SX, fixed: ca.SX) -> tuple[ca.SX, ca.SX, tuple[str, str]]:
    """z, the specified pair c and the trim keys at Y = (z, λ) for the branch ``mode``."""
    n = unknown_count(model)
    z, free = Y[:n], Y[n]
    keys, place = MODES[mode]
    c = ca.vertcat(free, fixed) if place == 0 else ca.vertcat(fixed, free)
    return z, c, keys


def branch_functions(model: VehicleModel, mode: str, options: TrimOptions) -> ca.Function:
    """``(Y, fixed, p) -> (G, J, h)``: the trim residual at Y, its exact Jacobian dG/dY and the
    validity margins (see the module docstring; ``mode`` is the free quantity)."""
    def build() -> ca.Function:
        n = unknown_count(model)
        Y, fixed = ca.SX.sym("Y", n + 1), ca.SX.sym("fixed")
        p = ca.SX.sym("p", len(model.parameter_names))
        z, c, keys = _split(model, mode, Y, fixed)
        G = robust_residual(model, keys)(z, ca.vertcat(c, p))
        h = margin_values(model, options, z, p)
        return ca.Function(f"branch_{mode}", [Y, fixed, p], [G, ca.jacobian(G, Y), ca.vertcat(*h)],
                           ["Y", "fixed", "p"], ["G", "J", "h"])

    return model.function(("limits_branch", mode, options.max_steer_angle, options.max_wheel_slip), build)


def corrector(model: VehicleModel, mode: str) -> ca.Function:
    """Newton on the pseudo-arclength system: ``(Y0, [fixed, p, t, Yp, scale]) -> Y``."""
    def build() -> ca.Function:
        n = unknown_count(model)
        Y = ca.SX.sym("Y", n + 1)
        fixed, p = ca.SX.sym("fixed"), ca.SX.sym("p", len(model.parameter_names))
        t, Yp, scale = ca.SX.sym("t", n + 1), ca.SX.sym("Yp", n + 1), ca.SX.sym("scale", n + 1)
        z, c, keys = _split(model, mode, Y, fixed)
        G = robust_residual(model, keys)(z, ca.vertcat(c, p))
        arclength = ca.dot(t, (Y - Yp) / scale)
        residual = ca.Function("arclength", [Y, ca.vertcat(fixed, p, t, Yp, scale)], [ca.vertcat(G, arclength)])
        return ca.rootfinder(f"limits_corrector_{mode}", "newton", residual, _NEWTON)

    return model.function(("limits_corrector", mode), build)


def fold_system(model: VehicleModel, mode: str) -> ca.Function:
    """Newton on the extended system of a fold: ``([Y, φ], [fixed, p, c]) -> [Y, φ]``."""
    def build() -> ca.Function:
        n = unknown_count(model)
        Y, phi = ca.SX.sym("Y", n + 1), ca.SX.sym("phi", n)
        fixed, p, c_vec = ca.SX.sym("fixed"), ca.SX.sym("p", len(model.parameter_names)), ca.SX.sym("c", n)
        z, c, keys = _split(model, mode, Y, fixed)
        G = robust_residual(model, keys)(z, ca.vertcat(c, p))
        unknowns = ca.vertcat(Y, phi)
        # G_z φ as the directional derivative (forward mode): the same numbers as the Jacobian times
        # φ, and Newton's Jacobian of the system half the size (the open-differential ASWV: 12 739
        # instructions instead of 25 033)
        residual = ca.Function("fold", [unknowns, ca.vertcat(fixed, p, c_vec)],
                               [ca.vertcat(G, ca.jtimes(G, z, phi), ca.dot(c_vec, phi) - 1)])
        return ca.rootfinder(f"limits_fold_{mode}", "newton", residual, _NEWTON)

    return model.function(("limits_fold", mode), build)


def event_system(model: VehicleModel, mode: str, options: TrimOptions) -> ca.Function:
    """Newton on [G(Y) = 0; eᵀh(Y) = level]: ``(Y0, [fixed, p, e, level]) -> Y``."""
    def build() -> ca.Function:
        n = unknown_count(model)
        Y = ca.SX.sym("Y", n + 1)
        fixed, p = ca.SX.sym("fixed"), ca.SX.sym("p", len(model.parameter_names))
        count = len(margins(model, options))
        e, level = ca.SX.sym("e", count), ca.SX.sym("level")
        G, J, h = branch_functions(model, mode, options)(Y, fixed, p)
        q = ca.vertcat(fixed, p, e, level)
        residual = ca.vertcat(G, ca.dot(e, h) - level)
        # the exact Jacobian by blocks: the branch's own dG/dY, and the margin's row as one gradient
        # (reverse mode) — half the size of the whole system's (the open-differential ASWV: 12 269
        # instructions instead of 25 848)
        jacobian = ca.Function("event_jacobian", [Y, q], [ca.vertcat(J, ca.gradient(ca.dot(e, h), Y).T), residual])
        return ca.rootfinder(f"limits_event_{mode}", "newton", ca.Function("event", [Y, q], [residual]),
                             {**_NEWTON, "jacobian_function": jacobian})

    return model.function(("limits_event", mode, options.max_steer_angle, options.max_wheel_slip), build)


def scales(model: VehicleModel, mode: str, reference_speed: float) -> np.ndarray:
    """The scale of each coordinate of Y (the arclength is measured in Y/scale): speeds by the
    reference speed, the yaw rate by V/L, angles (and σ) by 1, the curvature by 1/L."""
    span = float(model.p[model.parameter_names.index("position_1")]
                 - model.p[model.parameter_names.index(f"position_{model.axle_count}")])
    V = max(float(reference_speed), 1.0)
    inputs = [1.0 if name == "steer_angle" else V for name in model.input_names]
    split = [V] * len(model.trim_layout.split_names)
    free = {"curvature": 1.0 / span, "speed": V, "steering_input": 1.0, "mean_speed_input": V}[mode]
    return np.array([V, V, V / span, *inputs, *split, free], dtype=float)

