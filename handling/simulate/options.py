"""Integrator settings of a simulation."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import SpecificationError

#: The integration methods: the variable-step default and two fixed-step choices.
METHODS = ("cvodes", "rk", "collocation")

#: Most fixed steps (or CVODES steps per output interval, or output samples) one simulation may take.
MAX_STEPS = 10_000_000
#: Longest simulated time, s (an hour of driving; a maneuver takes seconds to minutes).
MAX_DURATION = 3600.0


@dataclass(frozen=True)
class SimulationOptions:
    """Integrator settings.

    Attributes
    ----------
    method : {"cvodes", "rk", "collocation"}
        ``"cvodes"`` (default): SUNDIALS CVODES, variable-order variable-step BDF with Newton
        iterations on CasADi's exact Jacobian; handles the stiff slip dynamics near standstill.
        ``"rk"``: classical explicit RK4 with fixed steps of at most ``step``; it is only stable
        if ``step`` resolves the fastest slip mode, m|V_p|/ΣC (about 1e-4 s at a standstill
        start, ~0.1 s at speed). ``"collocation"``: fixed-step implicit Radau collocation
        (stiffly stable), of order ``2 * collocation_degree - 1``.
    relative_tolerance, absolute_tolerance : float
        CVODES local error tolerances (SI states: m/s, rad/s, m, rad).
    step : float
        Largest step of the fixed-step methods, s.
    collocation_degree : int
        Collocation points per step (Radau).
    max_steps : int
        CVODES steps allowed between two output times before it gives up.
    """

    method: str = "cvodes"
    relative_tolerance: float = 1e-10
    absolute_tolerance: float = 1e-10
    step: float = 1e-3
    collocation_degree: int = 3
    max_steps: int = 20000

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise SpecificationError(f"method must be one of {', '.join(METHODS)}, got {self.method!r}")
        for name in ("relative_tolerance", "absolute_tolerance", "step"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise SpecificationError(f"{name} must be a positive number, got {value!r}")
        if not (isinstance(self.collocation_degree, int) and 1 <= self.collocation_degree <= 9):
            raise SpecificationError("collocation_degree must be an integer in 1..9")
        if isinstance(self.max_steps, bool) or not (isinstance(self.max_steps, int) and 10 <= self.max_steps <= MAX_STEPS):
            raise SpecificationError(f"max_steps must be an integer in 10..{MAX_STEPS}")
