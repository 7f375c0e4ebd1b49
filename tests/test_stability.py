"""Linearisation and stability analysis: closed forms, thesis statements, derivatives, CLI, report.

Every reference value is computed here independently of the library (closed forms written out,
finite differences of the model or of re-solved trims); nothing is a stored result.
"""

import dataclasses
import json
import math

import numpy as np
import pytest

from handling import ModelOptions, VehicleModel, load_vehicle
from handling.model import LINEAR_QUANTITIES, physics
from handling.cli import main
from handling.model.linearise import Mode, linearise
from handling.stability import (NEUTRAL, NEUTRAL_TOLERANCE, OVERSTEER, UNDERSTEER, LinearCriteria,
                                StabilityAnalyser, analyser, bayar_factor, bayar_five_axle, bayar_four_axle,
                                bayar_three_axle, classify, ni_hu_li)
from handling.trim import Trimmer
from thesis_vehicles import thesis

from conftest import SHIPPED

TWO_AXLE = """
name = "TWO"
steering = "{steering}"
contact = "{contact}"
[hull]
mass = {mass}
yaw_inertia = {inertia}
cg_height = 1.0
track_width = {track}
frontal_area = 5.0
drag_coefficient = 0.0
[axles]
positions = [{a}, {minus_b}]
suspension_stiffness = 3.0e5
{steer_lines}
rolling_radius = 0.5
[ground]
law = "flexible_pad"
friction = {mu}
peak = {peak}
shape = [{shape_front}, {shape_rear}]
rolling_resistance = 0.0
rolling_resistance_speed = 0.0
[environment]
grade = 0.0
air_density = 1.225
gravity = {g}
"""

# a two-axle vehicle with a softer front shape exponent: an understeerer (S < 0)
PAR = dict(mass=20000.0, inertia=60000.0, track=2.0, a=1.6, b=2.2, mu=0.8, peak=0.94, shape_front=9.0,
           shape_rear=12.0, g=9.81)


def two_axle_file(tmp_path, steering="ackermann"):
    steer_lines = "steered = [1]\nackermann = 1.0" if steering == "ackermann" else ""
    text = TWO_AXLE.format(steering=steering, contact="tyre", minus_b=-PAR["b"], steer_lines=steer_lines, **PAR)
    path = tmp_path / f"two_{steering}.toml"
    path.write_text(text)
    return path


def two_axle_closed_forms():
    """The linear bicycle-model quantities written out by hand (docs/design.md §6, thesis 2.1)."""
    m, a, b, g = PAR["mass"], PAR["a"], PAR["b"], PAR["g"]
    l = a + b
    # static loads per wheel from the moment balance about the CG
    front_wheel, rear_wheel = m * g * b / (2 * l), m * g * a / (2 * l)
    c_front = 2 * PAR["peak"] * PAR["shape_front"] * PAR["mu"] * front_wheel
    c_rear = 2 * PAR["peak"] * PAR["shape_rear"] * PAR["mu"] * rear_wheel
    # longitudinal small-slip stiffness of one side (one front and one rear wheel)
    c_side = PAR["peak"] * PAR["mu"] * (PAR["shape_front"] * front_wheel + PAR["shape_rear"] * rear_wheel)
    t = PAR["track"]
    C, S, Q = c_front + c_rear, a * c_front - b * c_rear, a * a * c_front + b * b * c_rear
    q_eff = Q + c_side * t * t / 2
    return dict(m=m, I=PAR["inertia"], a=a, b=b, l=l, t=t, Cf=c_front, Cr=c_rear, Cx=c_side, C=C, S=S, Q=Q,
                Q_eff=q_eff,
                K_published=(m / l ** 2) * (b / c_front - a / c_rear),       # thesis (2.1)
                K=-m * S / (C * q_eff - S * S),
                K_skid=-m * S / (C * Q - S * S + C * c_side * t * t / 2),
                L_eq=(C * q_eff - S * S) / (C * a * c_front - S * c_front),
                L_eq_skid=(C * q_eff - S * S) / (C * c_side * t / 2))


# =============================================================================== two-axle closed forms
def test_two_axle_ackermann_closed_forms_from_the_jacobians(tmp_path):
    """A, B, the characteristic polynomial, r/δ, K and L_eq of the linear bicycle model.

    No rolling resistance and no drag, so straight driving at wheel speed = V has exactly zero
    slip and the model is exactly linear about it. The locked drive's longitudinal slips add the
    yaw damping C_x t²/2 (docs/design.md §6): the Jacobians match the closed forms with Q_eff, and the
    published (2.1) K — which leaves it out — is shown to miss the yaw-rate gain.
    """
    ref = two_axle_closed_forms()
    options = ModelOptions(speed_scale=1e-6)
    path = two_axle_file(tmp_path)
    model = VehicleModel(path, options)
    an = StabilityAnalyser(path, model_options=options)
    m, inertia = ref["m"], ref["I"]
    for speed in (5.0, 10.0, 20.0):
        x, u = np.array([speed, 0.0, 0.0]), np.array([0.0, speed])
        lin = linearise(model, x, u)
        assert np.max(np.abs(lin.xdot)) < 1e-9                  # an equilibrium
        A, B = lin.A, lin.B
        # u decouples from (v, r) in straight driving
        assert abs(A[0, 1]) < 1e-9 and abs(A[0, 2]) < 1e-9 and abs(A[1, 0]) < 1e-9 and abs(A[2, 0]) < 1e-9
        assert A[0, 0] == pytest.approx(-ref["C"] / (m * speed), rel=1e-6)  # ΣC_x over all wheels = C here
        assert A[1, 1] == pytest.approx(-ref["C"] / (m * speed), rel=1e-6)
        assert A[1, 2] == pytest.approx(-ref["S"] / (m * speed) - speed, rel=1e-6)
        assert A[2, 1] == pytest.approx(-ref["S"] / (inertia * speed), rel=1e-6)
        assert A[2, 2] == pytest.approx(-ref["Q_eff"] / (inertia * speed), rel=1e-6)
        assert B[1, 0] == pytest.approx(ref["Cf"] / m, rel=1e-6)
        assert B[2, 0] == pytest.approx(ref["a"] * ref["Cf"] / inertia, rel=1e-6)
        # characteristic polynomial: (λ + C/(mV)) (λ² + (C/(mV) + Q_eff/(I V)) λ + (CQ_eff − S²)/(m I V²) − S/I)
        quadratic = np.array([1.0, ref["C"] / (m * speed) + ref["Q_eff"] / (inertia * speed),
                              (ref["C"] * ref["Q_eff"] - ref["S"] ** 2) / (m * inertia * speed ** 2) - ref["S"] / inertia])
        expected = np.polymul([1.0, ref["C"] / (m * speed)], quadratic)
        assert np.allclose(lin.characteristic_polynomial(), expected, rtol=1e-6)
        assert lin.stable
        # yaw-rate gain (V/L_eq)/(1 + K V²) from -A⁻¹B
        gain = lin.steady_state_gain("r", "steer_angle")
        assert gain == pytest.approx(speed / ref["L_eq"] / (1 + ref["K"] * speed ** 2), rel=1e-9)
        published = speed / ref["l"] / (1 + ref["K_published"] * speed ** 2)
        assert abs(gain / published - 1) > 1e-2           # the published form misses the drive's yaw damping
        # the library's numeric stiffnesses and formulas at the same point
        res = an.at_point(x, u)
        # the force law's slip smoothing η = 1e-8 leaves a relative error E η/2 ≈ 6e-8 at zero slip
        assert np.allclose(res.axle_cornering_stiffness, [ref["Cf"], ref["Cr"]], rtol=1e-7)
        assert res.linear.longitudinal_stiffness == pytest.approx(ref["Cx"], rel=1e-7)
        assert res.linear.S == pytest.approx(ref["S"], rel=1e-6)
        assert res.linear.stability_factor == pytest.approx(ref["K"], rel=1e-9)
        assert res.linear.stability_factor_published == pytest.approx(ref["K_published"], rel=1e-13)
        assert res.linear.equivalent_wheelbase == pytest.approx(ref["L_eq"], rel=1e-9)
        assert res.linear.equivalent_wheelbase_published == pytest.approx(ref["l"], rel=1e-13)
        assert res.linear.yaw_rate_gain(speed) == pytest.approx(gain, rel=1e-13)
        assert res.linear.classification == UNDERSTEER and ref["S"] < 0
        assert res.linear.speed_kind == "characteristic"
        assert res.linear.speed == pytest.approx(1 / math.sqrt(ref["K"]), rel=1e-9)
        # the non-linear trim tends to the linear gain as the steering input shrinks (error O(δ))
        errors = []
        for delta in (1e-2, 1e-3):
            trim = an.trimmer.solve(steering_input=delta, mean_speed_input=speed)
            errors.append(abs(trim.state["r"] / delta / gain - 1))
        assert errors[1] < 2e-3 and errors[1] < 0.2 * errors[0]


def test_two_axle_skid_steer_closed_forms_from_the_jacobians(tmp_path):
    """K_skid = −mS/(CQ − S² + C C_x t²/2) and r/σ = (V/L_eq)/(1 + K_skid V²), L_eq =
    (C Q_eff − S²)/(C C_x t/2), from the Jacobians of a two-axle skid-steered vehicle."""
    ref = two_axle_closed_forms()
    options = ModelOptions(speed_scale=1e-6)
    path = two_axle_file(tmp_path, "skid")
    model = VehicleModel(path, options)
    an = StabilityAnalyser(path, model_options=options)
    for speed in (4.0, 12.0):
        x, u = np.array([speed, 0.0, 0.0]), np.array([speed, speed])
        lin = linearise(model, x, u)
        assert np.max(np.abs(lin.xdot)) < 1e-9
        # σ = (V_R − V_L)/V̄ at constant mean speed: δV_L = −V δσ/2, δV_R = +V δσ/2
        gain = (-lin.steady_state_gain("r", "wheel_speed_left") + lin.steady_state_gain("r", "wheel_speed_right")) \
            * speed / 2
        assert gain == pytest.approx(speed / ref["L_eq_skid"] / (1 + ref["K_skid"] * speed ** 2), rel=3e-9)
        res = an.at_point(x, u)
        assert res.linear.stability_factor == pytest.approx(ref["K_skid"], rel=1e-9)
        assert res.linear.equivalent_wheelbase == pytest.approx(ref["L_eq_skid"], rel=3e-9)
        assert res.linear.stability_factor_published is None
        assert res.linear.yaw_rate_gain(speed) == pytest.approx(gain, rel=1e-13)


# =============================================================================== thesis §3.5
def _static_variant(name):
    """A shipped vehicle without rolling resistance and drag: straight driving has zero slip."""
    v = load_vehicle(name)
    return dataclasses.replace(
        v, hull=dataclasses.replace(v.hull, drag_coefficient=0.0),
        ground=dataclasses.replace(v.ground, rolling_resistance=0.0, rolling_resistance_speed=0.0))


@pytest.mark.parametrize("name", SHIPPED)
def test_shipped_vehicles_are_neutral_in_the_linear_criteria_at_static_conditions(name):
    """Thesis §3.5: equal shape exponents make C_i ∝ F_z,i, and the static moment balance S = 0."""
    # the shipped vehicle, straight at 1 m/s (static loads up to the 4 N of drag)
    res = analyser(name).at_trim(radius=math.inf, speed=1.0, sensitivities=False)
    assert res.success
    assert res.linear.classification == NEUTRAL
    assert abs(res.linear.static_margin) < 1e-4
    ratio = np.array([c.cornering / c.normal_force for c in res.contacts])
    assert np.ptp(ratio) / ratio.mean() < 1e-12
    # without resistances: exactly zero slip; S vanishes to rounding, C = peak·E·μ·F_z per contact
    vehicle = _static_variant(name)
    exact = StabilityAnalyser(vehicle, model_options=ModelOptions(speed_scale=1e-6))
    speed = 5.0
    u_in = [0.0, speed] if vehicle.steering == "ackermann" else [speed, speed]
    point = exact.at_point([speed, 0.0, 0.0], u_in)
    assert np.max(np.abs(point.linearisation.xdot)) < 1e-9
    assert abs(point.linear.static_margin) < 1e-12
    assert classify(point.linear.static_margin, 0.0) in (NEUTRAL, UNDERSTEER, OVERSTEER)
    g = vehicle.environment
    weight = vehicle.hull.mass * g.gravity
    for contact in point.contacts:
        axle = int(contact.name[:-1])
        small_slip = vehicle.ground.peak[axle - 1] * vehicle.ground.shape[axle - 1] * vehicle.ground.friction
        # exact up to the force law's slip smoothing η = 1e-8 (relative E η/2 ≈ 6e-8)
        assert contact.cornering == pytest.approx(small_slip * contact.normal_force, rel=1e-7)
        assert contact.longitudinal == pytest.approx(small_slip * contact.normal_force, rel=1e-7)
        assert contact.normal_force == pytest.approx(weight / (2 * vehicle.axle_count), rel=1e-12)


def test_numeric_cornering_stiffness_tends_to_peak_E_mu_Fz_at_small_slip():
    """At a real trim (rolling resistance, a gentle turn) C/(peak E μ F_z) − 1 is bounded by the
    first-order slip terms E·s + |s_x| + α² of the force law and the slip geometry."""
    for name in ("aswv", "8rwtv"):
        vehicle = load_vehicle(name)
        res = analyser(name).at_trim(radius=1000.0, speed=2.0, sensitivities=False)
        for c in res.contacts:
            axle = int(c.name[:-1])
            shape = vehicle.ground.shape[axle - 1]
            small = vehicle.ground.peak[axle - 1] * shape * vehicle.ground.friction * c.normal_force
            slip = math.hypot(c.slip, c.lateral_slip)
            deviation = abs(c.cornering / small - 1)
            assert deviation <= 1.2 * (shape * slip + abs(c.slip)) + c.slip_angle ** 2
            assert deviation > 0  # genuinely off the small-slip value: there is slip


def test_aswv_with_shape_exponents_12_10_7_9_4_oversteers_at_low_speed():
    """Thesis Fig. 50: E = 12 on axle 1 and 9.4 on axle 3 makes the ASWV oversteer at low speed.

    Linear: S = μ peak (x_1 E_1 F_z1 + x_3 E_3 F_z3)·2 > 0 at static loads. Non-linear: on a
    near-straight constant radius at low speed the trims also oversteer, and agree.
    """
    base = load_vehicle("aswv")
    vehicle = dataclasses.replace(base, ground=dataclasses.replace(base.ground, shape=(12.0, 10.7, 9.4)))
    an = StabilityAnalyser(vehicle)
    static = an.at_trim(radius=math.inf, speed=1.0, sensitivities=False)
    loads = np.array([static.contacts[2 * i].normal_force + static.contacts[2 * i + 1].normal_force
                      for i in range(3)])
    x = np.array(vehicle.axles.positions)
    expected = vehicle.ground.friction * 0.94 * np.sum(x * np.array(vehicle.ground.shape) * loads)
    assert static.linear.S == pytest.approx(expected, rel=0.05)  # small drive slip
    assert static.linear.S > 0 and static.linear.classification == OVERSTEER
    assert static.linear.stability_factor < 0 and static.linear.speed_kind == "critical"
    sweep = an.constant_radius(1000.0, [1.0, 2.0, 3.0])
    assert len(sweep.points) == 3
    for point in sweep.points:
        assert point.classification_trim == OVERSTEER
        assert point.classification_linear == OVERSTEER
    # and the shipped ASWV at the same trims is not oversteer
    assert all(p.classification_trim != OVERSTEER for p in analyser("aswv").constant_radius(1000.0, [1.0, 2.0]).points)


@pytest.mark.parametrize("name", SHIPPED)
def test_trim_stability_factor_equals_the_linear_one_on_a_near_straight_path(name):
    """On R = 1000 m at low a_y the stability factor measured from trims, (dδ/da_y)/(R δ_0),
    equals −mS/(C Q_eff − S²) from the numeric stiffnesses (to O(1/R)): on the static-margin scale
    within 3e-4. With Q instead of Q_eff (the published form) the ASWV would be off by ~77 %."""
    sweep = analyser(name).constant_radius(1000.0, [2.0, 4.0])
    assert len(sweep.points) == 2
    for point in sweep.points:
        assert abs(point.static_margin_trim - point.static_margin_linear) < 3e-4
        assert point.agree


@pytest.mark.parametrize("name", ["aswv", "aswv_open", "sswv", "8rwtv"])
def test_criteria_at_many_steady_states_are_those_of_each_point(name):
    """The mapped linear criteria (sweeps) equal :meth:`at_point` point by point: C, S, Q, P, Rk,
    Q_eff, static margin, K, L_eq and the class — Ackermann with its steer ratios, an open
    differential (no imposed side speeds), skid steering; failed points give nan and "undefined"."""
    vehicle = load_vehicle(name.split("_")[0])
    if name.endswith("open"):
        vehicle = dataclasses.replace(vehicle, driveline="open")
    an = StabilityAnalyser(vehicle)
    batch = an.trimmer.grid(radius=[-40.0, 15.0, 100.0, math.inf], speed=[2.0, 6.0, 11.0, 30.0])
    assert 0 < batch.success.sum() < len(batch)  # some points have no steady state (30 m/s at 15 m)
    criteria = an.criteria(batch.state, batch.inputs)
    for k in range(len(batch)):
        if not batch.success[k]:
            assert np.isnan(criteria["S"][k]) and criteria["classification"][k] == "undefined"
            continue
        linear = an.at_point(batch.state[k], batch.inputs[k]).linear
        assert criteria["classification"][k] == linear.classification
        for quantity in LINEAR_QUANTITIES:
            expected = getattr(linear, quantity)
            if expected is None:  # the published forms exist for Ackermann steering only
                assert np.isnan(criteria[quantity][k])
            else:  # one graph against the other: the same operations (measured: identical)
                assert criteria[quantity][k] == pytest.approx(expected, rel=1e-12, abs=1e-300)


@pytest.mark.parametrize("name", ["aswv", "10rwtv"])
def test_right_turn_is_the_exact_mirror_of_the_left_turn(name):
    """docs/design.md §1: stiffnesses, S, K, modes and sensitivities are the same for R = ±100 m."""
    left = analyser(name).at_trim(radius=100.0, speed=7.0)
    right = analyser(name).at_trim(radius=-100.0, speed=7.0)
    assert right.trim.steering_input == pytest.approx(-left.trim.steering_input, rel=1e-9)
    assert np.allclose(right.axle_cornering_stiffness, left.axle_cornering_stiffness, rtol=1e-12, atol=0.0)
    assert right.linear.S == pytest.approx(left.linear.S, rel=1e-12)
    assert right.linear.stability_factor == pytest.approx(left.linear.stability_factor, rel=1e-12)
    assert right.classification == left.classification
    assert right.side_longitudinal_stiffness["left"] == pytest.approx(left.side_longitudinal_stiffness["right"],
                                                                      rel=1e-9)
    assert np.allclose(np.sort_complex(right.linearisation.eigenvalues), np.sort_complex(left.linearisation.eigenvalues),
                       rtol=1e-12, atol=1e-12)
    assert right.sensitivities["mass"].steering == pytest.approx(-left.sensitivities["mass"].steering, rel=1e-11)


# =============================================================================== derivatives
def _fd(function, point, step):
    point = np.asarray(point, dtype=float)
    columns = []
    for k in range(point.size):
        h = step * max(1.0, abs(point[k]))
        up, down = point.copy(), point.copy()
        up[k] += h
        down[k] -= h
        columns.append((np.asarray(function(up), float).ravel() - np.asarray(function(down), float).ravel()) / (2 * h))
    return np.array(columns).T


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_jacobians_agree_with_finite_differences(models, name):
    model = models[name]
    trim = Trimmer(thesis(name), model=model).solve(radius=100.0, speed=7.0)
    lin = linearise(model, trim.x, trim.u)
    x0, u0 = trim.x, trim.u

    def f_of_state(s):
        return np.array(model.f(np.r_[s, x0[3:]], u0, model.p)).ravel()[:3]

    def f_of_input(q):
        return np.array(model.f(x0, q, model.p)).ravel()[:3]

    def y_of_state(s):
        return np.array(model.outputs(np.r_[s, x0[3:]], u0, model.p)).ravel()

    def y_of_input(q):
        return np.array(model.outputs(x0, q, model.p)).ravel()

    # central differences (h = 1e-6) are the looser side: tolerances about 20x their measured error
    for exact, numeric in ((lin.A, _fd(f_of_state, x0[:3], 1e-6)), (lin.B, _fd(f_of_input, u0, 1e-6))):
        assert np.allclose(exact, numeric, rtol=2e-8, atol=2e-10 * np.max(np.abs(exact)))
    rows = [model.output_index(n) for n in model.output_names if n.split("_")[0] in ("Fz", "Fy", "Fx", "alpha")]
    rows += [model.output_index(n) for n in ("lateral_acceleration", "sideslip", "curvature", "turning_moment")]
    for exact, numeric in ((lin.C, _fd(y_of_state, x0[:3], 1e-6)), (lin.D, _fd(y_of_input, u0, 1e-6))):
        assert np.allclose(exact[rows], numeric[rows], rtol=3e-8, atol=3e-10 * np.max(np.abs(exact[rows])))
    # modes: the eigenvalues of A, with ζ ω_n = −Re λ and ω_n = |λ|
    assert np.allclose(np.sort_complex(lin.eigenvalues), np.sort_complex(np.linalg.eigvals(numeric_A := _fd(
        f_of_state, x0[:3], 1e-6))), rtol=2e-9, atol=2e-11)
    assert numeric_A.shape == (3, 3)
    for mode in lin.modes:
        assert mode.damping_ratio * mode.natural_frequency == pytest.approx(-mode.eigenvalue.real, rel=1e-12)
        assert mode.time_constant == pytest.approx(-1 / mode.eigenvalue.real, rel=1e-12)
    assert lin.stable == all(l.real < 0 for l in np.linalg.eigvals(lin.A))
    assert Mode.of(0.5 + 0j).damping_ratio == -1.0 and Mode.of(0.5 + 0j).time_constant < 0


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_contact_stiffnesses_agree_with_finite_differences_of_the_force_law(models, name):
    """C = −∂F_y/∂α (s_x, F_z held), C_s = ∂F_x/∂s_x (s_y, F_z held), and C_eff with the loads
    following a sideslip perturbation, each against central differences."""
    model = models[name]
    vehicle = model.vehicle
    an = analyser(vehicle)
    trim = an.trimmer.solve(radius=60.0, speed=8.0)
    res = an.at_point(trim.x, trim.u)
    out = trim.outputs
    eps = model.options.speed_scale
    h = 1e-6
    for c in res.contacts:
        axle = int(c.name[:-1])
        law = (vehicle.ground.friction, vehicle.ground.peak[axle - 1], vehicle.ground.shape[axle - 1])
        s_x, s_y, load, v_p = (out[f"{k}_{c.name}"] for k in ("sx", "sy", "Fz", "Vp"))
        v_abs = math.sqrt(v_p ** 2 + eps ** 2)
        u_w = v_p - s_x * v_abs
        u_abs = math.sqrt(u_w ** 2 + eps ** 2)
        alpha = math.atan2(s_y * v_abs, u_abs)

        def lateral(angle):
            # at fixed s_x (fixed u_w and V_p) a slip angle α means v_w = |u_w| tan α
            return float(physics.flexible_pad_force(s_x, u_abs * math.tan(angle) / v_abs, load, *law, 1e-8)[1])

        def longitudinal(slip):
            return float(physics.flexible_pad_force(slip, s_y, load, *law, 1e-8)[0])

        assert c.cornering == pytest.approx(-(lateral(alpha + h) - lateral(alpha - h)) / (2 * h), rel=1e-9)
        assert c.longitudinal == pytest.approx((longitudinal(s_x + h) - longitudinal(s_x - h)) / (2 * h), rel=5e-10)

        def force_and_angle(v):
            y = model.output_dict(model.outputs(np.r_[trim.x[0], v, trim.x[2:]], trim.u, model.p))
            return np.array([y[f"Fy_{c.name}"], y[f"alpha_{c.name}"]])

        d = (force_and_angle(trim.x[1] + 1e-6) - force_and_angle(trim.x[1] - 1e-6)) / 2e-6
        assert c.cornering_effective == pytest.approx(-d[0] / d[1], rel=3e-9)
    # per axle and per side are the sums of the contacts
    assert np.allclose(res.axle_cornering_stiffness, [res.contacts[2 * i].cornering + res.contacts[2 * i + 1].cornering
                                                      for i in range(vehicle.axle_count)], rtol=1e-14, atol=0.0)
    assert res.side_longitudinal_stiffness["left"] == pytest.approx(sum(c.longitudinal for c in res.contacts[0::2]))
    assert res.linear.S == pytest.approx(bayar_factor(vehicle.axles.positions, res.axle_cornering_stiffness))


def _perturbed(vehicle, name, value):
    """A copy of the vehicle with one parameter (model parameter name) changed."""
    if name in ("mass", "cg_height", "track_width", "yaw_inertia"):
        return dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, **{name: value}))
    if name == "friction":
        return dataclasses.replace(vehicle, ground=dataclasses.replace(vehicle.ground, friction=value))
    if name == "rolling_radius":
        return dataclasses.replace(vehicle, axles=dataclasses.replace(vehicle.axles, rolling_radius=value))
    if name == "roll_inertia":
        return dataclasses.replace(vehicle, suspension=dataclasses.replace(vehicle.suspension, roll_inertia=value))
    kind, axle = name.rsplit("_", 1)
    if kind in ("unsprung_mass", "roll_centre_height", "anti_roll_stiffness"):
        values = list(getattr(vehicle.suspension, kind))
        values[int(axle) - 1] = value
        return dataclasses.replace(vehicle, suspension=dataclasses.replace(vehicle.suspension, **{kind: tuple(values)}))
    values = list(getattr(vehicle.ground, kind))
    values[int(axle) - 1] = value
    return dataclasses.replace(vehicle, ground=dataclasses.replace(vehicle.ground, **{kind: tuple(values)}))


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_sensitivities_agree_with_finite_differences_of_re_solved_trims(name):
    vehicle = load_vehicle(name)
    spec = dict(radius=100.0, speed=7.0)
    base = analyser(name)
    res = base.at_trim(**spec)
    sens = res.sensitivities
    assert sens.steering_input == pytest.approx(res.trim.steering_input, rel=1e-12)
    assert sens.bayar == pytest.approx(res.linear.S, rel=1e-12)
    # the roll model's parameters too (its unsprung masses and roll centres move the loads, the
    # wheel centres at the rolling radius; the roll inertia only the transients)
    rolling = ("rolling_radius", "unsprung_mass_1", "roll_inertia") + (
        ("roll_centre_height_2", "anti_roll_stiffness_1") if vehicle.contact == "tyre" else ())
    for parameter in ("mass", "cg_height", "track_width", "friction", "shape_1", "peak_3") + rolling:
        row = sens[parameter]
        h = 1e-5 * row.value
        values = []
        for sign in (1, -1):
            other = StabilityAnalyser(_perturbed(vehicle, parameter, row.value + sign * h), model=base.model)
            trimmed = other.at_trim(sensitivities=False, **spec)
            values.append((trimmed.trim.steering_input, trimmed.linear.S))
        # central differences of trims: tolerances about 20x their measured error (truncation h^2)
        d_steer = (values[0][0] - values[1][0]) / (2 * h)
        d_bayar = (values[0][1] - values[1][1]) / (2 * h)
        assert row.steering == pytest.approx(d_steer, rel=2e-7, abs=1e-9 * abs(sens.steering_input) / row.value)
        assert row.bayar == pytest.approx(d_bayar, rel=2e-7, abs=1e-9 * sens.normaliser / row.value)
        assert row.steering_elasticity == pytest.approx(d_steer * row.value / sens.steering_input, rel=2e-7,
                                                        abs=1e-9)
    top = sens.top(5, "steering")
    assert len(top) == 5 and abs(top[0].steering_elasticity) >= abs(top[-1].steering_elasticity)
    assert sens["roll_inertia"].steering == 0.0       # the roll inertia only acts in transients
    rigid = StabilityAnalyser(thesis(name)).at_trim(**spec).sensitivities
    assert rigid["rolling_radius"].steering == 0.0    # with the thesis's load transfer the radius only scales torques


def test_understeer_gradient_is_the_derivative_of_re_solved_trims(tmp_path):
    """d(steering)/da_y along constant radius against central differences of trims: the total
    derivative on a shipped vehicle, and the one with the speed-dependent rolling resistance held
    on a drag-free vehicle whose resistance is frozen at its value by f_r' = f_r + k_r V_0, k_r' = 0."""
    radius, speed, h = 100.0, 7.0, 1e-3
    for name in ("aswv", "8rwtv"):
        vehicle = load_vehicle(name)
        an = analyser(name)
        point = an.constant_radius(radius, [speed]).points[0]
        a, b = (an.trimmer.solve(radius=radius, speed=speed + s * h) for s in (1, -1))
        fd = (a.steering_input - b.steering_input) / (a.lateral_acceleration - b.lateral_acceleration)
        assert point.gradient_total == pytest.approx(fd, rel=3e-7)
        assert point.gradient != point.gradient_total

        no_drag = dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, drag_coefficient=0.0))
        held_point = StabilityAnalyser(no_drag).constant_radius(radius, [speed]).points[0]
        g = no_drag.ground
        frozen = dataclasses.replace(no_drag, ground=dataclasses.replace(
            g, rolling_resistance=g.rolling_resistance + g.rolling_resistance_speed * speed,
            rolling_resistance_speed=0.0))
        trimmer = Trimmer(frozen)
        a, b = (trimmer.solve(radius=radius, speed=speed + s * h) for s in (1, -1))
        fd = (a.steering_input - b.steering_input) / (a.lateral_acceleration - b.lateral_acceleration)
        assert held_point.gradient == pytest.approx(fd, rel=1e-6)


def test_sweeps_end_where_no_steady_state_exists():
    """The end of a sweep is solved directly (a fold of the branch here): trims just below it, none
    just above; the last speed with a trim lies within a sixteenth of the grid step below it."""
    an = analyser(thesis("aswv"))
    sweep = an.constant_radius(15.0, [1.0, 2.0, 3.0, 4.0, 5.0, 6.0], refine=5)
    assert sweep.end_speed is not None and 4.0 < sweep.end_speed <= 5.0
    assert sweep.points[-1].speed == pytest.approx(4.0, rel=1e-12)
    assert an.trimmer.solve(radius=15.0, speed=sweep.last_steady_speed).success
    assert an.trimmer.solve(radius=15.0, speed=sweep.end_speed * (1 - 1e-4)).success
    assert not an.trimmer.solve(radius=15.0, speed=sweep.end_speed * (1 + 1e-4)).success
    assert 0 < sweep.end_speed - sweep.last_steady_speed <= 1.0 / 16
    assert "limited by friction" in sweep.end_message
    gains = an.constant_input([1.0, 10.0, 20.0, 30.0, 40.0], refine=4)
    assert gains.end_speed is not None and 30.0 < gains.end_speed <= 40.0
    assert gains.end_vehicle_speed == pytest.approx(gains.points[-1].speed)
    assert not an.trimmer.solve(steering_input=0.1, mean_speed_input=gains.end_speed * (1 + 1e-4)).success
    assert an.trimmer.solve(steering_input=0.1, mean_speed_input=gains.end_speed * (1 - 1e-4)).success
    assert an.trimmer.solve(steering_input=0.1, mean_speed_input=gains.last_steady_speed).success
    assert 0 < gains.end_speed - gains.last_steady_speed <= 10.0 / 16
    json.dumps(sweep.to_dict(), allow_nan=False)
    json.dumps(gains.to_dict(), allow_nan=False)
    for k, p in enumerate(gains.points):
        assert gains.gains()["radius_gain"][k] == pytest.approx(p.radius / 0.1)


@pytest.mark.parametrize("max_wheel_slip, limited_by", [(0.5, "friction"), (0.3, "wheel_spin")])
def test_the_end_of_a_sweep_is_where_the_continuation_of_the_limits_finds_it(max_wheel_slip, limited_by):
    """Two algorithms, one answer: the sweep's end solved directly from its last trim (a fold, or
    the wheel-slip margin reaching zero with a lower slip limit) and the highest speed on the
    radius found by pseudo-arclength continuation from 1 m/s (handling.limits), to 1e-9."""
    from handling.limits import limits
    from handling.trim import TrimOptions
    options = TrimOptions(max_wheel_slip=max_wheel_slip)
    sweep = StabilityAnalyser(thesis("aswv"), trim_options=options).constant_radius(15.0, np.arange(1.0, 6.01, 0.5))
    limit = limits(thesis("aswv"), radii=[15.0], options=options).to_dict()["limits"][0]
    assert limit["limited_by"] == limited_by
    assert sweep.end_speed == pytest.approx(limit["max_speed"], rel=1e-9)
    assert f"limited by {limited_by.replace('_', ' ')}" in sweep.end_message


def test_a_sweep_that_ends_at_lift_off_ends_where_the_limits_do():
    """A tall 8RWTV (CG at 1.6 m) on 15 m: its inner track lifts off before the ground saturates; the
    sweep's end (the lift-off margin's zero) equals the continuation's highest speed, to 1e-9."""
    from handling.limits import limits
    vehicle = thesis("8rwtv")
    tall = dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, cg_height=1.6))
    sweep = StabilityAnalyser(tall).constant_radius(15.0, np.arange(1.0, 12.01, 1.0))
    limit = limits(tall, radii=[15.0]).to_dict()["limits"][0]
    assert limit["limited_by"] == "lift_off" and "limited by lift off" in sweep.end_message
    assert sweep.end_speed == pytest.approx(limit["max_speed"], rel=1e-9)


def test_where_the_end_cannot_be_solved_directly_the_bisection_brackets_it(monkeypatch):
    """The fallback of the march (no fold or margin found): bisection with warm starts, proven by the
    trim that continues from straight driving; it brackets the directly solved end."""
    from handling.stability import sweeps
    speeds = [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]
    direct = analyser("aswv").constant_radius(15.0, speeds)
    monkeypatch.setattr(sweeps, "branch_end", lambda *args: None)
    bisected = analyser("aswv").constant_radius(15.0, speeds, refine=5)
    assert bisected.last_steady_speed < direct.end_speed < bisected.end_speed
    assert bisected.end_speed - bisected.last_steady_speed <= 1.0 / 2 ** 5 + 1e-12
    assert [p.speed for p in bisected.points] == [p.speed for p in direct.points]


# =============================================================================== thesis formulas
def test_ni_hu_li_four_axle_formulas_against_the_general_ones():
    """(3.62), (3.39), (3.63) written out here, against K = −mS/(CQ − S²) and K_skid with the
    library's general n-axle formulas, for random stiffnesses and layouts. The printed (3.63) lacks
    the pairs (1,2) and (3,4) of CQ − S² = 4 Σ_{i<j} K_yi K_yj (x_i − x_j)²; with them the formulas
    are identical, and the sign (the thesis's classification) always agrees."""
    rng = np.random.default_rng(7)
    for _ in range(50):
        m = rng.uniform(1e4, 5e4)
        a, b = sorted(rng.uniform(0.2, 3.0, 2), reverse=True)
        c, d = sorted(rng.uniform(0.2, 3.0, 2))
        B = rng.uniform(1.5, 3.0)
        ky = rng.uniform(5e4, 5e5, 4)
        kx = rng.uniform(5e4, 5e5, 4)
        numerator = c * ky[2] + d * ky[3] - a * ky[0] - b * ky[1]
        printed = (a + c) ** 2 * ky[0] * ky[2] + (a + d) ** 2 * ky[0] * ky[3] + (b + c) ** 2 * ky[1] * ky[2] \
            + (b + d) ** 2 * ky[1] * ky[3]
        missing = (a - b) ** 2 * ky[0] * ky[1] + (c - d) ** 2 * ky[2] * ky[3]
        x = np.array([a, b, -c, -d])
        ackermann = LinearCriteria("ackermann", m, B, a + d, x, 2 * ky, np.array([1.0, 0, 0, 0]), 0.0)
        skid = LinearCriteria("skid", m, B, a + d, x, 2 * ky, np.zeros(4), kx.sum())
        C, S, Q = 2 * ky.sum(), 2 * (x @ ky), 2 * (x ** 2 @ ky)
        assert C * Q - S * S == pytest.approx(4 * (printed + missing), rel=1e-12)
        for area in (printed + missing,):
            k_ack = m * numerator / (2 * area)
            k_skid = 2 * m * numerator / (4 * area + B ** 2 * kx.sum() * ky.sum())
            assert ackermann.stability_factor_published == pytest.approx(k_ack, rel=1e-10)
            assert skid.stability_factor == pytest.approx(k_skid, rel=1e-10)
        library = ni_hu_li(m, a, b, c, d, B, ky, kx)
        assert library["A"] == pytest.approx(printed, rel=1e-14)
        assert library["K_ackermann"] == pytest.approx(m * numerator / (2 * printed), rel=1e-12)
        assert library["K_skid"] == pytest.approx(2 * m * numerator / (4 * printed + B ** 2 * kx.sum() * ky.sum()),
                                                  rel=1e-12)
        complete = ni_hu_li(m, a, b, c, d, B, ky, kx, complete=True)
        assert complete["K_skid"] == pytest.approx(skid.stability_factor, rel=1e-10)
        assert complete["K_ackermann"] == pytest.approx(ackermann.stability_factor_published, rel=1e-10)
        # as printed, a different number with the same sign
        assert abs(library["K_ackermann"] / ackermann.stability_factor_published - 1) > 1e-6
        assert np.sign(library["K_ackermann"]) == np.sign(library["K_skid"]) == np.sign(skid.stability_factor)


def test_bayar_three_four_five_axle_statements_are_the_sign_of_S():
    rng = np.random.default_rng(11)

    def general(x, stiffness):
        s = bayar_factor(x, stiffness)
        return classify(-s / (np.sum(stiffness) * (x[0] - x[-1])), 1e-12)  # rounding of the dot product

    def sae(front, rear):
        # the thesis's first form with negative (SAE) stiffnesses: understeer for front > rear
        return UNDERSTEER if front > rear else (OVERSTEER if front < rear else NEUTRAL)

    seen = set()
    for _ in range(200):
        a, b, c = rng.uniform(0.5, 2.5), rng.uniform(0.0, 1.0), rng.uniform(1.2, 2.5)
        C = rng.uniform(1e5, 1e6, 5)
        verdict = bayar_three_axle(a, b, c, *C[:3])
        assert verdict == general(np.array([a, -b, -c]), C[:3])
        assert verdict == sae(a * -C[0], b * -C[1] + c * -C[2])
        seen.add(verdict)
        a, b, c, d = 2.0, rng.uniform(0.1, 1.5), rng.uniform(0.1, 1.5), rng.uniform(1.6, 2.5)
        verdict = bayar_four_axle(a, b, c, d, *C[:4])
        assert verdict == general(np.array([a, b, -c, -d]), C[:4])
        assert verdict == sae(a * -C[0] + b * -C[1], c * -C[2] + d * -C[3])
        a, b, d, e = 1.95, rng.uniform(0.2, 1.5), rng.uniform(0.2, 1.5), rng.uniform(1.6, 2.5)
        verdict = bayar_five_axle(a, b, d, e, C[0], C[1], C[3], C[4])
        assert verdict == general(np.array([a, b, 0.0, -d, -e]), C)
    assert seen == {UNDERSTEER, OVERSTEER}
    assert bayar_three_axle(1.95, 0.0, 1.95, 3e5, 4e5, 3e5) == NEUTRAL == general(np.array([1.95, 0, -1.95]),
                                                                                 np.array([3e5, 4e5, 3e5]))
    # the neutral band
    assert classify(0.5 * NEUTRAL_TOLERANCE) == NEUTRAL and classify(2 * NEUTRAL_TOLERANCE) == UNDERSTEER
    assert classify(-2 * NEUTRAL_TOLERANCE) == OVERSTEER and classify(-2e-3, tolerance=1e-3) == OVERSTEER
    with pytest.raises(ValueError):
        classify(0.0, tolerance=-1.0)


# =============================================================================== CLI and report
def test_stability_cli_json_text_and_errors(capsys):
    assert main(["stability", "--thesis", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("classification", "bayar", "stability_factor", "cornering_stiffness", "longitudinal_stiffness",
                "eigenvalues"):
        assert key in data
    assert data["classification"] in (UNDERSTEER, NEUTRAL, OVERSTEER)
    assert len(data["cornering_stiffness"]) == 4 and all(c > 0 for c in data["cornering_stiffness"])
    assert data["bayar"] == pytest.approx(np.dot(data["linear"]["positions"], data["cornering_stiffness"]))
    assert set(data["longitudinal_stiffness"]) == {"left", "right"}
    assert len(data["eigenvalues"]) == 3 and all(len(pair) == 2 for pair in data["eigenvalues"])
    # same numbers as the library
    lib = StabilityAnalyser(thesis("8rwtv")).at_trim(radius=100.0, speed=7.0, sensitivities=False)
    assert data["stability_factor"] == pytest.approx(lib.stability_factor, rel=1e-10)
    assert data["classification"] == lib.classification

    assert main(["stability", "--thesis", "--vehicle", "aswv", "--radius", "100", "--speed", "7"]) == 0
    text = capsys.readouterr().out
    assert "Per axle" in text and "Modes" in text and "UNDERSTEER" in text

    # bad arguments: a one-line message, no traceback, status 2
    for argv in (["stability", "--vehicle", "aswv", "--radius", "100"],
                 ["stability", "--vehicle", "aswv", "--radius", "0", "--speed", "7"],
                 ["stability", "--vehicle", "nosuch", "--radius", "100", "--speed", "7"],
                 ["stability", "--vehicle", "aswv", "--radius", "100", "--speed", "7", "--tolerance", "-1"]):
        assert main(argv) == 2
        err = capsys.readouterr().err
        assert "Traceback" not in err and err.strip()
    # straight driving: strict JSON (no NaN even where an elasticity is undefined)
    assert main(["stability", "--thesis", "--vehicle", "sswv", "--radius", "inf", "--speed", "5", "--json"]) == 0

    def no_constants(value):
        raise ValueError(f"non-finite number {value} in the JSON")

    straight = json.loads(capsys.readouterr().out, parse_constant=no_constants)
    assert straight["classification"] == NEUTRAL
    # a turn with no steady state: status 1 and the reason
    assert main(["stability", "--thesis", "--vehicle", "aswv", "--radius", "15", "--speed", "7"]) == 1
    assert "no steady state" in capsys.readouterr().err


def test_report_quick_writes_markdown_and_pngs(tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["report", "--vehicle", "aswv,8rwtv", "--out", str(out), "--quick"]) == 0
    capsys.readouterr()
    markdown = out / "stability_report.md"
    text = markdown.read_text()
    pngs = sorted(out.glob("*.png"))
    names = {p.name for p in pngs}
    assert {"steering_input_vs_speed.png", "gains_vs_speed.png", "understeer_gradient.png",
            "classification_bands.png", "shape_exponent_variant.png"} <= names
    for png in pngs:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 10_000
        assert f"]({png.name})" in text
    for vehicle in ("ASWV", "8RWTV"):
        assert vehicle in text
    assert "Vehicles (ground): ASWV (flexible_pad), 8RWTV (flexible_pad)." in text
    assert "## Appendix: steady states along the steering input" in text
    assert "| claim | verdict | evidence |" in text
    # straight driving's a_y prints 0, not its rounding residue (8.44e-30)
    static = [line for line in text.splitlines() if line.startswith(("| ASWV | static |", "| 8RWTV | static |"))]
    assert len(static) == 2 and all(line.split(" | ")[3] == "0" for line in static)
    # the frequency response (ISO 7401): the Bode figure and a table whose numbers are frequency_response's
    from handling.stability.frequency import frequency_response
    assert "## Frequency response (ISO 7401, straight running)" in text
    assert (out / "frequency_response.png").stat().st_size > 20_000
    direct = frequency_response("8rwtv", speed=10.0).responses["yaw_rate"]
    assert "| 8RWTV | 10 | " in text and f"| {direct.bandwidth:.3g} | {direct.phase_1hz_deg:.3g} |" in text
    assert main(["report", "--vehicle", "aswv,", "--out", str(out)]) == 2
    assert main(["report", "--vehicle", "nosuch", "--out", str(out), "--quick"]) == 2


def test_compiled_analysis_equals_the_virtual_machine(tmp_path, monkeypatch):
    """Trims, Jacobians, stiffnesses and sensitivities from the C-compiled Functions, asked for by
    three threads at once, agree with the virtual machine's to 1e-10 (relative) — on the thesis's 8RWTV, whose C compiles in a fraction of
    the shipped one's time (the parts' states go through the compiled right-hand side in
    tests/test_compiled.py)."""
    from handling.model import compiled

    monkeypatch.setenv("HANDLING_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(compiled, "_LOADED", {})
    from concurrent.futures import ThreadPoolExecutor

    vehicle = thesis("8rwtv")
    vm = StabilityAnalyser(vehicle).at_trim(radius=100.0, speed=7.0)
    analyser = StabilityAnalyser(vehicle, compiled=True)
    assert analyser.trimmer.compiled is True  # its trims compiled too
    # three threads at once into the empty cache: the analysis's libraries compile once, side by side
    with ThreadPoolExecutor(3) as pool:
        results = list(pool.map(lambda _: analyser.at_trim(radius=100.0, speed=7.0), range(3)))
    for fast in results:
        assert fast.success and fast.trim.steering_input == pytest.approx(vm.trim.steering_input, rel=1e-10)
        np.testing.assert_allclose(fast.linearisation.A, vm.linearisation.A, rtol=1e-10, atol=1e-9)
        np.testing.assert_allclose(fast.axle_cornering_stiffness, vm.axle_cornering_stiffness, rtol=1e-10)
        for mine, theirs in zip(fast.sensitivities.parameters, vm.sensitivities.parameters):
            assert mine.steering == pytest.approx(theirs.steering, rel=1e-12, abs=1e-14)
    names = sorted(path.name.split("-")[0] for path in tmp_path.glob("*.so"))
    for name in ("contact_stiffness", "handling_jacobians", "trim_derivatives"):
        assert names.count(name) == 1, names  # compiled once, whatever the threads


@pytest.mark.parametrize("name, terrain", [("aswv", None), ("8rwtv", "sandy_loam")])
def test_the_stiffnesses_from_the_linearisation_s_outputs_are_those_of_the_graph_s_own(name, terrain):
    """The stiffness Function takes the outputs a linearisation computed (the slips and loads)
    rather than computing them itself; at a trim they are the model's own outputs at the steady
    state, so its stiffnesses, S and levers equal those of a graph that computes the outputs from
    (x, u) — the ASWV's flexible pad and the 8RWTV's shares along its tracks on sandy loam (with
    the tracks' lags, whose states are at their steady values at a trim)."""
    import casadi as ca

    from handling.stability.stiffness import bayar_expression, stiffness_expressions, stiffness_function
    from handling.vehicle import with_terrain

    vehicle = thesis(name) if terrain is None else with_terrain(thesis(name), terrain)
    analyser = StabilityAnalyser(vehicle)
    result = analyser.at_trim(radius=100.0, speed=6.0, sensitivities=False).check()
    model, lin = analyser.model, result.linearisation
    x = ca.SX.sym("x", len(model.state_names))
    u = ca.SX.sym("u", len(model.input_names))
    p = ca.SX.sym("p", len(model.parameter_names))
    cornering, longitudinal, _, levers = stiffness_expressions(model, x, u, p)  # the outputs computed from (x, u)
    own = ca.Function("own", [x, u, p], [cornering, longitudinal, bayar_expression(model, cornering, levers), levers])
    state = model.trim_layout.x(lin.state)
    given = stiffness_function(model)(state, lin.inputs, analyser.p, lin.outputs)
    for mine, theirs in zip(given, own(state, lin.inputs, analyser.p)):
        np.testing.assert_allclose(np.array(mine), np.array(theirs), rtol=1e-11, atol=1e-9)
    assert np.abs(np.array(given[0])).min() > 1e3  # real stiffnesses (N/rad), not zeros that agree


def test_the_sensitivities_name_each_parameter_as_a_specification_takes_it(capsys):
    """``position_1`` is printed ``positions[1]``, ``shape_4`` ``shape[4]``: the keys a design's and a
    sweep's ``[vary]`` take (every vehicle-file parameter of the 8RWTV but the positions, which a
    sweep varies through count and span, resolves in a sweep to the axle the vector has it at)."""
    from handling.sweep.variations import PARAMETERS, resolve_key
    from handling.vehicle.files import file_keys

    result = StabilityAnalyser("8rwtv").at_trim(radius=100.0, speed=7.0)
    keys = {s.name: s.key for s in result.sensitivities.parameters}
    assert keys["position_1"] == "positions[1]" and keys["shape_4"] == "shape[4]" and keys["mass"] == "mass"
    for name, key in keys.items():
        stem = key.split("[")[0]
        if stem not in file_keys():
            assert key == name  # a part's derived parameter (relaxation_saturation_x_1) keeps its name
            continue
        if stem not in PARAMETERS:
            continue  # positions (a sweep varies count and span), the powertrain's: a design's keys
        section, bare, axle = resolve_key(key, "test")
        if axle is not None:
            assert name == f"{'position' if bare == 'positions' else bare}_{axle}"
    assert main(["stability", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7"]) == 0
    out = capsys.readouterr().out
    assert "positions[1]" in out and "position_1" not in out


def test_stability_and_equilibria_take_lists_as_trim_does(capsys):
    """``--radius 100,200`` (a list or a range, as in trim): one analysis per point, the radius the
    outer loop; JSON a list of the single points' objects; exit 1 if any point fails, every other
    still printed."""
    assert main(["stability", "--vehicle", "aswv", "--radius", "100,200", "--speed", "6", "--json"]) == 0
    both = json.loads(capsys.readouterr().out)
    assert main(["stability", "--vehicle", "aswv", "--radius", "200", "--speed", "6", "--json"]) == 0
    single = json.loads(capsys.readouterr().out)
    assert len(both) == 2 and both[1]["linear"]["S"] == pytest.approx(single["linear"]["S"], rel=1e-12)
    assert main(["stability", "--vehicle", "aswv", "--radius", "100,5", "--speed", "12"]) == 1
    captured = capsys.readouterr()
    assert "R = 100 m, V = 12 m/s" in captured.out and "R = 5 m, V = 12 m/s" in captured.err
    assert main(["equilibria", "--vehicle", "aswv", "--radius", "50", "--speed", "5:8:3", "--json"]) == 0
    assert [r["speed"] for r in json.loads(capsys.readouterr().out)] == [5.0, 8.0]
