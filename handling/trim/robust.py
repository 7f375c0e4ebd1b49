"""The robust path of a trim: Newton with line search, then continuation from straight driving.

Points that the batched pass (:mod:`handling.trim.engine`) does not solve come here one by one.
:class:`RobustSolver` first runs CasADi's ``newton`` rootfinder with line search from the first
guess; if that gives no verified steady state it follows the turn from straight driving — the
same specification with the turning quantities scaled by λ from 0 to 1 — with a secant predictor
and step halving. A point whose answer must be connected to straight driving, on a path that is a
branch from there (``connected``, :meth:`RobustSolver.group`), follows that path at once: the
answer is where the path arrives, or why it ends. Where a specification holds two turning
quantities (straight driving would fix no speed), the path runs in curvature and speed to the
guess's turn and a last solve returns to the specification. Every accepted state is verified by
:func:`handling.trim.acceptance.verify`; the outcome is a verified steady state, or the reason
there is none in the user's terms: how far the turn could be followed and which contacts saturate
there, or which wheel lifts off on the way.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike

from .. import interrupts
from ..model import LinearCriteria, VehicleModel
from ..typing import FloatArray
from ..vehicle import Vehicle
from ..units import to_shown
from .acceptance import REASONS, friction_utilisation, reason_text, sinkage_limit, speed_asked, success_message, utilisation_text, verify
from .branch_ends import EndAhead, end_ahead
from .guess import initial_guess
from .options import TrimOptions
from .residual import robust_functions, robust_solvers, robust_start, steady_outputs_function
from .spec import TURNING, Specification, implied_direction, straight_origin

#: The path of a specification with two turning quantities.
PATH_KEYS = ("curvature", "speed")
#: The share of the way to an end of the path found outside the trust region that the next step takes.
APPROACH = 0.8
#: Paths that are branches of :mod:`~handling.trim.branch_equations`: the canonical keys -> (the
#: branch's mode, the place in the keys of its free quantity, of its fixed one)
PATH_BRANCHES: dict[tuple[str, ...], tuple[str, int, int]] = {
    ("curvature", "speed"): ("curvature", 0, 1), ("mean_speed_input", "steering_input"): ("steering_input", 1, 0)}


def _straight_terms(keys: Sequence[str], origin: Iterable[float], implied: str | None) -> str:
    """The straight driving a path starts from, in the quantities the user gave: ``at 7 m/s``, ``at a
    mean speed input of 7 m/s``; ``implied`` says where the speed of a turn given by two turning
    quantities comes from."""
    parts = []
    for key, value in zip(keys, origin):
        if key in TURNING:
            continue
        if key == "speed":
            parts.append(f"at {value:g} m/s" + (f" ({implied})" if implied else ""))
        elif key == "mean_speed_input":
            parts.append(f"at a mean speed input of {value:g} m/s")
        else:
            parts.append(f"at {key} = {value:g} m/s")
    return " and ".join(parts) or "from rest"


@dataclass
class Outcome:
    """What the robust path found for one point.

    Attributes
    ----------
    code : str
        ``"ok"`` or a reason code (:data:`~handling.trim.acceptance.REASONS`).
    message : str
    w : numpy.ndarray or None
        The verified steady state (None on failure).
    residual : float
    y : numpy.ndarray or None
        Every model output at ``w``.
    iterations, steps : int
        Newton iterations and solves spent.
    closest : tuple or None
        On failure after continuation: ``(w, y, specification point)`` of the nearest verified
        steady state along the path.
    ended : BranchEnd or None
        On a failure at the end of the path's branch, or at its straight-driving start: where, so
        that the other points beyond it are decided without their own path (:meth:`RobustSolver.beyond`).
    """

    code: str
    message: str
    w: np.ndarray | None = None
    residual: float = math.nan
    y: np.ndarray | None = None
    iterations: int = 0
    steps: int = 0
    closest: tuple | None = None
    ended: "BranchEnd | None" = None


@dataclass(frozen=True)
class BranchEnd:
    """Where the path of one point ended, for every point whose path is the same branch beyond it.

    Attributes
    ----------
    group : tuple
        :meth:`RobustSolver.group` of the points that share the branch (the keys, the held value,
        the side and the direction of travel).
    free_end : float or None
        The branch's free quantity (the curvature, or the steering input) at the end; None where
        the path failed at its straight-driving start (every point of the group fails alike).
    code, kind : str
        The outcome's reason, and the end's own kind (a margin's reason, or a fold).
    w, y : numpy.ndarray or None
        The state and the outputs at the end.
    ended : tuple or None
        ``(kind, w, y, values)`` of a margin end (None: a fold or the saturation asymptote).
    contact : str or None
        The contact whose margin ends the path, where known.
    message : str
        The outcome's message of a failure at the start (independent of the point).
    """

    group: tuple
    free_end: float | None
    code: str
    kind: str = ""
    w: np.ndarray | None = None
    y: np.ndarray | None = None
    ended: tuple | None = None
    contact: str | None = None
    message: str = ""


class RobustSolver:
    """Newton with line search and continuation for one vehicle.

    Parameters
    ----------
    vehicle : Vehicle
    model : VehicleModel
        Its graph.
    p : numpy.ndarray
        Its parameter vector.
    options : TrimOptions
    linear : LinearCriteria
        The linear model at static loads (first guesses of the path's start).
    compiled : bool or None
        Evaluate the Newton solves' residual and Jacobian compiled to C (True), on CasADi's
        virtual machine (False), or compiled only where they already are (None, the default):
        :func:`~handling.trim.residual.robust_functions`. The engine gives a run's robust path the
        setting of its batched pass (:func:`~handling.trim.engine.compile_for`).
    """

    def __init__(self, vehicle: Vehicle, model: VehicleModel, p: np.ndarray, options: TrimOptions,
                 linear: LinearCriteria, compiled: bool | None = None):
        self.vehicle, self.model, self.p, self.options, self.linear = vehicle, model, p, options, linear
        self.compiled = compiled

    # ------------------------------------------------------------------ one solve
    def _attempt(self, keys: tuple[str, str], values: FloatArray, guess: ArrayLike,
                 short: bool = False) -> tuple[FloatArray | None, float, int]:
        """Newton from ``guess``: (w, residual, iterations), w None unless it converged."""
        solver, step = robust_solvers(self.model, keys, self.options.max_iter, self.compiled)
        solver = step if short else solver
        q = np.concatenate([values, self.p])
        with interrupts.solver_call() as call:  # the solver may give up (or the user interrupt it)
            z = np.array(solver(robust_start(self.model, np.asarray(guess, dtype=float), self.p), q)).ravel()
            iterations = int(solver.stats().get("iter_count", 0))
        if call.failed:
            return None, math.inf, self.options.max_iter
        if not np.all(np.isfinite(z)):
            return None, math.inf, iterations
        w = self.model.trim_layout.steady(z)
        check = robust_functions(self.model, keys, self.compiled)[0]
        residual = float(np.max(np.abs(np.array(check(z, q)).ravel())))
        if not math.isfinite(residual) or residual > self.options.tolerance:
            return None, residual, iterations
        return w, residual, iterations

    def _outputs(self, w: FloatArray) -> FloatArray:
        return np.array(steady_outputs_function(self.model)(w, self.p)).ravel()

    def _check(self, keys: tuple[str, str], values: FloatArray, w: FloatArray | None, residual: float,
               direction: float) -> tuple[str, FloatArray | None]:
        """The acceptance code of a converged root and its outputs."""
        if w is None:
            return "not_converged", None
        y = self._outputs(w)
        spec = Specification(keys, values[:, None], keys, values[:, None])
        code = verify(self.model, self.options, spec, w[:, None], np.array([residual]), y[:, None],
                      np.array([direction]))[0]
        return code, y

    def _beyond_kinematic_limit(self, w: FloatArray) -> str | None:
        """The reason of the first kinematic part margin (``Margin.kinematic``: the roll model's
        ``rollover``) that fails at the straight-driving guess ``w``, or None. Its value there is that
        of every straight state at the speed; beyond such a limit the trim may not converge at all
        (beyond rollover a side in the air leaves its speed input without effect, and the Jacobian
        singular), so the margin says why."""
        kinematic = [m for m in self.model.part_margins if m.kinematic]
        if not kinematic or not np.all(np.isfinite(w)):
            return None
        layout = self.model.trim_layout
        steady = np.array(layout.outputs(self.model, layout.start(self.model, w, self.p), self.p)).ravel()
        return next((m.reason for m in kinematic if steady[self.model.output_index(m.named_output)] < 0), None)

    def prepare(self, spec: Specification) -> None:
        """Compile now, in the calling thread, what the Newton solves of ``spec``'s points will
        evaluate (:func:`~handling.trim.residual.robust_functions`; nothing where this solver is
        not compiled): the engine decides a run's branches on worker threads, and a compile begun
        in the main thread is stopped by Ctrl-C at once (its compilers killed), one begun in a
        worker would run to its end first."""
        if not self.compiled:
            return
        robust_functions(self.model, spec.keys, True)
        if straight_origin(self.vehicle, spec.keys, spec.values[:, :1]) is None:  # two turning quantities
            robust_functions(self.model, PATH_KEYS, True)

    # ------------------------------------------------------------------ points beyond a known end
    def group(self, spec: Specification, direction: float) -> tuple | None:
        """The points whose robust path is the same branch: the path's keys (a branch of
        :data:`PATH_BRANCHES`), its straight-driving start (the held quantity's value), the side
        of the free quantity and the direction of travel; None where the path is not such a branch
        (two turning quantities, a start that is no straight driving)."""
        keys, target = spec.keys, spec.values[:, 0]
        path = PATH_BRANCHES.get(tuple(keys))
        origin = straight_origin(self.vehicle, keys, target)
        if path is None or origin is None or target[path[1]] == origin[path[1]]:
            return None
        return (tuple(keys), float(target[path[2]]), math.copysign(1.0, target[path[1]] - origin[path[1]]),
                float(direction))

    def beyond(self, spec: Specification, guess: np.ndarray, direction: float, end: BranchEnd,
               connected: bool = False) -> Outcome | None:
        """The outcome of :meth:`solve` for a point of ``end.group`` that lies beyond ``end``, without
        following its own path from straight driving: the Newton solve from ``guess`` first (as
        :meth:`solve` does; not for a ``connected`` point, whose path :meth:`solve` follows at
        once), then — the branch from straight driving ends before the point — the end's reason,
        and the message and nearest steady state :meth:`solve` gives there. None where the point is
        not beyond the end (its own path decides it)."""
        keys, target = spec.keys, spec.values[:, 0].copy()
        if self.group(spec, direction) != end.group:
            return None
        mode, free, held = PATH_BRANCHES[tuple(keys)]
        origin = straight_origin(self.vehicle, keys, target)
        assert origin is not None  # the group's path starts from straight driving (group)
        scale = float(target[free] - origin[free])
        if end.free_end is not None and abs(scale) < abs(end.free_end - origin[free]):
            return None  # before the end: its path may well arrive
        iterations = steps = 0
        if not connected:
            w, residual, iterations = self._attempt(keys, target, guess)
            steps = 1
            code, y = self._check(keys, target, w, residual, direction)
            if code == "ok":
                assert w is not None  # verified (_check)
                return Outcome("ok", success_message(w), w, residual, y, iterations, 1)
        if end.free_end is None:  # the straight-driving start fails: the same for every point of the group
            return Outcome(end.code, end.message, iterations=iterations, steps=steps, ended=end)
        lam_end = float((end.free_end - origin[free]) / scale)
        here = origin + lam_end * (target - origin)
        ended = None if end.ended is None else (end.ended[0], end.ended[1], end.ended[2], here)
        assert end.y is not None  # an end along the branch has its state (free_end given)
        return Outcome(end.code, self._failure_message(spec, end.y, lam_end, ended, end.contact),
                       iterations=iterations, steps=steps, closest=(end.w, end.y, dict(zip(keys, here.tolist()))),
                       ended=end)

    # ------------------------------------------------------------------ the path
    def solve(self, spec: Specification, guess: np.ndarray, direction: float, continuation: bool = True,
              connected: bool = False) -> Outcome:
        """Trim one point (``spec`` of one point) from ``guess``.

        Parameters
        ----------
        spec : Specification
            One point.
        guess : numpy.ndarray
            (5,) first guess.
        direction : float
            The direction of travel asked for (+1, −1, 0).
        continuation : bool
            False: give up after the Newton solve from the guess (for callers that follow a
            path themselves and only need to know whether a warm start converges).
        connected : bool
            The answer must lie on the branch connected to straight driving (the points a run
            assesses, :mod:`handling.trim.connected`): where the point's path is such a branch
            (:meth:`group`) it is followed from straight driving at once, without the Newton solve
            from the guess. That solve can only add a root the path does not reach — beyond the
            path's end, where the branch from straight driving has no steady state within the
            validity — or one the path arrives at anyway; and beyond an end it is where the time
            of a grid crossing the limit went (up to 60 iterations of a line search each).
        """
        keys, target = spec.keys, spec.values[:, 0].copy()
        iterations = 0
        if not (connected and continuation and self.group(spec, direction) is not None):
            w, residual, iterations = self._attempt(keys, target, guess)
            code, y = self._check(keys, target, w, residual, direction)
            if code == "ok":
                assert w is not None  # verified (_check)
                return Outcome("ok", success_message(w), w, residual, y, iterations, 1)
            if not continuation:
                return Outcome(code, _direct_failure(code, residual, w, self.model), iterations=iterations, steps=1)
        origin = straight_origin(self.vehicle, keys, target)
        path_keys, path_target = keys, target
        if origin is None:  # two turning quantities: follow (curvature, speed) to the guess's turn
            speed = max(float(np.hypot(guess[0], guess[1])), 0.1)
            path_keys, path_target = PATH_KEYS, np.array([guess[2] / speed, speed])
            origin = np.array([0.0, speed])
        outcome = self._continue(path_keys, origin, path_target, direction, iterations, spec)
        if outcome.code != "ok" or path_keys == keys:
            return outcome
        assert outcome.w is not None  # the path arrived ("ok")
        w, residual, more = self._attempt(keys, target, outcome.w)
        code, y = self._check(keys, target, w, residual, direction)
        if code == "ok":
            assert w is not None  # verified (_check)
            return Outcome("ok", success_message(w), w, residual, y, outcome.iterations + more, outcome.steps + 1)
        return Outcome(code, _direct_failure(code, residual, w, self.model), iterations=outcome.iterations + more,
                       steps=outcome.steps + 1)

    def _continue(self, keys: tuple[str, str], origin: FloatArray, target: FloatArray, direction: float,
                  iterations: int, spec: Specification) -> Outcome:
        """Follow λ from 0 (``origin``) to 1 (``target``) in ``keys``."""
        start = Specification(keys, origin[:, None], keys, origin[:, None])
        start_guess = initial_guess(self.vehicle, self.linear, start, implied_direction(self.vehicle, start)[0])[:, 0]
        w_prev, residual, its = self._attempt(keys, origin, start_guess)
        iterations += its
        steps = 1
        code, y_origin = self._check(keys, origin, w_prev, residual, direction)
        if code == "not_converged":
            code = self._beyond_kinematic_limit(start_guess) or code
        group = self.group(spec, direction) if keys == spec.keys else None

        def at_start(outcome: Outcome) -> Outcome:  # the same for every point of the group: kept for them
            if group is not None:
                outcome.ended = BranchEnd(group, None, outcome.code, message=outcome.message)
            return outcome

        if code == "too_deep":
            assert y_origin is not None  # a converged state that sinks too deep
            wider = "a wider or longer track" if self.vehicle.contact == "track" else "a wider or larger wheel"
            return at_start(Outcome("too_deep", f"no steady state: even driving straight {self._too_deep(y_origin)} "
                                    f"({REASONS['too_deep']}); {wider}, a lighter vehicle or firmer ground",
                                    iterations=iterations, steps=steps))
        asked = keys == spec.keys or speed_asked(spec) is not None  # the path's speed is the turn's own
        if code in self.model.part_reasons and asked:  # the vehicle cannot even drive straight at that speed
            return at_start(Outcome(code, f"no steady state: even driving straight "
                                    f"{_straight_terms(keys, origin, None)}: {reason_text(self.model, code)}",
                                    iterations=iterations, steps=steps))
        if code not in ("ok", "at_rest"):  # the path may start at rest (a turn on the spot)
            why = (f"the solver did not converge there, residual {residual:.3g}: the grade or the ground may allow no "
                   "straight driving at all, or the vehicle's parameters are inconsistent"
                   if code == "not_converged" else f"the state found there fails: {reason_text(self.model, code)}")
            implied = None if keys == spec.keys else (
                "the speed the turn asked for implies" if speed_asked(spec) is not None
                else "the speed of the first guess for this turn")
            return at_start(Outcome("no_steady_state", "no steady state found: there is none even for straight "
                                    f"driving {_straight_terms(keys, origin, implied)} ({why})",
                                    iterations=iterations, steps=steps))
        assert w_prev is not None  # the path's start converged ("ok" or "at_rest")
        lam, step, w_last, lam_last = 0.0, 0.25, w_prev, 0.0
        w_before: FloatArray | None = None
        lam_before = 0.0  # read with w_before only
        # (code, w, y, values) of the last converged step that failed verification
        rejected: tuple[str, FloatArray, FloatArray, FloatArray] | None = None
        end_tried = None  # the λ from which the end of the path ahead was last solved
        while lam < 1.0:
            trial = min(1.0, lam + step)
            values = origin + trial * (target - origin)
            predictor = w_last if w_before is None else w_last + (w_last - w_before) * (
                (trial - lam_last) / (lam_last - lam_before))
            w, residual, its = self._attempt(keys, values, predictor, short=True)
            iterations += its
            steps += 1
            if w is None and w_before is not None:
                w, residual, its = self._attempt(keys, values, w_last, short=True)
                iterations += its
            code, y = self._check(keys, values, w, residual, direction)
            if code == "ok":
                assert w is not None and y is not None  # verified (_check)
                w_before, lam_before = w_last, lam_last
                w_last, lam_last, lam = w, trial, trial
                y_last, residual_last = y, residual
                step = min(step * 1.5, 0.5)
                continue
            if code != "not_converged":
                assert w is not None and y is not None  # converged (_check)
                rejected = (code, w, y, values)
            if lam_last != end_tried:  # the path may end before the step's end: solve where, directly
                end_tried = lam_last
                ahead = self._end_ahead(keys, origin, target, w_last, lam_last, trial,
                                        None if code == "not_converged" else w)
                if ahead is not None and not ahead[1].near:  # not yet within the trust region: step most of the way
                    if (ahead[0] - lam_last) * APPROACH >= self.options.min_step:
                        step = (ahead[0] - lam_last) * APPROACH
                        continue
                elif ahead is not None:
                    lam_end, end = ahead
                    here = origin + lam_end * (target - origin)
                    w_end = self.model.trim_layout.steady(end.z)
                    ended = None if end.margin is None else (end.kind, w_end, end.y, here)
                    contact = None if end.margin is None else end.margin.contact
                    code = end.kind if self._ends_the_way(end.kind) else "no_steady_state"
                    free = PATH_BRANCHES[tuple(keys)][1]
                    return Outcome(code, self._failure_message(spec, end.y, lam_end, ended, contact),
                                   iterations=iterations, steps=steps,
                                   closest=(w_end, end.y, dict(zip(keys, here.tolist()))),
                                   ended=None if group is None else BranchEnd(
                                       group, float(here[free]), code, end.kind, w_end, end.y, ended, contact))
            step *= 0.5
            if step < self.options.min_step:
                here = origin + lam * (target - origin)
                y_here = self._outputs(w_last)
                closest = (w_last, y_here, dict(zip(keys, here.tolist())))
                message = self._failure_message(spec, y_here, lam, rejected)
                return Outcome(rejected[0] if rejected and self._ends_the_way(rejected[0]) else "no_steady_state",
                               message,
                               iterations=iterations, steps=steps, closest=closest)
        return Outcome("ok", success_message(w_last), w_last, residual_last, y_last, iterations, steps)

    def _ends_the_way(self, code: str) -> bool:
        """Whether a way that stops at the margin ``code`` fails with that code (a wheel lifts off,
        sinks too deep, or a model part's own limit is reached: the vehicle cannot do what was
        asked) rather than with ``no_steady_state`` (the input cannot hold it)."""
        return code in ("lift_off", "too_deep") or code in self.model.part_reasons

    def _end_ahead(self, keys: tuple[str, str], origin: FloatArray, target: FloatArray, w_last: FloatArray,
                   lam_last: float, trial: float, beyond: FloatArray | None = None) -> tuple[float, EndAhead] | None:
        """Where the path ends between λ = ``lam_last`` (its root ``w_last``) and ``trial``, solved
        directly (:func:`~handling.trim.branch_ends.end_ahead`), as ``(λ, EndAhead)``; None where
        the path is not a branch of :mod:`~handling.trim.branch_equations` (:data:`PATH_BRANCHES`:
        the curvature at a speed, the steering input at a mean speed input) or no end is found.
        ``beyond``: the root of a step at ``trial`` that converged outside the validity.
        """
        path = PATH_BRANCHES.get(tuple(keys))
        if path is None or target[path[1]] == origin[path[1]]:
            return None
        mode, free, held = path
        scale = float(target[free] - origin[free])

        def along(lam: float) -> float:  # the path's λ as the branch's free quantity
            return origin[free] + lam * scale

        end = end_ahead(self.model, self.p, self.options, mode, float(target[held]), (along(lam_last), w_last),
                        along(trial), beyond=beyond)
        return None if end is None else (float((end.lam - origin[free]) / scale), end)

    # ------------------------------------------------------------------ messages
    def _failure_message(self, spec: Specification, y: FloatArray, lam: float,
                         rejected: tuple[str, FloatArray, FloatArray, FloatArray] | None,
                         contact: str | None = None) -> str:
        """Why the continuation stopped, in the user's terms (``contact``: the one whose margin ends
        the path, where known)."""
        out = dict(zip(self.model.output_names, y.tolist()))
        # rounded down: a path that stalls at λ = 0.9999 was not followed "100%" of the way
        where = (f"the turn could be followed only {math.floor(1000 * lam) / 10:g}% of the way from straight driving, to "
                 f"R = {out['radius']:.1f} m at V = {out['speed']:.2f} m/s, lateral acceleration "
                 f"{out['lateral_acceleration']:.2f} m/s^2")
        point = spec.canonical_point(0)
        if "speed" in point and "curvature" in point:
            where += f" (asked: {point['speed'] ** 2 * abs(point['curvature']):.2f} m/s^2)"
        if rejected is not None and rejected[0] == "lift_off":  # (the rigid load transfer's: a roll model carries it)
            lifted_y = dict(zip(self.model.output_names, rejected[2].tolist()))
            wheels = [contact] if contact else [c for c in self.model.contact_names if lifted_y[f"Fz_{c}"] <= 0.0]
            return (f"no valid steady state: {where}; the next step of the way has wheel lift-off at "
                    f"{', '.join(wheels) or 'a contact'}, and the model's load transfer does not hold past lift-off")
        if rejected is not None and rejected[0] == "too_deep":
            theory = ("the belly rests on the soil" if self.vehicle.contact == "track"
                      else "Bekker's rigid-wheel theory does not hold there")
            return (f"no valid steady state: {where}; on the next step of the way {self._too_deep(rejected[2])} "
                    f"(the vehicle is immobilised; {theory})")
        if rejected is not None and rejected[0] in self.model.part_reasons:
            return f"no valid steady state: {where}; beyond it {reason_text(self.model, rejected[0])}"
        saturated = utilisation_text(friction_utilisation(self.vehicle, self.model.contact_names, out))
        extra = ""
        if rejected is not None and rejected[0] in ("steer_limit", "wheel_spin"):
            extra = ("; beyond it the only steady states need a steer angle over the validity limit"
                     if rejected[0] == "steer_limit" else "; beyond it the only steady states spin a wheel (a power slide)")
        return (f"no steady state found: {where}; there the contacts use {saturated} of their friction (highest "
                f"first){extra}. The vehicle cannot hold this turn in steady state: the ground saturates or the "
                "input cannot hold it")


    def _too_deep(self, y: ArrayLike) -> str:
        """What sinks how deep, against which limit: "the tracks sink 0.52 m, deeper than ..."."""
        out = dict(zip(self.model.output_names, np.asarray(y, dtype=float).tolist()))
        deepest = max(out[f"sinkage_{c}"] for c in self.model.contact_names)
        limit = sinkage_limit(self.model)
        than = "deeper than" if deepest > limit * (1 + 1e-9) else "down to"  # beyond the limit, or at a path's end
        if self.vehicle.contact == "track":
            return (f"the tracks sink {deepest:.3g} m, {than} the hull's ground clearance {limit:.3g} m "
                    "(hull.ground_clearance)")
        return f"the wheels sink {deepest:.3g} m, {than} their radius {limit:.3g} m"


def _direct_failure(code: str, residual: float, w: FloatArray | None, model: VehicleModel) -> str:
    layout = model.trim_layout
    if code == "not_converged":
        return f"no steady state found from the guess (continuation off; solver residual {residual:.3g})"
    if code == "steer_limit":
        assert w is not None  # a converged state beyond the validity limit
        return (f"no valid steady state: the only one found needs a steer angle of {to_shown('steer_angle', w[layout.index('steer_angle')]):.0f} deg, "
                "beyond the validity limit")
    if code == "wheel_spin":
        return "no valid steady state: the only one found spins a wheel (a power slide of the drive)"
    return f"no valid steady state: {reason_text(model, code)}"
