"""A part of the model without states: a sideslip limit the vehicle's owner sets.

The second example of the parts architecture (tests/test_part_margins.py): a part that declares
only a parameter, two outputs and the validity margins on them, with a reason code of its own.
Nothing in the package knows this module. It is a toy limit (a real one would come from what
the vehicle may do, e.g. a stability-control threshold), not a model of anything.

Notes
-----
With β = atan2(v, u) and the limit β_max (rad) a parameter of ``p``, the margins
β_max − β and β_max + β are ≥ 0 exactly while |β| ≤ β_max.
"""

from __future__ import annotations

from dataclasses import dataclass

from handling.errors import SpecificationError
from handling.model.declarations import Margin, Reason, Variable
from handling.model.parts import ModelPart

REASON = Reason("sideslip_limit", "the state needs more sideslip than the vehicle's sideslip limit allows",
                "beyond sideslip limit")


@dataclass(frozen=True)
class SideslipLimit(ModelPart):
    """Steady states are valid only while |β| ≤ ``max_sideslip`` (rad)."""

    max_sideslip: float

    def __post_init__(self):
        if not 0 < self.max_sideslip < 1.5:
            raise SpecificationError(f"max_sideslip must be in (0, 1.5) rad, got {self.max_sideslip!r}")

    def parameters(self):
        return ((Variable("max_sideslip", "rad", "the largest sideslip a valid state may have"), self.max_sideslip),)

    def outputs(self, values, states, context):
        beta, limit = values["sideslip"], context.parameters["max_sideslip"]
        return [(Variable("sideslip_margin_left", "rad", "β_max − β"), limit - beta),
                (Variable("sideslip_margin_right", "rad", "β_max + β"), limit + beta)]

    def margins(self, contact_names):
        return (Margin(REASON.code, output="sideslip_margin_left"), Margin(REASON.code, output="sideslip_margin_right"))

    def reasons(self):
        return (REASON,)
