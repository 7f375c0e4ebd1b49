"""Every pair of quantities a trim accepts finds the steady states that exist (issue 28).

Steady states are solved through (radius, speed) for each shipped vehicle and asked for again
through every other pair of quantities the trim accepts, with the values read off the state.
The answer must be that state (to 1e-6), or its mirror image where the pair does not say which
way the turn goes (a speed and a speed input). Where the pair does not determine the state —
two steady states share its values: a speed and a speed input at two radii where the speed input
is the same, a lateral acceleration and one side's speed at two speeds, a radius and a steering
input where the steering input is stationary in the speed — the answer may be the other state;
it must then be a verified steady state holding the pair's values and differ from the first by
more than the tolerance (the independent proof that the pair is not unique there).
"""

import itertools
import math

import numpy as np
import pytest
from hypothesis import event, given, settings
from hypothesis import strategies as st

from handling.trim import Trimmer
from handling.trim.spec import allowed_quantities, canonical_name
from thesis_vehicles import thesis

VEHICLES = ["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"]
#: (radius m, speed m/s): tight and wide, slow and fast, a right turn
POINTS = [(15.0, 3.0), (30.0, 7.0), (100.0, 1.5), (300.0, 10.0), (-40.0, 5.0)]
TOLERANCE = 1e-6


def unknowns(result) -> np.ndarray:
    return np.array([*result.state.values(), *result.inputs.values()])


def mirrored(w: np.ndarray, ackermann: bool) -> np.ndarray:
    """The mirror-image state: v and r change sign; a steer angle changes sign, side speeds swap."""
    if ackermann:
        return np.array([w[0], -w[1], -w[2], -w[3], w[4]])
    return np.array([w[0], -w[1], -w[2], w[4], w[3]])


def same(a: np.ndarray, b: np.ndarray) -> bool:
    return bool(np.max(np.abs(a - b) / np.maximum(1.0, np.abs(b))) <= TOLERANCE)


def values_of(result, radius: float) -> dict:
    """Every quantity a trim accepts, read off a steady state."""
    out = {"radius": radius, "curvature": 1.0 / radius, "speed": result.outputs["speed"],
           "yaw_rate": result.state["r"], "lateral_acceleration": result.outputs["lateral_acceleration"],
           "steering_input": result.outputs["steering_input"], "mean_speed_input": result.outputs["mean_speed_input"]}
    out.update(result.inputs)
    return out


def pairs(vehicle) -> list:
    names = sorted(set(allowed_quantities(vehicle)) | {"curvature"})
    return [(a, b) for a, b in itertools.combinations(names, 2)
            if canonical_name(vehicle, a) != canonical_name(vehicle, b) and {a, b} != {"radius", "speed"}]


@pytest.mark.parametrize("name", VEHICLES)
def test_every_pair_recovers_the_states_solved_through_radius_and_speed(name):
    """Each pair asks for all the points at once (one batch: the batched, homotopy, robust and
    traced passes of the engine, as a grid or a sweep chunk runs them)."""
    trimmer = Trimmer(thesis(name))
    ackermann = trimmer.vehicle.steering_kind.name == "ackermann"
    references = [trimmer.solve(radius=radius, speed=speed) for radius, speed in POINTS]
    assert all(r.success and r.connected is True for r in references), [r.message for r in references]
    states = [unknowns(r) for r in references]
    values = [values_of(r, radius) for r, (radius, _) in zip(references, POINTS)]
    asked = recovered = 0
    for a, b in pairs(trimmer.vehicle):
        batch = trimmer.run(trimmer.specification({a: [v[a] for v in values], b: [v[b] for v in values]}))
        signless = not {a, b} & {"radius", "curvature", "yaw_rate", "lateral_acceleration", "steering_input",
                                 "steer_angle"}
        for k, result in enumerate(batch.results()):
            point = {a: values[k][a], b: values[k][b]}
            asked += 1
            assert result.success, (name, POINTS[k], point, result.reason, result.message)
            found, w = unknowns(result), states[k]
            if same(found, w) or (signless and same(mirrored(found, ackermann), w)):
                recovered += 1
                continue
            # another steady state with the same values of the pair: it holds them, and it is another state
            again = values_of(result, result.outputs["radius"])
            for key in (a, b):
                assert math.isclose(again[key], values[k][key], rel_tol=1e-7, abs_tol=1e-12), (point, key, again[key])
            assert not same(mirrored(found, ackermann), w), (point, "the mirror image of a signed pair")
    assert recovered >= 0.97 * asked, (recovered, asked)


def test_a_speed_and_a_speed_input_find_the_turn_they_belong_to():
    """The issue's reproducer: the ASWV at 7 m/s with the mean wheel speed of its turn on 100 m was
    'no steady state, none even for straight driving'; the turn is found (on the left, the pair
    does not say which way)."""
    trimmer = Trimmer(thesis("aswv"))
    turn = trimmer.solve(radius=100.0, speed=7.0)
    result = trimmer.solve(speed=7.0, wheel_speed=turn.inputs["wheel_speed"])
    assert result.success and result.connected is True, result.message
    assert result.outputs["radius"] == pytest.approx(100.0, rel=1e-6)


def test_a_radius_and_a_skid_steering_input_find_the_slow_turn():
    """The issue's reproducer: the 8RWTV on 100 m with sigma 0.0449 was 'at_rest'."""
    trimmer = Trimmer(thesis("8rwtv"))
    result = trimmer.solve(radius=100.0, sigma=0.04488562724873658)
    assert result.success, result.message
    assert result.outputs["radius"] == pytest.approx(100.0, rel=1e-9)
    assert result.outputs["steering_input"] == pytest.approx(0.04488562724873658, rel=1e-9)
    assert result.outputs["speed"] > 0.5


@pytest.mark.parametrize("name", ["sswv", "8rwtv"])
def test_one_sides_speed_and_a_turning_quantity_find_slow_wide_turns(name):
    """Found by sampling: the SSWV on 470 m at 0.76 m/s asked through (lateral acceleration, right
    wheel speed) said 'none even for straight driving at wheel_speed_right = 0.767 m/s' — the first
    guess put that side speed at 5 m/s of vehicle speed, where Newton's method did not converge.
    Straight driving at one side's speed is two equal side speeds; slow wide turns are recovered."""
    trimmer = Trimmer(thesis(name))
    left, right = trimmer.vehicle.input_names
    for side_speed in (0.5, 0.767, 1.2):
        straight = trimmer.solve(lateral_acceleration=0.0, **{right: side_speed})
        assert straight.success, straight.message
        assert straight.state["r"] == pytest.approx(0.0, abs=1e-12)
        assert straight.inputs[left] == pytest.approx(side_speed, rel=1e-9)
    for radius, speed in [(469.8658996121032, 0.7601038822005317), (300.0, 0.5), (-200.0, 1.2)]:
        reference = trimmer.solve(radius=radius, speed=speed)
        values, w = values_of(reference, radius), unknowns(reference)
        for turning in ("lateral_acceleration", "yaw_rate", "curvature"):
            for side in (left, right):
                result = trimmer.solve(**{turning: values[turning], side: values[side]})
                assert result.success, (radius, speed, turning, side, result.message)
                assert same(unknowns(result), w), (radius, speed, turning, side)


#: one Trimmer per vehicle for the generated cases (building is the expensive part)
_TRIMMERS: dict = {}


def _trimmer(name):
    if name not in _TRIMMERS:
        _TRIMMERS[name] = Trimmer(thesis(name))
    return _TRIMMERS[name]


@settings(max_examples=60, deadline=None, derandomize=True)
@given(name=st.sampled_from(VEHICLES), radius=st.floats(12.0, 600.0), speed=st.floats(0.5, 12.0),
       right=st.booleans(), data=st.data())
def test_a_generated_state_is_found_again_through_a_generated_pair(name, radius, speed, right, data):
    """Hypothesis's strategy of the class: a known state (an ordinary turn solved through radius and
    speed) asked again through any pair the trim accepts. The answer is the state, its mirror for
    a pair without a sign, or another verified state holding the pair's values."""
    trimmer = _trimmer(name)
    radius = -radius if right else radius
    reference = trimmer.solve(radius=radius, speed=speed)
    if not reference.success:  # beyond the limit: a refusal with its reason, not this test's subject
        assert reference.reason in ("friction_limit", "no_steady_state", "steer_limit", "wheel_spin",
                                    "lift_off", "not_connected"), reference.reason
        event("beyond the limit")
        return
    a, b = data.draw(st.sampled_from(pairs(trimmer.vehicle)), label="pair")
    values, w = values_of(reference, radius), unknowns(reference)
    result = trimmer.solve(**{a: values[a], b: values[b]})
    assert result.success, (a, values[a], b, values[b], result.reason, result.message)
    ackermann = trimmer.vehicle.steering_kind.name == "ackermann"
    found = unknowns(result)
    if same(found, w) or same(mirrored(found, ackermann), w):
        event("the state found again")
        return
    event("another state holding the pair")
    again = values_of(result, result.outputs["radius"])
    for key in (a, b):
        assert math.isclose(again[key], values[key], rel_tol=1e-7, abs_tol=1e-12), (key, again[key], values[key])
