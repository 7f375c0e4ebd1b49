"""Numeric stiffnesses at an operating point, as CasADi graphs built on the model.

Per contact, from the force law at the contact's slips and load: the cornering stiffness
C = −∂F_y/∂α and the longitudinal slip stiffness C_s = ∂F_x/∂s_x (:func:`stiffness_expressions`);
Bayar's S = Σ x_i C_i; and, for the implicit-function derivatives of a trim, the Jacobians of
the trim residual and of (steering input, a_y, curvature, speed, S, C·L)
(:func:`trim_derivatives`); the linear criteria at many steady states in one call
(:func:`criteria_function`). Each Function is built once per model (memoised on it) and may be
compiled to C.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

from ..model import LINEAR_QUANTITIES, VehicleModel, linear_relations, model_function, physics
from ..model.registry import Request
from ..model.force_laws import LAWS
from ..model.options import SX_OPTIONS
from ..model.soft_ground import segment_forces
from ..vehicle.laws import CONTACT_GEOMETRY
from ..trim.residual import trim_residual
from ..typing import FloatArray, Value


def _law_names(model: VehicleModel) -> tuple[str, ...]:
    """The parameters of the model's force law at a contact: scalar, per-axle, contact geometry."""
    law = LAWS[model.vehicle.ground.law]
    geometry = CONTACT_GEOMETRY[model.vehicle.contact] if law.geometry else ()
    return law.scalar + law.per_axle + geometry


def law_derivatives(model: VehicleModel) -> ca.Function:
    """``(s_x, s_y, α, F_z, law parameters) -> (∂F_x/∂s_x, ∂F_y/∂s_y, ∂F_y/∂α)`` of the model's
    force law (parameters ordered as :func:`_law_names`)."""
    def build() -> ca.Function:
        law_name = model.vehicle.ground.law
        law = LAWS[law_name]
        names = _law_names(model)
        s_x, s_y, alpha, load = (ca.SX.sym(n) for n in ("s_x", "s_y", "alpha", "F_z"))
        values = ca.SX.sym("law", len(names))
        par: dict[str, Value] = {n: values[k] for k, n in enumerate(names)}
        par["slip_scale"] = model.options.slip_scale
        f_x, f_y = law.function(s_x, s_y, alpha, load, par)
        return ca.Function(f"{law_name}_stiffness", [s_x, s_y, alpha, load, values],
                           [ca.jacobian(f_x, s_x), ca.jacobian(f_y, s_y), ca.jacobian(f_y, alpha)])

    return model.function(("law_derivatives",), build)


def stiffness_expressions(model: VehicleModel, x: ca.SX, u_in: ca.SX, p: ca.SX,
                          y: ca.SX | None = None) -> tuple[ca.SX, ca.SX, dict[str, ca.SX], ca.SX]:
    """Per-contact cornering and longitudinal slip stiffnesses as CasADi expressions (``y``: the
    model's outputs there, if known).

    Notes
    -----
    At the contact's slips (s_x, s_y), slip angle α and load F_z (outputs of the model graph),
    with the vehicle's force law F(s_x, s_y, α, F_z) (:mod:`handling.model.force_laws`; the flexible
    pad of thesis 2.9–2.12 for the shipped vehicles):
    C_s = ∂F_x/∂s_x (s_y, α, F_z held) and C = −dF_y/dα = −(∂F_y/∂s_y ∂s_y/∂α + ∂F_y/∂α)
    with s_x and F_z held. Sliding slips (docs/design.md §3): holding s_x and V_p holds u_w, and
    α = atan2(v_w, |u_w|), s_y = v_w/|V_p|, so ∂s_y/∂α = (u_w² + v_w²)/(|u_w| |V_p|) (smoothed
    magnitudes), with u_w = V_p − s_x|V_p| and v_w = s_y|V_p| recovered from the slips. Thesis
    slips: s_y is tan α, ∂s_y/∂α = 1 + s_y². At zero slip the flexible pad gives
    C = C_s = peak·E·μ·F_z (docs/design.md §6).

    Returns ``(cornering, longitudinal, par, levers)``: per contact C and C_s, the parameters by
    name, and the x at which each contact's lateral stiffness acts — its axle position for the
    point laws; for the laws that act along a track, x_i + (∂m_z/∂v)/(∂F_y/∂v), the centroid of
    the stiffness of its share (:func:`_track_stiffness`).
    """
    if y is None:
        x = model.steady_state(x, u_in, p)  # a steady state: the model's parts at their steady values
        y = model.outputs(x, u_in, p)
    par = {name: p[k] for k, name in enumerate(model.parameter_names)}
    eps = model.options.speed_scale
    law = LAWS[model.vehicle.ground.law]
    if along_track(model):
        return _track_stiffness(model, x, y, par)
    derivatives = law_derivatives(model)
    cornering, longitudinal = [], []
    for name in model.contact_names:
        axle = int(name[:-1])

        def out(label: str) -> ca.SX:
            return y[model.output_index(f"{label}_{name}")]

        s_x, s_y, alpha, load, v_p = out("sx"), out("sy"), out("alpha"), out("Fz"), out("Vp")
        law_parameters = ca.vertcat(*[par[f"{n}_{axle}"] if n in law.per_axle else par[n] for n in _law_names(model)])
        dfx_dsx, dfy_dsy, dfy_dalpha = derivatives(s_x, s_y, alpha, load, law_parameters)
        if model.options.slip == "sliding":
            v_abs = physics.smooth_abs(v_p, eps)
            u_w, v_w = v_p - s_x * v_abs, s_y * v_abs
            u_abs = physics.smooth_abs(u_w, eps)
            dsy_dalpha = (u_abs * u_abs + v_w * v_w) / (u_abs * v_abs)
        else:
            dsy_dalpha = 1 + s_y * s_y
        cornering.append(-(dfy_dsy * dsy_dalpha + dfy_dalpha))
        longitudinal.append(dfx_dsx)
    levers = ca.vertcat(*[par[f"position_{int(name[:-1])}"] for name in model.contact_names])
    return ca.vertcat(*cornering), ca.vertcat(*longitudinal), par, levers


def _track_stiffness(model: VehicleModel, x: ca.SX, y: ca.SX,
                     par: dict[str, ca.SX]) -> tuple[ca.SX, ca.SX, dict[str, ca.SX], ca.SX]:
    """Cornering and longitudinal stiffness of each road wheel's share of a track, for the laws that
    act along the track (:func:`~handling.model.soft_ground.segment_forces`).

    Notes
    -----
    As for the point laws, with the share's load, the track speed and the yaw rate held:
    C = −∂F_y/∂α through its lateral sliding speed v_w = v + r x_i (∂v_w/∂α = (u_w² + v_w²)/|u_w|)
    and C_s = ∂F_x/∂s_x through its longitudinal sliding speed u_w − V_p = −s_x |V_p|.
    """
    eps, slip_scale = model.options.speed_scale, model.options.slip_scale
    positions = [par[f"position_{i + 1}"] for i in range(model.axle_count)]
    law_name = model.vehicle.ground.law
    sliding, lateral = ca.SX.sym("sliding"), ca.SX.sym("lateral")
    r = x[2]
    cornering, longitudinal, levers = [], [], []
    for name in model.contact_names:
        axle = int(name[:-1]) - 1

        def out(label: str) -> ca.SX:
            return y[model.output_index(f"{label}_{name}")]

        s_x, s_y, load, v_p = out("sx"), out("sy"), out("Fz"), out("Vp")
        v_abs = physics.smooth_abs(v_p, eps)
        u_w, v_w = v_p - s_x * v_abs, s_y * v_abs
        f_x, f_y, m_z = segment_forces(law_name, axle, load, sliding, lateral, r, v_p, positions[axle], par,
                                       positions, model.options.terrain_points, eps, slip_scale)
        dfy_dv, dmz_dv, dfx_dsliding = ca.substitute(
            [ca.jacobian(f_y, lateral), ca.jacobian(m_z, lateral), ca.jacobian(f_x, sliding)],
            [sliding, lateral], [u_w - v_p, v_w - r * positions[axle]])
        u_abs = physics.smooth_abs(u_w, eps)
        cornering.append(-dfy_dv * (u_abs * u_abs + v_w * v_w) / u_abs)
        longitudinal.append(-dfx_dsliding * v_abs)
        levers.append(positions[axle] + dmz_dv / dfy_dv)
    return ca.vertcat(*cornering), ca.vertcat(*longitudinal), par, ca.vertcat(*levers)


def bayar_expression(model: VehicleModel, cornering: ca.SX, levers: ca.SX) -> Value:
    """Bayar's S = Σ x_i C_i over the contacts, x_i each contact's lever (docs/design.md §6)."""
    return sum(levers[k] * cornering[k] for k in range(len(model.contact_names)))


def along_track(model: VehicleModel) -> bool:
    """The model's contacts are tracks whose law acts along the track (levers differ from the axles)."""
    return LAWS[model.vehicle.ground.law].distributed and model.vehicle.contact == "track"


def axle_levers(model: VehicleModel, cornering: ca.SX | FloatArray, levers: ca.SX | FloatArray,
                positions: Sequence[Value]) -> list[Value]:
    """Per axle, where its lateral stiffness acts: the axle position for point contacts; along a
    track, the stiffness-weighted lever of its two contacts (so that Σ x_axle C_axle = S)."""
    if not along_track(model):
        return list(positions)
    return [(levers[2 * i] * cornering[2 * i] + levers[2 * i + 1] * cornering[2 * i + 1])
            / (cornering[2 * i] + cornering[2 * i + 1]) for i in range(model.axle_count)]


def stiffness_function(model: VehicleModel, compiled: bool = False) -> ca.Function:
    """``(x, u, p, y) -> (cornering, longitudinal, bayar, lever)``: per-contact stiffnesses, S
    and the levers at the state x with the model's outputs y there (a linearisation's, which
    computes them: :func:`~handling.model.linearise.linearise`).

    Notes
    -----
    The outputs come in rather than being computed in the graph: they hold the contacts' slips
    and loads, and on soft ground the load loop that gives the loads holds a track quadrature per
    road wheel and Newton step; computed here they were nine tenths of the graph (the 10RWTV on
    sandy loam: 27 462 instructions, 6-8 s to compile, instead of the stiffnesses' few thousand).
    """
    return model_function(model, *stiffness_request(model), compiled=compiled)


def stiffness_request(model: VehicleModel) -> Request:
    """The memo key and the build of :func:`stiffness_function`'s Function (for
    :func:`~handling.model.registry.compiled_model_functions`)."""
    def build() -> ca.Function:
        x = ca.SX.sym("x", len(model.state_names))
        u_in = ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.parameter_names))
        y = ca.SX.sym("y", len(model.output_names))
        cornering, longitudinal, par, levers = stiffness_expressions(model, x, u_in, p, y)
        return ca.Function("contact_stiffness", [x, u_in, p, y],
                           [cornering, longitudinal, bayar_expression(model, cornering, levers), levers],
                           ["x", "u", "p", "y"], ["cornering", "longitudinal", "bayar", "lever"])

    return ("contact_stiffness",), build


def trim_derivatives(model: VehicleModel, keys: tuple[str, str], compiled: bool | None = False) -> ca.Function:
    """``(w, q) -> (g_w, g_q, h, h_w, h_q, A)`` for the trim residual g of canonical ``keys``
    (:func:`handling.trim.residual.trim_residual`), h = (steering input, lateral acceleration,
    curvature, speed, S, C·L) and the state Jacobian A = ∂(u̇, v̇, ṙ)/∂(u, v, r); every output dense
    (so that it maps over many steady states straight into NumPy arrays).

    Notes
    -----
    h and ẋ are the model form at the accelerations the load loop solves; their derivatives are
    taken with the accelerations following its solution by the implicit-function theorem, as the
    Jacobians of :func:`~handling.model.linearise.jacobian_function` (the same numbers to rounding;
    the 10RWTV: 29 311 instructions instead of 47 450), except with open differentials, whose
    loop's steps are differentiated."""
    return model_function(model, *derivatives_request(model, keys), compiled=compiled)


def derivatives_request(model: VehicleModel, keys: tuple[str, str]) -> Request:
    """The memo key and the build of :func:`trim_derivatives`'s Function (for
    :func:`~handling.model.registry.compiled_model_functions`)."""
    def build() -> ca.Function:
        residual = trim_residual(model, keys)
        layout = model.trim_layout
        w = ca.SX.sym("w", layout.base)
        q = ca.SX.sym("q", len(keys) + len(model.parameter_names))
        p = q[len(keys):]
        u_in = layout.inputs(w)
        x = model.steady_state(layout.x(w), u_in, p)  # the model's parts at their steady values
        g = residual(w, q)
        form = model.form_at
        if form is None:
            h, xdot = _trim_quantities(model, x, u_in, p, model.outputs(x, u_in, p), model.f(x, u_in, p))
            derivatives = [ca.jacobian(h, w), ca.jacobian(h, q), ca.jacobian(xdot, layout.state(w))]
        else:
            h, *derivatives = _following_the_loop(model, form, w, q, x, u_in, p)
        outputs = [ca.jacobian(g, w), ca.jacobian(g, q), h, *derivatives]
        return ca.Function("trim_derivatives", [w, q], [ca.densify(v) for v in outputs],
                           ["w", "q"], ["g_w", "g_q", "h", "h_w", "h_q", "A"])

    return ("trim_derivatives", keys), build


def _trim_quantities(model: VehicleModel, x: ca.SX, u_in: ca.SX, p: ca.SX, y: ca.SX,
                     xdot: ca.SX) -> tuple[ca.SX, ca.SX]:
    """h = (steering input, lateral acceleration, curvature, speed, S, C·L) and (u̇, v̇, ṙ) of
    :func:`trim_derivatives` from the outputs ``y`` and the state derivative ``xdot``."""
    cornering, _, par, levers = stiffness_expressions(model, x, u_in, p, y)
    span = par["position_1"] - par[f"position_{model.axle_count}"]
    h = ca.vertcat(y[model.output_index("steering_input")], y[model.output_index("lateral_acceleration")],
                   y[model.output_index("curvature")], y[model.output_index("speed")],
                   bayar_expression(model, cornering, levers), ca.sum1(cornering) * span)
    return h, xdot[:3]


def _following_the_loop(model: VehicleModel, form: ca.Function, w: ca.SX, q: ca.SX, x: ca.SX, u_in: ca.SX,
                        p: ca.SX) -> list[ca.SX]:
    """h, ∂h/∂w, ∂h/∂q and A of :func:`trim_derivatives` on the model form at given accelerations
    (``form``, :attr:`VehicleModel.form_at <handling.model.VehicleModel.form_at>`), the accelerations
    following the load loop's solution a*: along v = (w, q) they move by da/dv = −(∂ρ/∂a)⁻¹ ∂ρ/∂v
    (the form at a* + (da/dv)(v − v₀), differentiated at v₀ = v)."""
    v = ca.vertcat(w, q)
    a = ca.SX.sym("a", 2)
    slope = ca.SX.sym("S", 2, v.numel())
    at = ca.SX.sym("v0", v.numel())
    xdot_a, y_a = form(a + ca.mtimes(slope, v - at), x, u_in, p)
    h, xdot = _trim_quantities(model, x, u_in, p, y_a, xdot_a)
    along = ca.Function("trim_derivatives_along", [a, slope, at, w, q],
                        [h, ca.jacobian(h, w), ca.jacobian(h, q), ca.jacobian(xdot, model.trim_layout.state(w))],
                        SX_OPTIONS)
    loop = model.load_loop(a, x, u_in, p)
    loop_jacobians = ca.Function("load_loop_jacobians", [a, w, q], [ca.jacobian(loop, a), ca.jacobian(loop, v)],
                                 SX_OPTIONS)
    accel = model.accelerations(x, u_in, p)
    rho_a, rho_v = loop_jacobians(accel, w, q)
    return list(along(accel, -ca.solve(rho_a, rho_v), v, w, q))


def criteria_function(model: VehicleModel, compiled: bool | None = False) -> ca.Function:
    """``(x, u, p) -> (criteria)``: the linear criteria at a steady state, one graph.

    ``criteria`` holds :data:`~handling.model.linear.LINEAR_QUANTITIES` in order (C, S, Q, P,
    Rk, Q_eff, static margin, K, published K, L_eq, published L_eq; the published ones nan for
    skid steering), the same numbers as
    :meth:`StabilityAnalyser.at_point(x, u).linear <handling.stability.StabilityAnalyser.at_point>`
    — for mapping over the steady states of a sweep.

    Notes
    -----
    Axle cornering stiffness C_i = the sum of the axle's two contacts, C_x the mean of the two
    sides' longitudinal stiffnesses (:func:`stiffness_expressions`), the steer ratios
    k_i = ∂δ_i/∂δ (mean of the two wheels) as exact derivatives of the graph's wheel steer
    angles, then :func:`~handling.model.linear.linear_relations` on the symbols.
    """
    def build() -> ca.Function:
        vehicle = model.vehicle
        n = model.axle_count
        x = ca.SX.sym("x", len(model.state_names))
        u_in = ca.SX.sym("u", len(model.input_names))
        p = ca.SX.sym("p", len(model.parameter_names))
        cornering, longitudinal, par, levers = stiffness_expressions(model, x, u_in, p)
        axle = [cornering[2 * i] + cornering[2 * i + 1] for i in range(n)]
        side = 0.5 * (ca.sum1(longitudinal[0::2]) + ca.sum1(longitudinal[1::2]))
        ratios = [ca.SX(0)] * n
        if vehicle.axles.steered:
            y = model.outputs(x, u_in, p)
            steer = u_in[model.input_names.index("steer_angle")]
            ratios = [0.5 * (ca.jacobian(y[model.output_index(f"delta_{i + 1}L")], steer)
                             + ca.jacobian(y[model.output_index(f"delta_{i + 1}R")], steer)) for i in range(n)]
        positions = axle_levers(model, cornering, levers, [par[f"position_{i + 1}"] for i in range(n)])
        span = par["position_1"] - par[f"position_{n}"]
        values = linear_relations(axle, positions, ratios, side, par["mass"], par["track_width"], span,
                                  vehicle.steering_kind.imposes_side_speeds(vehicle.driveline),
                                  vehicle.steering_kind)
        return ca.Function("linear_criteria", [x, u_in, p], [ca.vertcat(*(values[k] for k in LINEAR_QUANTITIES))],
                           ["x", "u", "p"], ["criteria"])

    return model_function(model, ("linear_criteria",), build, compiled=compiled)
