"""Every trim returns the steady state connected to straight driving (handling.trim.connected).

The certificates of the trim are checked against an independent method — the branch traced by
pseudo-arclength continuation through its folds, and the deflated search for every steady state
(:func:`handling.limits.equilibria`) — and against the homotopy they stand for. (That the trim is
the root before a fold where two connected roots coexist: tests/test_equilibria.py.)
"""

import json

import numpy as np
import pytest

from handling.cli import main
from handling.limits import equilibria
from handling.trim import Trimmer, TrimOptions
from handling.trim import connected as branch
from handling.trim.spec import implied_direction
from thesis_vehicles import thesis

#: an isolated power slide of the ASWV (sideslip -23 deg, a front wheel at 50 % slip) beyond the
#: tightest radius at 16 m/s (40.4 m): connected to straight driving only through wheel slips
#: beyond the model's validity (0.5)
ISOLATED = ("aswv", 36.398410737100335, 16.0)


def test_a_root_off_the_branch_is_never_returned():
    name, radius, speed = ISOLATED
    result = Trimmer(thesis(name)).solve(radius=radius, speed=speed)
    assert not result.success and result.reason == "not_connected" and result.state is None
    assert "handling equilibria" in result.message and "sideslip -23.2 deg" in result.message
    found = equilibria(thesis(name), radius, speed)  # independent: no connected root here
    assert found.equilibria and not found.connected
    free = Trimmer(thesis(name), options=TrimOptions(connected_only=False)).solve(radius=radius, speed=speed)
    assert free.success and free.connected is None  # asked for any root: the power slide, not assessed
    assert any(abs(e.steering_input - free.steering_input) < 1e-6 for e in found.equilibria)
    assert Trimmer(thesis(name)).solve(radius=-radius, speed=speed).reason == "not_connected"  # the mirror turn


def test_relaxing_the_wheel_slip_limit_connects_the_power_slide():
    """The power slide's path from straight driving leaves the model's validity (a wheel slips
    more than 0.5); with the limit at 0.9 the same root is certified connected."""
    name, radius, speed = ISOLATED
    free = Trimmer(thesis(name), options=TrimOptions(connected_only=False)).solve(radius=radius, speed=speed)
    relaxed = Trimmer(thesis(name), options=TrimOptions(max_wheel_slip=0.9)).solve(radius=radius, speed=speed)
    assert relaxed.success and relaxed.connected is True
    assert relaxed.steering_input == pytest.approx(free.steering_input, abs=1e-6)


@pytest.mark.parametrize("name", ["8rwtv", "aswv"])
def test_the_one_step_certificate_is_the_root_the_homotopy_arrives_at(name):
    """Roots certified in one step (near the linear model's guess) are the roots that following
    the turn from straight driving in many small steps arrives at."""
    trimmer = Trimmer(thesis(name))
    spec = trimmer.specification({"radius": np.repeat([15.0, 30.0, 60.0, -40.0, 300.0], 3),
                                  "speed": np.tile([2.0, 6.0, 10.0], 5)})
    batch = trimmer.run(spec)
    one_step = np.flatnonzero((batch.solved_by == "batch") & batch.success)
    assert one_step.size >= 8 and all(batch.connected[k] is True for k in one_step)
    direction = implied_direction(trimmer.vehicle, spec)[0]
    origin, starts = branch.straight_start(trimmer.vehicle, trimmer.linear, spec, direction)
    w, _, _, reached = trimmer._follow(spec.keys, 32, starts, trimmer.guess(spec), origin, spec.values)
    assert reached[one_step].all()
    assert branch.scaled_distance(trimmer.model, trimmer.p, w[:, one_step], batch.w[:, one_step]).max() < 1e-8


def test_every_door_says_connected_the_same(capsys):
    name, radius, speed = ISOLATED
    trimmer = Trimmer(thesis(name))
    assert main(["trim", "--thesis", "--vehicle", name, "--radius", f"{radius!r},100", "--speed", str(speed), "--json"]) == 1
    records = json.loads(capsys.readouterr().out)
    batch = trimmer.grid(radius=[radius, 100.0], speed=[speed])
    for k, r in enumerate((radius, 100.0)):
        single = trimmer.solve(radius=r, speed=speed)
        assert single.reason == batch.reasons[k] == records[k]["reason"]
        assert single.connected == batch.point(k).connected == records[k]["connected"]
    assert [record["connected"] for record in records] == [None, True]


def test_without_straight_driving_to_start_from_nothing_is_assessed():
    """A turn on the spot (side speeds of zero mean) and a trim from a caller's guess."""
    trimmer = Trimmer(thesis("6rwtv"))
    spot = trimmer.solve(track_speed_left=-1.0, track_speed_right=1.0)
    assert spot.success and spot.connected is None
    warm = trimmer.solve(radius=50.0, speed=5.0)
    again = trimmer.solve(radius=50.0, speed=5.0, guess=warm.w)
    assert again.success and again.connected is None and warm.connected is True


def test_the_trim_json_says_whether_each_steady_state_is_stable(capsys):
    """``stable`` of the command's JSON (the eigenvalues of A over the batch) is the single point's
    linearisation; ``other_steady_states`` is only searched with --equilibria."""
    from handling.model.linearise import linearise_trim

    radii, speeds = [30.0, 100.0, -50.0, 40.0], [5.0, 12.0, 16.0]
    assert main(["trim", "--thesis", "--vehicle", "aswv", "--radius", ",".join(map(str, radii)),
                 "--speed", ",".join(map(str, speeds)), "--json"]) in (0, 1)
    records = json.loads(capsys.readouterr().out)
    trimmer = Trimmer(thesis("aswv"))
    seen = set()
    for record in records:
        if not record["success"]:
            assert record["stable"] is None
            continue
        single = trimmer.solve(**record["spec"])
        assert record["stable"] is linearise_trim(single, trimmer.model).stable
        assert record["other_steady_states"] is None
        seen.add(record["stable"])
    assert seen == {True}  # the connected turns of this grid are stable; the unstable ones lie past folds:


def test_the_batched_stability_rule_is_the_linearisation_of_every_root():
    from handling.model.linearise import stable_states

    name, radius, speed = ISOLATED
    found = equilibria(thesis(name), radius, speed).equilibria + equilibria(thesis(name), 100.0, 12.0).equilibria
    trimmer = Trimmer(thesis(name))
    w = np.array([[e.state["u"], e.state["v"], e.state["r"], *[e.inputs[k] for k in trimmer.model.input_names]]
                  for e in found]).T
    assert stable_states(trimmer.model, w, trimmer.p).tolist() == [e.stable for e in found]
    assert {e.stable for e in found} == {True, False}  # the power slides are unstable, the turn on 100 m not


def test_roots_on_the_branch_are_certified_where_newton_converges_slowly_or_the_speed_input_is_held():
    """Two roots on the connected branch that an earlier certificate refused: on snow Newton stalls
    at a kink of the soil model on the way (6RWTV, 100 m, 7.5 m/s), and a specification of the
    inputs holds the mean speed input, not the speed (8RWTV, sigma = 0.1, 20 m/s)."""
    import dataclasses

    from analysis.soft_ground import on_ground

    shipped = on_ground(thesis("6rwtv"), "snow")  # its tracks sink 0.52 m, below its 0.45 m belly: a higher hull here
    snow = dataclasses.replace(shipped, hull=dataclasses.replace(shipped.hull, ground_clearance=0.6))
    result = Trimmer(snow).solve(radius=100.0, speed=7.5)
    assert result.success and result.connected is True
    found = equilibria(snow, 100.0, 7.5)  # independent: the traced branch crosses the radius there
    assert any(e.connected and abs(e.steering_input - result.steering_input) < 1e-6 for e in found.equilibria)
    inputs = {"steering_input": 0.1, "mean_speed_input": 20.0}
    held = Trimmer(thesis("8rwtv")).solve(**inputs)
    free = Trimmer(thesis("8rwtv"), options=TrimOptions(connected_only=False)).solve(**inputs)
    assert held.success and held.connected is True
    assert held.outputs["curvature"] == pytest.approx(free.outputs["curvature"], rel=1e-9)


@pytest.mark.parametrize("name, radius", [("8rwtv", 3.5906), ("6rwtv", 3.6504)])
def test_a_root_the_homotopies_miss_near_the_limit_is_the_one_the_branch_reaches(name, radius):
    """Just inside the limit at 5 m/s (3.587 m for the 8RWTV) the outer track spins at eight times
    the ground speed and the sideslip is -68 deg: the homotopies of the certificate do not arrive
    and the trim used to fail with not_connected (issue 28). The certificate traces the branch
    itself there; checked against the branch followed independently from straight driving in
    steps four times finer, up to the radius, and polished there."""
    from handling.limits import Branch
    from handling.trim.residual import robust_start

    speed = 5.0
    result = Trimmer(thesis(name)).solve(radius=radius, speed=speed)
    assert result.success and result.connected is True, result.message
    assert result.solved_by == "traced"  # the fallback of step 4, not a homotopy
    trimmer = Trimmer(thesis(name))
    straight = trimmer.solve(radius=np.inf, speed=speed)
    w = np.array([*straight.state.values(), *straight.inputs.values()])
    traced = Branch(trimmer.model, trimmer.p, "curvature", speed, trimmer.options)
    start = traced.polish(np.concatenate([robust_start(trimmer.model, w, trimmer.p), [0.0]]))
    end = traced.follow(start, 1.0, bound=1 / radius, max_step=0.02)
    assert end.kind == "bound"  # the branch reaches the radius before it folds
    guess = end.path[-2] + (1 / radius - end.path[-2][-1]) / (end.Y[-1] - end.path[-2][-1]) * (end.Y - end.path[-2])
    guess[-1] = 1 / radius
    Y = traced.polish(guess)
    found = np.array([*result.state.values(), *result.inputs.values()])
    assert np.allclose(found, Y[:5], rtol=1e-6, atol=1e-8)
    assert Y[1] / Y[0] < -2  # a sideslip beyond -63 deg: far from the linear guess


def test_the_traced_branch_alone_certifies_what_the_homotopies_certify(monkeypatch):
    """Step 4 against steps 2 and 3: with the homotopies' certificates switched off (no following
    steps, no certification homotopies) every root of a grid of ordinary turns that is not one
    step from its linear guess is still certified, by tracing the branch, and is the same steady
    state (1e-8) the homotopies gave."""
    axes = {"radius": [2.4, 3.0, 3.7, 6.0], "speed": [4.0, 5.0]}  # near the limits (2.33 m and 3.59 m)
    reference = Trimmer(thesis("8rwtv")).grid(**axes)
    monkeypatch.setattr(branch, "CERTIFICATION", ())
    monkeypatch.setattr(branch, "FOLLOW_STEPS", 1)  # one Newton step from straight: it lands nowhere near

    traced = Trimmer(thesis("8rwtv")).grid(**axes)
    assert list(traced.reasons) == list(reference.reasons)
    assert "traced" in set(traced.solved_by)
    ok = reference.reasons == "ok"
    assert ok.any() and all(traced.connected[ok])
    assert np.allclose(traced.w[:, ok], reference.w[:, ok], rtol=1e-8, atol=1e-10)
