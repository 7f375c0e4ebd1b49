"""Drivelines of the Ackermann-steered vehicle (issue 8): the ``driveline`` key, the open
differential's equal torque in trims and transients, symmetry, the linear limit (the study: tests/test_analysis.py, on the quick findings run)."""

import dataclasses
import json
import math
import tomllib
from importlib import resources

import casadi as ca
import numpy as np
import pytest

from conftest import free_rolling_stiffness
from handling import SpecificationError, VehicleError, VehicleModel, load_vehicle
from handling.model import ModelOptions
from handling.simulate import Constant, Simulator, Step
from handling.trim import Trimmer
from handling.vehicle import vehicle_from_dict
from thesis_vehicles import thesis


def shipped_dict(name):
    return tomllib.loads((resources.files("handling.vehicle") / "shipped" / f"{name}.toml").read_text())


def open_aswv():
    return dataclasses.replace(thesis("aswv"), driveline="open")


@pytest.fixture(scope="module")
def open_model():
    return VehicleModel(open_aswv())


@pytest.fixture(scope="module")
def trimmers(open_model, models):
    return {"open": Trimmer(open_model.vehicle, model=open_model),
            "locked": Trimmer(thesis("aswv"))}


# ------------------------------------------------------------------------ the vehicle-file key
def test_locked_is_the_default_and_both_values_load_and_round_trip():
    aswv = load_vehicle("aswv")
    assert aswv.driveline == "locked"
    data = shipped_dict("aswv")
    assert "driveline" not in data                       # the shipped file relies on the default
    assert vehicle_from_dict(dict(data, driveline="locked")) == aswv
    opened = vehicle_from_dict(dict(data, driveline="open"))
    assert opened.driveline == "open" and opened != aswv
    for vehicle in (aswv, opened):
        dumped = vehicle.to_dict()
        assert dumped["driveline"] == vehicle.driveline
        assert vehicle_from_dict(json.loads(json.dumps(dumped))) == vehicle
    for name in ("sswv", "6rwtv", "8rwtv", "10rwtv"):
        skid = load_vehicle(name)
        assert skid.driveline is None and "driveline" not in skid.to_dict()
        assert vehicle_from_dict(skid.to_dict()) == skid


BAD = [
    # (description, vehicle, value)
    ("unknown driveline", "aswv", "limited-slip"),
    ("capitalised", "aswv", "Open"),
    ("a number", "aswv", 1),
    ("a boolean", "aswv", True),
    ("a list", "aswv", ["open"]),
    ("open on a tracked vehicle", "8rwtv", "open"),
    ("locked on a tracked vehicle", "6rwtv", "locked"),
    ("open on the skid-steered wheeled vehicle", "sswv", "open"),
    ("locked on the skid-steered wheeled vehicle", "sswv", "locked"),
]


@pytest.mark.parametrize("description,name,value", BAD, ids=[b[0] for b in BAD])
def test_bad_driveline_names_the_key(description, name, value):
    data = dict(shipped_dict(name), driveline=value)
    with pytest.raises(VehicleError) as info:
        vehicle_from_dict(data, source="bad.toml")
    assert info.value.key == "driveline"
    assert "'driveline'" in str(info.value) and "bad.toml" in str(info.value)


def test_replace_validates_the_driveline_again():
    with pytest.raises(VehicleError) as info:
        dataclasses.replace(thesis("aswv"), driveline="viscous")
    assert info.value.key == "driveline"
    with pytest.raises(VehicleError) as info:
        dataclasses.replace(thesis("10rwtv"), driveline="open")
    assert info.value.key == "driveline" and "skid" in str(info.value)


def test_the_driveline_is_part_of_the_model_structure(models, open_model):
    assert open_model.structure != models["aswv"].structure
    with pytest.raises(SpecificationError, match="driveline"):
        models["aswv"].parameters(open_aswv())
    assert "differential_1" in open_model.output_names and "differential_1" not in models["aswv"].output_names


# ------------------------------------------------------------------------ equal torque
def torque_residual(outputs, n=3):
    """Largest |F_x,L − F_x,R| per axle over the larger wheel load of that axle."""
    return max(abs(outputs[f"Fx_{i}L"] - outputs[f"Fx_{i}R"]) / max(outputs[f"Fz_{i}L"], outputs[f"Fz_{i}R"])
               for i in range(1, n + 1))


def friction_use(outputs, n=3, limit=0.94 * 0.8):
    return max(math.hypot(outputs[f"Fx_{c}"], outputs[f"Fy_{c}"]) / (limit * outputs[f"Fz_{c}"])
               for c in (f"{i}{s}" for i in range(1, n + 1) for s in "LR"))


def near_limit_trims(trimmer):
    """Steady states on the edge of what the ground gives, from a steer sweep and from a
    continuation that could not be completed."""
    results = []
    guess = None
    for delta in np.arange(2.0, 26.1, 2.0):          # 10 m/s: the curvature peaks near 25 deg
        res = trimmer.solve(guess=guess, steer_angle=math.radians(delta), wheel_speed=10.4).check()
        guess = np.concatenate([res.x[:3], res.u])
    results.append(res)
    failed = trimmer.solve(radius=15.0, speed=10.0)
    assert not failed.success and failed.closest is not None
    results.append(failed.closest)
    return results


def test_open_differentials_give_equal_torque_at_every_trim(trimmers):
    trimmer = trimmers["open"]
    results = [trimmer.solve(radius=r, speed=v).check() for r, v in
               ((100.0, 7.0), (15.0, 7.0), (50.0, 12.0), (-30.0, 5.0), (1000.0, 15.0), (8.0, 3.0))]
    edge = near_limit_trims(trimmer)
    assert min(friction_use(res.outputs) for res in edge) > 0.98     # a tyre at its friction limit
    for res in results + edge:
        out = res.outputs
        assert res.residual < 1e-9
        assert torque_residual(out) < 1e-9
        assert out["torque_left"] == pytest.approx(out["torque_right"], rel=1e-9, abs=1e-10)
        for i in (1, 2, 3):
            # the axle's mean peripheral speed is the wheel-speed input
            assert 0.5 * (out[f"Vp_{i}L"] + out[f"Vp_{i}R"]) == pytest.approx(res.inputs["wheel_speed"], abs=1e-12)
            assert out[f"Vp_{i}R"] - out[f"Vp_{i}L"] == pytest.approx(2 * out[f"differential_{i}"], abs=1e-12)
    # the locked drive does not: its inner and outer wheels pull differently
    locked = trimmers["locked"].solve(radius=100.0, speed=7.0).check()
    assert torque_residual(locked.outputs) > 1e-3
    assert len({round(locked.outputs[f"Vp_{c}"], 12) for c in ("1L", "1R", "2L", "2R", "3L", "3R")}) == 1


def test_the_trims_with_speed_differences_as_unknowns_are_roots_of_the_model_graph(trimmers, open_model):
    """The batched trim solves the open differentials' speed differences as unknowns beside the
    equilibrium (``split_residual``); the model graph solves them inside (unrolled iterations). A
    root of one is a root of the other: at every batched trim the model graph's own residual
    vanishes, its outputs are the trim's, and its speed differences are the trim's."""
    from handling.trim.residual import trim_residual

    trimmer = trimmers["open"]
    batch = trimmer.grid(radius=[-30.0, 15.0, 50.0, 100.0, math.inf], speed=[2.0, 5.0, 9.0, 14.0])
    assert batch.success.sum() >= 15 and set(batch.solved_by[batch.success]) == {"batch"}
    residual = trim_residual(open_model, batch.spec.keys)
    for k in np.flatnonzero(batch.success):
        w = batch.w[:, k]
        q = np.concatenate([batch.spec.values[:, k], trimmer.p])
        # the unrolled graph's own residual at the batched root: rounding level (measured 5e-15)
        assert np.max(np.abs(np.array(residual(w, q)))) < 1e-13
        y = np.array(open_model.outputs(np.array([*w[:3], 0, 0, 0]), w[3:], trimmer.p)).ravel()
        assert np.allclose(y, batch.y[:, k], rtol=5e-12, atol=1e-12)  # measured 4e-13 of the value


def test_equal_torque_holds_through_a_transient(open_model, trimmers):
    start = trimmers["open"].solve(radius=100.0, speed=7.0).check()
    sim = Simulator(open_model.vehicle, model=open_model)
    delta, wheel = start.inputs["steer_angle"], start.inputs["wheel_speed"]
    result = sim.run({"steer_angle": Step(delta, delta + 0.05, 0.5), "wheel_speed": Constant(wheel)},
                     6.0, start).check()
    out = result.outputs
    assert np.max(np.abs(result.states["r"] - start.yaw_rate)) > 0.03     # a real manoeuvre
    for i in (1, 2, 3):
        gap = np.abs(out[f"Fx_{i}L"] - out[f"Fx_{i}R"]) / np.maximum(out[f"Fz_{i}L"], out[f"Fz_{i}R"])
        assert np.max(gap) < 1e-9
    # it settles on the steady state of the new inputs
    final = trimmers["open"].solve(steer_angle=delta + 0.05, wheel_speed=wheel).check()
    assert result.final("r") == pytest.approx(final.yaw_rate, rel=1e-11)  # settled: the transient has decayed


def test_equal_torque_over_random_states_and_the_load_loop_is_solved(open_model):
    model, rng = open_model, np.random.default_rng(8)
    weight = model.vehicle.weight
    for _ in range(40):
        x = np.array([rng.uniform(0.5, 15), rng.uniform(-0.5, 0.5), rng.uniform(-0.6, 0.6), 0, 0, 0])
        u_in = np.array([rng.uniform(-0.6, 0.6), x[0] * rng.uniform(0.7, 1.5)])
        out = model.output_dict(model.outputs(x, u_in, model.p))
        if out["lift_off"]:
            continue
        assert torque_residual(out) < 1e-9
        a = np.array(model.accelerations(x, u_in, model.p)).ravel()
        assert np.max(np.abs(np.array(model.load_loop(a, x, u_in, model.p)).ravel())) < 1e-9 * weight
    # one step per solve does not converge in a hard state (wheel spin at 4 m/s, 28 deg of
    # steer), the default does
    crude = VehicleModel(open_aswv(), ModelOptions(differential_iterations=1))
    x, u_in = np.array([4.24, 0.374, -0.073, 0, 0, 0]), np.array([-0.495, 2.977])
    assert torque_residual(crude.output_dict(crude.outputs(x, u_in, crude.p))) > 1e-3
    assert torque_residual(model.output_dict(model.outputs(x, u_in, model.p))) < 1e-9


def test_jacobian_of_the_open_model_agrees_with_finite_differences(open_model):
    model = open_model
    z = ca.SX.sym("z", 8)
    jac = ca.Function("jac_open", [z], [ca.jacobian(model.f(z[:6], z[6:], model.p), z)])
    point = np.array([7.0, -0.1, 0.12, 3.0, -2.0, 0.4, 0.09, 7.2])
    exact = np.array(jac(point))
    numeric = np.zeros_like(exact)
    for k in range(8):
        h = 1e-6 * max(1.0, abs(point[k]))
        up, down = point.copy(), point.copy()
        up[k] += h
        down[k] -= h
        numeric[:, k] = (np.array(model.f(up[:6], up[6:], model.p)) - np.array(model.f(down[:6], down[6:], model.p))
                         ).ravel() / (2 * h)
    # central differences (h = 1e-6) are the looser side: tolerances about 20x their measured error
    assert np.allclose(exact, numeric, rtol=4e-9, atol=4e-10 * np.max(np.abs(exact)))


# ------------------------------------------------------------------------ symmetry
def test_straight_driving_splits_nothing_and_mirrored_turns_mirror_the_split(open_model, trimmers):
    model = open_model
    for speed in (3.0, 10.0):
        out = model.output_dict(model.outputs(np.array([speed, 0, 0, 0, 0, 0]), np.array([0.0, speed * 1.01]),
                                              model.p))
        for i in (1, 2, 3):
            assert out[f"differential_{i}"] == 0.0
            assert out[f"Vp_{i}L"] == out[f"Vp_{i}R"] == speed * 1.01
    left = trimmers["open"].solve(radius=40.0, speed=8.0).check()
    right = trimmers["open"].solve(radius=-40.0, speed=8.0).check()
    assert right.steering_input == pytest.approx(-left.steering_input, rel=1e-9)
    for i in (1, 2, 3):
        d = left.outputs[f"differential_{i}"]
        assert d > 0.05                                     # the outer (right) wheel turns faster
        assert right.outputs[f"differential_{i}"] == pytest.approx(-d, rel=1e-9)
        assert right.outputs[f"Vp_{i}L"] == pytest.approx(left.outputs[f"Vp_{i}R"], rel=1e-12)
        assert right.outputs[f"Fx_{i}L"] == pytest.approx(left.outputs[f"Fx_{i}R"], rel=1e-9)


# ------------------------------------------------------------------------ the linear limit
def linear_ackermann(vehicle, radius, speed, yaw_damping):
    """Steer angle of the linear n-axle model (docs/design.md §6), axle 1 steered, linearised about
    straight driving at the drive slip s0 that overcomes the rolling resistance and drag.

    Derivation. Straight, every wheel runs at slip s0 with 2n·peak·μ·F_z(1 − e^(−E s0)) =
    m g (f_r + k_r V) + ½ρ A C_d V², F_z = m g/(2n). About it the flexible pad (thesis 2.9) gives
    per wheel the lateral (secant) stiffness k_y = peak μ F_z (1 − e^(−E s0))/s0 and the
    longitudinal (tangent) stiffness k_x = peak μ F_z E e^(−E s0); the lateral slip is
    s_y = v_w/V_p = (1 − s0) v_w/u. With a = 1 − s0, C = 2n k_y, S = 2k_y Σx_i, Q = 2k_y Σx_i²,
    P = 2k_y, Rk = 2k_y x_1 and the front axle's traction F_x0 = 2 peak μ F_z (1 − e^(−E s0)),
    whose lateral component is F_x0 δ, the lateral and yaw balances of a steady turn
    (r = u/R, v the lateral velocity) read

        (aP + F_x0) δ − aC v/u = m u r + aS r/u,
        (aRk + x_1 F_x0) δ − aS v/u = a Q_d r/u.

    Locked drive: both wheels of an axle have V_p = V_w, but their ground speeds differ by r t,
    so s_x,L − s_x,R = a r t/u and the longitudinal forces give the yaw moment
    −(t/2) Σ(F_x,L − F_x,R) = −K_x a r t²/(2u), K_x = n k_x (one side): Q_d = Q_eff = Q + K_x t²/2.
    Open differentials: F_x,L = F_x,R on every axle, no such moment: Q_d = Q.
    """
    n = vehicle.axle_count
    m = vehicle.hull.mass
    t, x = vehicle.hull.track_width, np.array(vehicle.axles.positions)
    mu, peak, shape = vehicle.ground.friction, vehicle.ground.peak[0], vehicle.ground.shape[0]
    s0, fz, k_y, k_x = free_rolling_stiffness(vehicle, speed)
    C, S, Q = 2 * n * k_y, 2 * k_y * x.sum(), 2 * k_y * (x ** 2).sum()
    P, Rk = 2 * k_y, 2 * k_y * x[0]
    q_d = Q + n * k_x * t ** 2 / 2 if yaw_damping else Q
    fx0 = 2 * peak * mu * fz * (1 - math.exp(-shape * s0))
    a, u = 1 - s0, speed
    r = u / radius
    matrix = np.array([[a * P + fx0, -a * C / u], [a * Rk + x[0] * fx0, -a * S / u]])
    rhs = np.array([m * u * r + a * S * r / u, a * q_d * r / u])
    return float(np.linalg.solve(matrix, rhs)[0])


def test_linear_regime_open_matches_q_and_locked_needs_q_eff(trimmers):
    for radius, speed in ((2000.0, 1.0), (5000.0, 2.0)):
        opened = trimmers["open"].solve(radius=radius, speed=speed).check().steering_input
        locked = trimmers["locked"].solve(radius=radius, speed=speed).check().steering_input
        vehicle = trimmers["open"].vehicle
        with_q = linear_ackermann(vehicle, radius, speed, yaw_damping=False)
        with_q_eff = linear_ackermann(vehicle, radius, speed, yaw_damping=True)
        assert opened == pytest.approx(with_q, rel=0.01)
        assert locked == pytest.approx(with_q_eff, rel=0.01)
        assert with_q_eff > 1.5 * with_q                 # the yaw damping is no small correction
        assert opened < 0.7 * locked


def test_open_differentials_need_less_steer_and_reach_tighter_at_low_speed(trimmers):
    opened = trimmers["open"].solve(radius=100.0, speed=7.0).check()
    locked = trimmers["locked"].solve(radius=100.0, speed=7.0).check()
    assert opened.steering_input < locked.steering_input
    # 12 m at 3 m/s: held with open differentials well below the steer-angle limit, while the
    # locked drive needs more than twice the steer
    tight_open = trimmers["open"].solve(radius=12.0, speed=3.0).check()
    tight_locked = trimmers["locked"].solve(radius=12.5, speed=3.0).check()
    assert tight_open.steering_input < 0.5 * tight_locked.steering_input


LAW_PARAMETERS = {
    "linear": dict(longitudinal_stiffness=8.0, lateral_stiffness=8.0),
    "coulomb": dict(friction=0.8, smoothing_slip=0.01),
    "tanh": dict(friction=0.8, slip_threshold=0.3, slip_angle_threshold=math.radians(30.0), peak=0.94),
    "kitano": dict(coefficient=0.75, exponent=10.7),
    "magic_formula": dict(friction=0.8, stiffness_factor_x=10.0, shape_factor_x=1.65, peak_factor_x=1.0,
                          curvature_factor_x=0.0, stiffness_factor_y=8.0, shape_factor_y=1.3, peak_factor_y=1.0,
                          curvature_factor_y=-1.0),
}


@pytest.mark.parametrize("law", sorted(LAW_PARAMETERS))
def test_equal_torque_with_every_force_law(law):
    from handling.vehicle import Ground

    ground = Ground(law=law, rolling_resistance=0.02, rolling_resistance_speed=0.001, **LAW_PARAMETERS[law])
    vehicle = dataclasses.replace(open_aswv(), ground=ground)
    result = Trimmer(vehicle).solve(radius=30.0, speed=7.0).check()
    assert torque_residual(result.outputs) < 1e-9
    assert result.outputs["differential_3"] > 0.1
