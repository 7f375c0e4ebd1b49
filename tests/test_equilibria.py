"""Every steady state at a point (handling.limits.equilibria): deflation finds the roots the branch
passes through and the isolated ones, each a verified root of the trim equations with the
stability of its eigenvalues; the trim's branch check refuses a root off the branch connected to
straight driving; mirror turns mirror the roots; the command line says the same as the API."""

import json

import numpy as np
import pytest

from handling.cli import main
from handling.limits import check_trim, equilibria, limits
from handling.model.linearise import linearise
from handling.trim import Trimmer, TrimOptions
from thesis_vehicles import thesis

#: a point past the ASWV's limit at 16 m/s where the solver finds an isolated, unstable power slide
#: (a 23 deg sideslip, a wheel at the slip limit); found by a scan of trims inside the limits
ISOLATED = ("aswv", 36.398410737100335, 16.0)


@pytest.fixture(scope="module")
def near_fold():
    """The 8RWTV 1 % outside its tightest radius at 10 m/s: two connected roots, either side of the fold."""
    limit = limits(thesis("8rwtv"), speeds=[10.0]).points[0]
    return limit, equilibria(thesis("8rwtv"), 1.01 * limit.radius, 10.0)


def test_both_sides_of_the_fold_are_found_and_connected(near_fold):
    limit, found = near_fold
    assert len(found.equilibria) == 2 and all(e.connected for e in found.equilibria)
    low, high = sorted(found.equilibria, key=lambda e: e.steering_input)
    assert low.steering_input < limit.steering_input < high.steering_input  # the fold between them
    trimmer = Trimmer(thesis("8rwtv"))
    for e in found.equilibria:  # each a root of the trim equations at the point, with its own stability
        x = [e.state["u"], e.state["v"], e.state["r"], 0.0, 0.0, 0.0]
        lin = linearise(trimmer.model, x, list(e.inputs.values()))
        assert np.max(np.abs(lin.xdot)) < 1e-8
        assert lin.outputs[trimmer.model.output_index("radius")] == pytest.approx(found.radius, rel=1e-9)
        assert e.stable == bool(np.all(lin.eigenvalues.real < 0))


def test_the_trim_is_the_connected_root_before_the_fold(near_fold):
    _, found = near_fold
    trimmer = Trimmer(thesis("8rwtv"))
    result = trimmer.solve(radius=found.radius, speed=10.0)
    check = check_trim(trimmer, result)
    assert check.connected and not check.replaced and check.result is result
    assert len(check.other_steady_states) == 1
    assert check.other_steady_states[0].steering_input > result.steering_input


def test_a_root_off_the_connected_branch_is_refused_by_the_branch_check():
    name, radius, speed = ISOLATED
    free = Trimmer(thesis(name), options=TrimOptions(connected_only=False))
    result = free.solve(radius=radius, speed=speed)
    assert result.success  # asked for any root, the trim returns the one the solver found ...
    assert abs(radius) < abs(limits(thesis(name), speeds=[speed]).points[0].radius)  # ... beyond the limit of the branch
    check = check_trim(free, result)
    assert check.result.reason == "not_connected" and not check.result.success
    assert "handling equilibria" in check.result.message
    found = equilibria(thesis(name), radius, speed)
    assert found.equilibria and not any(e.connected for e in found.equilibria)
    assert not any(e.stable for e in found.equilibria)
    plain = Trimmer(thesis(name)).solve(radius=radius, speed=speed)  # the plain trim refuses it by itself
    assert plain.reason == "not_connected"
    assert check_trim(Trimmer(thesis(name)), plain).result.reason == "not_connected"  # and the search agrees


def test_mirror_turns_have_mirror_roots(near_fold):
    _, found = near_fold
    mirrored = equilibria(thesis("8rwtv"), -found.radius, 10.0)
    left = sorted(e.steering_input for e in found.equilibria)
    right = sorted(-e.steering_input for e in mirrored.equilibria)
    assert right == pytest.approx(left, rel=1e-8)
    assert [e.connected for e in mirrored.equilibria] == [True, True]


def test_equilibria_and_trim_branch_check_on_the_command_line(capsys):
    name, radius, speed = ISOLATED
    assert main(["equilibria", "--thesis", "--vehicle", name, "--radius", str(radius), "--speed", str(speed), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("steering_input", "sideslip", "stable", "connected", "eigenvalues", "inputs"):
        assert key in data["equilibria"][0]
    assert data["equilibria"][0]["connected"] is False
    assert main(["trim", "--thesis", "--vehicle", name, "--radius", str(radius), "--speed", str(speed), "--equilibria",
                 "--json"]) == 1
    record = json.loads(capsys.readouterr().out)
    assert record["reason"] == "not_connected" and record["stable"] is None
    assert main(["trim", "--thesis", "--vehicle", "8rwtv", "--radius", "50", "--speed", "10", "--equilibria", "--json"]) == 0
    record = json.loads(capsys.readouterr().out)
    assert record["stable"] is True and record["connected"] is True and record["other_steady_states"] == []
    assert main(["trim", "--thesis", "--vehicle", "8rwtv", "--sigma", "0.1", "--speed", "10", "--equilibria"]) == 2
    assert "--radius and --speed" in capsys.readouterr().err
    assert main(["equilibria", "--thesis", "--vehicle", "8rwtv", "--radius", "0", "--speed", "5"]) == 2
    assert "non-zero" in capsys.readouterr().err


def test_a_turning_point_of_the_held_steering_input_is_a_saddle_node():
    """Along the steering input at a fixed mean speed input the steady states solve f(x, u) = 0 at
    fixed u: where the input turns back, the extended system's fold has det A = 0 — an eigenvalue of
    the linearisation (a different Function of the same graph) at zero — and the stability changes."""
    from handling.limits import steady_state_diagram

    diagram = steady_state_diagram(thesis("aswv"), 20.0)
    along = diagram.along_input
    assert len(along.folds) == 1 and along.folds[0]["exact"]
    fold = along.folds[0]
    assert fold["smallest_eigenvalue"] < 1e-9  # 1/s; the others are of order 1
    assert len(along.stability_changes) == 1
    change = along.stability_changes[0]
    assert along.steering_input[change] == pytest.approx(fold["steering_input"], abs=1e-12) or \
        along.steering_input[change + 1] == pytest.approx(fold["steering_input"], abs=1e-12)
    assert along.stable[0] and not along.stable[-1]


def test_the_handling_diagram_leans_the_way_the_vehicle_steers():
    """Left of the axis for the understeering ASWV, right of it for the oversteering 8RWTV at 20 m/s
    (their linear classification at 100 m); its tightest point is the limit at that speed."""
    from handling.limits import steady_state_diagram

    for name, side in (("aswv", -1.0), ("8rwtv", 1.0)):
        diagram = steady_state_diagram(thesis(name), 20.0)
        at = diagram.at_speed
        low = (np.abs(at.lateral_acceleration) > 0.5) & (np.abs(at.lateral_acceleration) < 2.0)
        assert np.all(np.sign(diagram.handling_abscissa[low]) == side)
        limit = limits(thesis(name), speeds=[20.0]).points[0]
        assert abs(1 / at.curvature[at.tightest]) == pytest.approx(abs(limit.radius), rel=1e-9)
