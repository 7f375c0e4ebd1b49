"""Soft ground: Bekker's pressure–sinkage law, Mohr–Coulomb shear strength and the
Janosi–Hanamoto shear–displacement law, for tracks and rigid wheels.

Every function is one relation, written with CasADi operations so that it works on symbols (the
model graph) and on numbers alike. Sources: M. G. Bekker, *Theory of Land Locomotion* (1956) and
*Introduction to Terrain-Vehicle Systems* (1969); J. Y. Wong, *Theory of Ground Vehicles*, 4th
ed. (2008), ch. 2 (terrain), 4 (tracks) and 7 (skid steering); Janosi and Hanamoto (1961).
docs/design.md §10 says how the package applies them.

Terrain parameters (a :class:`~handling.vehicle.Terrain`): sinkage exponent n, cohesive and
frictional moduli k_c (N/m^(n+1)) and k_φ (N/m^(n+2)), cohesion c (Pa), angle of internal
friction φ (rad) and shear deformation modulus K (m).
"""

from __future__ import annotations

import threading
from collections.abc import Callable, Sequence

import casadi as ca
import numpy as np

from ..typing import FloatArray, Value


def bekker_modulus(width: Value, cohesive_modulus: Value, frictional_modulus: Value) -> Value:
    """k = k_c/b + k_φ, N/m^(n+2): the pressure–sinkage modulus of a contact of width b.

    Notes
    -----
    Bekker's pressure–sinkage relation p = (k_c/b + k_φ) z^n (Wong 2.38).
    """
    return cohesive_modulus / width + frictional_modulus


def plate_sinkage(pressure: Value, width: Value, exponent: Value, cohesive_modulus: Value,
                  frictional_modulus: Value) -> Value:
    """Sinkage z = (p/k)^(1/n), m, of a plate (a track's ground contact) under pressure p.

    Notes
    -----
    Inverse of p = k z^n (Wong 2.38); for a track of length l and width b under uniform pressure
    p = W/(b l) this is the track's static sinkage z₀ (Wong 4.2). Negative pressures (a contact
    that has lifted off) give zero sinkage.
    """
    modulus = bekker_modulus(width, cohesive_modulus, frictional_modulus)
    return (ca.fmax(pressure, 0.0) / modulus) ** (1.0 / exponent)


def compaction_work(width: Value, sinkage: Value, exponent: Value, cohesive_modulus: Value,
                    frictional_modulus: Value) -> Value:
    """b ∫₀^z p dz = b k z^(n+1)/(n+1), N: the compaction resistance of a contact of width b that
    leaves a rut of depth z.

    Notes
    -----
    The work to press a rut of unit length to the depth z, which is the motion resistance of a
    track or a rigid wheel on soft ground (Bekker; Wong 4.4 for tracks, 2.57 for rigid wheels):
    R_c = b (k_c/b + k_φ) z^(n+1)/(n+1).
    """
    modulus = bekker_modulus(width, cohesive_modulus, frictional_modulus)
    return width * modulus * sinkage ** (exponent + 1.0) / (exponent + 1.0)


def rigid_wheel_sinkage(load: Value, width: Value, diameter: Value, exponent: Value, cohesive_modulus: Value,
                        frictional_modulus: Value) -> Value:
    """Sinkage z₀ of a rigid wheel of diameter D and width b under the load W, m.

    Notes
    -----
    Bekker's rigid-wheel sinkage (Wong 2.55):
    z₀ = [3 W / ((3 − n)(k_c + b k_φ) √D)]^(2/(2n+1)), valid for n < 3.
    """
    base = 3.0 * ca.fmax(load, 0.0) / ((3.0 - exponent) * (cohesive_modulus + width * frictional_modulus)
                                       * ca.sqrt(diameter))
    return base ** (2.0 / (2.0 * exponent + 1.0))


def rigid_wheel_contact_length(sinkage: Value, diameter: Value) -> Value:
    """Length of the arc over which a rigid wheel of diameter D touches the soil at sinkage z, m.

    Notes
    -----
    The entry angle θ₀ = arccos(1 − 2 z/D) and the arc (D/2) θ₀ from the entry point to the
    bottom (Wong 2.52); ≈ √(D z) for z ≪ D. Sinkages beyond the radius are outside the theory
    (trims refuse them, :mod:`handling.trim.acceptance`); the arc is held finite there so that
    the solver reaches them and says so.
    """
    cosine = ca.fmax(1.0 - 2.0 * sinkage / diameter, -0.999)  # beyond a sinkage of D the arc stops growing
    return 0.5 * diameter * ca.acos(cosine)


def shear_strength(pressure: Value, cohesion: Value, friction_angle: Value) -> Value:
    """Mohr–Coulomb shear strength τ_max = c + p tan φ, Pa (Wong 2.61)."""
    return cohesion + ca.fmax(pressure, 0.0) * ca.tan(friction_angle)


def janosi_hanamoto(strength: Value, displacement: Value, shear_modulus: Value) -> Value:
    """Shear stress τ = τ_max (1 − e^(−j/K)) at the shear displacement j ≥ 0, Pa (Wong 2.66)."""
    return strength * (-ca.expm1(-displacement / shear_modulus))


def patch_traction(capacity: Value, slip: Value, length: Value, shear_modulus: Value) -> Value:
    """The shear force of a contact patch of length l whose every point slips at the ratio i.

    Parameters
    ----------
    capacity : float or symbol
        A c + W tan φ, N: the patch's full shear strength (area A, load W).
    slip : float or symbol
        Slip i ≥ 0 (the resultant sliding speed over the peripheral speed).
    length, shear_modulus : float or symbol
        l and K, m.

    Notes
    -----
    With uniform pressure and the shear displacement j = i x growing from the front of the
    patch, ∫₀^l τ b dx = (A c + W tan φ) [1 − K/(i l) (1 − e^(−i l/K))] (Wong 4.9): the
    tractive effort of a track, and of a rigid wheel's contact arc.
    """
    ratio = ca.fmax(slip * length / shear_modulus, 1e-12)
    return capacity * (1.0 - (-ca.expm1(-ratio)) / ratio)


def gauss_legendre(points: int) -> tuple[np.ndarray, np.ndarray]:
    """Nodes and weights of ``points``-point Gauss–Legendre quadrature on [−1, 1]."""
    return np.polynomial.legendre.leggauss(int(points))


#: The quadratures of a track's segment written once per rule as an SX Function (:func:`template`)
#: and inlined from it into a graph: the same operations as writing them out from Python, which
#: cost about 20 ms a segment — most of the soft-ground model's build (70 segments, 2 s).
_TEMPLATES: dict[tuple, ca.Function] = {}
_TEMPLATE_LOCK = threading.Lock()
#: set while a template is being written (its relation then writes itself out)
_WRITING = threading.local()


def template(relation: Callable[..., tuple[Value, ...]], count: int, nodes: FloatArray, weights: FloatArray,
             settings: Sequence[float]) -> ca.Function:
    """``relation`` (:func:`track_segment_shear`, :func:`shear_relaxation_lengths` or
    :func:`track_segment_coulomb`) as the SX Function of its ``count`` leading values
    (scalars) for one quadrature rule and numeric settings (ε, η), built once per rule.

    Its outputs are the relation's; its graph is the relation's operations in order, so calling
    it on symbols inlines what writing the relation out would write, and on numbers gives the
    same numbers.
    """
    key = (relation.__name__, int(count), tuple(map(float, nodes)), tuple(map(float, weights)),
           tuple(map(float, settings)))
    with _TEMPLATE_LOCK:
        function = _TEMPLATES.get(key)
    if function is None:
        symbols = [ca.SX.sym(f"a{k}") for k in range(count)]
        _WRITING.active = True
        try:
            outputs = relation(*symbols, nodes, weights, *settings)
        finally:
            _WRITING.active = False
        function = ca.Function(relation.__name__, symbols, list(outputs))
        with _TEMPLATE_LOCK:
            function = _TEMPLATES.setdefault(key, function)
    return function


def _from_template(relation: Callable[..., tuple[Value, ...]], values: Sequence[Value], nodes: FloatArray,
                   weights: FloatArray, settings: Sequence[Value]) -> tuple[Value, ...] | None:
    """``relation(*values, nodes, weights, *settings)`` inlined from its :func:`template` where some
    value is an SX scalar expression (none an MX one) and the settings are numbers; None
    otherwise (numbers, arrays, MX: the relation is written out)."""
    numbers = [s for s in settings if isinstance(s, (int, float))]
    if getattr(_WRITING, "active", False) or len(numbers) != len(settings):
        return None
    for value in values:
        if isinstance(value, ca.MX) or (isinstance(value, (ca.SX, ca.DM)) and value.numel() != 1) or \
                (isinstance(value, np.ndarray) and value.size != 1):
            return None
    if not any(isinstance(value, ca.SX) for value in values):
        return None
    return tuple(template(relation, len(values), nodes, weights, numbers)(*values))


def _entry_and_inverse(peripheral: Value, x_front: Value, x_rear: Value, speed_scale: Value) -> tuple[Value, Value]:
    """Where a track's elements touch down (the front while V_p ≥ 0) and 1/V_p, smoothed at 0."""
    return (ca.if_else(peripheral >= 0, x_front, x_rear),
            peripheral / (peripheral * peripheral + speed_scale * speed_scale))


def shear_displacement(sliding_x: Value, lateral_speed: Value, yaw_rate: Value, x: Value, entry: Value,
                       inverse: Value) -> tuple[Value, Value]:
    """The shear displacement (j_x, j_y) of the track element at x, m.

    Notes
    -----
    Wong §7.2: the element slid at v_s(x') = (u − r y − V_p, v + r x') while it travelled from the
    entry x_e to x, so j(x) = ((u − r y − V_p)(x_e − x), v (x_e − x) + r (x_e² − x²)/2)/V_p.
    """
    return (sliding_x * (entry - x) * inverse,
            (lateral_speed * (entry - x) + 0.5 * yaw_rate * (entry * entry - x * x)) * inverse)


def track_segment_shear(sliding_x: Value, lateral_speed: Value, yaw_rate: Value, peripheral: Value, x_low: Value,
                        x_high: Value, x_centre: Value, x_front: Value, x_rear: Value, strength: Value, width: Value,
                        shear_modulus: Value, nodes: FloatArray, weights: FloatArray, speed_scale: Value,
                        slip_scale: Value) -> tuple[Value, Value, Value]:
    """Shear forces and yaw moment of one segment [x_low, x_high] of a track's ground contact.

    Parameters
    ----------
    sliding_x : float or symbol
        Longitudinal sliding speed of the track over the ground, u − r y − V_p (body frame), m/s.
    lateral_speed : float or symbol
        v: the track's lateral sliding speed at x = 0; at x it is v + r x, m/s.
    yaw_rate : float or symbol
        r, rad/s.
    peripheral : float or symbol
        V_p, the track's speed relative to the hull, m/s (+: the ground run moves rearwards).
    x_low, x_high, x_centre : float or symbol
        The segment's ends and the point its forces are referred to, m (body x).
    x_front, x_rear : float or symbol
        The ends of the track's ground contact, m.
    strength : float or symbol
        τ_max = c + p tan φ over the segment (uniform pressure), Pa.
    width, shear_modulus : float or symbol
        b and K, m.
    nodes, weights : arrays
        Gauss–Legendre quadrature on [−1, 1] (:func:`gauss_legendre`).
    speed_scale : float
        ε, m/s, smoothing 1/V_p at zero.
    slip_scale : float
        η: the sliding direction v_s/|v_s| is smoothed with |v_s|² + η² (V_p² + ε²) — at zero
        sliding the shear displacement and the stress vanish, so a tiny η keeps the force smooth
        without biasing it.

    Returns
    -------
    f_x, f_y, m_z
        Forces on the vehicle (body frame, N) and the yaw moment of f_y about x_centre (N m).

    Notes
    -----
    Wong's general theory of skid steering (Wong §7.2): a track element touches down at the
    front (V_p > 0; at the rear when the track runs forwards) and slides over the ground at
    v_s(x) = (u − r y − V_p, v + r x) while it travels to x, so its shear displacement is
    j(x) = (1/V_p) ∫_x^{x_e} v_s dx' = ((u − r y − V_p)(x_e − x), v (x_e − x) + r (x_e² − x²)/2)/V_p,
    and the shear stress τ = τ_max (1 − e^(−|j|/K)) acts against v_s. The forces are ∫ τ b dx over
    the segment by Gauss–Legendre quadrature (the integrand changes direction where v + r x
    changes sign, so the rule converges algebraically there; tests/test_soft_ground.py measures it).
    """
    inlined = _from_template(track_segment_shear, (sliding_x, lateral_speed, yaw_rate, peripheral, x_low, x_high,
                                                   x_centre, x_front, x_rear, strength, width, shear_modulus),
                             nodes, weights, (speed_scale, slip_scale))
    if inlined is not None:
        return inlined[0], inlined[1], inlined[2]
    entry, inverse = _entry_and_inverse(peripheral, x_front, x_rear, speed_scale)
    floor = slip_scale * slip_scale * (peripheral * peripheral + speed_scale * speed_scale)
    half, middle = 0.5 * (x_high - x_low), 0.5 * (x_high + x_low)
    f_x: Value = 0.0
    f_y: Value = 0.0
    m_z: Value = 0.0
    for node, weight in zip(nodes, weights):
        x = middle + half * float(node)
        lateral = lateral_speed + yaw_rate * x
        j_x, j_y = shear_displacement(sliding_x, lateral_speed, yaw_rate, x, entry, inverse)
        displacement = ca.sqrt(j_x * j_x + j_y * j_y + (1e-9 * shear_modulus) ** 2)
        stress = janosi_hanamoto(strength, displacement, shear_modulus)
        speed = ca.sqrt(sliding_x * sliding_x + lateral * lateral + floor)
        area = width * half * float(weight)
        d_x, d_y = -stress * sliding_x / speed * area, -stress * lateral / speed * area
        f_x, f_y, m_z = f_x + d_x, f_y + d_y, m_z + (x - x_centre) * d_y
    return f_x, f_y, m_z


def shear_relaxation_lengths(sliding_x: Value, lateral_speed: Value, yaw_rate: Value, peripheral: Value, x_low: Value,
                             x_high: Value, x_front: Value, x_rear: Value, shear_modulus: Value, nodes: FloatArray,
                             weights: FloatArray, speed_scale: Value) -> tuple[Value, Value]:
    """The relaxation lengths ``(lateral, longitudinal)`` of the shear forces of one segment
    [x_low, x_high] of a track's ground contact on soft ground, m.

    Parameters
    ----------
    sliding_x, lateral_speed, yaw_rate, peripheral, x_low, x_high, x_front, x_rear, shear_modulus, nodes, weights, speed_scale
        As :func:`track_segment_shear` (the operating point's kinematics).

    Notes
    -----
    A track element at the distance ξ = |x_e − x| from where it touched down carries the shear
    displacement accumulated while it travelled ξ (Wong §7.2), so after a change of the lateral
    sliding its displacement follows the change's moving average over the last ξ of travel —
    whose first-order equivalent (the same phase at low frequency, (1 − e^(−τs))/(τs) ≈ 1/(1 + τs/2))
    is a lag over ξ/2. The segment's lateral force is a sum of such elements, each weighted by its
    stiffness to the lateral displacement, which a lateral-sliding change δv moves by ξ δv/V_p:
    w(ξ) = ξ ∂τ_y/∂j_y, with the Janosi–Hanamoto stress τ(|j|) ĵ (τ = τ_max (1 − e^(−|j|/K))),

    .. math:: \\frac{K}{\\tau_{max}}\\frac{\\partial \\tau_y}{\\partial j_y} = \\hat j_y^2 e^{-|j|/K}
              + (1 - \\hat j_y^2)\\,\\frac{1 - e^{-|j|/K}}{|j|/K},

    and the segment's relaxation length is σ = ½ ∫ ξ w dξ / ∫ w dξ (Gauss–Legendre, as the
    forces). Near free rolling (|j| ≪ K everywhere) w ∝ ξ and σ = (a² + ab + b²)/(3 (a + b)) for a
    segment from a to b behind the entry; where the soil is sheared past K (|j| ≳ K, tight turns,
    large slips) the elements far from the entry stiffen less and σ falls toward half the
    segment's mean distance, (a + b)/4. The modulus K sets where between the two a share lies. The
    longitudinal length weights the elements by ∂τ_x/∂j_x (the formula with x and y exchanged).
    """
    inlined = _from_template(shear_relaxation_lengths, (sliding_x, lateral_speed, yaw_rate, peripheral, x_low,
                                                        x_high, x_front, x_rear, shear_modulus),
                             nodes, weights, (speed_scale,))
    if inlined is not None:
        return inlined[0], inlined[1]
    entry, inverse = _entry_and_inverse(peripheral, x_front, x_rear, speed_scale)
    # graded toward the segment's end nearer the entry, x = near + (far − near) t², where a soil
    # sheared past K leaves a boundary layer about K/|s| deep (t² keeps polynomials exact)
    near, far = ca.if_else(peripheral >= 0, x_high, x_low), ca.if_else(peripheral >= 0, x_low, x_high)
    moments: list[Value] = [0.0, 0.0]
    totals: list[Value] = [0.0, 0.0]
    for node, weight in zip(nodes, weights):
        t = 0.5 * (float(node) + 1.0)
        x = near + (far - near) * t * t
        distance = ca.fabs(entry - x)
        weight = float(weight) * t  # dx ∝ t dt
        j_x, j_y = shear_displacement(sliding_x, lateral_speed, yaw_rate, x, entry, inverse)
        squared = j_x * j_x + j_y * j_y + (1e-9 * shear_modulus) ** 2
        ratio = ca.sqrt(squared) / shear_modulus
        # K/τ_max dτ/d|j| (floored: sheared far past K along the force, every element's is nil and the
        # length, which then lags nothing, stays defined) and K/τ_max τ/|j|
        tangent, secant = ca.exp(-ratio) + 1e-250, -ca.expm1(-ratio) / ratio
        for k, along in enumerate((j_y * j_y / squared, j_x * j_x / squared)):  # ĵ² in the force's direction
            element = weight * (along * tangent + (1.0 - along) * secant) * distance
            moments[k], totals[k] = moments[k] + element * distance, totals[k] + element
    return 0.5 * moments[0] / totals[0], 0.5 * moments[1] / totals[1]


def incremental_compaction(sinkages: Sequence[Value], width: Value, exponent: Value, cohesive_modulus: Value,
                           frictional_modulus: Value) -> list[Value]:
    """The compaction resistance of each of a row of contacts that run in one rut, front first.

    Each contact deepens the rut from the deepest sinkage ahead of it to its own (if deeper):
    R_k = b k (max(z₁…z_k)^(n+1) − max(z₁…z_{k−1})^(n+1))/(n+1). They sum to b k z_max^(n+1)/(n+1),
    the compaction of the whole row; under uniform pressure all of it falls on the first.
    """
    deepest: Value = 0.0
    previous: Value = 0.0
    out: list[Value] = []
    for sinkage in sinkages:
        deepest = ca.fmax(deepest, sinkage)
        work = compaction_work(width, deepest, exponent, cohesive_modulus, frictional_modulus)
        out.append(work - previous)
        previous = work
    return out


def track_segment_coulomb(sliding_x: Value, lateral_speed: Value, yaw_rate: Value, peripheral: Value, x_low: Value,
                          x_high: Value, x_centre: Value, line_load: Value, friction: Value, smoothing_slip: Value,
                          nodes: FloatArray, weights: FloatArray, speed_scale: Value) -> tuple[Value, Value, Value]:
    """Coulomb friction along one segment of a track (the Merritt/Steeds model), forces and yaw moment.

    Parameters
    ----------
    sliding_x, lateral_speed, yaw_rate, peripheral, x_low, x_high, x_centre, nodes, weights, speed_scale
        As :func:`track_segment_shear`.
    line_load : float or symbol
        The segment's load per unit length, N/m (uniform over the segment).
    friction : float or symbol
        μ.
    smoothing_slip : float or symbol
        s₀: below a local slip |v_s|/|V_p| of about s₀ the friction grows linearly (as the point
        Coulomb law of :mod:`handling.model.force_laws`).

    Returns
    -------
    f_x, f_y, m_z
        Body-frame forces on the vehicle (N) and the yaw moment of f_y about x_centre (N m).

    Notes
    -----
    Steeds (1950), as Maclaurin (2007) compares it with the flexible pad: every element of the
    track's ground contact carries μ times its load, against its sliding velocity
    v_s(x) = (u − r y − V_p, v + r x) — dF = −μ q v_s/√(|v_s|² + s₀² (V_p² + ε²)) dx. The turning
    moment and the lateral force come from where along the track the sliding turns (the
    shifted turning centres), not from a stiffness.
    """
    inlined = _from_template(track_segment_coulomb, (sliding_x, lateral_speed, yaw_rate, peripheral, x_low, x_high,
                                                     x_centre, line_load, friction, smoothing_slip),
                             nodes, weights, (speed_scale,))
    if inlined is not None:
        return inlined[0], inlined[1], inlined[2]
    half, middle = 0.5 * (x_high - x_low), 0.5 * (x_high + x_low)
    floor = smoothing_slip * smoothing_slip * (peripheral * peripheral + speed_scale * speed_scale)
    f_x: Value = 0.0
    f_y: Value = 0.0
    m_z: Value = 0.0
    for node, weight in zip(nodes, weights):
        x = middle + half * float(node)
        lateral = lateral_speed + yaw_rate * x
        scale = friction * line_load * half * float(weight) / ca.sqrt(sliding_x * sliding_x + lateral * lateral + floor)
        d_x, d_y = -scale * sliding_x, -scale * lateral
        f_x, f_y, m_z = f_x + d_x, f_y + d_y, m_z + (x - x_centre) * d_y
    return f_x, f_y, m_z
