"""Limits of the steady states, solved on the trim equations: the branch connected to straight
driving followed by continuation (:mod:`handling.limits.continuation`) to its farthest point, and
the envelope of a vehicle over speeds or radii (:mod:`handling.limits.envelope`)."""

from .continuation import Branch, BranchEnd, Fold
from .envelope import LIMITED_BY, LimitPoint, LimitsResult, limits

__all__ = ["Branch", "BranchEnd", "Fold", "LIMITED_BY", "LimitPoint", "LimitsResult", "limits"]
