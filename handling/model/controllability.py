"""A controllability limit an engineer sets: the largest sideslip and yaw rate a steady state may
have (``handling limits --max-sideslip DEG --max-yaw-rate DEG/S``).

Where the last steady state of the model lies far beyond what a driver controls (tracked vehicles
pivot at tens of degrees of sideslip), an envelope capped at a chosen sideslip or yaw rate is the
one to sign. The cap is a model part without states (:mod:`handling.model.parts`): its margins
end every branch where |β| or |r| reaches the cap, with the reason ``max_sideslip`` or
``max_yaw_rate``, and refuse a trim beyond it, through every door.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca

from ..errors import SpecificationError
from ..typing import Value
from .declarations import Margin, Reason, Variable
from .parts import ModelPart, PartContext

MAX_SIDESLIP = Reason("max_sideslip", "the state has more sideslip than the controllability limit allows "
                      "(--max-sideslip)", "beyond sideslip cap")
MAX_YAW_RATE = Reason("max_yaw_rate", "the state turns faster than the controllability limit allows "
                      "(--max-yaw-rate)", "beyond yaw-rate cap")


@dataclass(frozen=True)
class ControllabilityLimit(ModelPart):
    """Valid steady states have |β| ≤ ``max_sideslip`` (rad) and |r| ≤ ``max_yaw_rate`` (rad/s);
    either may be None (no cap).

    Notes
    -----
    With β = atan2(v, u): the margins β_max ∓ β (rad) and r_max ∓ r (rad/s), each ≥ 0 exactly
    inside the cap.
    """

    max_sideslip: float | None = None
    max_yaw_rate: float | None = None

    def __post_init__(self) -> None:
        if self.max_sideslip is None and self.max_yaw_rate is None:
            raise SpecificationError("a controllability limit needs max_sideslip or max_yaw_rate")
        if self.max_sideslip is not None and not 0 < self.max_sideslip < math.pi / 2:
            raise SpecificationError(f"the sideslip cap must be in (0, pi/2) rad, got {self.max_sideslip!r}")
        if self.max_yaw_rate is not None and not (math.isfinite(self.max_yaw_rate) and self.max_yaw_rate > 0):
            raise SpecificationError(f"the yaw-rate cap must be a finite number > 0, got {self.max_yaw_rate!r}")

    def parameters(self) -> tuple[tuple[Variable, float], ...]:
        own = []
        if self.max_sideslip is not None:
            own.append((Variable("max_sideslip", "rad", "the sideslip cap"), self.max_sideslip))
        if self.max_yaw_rate is not None:
            own.append((Variable("max_yaw_rate", "rad/s", "the yaw-rate cap"), self.max_yaw_rate))
        return tuple(own)

    def outputs(self, values: dict[str, Value], states: ca.SX, context: PartContext) -> list[tuple[Variable, Value]]:
        par, out = context.parameters, []
        if self.max_sideslip is not None:
            beta, cap = values["sideslip"], par["max_sideslip"]
            out += [(Variable("sideslip_cap_margin_left", "rad", "β_max − β"), cap - beta),
                    (Variable("sideslip_cap_margin_right", "rad", "β_max + β"), cap + beta)]
        if self.max_yaw_rate is not None:
            r, cap = context.state[2], par["max_yaw_rate"]
            out += [(Variable("yaw_rate_cap_margin_left", "rad/s", "r_max − r"), cap - r),
                    (Variable("yaw_rate_cap_margin_right", "rad/s", "r_max + r"), cap + r)]
        return out

    def margins(self, contact_names: tuple[str, ...]) -> tuple[Margin, ...]:
        out = []
        if self.max_sideslip is not None:
            out += [Margin(MAX_SIDESLIP.code, output=f"sideslip_cap_margin_{side}") for side in ("left", "right")]
        if self.max_yaw_rate is not None:
            out += [Margin(MAX_YAW_RATE.code, output=f"yaw_rate_cap_margin_{side}") for side in ("left", "right")]
        return tuple(out)

    def reasons(self) -> tuple[Reason, ...]:
        return tuple(reason for reason, cap in ((MAX_SIDESLIP, self.max_sideslip), (MAX_YAW_RATE, self.max_yaw_rate))
                     if cap is not None)
