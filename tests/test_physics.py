"""The force law, slips and geometry against the thesis's equations, computed independently."""

import math

import numpy as np
import pytest
from thesis_vehicles import thesis

from handling.model import physics
from handling.model import ModelOptions, VehicleModel


@pytest.mark.parametrize("s_l,tan_a,fz,mu", [(0.05, 0.02, 40e3, 0.8), (0.3, -0.4, 25e3, 0.6),
                                             (-0.1, 0.15, 50e3, 0.9), (1e-4, 0.0, 49e3, 0.8)])
def test_flexible_pad_equals_thesis_2_9_to_2_12(s_l, tan_a, fz, mu):
    s = math.sqrt(s_l ** 2 + tan_a ** 2)                      # (2.10)
    f_r = 0.94 * mu * fz * (1 - math.exp(-10.7 * s))           # (2.9)
    f_x, f_y_thesis = s_l / s * f_r, tan_a / s * f_r           # (2.11), (2.12)
    fx, fy = physics.flexible_pad_force(s_l, tan_a, fz, mu, 0.94, 10.7, 1e-8)
    assert float(fx) == pytest.approx(f_x, rel=1e-9)
    # the thesis prints F_Y with SAE-signed stiffness; here it opposes the lateral slip
    assert float(fy) == pytest.approx(-f_y_thesis, rel=1e-9, abs=1e-9)


def test_force_law_finite_at_zero_slip_with_stiffness_limit():
    import casadi as ca
    sx, sy = ca.SX.sym("sx"), ca.SX.sym("sy")
    fx, fy = physics.flexible_pad_force(sx, sy, 1000.0, 0.8, 0.94, 10.7, 1e-8)
    jac = ca.Function("j", [sx, sy], [ca.jacobian(ca.vertcat(fx, fy), ca.vertcat(sx, sy))])
    value = np.array(jac(0.0, 0.0))
    k = 0.94 * 0.8 * 1000.0 * 10.7
    assert np.allclose(value, [[k, 0], [0, -k]], rtol=1e-6)


def test_ackermann_wheels_share_one_turn_centre():
    l, t = 2.925, 2.72
    for delta in (0.05, 0.3, -0.2):
        left, right = (float(a) for a in physics.ackermann_wheel_angles(delta, l, t, 1.0))
        radius = l / math.tan(delta)                        # of the virtual centre-line wheel
        assert math.tan(left) == pytest.approx(l / (radius - t / 2), rel=1e-12)
        assert math.tan(right) == pytest.approx(l / (radius + t / 2), rel=1e-12)
        mirrored = [float(a) for a in physics.ackermann_wheel_angles(-delta, l, t, 1.0)]
        assert mirrored == pytest.approx([-right, -left], abs=1e-15)
    # parallel steer and a rear-steered axle (l < 0) steering the other way
    assert [float(a) for a in physics.ackermann_wheel_angles(0.1, l, t, 0.0)] == pytest.approx([0.1, 0.1])
    left, right = (float(a) for a in physics.ackermann_wheel_angles(-0.1, -1.0, t, 1.0))
    assert left < 0 and right < 0 and abs(left) > abs(right)   # inner (left) wheel turns more


def _forward_point():
    # u, v, r, X, Y, psi  and inputs for a forward left turn with traction on both sides
    return np.array([7.0, -0.05, 0.07, 0, 0, 0]), {"skid": np.array([7.0, 7.5]), "ackermann": np.array([0.05, 7.2])}


@pytest.mark.parametrize("name", ["6rwtv", "8rwtv", "aswv"])
def test_thesis_slip_option_equals_3_50_to_3_61(name):
    model = VehicleModel(thesis(name), ModelOptions(slip="thesis"))
    vehicle = model.vehicle
    x, inputs = _forward_point()
    u_in = inputs[vehicle.steering]
    y = model.output_dict(model.outputs(x, u_in, model.p))
    u, v, r = x[:3]
    t = vehicle.hull.track_width
    for i, xi in enumerate(vehicle.axles.positions, start=1):
        for side, sign in (("L", 1), ("R", -1)):
            u_side = u - sign * r * t / 2                  # (3.36), (3.37)
            v_i = v + r * xi                               # (3.38), (3.39)
            if vehicle.steering == "skid":
                vp = u_in[0] if side == "L" else u_in[1]
                delta = 0.0
            else:
                vp = u_in[1]
                delta = y[f"delta_{i}{side}"]
            s = (vp - u_side) / vp                          # (3.50), (3.52), (3.58), (3.60)
            tan_alpha = math.tan(math.atan(v_i / u_side) - delta)   # (3.51), (3.53), (3.59), (3.61)
            assert y[f"sx_{i}{side}"] == pytest.approx(s, rel=1e-12, abs=1e-15)
            assert y[f"sy_{i}{side}"] == pytest.approx(tan_alpha, rel=1e-12, abs=1e-15)


@pytest.mark.parametrize("name", ["6rwtv", "10rwtv"])
def test_sliding_slip_agrees_with_thesis_to_order_s_alpha(name):
    x, inputs = _forward_point()
    sliding, by_thesis = VehicleModel(thesis(name)), VehicleModel(thesis(name), ModelOptions(slip="thesis"))
    ys = sliding.output_dict(sliding.outputs(x, inputs["skid"], sliding.p))
    yt = by_thesis.output_dict(by_thesis.outputs(x, inputs["skid"], by_thesis.p))
    for c in sliding.contact_names:
        s, tan_alpha = yt[f"sx_{c}"], yt[f"sy_{c}"]
        assert ys[f"sx_{c}"] == pytest.approx(s, rel=1e-5)     # |V_p| smoothed by eps = 0.01 m/s
        # exact relation in forward traction: s_y = (1 - s) tan(alpha); the difference is s*tan(alpha)
        assert ys[f"sy_{c}"] == pytest.approx((1 - s) * tan_alpha, rel=1e-5)
        assert abs(ys[f"sy_{c}"] - tan_alpha) <= 1.0001 * abs(s * tan_alpha) + 1e-12
