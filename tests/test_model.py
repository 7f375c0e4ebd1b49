"""The model graph: loads, symmetry, SSWV = 6RWTV, Jacobians, the load loop, singular points."""

import dataclasses
import math

import casadi as ca
import numpy as np
import pytest

from handling import VehicleModel, load_vehicle
from thesis_vehicles import thesis

from conftest import SHIPPED


def mirror_x(x):
    u, v, r, X, Y, psi = x
    return np.array([u, -v, -r, X, -Y, -psi])


def mirror_u(model, u_in):
    if model.vehicle.steering == "ackermann":
        return np.array([-u_in[0], u_in[1]])
    return np.array([u_in[1], u_in[0]])


def inputs_for(model, left=6.8, right=7.3, delta=0.08, wheel=7.1):
    return np.array([delta, wheel]) if model.vehicle.steering == "ackermann" else np.array([left, right])


def outputs(model, x, u_in, p=None):
    return model.output_dict(model.outputs(x, u_in, model.p if p is None else p))


@pytest.mark.parametrize("grade_deg", [0.0, 8.0, -5.0])
@pytest.mark.parametrize("name", ["aswv", "8rwtv", "10rwtv"])
def test_static_loads_sum_to_weight_and_balance_grade_moment(models, name, grade_deg):
    """Climbing straight at constant speed (a_x = 0, found by a 1-D root in the drive speed)."""
    from scipy.optimize import brentq

    model = models[name]
    vehicle = model.vehicle
    grade = math.radians(grade_deg)
    veh = dataclasses.replace(vehicle, environment=dataclasses.replace(vehicle.environment, grade=grade))
    p = model.parameters(veh)
    m, g, h = vehicle.hull.mass, vehicle.environment.gravity, vehicle.hull.cg_height
    speed = 3.0
    x = np.array([speed, 0, 0, 0, 0, 0])

    def drive(vp):
        return np.array([0.0, vp]) if vehicle.steering == "ackermann" else np.array([vp, vp])

    vp = brentq(lambda q: float(model.f(x, drive(q), p)[0]), speed * 0.7, speed * 1.5, xtol=1e-14)
    y = outputs(model, x, drive(vp), p)
    assert abs(y["longitudinal_acceleration"]) < 1e-9
    loads = {c: y[f"Fz_{c}"] for c in model.contact_names}
    assert sum(loads.values()) == pytest.approx(m * g * math.cos(grade), rel=1e-12)
    drag = 0.5 * 1.225 * 6.0 * 1.0 * speed ** 2
    assert y["aerodynamic_drag"] == pytest.approx(drag, rel=1e-5)
    moment = sum(loads[c] * vehicle.axles.positions[int(c[:-1]) - 1] for c in loads)
    # the ground holds grade force and drag h_cg below the CG (thesis 3.27, 3.31-3.32)
    assert moment == pytest.approx(-h * (m * g * math.sin(grade) + drag), rel=1e-9, abs=1e-9 * m * g)
    # thesis (3.27) for a centred CG and equal springs, plus the drag's pitch transfer (3.31)
    xs = np.array(vehicle.axles.positions)
    n = vehicle.axle_count
    for c, load in loads.items():
        xi = xs[int(c[:-1]) - 1]
        expected = m * g / 2 * (math.cos(grade) / n - xi * h * math.sin(grade) / np.sum(xs ** 2)) \
            - xi * h * drag / (2 * np.sum(xs ** 2))
        assert load == pytest.approx(expected, rel=1e-9)


@pytest.mark.parametrize("name", SHIPPED)
def test_straight_driving_has_no_lateral_force_or_yaw_moment(models, name):
    model = models[name]
    for speed in (3.0, 10.0):
        vp = speed * 1.003
        x = np.array([speed, 0, 0, 0, 0, 0])
        u_in = np.array([0.0, vp]) if model.vehicle.steering == "ackermann" else np.array([vp, vp])
        y = outputs(model, x, u_in)
        xdot = np.array(model.f(x, u_in, model.p)).ravel()
        assert abs(xdot[1]) < 1e-13 and abs(xdot[2]) < 1e-13
        for c in model.contact_names:
            assert abs(y[f"Fy_{c}"]) < 1e-9
        assert y[f"Fz_1L"] == pytest.approx(y[f"Fz_1R"], rel=1e-14)


@pytest.mark.parametrize("name", SHIPPED)
def test_mirrored_inputs_give_mirrored_derivatives(models, name):
    model = models[name]
    rng = np.random.default_rng(1)
    for _ in range(5):
        x = np.array([rng.uniform(2, 12), rng.uniform(-0.5, 0.5), rng.uniform(-0.4, 0.4),
                      rng.uniform(-50, 50), rng.uniform(-50, 50), rng.uniform(-3, 3)])
        u_in = inputs_for(model, rng.uniform(2, 12), rng.uniform(2, 12), rng.uniform(-0.4, 0.4),
                          rng.uniform(2, 12))
        xdot = np.array(model.f(x, u_in, model.p)).ravel()
        xdot_m = np.array(model.f(mirror_x(x), mirror_u(model, u_in), model.p)).ravel()
        assert np.max(np.abs(xdot_m - mirror_x(xdot))) < 1e-12


def test_sswv_and_6rwtv_are_the_same_vehicle(models):
    a, b = models["sswv"], models["6rwtv"]
    rng = np.random.default_rng(2)
    for _ in range(10):
        x = np.array([rng.uniform(-3, 12), rng.uniform(-1, 1), rng.uniform(-1, 1), 0, 0, rng.uniform(-3, 3)])
        u_in = np.array([rng.uniform(-10, 10), rng.uniform(-10, 10)])
        assert np.array_equal(np.array(a.f(x, u_in, a.p)), np.array(b.f(x, u_in, b.p)))


def _fd_jacobian(function, point, step):
    base = np.array(function(point)).ravel()
    jac = np.zeros((base.size, point.size))
    for k in range(point.size):
        h = step * max(1.0, abs(point[k]))
        up, down = point.copy(), point.copy()
        up[k] += h
        down[k] -= h
        jac[:, k] = (np.array(function(up)).ravel() - np.array(function(down)).ravel()) / (2 * h)
    return jac


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_jacobian_of_f_agrees_with_finite_differences(models, name):
    model = models[name]
    x = np.array([7.0, -0.1, 0.12, 3.0, -2.0, 0.4])
    u_in = inputs_for(model, 6.6, 7.6, 0.09, 7.2)
    z = ca.SX.sym("z", 8)
    xdot = model.f(z[:6], z[6:], model.p)
    jac = ca.Function("jac_f", [z], [ca.jacobian(xdot, z)])
    point = np.concatenate([x, u_in])
    exact = np.array(jac(point))
    numeric = _fd_jacobian(lambda q: model.f(q[:6], q[6:], model.p), point, 1e-6)
    # central differences (h = 1e-6) are the looser side: tolerances about 20x their measured error
    assert np.allclose(exact, numeric, rtol=5e-9, atol=5e-10 * np.max(np.abs(exact)))
    # and with respect to the parameters p
    pp = ca.SX.sym("p", model.p.size)
    jac_p = ca.Function("jp", [pp], [ca.jacobian(model.f(x, u_in, pp), pp)])
    exact_p = np.array(jac_p(model.p))
    numeric_p = _fd_jacobian(lambda q: model.f(x, u_in, q), model.p.copy(), 1e-6)
    assert np.allclose(exact_p, numeric_p, rtol=2e-8, atol=2e-10 * np.max(np.abs(exact_p)))


@pytest.mark.parametrize("name", SHIPPED)
def test_value_and_jacobian_finite_at_standstill_zero_slip_and_point_turn(models, name):
    model = models[name]
    z = ca.SX.sym("z", 8)
    xdot = model.f(z[:6], z[6:], model.p)
    both = ca.Function("both", [z], [xdot, ca.jacobian(xdot, z)])
    points = [np.zeros(8),                                             # standstill
              np.r_[5.0, 0, 0, 0, 0, 0, (0.0, 5.0) if model.vehicle.steering == "ackermann" else (5.0, 5.0)]]
    if model.vehicle.steering == "skid":
        points.append(np.r_[0.0, 0.0, 1.5, 0, 0, 0, -7.0, 7.0])     # point turn
    for point in points:
        value, jac = (np.array(v) for v in both(point))
        assert np.all(np.isfinite(value)) and np.all(np.isfinite(jac))
    y = np.array(model.outputs(points[0][:6], points[0][6:], model.p))
    assert np.all(np.isfinite(y[[model.output_index(n) for n in model.output_names if n.startswith("F")]]))


@pytest.mark.parametrize("name", SHIPPED)
def test_load_acceleration_loop_is_solved_exactly(models, name):
    model = models[name]
    rng = np.random.default_rng(3)
    m = model.vehicle.hull.mass
    weight = m * model.vehicle.environment.gravity
    for _ in range(5):
        x = np.array([rng.uniform(3, 12), rng.uniform(-0.3, 0.3), rng.uniform(-0.5, 0.5), 0, 0, 0])
        u_in = inputs_for(model, rng.uniform(2, 12), rng.uniform(2, 12), rng.uniform(-0.3, 0.3),
                          rng.uniform(3, 13))
        a = np.array(model.accelerations(x, u_in, model.p)).ravel()
        assert np.linalg.norm(a) > 0.05    # a genuine load transfer
        residual = np.array(model.load_loop(a, x, u_in, model.p)).ravel()
        assert np.max(np.abs(residual)) < 1e-9 * weight
        y = outputs(model, x, u_in)
        xdot = np.array(model.f(x, u_in, model.p)).ravel()
        assert y["longitudinal_acceleration"] == pytest.approx(xdot[0] - x[1] * x[2], abs=1e-12)
        assert y["lateral_acceleration"] == pytest.approx(xdot[1] + x[0] * x[2], abs=1e-12)
        # the lateral load transfer is the thesis's (3.28) at that acceleration
        h, t, n = model.vehicle.hull.cg_height, model.vehicle.hull.track_width, model.axle_count
        transfer = y["Fz_1R"] - y["Fz_1L"]
        assert transfer == pytest.approx(2 * m * a[1] * h / (t * n), rel=1e-9)


def test_lift_off_is_flagged_and_loads_stay_non_negative():
    vehicle = thesis("8rwtv")
    high = dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, cg_height=3.0))
    model = VehicleModel(high)
    x = np.array([12.0, -1.0, 0.9, 0, 0, 0])
    y = outputs(model, x, np.array([8.0, 18.0]))
    assert y["lift_off"] == 1.0
    assert min(y[f"Fz_{c}"] for c in model.contact_names) == 0.0
    calm = outputs(model, np.array([5.0, 0, 0.0, 0, 0, 0]), np.array([5.0, 5.0]))
    assert calm["lift_off"] == 0.0


def test_named_signals(models):
    model = models["8rwtv"]
    assert model.state_names == ["u", "v", "r", "X", "Y", "psi"]
    assert model.input_names == ["track_speed_left", "track_speed_right"]
    assert models["aswv"].input_names == ["steer_angle", "wheel_speed"]
    assert models["sswv"].input_names == ["wheel_speed_left", "wheel_speed_right"]
    for name in ("Fz_1L", "Fx_4R", "Fy_2L", "sx_3R", "sy_1L", "alpha_4L", "radius", "torque_left",
                 "power_right", "turning_moment", "lift_off", "lateral_acceleration"):
        assert name in model.output_names
    assert model.f.name_in() == ["x", "u", "p"] and model.f.name_out() == ["xdot"]
    assert len(model.parameter_names) == model.p.size


def test_the_model_takes_its_names_units_and_order_from_the_parts_declarations():
    """The hull declares its states and vehicle-level outputs, the contacts their per-contact
    outputs, the open differentials their trim unknowns (handling.model.declarations): the model's
    state_names, output_names and output_units are exactly those, in the declared order."""
    from handling.model import contacts, hull

    for vehicle in [load_vehicle("aswv"), load_vehicle("8rwtv"),
                    dataclasses.replace(load_vehicle("aswv"), driveline="open")]:
        model = VehicleModel(vehicle)
        # the hull's six, then the roll model's and the powertrain's drive speeds (each side's, or the wheel speed's)
        drive = (["peripheral_speed_left", "peripheral_speed_right"] if vehicle.powertrain.steering_drive
                 else ["peripheral_speed"])
        roll = ["roll_angle", "roll_rate"]
        lag = [f"lateral_slip_{c}" for c in model.contact_names]  # the contacts' relaxation (axles.relaxation_length)
        if vehicle.axles.longitudinal_relaxation_length is not None:  # the tracks': lateral, then longitudinal
            lag += [f"longitudinal_slip_{c}" for c in model.contact_names]
        assert model.state_names == [v.name for v in hull.STATES] + roll + lag + drive
        per_contact = [f"{v.name}_{c}" for c in model.contact_names for v in contacts.OUTPUTS
                       if f"{v.name}_{c}" in model.output_names]
        declared = per_contact + [v.name for v in hull.OUTPUTS] + [v.name for v in model.trim_form.unknowns]
        # then the parts' states and the outputs of the parts the vehicle file switches on: the roll
        # model's, the powertrain's, the steering lock's
        rolling = ["roll_gradient", "load_transfer_ratio",
                   *[f"load_transfer_ratio_{i + 1}" for i in range(vehicle.axle_count)],
                   "rollover_threshold", "static_stability_factor", "rollover_margin"]
        powertrain = ["engine_power", "engine_power_margin", "peripheral_speed_margin_left",
                      "peripheral_speed_margin_right", "drive_power_fraction"]
        powertrain += ["steering_drive_power", "steering_drive_margin"] if vehicle.powertrain.steering_drive else []
        lock = [f"steer_lock_margin_1{side}" for side in "LR"] if vehicle.axles.max_steer_angle else []
        assert model.output_names == declared + roll + lag + drive + rolling + powertrain + lock
        part_units = {"engine_power": "W", "steering_drive_power": "W", **{name: "rad" for name in lock},
                      **{name: "m/s" for name in drive}, "roll_angle": "rad", "roll_rate": "rad/s",
                      "roll_gradient": "rad s^2/m", "rollover_threshold": "g", **{name: "-" for name in lag}}
        for name, unit in model.output_units.items():
            label, _, contact = name.rpartition("_")
            if name in roll + lag + drive + rolling + powertrain + lock:
                assert unit == part_units.get(name, "-"), name
            elif contact in model.contact_names:
                assert unit == next(v.unit for v in contacts.OUTPUTS if v.name == label)
            elif name == "steering_input":
                assert unit == vehicle.steering_kind.unit
            else:
                expected = [v.unit for v in (*hull.OUTPUTS, *model.trim_form.unknowns) if v.name == name]
                assert [unit] == expected, name
        assert model.trim_layout.split_names == [v.name for v in model.trim_form.unknowns]
