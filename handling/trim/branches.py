"""Pseudo-arclength continuation of a branch of steady states, to where it ends.

From a verified steady state (straight driving at a speed, or a slow turn on a radius) the branch
is followed in the free quantity λ (:mod:`handling.trim.branch_equations`) with a tangent predictor
and Keller's arclength corrector, the tangent solved from the exact Jacobian, the step adapted
to the corrector's work. The branch *ends* at the first of

* a **fold**: λ turns back (the λ-component of the tangent changes sign) — located on the
  minimally extended system (Moore–Spence), so the limit is the turning point itself, not the
  last step before it;
* an **asymptote**: λ tends to a limit while an input (a side's track speed) grows without
  bound — the contacts are saturated and more input gives no more turn;
* a **validity margin** reaching zero: a wheel lifts off, the steer angle or a wheel slip of an
  Ackermann vehicle reaches the validity limit, a wheel sinks to its radius, the vehicle stops
  going forward — located by solving the branch equations with that margin at zero.

This is what continuation codes (AUTO, MATCONT) do for the limit points of a branch; no
bisection on trims is involved. The limits (:mod:`handling.limits`), the search for every steady
state and the certificate of every trim (:mod:`handling.trim.connected`, which traces the branch
from straight driving where its cheap homotopies fail) follow the same branches with this class.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike

from .. import interrupts
from ..errors import TrimError
from ..model import VehicleModel
from ..model.declarations import Margin
from ..typing import FloatArray
from .branch_equations import branch_functions, corrector, event_system, fold_system, scales, unknown_count
from .options import TrimOptions
from .validity import margins

#: most continuation steps per branch
MAX_STEPS = 600
#: scaled arclength steps: first, largest, smallest
FIRST_STEP, MAX_STEP, MIN_STEP = 0.02, 0.08, 1e-7
#: a branch whose scaled coordinates grow beyond this (a speed 100 times the reference: a track
#: or wheel spinning freely) has reached its asymptote: the ground is saturated
SATURATION = 100.0
#: a margin that cannot be located on its equations is closed in on down to this step
LOCATE_STEP = 1e-4
#: a saturated branch ends once λ is this close (relative) to its asymptote
ASYMPTOTE = 1e-3
#: after a fold the branch is followed back until λ falls below this share of the farthest fold
RETURN = 0.5


@dataclass
class BranchEnd:
    """Where a branch ends.

    Attributes
    ----------
    kind : str
        ``"fold"``, a margin's reason (``"lift_off"``, ``"steer_limit"``, ``"wheel_spin"``,
        ``"too_deep"``, ``"wrong_direction"``), ``"saturation"`` (λ tends to an asymptote while an
        input grows without bound: the ground is saturated, :data:`SATURATION`), ``"bound"`` (λ
        reached ``bound`` without an end) or ``"stalled"`` (the corrector failed at the smallest
        step, or :data:`MAX_STEPS` were taken) or ``"watched"`` (the
        watcher of :meth:`Branch.follow` ended the trace).
    Y : numpy.ndarray
        (z, λ) at the end.
    margin : Margin or None
        The margin that ended the branch.
    path : list of numpy.ndarray
        The accepted points Y along the way (the start first, the end last).
    steps : int
    exact : bool
        False when the end could not be located on its own equations (the extended system of the
        fold, or the margin at zero, did not converge): ``Y`` is then the last verified steady
        state before it (a margin: within :data:`LOCATE_STEP` of scaled arclength).
    """

    kind: str
    Y: np.ndarray
    margin: Margin | None = None
    path: list = field(default_factory=list, repr=False)
    steps: int = 0
    exact: bool = True
    folds: list = field(default_factory=list)


class Branch:
    """The branch of steady states of ``model`` with λ free and the other quantity ``fixed``.

    Parameters
    ----------
    model : VehicleModel
    p : numpy.ndarray
    mode : {"curvature", "speed"}
        The free quantity λ.
    fixed : float
        The speed (mode ``"curvature"``) or the curvature (mode ``"speed"``).
    options : TrimOptions
        The validity limits (steer angle, wheel slip).
    """

    def __init__(self, model: VehicleModel, p: FloatArray, mode: str, fixed: float, options: TrimOptions) -> None:
        self.model, self.p, self.mode, self.fixed, self.options = model, np.asarray(p, dtype=float), mode, float(fixed), options
        self.n = unknown_count(model)
        self.functions = branch_functions(model, mode, options)
        self.margins = margins(model, options)
        reference = fixed if mode in ("curvature", "steering_input") else 10.0
        self.scale = scales(model, mode, reference)
        self._last: tuple[bytes, tuple[FloatArray, FloatArray, FloatArray]] | None = None

    def evaluate(self, Y: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(G, J, h) at Y as arrays (the last evaluation is kept: a corrected point is checked and
        then stepped from)."""
        key = np.asarray(Y, dtype=float).tobytes()
        if self._last is None or self._last[0] != key:
            G, J, h = self.functions(Y, self.fixed, self.p)
            self._last = (key, (np.array(G).ravel(), np.array(J), np.array(h).ravel()))
        return self._last[1]

    def _tangent(self, Y: FloatArray, previous: FloatArray, J: FloatArray | None = None) -> FloatArray:
        """The unit tangent (in scaled coordinates) oriented along ``previous`` (``J``: dG/dY at Y,
        if already evaluated)."""
        if J is None:
            _, J, _ = self.evaluate(Y)
        Js = J * self.scale[None, :]
        A = np.vstack([Js, previous[None, :]])
        b = np.zeros(self.n + 1)
        b[-1] = 1.0
        t = np.linalg.solve(A, b)
        return t / np.linalg.norm(t)

    def _correct(self, Yp: FloatArray, t: FloatArray) -> FloatArray | None:
        q = np.concatenate([[self.fixed], self.p, t, Yp, self.scale])
        with interrupts.solver_call() as call:
            Y = np.array(corrector(self.model, self.mode)(Yp, q)).ravel()
        if call.failed:
            return None
        G, _, _ = self.evaluate(Y)
        if not (np.all(np.isfinite(Y)) and np.max(np.abs(G)) <= self.options.tolerance):
            return None
        return Y

    def polish(self, Y: ArrayLike) -> FloatArray:
        """Y solved on the branch equations at its own λ (the corrector along λ).

        Raises
        ------
        TrimError
            If Newton does not converge there.
        """
        Y = np.asarray(Y, dtype=float)
        along = np.zeros(self.n + 1)
        along[-1] = 1.0
        solved = self._correct(Y, along)
        if solved is None:
            raise TrimError("the trim does not solve the branch equations; the branch cannot start there")
        return solved

    def follow(self, start: FloatArray, direction: float = 1.0, bound: float = math.inf, return_share: float = RETURN,
               max_step: float = MAX_STEP,
               watch: Callable[[FloatArray, FloatArray], object] | None = None) -> BranchEnd:
        """Follow the branch from the steady state ``start`` = (z, λ) towards growing λ·direction,
        through its folds, until it ends, λ·direction reaches ``bound``, or, after a fold,
        λ·direction falls below ``return_share`` of the farthest fold (0: until the branch returns
        to λ = 0). ``max_step`` bounds the scaled arclength step near the start (a finer trace).
        ``watch(a, b)``, if given, is called with the two ends of every piece of the path as it is
        added; when it returns True the trace ends there (kind ``"watched"``).

        Raises
        ------
        TrimError
            If ``start`` is not on the branch or violates a margin.
        """
        Y = np.asarray(start, dtype=float).copy()
        G, _, h = self.evaluate(Y)
        if not np.max(np.abs(G)) <= 10 * self.options.tolerance or np.any(h < 0):  # a start from another solve
            raise TrimError("the start of the branch is not a valid steady state")
        seed = np.zeros(self.n + 1)
        seed[-1] = direction
        t = self._tangent(Y, seed)
        if t[-1] * direction < 0:
            t = -t
        step, path, steps, folds, reach = FIRST_STEP, [Y.copy()], 0, [], math.inf

        def watched() -> bool:  # the watcher stops the trace at the piece just added
            return watch is not None and len(path) > 1 and bool(watch(path[-2], path[-1]))

        while steps < MAX_STEPS:
            steps += 1
            Yp = Y + step * self.scale * t
            Y_new = self._correct(Yp, t)
            if Y_new is None or np.linalg.norm((Y_new - Yp) / self.scale) > 0.5 * step + 1e-12:
                step *= 0.5
                if step < MIN_STEP:
                    return BranchEnd("stalled", Y, path=path, steps=steps)
                continue
            _, J_new, h_new = self.evaluate(Y_new)
            crossed = [k for k in range(len(h_new)) if h_new[k] < 0]
            t_new = self._tangent(Y_new, t, J_new)
            if crossed:
                end = self._event(Y, Y_new, crossed, path, steps, exact_only=step > LOCATE_STEP)
                if end is None:  # not located from this far: close in with shorter steps
                    step *= 0.5
                    continue
                if (t_new[-1] < 0) != (t[-1] < 0):
                    # the step also passed a fold: inside every margin, it comes before the margin's
                    # end on the branch (the ASWV on 15 m folds at 4.6147 m/s, and its front wheel
                    # reaches the slip limit just after, at 4.6137 m/s on the returning sheet)
                    fold = self._fold(Y, Y_new, t, t_new)
                    if fold.exact:
                        folds.append(dataclasses.replace(fold, after=len(path) - 2))
                end.folds = folds
                if watched():
                    end.kind = "watched"
                return end
            if (t_new[-1] < 0) != (t[-1] < 0):  # λ turns: a fold between Y and Y_new
                folds.append(dataclasses.replace(self._fold(Y, Y_new, t, t_new), after=len(path) - 1))
                reach = max(direction * fold.Y[-1] for fold in folds)
            path.append(Y_new.copy())
            if watched():
                return BranchEnd("watched", Y_new, path=path, steps=steps, folds=folds)
            path.pop()
            if folds and direction * Y_new[-1] < return_share * reach:
                path.append(Y_new)
                return BranchEnd("returned", Y_new, path=path, steps=steps, folds=folds)
            if direction * Y_new[-1] >= bound:
                path.append(Y_new)
                return BranchEnd("bound", Y_new, path=path, steps=steps, folds=folds)
            size = float(np.max(np.abs(Y_new / self.scale)))
            if size > SATURATION:
                # λ against the inverse of the growing input is straight near the asymptote:
                # stop once λ is within ASYMPTOTE of the extrapolated limit
                previous = float(np.max(np.abs(Y / self.scale)))
                slope = (Y_new[-1] - Y[-1]) / (1 / size - 1 / previous)
                limit = Y_new[-1] - slope / size
                if abs(Y_new[-1] - limit) <= ASYMPTOTE * abs(limit) or size > 1e3 * SATURATION:
                    path.append(Y_new)
                    return BranchEnd("saturation", Y_new, path=path, steps=steps, folds=folds)
            Y, t = Y_new, t_new
            path.append(Y.copy())
            step = min(step * 1.4, max_step * max(1.0, size / 2.0))  # long steps far out, where the branch is straight
        return BranchEnd("stalled", Y, path=path, steps=steps, folds=folds)

    def _event(self, Y: FloatArray, Y_new: FloatArray, crossed: list[int], path: list[FloatArray], steps: int,
               exact_only: bool) -> BranchEnd | None:
        """The first margin to reach zero between Y and Y_new, located on the branch."""
        _, _, h = self.evaluate(Y)
        _, _, h_new = self.evaluate(Y_new)
        # linear estimate of where each crossed margin reaches its level; the earliest ends the branch
        fractions = {k: h[k] / (h[k] - h_new[k]) for k in crossed}
        k = min(fractions, key=fractions.__getitem__)
        e = np.zeros(len(self.margins))
        e[k] = 1.0
        q = np.concatenate([[self.fixed], self.p, e, [0.0]])
        # from the interpolated point, then from the last point inside (a clamped margin, such as a
        # normal load held at zero past lift-off, has no slope to follow outside)
        Y_end: FloatArray | None = None
        for guess in (Y + fractions[k] * (Y_new - Y), Y):
            with interrupts.solver_call() as call:
                trial = np.array(event_system(self.model, self.mode, self.options)(guess, q)).ravel()
            if call.failed:
                continue
            G, _, h_end = self.evaluate(trial)
            others = np.delete(h_end, k)
            if (np.all(np.isfinite(trial)) and np.max(np.abs(G)) <= self.options.tolerance and np.all(others >= -1e-9)
                    and abs(h_end[k]) <= 1e-9):
                Y_end = trial
                break
        exact = Y_end is not None
        if Y_end is None:
            if exact_only:
                return None
            Y_end = Y  # the last verified state inside, within LOCATE_STEP of the end
        path.append(Y_end)
        return BranchEnd(self.margins[k].reason, Y_end, self.margins[k], path=path, steps=steps, exact=exact)

    def _fold(self, Y: FloatArray, Y_new: FloatArray, t: FloatArray, t_new: FloatArray) -> "Fold":
        """The turning point of λ between Y and Y_new, on the extended system."""
        # the tangent's λ-component passes through zero: interpolate the point and the null vector there
        a = t[-1] / (t[-1] - t_new[-1])
        guess = Y + a * (Y_new - Y)
        phi = ((1 - a) * t[:-1] + a * t_new[:-1]) * self.scale[:-1]
        c = phi / float(phi @ phi)
        q = np.concatenate([[self.fixed], self.p, c])
        with interrupts.solver_call() as call:
            system = fold_system(self.model, self.mode)
            root: FloatArray | None = np.array(system(np.concatenate([guess, phi]), q)).ravel()
        if call.failed:
            root = None
        sign = np.sign(t[-1])
        if root is not None and np.all(np.isfinite(root)):
            Y_end = root[: self.n + 1]
            G, _, h = self.evaluate(Y_end)
            if (np.max(np.abs(G)) <= self.options.tolerance and np.all(h >= 0)
                    and Y_end[-1] * sign >= max(Y[-1] * sign, Y_new[-1] * sign) - 1e-12
                    and np.linalg.norm((Y_end - guess) / self.scale) <= np.linalg.norm((Y_new - Y) / self.scale)):
                return Fold(Y_end, True)
        # the extended system did not converge: the better of the two verified points around the fold
        return Fold(Y if Y[-1] * sign >= Y_new[-1] * sign else Y_new, False)


@dataclass(frozen=True)
class Fold:
    """A turning point of λ on a branch: ``Y`` = (z, λ) there; ``exact`` False when the extended
    system did not converge and ``Y`` is the verified state of the last step next to it; ``after``
    the index of the path point it follows."""

    Y: np.ndarray
    exact: bool
    after: int = 0
