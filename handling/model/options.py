"""Numerical and modelling choices of the model graph that are not vehicle parameters."""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import SpecificationError
from .parts import check_parts

SLIP_FORMS = ("sliding", "thesis")

#: Options of the batched trim's SX Functions (the trim residual and the fused trim point):
#: common subexpressions eliminated. The load loop's unrolled Newton steps repeat much of the
#: contact model; sharing the repeats makes the batched trim about a quarter faster. Other
#: Functions are left as built: the elimination costs construction time that grows fast with the
#: graph (3.8 s instead of 0.4 s for the stability derivatives of the open-differential ASWV),
#: which their uses do not win back.
SX_OPTIONS = {"cse": True}

#: Fewest Newton steps on the load/acceleration loop with an open differential (see
#: :class:`VehicleModel`): the loop is then only nearly affine in the accelerations.
OPEN_LOAD_ITERATIONS = 4


@dataclass(frozen=True)
class ModelOptions:
    """Numerical and modelling choices that are not vehicle parameters.

    Attributes
    ----------
    slip : {"sliding", "thesis"}
        ``"sliding"`` (default, docs/design.md §3 decision): slip from the pad's sliding velocity over
        the peripheral speed, valid in every direction of motion. ``"thesis"``: the thesis's
        forward-traction slips (3.50–3.61), singular in point turns and at standstill.
    speed_scale : float
        ε, m/s, of the smoothed absolute values of peripheral and rolling speeds (slips, rolling
        resistance, slip angle, drag). Relative effect ≤ (ε/V)²/2 on any result at speed V:
        5e-5 at 1 m/s for the default 0.01 m/s.
    slip_scale : float
        η of the smoothed resultant slip in the force laws (see
        :func:`~handling.physics.flexible_pad_force` and :mod:`handling.force_laws`).
    load_iterations : int
        Newton steps that resolve the load/acceleration loop inside the graph (see
        :class:`VehicleModel`). One (the default) is exact to rounding while no wheel lifts
        off; past a lift-off the state is flagged (``lift_off``) and trims and transients refuse
        it; more steps settle the clamped loads there. (A second step costs a third more
        graph — 1648 against 1206 instructions for the 10RWTV — for nothing valid.) With an open differential (``driveline = "open"``) the loop is no
        longer affine in the accelerations, and the model takes at least
        :data:`OPEN_LOAD_ITERATIONS` steps.
    differential_iterations : int
        Newton steps that resolve the equal-torque condition of an open differential for given
        accelerations (``driveline = "open"`` only; see :class:`VehicleModel`).
    terrain_points : int
        Gauss–Legendre points per road wheel's share of a track for the laws that act along the
        track (``bekker_janosi``, ``merritt_steeds``; :mod:`handling.model.soft_ground`). The
        default 8 puts the tractive effort at full slip (the hardest case) within 7e-5 of its
        converged value for the 10RWTV's 0.45 m shares, 2e-4 for the 8RWTV's and 6e-4 for the
        6RWTV's 1.5 m shares (measured on sandy loam; tests/test_soft_ground.py); in turns within
        1e-10. Raise it for longer shares.
        On soft ground the load loop is not affine in the accelerations (the compaction grows
        faster than the load), so the model takes at least :data:`OPEN_LOAD_ITERATIONS` steps there.
    parts : tuple of ModelPart
        Parts with states of their own added to the model, in order (:mod:`handling.model.parts`);
        none by default.
    """

    slip: str = "sliding"
    speed_scale: float = 0.01
    slip_scale: float = 1e-8
    load_iterations: int = 1
    differential_iterations: int = 8
    terrain_points: int = 8
    parts: tuple = ()

    def __post_init__(self) -> None:
        if self.slip not in SLIP_FORMS:
            raise SpecificationError(f"slip must be one of {SLIP_FORMS}, got {self.slip!r}")
        if not self.speed_scale > 0 or not self.slip_scale > 0:
            raise SpecificationError("speed_scale and slip_scale must be > 0")
        if not (isinstance(self.load_iterations, int) and self.load_iterations >= 1):
            raise SpecificationError("load_iterations must be an integer >= 1")
        if not (isinstance(self.differential_iterations, int) and self.differential_iterations >= 1):
            raise SpecificationError("differential_iterations must be an integer >= 1")
        if not (isinstance(self.terrain_points, int) and 1 <= self.terrain_points <= 64):
            raise SpecificationError("terrain_points must be an integer from 1 to 64")
        check_parts(self.parts)
