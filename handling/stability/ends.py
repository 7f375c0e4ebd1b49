"""Where the steady states of a sweep end, solved directly on the branch equations.

A sweep along speed (constant radius, or constant steering input along the mean speed input) is
a branch of steady states G(z, λ) = 0 with λ the speed (:mod:`handling.trim.branch_equations`).
It ends where λ turns back — a fold, g_z singular — or where a validity margin reaches zero (a
wheel lifts off, the steer angle or a wheel's slip reaches its limit, a wheel sinks to its
radius). Both are roots of small extended systems, solved from the last steady state of the
march:

* the fold: Newton on [G = 0; G_z φ = 0; cᵀφ = 1] (Moore and Spence, *SIAM J. Numer. Anal.* 17,
  1980), φ started from the branch's tangent there, which turns into the null vector at the fold;
* a margin: Newton on [G = 0; h_k = 0] for the margin that the march's last two steady states
  extrapolate to zero first (linear in λ).

:func:`branch_end` accepts the earliest such point only when it lies between the last speed with
a steady state and the first without, keeps every other margin, and is within the trust region of
the last steady state (scaled max norm :data:`~handling.trim.homotopy.TRUST`, the rule by which
the batched trims accept a root as the branch's own, :mod:`handling.trim.connected`). The march
closes in on the end with finer speeds until it is (:data:`FINE` per level).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import interrupts
from ..trim import connected as branch
from ..trim.acceptance import friction_utilisation, utilisation_text
from ..trim.branch_equations import LIMITED_BY, branch_functions, event_system, fold_system, limited_by, unknown_count
from ..trim.residual import UNKNOWNS, robust_start
from ..trim.validity import margins, steady_outputs

#: speeds per level of the march's closing in on its end, between the last speed with a steady
#: state and the first without
FINE = 16
#: levels of closing in (each cuts the speed interval by FINE, the distance to a fold by √FINE)
LEVELS = 3
#: the branch equations at an end (max norm, scaled as the trims)
TOLERANCE = 1e-9


@dataclass(frozen=True)
class BranchEnd:
    """The end of a sweep's branch: ``speed`` (λ there), ``limit`` (a key of
    :data:`~handling.trim.branch_equations.LIMITED_BY`), the trim unknowns ``z`` and the model
    outputs ``y`` there, and the contacts' friction ``utilisation``."""

    speed: float
    limit: str
    z: np.ndarray
    y: np.ndarray
    utilisation: dict

    def describe(self) -> str:
        """Why the branch ends, in the user's terms."""
        return (f"limited by {self.limit.replace('_', ' ')}: {LIMITED_BY[self.limit]}. Solved directly on the branch "
                f"equations; the contacts use {utilisation_text(self.utilisation)} of their friction there "
                "(highest first)")


def branch_end(analyser, mode: str, fixed: float, last: tuple, before: tuple | None, failed: float):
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
        The end; ``"closer"`` where one was found but not within the trust region of ``last``
        (close in and ask again); None where neither a fold nor a margin ends the branch between
        ``last`` and ``failed``.
    """
    model, p, options = analyser.model, analyser.p, analyser.trimmer.options
    n = unknown_count(model)
    functions = branch_functions(model, mode, options)
    lam, w = last
    Y = np.concatenate([robust_start(model, np.asarray(w, dtype=float), p), [lam]])
    G, J, h = (np.array(value) for value in functions(Y, fixed, p))
    J, h = np.array(J), h.ravel()
    seed = np.zeros(n + 1)
    seed[-1] = 1.0
    try:
        tangent = np.linalg.solve(np.vstack([J, seed]), seed)  # (dz/dλ, 1)
    except np.linalg.LinAlgError:
        return None
    candidates = []
    phi = tangent[:n] / np.linalg.norm(tangent[:n])
    fold = _solve(fold_system(model, mode), np.concatenate([Y, phi]), np.concatenate([[fixed], p, phi]))
    if fold is not None:
        candidates.append((fold[:n + 1], "fold", None))
    if before is not None and before[0] < lam:
        Y_before = np.concatenate([robust_start(model, np.asarray(before[1], dtype=float), p), [before[0]]])
        h_before = np.array(functions(Y_before, fixed, p)[2]).ravel()
        slope = (h - h_before) / (lam - before[0])
        with np.errstate(divide="ignore", invalid="ignore"):
            reach = np.where(slope < 0, lam - h / slope, np.inf)
        k = int(np.argmin(reach))
        if reach[k] <= failed + (failed - lam):
            e = np.zeros(h.size)
            e[k] = 1.0
            event = _solve(event_system(model, mode, options), Y, np.concatenate([[fixed], p, e, [0.0]]))
            if event is not None:
                candidates.append((event, margins(model, options)[k].reason, k))
    found = None
    for Y_end, kind, margin in candidates:
        G_end, _, h_end = (np.array(value).ravel() for value in functions(Y_end, fixed, p))
        others = h_end if margin is None else np.delete(h_end, margin)
        if (np.max(np.abs(G_end)) <= TOLERANCE and np.all(others >= -1e-9)
                and lam - 1e-12 * abs(lam) <= Y_end[-1] <= failed and (found is None or Y_end[-1] < found[0][-1])):
            found = (Y_end, kind)
    if found is None:
        return None
    Y_end, kind = found
    z = Y_end[:n]
    if branch.scaled_distance(model, p, z[:UNKNOWNS, None], np.asarray(w, dtype=float)[:, None])[0] > branch.TRUST:
        return "closer"
    y = np.array(steady_outputs(model, z, p)).ravel()
    utilisation = friction_utilisation(analyser.vehicle, model.contact_names, model.output_dict(y))
    return BranchEnd(float(Y_end[-1]), limited_by(kind, utilisation), z, y, utilisation)


def _solve(system, start: np.ndarray, q: np.ndarray) -> np.ndarray | None:
    """The root of an extended system from ``start``, or None where Newton does not converge."""
    try:
        root = np.array(system(start, q)).ravel()
    except RuntimeError as error:
        interrupts.check(error)
        return None
    interrupts.check()
    return root if np.all(np.isfinite(root)) and math.isfinite(float(np.max(np.abs(root)))) else None
