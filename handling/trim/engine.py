"""The trim engine: every trim of the package, one point or millions, goes through here.

:class:`TrimEngine` solves a :class:`~handling.trim.spec.Specification` in passes:

1. :func:`~handling.trim.acceptance.precheck` — points that cannot have a steady state fail at
   once with their reason (beyond the friction limit, only possible backwards, at rest);
2. the batched pass — the fused ``fast_newton`` point (:func:`~handling.trim.residual.point_function`,
   compiled to C by default) mapped over chunks of points on every core, from the first guess
   (:func:`~handling.trim.guess.initial_guess`) or the guesses given;
3. the homotopy pass — points whose root is not certified in one step (near the linear guess),
   and failed ones, followed from straight driving (:mod:`handling.trim.connected`);
4. the neighbour pass — failed points again, each from the nearest solved point;
5. the robust path (:class:`~handling.trim.robust.RobustSolver`) for what is left;
6. the certification of the other roots (of passes 2, 4 and 5, certified neither in one step
   nor by pass 3): kept only when a homotopy from straight driving arrives at them, else the
   point fails with ``not_connected``.

The batched passes keep a root only within a trust region of its starting point
(:data:`SPEED_TRUST`); a root beyond it — another branch that Newton without a line search can jump
to — goes to the robust path.

After each pass :func:`~handling.trim.acceptance.verify` decides which points are verified
steady states. Nothing is dropped and no unverified iterate is returned: a point either has its
steady state or its reason. A single trim is a batch of one (it has no neighbours), so the
single trim, the batch, a sweep chunk and the command line give the same answers. What a run knows
of each point as the passes go is a :class:`~handling.trim.points.RunPoints`.
"""

from __future__ import annotations

import math
import os
import sys
import threading
from collections.abc import Iterable, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor, as_completed
from typing import Any, Protocol

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecificationError
from ..model import LinearCriteria, ModelOptions, VehicleModel, shared_model
from ..model.evaluate import BLOCK, evaluate_points
from ..model.registry import loaded_compiled
from ..numbers import count, flag
from ..tabular import object_column
from ..typing import FloatArray
from ..vehicle import load_vehicle
from ..vehicle.files import VehicleLike
from . import connected as branch
from .acceptance import REASONS, precheck, verify
from .guess import initial_guess
from .options import TrimOptions
from .homotopy import homotopy_function, homotopy_key
from .residual import point_function
from .outputs import OutputSource
from .points import RunPoints
from .result import NamedValues, TrimBatch, TrimResult
from .robust import Outcome, RobustSolver
from .single import OnePoint
from .spec import (MAX_POINTS, RUN_CHUNK, TURNING, Specification, check_guess, check_memory, implied_direction,
                   straight_origin)

#: With ``compiled=None`` (the default), a run of at least this many points compiles the batched
#: pass to C (once per vehicle structure; then it is cached on disk); smaller runs use it compiled
#: when it already is, else CasADi's virtual machine — the same graph and the same numbers.
COMPILE_AT = 2000


def compile_for(points: int, compiled: bool | None) -> bool | None:
    """The compile setting of a run of ``points`` points: ``compiled`` as asked, and for the
    default (None) True from :data:`COMPILE_AT` points on (None below it: compiled only if it
    already is). Every batched evaluation of the package (trims, stability outputs) follows it."""
    if compiled is None and points >= COMPILE_AT:
        return True
    return compiled


#: Trust region of the batched and neighbour passes: a root whose speed differs from its starting
#: point's by more than this fraction (of at least 1 m/s) is left to the robust path. Newton without
#: a line search can jump from a guess to a distant root on another branch (at a high speed input,
#: a sliding state at a third of the speed); the robust path decides those points the way the single
#: trim always did, so that every door gives the same answer. A specification that fixes the speed
#: fixes the root's: there the rule would only measure how far the start lies from the point (a
#: march from 1 to 1.5 m/s sat on its edge) and does not apply.
SPEED_TRUST = 0.5


#: the failures after every pass that the branch traced from straight driving may still solve (the
#: others are certain: a bound, a validity limit the continuation reached)
UNSOLVED = ("not_converged", "no_steady_state", "at_rest")
#: How many point-to-point distances the neighbour pass holds at a time (2 MB of them, and their
#: temporaries)
NEIGHBOUR_BLOCK = 1 << 18


def default_threads() -> int:
    """Threads of the batched pass: every core of the machine."""
    return max(os.cpu_count() or 1, 1)


class TrimEngine:
    """Trims of one vehicle.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    model_options : ModelOptions, optional
    options : TrimOptions, optional
    model : VehicleModel, optional
        The graph to use (default: the registry's graph of the vehicle's structure,
        :func:`handling.model.shared_model`); the vehicle's own values enter as ``p``.
    compiled : bool or None
        Run the batched pass compiled to C: True always (compiled once per vehicle structure and
        cached on disk, :mod:`handling.model.compiled`); False never (CasADi's virtual machine, the
        same numbers to rounding); None (the default) for runs of :data:`COMPILE_AT` points or
        more, and for any run once the library is compiled.
    threads : int, optional
        Threads of the batched pass (default: every core).
    max_points : int, optional
        Most points of one run (default :data:`handling.trim.spec.MAX_POINTS`, ten million); given,
        it also lifts the bound on a batch's memory (:data:`~handling.trim.spec.MAX_BATCH_MEMORY`:
        a batch keeping every output takes about 1.2 kB a point, one keeping none about 120 bytes).
    """

    def __init__(self, vehicle: VehicleLike, model_options: ModelOptions | None = None,
                 options: TrimOptions | None = None, model: VehicleModel | None = None, compiled: bool | None = None,
                 threads: int | None = None, max_points: int | None = None) -> None:
        for value, cls, name in ((model_options, ModelOptions, "model_options"), (options, TrimOptions, "options"),
                                 (model, VehicleModel, "model")):
            if value is not None and not isinstance(value, cls):
                raise SpecificationError(f"{name} must be a {cls.__name__} or None, got {type(value).__name__}")
        self.vehicle = load_vehicle(vehicle)
        self.model = model if model is not None else shared_model(self.vehicle, model_options)
        self.p = self.model.parameters(self.vehicle)
        self.options = options or TrimOptions()
        self.compiled = flag(compiled, "compiled")  # "yes" or 1 would be truthy: refused by name
        self.threads = count(threads, "threads") or default_threads()
        self.max_points = count(max_points, "max_points") or MAX_POINTS
        self._max_points_given = max_points is not None  # the caller sized the run: no memory bound
        self.linear = LinearCriteria.static(self.vehicle)
        self.robust = self.robust_solver(1)
        self.one_point = OnePoint(self)
        self._output_positions = {name: k for k, name in enumerate(self.model.output_names)}  # shared by NamedValues

    # ------------------------------------------------------------------ specifications
    def specification(self, points: Mapping[str, Any]) -> Specification:
        """Check and canonicalise ``{quantity: values}`` (see :meth:`Specification.of`)."""
        return Specification.of(self.vehicle, points, self.max_points)

    def guess(self, spec: Specification) -> np.ndarray:
        """The first guesses of every point, (5, N) (:func:`~handling.trim.guess.initial_guess`)."""
        return initial_guess(self.vehicle, self.linear, spec, precheck(self.vehicle, spec)[1])

    # ------------------------------------------------------------------ the batched pass
    def _point(self, keys: tuple[str, str], points: int = 1) -> ca.Function:
        return point_function(self.model, keys, self.options.batch_iterations, compile_for(points, self.compiled))

    def _batched(self, keys: tuple[str, str], guesses: FloatArray, values: FloatArray,
                 progress: bool | None = False) -> tuple[FloatArray, FloatArray, FloatArray]:
        """The fused point on every column: w (5, N), residual (N,), y (ny, N); a progress bar over a
        large grid when ``progress`` (a parameter, not an attribute: one engine serves several threads).

        The results are written by the compiled code straight into column-major arrays
        (:func:`handling.model.evaluate.evaluate_points`): no conversion of the outputs of a large grid.
        """
        n = values.shape[1]
        point = self._point(keys, n)
        bar = progress_bar(n, progress and n > BLOCK, "trims")
        w_all, r_all, y_all = evaluate_points(self.model, point, ("trim", keys, self.options.batch_iterations),
                                              [guesses, values, self.p], self.threads, bar.update)
        bar.close()
        return w_all, r_all[0], y_all

    def _follow(self, keys: tuple[str, str], steps: int, starts: FloatArray, ends: FloatArray, origin: FloatArray,
                values: FloatArray, grading: int = 1,
                run_size: int = 0) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_]]:
        """The homotopy point (:func:`~handling.trim.homotopy.homotopy_function`) on every column:
        w (5, N), residual (N,), y (ny, N), reached (N,) bool. It serves the points the batched pass
        does not certify, usually few: compiled when the run they belong to (``run_size`` points)
        is compiled (:func:`compile_for`), or for :data:`COMPILE_AT` of them or more, or once it is
        loaded."""
        n = values.shape[1]
        key = homotopy_key(self.options, keys, steps, branch.ITERATIONS, grading)
        compiled: bool | None
        if self.compiled is False:
            compiled = False
        elif n >= COMPILE_AT or compile_for(run_size, self.compiled):
            compiled = True
        else:  # few points: compiled only if it is loaded already (a disk-cache lookup costs more than they do)
            compiled = None if loaded_compiled(self.model, key) else False
        point = homotopy_function(self.model, self.options, keys, steps, branch.ITERATIONS, compiled, grading)
        w_all, r_all, y_all, reached = evaluate_points(self.model, point, key, [starts, ends, origin, values, self.p],
                                                       self.threads)
        return w_all, r_all[0], y_all, reached[0] > 0.5

    def _certify(self, spec: Specification, w: np.ndarray, y: np.ndarray) -> np.ndarray:
        """(N,) bool: a homotopy of :data:`~handling.trim.connected.CERTIFICATION` from straight
        driving arrives at the root w of each point of ``spec`` (step 3 of :mod:`handling.trim.connected`)."""
        certified = np.zeros(w.shape[1], dtype=bool)
        held = branch.held_quantity(spec.keys)
        for along, steps, grading in branch.CERTIFICATION:
            with np.errstate(invalid="ignore"):
                index = np.flatnonzero(~certified & (True if along is None else
                                                     np.isfinite(y[self.model.output_index(along)])))
            if index.size == 0:
                break
            path_spec = spec.subset(index) if along is None else branch.certification_spec(
                self.vehicle, along, held, w[:, index], y[:, index], self.model.output_index)
            direction = implied_direction(self.vehicle, path_spec)[0]
            start = branch.straight_start(self.vehicle, self.linear, path_spec, direction)
            assert start is not None  # certified roots have a straight-driving counterpart (assessed)
            origin, starts = start
            ends = initial_guess(self.vehicle, self.linear, path_spec, direction)
            w_c, r_c, y_c, reached = self._follow(path_spec.keys, steps, starts, ends, origin, path_spec.values, grading)
            ok = verify(self.model, self.options, path_spec, w_c, r_c, y_c, direction) == "ok"
            same = branch.scaled_distance(self.model, self.p, w_c, w[:, index]) <= branch.SAME_ROOT
            certified[index[ok & reached & same]] = True
        return certified

    def _traced(self, spec: Specification, k: int, traces: branch.Traces,
                y: FloatArray | None) -> tuple[FloatArray, float, FloatArray] | None:
        """Step 4 of :mod:`handling.trim.connected` for point ``k``: the root where the branch traced
        from straight driving meets it, ``(w, residual, y)`` or None. The branch holds the point's
        speed (or mean speed input), or, where the specification fixes neither, the root ``y``'s."""
        held = branch.held_quantity(spec.keys)
        turning = [spec.values[row, k] for row, key in enumerate(spec.keys) if key in TURNING]
        if held in spec.keys:
            fixed = spec.values[spec.keys.index(held), k]
        elif y is not None:
            fixed = y[self.model.output_index(held)]
            turning = [y[self.model.output_index(branch.TRACED[held])]]
        elif "curvature" in spec.keys:  # two turning quantities: the branch on the radius, in speed
            held, fixed, turning = "curvature", spec.values[spec.keys.index("curvature"), k], []
        else:
            return None
        # a turn asked for to one side is met on that side's branch only; a pair that does not say
        # (a speed and a speed input) is met by the left turn first, else the right
        sides = (math.copysign(1.0, turning[0]),) if turning and turning[0] != 0 else (1.0, -1.0)
        return branch.traced_root(self, traces, spec.keys, spec.values[:, k], held, float(fixed), sides)

    # ------------------------------------------------------------------ solving
    def run(self, spec: Specification, guess: ArrayLike | None = None, *, continuation: bool = True,
            neighbours: bool = True, robust: bool = True, progress: bool | None = None,
            outputs: Iterable[str] | None = None) -> TrimBatch:
        """Trim every point of ``spec``, :data:`~handling.trim.spec.RUN_CHUNK` points at a time.

        Parameters
        ----------
        spec : Specification
        guess : numpy.ndarray, optional
            (5,) or (5, N) first guesses (u, v, r, input_1, input_2); default
            :func:`~handling.trim.guess.initial_guess`.
        continuation : bool
            Let the robust path continue from straight driving (False: it stops after the Newton
            solve from the guess).
        neighbours : bool
            Retry failed points from their nearest solved neighbour.
        robust : bool
            Give the points the batched passes miss to the robust path (False: they fail with
            reason ``not_converged`` — for callers that only need the Newton solves from their
            guesses and decide the misses themselves).
        progress : bool, optional
            A progress bar on stderr over the chunks of the batched pass (default: when stderr is
            a terminal and there is more than one chunk).
        outputs : iterable of str, optional
            The model outputs the batch keeps (default every one); the others are computed from the
            steady states when they are read (:meth:`TrimBatch.output <handling.trim.result.TrimBatch.output>`).
            ``[]`` keeps none: about 120 bytes a point.

        Returns
        -------
        TrimBatch

        Raises
        ------
        SpecificationError
            For an unknown output, or a run whose results would take more memory than
            :data:`~handling.trim.spec.MAX_BATCH_MEMORY` (unless ``max_points`` was given), before
            anything is allocated.
        """
        keep = self._kept_outputs(outputs)
        n, model_outputs = len(spec), len(self.model.output_names)
        if not self._max_points_given:
            check_memory(n, model_outputs if keep is None else len(keep), model_outputs)
        if n <= RUN_CHUNK:
            return self._run(spec, guess, continuation, neighbours, robust, progress, keep)
        guesses = None if guess is None else check_guess(guess, n, self.model.trim_layout.base)
        batch: TrimBatch | None = None  # allocated at the first chunk, filled chunk by chunk
        bar = progress_bar(n, progress, "trims")
        start = 0
        try:
            for start in range(0, n, RUN_CHUNK):
                index = np.arange(start, min(start + RUN_CHUNK, n))
                chunk = self._run(spec.subset(index), None if guesses is None else guesses[:, index],
                                  continuation, neighbours, robust, False, keep)
                if batch is None:
                    batch = TrimBatch.allocate(chunk, spec, REASONS["interrupted"])
                batch.fill(start, chunk)
                bar.update(index.size)
        except KeyboardInterrupt as stop:  # the chunks finished, the one interrupted as it stood, the rest unsolved
            partial = getattr(stop, "partial", None)
            if partial is not None:
                if batch is None:
                    batch = TrimBatch.allocate(partial, spec, REASONS["interrupted"])
                batch.fill(start, partial)
            setattr(stop, "partial", batch if batch is not None else self.unfinished(spec, keep))
            raise
        finally:
            bar.close()
        assert batch is not None  # n > RUN_CHUNK: at least one chunk
        return batch

    def _kept_outputs(self, outputs: Iterable[str] | None) -> list[str] | None:
        if outputs is None:
            return None
        if isinstance(outputs, (str, bytes)):
            raise SpecificationError(f"outputs must be a list of output names, got the string {outputs!r:.60}")
        kept = list(dict.fromkeys(outputs))
        unknown = [name for name in kept if not isinstance(name, str) or name not in self.model.output_names]
        if unknown:
            raise SpecificationError(f"unknown output{'s' if len(unknown) > 1 else ''} "
                                     f"{', '.join(map(repr, unknown[:5]))} of the {self.vehicle.name}; see "
                                     "handling.VehicleModel(vehicle).output_names")
        return kept

    def unfinished(self, spec: Specification, keep: Sequence[str] | None = None) -> TrimBatch:
        """The points of ``spec`` as a batch of rows that were never solved (reason ``interrupted``)."""
        n = len(spec)
        points = RunPoints(self.model, self.vehicle.name, spec, object_column(n, "interrupted"), np.ones(n),
                           [REASONS["interrupted"]] * n, keep, self._source())
        return points.batch()

    def _source(self) -> OutputSource:
        return OutputSource(self.model, self.p, self.threads)

    def _run(self, spec: Specification, guess: ArrayLike | None, continuation: bool, neighbours: bool, robust: bool,
             progress: bool | None, keep: Sequence[str] | None) -> TrimBatch:
        """:meth:`run` on one chunk of points."""
        n = len(spec)
        codes, direction, messages = precheck(self.vehicle, spec)
        guesses = (initial_guess(self.vehicle, self.linear, spec, direction) if guess is None
                   else check_guess(guess, n, self.model.trim_layout.base))
        points = RunPoints(self.model, self.vehicle.name, spec, codes, direction, messages, keep, self._source())
        todo = np.flatnonzero(codes == "ok")
        codes[todo] = "not_converged"
        good = self._attempt(points, todo, guesses[:, todo], "batch", progress=progress)
        failed, solved = todo[~good], todo[good]
        assess = guess is None and self.options.connected_only
        # certified (handling.trim.connected): a turn on the spot has no straight driving to start from
        assessed = (direction != 0) if assess and straight_origin(self.vehicle, spec.keys, spec.values[:, :1]) is not None \
            else np.zeros(n, dtype=bool)
        if assessed.any():
            failed = self._certify_or_follow(points, solved, failed, assessed, guesses)
        solved = np.flatnonzero(codes == "ok")
        if neighbours and failed.size and solved.size:
            failed = self._from_neighbours(points, failed, solved)
        points.allocate()
        if not robust:
            for k in failed:
                messages[k] = "the batched Newton solve from the given start did not converge (robust path not asked for)"
            failed = failed[:0]
        remaining = list(failed)
        pending: list = []  # points of the traced passes not yet decided
        try:
            self._robust_pass(points, remaining, guesses, continuation, assessed)
            if assess:
                traces = branch.Traces(self)  # each branch traced once per run (step 4)
                self._connect(points, assessed, todo, traces, pending, traced=robust and continuation)
        except (KeyboardInterrupt, SystemError) as caught:  # keep what is finished: the caller may write it
            stop = points.stopped(caught, remaining + pending, assessed if assess else None)
            raise stop from (None if stop is caught else caught)
        return points.batch()

    def _attempt(self, points: RunPoints, index: NDArray[np.intp], start: FloatArray, label: str,
                 follow: tuple[FloatArray, FloatArray] | None = None,
                 progress: bool | None = False) -> NDArray[np.bool_]:
        """One batched pass over the points ``index`` from ``start`` (the Newton solve, or with
        ``follow`` = (origin, targets) the homotopy from straight driving); keeps the verified
        roots within the pass's trust region and returns which they are."""
        spec = points.spec
        if index.size == 0:
            return np.zeros(0, dtype=bool)
        if follow is None:
            w_k, r_k, y_k = self._batched(spec.keys, start, spec.values[:, index], progress)
            near = self.within_trust(spec.keys, start, w_k)
        else:  # the homotopy from straight driving: its own trust region
            w_k, r_k, y_k, near = self._follow(spec.keys, branch.FOLLOW_STEPS, start, follow[1], follow[0],
                                               spec.values[:, index], run_size=len(points))
        outcome = verify(self.model, self.options, spec.subset(index), w_k, r_k, y_k, points.direction[index])
        good = (outcome == "ok") & near
        points.keep(index, good, w_k, r_k, y_k, label)
        return good

    @staticmethod
    def within_trust(keys: tuple[str, str], start: FloatArray, w: FloatArray) -> NDArray[np.bool_]:
        """(N,) bool: the roots ``w`` of a batched pass lie within its trust region
        (:data:`SPEED_TRUST`) of their starting points ``start``; always where ``keys`` fix the speed."""
        if "speed" in keys:
            return np.ones(w.shape[1], dtype=bool)
        with np.errstate(invalid="ignore"):
            start_speed = np.hypot(start[0], start[1])
            return np.abs(np.hypot(w[0], w[1]) - start_speed) <= SPEED_TRUST * np.maximum(start_speed, 1.0)

    def _certify_or_follow(self, points: RunPoints, solved: NDArray[np.intp], failed: NDArray[np.intp],
                           assessed: NDArray[np.bool_], guesses: FloatArray) -> NDArray[np.intp]:
        """Step 2 of :mod:`handling.trim.connected`: one step certifies most roots; the others, and
        the assessed points that failed, are followed from straight driving. Returns the points
        still failed."""
        near = branch.one_step(self.model, self.p, points.w[:, solved], guesses[:, solved])
        points.connected[solved[near & assessed[solved]]] = True
        doubtful = np.sort(np.concatenate([solved[~near & assessed[solved]], failed[assessed[failed]]]))
        if not doubtful.size:
            return failed
        direction = points.direction
        start = branch.straight_start(self.vehicle, self.linear, points.spec.subset(doubtful), direction[doubtful])
        assert start is not None  # assessed points have a straight-driving counterpart (run)
        origin, starts = start
        reached = self._attempt(points, doubtful, starts, "homotopy", follow=(origin, guesses[:, doubtful]))
        points.connected[doubtful[reached]] = True
        return np.sort(np.concatenate([failed[~assessed[failed]], doubtful[~reached & (points.codes[doubtful] != "ok")]]))

    def _from_neighbours(self, points: RunPoints, failed: NDArray[np.intp],
                         solved: NDArray[np.intp]) -> NDArray[np.intp]:
        """The neighbour pass: each failed point from its nearest solved one; returns those still failed."""
        values = points.spec.values
        scale = np.maximum(np.abs(values).max(axis=1, keepdims=True), 1e-12)
        nearest = np.empty(failed.size, dtype=int)
        rows = max(1, NEIGHBOUR_BLOCK // max(solved.size, 1))  # bounded memory: about NEIGHBOUR_BLOCK distances at a time
        for start in range(0, failed.size, rows):
            block = failed[start:start + rows]
            distance = np.zeros((block.size, solved.size))
            for key in range(values.shape[0]):
                distance += ((values[key][block][:, None] - values[key][solved][None, :]) / scale[key]) ** 2
            nearest[start:start + block.size] = solved[np.argmin(distance, axis=1)]
        good = self._attempt(points, failed, points.w[:, nearest], "neighbour")
        return failed[~good]

    def robust_solver(self, points: int) -> RobustSolver:
        """The robust path of a run of ``points`` points, its Newton solves compiled as the run's
        batched pass is (:func:`compile_for`)."""
        return RobustSolver(self.vehicle, self.model, self.p, self.options, self.linear,
                            compile_for(points, self.compiled))

    def _robust_pass(self, points: RunPoints, remaining: list[int], guesses: FloatArray, continuation: bool,
                     assessed: NDArray[np.bool_]) -> None:
        """The robust path for each point of ``remaining`` (a point leaves the list once decided:
        on Ctrl-C the rest are marked interrupted); an ``assessed`` point's answer must be connected
        to straight driving, so its path from there is followed without a Newton solve from its
        guess first (:meth:`RobustSolver.solve`, ``connected``).

        A path from straight driving is followed once per branch: where one point's path ended (a
        fold, a validity margin, or its straight-driving start failing), every other point of the
        same branch beyond that end gets the outcome its own path would reach there — after its own
        Newton solve from its guess where :meth:`RobustSolver.solve` starts with one (a point not
        assessed) —, without following the path again (:meth:`RobustSolver.beyond`): a grid that
        crosses the limit costs a path per speed, not per point beyond it. The branches are independent: they are decided on the
        engine's threads at once (CasADi's solvers give up the interpreter while they work), each
        branch's points in order, so the outcome of every point is the one a single thread gives."""
        spec = points.spec
        robust = self.robust_solver(len(points)) if remaining else self.robust
        if remaining:
            robust.prepare(spec)  # compiled here, where Ctrl-C stops the compilers, not on the branches' threads
        branches: dict[Any, list[int]] = {}  # the points of each branch (a point of none alone), in order
        for k in remaining:
            group = robust.group(spec.subset([k]), float(points.direction[k])) if continuation else None
            branches.setdefault(("alone", k) if group is None else group, []).append(int(k))
        stop = threading.Event()  # set on an interrupt: the threads stop after the point at hand

        def decide(branch_key: Any, members: list[int]) -> list[tuple[int, Outcome]]:
            shared = branch_key[0] != "alone"  # a branch whose path's end the other points share
            end = None  # where this branch's path ended
            decided = []
            for k in members:
                if stop.is_set():
                    break
                one, direction = spec.subset([k]), float(points.direction[k])
                connected = bool(assessed[k])
                outcome = robust.beyond(one, guesses[:, k], direction, end, connected) if end is not None else None
                if outcome is None:
                    outcome = robust.solve(one, guesses[:, k], direction, continuation, connected)
                    if shared and end is None and outcome.ended is not None:
                        end = outcome.ended
                decided.append((k, outcome))
            return decided

        done: set[int] = set()

        def keep(decided: list[tuple[int, Outcome]]) -> None:
            for k, outcome in decided:
                self._keep_robust(points, k, outcome)
                done.add(k)

        threads = min(self.threads, len(branches))
        try:
            if threads <= 1:
                for item in branches.items():
                    keep(decide(*item))
                return
            kept: set[Any] = set()
            error: BaseException | None = None
            with ThreadPoolExecutor(threads, thread_name_prefix="handling-robust") as pool:
                futures = [pool.submit(decide, *item) for item in branches.items()]
                try:
                    for future in as_completed(futures):
                        keep(future.result())
                        kept.add(future)
                except BaseException as caught:  # an interrupt, in this thread or a branch's
                    error = caught
                    stop.set()  # no branch starts any more, those under way stop after their point
                    for future in futures:
                        future.cancel()
            if error is not None:  # the points the branches finished are kept
                for future in futures:
                    if future not in kept and not future.cancelled() and future.exception() is None:
                        keep(future.result())
                raise error
        finally:
            remaining[:] = [k for k in remaining if k not in done]

    def _keep_robust(self, points: RunPoints, k: int, outcome: Outcome) -> None:
        """Point ``k``'s outcome of the robust path into ``points``."""
        points.iterations[k], points.steps[k] = outcome.iterations, outcome.steps
        points.codes[k], points.messages[k] = outcome.code, outcome.message
        if outcome.code == "ok":
            assert outcome.w is not None and outcome.y is not None  # a verified steady state
            points.set_point(k, outcome.w, outcome.residual, outcome.y)
            points.solved_by[k] = "robust"
        elif outcome.closest is not None:
            points.closest[int(k)] = self._closest(outcome.closest)

    def _connect(self, points: RunPoints, assessed: NDArray[np.bool_], todo: NDArray[np.intp], traces: branch.Traces,
                 pending: list[int], traced: bool) -> None:
        """The last passes of :meth:`run` (steps 3 and 4 of :mod:`handling.trim.connected`), on its
        arrays in place: the roots not yet certified are certified, replaced by the root the branch
        traced from straight driving meets, or fail with ``not_connected``; the points no pass
        solved get the traced branch too (``traced``). ``pending`` holds the points not yet decided
        (the caller marks them interrupted on Ctrl-C)."""
        spec, direction, codes, messages = points.spec, points.direction, points.codes, points.messages
        w, residual, y, connected, solved_by, closest = (points.w, points.residual, points.y, points.connected,
                                                         points.solved_by, points.closest)
        model = self.model
        unassessed = np.equal(connected, None)  # type: ignore[call-overload]  # numpy's stubs: no None operand
        candidates = np.flatnonzero((codes == "ok") & unassessed & assessed)
        if candidates.size:
            pending[:] = candidates.tolist()
            certified = self._certify(spec.subset(candidates), w[:, candidates], y[:, candidates])
            connected[candidates[certified]] = True
            pending[:] = candidates[~certified].tolist()
            for k in candidates[~certified]:
                found = self._traced(spec, k, traces, y[:, k]) if w[0, k] > 0 else None
                if found is not None:  # the connected root at the point replaces the one found
                    w[:, k], residual[k], y[:, k] = found
                    connected[k], solved_by[k] = True, "traced"
                else:
                    codes[k] = "not_connected"
                    messages[k] = branch.off_branch_message(model.steering, self.vehicle.contact,
                                                           dict(zip(model.output_names, y[:, k])),
                                                           branch.held_quantity(spec.keys))
                    w[:, k], residual[k], y[:, k], solved_by[k] = np.nan, np.nan, np.nan, ""
                pending.pop(0)
        # points no pass solved: the branch from straight driving may still meet them (beyond a
        # fold the homotopies cannot pass, near the saturation asymptote, at a kink of the soil, or
        # for a pair of quantities the linear guess does not place); a pair of two turning
        # quantities with the curvature follows the radius in speed (not assessed: connected None)
        unsolved = np.zeros(len(spec), dtype=bool)
        unsolved[todo] = np.isin(codes[todo], UNSOLVED) & (direction[todo] > 0)
        if not traced:
            return
        pending[:] = np.flatnonzero(unsolved & (assessed | ("curvature" in spec.keys))).tolist()
        while pending:
            k = pending[0]
            found = self._traced(spec, k, traces, None)
            if found is not None:
                w[:, k], residual[k], y[:, k] = found
                codes[k], messages[k], solved_by[k] = "ok", None, "traced"
                connected[k] = True if assessed[k] else None
                closest.pop(int(k), None)
            pending.pop(0)

    def _closest(self, closest: tuple[FloatArray, FloatArray, dict[str, float]]) -> TrimResult:
        w, y, point = closest
        model = self.model
        outputs = NamedValues(self._output_positions, np.array(y, dtype=float))  # 8 bytes an output: kept per failure
        state, inputs = model.trim_layout.named(w, outputs)
        return TrimResult(True, "the nearest steady state on the continuation path (a different operating point)",
                          self.vehicle.name, point, state=state, inputs=inputs, outputs=outputs, residual=0.0,
                          solved_by="robust", contact_names=list(model.contact_names),
                          state_names=list(model.state_names))

    def solve(self, guess: ArrayLike | None = None, continuation: bool = True, **point: Any) -> TrimResult:
        """Trim one point given as ``quantity=value`` (see :func:`handling.trim.trim`).

        ``continuation=False`` gives up after the Newton solve from the guess (for callers that
        follow a path themselves and only need to know whether a warm start converges).
        """
        spec = self.specification(point)
        result = self.one_point.solve(spec, guess)  # the first pass alone, when it decides the point
        return result if result is not None else self.run(spec, guess, continuation=continuation).point(0)


class ProgressBar(Protocol):
    """A progress bar: a tqdm bar, or one that shows nothing."""

    def update(self, n: int = 1) -> object: ...
    def close(self) -> None: ...


class _NoBar:
    def update(self, n: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def progress_bar(total: int, enabled: bool | None, unit: str) -> ProgressBar:
    """A tqdm bar on stderr (``enabled`` None: when stderr is a terminal), or one that shows nothing."""
    if enabled is False or (enabled is None and not sys.stderr.isatty()):
        return _NoBar()
    from tqdm import tqdm

    return tqdm(total=total, unit=unit[:-1] if unit.endswith("s") else unit, file=sys.stderr, leave=False,
                dynamic_ncols=True)
