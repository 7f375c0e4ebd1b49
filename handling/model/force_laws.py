"""Ground-force laws, all through one combined-slip interface.

Every law is a pure function ``law(s_x, s_y, alpha, normal_force, par) -> (f_x, f_y)`` written
with CasADi operations: s_x, s_y are the sliding-velocity slips of
:func:`handling.model.physics.sliding_slip` (s_x = (V_p − u_w)/|V_p|, s_y = v_w/|V_p|), α the slip
angle atan2(v_w, |u_w|), F_z the normal load and ``par`` the law's parameters of that axle; the
result is the shear force in the wheel frame, F_y opposing lateral sliding. ``par`` also holds
``slip_scale``, the η with which resultant slips are smoothed at zero (ModelOptions.slip_scale). The registry
:data:`LAWS` says which parameters each law takes in the vehicle file (``[ground]``; "per axle"
ones accept one value or a list; the file schema is :data:`handling.vehicle.laws.LAW_SCHEMAS`), and gives each law's small-slip stiffness (used for initial
guesses) and the largest force per unit load it can produce (used to reject turns beyond the
friction limit before solving).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, Callable

import casadi as ca

from ..typing import Value
from ..vehicle import Vehicle
from ..vehicle.laws import CONTACT_GEOMETRY, LAW_SCHEMAS
from . import terramechanics
from .physics import flexible_pad_force

#: a force law: ``(s_x, s_y, alpha, F_z, par) -> (F_x, F_y)``
LawFunction = Callable[[Value, Value, Value, Value, Mapping[str, Any]], tuple[Value, Value]]


def flexible_pad(s_x: Value, s_y: Value, alpha: Value, normal_force: Value,
                 par: Mapping[str, Any]) -> tuple[Value, Value]:
    r"""Maclaurin's flexible-pad law (thesis 2.9–2.12), see
    :func:`handling.model.physics.flexible_pad_force`:
    :math:`F_R = \text{peak}\,\mu F_z (1 - e^{-E s})`, s = |(s_x, s_y)|, F along (s_x, −s_y)."""
    return flexible_pad_force(s_x, s_y, normal_force, par["friction"], par["peak"], par["shape"],
                              par["slip_scale"])


def linear(s_x: Value, s_y: Value, alpha: Value, normal_force: Value, par: Mapping[str, Any]) -> tuple[Value, Value]:
    r"""Linear law without saturation: :math:`F_x = k_x F_z s_x`, :math:`F_y = -k_y F_z s_y`.

    Notes
    -----
    k_x, k_y are the longitudinal and lateral stiffness per unit load and per unit slip
    (``longitudinal_stiffness``, ``lateral_stiffness``). With it the linear n-axle model of
    docs/design.md §6 holds at every lateral acceleration.
    """
    return par["longitudinal_stiffness"] * normal_force * s_x, -par["lateral_stiffness"] * normal_force * s_y


def coulomb(s_x: Value, s_y: Value, alpha: Value, normal_force: Value, par: Mapping[str, Any]) -> tuple[Value, Value]:
    r"""Merritt/Steeds sliding (Coulomb) friction, smoothed near zero slip.

    Notes
    -----
    :math:`\mathbf F = \mu F_z\,(s_x, -s_y)/\sqrt{s_x^2 + s_y^2 + s_0^2}`: the full friction force
    μ F_z opposite to the sliding velocity once the slip is well above the smoothing slip s_0
    (``smoothing_slip``; at |s| = 10 s_0 the force is 99.5 % of μ F_z), and a steep linear law of
    stiffness μ/s_0 below it, so that value and derivatives stay finite at zero slip (thesis §2.3.2,
    Steeds 1950; Figs 7, 11).
    """
    scale = par["friction"] * normal_force / ca.sqrt(s_x * s_x + s_y * s_y + par["smoothing_slip"] ** 2)
    return scale * s_x, -scale * s_y


def tanh_law(s_x: Value, s_y: Value, alpha: Value, normal_force: Value, par: Mapping[str, Any]) -> tuple[Value, Value]:
    r"""Galvagno, Rondinelli and Velardocchia's hyperbolic-tangent law (thesis Table 1).

    Notes
    -----
    :math:`F_x = k \mu F_z \tanh(3 s/s_{F\max})`, :math:`F_y = k \mu F_z \tanh(-3\alpha/\alpha_{F\max})`,
    independently in the two directions (not a combined-slip law), with the thresholds s_Fmax
    (``slip_threshold``, 0.3 in the source) and α_Fmax (``slip_angle_threshold``, 30° in the
    source) and k = ``peak``.
    """
    force = par["peak"] * par["friction"] * normal_force
    return (force * ca.tanh(3.0 * s_x / par["slip_threshold"]),
            force * ca.tanh(-3.0 * alpha / par["slip_angle_threshold"]))


def kitano(s_x: Value, s_y: Value, alpha: Value, normal_force: Value, par: Mapping[str, Any]) -> tuple[Value, Value]:
    r"""Kitano and Kuma's exponential law (thesis 2.2).

    Notes
    -----
    :math:`F = F_N E_1 (1 - e^{-E_2 |S|})` opposite to the sliding direction, with |S| the
    resultant slip and E_1 (``coefficient``), E_2 (``exponent``) from pull-slip tests: the
    magnitude law of the flexible pad with μ·peak lumped into E_1.
    """
    resultant = ca.sqrt(s_x * s_x + s_y * s_y + par["slip_scale"] ** 2)
    per_slip = par["coefficient"] * normal_force * (-ca.expm1(-par["exponent"] * resultant)) / resultant
    return per_slip * s_x, -per_slip * s_y


def _magic(x: Value, b: Value, c: Value, d: Value, e: Value) -> Value:
    bx = b * x
    return d * ca.sin(c * ca.atan(bx - e * (bx - ca.atan(bx))))


def magic_formula(s_x: Value, s_y: Value, alpha: Value, normal_force: Value,
                  par: Mapping[str, Any]) -> tuple[Value, Value]:
    r"""Pacejka–Bakker Magic Formula, pure slip, combined by the similarity method (1992).

    Notes
    -----
    Pure slip (thesis 2.3): :math:`y(x) = D \sin[C \arctan\{B x - E (B x - \arctan B x)\}]` with
    D = peak_factor · μ F_z per direction. Combined slip (Pacejka & Bakker 1992, §4) with the
    theoretical slips σ_x = κ/(1+κ), σ_y = tan α/(1+κ) — which are exactly s_x and s_y here —
    and σ = |(σ_x, σ_y)|: :math:`F_x = (\sigma_x/\sigma) F_{x0}(\sigma)`,
    :math:`F_y = -(\sigma_y/\sigma) F_{y0}(\sigma)`, each pure curve evaluated at the resultant
    slip. Coefficients per direction in the file: ``stiffness_factor_x`` (B), ``shape_factor_x``
    (C), ``peak_factor_x`` (D/μF_z), ``curvature_factor_x`` (E), and the same with ``_y``.
    """
    sigma = ca.sqrt(s_x * s_x + s_y * s_y + par["slip_scale"] ** 2)
    load = par["friction"] * normal_force
    fx0 = _magic(sigma, par["stiffness_factor_x"], par["shape_factor_x"], par["peak_factor_x"] * load,
                 par["curvature_factor_x"])
    fy0 = _magic(sigma, par["stiffness_factor_y"], par["shape_factor_y"], par["peak_factor_y"] * load,
                 par["curvature_factor_y"])
    return fx0 * s_x / sigma, -fy0 * s_y / sigma


def bekker_janosi(s_x: Value, s_y: Value, alpha: Value, normal_force: Value,
                  par: Mapping[str, Any]) -> tuple[Value, Value]:
    r"""A rigid wheel on soft soil: Bekker's sinkage, Mohr–Coulomb strength, Janosi–Hanamoto shear.

    Notes
    -----
    The wheel (diameter D = ``wheel_diameter``, width b = ``contact_width``) sinks to
    z₀ = [3 F_z/((3 − n)(k_c + b k_φ)√D)]^(2/(2n+1)) and touches the soil over the arc
    l = (D/2) arccos(1 − 2 z₀/D) (:mod:`handling.model.terramechanics`). Every point of the arc
    slips at the resultant slip i = |(s_x, s_y)|, so the shear displacement grows as i x from the
    entry point and the resultant shear force is
    :math:`F = (b l c + F_z 	anarphi)[1 - K/(i l)(1 - e^{-i l/K})]` (Wong 4.9 on the arc),
    directed along (s_x, −s_y) like the other laws. The compaction resistance is the graph's
    rolling resistance on soft ground (:mod:`handling.model.terramechanics`). Tracks use the
    distributed form along the track instead (:func:`~handling.model.terramechanics.track_segment_shear`).
    """
    width, diameter = par["contact_width"], par["wheel_diameter"]
    sinkage = terramechanics.rigid_wheel_sinkage(normal_force, width, diameter, par["sinkage_exponent"],
                                                 par["cohesive_modulus"], par["frictional_modulus"])
    length = terramechanics.rigid_wheel_contact_length(sinkage, diameter)
    capacity = width * length * par["cohesion"] + ca.fmax(normal_force, 0.0) * ca.tan(par["friction_angle"])
    slip = ca.sqrt(s_x * s_x + s_y * s_y + par["slip_scale"] ** 2)
    force = terramechanics.patch_traction(capacity, slip, length, par["shear_deformation_modulus"])
    return force * s_x / slip, -force * s_y / slip


def _tracks_only(s_x: Value, s_y: Value, alpha: Value, normal_force: Value,
                 par: Mapping[str, Any]) -> tuple[Value, Value]:  # pragma: no cover - the schema refuses tyres
    raise NotImplementedError("the Merritt/Steeds law acts along a track (handling.model.terramechanics)")


@dataclass(frozen=True)
class ForceLaw:
    """A law with its vehicle-file parameters and two derived properties.

    Attributes
    ----------
    function : callable
        ``(s_x, s_y, alpha, F_z, par) -> (F_x, F_y)``.
    scalar : tuple of str
        Parameters with one value for the vehicle.
    per_axle : tuple of str
        Parameters with one value or one per axle.
    stiffness : callable
        ``par -> (k_x, k_y)``: small-slip force per unit load and unit slip (s_x, s_y).
    limit : callable
        ``par -> f``: an upper bound of |F|/F_z (``par`` holds the law's parameters and, for the
        laws with a contact geometry, ``contact_area`` (m², the vehicle's) and ``weight`` (N)).
    distributed : bool
        On tracks the law acts along the track's ground contact
        (:func:`~handling.model.terramechanics.track_segment_shear`), not at the road wheels.
    geometry : bool
        The law needs the contact geometry (``contact_width`` and ``contact_length`` or
        ``wheel_diameter``) among its parameters.
    """

    function: LawFunction
    scalar: tuple[str, ...]
    per_axle: tuple[str, ...]
    stiffness: Callable[[Mapping[str, Any]], tuple[Value, Value]]
    limit: Callable[[Mapping[str, Any]], float]
    distributed: bool = False
    geometry: bool = False


def _law(name: str, function: LawFunction, stiffness: Callable[[Mapping[str, Any]], tuple[Value, Value]],
         limit: Callable[[Mapping[str, Any]], float], distributed: bool = False) -> ForceLaw:
    schema = LAW_SCHEMAS[name]
    return ForceLaw(function, schema.scalar, schema.per_axle, stiffness, limit, distributed, schema.geometry)


def _soil_length(par: Mapping[str, Any]) -> float:
    """The length over which the shear displacement builds up, for first guesses: the track's
    ground contact, or a tenth of the wheel diameter."""
    return par["contact_length"] if "contact_length" in par else 0.1 * par["wheel_diameter"]


LAWS: dict[str, ForceLaw] = {
    "flexible_pad": _law("flexible_pad", flexible_pad,
                         lambda p: (p["peak"] * p["friction"] * p["shape"],) * 2,
                         lambda p: p["peak"] * p["friction"]),
    "linear": _law("linear", linear,
                   lambda p: (p["longitudinal_stiffness"], p["lateral_stiffness"]),
                   lambda p: math.inf),
    "coulomb": _law("coulomb", coulomb,
                    lambda p: (p["friction"] / p["smoothing_slip"],) * 2,
                    lambda p: p["friction"]),
    "tanh": _law("tanh", tanh_law,
                 lambda p: (3 * p["peak"] * p["friction"] / p["slip_threshold"],
                            3 * p["peak"] * p["friction"] / p["slip_angle_threshold"]),
                 lambda p: math.sqrt(2.0) * p["peak"] * p["friction"]),
    "kitano": _law("kitano", kitano,
                   lambda p: (p["coefficient"] * p["exponent"],) * 2,
                   lambda p: p["coefficient"]),
    "magic_formula": _law("magic_formula", magic_formula,
                          lambda p: (p["stiffness_factor_x"] * p["shape_factor_x"] * p["peak_factor_x"] * p["friction"],
                                     p["stiffness_factor_y"] * p["shape_factor_y"] * p["peak_factor_y"] * p["friction"]),
                          lambda p: max(abs(p["peak_factor_x"]), abs(p["peak_factor_y"])) * p["friction"]),
    # small slip: F ≈ (W tan φ + A c) · i l/(2K) (the strength τ_max = c + p tan φ times the mean
    # j/K along the contact; cohesion counts: a φ = 0 clay has a stiffness); at most A c + W tan φ
    "bekker_janosi": _law("bekker_janosi", bekker_janosi,
                          lambda p: ((math.tan(p["friction_angle"]) + p["cohesion"] * p["contact_area"] / p["weight"])
                                     * _soil_length(p) / (2 * p["shear_deformation_modulus"]),) * 2,
                          lambda p: math.tan(p["friction_angle"]) + p["cohesion"] * p["contact_area"] / p["weight"],
                          distributed=True),
    "merritt_steeds": _law("merritt_steeds", _tracks_only,
                           lambda p: (p["friction"] / p["smoothing_slip"],) * 2,
                           lambda p: p["friction"], distributed=True),
}

def law_parameters(vehicle: Vehicle, axle: int) -> dict[str, float]:
    """The parameters of the vehicle's force law on ``axle`` (0-based) for its stiffness and
    limit (:class:`ForceLaw`): the ``[ground]`` values, and for the soft-ground laws the contact
    geometry, the vehicle's weight and (a bound of) its contact area — a track's ground contact,
    or a wheel's whole half circumference."""
    par = dict(vehicle.ground.axle_parameters(axle))
    if LAWS[vehicle.ground.law].geometry:
        par.update({key: getattr(vehicle.axles, key) for key in CONTACT_GEOMETRY[vehicle.contact]})
        width = par["contact_width"]
        per_side = (par["contact_length"] if vehicle.contact == "track"
                    else vehicle.axle_count * 0.5 * math.pi * par["wheel_diameter"])
        par.update(weight=vehicle.weight, contact_area=2 * width * per_side)
    return par


if set(LAWS) != set(LAW_SCHEMAS):  # pragma: no cover - a law added to one table and not the other
    raise ImportError("handling.model.force_laws and handling.vehicle.laws list different force laws")
