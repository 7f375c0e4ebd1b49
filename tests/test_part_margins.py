"""A part's own validity limit (tests/sideslip_limit_part.py: |β| ≤ β_max, declared as two
margins with a reason code of its own) bounds every door the way the model's margins do, with
nothing in the package knowing it.

Independent checks: a trim inside the limit is the model's without the part (to rounding); the
limits found by continuation end exactly where |β| = β_max (the margin's zero), and the trims
just inside succeed while those just outside fail with the part's reason, in the single trim and
the batch alike; a sweep ends there too.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from handling.errors import SpecificationError
from handling.limits import limits
from handling.model import ModelOptions, shared_model
from handling.model.declarations import Margin, Reason, Variable
from handling.model.parts import ModelPart
from handling.stability import StabilityAnalyser
from handling.trim import Trimmer, batch_trim, trim
from handling.trim.validity import margins

from sideslip_limit_part import REASON, SideslipLimit
from thesis_vehicles import thesis

LIMIT = 0.05  # rad: below the 8RWTV's sideslip at its friction limit at 10 m/s (about 0.6 rad)
OPTIONS = ModelOptions(parts=(SideslipLimit(LIMIT),))


def test_the_part_declares_its_outputs_margins_and_reason():
    model, plain = shared_model(thesis("8rwtv"), OPTIONS), shared_model(thesis("8rwtv"))
    assert model.state_names == plain.state_names  # no states of its own
    assert model.output_names == plain.output_names + ["sideslip_margin_left", "sideslip_margin_right"]
    assert model.output_units["sideslip_margin_left"] == "rad"
    assert model.parameter_names[-1] == "max_sideslip" and model.p[-1] == LIMIT
    assert model.part_reasons == {"sideslip_limit": REASON}
    declared = margins(model, Trimmer(thesis("8rwtv"), OPTIONS).options)
    assert [m.reason for m in declared[-3:]] == ["sideslip_limit", "sideslip_limit", "wrong_direction"]
    assert declared[:-3] == margins(plain, Trimmer(thesis("8rwtv")).options)[:-1]


@pytest.mark.parametrize("vehicle, radius", [("8rwtv", 100.0), ("aswv", 30.0)])
def test_a_trim_inside_the_limit_is_the_trim_without_the_part(vehicle, radius):
    limited, plain = trim(thesis(vehicle), radius=radius, speed=10.0, model_options=OPTIONS), trim(thesis(vehicle), radius=radius,
                                                                                           speed=10.0)
    assert limited.success and plain.success and abs(plain.outputs["sideslip"]) < LIMIT
    assert np.allclose(limited.x, plain.x, rtol=1e-9, atol=1e-12)
    assert limited.outputs["sideslip_margin_left"] == pytest.approx(LIMIT - plain.outputs["sideslip"], abs=1e-12)


@pytest.fixture(scope="module")
def limit_point():
    return limits(thesis("8rwtv"), speeds=[10.0], trimmer=Trimmer(thesis("8rwtv"), OPTIONS)).points[0]


def test_the_limits_end_where_the_sideslip_reaches_the_limit(limit_point):
    plain = limits(thesis("8rwtv"), speeds=[10.0]).points[0]
    assert limit_point.success and limit_point.exact and limit_point.limited_by == "sideslip_limit"
    assert abs(limit_point.sideslip) == pytest.approx(LIMIT, rel=1e-9)
    assert limit_point.radius > 2 * plain.radius and abs(plain.sideslip) > LIMIT
    assert REASON.text in limit_point.message


def test_trims_beyond_the_limit_fail_with_the_parts_reason_in_every_door(limit_point):
    trimmer = Trimmer(thesis("8rwtv"), OPTIONS)
    inside = trimmer.solve(radius=1.005 * limit_point.radius, speed=10.0)
    outside = trimmer.solve(radius=0.995 * limit_point.radius, speed=10.0)
    assert inside.success and abs(inside.outputs["sideslip"]) < LIMIT
    assert not outside.success and outside.reason == "sideslip_limit" and REASON.text in outside.message
    assert trim(thesis("8rwtv"), radius=0.995 * limit_point.radius, speed=10.0).success  # the model alone holds it
    radii = np.array([1.005, 0.995, 0.5]) * limit_point.radius
    batch = batch_trim(thesis("8rwtv"), radius=radii, speed=10.0, model_options=OPTIONS)
    assert list(batch.success) == [True, False, False]
    assert list(batch.reasons[1:]) == ["sideslip_limit"] * 2
    for k, radius in enumerate(radii):
        single = trimmer.solve(radius=radius, speed=10.0)
        assert (single.reason, single.message) == (batch.reasons[k], batch.messages[k])


def test_a_sweep_ends_at_the_limit_where_the_continuation_does():
    sweep = StabilityAnalyser(thesis("8rwtv"), model_options=OPTIONS).constant_radius(50.0, np.arange(2.0, 12.01, 2.0))
    limit = limits(thesis("8rwtv"), radii=[50.0], trimmer=Trimmer(thesis("8rwtv"), OPTIONS)).points[0]
    assert limit.limited_by == "sideslip_limit"
    assert sweep.end_speed == pytest.approx(limit.speed, rel=1e-9)
    assert "limited by sideslip limit" in sweep.end_message and REASON.text in sweep.end_message


@dataclasses.dataclass(frozen=True)
class Broken(SideslipLimit):
    output: str = "sideslip_margin_left"
    reason: str = "sideslip_limit"
    text: str = REASON.text
    clash: bool = False

    def outputs(self, values, states, context):
        out = super().outputs(values, states, context)
        return out + [(Variable("speed", "m/s", "again"), values["speed"])] if self.clash else out

    def margins(self, contact_names):
        return (Margin(self.reason, output=self.output),)

    def reasons(self):
        return (Reason("sideslip_limit", self.text, "short"),)


@pytest.mark.parametrize("part, fragment", [
    (Broken(LIMIT, output="no_such_output"), "names the output 'no_such_output'"),
    (Broken(LIMIT, reason="undeclared"), "'undeclared' has no Reason"),
    (Broken(LIMIT, clash=True), "declares the output 'speed'"),
])
def test_a_part_with_a_bad_margin_is_refused_with_what_to_do(part, fragment):
    with pytest.raises(SpecificationError, match=fragment.replace("(", r"\(")):
        shared_model("sswv", ModelOptions(parts=(part,)))


@dataclasses.dataclass(frozen=True)
class SpeedLimit(ModelPart):
    """A second part that (wrongly) explains the code ``sideslip_limit`` its own way."""

    def outputs(self, values, states, context):
        return [(Variable("speed_margin", "m/s", "100 m/s − V"), 100.0 - values["speed"])]

    def margins(self, contact_names):
        return (Margin("sideslip_limit", output="speed_margin"),)

    def reasons(self):
        return (Reason("sideslip_limit", "something else", "short"),)


def test_two_parts_explaining_one_code_differently_are_refused():
    parts = (SideslipLimit(LIMIT), SpeedLimit())
    with pytest.raises(SpecificationError, match="explained by two parts differently"):
        shared_model("sswv", ModelOptions(parts=parts))
