"""Where a branch of steady states ends ahead of its last known steady state, solved directly.

A branch G(z, λ) = 0 (:mod:`handling.trim.branch_equations`) followed towards growing λ ends
where λ turns back — a fold, G_z singular — or where a validity margin reaches zero (a wheel
lifts off, the Ackermann steer or wheel-slip limit, a wheel sinks to its radius). Both are roots
of small extended systems, solved by Newton from the last steady state (λ_last, z_last):

* the fold: [G = 0; G_z φ = 0; cᵀφ = 1] (Moore and Spence, *SIAM J. Numer. Anal.* 17, 1980), φ
  started from the branch's tangent at the last steady state, which turns into the null vector
  at the fold;
* a margin: [G = 0; h_k = 0], for the margin extrapolated (linearly in λ) to reach zero first:
  from an earlier steady state through the last one, or from the last one to a root beyond the
  validity (a step that converged outside it, or the fold itself where it lies outside).

:func:`end_ahead` returns the earliest such point that keeps every other margin and lies between
λ_last and the first λ known to have no steady state, and says whether it lies within the trust
region of the last steady state (:data:`~handling.trim.homotopy.TRUST`, scaled max norm — the
rule by which the batched trims accept a root as the branch's own, :mod:`handling.trim.connected`).
The robust path (:mod:`handling.trim.robust`) ends its continuation there, and the sweeps of
:mod:`handling.stability` end there.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from .. import interrupts
from ..model import VehicleModel
from ..model.declarations import Margin
from ..typing import FloatArray
from .branch_equations import branch_functions, event_system, fold_system
from .connected import scaled_distance
from .homotopy import TRUST
from .options import TrimOptions
from .residual import robust_start
from .validity import margins, steady_outputs

#: a validity margin counts as kept down to this (rounding at a margin's own zero)
KEPT = -1e-9


@dataclass(frozen=True)
class EndAhead:
    """Where a branch ends: λ there, the trim unknowns ``z`` (with open differentials their speed
    differences too) and every model output ``y``, ``kind`` (``"fold"`` or a margin's reason code),
    the ``margin`` that ends it (None at a fold) and whether it is ``near`` (within the trust region
    of the last steady state)."""

    lam: float
    z: np.ndarray
    y: np.ndarray
    kind: str
    margin: Margin | None
    near: bool


def end_ahead(model: VehicleModel, p: FloatArray, options: TrimOptions, mode: str, fixed: float,
              last: tuple[float, ArrayLike], limit: float, before: tuple[float, ArrayLike] | None = None,
              beyond: FloatArray | None = None) -> EndAhead | None:
    """The end of the branch ``mode`` (λ free, ``fixed`` held) between ``last`` and ``limit``.

    Parameters
    ----------
    model, p, options
        The vehicle's graph, its parameters and the trim options (the validity limits).
    mode : str
        The branch (:data:`~handling.trim.branch_equations.MODES`).
    fixed : float
        The quantity the branch holds.
    last : (float, numpy.ndarray)
        λ and the five trim unknowns of the last steady state.
    limit : float
        The first λ beyond ``last`` known to have no steady state (on the way from ``last``; the
        branch may be followed towards growing or falling λ).
    before : (float, numpy.ndarray), optional
        An earlier steady state of the branch: its margins and the last one's extrapolate to
        where a margin reaches zero.
    beyond : numpy.ndarray, optional
        Trim unknowns of a root at ``limit`` outside the validity (a step that converged there):
        the margins it violates are the candidates, instead of the fold.

    Returns
    -------
    EndAhead or None
        None where neither a fold nor a margin ends the branch between ``last`` and ``limit``.
    """
    functions = branch_functions(model, mode, options)

    def on_branch(lam: float, w: ArrayLike) -> FloatArray:  # Y = (z, λ) of the trim unknowns w at λ
        return np.concatenate([robust_start(model, np.asarray(w, dtype=float), p), [lam]])

    def margins_at(Y: FloatArray) -> FloatArray:
        return np.array(functions(Y, fixed, p)[2]).ravel()

    lam_last, w_last = last[0], np.asarray(last[1], dtype=float)
    Y = on_branch(lam_last, w_last)
    n = Y.size - 1
    _, J, h_last = (np.array(value) for value in functions(Y, fixed, p))
    h_last = h_last.ravel()
    found: list[tuple[FloatArray, int | None]] = []  # (Y, margin index or None)
    outside = []  # (λ, margins) of points beyond the validity, to extrapolate from the last steady state
    if beyond is None:
        seed = np.zeros(n + 1)
        seed[-1] = 1.0
        try:
            tangent = np.linalg.solve(np.vstack([J, seed]), seed)  # (dz/dλ, 1)
        except np.linalg.LinAlgError:
            tangent = None
        if tangent is not None:
            phi = tangent[:n] / np.linalg.norm(tangent[:n])
            fold = _solve(fold_system(model, mode), np.concatenate([Y, phi]), np.concatenate([[fixed], p, phi]))
            if fold is not None:
                h_fold = margins_at(fold[:n + 1])
                if np.all(h_fold >= KEPT):
                    found.append((fold[:n + 1], None))
                else:
                    outside.append((fold[n], h_fold))
    else:
        outside.append((limit, margins_at(on_branch(limit, beyond))))

    def share(lam: float) -> float:  # the way from the last steady state to the limit (λ may grow or fall)
        return (lam - lam_last) / (limit - lam_last)

    crossings = []  # (share of the way, estimated; margin index)
    with np.errstate(divide="ignore", invalid="ignore"):
        for lam_out, h_out in outside:
            part = np.where(h_out < 0, h_last / (h_last - h_out), np.inf)
            k = int(np.argmin(part))
            if np.isfinite(part[k]):
                crossings.append((part[k] * share(lam_out), k))
        if before is not None and share(before[0]) < 0:
            h_before = margins_at(on_branch(*before))
            # each margin linear in the share of the way: h_last at 0, h_before at share(before) < 0
            slope = (h_last - h_before) / (0.0 - share(before[0]))
            reach = np.where(slope < 0, -h_last / slope, np.inf)
            k = int(np.argmin(reach))
            if reach[k] <= 2.0:
                crossings.append((reach[k], k))
    for _, k in sorted(crossings):
        e = np.zeros(h_last.size)
        e[k] = 1.0
        event = _solve(event_system(model, mode, options), Y, np.concatenate([[fixed], p, e, [0.0]]))
        if event is not None:
            found.append((event, k))
            break
    best: tuple[FloatArray, int | None] | None = None
    for Y_end, index in found:
        G, _, h = (np.array(value).ravel() for value in functions(Y_end, fixed, p))
        others = h if index is None else np.delete(h, index)
        if (np.max(np.abs(G)) <= options.tolerance and np.all(others >= KEPT) and -1e-12 <= share(Y_end[n]) <= 1.0
                and (best is None or share(Y_end[n]) < share(best[0][n]))):
            best = (Y_end, index)
    if best is None:
        return None
    Y_end, index = best
    z = Y_end[:n]
    margin = None if index is None else margins(model, options)[index]
    near = bool(scaled_distance(model, p, model.trim_layout.steady(z)[:, None], w_last[:, None])[0] <= TRUST)
    return EndAhead(float(Y_end[n]), z, np.array(steady_outputs(model, z, p)).ravel(),
                    "fold" if margin is None else margin.reason, margin, near)


def _solve(system: ca.Function, start: FloatArray, q: FloatArray) -> FloatArray | None:
    """The root of an extended system from ``start``, or None where Newton does not converge."""
    with interrupts.solver_call() as call:
        root = np.array(system(start, q)).ravel()
    if call.failed:
        return None
    return root if np.all(np.isfinite(root)) else None
