"""The model-predictive driver with the whole course as its horizon: what a perfect driver could do.

:func:`optimal_run` solves one optimal-control problem on the model's ``f`` (CasADi ``Opti``,
IPOPT): direct collocation (Radau, degree 3) on a time grid over the course, the states
(u, v, r, X, Y, ψ) and the steering input a (a state, its rate the control: the steering
system's rate limit and the steering limit of the preview driver hold), the mean speed input held
at its straight-driving value at the entry speed (throttle held), the start in the straight
trim, and the footprint's corners and edge midpoints within every lane they are in at each node;
it minimises the steering effort ∫ ȧ² dt. A receding-horizon MPC whose horizon covers the course
converges to this solution; it is the limit of what any driver of these inputs can achieve. The
lanes a footprint point must respect at a node are assigned from the previous solution (first
the preview driver's run) and reassigned until they no longer change (at most
:data:`ASSIGNMENTS` times).

One optimisation needs a first guess near a solution. Where the preview driver passes, its run
is one; where it does not (a fast run that leaves the lanes by metres), IPOPT can run out of
iterations from it, and :func:`optimal_run` reaches the speed by *continuation* instead
(:func:`climb`): from the preview driver's highest passing speed up in steps of at most
:data:`CLIMB_RATIO`, each optimisation warm-started from the passing run below it — what a search
over speeds (:func:`find_max_speed_optimal`, the lane-change study) does, so that one command
gives the study's verdict.

The optimal inputs are then *simulated* (:class:`~handling.simulate.Simulator`, CVODES, the
steering input as the piecewise-linear table the optimiser chose) and the run is judged by the
same :func:`~handling.simulate.closed_loop.course_metrics` as the preview driver's: the verdict
is the simulation's, not the optimiser's. The optimiser predicts with the vehicle's model less
its contacts' force lags (:func:`prediction`; a prediction model simpler than the plant, as an
MPC's is); the simulation that judges has them.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from typing import Any

import casadi as ca
import numpy as np

from .. import interrupts
from ..errors import SimulationError, SpecificationError
from ..model import VehicleModel
from ..typing import FloatArray
from ..vehicle import SteeringKind
from ..vehicle.files import VehicleLike
from .closed_loop import course_metrics, find_max_speed, follow, highest_passing
from .courses import Course
from .driver import PreviewDriver, load_driver
from .result import SimulationResult
from .signals import Constant, Table
from .simulator import Simulator, as_simulator

#: collocation intervals per metre travelled, and the degree of the Radau collocation
NODES_PER_METRE, DEGREE = 1.0, 3
#: footprint points kept this far inside the lane boundaries, m (they are constrained at the nodes)
CLEARANCE = 0.05
#: most lane assignments (optimisations) per run
ASSIGNMENTS = 3
#: continuation in speed (:func:`climb`): the lowest first rung (m/s; the study's lowest speed) and
#: the largest ratio between rungs
CLIMB_FROM, CLIMB_RATIO = 2.0, 1.4
#: the most optimisations of a continuation before its last one, at the speed asked for
CLIMB_RUNGS = 8
IPOPT: dict[str, Any] = {"expand": False, "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 150,
         "ipopt.tol": 1e-6, "ipopt.acceptable_tol": 1e-2, "ipopt.acceptable_iter": 3,
         "ipopt.acceptable_constr_viol_tol": 1e-9}
#: IPOPT's outcomes taken as solved (the dual infeasibility of the smoothed contact laws stalls near
#: 1e-3 of the objective's scale; the verdict is the simulation's anyway)
SOLVED = ("Solve_Succeeded", "Solved_To_Acceptable_Level")


def _points(length: float, width: float) -> np.ndarray:
    """Corners and edge midpoints of the footprint in the body frame."""
    L, W = length / 2, width / 2
    return np.array([[L, W], [L, -W], [-L, W], [-L, -W], [L, 0.0], [-L, 0.0], [0.0, W], [0.0, -W]])


def _assignment(course: Course, states: np.ndarray, points: np.ndarray) -> list:
    """(node, point, lane) for every footprint point of every node that lies within a lane's x-range."""
    out = []
    for k, (X, Y, psi) in enumerate(states):
        for j, point in enumerate(points):
            x = X + math.cos(psi) * point[0] - math.sin(psi) * point[1]
            for lane in course.lanes:
                if lane.start - 0.5 <= x <= lane.end + 0.5:
                    out.append((k, j, lane))
    return out


def _rescaled(run: SimulationResult, speed: float) -> tuple[FloatArray, dict[str, FloatArray], FloatArray]:
    """A run at another speed as a first guess at ``speed``: the same path, time scaled by the
    speed ratio, the velocities by its inverse."""
    ratio = speed / float(run.metrics["entry_speed"])
    t = run.t / ratio
    states = {k: run.states[k] * (ratio if k in ("u", "v", "r") else 1.0) for k in run.states}
    return t, states, run.outputs["steering_input"]


def optimal_run(vehicle: VehicleLike | VehicleModel | Simulator, course: Course, speed: float, *,
                driver: PreviewDriver | str | os.PathLike[str] = "preview", start: SimulationResult | None = None,
                continuation: bool = True) -> SimulationResult:
    """The course at ``speed`` with the optimal steering (see the module docstring).

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    course : Course
    speed : float
        Entry speed, m/s.
    driver : PreviewDriver, str or path-like
        Whose steering limits hold (and whose run is the first guess).
    start : SimulationResult, optional
        An optimal run at another speed as the first guess — the warm start of a search over
        speeds; then one optimisation, no continuation.
    continuation : bool
        Where the preview driver does not pass at ``speed`` its run is a poor first guess (it
        leaves the lanes by metres, and IPOPT runs out of iterations from it at high speeds): the
        speed is then reached by continuation (:func:`climb`) from the preview driver's highest
        passing speed, each rung warm-started from the one below, as the study's search over
        speeds does. False: one optimisation from the preview driver's run (from a failing run it
        is not robust: IPOPT's restoration phase can fail on a first guess changed by 1e-14).

    Returns
    -------
    SimulationResult
        ``metrics`` as for :func:`~handling.simulate.closed_loop.follow`, plus ``optimiser``
        (IPOPT's status), ``entry_speed`` and, after a continuation, ``continuation`` (the
        speeds solved on the way, with their outcomes).
    """
    sim = as_simulator(vehicle)
    driver = load_driver(driver)
    if start is not None or not continuation:
        return _solve(sim, course, speed, driver, start)
    preview = follow(sim, course, speed, driver=driver)
    if preview.metrics["passed"]:
        return _solve(sim, course, speed, driver, None, preview)
    found = find_max_speed(sim, course, driver=driver, low=CLIMB_FROM, high=speed, tolerance=0.5)
    first = found["max_speed"] if found["max_speed"] is not None else CLIMB_FROM
    if first >= speed:
        return _solve(sim, course, speed, driver, None, preview)
    run, rungs = climb(lambda v, best: _solve(sim, course, v, driver, best), first, speed)
    if run is None:  # not even the first rung: one optimisation from the preview driver's run
        run = _solve(sim, course, speed, driver, None, preview)
    run.metrics["continuation"] = rungs
    if run.metrics["passed"]:
        speeds = ", ".join(f"{rung['speed']:.4g}" for rung in rungs)
        run.message += f" (reached by continuation in speed: {speeds} m/s)"
    return run


def climb(trial: Callable[[float, SimulationResult | None], SimulationResult], first: float, target: float,
          ratio: float = CLIMB_RATIO, halvings: int = 2,
          most: int = CLIMB_RUNGS) -> tuple[SimulationResult | None, list[dict[str, Any]]]:
    """Continuation in speed: ``trial(speed, best)`` (``best`` the fastest passing run so far, the
    warm start; None for a cold start) from ``first`` up to ``target`` in steps of at most
    ``ratio``, a failing step halved up to ``halvings`` times, at most ``most`` trials before the
    last one at ``target``.

    Returns
    -------
    run : SimulationResult or None
        The run at ``target``: the last rung if the climb got there, else a trial at ``target``
        warm-started from the fastest passing rung; None if ``first`` itself did not pass.
    rungs : list of dict
        Every speed tried, in order, with ``passed``.
    """
    rungs = []

    def attempt(v: float, best: SimulationResult | None) -> SimulationResult:
        run = trial(v, best)
        rungs.append({"speed": float(v), "passed": bool(run.metrics["passed"])})
        return run

    best = attempt(first, None)
    if not best.metrics["passed"]:
        return None, rungs
    low, last_at_target = first, None
    while low < target:
        step, run = min(low * ratio, target), None
        for _ in range(halvings + 1):
            if len(rungs) >= most:
                break
            run = attempt(step, best)
            if step == target:
                last_at_target = run
            if run.metrics["passed"]:
                break
            step = 0.5 * (low + step)
        if run is None or not run.metrics["passed"]:
            break
        best, low, last_at_target = run, step, None
    if low >= target:
        return best, rungs
    return (last_at_target if last_at_target is not None else attempt(target, best)), rungs


def _solve(sim: Simulator, course: Course, speed: float, driver: PreviewDriver, start: SimulationResult | None = None,
           preview: SimulationResult | None = None) -> SimulationResult:
    """One optimisation at ``speed`` (see the module docstring) from ``start`` (an optimal run at
    another speed, rescaled) or the preview driver's run at this speed (``preview``, else run
    here), then the simulation of its inputs."""
    vehicle = sim.vehicle
    kind = vehicle.steering_kind
    hull = vehicle.hull
    if start is not None and len(start.t):
        guess_t, guess_states, guess_steering = _rescaled(start, speed)
    else:
        guess = preview if preview is not None else follow(sim, course, speed, driver=driver)
        if not len(guess.t):
            raise SimulationError(f"no first guess: {guess.message}")
        guess_t, guess_states, guess_steering = guess.t, guess.states, guess.outputs["steering_input"]
    plan = prediction(sim)  # the optimiser's model: the vehicle's, without its contacts' force lags
    straight = plan.trim(radius=math.inf, speed=speed)
    mean = float(straight.solution()[2]["mean_speed_input"])
    duration = float(guess_t[-1])
    if hull.overall_length is None or hull.overall_width is None:
        raise SpecificationError(f"the {vehicle.name}'s file has no footprint: a course needs [hull] "
                                 "overall_length and overall_width (m)")
    finish = (course.lanes[-1].end if course.lanes else course.path.x[-1]) + hull.overall_length / 2
    n = max(int(math.ceil(duration * speed * NODES_PER_METRE)), 4)
    dt = duration / n
    times = np.linspace(0.0, duration, n + 1)
    limit = kind.steering_limit(sim.trim_options.max_steer_angle)
    rate = driver.steering_rate_limit(kind)
    points = _points(hull.overall_length, hull.overall_width)
    names = plan.model.state_names
    size, pose = len(names), [names.index(name) for name in ("X", "Y", "psi")]
    start_states = np.c_[[np.interp(times, guess_t, guess_states[k]) for k in names]].T
    start_steering = np.interp(times, guess_t, guess_steering)
    x0 = straight.x
    x0[pose] = course.path.x[0], course.path.y[0], course.path.heading[0]
    tau = ca.collocation_points(DEGREE, "radau")
    C, D, _ = ca.collocation_coeff(tau)
    status = "not solved"
    states, steering = start_states, start_steering
    assignment = _assignment(course, states[:, pose], points)
    interval = _interval_function(plan, kind, tau, C, D)
    # each state's typical size (the states of the model's parts: 1)
    typical = {"u": speed, "v": 1.0, "r": 0.2, "X": 10.0, "Y": 1.0, "psi": 0.1}
    scale = np.array([typical.get(name, 1.0) for name in names])
    for _ in range(ASSIGNMENTS):
        opti = ca.Opti()
        # decision variables of order one: each state row scaled by its typical size
        Zs, Zc = opti.variable(size, n + 1), opti.variable(size * DEGREE, n)
        Za, Zw = opti.variable(1, n + 1), opti.variable(1, n)
        Xs, Xc = ca.diag(ca.DM(scale)) @ Zs, ca.diag(ca.DM(np.tile(scale, DEGREE))) @ Zc
        A, W = limit * Za, rate * Zw
        opti.subject_to(Xs[:, 0] == x0)
        opti.subject_to(A[0] == float(kind.steering_input(*straight.u)))
        residual, ends = interval.map(n)(Xs[:, :n], Xc, A[:n], W, mean, plan.p, dt)
        opti.subject_to(ca.vec(residual) == 0)
        opti.subject_to(Xs[:, 1:] == ends)
        opti.subject_to(A[1:] == A[:n] + W * dt)
        opti.set_initial(Zc, np.tile((states[1:] / scale).T, (DEGREE, 1)))
        cost = ca.sumsqr(Zw) * dt
        opti.subject_to(opti.bounded(-1.0, Za, 1.0))
        opti.subject_to(opti.bounded(-1.0, Zw, 1.0))
        if assignment:
            nodes = [k for k, _, _ in assignment]
            px = ca.DM([points[j][0] for _, j, _ in assignment]).T
            py = ca.DM([points[j][1] for _, j, _ in assignment]).T
            heading = Xs[pose[2], nodes]
            y = Xs[pose[1], nodes] + ca.sin(heading) * px + ca.cos(heading) * py
            opti.subject_to(opti.bounded(ca.DM([lane.right + CLEARANCE for _, _, lane in assignment]).T, y,
                                         ca.DM([lane.left - CLEARANCE for _, _, lane in assignment]).T))
        opti.set_initial(Zs, (states / scale).T)
        opti.set_initial(Za, steering[None, :] / limit)
        opti.set_initial(Zw, np.clip(np.diff(steering)[None, :] / dt / rate, -1.0, 1.0))
        opti.minimize(cost)
        opti.solver("ipopt", IPOPT)
        with interrupts.solver_call() as call:
            solution = opti.solve()
            status = opti.stats()["return_status"]
        if call.failed:
            status = opti.stats().get("return_status", "failed")
            break
        states = np.array(solution.value(Xs)).T
        steering = np.array(solution.value(A)).ravel()
        again = _assignment(course, states[:, pose], points)
        if again == assignment:
            break
        assignment = again
    start_state = sim.trim(radius=math.inf, speed=speed).x  # the vehicle's own model judges the inputs
    start_state[[sim.model.state_names.index(name) for name in ("X", "Y", "psi")]] = x0[pose]
    result = _verify(sim, course, speed, times, steering, mean, start_state, driver.name, finish)
    result.metrics.update(optimiser=status, entry_speed=speed)
    if status not in SOLVED:
        result.metrics["passed"] = False
        result.message = f"the optimal driver finds no way through {course.name} at {speed:g} m/s ({status})"
    return result


def prediction(sim: Simulator) -> Simulator:
    """The optimiser's prediction model of ``sim``: its vehicle without the contacts' relaxation
    lengths (``axles.relaxation_length``), whose short time constants (σ/V, under 0.2 s) made the
    collocated problem stiff (an ISO 3888-1 optimisation of the shipped 8RWTV: 312 s with them,
    32 s without); the vehicle itself otherwise, and ``sim`` when it has no lags. Trims are the
    same either way (docs/design.md §16), and the optimal inputs are judged on ``sim``'s model."""
    if not sim.vehicle.axles.lags:
        return sim
    return as_simulator(sim.vehicle.with_parts(lag=False))


def _interval_function(sim: Simulator, kind: SteeringKind, tau: Sequence[float], C: ca.DM,
                       D: ca.DM) -> ca.Function:
    """One collocation interval, ``(x_k, X_c, a_k, w_k, mean, p, dt) -> (residual, x_{k+1})``: the
    Radau equations dt f(X_c,j, inputs(a_k + w_k dt τ_j, mean)) = Σ_r C_rj X_r and the end state."""
    def build() -> ca.Function:
        size = len(sim.model.state_names)
        xk, Xc = ca.SX.sym("xk", size), ca.SX.sym("Xc", size * DEGREE)
        a, w, mean, dt = ca.SX.sym("a"), ca.SX.sym("w"), ca.SX.sym("mean"), ca.SX.sym("dt")
        p = ca.SX.sym("p", len(sim.p))
        columns = [Xc[size * j:size * (j + 1)] for j in range(DEGREE)]
        residual, end = [], D[0] * xk
        for j in range(DEGREE):
            inputs = ca.vertcat(*kind.inputs(a + w * dt * tau[j], mean))
            slope = C[0, j] * xk
            for m in range(DEGREE):
                slope = slope + C[m + 1, j] * columns[m]
            residual.append(dt * sim.model.f(columns[j], inputs, p) - slope)
            end = end + D[j + 1] * columns[j]
        return ca.Function("collocation_interval", [xk, Xc, a, w, mean, p, dt], [ca.vertcat(*residual), end])

    return sim.model.function(("optimal_interval", DEGREE, kind.name), build)


def _verify(sim: Simulator, course: Course, speed: float, times: FloatArray, steering: FloatArray, mean: float,
            x0: FloatArray, driver_name: str, finish: float) -> SimulationResult:
    """Simulate the optimal inputs and judge the run like the preview driver's."""
    run = sim.run({"steering_input": Table(tuple(times), tuple(steering)), "mean_speed_input": Constant(mean)},
                  float(times[-1]), x0, rate=100.0, maneuver=f"{course.name}, optimal driver, {speed:g} m/s")
    path = course.path
    X, Y = run.states["X"], run.states["Y"]
    nearest = np.array([np.argmin((path.x - x) ** 2 + (path.y - y) ** 2) for x, y in zip(X, Y)])
    error = -(X - path.x[nearest]) * np.sin(path.heading[nearest]) + (Y - path.y[nearest]) * np.cos(
        path.heading[nearest])
    run.outputs.update(path_progress=path.s[nearest], path_error=error,
                       steering_command=np.interp(run.t, times, steering),
                       speed_reference=np.full_like(run.t, speed))
    run.metrics.update(course_metrics(run, course, sim.vehicle))
    if run.success and run.states["X"][-1] < finish:
        run.success = False
        run.message = f"the optimal inputs do not bring the vehicle through {course.name} (X = {run.states['X'][-1]:.1f} m)"
        run.metrics["passed"] = False
    if run.success:
        run.message = f"drove {course.name} at {speed:g} m/s with the optimal ({driver_name}-limited) steering"
    return run


def find_max_speed_optimal(vehicle: VehicleLike | VehicleModel | Simulator, course: Course, *,
                           driver: PreviewDriver | str | os.PathLike[str] = "preview", low: float = 2.0,
                           high: float = 30.0, tolerance: float = 0.25,
                           scan: tuple[float, ...] | None = None, progress: bool | None = False) -> dict[str, Any]:
    """The highest entry speed at which the optimal driver passes ``course`` (bisection, as
    :func:`~handling.simulate.closed_loop.find_max_speed`; each trial starts from the fastest
    passing run so far, then, if that fails, from the preview driver's run). An optimiser that
    fails at a speed counts as not passing there. ``progress``: a bar on stderr over the runs."""
    sim = as_simulator(vehicle)

    def trial(v: float, best: SimulationResult | None) -> SimulationResult:
        run = optimal_run(sim, course, v, driver=driver, start=best)
        if not run.metrics["passed"] and best is not None:  # the other first guess: the preview driver's run
            run = optimal_run(sim, course, v, driver=driver, continuation=False)
        return run

    return highest_passing(trial, low, high, tolerance, try_high=True, scan=scan, progress=progress)
