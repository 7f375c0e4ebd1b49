"""Where the steady states of a sweep end, solved directly on the branch equations.

A sweep along speed (constant radius, or constant steering input along the mean speed input) is
a branch of steady states G(z, λ) = 0 with λ the speed (:mod:`handling.trim.branch_equations`).
It ends where λ turns back — a fold — or where a validity margin reaches zero; both are solved
directly from the last steady state of the march (:func:`handling.trim.branch_ends.end_ahead`),
and the march closes in on the end with finer speeds (:data:`FINE` per level) until the end lies
within the trust region of its last steady state. :class:`BranchEnd` says what limits the
branch there, with the contacts' use of their friction.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal, Protocol

from ..model import VehicleModel
from ..trim import Trimmer
from ..trim.acceptance import friction_utilisation, utilisation_text
from ..trim.branch_ends import end_ahead
from ..trim.branch_equations import limit_text, limited_by
from ..typing import FloatArray
from ..vehicle import Vehicle


class Analyser(Protocol):
    """What a branch's end reads of the stability analyser (:class:`handling.stability.StabilityAnalyser`,
    whose sweeps ask)."""

    @property
    def model(self) -> VehicleModel: ...
    @property
    def p(self) -> FloatArray: ...
    @property
    def vehicle(self) -> Vehicle: ...
    @property
    def trimmer(self) -> Trimmer: ...

#: speeds per level of the march's closing in on its end, between the last speed with a steady
#: state and the first without
FINE = 16
#: levels of closing in (each cuts the speed interval by FINE, the distance to a fold by √FINE)
LEVELS = 3


@dataclass(frozen=True)
class BranchEnd:
    """The end of a sweep's branch: ``speed`` (λ there), ``limit`` (a key of
    :data:`~handling.trim.branch_equations.LIMITED_BY`) and the contacts' friction ``utilisation``
    there."""

    speed: float
    limit: str
    utilisation: dict
    #: what ``limit`` means (:func:`~handling.trim.branch_equations.limit_text`)
    meaning: str

    def describe(self) -> str:
        """Why the branch ends, in the user's terms."""
        return (f"limited by {self.limit.replace('_', ' ')}: {self.meaning}. Solved directly on the branch "
                f"equations; the contacts use {utilisation_text(self.utilisation)} of their friction there "
                "(highest first)")


def branch_end(analyser: Analyser, mode: str, fixed: float, last: tuple[float, FloatArray],
               before: tuple[float, FloatArray] | None, failed: float) -> BranchEnd | Literal["closer"] | None:
    """The end of the branch between the steady state ``last`` and the speed ``failed``.

    Parameters
    ----------
    analyser : StabilityAnalyser
        Gives the model, its parameters, the vehicle and the trim options.
    mode : {"speed", "mean_speed_input"}
        λ, the free quantity of the branch (:data:`~handling.trim.branch_equations.MODES`).
    fixed : float
        The quantity held: the curvature, or the steering input.
    last, before : (λ, w)
        The last steady state of the march (λ and its five trim unknowns) and the one before it
        (None if there is none): their margins extrapolate to where a margin reaches zero.
    failed : float
        The first λ above ``last`` without a steady state.

    Returns
    -------
    BranchEnd, ``"closer"`` or None
        The end (:func:`~handling.trim.branch_ends.end_ahead`); ``"closer"`` where one was found
        but not within the trust region of ``last`` (close in and ask again); None where neither
        a fold nor a margin ends the branch between ``last`` and ``failed``.
    """
    model = analyser.model
    end = end_ahead(model, analyser.p, analyser.trimmer.options, mode, fixed, last, failed, before=before)
    if end is None:
        return None
    if not end.near:
        return "closer"
    utilisation = friction_utilisation(analyser.vehicle, model.contact_names, model.output_dict(end.y))
    limit = limited_by(end.kind, utilisation)
    return BranchEnd(end.lam, limit, utilisation, limit_text(model, limit))
