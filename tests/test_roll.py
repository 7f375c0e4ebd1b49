"""The sprung mass in roll (handling.model.roll): the steady roll angle and the load transfer against
the closed forms of a single roll axis, the rigid limit, the rollover threshold on a side slope at
rest, the rollover margin through every door, the roll modes against finite differences, and a
lane change with a lifted wheel simulated to its end."""

import dataclasses
import json
import math

import numpy as np
import pytest

from handling import VehicleModel, load_vehicle, sweep
from handling.batch import batch_trim
from handling.cli import main
from handling.errors import VehicleError
from handling.limits import limits
from handling.model.linearise import linearise
from handling.trim import Trimmer
from handling.vehicle import vehicle_from_dict, vehicle_toml
from thesis_vehicles import thesis


def rolling(name="aswv", **changes):
    """The thesis's vehicle (no powertrain) on the shipped suspensions in roll, with ``changes``."""
    return dataclasses.replace(thesis(name), suspension=dataclasses.replace(load_vehicle(name).suspension, **changes))


def roll_axis(vehicle):
    """The single roll axis of a vehicle whose axles share one roll-centre height, written out:
    m_s = m − Σ m_u, h_s from m h = m_s h_s + Σ m_u r_w, h' = h_s − h_rc, K = Σ (½ k t² + K_arb),
    and each axle's transfer arm G_i = (m/n − m_u,i) h_rc + m_u,i r_w (the CG centred, equal
    springs: every axle carries m/n)."""
    s, hull, n = vehicle.suspension, vehicle.hull, vehicle.axle_count
    assert len(set(s.roll_centre_height)) == 1 and len(set(vehicle.axles.suspension_stiffness)) == 1
    m, h, t, r_w = hull.mass, hull.cg_height, hull.track_width, vehicle.axles.rolling_radius
    sprung = m - sum(s.unsprung_mass)
    sprung_height = (m * h - sum(s.unsprung_mass) * r_w) / sprung
    arm = sprung_height - s.roll_centre_height[0]
    stiffness = [0.5 * k * t * t + k_arb for k, k_arb in zip(vehicle.axles.suspension_stiffness, s.anti_roll_stiffness)]
    arms = [(m / n - m_u) * s.roll_centre_height[0] + m_u * r_w for m_u in s.unsprung_mass]
    return sprung, arm, stiffness, arms


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_the_steady_roll_angle_and_each_axle_s_transfer_are_the_single_roll_axis_s(name):
    """φ = m_s a_y h'/(K_φ − m_s g h') (Gillespie ch. 7) and t ΔF_i = K_i φ + G_i a_y per axle, at a
    trim on level ground with every wheel down."""
    vehicle = rolling(name)
    result = Trimmer(vehicle).solve(radius=60.0, speed=10.0).check()
    out = result.outputs
    sprung, arm, stiffness, arms = roll_axis(vehicle)
    g, a_y, t = vehicle.environment.gravity, out["lateral_acceleration"], vehicle.hull.track_width
    angle = sprung * a_y * arm / (sum(stiffness) - sprung * g * arm)
    assert out["roll_angle"] == pytest.approx(angle, rel=1e-12) and out["roll_rate"] == 0.0
    assert out["roll_gradient"] == pytest.approx(sprung * arm / (sum(stiffness) - sprung * g * arm), rel=1e-12)
    for i in range(vehicle.axle_count):
        transfer = 0.5 * (out[f"Fz_{i + 1}R"] - out[f"Fz_{i + 1}L"])
        assert transfer == pytest.approx((stiffness[i] * angle + arms[i] * a_y) / t, rel=1e-10)
    # the whole vehicle's roll balance: Σ t ΔF_i = m h a_y + m_s g h' φ (the sprung mass's CG moves out)
    total = sum(0.5 * t * (out[f"Fz_{i + 1}R"] - out[f"Fz_{i + 1}L"]) for i in range(vehicle.axle_count))
    m, h = vehicle.hull.mass, vehicle.hull.cg_height
    assert total == pytest.approx(m * h * a_y + sprung * g * arm * angle, rel=1e-10)
    # a mirror turn rolls the other way by as much
    mirror = Trimmer(vehicle).solve(radius=-60.0, speed=10.0).check()
    assert mirror.outputs["roll_angle"] == pytest.approx(-angle, rel=1e-9)


def test_stiff_suspensions_with_the_roll_centres_at_the_ground_converge_to_the_rigid_transfer():
    """K_arb → ∞, h_rc = 0, no unsprung mass: every load tends to the thesis's rigid transfer
    m a_y h/t shared by the springs, the error falling as 1/K (the sprung mass's CG moves out by
    h φ, φ = m h a/(K − m g h)); the LTR to 2 m a_y h/(t m g)."""
    rigid = Trimmer(thesis("aswv")).solve(radius=60.0, speed=10.0).check()
    errors = []
    for stiffness in (1e9, 1e10, 1e11):
        vehicle = rolling("aswv", anti_roll_stiffness=stiffness, roll_centre_height=0.0, unsprung_mass=0.0)
        result = Trimmer(vehicle).solve(radius=60.0, speed=10.0).check()
        errors.append(max(abs(result.outputs[f"Fz_{c}"] / rigid.outputs[f"Fz_{c}"] - 1)
                          for c in ("1L", "1R", "2L", "2R", "3L", "3R")))
        assert result.steering_input == pytest.approx(rigid.steering_input, rel=10 * errors[-1] + 1e-12)
    assert errors[2] < 1e-6 and errors[0] / errors[1] == pytest.approx(10, rel=0.05)
    assert errors[1] / errors[2] == pytest.approx(10, rel=0.05)
    # the LTR: 2 a_y h/(t g), and the last stiffness's 1/K part written out: m g h φ more, φ = m h a/(K − m g h)
    hull, springs = thesis("aswv").hull, thesis("aswv").axles.suspension_stiffness
    ltr = 2 * rigid.outputs["lateral_acceleration"] * hull.cg_height / (hull.track_width * 9.81)
    total = sum(0.5 * k * hull.track_width ** 2 + stiffness for k in springs)
    weight_moment = hull.mass * 9.81 * hull.cg_height
    assert result.outputs["load_transfer_ratio"] == pytest.approx(ltr, rel=2e-6)
    assert result.outputs["load_transfer_ratio"] == pytest.approx(ltr * total / (total - weight_moment), rel=1e-8)


def _across_slope(vehicle, slope, speed=1.0):
    """The trim of ``vehicle`` driving straight and slowly across the cross slope ``slope`` (rad):
    at rest but for the creep that lets the ground hold it against the slope."""
    vehicle = dataclasses.replace(vehicle, environment=dataclasses.replace(vehicle.environment, cross_slope=slope))
    return Trimmer(vehicle).solve(radius=math.inf, speed=speed)


def _tipping_slope(vehicle, stiffness):
    """The cross slope at which the equal stations of ``vehicle`` all lift at once, written out: with
    a = g sin θ and g_n = g cos θ, the whole vehicle's roll balance at lift-off m g_n t/2 = m h a +
    m_s g_n h' φ, φ = m_s h' a/(K − m_s g_n h'): tan θ = (t/2)/(h + m_s² g cos θ h'²/(m (K − m_s g cos θ h')))
    (Gillespie ch. 9's roll compliance), solved by fixed point."""
    sprung, arm, _, _ = roll_axis(vehicle)
    hull, g = vehicle.hull, vehicle.environment.gravity
    theta = 0.6
    for _ in range(80):
        compliance = sprung ** 2 * g * math.cos(theta) * arm ** 2 / (
            hull.mass * (stiffness - sprung * g * math.cos(theta) * arm))
        theta = math.atan(0.5 * hull.track_width / (hull.cg_height + compliance))
    return theta


def test_across_a_side_slope_a_rigid_vehicle_tips_at_t_over_2h_and_a_compliant_one_earlier():
    """Driving slowly across a side slope (the CG at 1.8 m, μ = 1.2, so that it tips before it
    slides): 0.2 % below the tipping slope of the closed form the trim holds with the uphill wheels
    nearly unloaded, 0.2 % above it fails with rollover. Rigid suspensions tip at tan θ = t/(2h)
    (the static stability factor), the shipped 8RWTV's torsion bars earlier."""
    hull = dataclasses.replace(thesis("8rwtv").hull, cg_height=1.8)
    for changes in ({"anti_roll_stiffness": 1e13, "unsprung_mass": 0.0}, {}):
        vehicle = dataclasses.replace(rolling("8rwtv", **changes), hull=hull,
                                      ground=dataclasses.replace(thesis("8rwtv").ground, friction=1.2))
        _, _, stiffness, _ = roll_axis(vehicle)
        theta = _tipping_slope(vehicle, sum(stiffness))
        if changes:
            assert math.tan(theta) == pytest.approx(hull.track_width / (2 * hull.cg_height), rel=1e-5)
        else:
            assert math.tan(theta) < 0.98 * hull.track_width / (2 * hull.cg_height)
        inside, outside = _across_slope(vehicle, 0.998 * theta), _across_slope(vehicle, 1.002 * theta)
        assert inside.success and outside.reason == "rollover", (inside.message, outside.message)
        # the margin (a* − a_s)/g at the slope θ₁: the same balance, a* = (m g_n t/2)/(m h + m_s² g_n h'²/(K − m_s g_n h'))
        g, slope = vehicle.environment.gravity, 0.998 * theta
        sprung, arm, _, _ = roll_axis(vehicle)
        normal = g * math.cos(slope)
        threshold = (0.5 * hull.mass * normal * hull.track_width) / (
            hull.mass * hull.cg_height + sprung ** 2 * normal * arm ** 2 / (sum(stiffness) - sprung * normal * arm))
        # the threshold a* = g (margin) + a_s, to the 1 m/s of creep (its drag pitches load between the stations)
        assert g * inside.outputs["rollover_margin"] + g * math.sin(slope) == pytest.approx(threshold, rel=1e-5)
        assert inside.outputs["load_transfer_ratio"] > 0.99 and inside.outputs["roll_angle"] > 0  # downhill: right


def test_the_rollover_threshold_is_the_largest_steady_lateral_force_of_the_roll_balance():
    """Sequential lift-off (the ASWV's front anti-roll bar lifts its front inner wheel first): the
    threshold output equals the largest a_s for which the sprung mass's piecewise-linear roll
    balance Σ sat(K_i φ + G_i a, W_i t) − G a = m_s h' (a + g φ) has a roll angle, found here by
    brute force over φ and bisection over a."""
    vehicle = rolling("aswv")
    out = Trimmer(vehicle).solve(radius=math.inf, speed=1e-3).check().outputs
    sprung, arm, stiffness, arms = roll_axis(vehicle)
    m, g, t = vehicle.hull.mass, vehicle.environment.gravity, vehicle.hull.track_width
    capacity = [m * g / 6 * t] * 3  # every wheel carries m g/6 at rest
    angles = np.linspace(0.0, 0.3, 300_001)

    def holds(a):
        moments = sum(np.clip(k * angles + arm_i * a, -c, c) for k, arm_i, c in zip(stiffness, arms, capacity))
        return np.max(moments - sum(arms) * a - sprung * arm * (a + g * angles)) >= 0

    low, high = 0.0, 2 * g
    for _ in range(60):
        low, high = ((low + high) / 2, high) if holds((low + high) / 2) else (low, (low + high) / 2)
    assert out["rollover_threshold"] * g == pytest.approx(low, rel=1e-5)
    assert out["static_stability_factor"] == pytest.approx(t / (2 * vehicle.hull.cg_height), rel=1e-15)
    assert out["rollover_threshold"] < out["static_stability_factor"]


def high_cg(name="aswv"):
    """A vehicle that rolls over before it slides: the CG at 1.7 m on a ground of μ = 1.2."""
    vehicle = rolling(name)
    return dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, cg_height=1.7),
                               ground=dataclasses.replace(vehicle.ground, friction=1.2))


def test_a_turn_just_inside_rollover_holds_with_a_lifted_wheel_and_just_outside_fails_through_every_door(
        tmp_path, capsys):
    """On 30 m: the fastest steady speed ends at rollover (limits: limited_by rollover); 0.2 % slower
    is a steady state with the front inner wheel lifted and a margin left, 0.2 % faster fails with
    ``rollover`` — the same in the single trim, the batch, a sweep row and the command's JSON."""
    vehicle = high_cg()
    point = limits(vehicle, radii=[30.0]).points[0]
    assert point.limited_by == "rollover"
    speeds = [0.998 * point.speed, 1.002 * point.speed]
    trimmer = Trimmer(vehicle)
    single = [trimmer.solve(radius=30.0, speed=v) for v in speeds]
    assert single[0].success and 0 < single[0].outputs["rollover_margin"] < 0.01
    assert single[0].outputs["Fz_1L"] == 0.0 and single[0].outputs["Fz_3L"] > 0  # one wheel up, carried
    assert single[0].to_dict()["lifted_contacts"][0] == "1L"
    assert single[1].reason == "rollover" and "rollover threshold" in single[1].message
    batch = batch_trim(vehicle, radius=[30.0], speed=speeds)
    assert list(batch.reasons) == ["ok", "rollover"] and batch.messages[1] == single[1].message
    path = tmp_path / "high.toml"
    path.write_text(vehicle_toml(vehicle))
    sweep.run_sweep({"vehicle": str(path), "points": {"radius": [30.0], "speed": speeds},
                     "outputs": ["steering_input", "roll_angle", "load_transfer_ratio"]}, tmp_path / "out",
                    progress=False)
    rows = sweep.read_results(tmp_path / "out").to_pylist()
    assert [r["reason"] for r in rows] == ["ok", "rollover"]
    assert rows[0]["roll_angle"] == pytest.approx(single[0].outputs["roll_angle"], rel=1e-9)
    assert main(["trim", "--vehicle", str(path), "--radius", "30", "--speed", ",".join(map(repr, speeds)),
                 "--json"]) == 1
    records = json.loads(capsys.readouterr().out)
    assert [r["reason"] for r in records] == ["ok", "rollover"]
    assert records[0]["load_transfer_ratio"] == pytest.approx(single[0].outputs["load_transfer_ratio"], rel=1e-9)
    # the thesis's rigid transfer refuses the same turn already at the first wheel's lift-off
    assert Trimmer(vehicle.without_suspension()).solve(radius=30.0, speed=speeds[0]).reason == "lift_off"


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_the_roll_modes_are_the_finite_difference_jacobian_s(name):
    """The linearisation keeps (u, v, r, φ, φ̇): its eigenvalues equal those of a central-difference
    Jacobian of f at the trim, and a lightly damped roll pair is among them (ω near √((K − m_s g h')/I))."""
    vehicle = rolling(name)
    model = VehicleModel(vehicle)
    result = Trimmer(vehicle).solve(radius=60.0, speed=10.0).check()
    lin = linearise(model, result.x, result.u)
    rows = [model.state_names.index(s) for s in model.linear_state_names]
    x0 = np.array(model.steady_state(result.x, result.u, model.p)).ravel()
    jac = np.zeros((len(rows), len(rows)))
    for j, k in enumerate(rows):
        h = 1e-6 * max(1.0, abs(x0[k]))
        plus, minus = x0.copy(), x0.copy()
        plus[k] += h
        minus[k] -= h
        jac[:, j] = (np.array(model.f(plus, result.u, model.p)).ravel()[rows]
                     - np.array(model.f(minus, result.u, model.p)).ravel()[rows]) / (2 * h)
    exact = np.sort_complex(np.linalg.eigvals(lin.A))
    assert np.allclose(np.sort_complex(np.linalg.eigvals(jac)), exact, rtol=1e-5, atol=1e-6)
    sprung, arm, stiffness, _ = roll_axis(vehicle)
    inertia = vehicle.suspension.roll_inertia + sprung * arm ** 2
    natural = math.sqrt((sum(stiffness) - sprung * 9.81 * arm) / inertia)
    roll = [mode for mode in exact if mode.imag > 0 and abs(abs(mode) / natural - 1) < 0.05]
    assert len(roll) == 1 and roll[0].real < 0


def test_a_lane_change_with_a_wheel_in_the_air_is_simulated_to_the_end():
    """The high-CG ASWV in the ISO 3888-2 obstacle avoidance at 11 m/s: the front wheels lift in
    turn (the rigid transfer stops the run at the first), the run goes to the end with max_ltr < 1
    under metrics; at 11.5 m/s it rolls over (LTR = 1), and the run stops there, saying so."""
    from handling.simulate import courses, follow

    vehicle = high_cg()
    course = courses.iso3888_2(vehicle.hull.overall_width)
    run = follow(vehicle, course, 11.0)
    assert run.success, run.message
    assert 0.9 < run.metrics["max_ltr"] < 1.0 and {lift["contact"] for lift in run.metrics["wheel_lift"]} >= {"1L"}
    assert run.metrics["max_roll_angle"] == pytest.approx(np.max(np.abs(run.states["roll_angle"])), rel=1e-15)
    assert run.metrics["max_ltr"] == pytest.approx(np.max(np.abs(run.outputs["load_transfer_ratio"])), rel=1e-15)
    assert all(lift["duration"] > 0 for lift in run.metrics["wheel_lift"])
    rigid = follow(vehicle.without_suspension(), course, 11.0)
    assert not rigid.success and "lift-off" in rigid.message and rigid.t[-1] < run.t[-1]
    over = follow(vehicle, course, 11.5)
    assert not over.success and "rollover" in over.message and over.metrics["max_ltr"] == pytest.approx(1.0, abs=1e-9)


def test_the_suspension_table_loads_round_trips_and_names_a_bad_key():
    data = load_vehicle("aswv").to_dict()
    assert vehicle_from_dict(data) == load_vehicle("aswv")
    for key, value, needle in (("roll_centre_height", -0.1, "at or above the ground"),
                               ("unsprung_mass", [900.0, 900.0], "has 2 values for 3 axles"),
                               ("roll_steer", 2.0, "rad/rad"), ("nonsense", 1.0, "unknown key")):
        bad = dict(data, suspension={**data["suspension"], key: value})
        with pytest.raises(VehicleError, match=needle) as info:
            vehicle_from_dict(bad, "bad.toml")
        assert info.value.key == f"suspension.{key}"
    tracked = load_vehicle("8rwtv").to_dict()
    with pytest.raises(VehicleError, match="wheels steer"):
        vehicle_from_dict(dict(tracked, suspension={**tracked["suspension"], "roll_steer": 0.1}))
    missing = dict(data, suspension={k: v for k, v in data["suspension"].items() if k != "roll_inertia"})
    with pytest.raises(VehicleError, match="missing"):
        vehicle_from_dict(missing)


def test_the_ground_is_a_plane_whose_slope_turns_with_the_heading():
    """On a 10° grade, heading 90° to the left the vehicle stands across the slope with its right side
    higher: its model outputs equal those of the vehicle on a −10° cross slope at ψ = 0; the normal
    weight m g cos θ_b cos θ_c,b is the same at every heading (the plane's normal does not turn)."""
    from handling.model import physics

    base = rolling("8rwtv")
    on_grade = dataclasses.replace(base, environment=dataclasses.replace(base.environment, grade=math.radians(10)))
    across = dataclasses.replace(base, environment=dataclasses.replace(base.environment,
                                                                         cross_slope=-math.radians(10)))
    model_a, model_b = VehicleModel(on_grade), VehicleModel(across)
    x = np.array([5.0, 0.1, 0.05, 0.0, 0.0, math.pi / 2, 0.01, 0.0])
    u = np.array([4.9, 5.2])
    turned = model_a.output_dict(model_a.outputs(x, u, model_a.p))
    level = model_b.output_dict(model_b.outputs(np.r_[x[:5], 0.0, x[6:]], u, model_b.p))
    for name in ("Fz_1L", "Fz_4R", "lateral_acceleration", "longitudinal_acceleration", "load_transfer_ratio"):
        assert turned[name] == pytest.approx(level[name], rel=1e-12, abs=1e-9), name
    grade, slope = math.radians(12), math.radians(7)
    normal = [math.cos(a) * math.cos(b) for a, b in (map(float, physics.body_slopes(grade, slope, psi))
                                                    for psi in np.linspace(0, 2 * math.pi, 9))]
    assert np.allclose(normal, normal[0], rtol=1e-14)
    assert [float(v) for v in physics.body_slopes(grade, slope, 0.0)] == pytest.approx([grade, slope], rel=1e-15)


def test_a_leaning_tyre_s_camber_thrust_is_c_gamma_f_z_gamma_and_front_roll_camber_understeers():
    """With the linear law the camber thrust adds exactly: F_y = −k_y F_z s_y − C_γ F_z κ φ on every
    wheel of the cambered axle (the lean γ = κ φ, + to the right like the roll), none elsewhere;
    with the flexible pad, roll camber on the front axle asks for more steer angle in the same turn
    (it pushes the front outward: understeer), on the rear for less."""
    linear = dataclasses.replace(rolling("aswv", roll_camber=(0.8, 0.0, 0.0), camber_stiffness=0.7),
                                 ground=dataclasses.replace(thesis("aswv").ground, law="linear", friction=None,
                                                            peak=None, shape=None, longitudinal_stiffness=8.0,
                                                            lateral_stiffness=8.0))
    out = Trimmer(linear).solve(radius=80.0, speed=8.0).check().outputs
    for contact in ("1L", "1R", "2L", "3R"):
        camber = 0.7 * 0.8 * out["roll_angle"] if contact.startswith("1") else 0.0
        expected = -8.0 * out[f"Fz_{contact}"] * (out[f"sy_{contact}"] + camber / 8.0)
        assert out[f"Fy_{contact}"] == pytest.approx(expected, rel=1e-12)
    steer = {}
    for label, camber in (("none", (0.0, 0.0, 0.0)), ("front", (0.8, 0.0, 0.0)), ("rear", (0.0, 0.0, 0.8))):
        vehicle = rolling("aswv", roll_camber=camber, camber_stiffness=0.7)
        steer[label] = Trimmer(vehicle).solve(radius=60.0, speed=12.0).check().steering_input
    assert steer["front"] > steer["none"] > steer["rear"]
    with pytest.raises(VehicleError, match="wheeled vehicles") as info:
        dataclasses.replace(thesis("8rwtv"), suspension=dataclasses.replace(load_vehicle("8rwtv").suspension,
                                                                           roll_camber=0.5))
    assert info.value.key == "suspension.roll_camber"


@pytest.mark.parametrize("ground", ["firm", "dry_sand"])
def test_the_roll_stiffness_share_s_effect_on_the_static_margin_is_that_of_re_solved_analyses(ground):
    """The stability analysis's static-margin change per unit of roll stiffness moved from the last
    axle to the first (exact sensitivities) against central differences of re-solved analyses with
    0.1 % of ΣK_φ moved between the ASWV's front and rear anti-roll bars; on dry sand (sinkage
    nonlinear in the load) the share acts several times more than on firm ground."""
    from handling.stability import StabilityAnalyser
    from handling.vehicle import with_terrain

    def vehicle(moved):
        v = rolling("aswv", anti_roll_stiffness=(6e5 + moved, 0.0, 6e5 - moved))
        return v if ground == "firm" else with_terrain(v, ground)

    roll = StabilityAnalyser(vehicle(0.0)).at_trim(radius=60.0, speed=10.0).roll
    total = sum(roll["roll_stiffness"])
    assert roll["front_share"] == pytest.approx(roll["roll_stiffness"][0] / total, rel=1e-15)
    step = 1e-3 * total
    margins = [StabilityAnalyser(vehicle(sign * step)).at_trim(radius=60.0, speed=10.0, sensitivities=False)
               .linear.static_margin for sign in (1, -1)]
    assert roll["static_margin_per_share"] == pytest.approx((margins[0] - margins[1]) / (2 * step) * total, rel=1e-6)
    assert abs(roll["static_margin_per_share"]) > 0


def test_the_command_line_takes_a_cross_slope_and_the_rigid_transfer(capsys):
    """``--cross-slope`` in degrees on every command (a nonsense slope: exit 2, the option named);
    ``--no-roll``: the thesis's transfer, no roll columns; a simulation prints the roll metrics."""
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "inf", "--speed", "2", "--cross-slope", "20", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["load_transfer_ratio"] > 0.2 and record["roll_angle"] > 0 and record["lifted_contacts"] == []
    vehicle = dataclasses.replace(load_vehicle("8rwtv"), environment=dataclasses.replace(
        load_vehicle("8rwtv").environment, cross_slope=math.radians(20)))
    same = Trimmer(vehicle).solve(radius=math.inf, speed=2.0)
    assert record["roll_angle"] == pytest.approx(same.outputs["roll_angle"], rel=1e-12)
    for bad in ("60", "nan"):
        assert main(["trim", "--vehicle", "8rwtv", "--radius", "inf", "--speed", "2", "--cross-slope", bad]) == 2
        assert "--cross-slope must be a slope in degrees" in capsys.readouterr().err
    assert main(["trim", "--vehicle", "aswv", "--radius", "60", "--speed", "8", "--no-roll", "--json"]) == 0
    rigid = json.loads(capsys.readouterr().out)
    assert rigid["roll_angle"] is None and rigid["lifted_contacts"] is None
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "step-steer", "--speed", "10", "--step-angle", "2",
                 "--duration", "3"]) == 0
    assert "max load transfer ratio" in capsys.readouterr().out


def test_a_design_reaches_the_roll_parameters_and_a_sweep_varies_them(tmp_path):
    """The design problem varies the front anti-roll bar (most roll: no bar, at its bound, verified on
    the designed vehicle); a sweep varies the roll-centre height and its rows carry the roll angle,
    which falls as the roll centre rises toward the CG (less roll moment arm h')."""
    from handling.design import design, spec_from_dict

    result = design(spec_from_dict({"vehicle": "aswv", "powertrain": False,
                                    "vary": {"anti_roll_stiffness[1]": [0.0, 3e6]},
                                    "hold": [{"radius": 60.0, "speed": 12.0}],
                                    "objective": {"maximise": "roll_angle", "radius": 60.0, "speed": 12.0}}))
    assert result.success and result.parameters["anti_roll_stiffness[1]"]["after"] == pytest.approx(0.0, abs=1e-3)
    sweep.run_sweep({"vehicle": "aswv", "powertrain": False, "vary": {"roll_centre_height": [0.1, 0.35, 0.6]},
                     "points": {"radius": [60.0], "speed": [10.0]}, "outputs": ["roll_angle", "load_transfer_ratio"]},
                    tmp_path / "out", progress=False)
    rows = sweep.read_results(tmp_path / "out").to_pylist()
    angles = [r["roll_angle"] for r in rows]
    assert len(angles) == 3 and angles[0] > angles[1] > angles[2] > 0
