"""The physical relations of the model, one small pure function each.

Every function is written with :mod:`casadi` operations only, so it accepts CasADi symbols
(``SX``/``MX``) and plain floats alike and never branches on a symbolic value. Conventions are
those of docs/design.md §1: ISO 8855 body axes (x forward, y left, z up), origin at the CG, left
contacts at y = +t/2, right at y = −t/2, SI units.
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca

from ..typing import Value

# the road-wheel angles of a steered axle are the Ackermann kind's own relation (its kinematics:
# handling.vehicle.steering); named here beside the other relations of the model
from ..vehicle.steering import ackermann_wheel_angles  # noqa: F401


def smooth_abs(value: Value, scale: Value) -> Value:
    r"""Smooth absolute value, :math:`\sqrt{a^2 + \varepsilon^2}`.

    Equal to :math:`|a|` to relative order :math:`(\varepsilon/a)^2` away from zero, and smooth
    (with finite derivatives) at zero, where it is :math:`\varepsilon`.
    """
    return ca.sqrt(value * value + scale * scale)


def contact_point_velocity(u: Value, v: Value, yaw_rate: Value, x: Value, y: Value) -> tuple[Value, Value]:
    r"""Body-frame velocity of the hull above a contact at (x, y).

    Notes
    -----
    Rigid-body kinematics (thesis 3.36–3.39): :math:`u_c = u - r y`, :math:`v_c = v + r x`.
    """
    return u - yaw_rate * y, v + yaw_rate * x


def to_wheel_frame(u_c: Value, v_c: Value, wheel_angle: Value) -> tuple[Value, Value]:
    r"""Rotate a body-frame velocity (or force) into the frame of a wheel steered by δ_w.

    Notes
    -----
    :math:`u_w = u_c\cos\delta_w + v_c\sin\delta_w`, :math:`v_w = -u_c\sin\delta_w +
    v_c\cos\delta_w`. For an unsteered contact (δ_w = 0) it is the identity.
    """
    c, s = ca.cos(wheel_angle), ca.sin(wheel_angle)
    return u_c * c + v_c * s, -u_c * s + v_c * c


def to_body_frame(f_x: Value, f_y: Value, wheel_angle: Value) -> tuple[Value, Value]:
    r"""Rotate a wheel-frame force back to the body frame (the thesis omits this; docs/design.md §3).

    Notes
    -----
    :math:`F_{x,b} = F_x\cos\delta_w - F_y\sin\delta_w`, :math:`F_{y,b} = F_x\sin\delta_w +
    F_y\cos\delta_w`.
    """
    c, s = ca.cos(wheel_angle), ca.sin(wheel_angle)
    return f_x * c - f_y * s, f_x * s + f_y * c


def sliding_slip(u_w: Value, v_w: Value, peripheral_speed: Value, speed_scale: Value) -> tuple[Value, Value]:
    r"""Slip vector from the sliding velocity of the pad over the ground (docs/design.md §3 decision).

    Parameters
    ----------
    u_w, v_w : float or casadi symbol
        Velocity of the hull above the contact in the wheel frame, m/s.
    peripheral_speed : float or casadi symbol
        V_p, the track speed of that side or the wheel's r_w ω, m/s.
    speed_scale : float
        ε of the smoothed :math:`|V_p|`, m/s.

    Returns
    -------
    s_x, s_y
        Longitudinal and lateral slip.

    Notes
    -----
    :math:`s_x = (V_p - u_w)/|V_p|_\varepsilon`, :math:`s_y = v_w/|V_p|_\varepsilon`, with
    :math:`|a|_\varepsilon = \sqrt{a^2+\varepsilon^2}`. (s_x, −s_y) points along the force that
    opposes the pad's sliding velocity (u_w − V_p, v_w) in forward and reverse driving, braking,
    point turns and at standstill. With the contact time x/V_p this is Maclaurin's
    shear-displacement result (thesis 2.13–2.18). In forward traction s_x is the thesis's
    (3.50, 3.58) and s_y = (1 − s_x) tan α (3.51, 3.59).
    """
    magnitude = smooth_abs(peripheral_speed, speed_scale)
    return (peripheral_speed - u_w) / magnitude, v_w / magnitude


def thesis_slip(u_c: Value, v_c: Value, wheel_angle: Value, peripheral_speed: Value) -> tuple[Value, Value]:
    r"""The thesis's forward-driving slips: longitudinal slip and tan of the slip angle.

    Parameters
    ----------
    u_c, v_c : float or casadi symbol
        Body-frame velocity of the hull above the contact, m/s.
    wheel_angle : float or casadi symbol
        Steer angle δ of the wheel (0 for unsteered contacts and tracks), rad.
    peripheral_speed : float or casadi symbol
        V_p (track speed, or r_w ω), m/s.

    Notes
    -----
    Literally (3.50–3.53) and (3.58–3.61): :math:`s = (V_p - u_c)/V_p` with the body-frame
    u_c, and :math:`\tan\alpha = \tan(\operatorname{atan}(v_c/u_c) - \delta)`, computed as
    :math:`(v_c\cos\delta - u_c\sin\delta)/(u_c\cos\delta + v_c\sin\delta)`. Valid only for
    V_p > 0 and u_c > 0 (forward traction); singular in point turns and at standstill (thesis §4.2).
    """
    c, s = ca.cos(wheel_angle), ca.sin(wheel_angle)
    return (peripheral_speed - u_c) / peripheral_speed, (v_c * c - u_c * s) / (u_c * c + v_c * s)


def slip_angle(u_w: Value, v_w: Value, speed_scale: Value) -> Value:
    r"""Slip angle of a contact, ISO 8855 sign: + when the contact moves to the left of its heading.

    Notes
    -----
    :math:`\alpha = \operatorname{atan2}(v_w, |u_w|_\varepsilon)`, in (−π/2, π/2) in forward and
    reverse motion. The lateral force is of opposite sign, so the cornering stiffness
    C = −∂F_y/∂α is positive. (docs/design.md §6 writes the linear model with the opposite, SAE-like,
    sign of α; the stiffness is the same positive number.)
    """
    return ca.atan2(v_w, smooth_abs(u_w, speed_scale))


def flexible_pad_force(s_x: Value, s_y: Value, normal_force: Value, friction: Value, peak: Value, shape: Value,
                       slip_scale: Value) -> tuple[Value, Value]:
    r"""Maclaurin's flexible-pad combined-slip force law.

    Parameters
    ----------
    s_x, s_y : float or casadi symbol
        Longitudinal and lateral slip.
    normal_force : float or casadi symbol
        F_z ≥ 0, N.
    friction, peak, shape : float or casadi symbol
        μ, the peak factor (0.94) and the shape exponent E (10.7).
    slip_scale : float
        η: the resultant slip is smoothed as :math:`\sqrt{s_x^2+s_y^2+\eta^2}` so that value and
        derivatives are finite at zero slip (η ~ 1e-8 changes no force by more than 1e-16
        relative at slips above 1e-4).

    Returns
    -------
    f_x, f_y
        Longitudinal and lateral shear force in the wheel frame, N.

    Notes
    -----
    Thesis (2.9–2.12), (3.46–3.57): :math:`s = \sqrt{s_x^2 + s_y^2}`,
    :math:`F_R = \text{peak}\,\mu F_z (1 - e^{-E s})`, :math:`F_x = (s_x/s) F_R`,
    :math:`F_y = -(s_y/s) F_R` (the minus makes the lateral force oppose lateral sliding; the
    thesis writes it with SAE-signed stiffness). Computed as
    :math:`F_R/s = \text{peak}\,\mu F_z\,(-\operatorname{expm1}(-E s))/s`, accurate down to
    s = η, where it tends to peak μ F_z E (the small-slip stiffness per unit slip).
    """
    resultant = ca.sqrt(s_x * s_x + s_y * s_y + slip_scale * slip_scale)
    force_per_slip = peak * friction * normal_force * (-ca.expm1(-shape * resultant)) / resultant
    return force_per_slip * s_x, -force_per_slip * s_y


def rolling_resistance(normal_force: Value, rolling_speed: Value, vehicle_speed: Value, coefficient: Value,
                       speed_coefficient: Value, speed_scale: Value) -> Value:
    r"""Rolling resistance of one contact along its rolling direction, N (negative = opposing).

    Notes
    -----
    Thesis (3.18): magnitude :math:`F_z (f_r + k_r V)`, with V the vehicle speed; it acts at the
    contact against the contact's rolling velocity u_w, through the smooth sign
    :math:`u_w/|u_w|_\varepsilon` (so it also acts in reverse, vanishes at standstill, and its
    left/right difference enters the yaw balance).
    """
    direction = rolling_speed / smooth_abs(rolling_speed, speed_scale)
    return -normal_force * (coefficient + speed_coefficient * vehicle_speed) * direction


def aerodynamic_drag(u: Value, vehicle_speed: Value, air_density: Value, frontal_area: Value,
                     drag_coefficient: Value) -> Value:
    r"""Longitudinal aerodynamic drag at the CG, N (negative = opposing forward motion).

    Notes
    -----
    Thesis (3.16): :math:`\tfrac12 \rho A C_d V^2`; applied as
    :math:`-\tfrac12 \rho A C_d V u` so that it reduces to (3.16) when driving forward
    (u ≈ V) and opposes the motion in reverse. No lateral aerodynamic force is modelled
    (the file gives only the frontal area).
    """
    return -0.5 * air_density * frontal_area * drag_coefficient * vehicle_speed * u


def heave_pitch_loads(normal_load: Value, pitch_moment: Value, positions: Sequence[Value],
                      stiffness: Sequence[Value]) -> list[Value]:
    r"""Per-wheel normal loads (side average) of a rigid body on n linear springs per side.

    Parameters
    ----------
    normal_load : float or casadi symbol
        Total load normal to the road, N (m g cos θ).
    pitch_moment : float or casadi symbol
        Required :math:`\sum_c x_c F_{z,c}` over all contacts, N m.
    positions, stiffness : sequences
        Axle positions x_i and per-wheel spring rates k_i.

    Returns
    -------
    list
        F_i, the load on each wheel of axle i before lateral transfer.

    Notes
    -----
    Loads :math:`F_i = k_i (d + x_i\gamma)` for the heave d and pitch γ of the body, which solve
    :math:`2\sum k_i (d + x_i\gamma) = N` and :math:`2\sum k_i x_i (d + x_i\gamma) = M`. With
    the CG at the centre of stiffness (:math:`\sum k_i x_i = 0`) this is the thesis's static
    distribution (3.27) plus the pitch transfer :math:`k_i x_i\gamma`, :math:`K_p = \sum k_i
    x_i^2` over all wheels (3.29–3.34); it also holds for uneven springs and an off-centre CG.
    """
    k0 = sum(stiffness)
    k1 = sum(k * x for k, x in zip(stiffness, positions))
    k2 = sum(k * x * x for k, x in zip(stiffness, positions))
    determinant = 2.0 * (k0 * k2 - k1 * k1)
    heave = (normal_load * k2 - pitch_moment * k1) / determinant
    pitch = (pitch_moment * k0 - normal_load * k1) / determinant
    return [k * (heave + x * pitch) for k, x in zip(stiffness, positions)]


def pitch_moment(mass: Value, cg_height: Value, longitudinal_acceleration: Value, drag: Value, gravity: Value,
                 grade: Value) -> Value:
    r"""Moment :math:`\sum_c x_c F_{z,c}` that the normal loads must supply, N m.

    Notes
    -----
    Pitch balance about the CG with no pitch acceleration (thesis 3.27, 3.31–3.32): the ground's
    longitudinal force :math:`m a_x + F_{aero} + m g\sin\theta` acts h_cg below the CG, so
    :math:`\sum x_c F_{z,c} = -h_{cg} (m a_x + F_{aero} + m g \sin\theta)`; drag (here the
    signed force, negative when opposing) acts at the CG height.
    """
    return -cg_height * (mass * longitudinal_acceleration - drag + mass * gravity * ca.sin(grade))


def lateral_load_transfer(mass: Value, cg_height: Value, specific_force: Value, track_width: Value,
                          stiffness: Sequence[Value]) -> list[Value]:
    r"""Load moved from the left to the right wheel of each axle by the lateral specific force, N
    (the rigid transfer of the thesis).

    Notes
    -----
    Roll balance about the x axis: :math:`F_{z,R} - F_{z,L} = 2 m a_s h_{cg}/t` in total, shared
    by the axles in proportion to their spring rates; with equal springs
    :math:`\Delta F_{lat,i} = m a_s h_{cg}/(t n)`, + on the right (thesis 3.28, where a_s is the
    lateral acceleration a_y; on a cross slope :func:`lateral_specific_force`).
    """
    total = sum(stiffness)
    return [mass * specific_force * cg_height * k / (track_width * total) for k in stiffness]


def normal_weight(mass: Value, gravity: Value, grade: Value, cross_slope: Value) -> Value:
    r"""The weight's component normal to the ground, :math:`m g\cos\theta\cos\theta_c`, N.

    Notes
    -----
    Gravity in the body frame of a vehicle on ground pitched by the grade θ and rolled by the
    cross slope θ_c (Z-Y-X order: heading, then pitch, then roll; ISO 8855):
    :math:`\mathbf g_b = g(-\sin\theta,\ -\cos\theta\sin\theta_c,\ -\cos\theta\cos\theta_c)`.
    """
    return mass * gravity * ca.cos(grade) * ca.cos(cross_slope)


def gravity_along_body(mass: Value, gravity: Value, grade: Value, cross_slope: Value) -> tuple[Value, Value]:
    r"""The weight's components along the body's x and y axes, N (see :func:`normal_weight`).

    Notes
    -----
    :math:`F_{g,x} = -m g\sin\theta` (thesis 3.1, the grade) and
    :math:`F_{g,y} = -m g\cos\theta\sin\theta_c` (the cross slope: + θ_c has the left side higher
    and pulls the vehicle to its right).
    """
    return -mass * gravity * ca.sin(grade), -mass * gravity * ca.cos(grade) * ca.sin(cross_slope)


def lateral_specific_force(lateral_acceleration: Value, gravity: Value, grade: Value, cross_slope: Value) -> Value:
    r"""The lateral force the ground must give per unit mass, :math:`a_s = a_y + g\cos\theta\sin\theta_c`, m/s².

    Notes
    -----
    The lateral balance :math:`m a_y = \sum F_y + F_{g,y}` (:func:`gravity_along_body`); a_s is what
    rolls the vehicle and moves its load across: at rest on a side slope it is the slope's share of
    gravity, in a turn on level ground the lateral acceleration.
    """
    return lateral_acceleration + gravity * ca.cos(grade) * ca.sin(cross_slope)


def saturate(value: Value, limit: Value) -> Value:
    r"""``value`` held within ±``limit`` (``limit`` ≥ 0): :math:`\min(\max(a, -L), L)`.

    Piecewise linear, exact (CasADi's ``fmin``/``fmax``; their derivative is that of the active
    piece, so Newton steps stay exact on each piece).
    """
    return ca.fmin(ca.fmax(value, -limit), limit)


def roll_stiffness(spring_rate: Value, anti_roll_stiffness: Value, track_width: Value) -> Value:
    r"""An axle's roll stiffness, N m/rad: :math:`K_{\varphi,i} = \tfrac12 k_i t^2 + K_{arb,i}`.

    Notes
    -----
    Two springs of rate k_i at ±t/2 (Gillespie, *Fundamentals of Vehicle Dynamics*, ch. 7, on roll
    stiffness; Milliken & Milliken, *Race Car Vehicle Dynamics*, ch. 16) and the anti-roll bar in parallel.
    The same form gives the roll damping from the wheels' dampers, :math:`\tfrac12 c_i t^2`.
    """
    return 0.5 * spring_rate * track_width * track_width + anti_roll_stiffness


def axle_load_transfer(suspension_moment: Value, transfer_arm: Value, specific_force: Value, track_width: Value,
                       wheel_load: Value) -> tuple[Value, Value]:
    r"""The load an axle's lateral transfer moves from its left to its right wheel, N, as carried
    (held at the wheel's load when the inner wheel lifts) and as demanded.

    Parameters
    ----------
    suspension_moment : Value
        The moment of the axle's suspension on the sprung mass in roll, K_φ,i φ + C_φ,i φ̇, N m.
    transfer_arm : Value
        G_i = m_s,i h_rc,i + m_u,i h_u: the axle's share of the sprung mass at its roll centre and
        its unsprung mass at the wheel centres, kg m.
    specific_force : Value
        a_s, the lateral specific force, m/s² (:func:`lateral_specific_force`).
    track_width, wheel_load : Value
        t, m, and W_i, the load on each of the axle's wheels before the transfer, N.

    Returns
    -------
    held, demanded
        ΔF_i within ±max(W_i, 0), and (M_i + G_i a_s)/t.

    Notes
    -----
    The axle's roll moment t ΔF_i = M_i + G_i a_s (Gillespie ch. 7: the elastic transfer of the
    roll stiffness, the geometric transfer through the roll centre and the unsprung masses'):
    F_z,L = W_i − ΔF_i, F_z,R = W_i + ΔF_i. An axle whose inner wheel has lifted carries no more
    than its load across: |ΔF_i| ≤ W_i, the inner wheel at zero load (and no force).
    """
    demanded = (suspension_moment + transfer_arm * specific_force) / track_width
    return saturate(demanded, ca.fmax(wheel_load, 0.0)), demanded


def steady_roll_angle(specific_force: Value, capacities: Sequence[Value], stiffnesses: Sequence[Value],
                      arms: Sequence[Value], rolling_moment: Value, toppling_moment: Value, steps: int) -> Value:
    r"""The sprung mass's steady roll angle, rad, with every axle's transfer held at its capacity.

    Parameters
    ----------
    specific_force : Value
        a_s, m/s².
    capacities : list
        W_i t, the most roll moment each axle carries, N m (its wheel load times the track width).
    stiffnesses, arms : list
        K_φ,i, N m/rad, and G_i, kg m.
    rolling_moment, toppling_moment : Value
        m_s h' (kg m: the sprung mass's roll moment per unit a_s) and m_s g_n h' (N m/rad: its
        gravity moment per unit roll angle), h' the height of its centre of gravity over the roll
        axis and g_n the normal gravity g cos θ cos θ_c.
    steps : int
        Newton steps (the axle count plus one solve the piecewise-linear balance exactly).

    Notes
    -----
    Solves :math:`\psi(\varphi) = \sum_i [\mathrm{sat}(K_i\varphi + G_i a_s, W_i t) - G_i a_s] -
    m_s g_n h'\varphi = m_s h' a_s` (the sprung mass's roll balance; with no axle held it is the
    single roll axis's :math:`\varphi = m_s h' a_s/(K_\varphi - m_s g_n h')`, Gillespie ch. 7).
    ψ is piecewise linear and concave on the side of the turn, so Newton steps from φ = 0 increase
    monotonically and land on the root's piece after at most one step per axle; beyond the
    rollover threshold the balance has no root and the angle is held at ±0.5 rad (the
    ``rollover`` margin refuses the state).
    """
    angle = 0.0 * specific_force
    for _ in range(steps):
        total, slope = -toppling_moment * angle - rolling_moment * specific_force, -toppling_moment
        for capacity, stiffness, arm in zip(capacities, stiffnesses, arms):
            demand = stiffness * angle + arm * specific_force
            total = total + saturate(demand, capacity) - arm * specific_force
            slope = slope + stiffness * (ca.fabs(demand) < capacity)
        slope = ca.fmax(slope, 1e-9 * sum(stiffnesses))
        angle = saturate(angle - total / slope, 0.5)
    return angle


def rollover_threshold(capacities: Sequence[Value], stiffnesses: Sequence[Value], arms: Sequence[Value],
                       rolling_moment: Value, toppling_moment: Value, mass_height: Value) -> Value:
    r"""The lateral specific force at which the vehicle rolls over, m/s² (≥ 0; the same to either side).

    Parameters
    ----------
    capacities, stiffnesses, arms, rolling_moment, toppling_moment
        As in :func:`steady_roll_angle`.
    mass_height : Value
        m h, the vehicle's mass times its centre of gravity's height, kg m.

    Notes
    -----
    Every axle's inner wheel lifted: :math:`\sum_i W_i t = m h a_s + m_s g_n h'\varphi` (the whole
    vehicle's roll balance), with the roll angle where the last axle j lifted,
    :math:`K_j\varphi = W_j t - G_j a_s`. For each candidate j,

    .. math::
        a_s^{(j)} = \frac{\sum_i W_i t - m_s g_n h' W_j t/K_j}{m h - m_s g_n h' G_j/K_j},

    and the threshold is the least of them (along the balance a_s falls as φ grows, and the last
    axle lifts at the largest φ). Rigid suspensions give the static stability factor,
    a_s = g_n t/(2h) (UMTRI's static rollover threshold; Gillespie ch. 9).
    """
    total = sum(capacities)
    candidates = [(total - toppling_moment * capacity / stiffness) / (mass_height - toppling_moment * arm / stiffness)
                  for capacity, stiffness, arm in zip(capacities, stiffnesses, arms)]
    threshold = candidates[0]
    for candidate in candidates[1:]:
        threshold = ca.fmin(threshold, candidate)
    return ca.fmax(threshold, 0.0)


def body_slopes(grade: Value, cross_slope: Value, heading: Value) -> tuple[Value, Value]:
    r"""The grade and the cross slope in the body frame of a vehicle at ``heading`` on a plane slope.

    Parameters
    ----------
    grade, cross_slope : float or casadi symbol
        θ and θ_c at the heading ψ = 0 (the vehicle file's ``environment.grade`` and
        ``cross_slope``), rad.
    heading : float or casadi symbol
        ψ, rad.

    Returns
    -------
    grade, cross_slope
        θ_b, θ_c,b at ψ, rad (the pitch and the roll of the ground under the body, Z-Y-X).

    Notes
    -----
    The ground is a plane: at ψ = 0 its height rises by p₀ = tan θ per metre ahead and by
    q₀ = tan θ_c/cos θ per metre to the left (so that the roll of the ground under the body there is
    θ_c). At ψ, p = p₀ cos ψ + q₀ sin ψ and q = −p₀ sin ψ + q₀ cos ψ, and gravity in the body frame is
    g(−p/√(1+p²), −q/(N√(1+p²)), −1/N) with N = √(1+p²+q²): θ_b = atan p and θ_c,b = atan2(q, √(1+p²))
    (:func:`normal_weight`, :func:`gravity_along_body`). Turning on a side slope the vehicle faces
    uphill and downhill in turn.
    """
    ahead = ca.tan(grade)
    left = ca.tan(cross_slope) / ca.cos(grade)
    c, s = ca.cos(heading), ca.sin(heading)
    p = ahead * c + left * s
    q = -ahead * s + left * c
    return ca.atan(p), ca.atan2(q, ca.sqrt(1.0 + p * p))


def camber_slip(inclination: Value, camber_stiffness: Value, lateral_stiffness: Value) -> Value:
    r"""The lateral slip that gives a leaning tyre's camber thrust through its force law.

    Parameters
    ----------
    inclination : Value
        γ, the wheel's inclination to the ground, rad (+ leaning to the right).
    camber_stiffness : Value
        C_γ, camber thrust per unit load and inclination, 1/rad.
    lateral_stiffness : Value
        k_y, the law's small-slip lateral force per unit load and slip (``ForceLaw.stiffness``).

    Notes
    -----
    At small slip the law gives F_y = −k_y F_z s_y; with the camber thrust −C_γ F_z γ (a wheel
    leaning to the right pushes to the right) the total is −k_y F_z (s_y + C_γ γ/k_y), so the law
    is evaluated at s_y + C_γ γ/k_y (and α likewise): exactly the linear law's sum, and for the
    saturating laws a thrust that the friction limit bounds with the rest of the force (the
    equivalent-slip form of camber in the brush model; Pacejka, *Tyre and Vehicle Dynamics*, ch. 3).
    """
    return camber_stiffness * inclination / lateral_stiffness


def share_relaxation_length(x_low: Value, x_high: Value, x_entry: Value) -> Value:
    """The relaxation length of a road wheel's share [x_low, x_high] of a track's ground contact
    whose elements touch down at x_entry, m: half their mean distance from the entry, |x_e − x̄|/2.

    Notes
    -----
    Each element of the share has carried its shear since it touched down, a distance ξ behind the
    entry: its shear follows a change of the sliding as the change's moving average over the last
    ξ of travel, a first-order lag over ξ/2 at low frequency (see
    :func:`handling.model.terramechanics.shear_relaxation_lengths`, which weights the elements by
    the soil's stiffness). A law at a point (the thesis's flexible pad at each road wheel) gives
    every element of the share the same weight: σ = ¼ (|x_e − x_low| + |x_e − x_high|) —
    0.14 m under the first of four road wheels on a 4.5 m contact, 1.97 m under the last.
    """
    return 0.5 * ca.fabs(x_entry - 0.5 * (x_low + x_high))
