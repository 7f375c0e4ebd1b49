"""Limits of the steady states, solved on the trim equations: the branch connected to straight
driving followed by continuation (:mod:`handling.limits.continuation`) to its farthest point, and
the envelope of a vehicle over speeds or radii (:mod:`handling.limits.envelope`), and every
steady state at one point with its stability and branch (:mod:`handling.limits.equilibria`)."""

from .continuation import Branch, BranchEnd, Fold
from .diagram import SteadyStateDiagram, steady_state_diagram
from ..trim.branch_equations import LIMITED_BY
from .envelope import LimitPoint, LimitsResult, limits
from .equilibria import BranchCheck, EquilibriaResult, Equilibrium, check_trim, equilibria

__all__ = ["Branch", "BranchCheck", "BranchEnd", "EquilibriaResult", "Equilibrium", "Fold", "LIMITED_BY",
           "LimitPoint", "LimitsResult", "SteadyStateDiagram", "check_trim", "equilibria", "limits",
           "steady_state_diagram"]
