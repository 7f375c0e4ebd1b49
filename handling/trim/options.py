"""Solver settings of a trim (not vehicle parameters)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import SpecificationError
from ..units import to_si

#: Newton iterations of one continuation step (the first solve from the guess has ``max_iter``).
CONTINUATION_MAX_ITER = 20


@dataclass(frozen=True)
class TrimOptions:
    """Solver settings of a trim.

    Attributes
    ----------
    tolerance : float
        A trim is a success when the scaled equilibrium residual — ``|m u̇|/(m g)``, ``|m v̇|/(m g)``
        and ``|I_z ṙ|/(m g L)`` — and the specification residuals are all below it.
    max_iter : int
        Newton iterations of the robust solve from the first guess.
    batch_iterations : int
        Newton iterations (no line search) of the batched pass that every point goes through
        first (:mod:`handling.trim.engine`).
    min_step : float
        Smallest continuation step (fraction of the way from straight driving) before giving up.
    max_steer_angle : float
        Validity limit of an Ackermann trim, rad (default 60°). The model has equilibria with
        the steered wheels near 90° that are driven sideways by spinning wheels (a power slide
        with a locked drive); no road wheel steers that far, so such roots are not accepted as
        the answer to "which steering input holds this turn".
    max_wheel_slip : float
        Validity limit of an Ackermann trim: the largest longitudinal slip ``|s_x|`` of any wheel
        (default 0.5). The locked drive also has equilibria in which a front wheel spins at
        nearly twice the ground speed (a power slide, e.g. 25 m at 13 m/s with δ = 52° and
        s_x = 0.99 on the inner front wheel); the normal turns of the thesis's ASWV stay below
        0.25. Skid steerers are not limited: their inner side slips by design.
    connected_only : bool
        Return only steady states certified to lie on the branch connected to straight driving
        (default; :mod:`handling.trim.connected`). False: any verified steady state the solver
        finds (``connected`` is then None: not assessed).
    """

    tolerance: float = 1e-9
    max_iter: int = 60
    batch_iterations: int = 15
    min_step: float = 1.0 / 512
    max_steer_angle: float = to_si("steer_angle", 60.0)
    max_wheel_slip: float = 0.5
    connected_only: bool = True

    def __post_init__(self) -> None:
        if not (isinstance(self.tolerance, (int, float)) and self.tolerance > 0):
            raise SpecificationError("TrimOptions.tolerance must be a number > 0")
        for name in ("max_iter", "batch_iterations"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= 1000:
                raise SpecificationError(f"TrimOptions.{name} must be an integer in 1..1000")
        if not (isinstance(self.min_step, (int, float)) and 0 < self.min_step < 1):
            raise SpecificationError("TrimOptions.min_step must be in (0, 1)")
        if not (isinstance(self.max_steer_angle, (int, float)) and 0 < self.max_steer_angle < math.pi / 2):
            raise SpecificationError("TrimOptions.max_steer_angle must be in (0, pi/2) rad")
        if not (isinstance(self.max_wheel_slip, (int, float)) and self.max_wheel_slip > 0):
            raise SpecificationError("TrimOptions.max_wheel_slip must be a number > 0")
        if not isinstance(self.connected_only, bool):
            raise SpecificationError("TrimOptions.connected_only must be True or False")
