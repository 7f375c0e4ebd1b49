"""Alternative ground-force laws: their equations, the vehicle file, and the classic
skid-steering theory (Coulomb turning resistance, track thrusts; the linear law)."""

import dataclasses
import math

import numpy as np
import pytest

from handling import VehicleError, VehicleModel, load_vehicle
from handling.model.force_laws import LAWS
from handling.trim import Trimmer
from handling.vehicle import Ground, vehicle_from_dict


PARAMETERS = {
    "flexible_pad": dict(friction=0.8, peak=0.94, shape=10.7),
    "linear": dict(longitudinal_stiffness=8.0, lateral_stiffness=6.0),
    "coulomb": dict(friction=0.8, smoothing_slip=0.005),
    "tanh": dict(friction=0.8, peak=0.94, slip_threshold=0.3, slip_angle_threshold=math.radians(30.0)),
    "kitano": dict(coefficient=0.75, exponent=10.7),
    "magic_formula": dict(friction=0.8, stiffness_factor_x=10.0, shape_factor_x=1.65, peak_factor_x=1.0,
                          curvature_factor_x=0.1, stiffness_factor_y=8.0, shape_factor_y=1.3, peak_factor_y=0.95,
                          curvature_factor_y=-1.0),
}


def variant(law, base="8rwtv", resistance=True, **changes):
    vehicle = load_vehicle(base).as_thesis()  # the laws against the thesis's model
    params = dict(PARAMETERS[law], **changes)
    ground = Ground(law=law, rolling_resistance=0.02 if resistance else 0.0,
                    rolling_resistance_speed=0.001 if resistance else 0.0, **params)
    vehicle = dataclasses.replace(vehicle, ground=ground)
    if not resistance:
        vehicle = dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, drag_coefficient=0.0))
    return vehicle


def reference(law, s_x, s_y, alpha, fz, p):
    """Each law written out from its source, independently of handling.force_laws."""
    s = math.hypot(s_x, s_y)
    if law == "flexible_pad":       # Maclaurin (thesis 2.9-2.12)
        f = p["peak"] * p["friction"] * fz * (1 - math.exp(-p["shape"] * s))
        return f * s_x / s, -f * s_y / s
    if law == "linear":
        return p["longitudinal_stiffness"] * fz * s_x, -p["lateral_stiffness"] * fz * s_y
    if law == "coulomb":            # Merritt/Steeds, smoothed
        f = p["friction"] * fz / math.sqrt(s * s + p["smoothing_slip"] ** 2)
        return f * s_x, -f * s_y
    if law == "tanh":               # Galvagno et al. (thesis Table 1)
        f = p["peak"] * p["friction"] * fz
        return f * math.tanh(3 * s_x / p["slip_threshold"]), f * math.tanh(-3 * alpha / p["slip_angle_threshold"])
    if law == "kitano":             # Kitano and Kuma (2.2)
        f = fz * p["coefficient"] * (1 - math.exp(-p["exponent"] * s))
        return f * s_x / s, -f * s_y / s
    if law == "magic_formula":      # Pacejka and Bakker (1992), similarity with theoretical slips

        def y(x, b, c, d, e):
            return d * math.sin(c * math.atan(b * x - e * (b * x - math.atan(b * x))))

        mu_fz = p["friction"] * fz
        fx0 = y(s, p["stiffness_factor_x"], p["shape_factor_x"], p["peak_factor_x"] * mu_fz, p["curvature_factor_x"])
        fy0 = y(s, p["stiffness_factor_y"], p["shape_factor_y"], p["peak_factor_y"] * mu_fz, p["curvature_factor_y"])
        return fx0 * s_x / s, -fy0 * s_y / s
    raise AssertionError(law)


@pytest.mark.parametrize("law", list(PARAMETERS))
def test_each_law_equals_its_equation(law):
    for s_x, s_y, alpha in [(0.05, 0.02, 0.021), (0.3, -0.4, -0.5), (-0.1, 0.15, 0.2), (0.004, 0.001, 0.0012)]:
        par = dict(PARAMETERS[law], slip_scale=1e-12)
        fx, fy = LAWS[law].function(s_x, s_y, alpha, 40e3, par)
        ex, ey = reference(law, s_x, s_y, alpha, 40e3, PARAMETERS[law])
        assert float(fx) == pytest.approx(ex, rel=1e-9, abs=1e-9)
        assert float(fy) == pytest.approx(ey, rel=1e-9, abs=1e-9)


@pytest.mark.parametrize("law", list(PARAMETERS))
def test_each_law_trims_and_has_finite_jacobians_at_zero_slip(law):
    vehicle = variant(law)
    model = VehicleModel(vehicle)
    import casadi as ca
    z = ca.SX.sym("z", 8)
    jac = ca.Function("jac_law", [z], [ca.jacobian(model.f(z[:6], z[6:], model.p), z)])
    assert np.all(np.isfinite(np.array(jac(np.r_[5.0, 0, 0, 0, 0, 0, 5.0, 5.0]))))
    result = Trimmer(vehicle).solve(radius=100.0, speed=5.0).check()
    xdot = np.array(model.f(result.x, result.u, model.p)).ravel()
    assert np.max(np.abs(xdot[:3])) < 1e-8
    mirror = Trimmer(vehicle).solve(radius=-100.0, speed=5.0).check()
    assert mirror.steering_input == pytest.approx(-result.steering_input, rel=1e-9)


def test_vehicle_file_takes_each_laws_parameters_and_only_those():
    data = load_vehicle("8rwtv").to_dict()
    data["ground"] = {"law": "coulomb", "friction": 0.7, "smoothing_slip": 0.01, "rolling_resistance": 0.02,
                      "rolling_resistance_speed": 0.0}
    vehicle = vehicle_from_dict(data)
    assert vehicle.ground.law == "coulomb" and vehicle.to_dict()["ground"]["smoothing_slip"] == 0.01
    assert vehicle_from_dict(vehicle.to_dict()) == vehicle
    bad = dict(data, ground=dict(data["ground"], shape=10.7))
    with pytest.raises(VehicleError, match="not a parameter of the 'coulomb' law") as info:
        vehicle_from_dict(bad, source="c.toml")
    assert info.value.key == "ground.shape"
    missing = dict(data, ground={k: v for k, v in data["ground"].items() if k != "smoothing_slip"})
    with pytest.raises(VehicleError, match="missing") as info:
        vehicle_from_dict(missing)
    assert info.value.key == "ground.smoothing_slip"
    per_axle = dict(data, ground={"law": "linear", "longitudinal_stiffness": [8.0, 8.0, 8.0, 8.0],
                                  "lateral_stiffness": [6.0, 5.0], "rolling_resistance": 0.0,
                                  "rolling_resistance_speed": 0.0})
    with pytest.raises(VehicleError, match="2 values for 4 axles"):
        vehicle_from_dict(per_axle)


def test_coulomb_turning_moment_in_the_sideways_sliding_limit():
    """M_r = mu sum F_z,i |x_i| when every contact slides sideways (no longitudinal slip)."""
    vehicle = variant("coulomb", smoothing_slip=1e-4)
    model = VehicleModel(vehicle)
    u, r, t = 1.0, 0.5, vehicle.hull.track_width
    x = np.array([u, 0.0, r, 0, 0, 0])
    inputs = np.array([u - r * t / 2, u + r * t / 2])        # V_p = u_c: s_x = 0 on both sides
    y = model.output_dict(model.outputs(x, inputs, model.p))
    assert max(abs(y[f"sx_{c}"]) for c in model.contact_names) < 1e-12
    positions = np.array(vehicle.axles.positions)
    expected = sum(0.8 * y[f"Fz_{c}"] * abs(positions[int(c[:-1]) - 1]) for c in model.contact_names)
    assert y["turning_moment"] == pytest.approx(expected, rel=3e-7)


@pytest.mark.parametrize("radius", [10.0, 30.0, 100.0])
def test_track_thrusts_follow_the_classic_theory(radius):
    """F_o,i = f_r W/2 +- M_r/B at low speed (Wong): the steady yaw and longitudinal balances."""
    vehicle = variant("coulomb")
    result = Trimmer(vehicle).solve(radius=radius, speed=0.5).check()
    out = result.outputs
    r_s, t = vehicle.axles.rolling_radius, vehicle.hull.track_width
    outer, inner = out["torque_right"] / r_s, out["torque_left"] / r_s
    resistance = out["rolling_resistance"] + out["aerodynamic_drag"]
    m_r = out["turning_moment"]
    weight = vehicle.weight
    assert outer == pytest.approx(resistance / 2 + m_r / t, rel=2e-3, abs=2e-4 * weight)
    assert inner == pytest.approx(resistance / 2 - m_r / t, rel=2e-3, abs=2e-4 * weight)
    assert resistance == pytest.approx(weight * (0.02 + 0.001 * 0.5), rel=1e-3)


def test_coulomb_moment_nearly_constant_with_radius_flexible_pad_falls():
    radii = [10.0, 20.0, 50.0, 100.0]
    moments = {}
    for law in ("coulomb", "flexible_pad"):
        trimmer = Trimmer(variant(law))
        moments[law] = [trimmer.solve(radius=r, speed=1.0).check().outputs["turning_moment"] for r in radii]
    coulomb, pad = np.array(moments["coulomb"]), np.array(moments["flexible_pad"])
    assert coulomb.min() > 0.9 * coulomb.max()           # Merritt/Steeds: about constant (Fig. 11)
    assert pad[-1] < 0.3 * pad[0]                        # flexible pad: falls with radius (Figs 7, 11)


def test_linear_law_follows_the_linear_closed_form_beyond_the_limit():
    """With no saturation the linear n-axle result sigma R = t + 2 Q/(C_x t) (docs/design.md §6) holds to
    rounding in the linear regime and within 3 % up to a_y = 3.3 m/s^2, where the flexible pad is
    already 10 % off; what remains is large-angle kinematics and load transfer, not the law."""
    linear, pad = variant("linear", resistance=False), variant("flexible_pad", resistance=False)
    n, weight, t = 4, linear.weight, linear.hull.track_width
    x = np.array(linear.axles.positions)
    fz = weight / (2 * n)

    def closed_form(vehicle, radius):
        ky, kx = (6.0, 8.0) if vehicle is linear else (0.94 * 0.8 * 10.7,) * 2
        q = 2 * ky * fz * (x ** 2).sum()
        return (t + 2 * q / (kx * fz * n * t)) / radius

    low = Trimmer(linear).solve(radius=2000.0, speed=1.0).check()
    assert low.steering_input == pytest.approx(closed_form(linear, 2000.0), rel=1e-6)
    high = Trimmer(linear).solve(radius=30.0, speed=10.0).check()
    assert high.lateral_acceleration > 3.0
    assert high.steering_input == pytest.approx(closed_form(linear, 30.0), rel=0.03)
    saturating = Trimmer(pad).solve(radius=30.0, speed=10.0).check()
    assert abs(saturating.steering_input / closed_form(pad, 30.0) - 1) > 0.1
