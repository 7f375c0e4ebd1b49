"""Limits of the steady states (handling.limits), checked against what they claim to be: the trims
just inside a limit succeed and just outside fail (the bisection the continuation replaces); a
fold is a root of the trim equations with a singular Jacobian; a validity limit is a margin at
zero; mirror turns and SSWV ≡ 6RWTV give the same limits; the command line agrees with the API."""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest

from handling.cli import main
from handling.limits import Branch, limits
from handling.trim.branch_equations import branch_functions, unknown_count
from handling.trim import Trimmer
from handling.trim.options import TrimOptions
from thesis_vehicles import thesis
from handling.trim.residual import robust_start

VEHICLES = ["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"]
SPEEDS = [1.0, 3.0, 10.0]


@pytest.fixture(scope="module")
def envelopes():
    return {name: limits(thesis(name), speeds=SPEEDS) for name in VEHICLES}


def tall(name="8rwtv", cg_height=1.6):
    vehicle = thesis(name)
    return dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, cg_height=cg_height))


@pytest.mark.parametrize("name", VEHICLES)
def test_trims_just_inside_the_tightest_radius_succeed_and_just_outside_fail(envelopes, name):
    trimmer = Trimmer(thesis(name))
    for point in envelopes[name].points:
        assert point.success, point.message
        inside = trimmer.solve(radius=1.005 * point.radius, speed=point.speed)
        outside = trimmer.solve(radius=0.995 * point.radius, speed=point.speed)
        assert inside.success, (point.message, inside.message)
        assert not outside.success, (point.message, outside.outputs)


def test_what_limits_the_shipped_vehicles(envelopes):
    """The ASWV's locked drive: at 1 and 3 m/s the branch folds (its front wheels saturated) just
    before the inner front wheel reaches the slip limit on the returning sheet; at 10 m/s the
    wheel spins first (thesis Table 3's turn at 10 m/s ends there: docs/decisions.md D14). The skid
    steerers saturate the ground."""
    aswv = envelopes["aswv"].points
    assert [p.limited_by for p in aswv] == ["friction", "friction", "wheel_spin"]
    assert all({"1L", "1R"} <= set(p.saturated_contacts) for p in aswv)
    assert [p.folds for p in aswv[:2]] == [1, 1]
    for name in VEHICLES[1:]:
        assert {p.limited_by for p in envelopes[name].points} == {"friction"}
        assert all(p.saturated_contacts for p in envelopes[name].points)
    # V^2/R and r = V/R at one point, the body-axis a_y = u r = V^2/R cos(beta) (v̇ = 0 in a steady
    # state); below the friction limit of the pad (peak mu g)
    limit = 0.94 * 0.8 * 9.81
    for result in envelopes.values():
        for p in result.points:
            assert p.centripetal_acceleration == pytest.approx(p.speed ** 2 / p.radius, rel=1e-12)
            assert p.yaw_rate == pytest.approx(p.speed / p.radius, rel=1e-12)
            assert p.lateral_acceleration == pytest.approx(p.centripetal_acceleration * math.cos(p.sideslip),
                                                           rel=1e-9)
            assert 0 < p.lateral_acceleration <= p.centripetal_acceleration < limit


def test_sswv_and_6rwtv_have_the_same_limits(envelopes):
    for a, b in zip(envelopes["sswv"].points, envelopes["6rwtv"].points):
        assert a.radius == pytest.approx(b.radius, rel=1e-9)
        assert a.steering_input == pytest.approx(b.steering_input, rel=1e-9)


def margins_at(vehicle, point):
    """The branch's validity margins h at a limit point (in the order of handling.trim.branch_equations.margins)."""
    trimmer = Trimmer(vehicle)
    branch = Branch(trimmer.model, trimmer.p, "curvature", point.speed, trimmer.options)
    w = np.array([point.speed * math.cos(point.sideslip), point.speed * math.sin(point.sideslip), point.yaw_rate,
                  *point.inputs.values()])
    Y = branch.polish(np.concatenate([robust_start(trimmer.model, w, trimmer.p), [1 / point.radius]]))
    return branch.evaluate(Y)[2], branch.margins


def test_a_wheel_spin_limit_is_the_slip_at_its_validity_limit(envelopes):
    point = envelopes["aswv"].points[-1]
    h, margins = margins_at(thesis("aswv"), point)
    spin = [value for value, margin in zip(h, margins) if margin.reason == "wheel_spin"]
    assert point.exact and min(spin) == pytest.approx(0.0, abs=1e-9)  # |s_x| = 0.5 at one wheel
    assert np.all(h >= -1e-12)


def test_the_fold_is_a_root_of_the_trim_equations_with_a_singular_jacobian():
    trimmer = Trimmer(thesis("8rwtv"))
    speed = 10.0
    straight = trimmer.solve(radius=math.inf, speed=speed).check()
    w = np.array([*straight.state.values(), *[straight.inputs[n] for n in trimmer.model.input_names]])
    branch = Branch(trimmer.model, trimmer.p, "curvature", speed, trimmer.options)
    end = branch.follow(branch.polish(np.concatenate([robust_start(trimmer.model, w, trimmer.p), [0.0]])))
    fold = max(end.folds, key=lambda f: f.Y[-1])
    assert fold.exact
    G, J, h = branch.evaluate(fold.Y)
    assert np.max(np.abs(G)) < 1e-10 and np.all(h > 0)
    n = unknown_count(trimmer.model)
    singular = np.linalg.svd(J[:, :n], compute_uv=False)
    assert singular[-1] / singular[0] < 1e-8  # G_z singular: a turning point, not a regular point
    assert singular[-2] / singular[0] > 1e-6  # a simple fold
    farthest = max(Y[-1] for Y in end.path)  # the steps around it: the fold lies beyond every one
    assert farthest <= fold.Y[-1] < farthest * (1 + 1e-3)
    point = limits(thesis("8rwtv"), speeds=[speed]).points[0]
    assert point.radius == pytest.approx(1 / fold.Y[-1], rel=1e-12)


def test_lift_off_limits_a_tall_vehicle_where_the_trims_report_it():
    vehicle = tall()
    point = limits(vehicle, speeds=[10.0]).points[0]
    assert point.limited_by == "lift_off" and point.exact
    trimmer = Trimmer(vehicle)
    inside = trimmer.solve(radius=1.001 * point.radius, speed=10.0)
    loads = [inside.outputs[f"Fz_{c}"] for c in inside.contact_names]
    assert inside.success and 0 < min(loads) < 0.01 * vehicle.weight
    outside = trimmer.solve(radius=0.999 * point.radius, speed=10.0)
    assert outside.reason == "lift_off"
    # at the limit itself the lightest normal load (before the clamp at zero) is zero
    h, margins = margins_at(vehicle, point)
    loads = [value for value, margin in zip(h, margins) if margin.reason == "lift_off"]
    assert min(loads) == pytest.approx(0.0, abs=1e-10)


def test_a_fold_in_the_same_step_as_a_margin_is_the_limit_where_it_turns_tighter():
    """At 1 m/s with the wheel-slip limit raised to 0.95 the ASWV's branch folds at R = 9.43 m
    (δ = 56°) and reaches the steer limit (60°) only on the returning, wider sheet: one continuation
    step can pass both, and the tighter fold is the limit (trims just inside it succeed, just
    outside fail; the steer-limit point is at a wider radius)."""
    options = TrimOptions(max_wheel_slip=0.95)
    point = limits(thesis("aswv"), speeds=[1.0], options=options).points[0]
    assert point.limited_by == "friction" and point.folds == 1
    assert point.steering_input < options.max_steer_angle
    trimmer = Trimmer(thesis("aswv"), options=options)
    assert trimmer.solve(radius=point.radius * (1 + 1e-4), speed=1.0).success
    assert not trimmer.solve(radius=point.radius * (1 - 1e-4), speed=1.0).success


def test_mirror_turns_have_the_same_limits():
    for name in ("aswv", "8rwtv"):
        left, right = (limits(thesis(name), speeds=[7.0], direction=d).points[0] for d in ("left", "right"))
        assert right.radius == pytest.approx(-left.radius, rel=1e-9)
        assert right.steering_input == pytest.approx(-left.steering_input, rel=1e-9)
        assert right.limited_by == left.limited_by


def test_the_highest_speed_on_a_radius_is_where_the_trims_stop():
    for name in ("aswv", "10rwtv"):
        trimmer = Trimmer(thesis(name))
        for radius, point in zip([30.0, 100.0], limits(thesis(name), radii=[30.0, 100.0]).points):
            assert point.success and point.radius == radius
            assert trimmer.solve(radius=point.radius, speed=0.995 * point.speed).success
            assert not trimmer.solve(radius=point.radius, speed=1.005 * point.speed).success


def test_a_saturated_branch_ends_at_its_asymptote():
    """At 1 m/s a tracked vehicle tightens its turn while the outer track speeds up without bound;
    the limit is the asymptote, the state reported within 0.1 % of it."""
    point = limits(thesis("8rwtv"), speeds=[1.0]).points[0]
    assert point.limited_by == "friction" and point.success
    assert max(abs(v) for v in point.inputs.values()) > 100 * point.speed  # the outer track spins
    trimmer = Trimmer(thesis("8rwtv"))
    assert not trimmer.solve(radius=0.99 * point.radius, speed=1.0).success
    assert trimmer.solve(radius=1.01 * point.radius, speed=1.0).success


def test_limits_on_the_command_line(tmp_path, capsys):
    assert main(["limits", "--thesis", "--vehicle", "aswv,8rwtv", "--speed", "3,10", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    rows = data["limits"]
    assert [r["vehicle"] for r in rows] == ["ASWV", "ASWV", "8RWTV", "8RWTV"]
    for key in ("speed", "tightest_radius", "max_lateral_acceleration", "max_yaw_rate", "steering_input",
                "limited_by", "saturated_contacts"):
        assert all(key in r for r in rows)
    api = limits(thesis("8rwtv"), speeds=[10.0]).points[0]
    assert rows[3]["tightest_radius"] == api.radius and rows[3]["limited_by"] == api.limited_by
    csv_path, plot = tmp_path / "limits.csv", tmp_path / "envelope.png"
    assert main(["limits", "--thesis", "--vehicle", "6rwtv", "--radius", "15,100", "--csv", str(csv_path), "--plot",
                 str(plot)]) == 0
    with open(csv_path, newline="") as handle:
        table = list(csv.DictReader(handle))
    assert [float(r["radius_m"]) for r in table] == [15.0, 100.0] and all(r["success"] == "true" for r in table)
    assert plot.stat().st_size > 20_000
    capsys.readouterr()
    assert main(["limits", "--thesis", "--vehicle", "8rwtv", "--speed", "5"]) == 0
    assert "tightest R [m]" in capsys.readouterr().out


@pytest.mark.parametrize("argv, fragment", [
    (["--vehicle", "8rwtv", "--speed", "0"], "must be a finite number > 0"),
    (["--vehicle", "8rwtv", "--speed", "5", "--radius", "15"], "not allowed with argument"),
    (["--vehicle", "8rwtv"], "one of the arguments --speed --radius is required"),
    (["--vehicle", "nosuch", "--speed", "5"], "nosuch"),
    (["--vehicle", "8rwtv,", "--speed", "5"], "empty vehicle name"),
    (["--vehicle", "8rwtv", "--radius", "0"], "must be a finite number > 0"),
    (["--vehicle", "8rwtv", "--speed", "5", "--plot", "x.docx"], "docx"),
])
def test_bad_limits_arguments_give_one_line_and_status_2(capsys, argv, fragment):
    assert main(["limits", *argv]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err


def test_the_branch_functions_have_exact_jacobians():
    """dG/dY of the branch against central differences of G (the library itself uses CasADi's)."""
    trimmer = Trimmer(thesis("aswv"))
    functions = branch_functions(trimmer.model, "curvature", trimmer.options)
    result = trimmer.solve(radius=30.0, speed=7.0).check()
    w = np.array([*result.state.values(), *[result.inputs[n] for n in trimmer.model.input_names]])
    Y = np.concatenate([robust_start(trimmer.model, w, trimmer.p), [1 / 30.0]])
    J = np.array(functions(Y, 7.0, trimmer.p)[1])
    numeric = np.zeros_like(J)
    for k in range(len(Y)):
        step = 1e-6 * max(1.0, abs(Y[k]))
        up, down = Y.copy(), Y.copy()
        up[k] += step
        down[k] -= step
        numeric[:, k] = (np.array(functions(up, 7.0, trimmer.p)[0]).ravel()
                         - np.array(functions(down, 7.0, trimmer.p)[0]).ravel()) / (2 * step)
    assert np.allclose(J, numeric, rtol=1e-5, atol=1e-6)  # central differences: O(step^2) ~ 1e-10 and rounding


def test_a_speed_without_a_steady_state_is_a_failed_row_in_valid_json(capsys):
    def no_constants(value):
        raise ValueError(f"non-finite number {value} in the JSON")

    assert main(["limits", "--thesis", "--vehicle", "8rwtv", "--speed", "1e9,5", "--json"]) == 1
    rows = json.loads(capsys.readouterr().out, parse_constant=no_constants)["limits"]
    assert [r["speed"] for r in rows] == [1e9, 5.0]
    assert not rows[0]["success"] and rows[0]["tightest_radius"] is None and "straight driving" in rows[0]["message"]
    assert rows[1]["success"]


@pytest.mark.parametrize("speed, radius, limited_by, words", [(7.0, 15.0, "wheel_spin", "spin a wheel"),
                                                               (1.0, 8.0, "friction", "the ground saturates")])
def test_a_trim_beyond_the_limit_fails_where_the_continuation_of_the_limits_ends(speed, radius, limited_by, words):
    """The robust path of a trim that cannot be held solves the end of its continuation directly (the
    fold, or the margin that reaches zero): its nearest steady state is the limit that
    pseudo-arclength continuation finds at that speed, to 1e-9, with the same reason."""
    trimmer = Trimmer(thesis("aswv"))
    batch = trimmer.run(trimmer.specification({"radius": radius, "speed": speed}))
    assert batch.reasons[0] == "no_steady_state" and words in batch.messages[0]
    limit = limits(thesis("aswv"), speeds=[speed]).points[0]
    assert limit.limited_by == limited_by
    assert batch.closest[0].outputs["radius"] == pytest.approx(limit.radius, rel=1e-9)
    assert batch.closest[0].outputs["speed"] == pytest.approx(speed, rel=1e-12)
    mirror = trimmer.run(trimmer.specification({"radius": -radius, "speed": speed}))  # a right turn
    assert mirror.reasons[0] == "no_steady_state" and mirror.steps[0] == batch.steps[0]
    assert mirror.closest[0].outputs["radius"] == pytest.approx(-limit.radius, rel=1e-9)


@pytest.mark.parametrize("name", VEHICLES)
def test_trims_a_hair_inside_the_tightest_radius_succeed_at_every_speed(name):
    """The README's promise, 0.01 % inside the limit: at 4-5.75 m/s the trims used to succeed only
    1-2 % inside (their homotopies could not follow the outer track spinning up towards the fold),
    and at 1 m/s the root found beside the saturation asymptote was refused (issue 28). Just
    outside, nothing."""
    trimmer = Trimmer(thesis(name))
    for point in limits(thesis(name), speeds=[1.0, 4.0, 5.0, 5.75]).points:
        assert point.success, point.message
        inside = trimmer.solve(radius=(1 + 1e-4) * point.radius, speed=point.speed)
        assert inside.success and inside.connected is True, (point.message, inside.message)
        assert not trimmer.solve(radius=0.999 * point.radius, speed=point.speed).success, point.message


def test_the_branch_and_its_end_accept_points_by_the_callers_tolerance():
    """The continuation's acceptance of a corrected point and of its end was a tolerance of its own
    (1e-9, whatever the caller's TrimOptions said). With the default, the branch from straight
    driving reaches its fold; with a tolerance no Newton step can meet, its very first corrected
    point is refused and it is not followed at all."""
    trimmer = Trimmer(thesis("8rwtv"))
    speed = 10.0
    straight = trimmer.solve(radius=math.inf, speed=speed).check()
    w = np.array([*straight.state.values(), *[straight.inputs[n] for n in trimmer.model.input_names]])
    start = np.concatenate([robust_start(trimmer.model, w, trimmer.p), [0.0]])
    default = Branch(trimmer.model, trimmer.p, "curvature", speed, trimmer.options)
    assert len(default.follow(default.polish(start)).path) > 10
    strict = Branch(trimmer.model, trimmer.p, "curvature", speed, TrimOptions(tolerance=1e-300))
    try:
        path = strict.follow(strict.polish(start)).path
    except Exception as error:  # the polished start is already refused
        assert "not" in str(error)
    else:
        assert len(path) <= 1
