"""The batched trim that follows the turn from straight driving: the root it arrives at lies on
the branch of steady states connected to straight driving.

For a specification with a straight-driving counterpart c₀ (:func:`~handling.trim.spec.straight_origin`:
the turning quantity at zero, the speed kept) the fused point of :func:`homotopy_function` solves
g(w_k; c₀ + t_k (c − c₀)) = 0 for t_k = 1 − (1 − k/K)^g, k = 1 … K, with ``fast_newton``, each
step from a predictor: the first from the linear model's straight guess along the linear
model's change of w over the turn, the others the secant through the last two roots.

The path is *reached* when every step

* stayed near the branch (scaled residual below :data:`STEP_TOLERANCE`; the last step converged),
* stayed within the model's validity (every margin of :mod:`handling.trim.validity` positive:
  no wheel lifted off, no steer angle or wheel slip of an Ackermann vehicle beyond its limit, no
  wheel sunk to its radius), and
* found its root within :data:`TRUST` (scaled max norm) of its predictor, or within
  :data:`STEP_SHARE` of the predicted step where that is longer.

A step that jumps to another root — past a fold of the steady states, onto an isolated branch —
or that passes through states outside the model's validity is a miss, never an answer. The root
at t = 1 is then the steady state a driver reaches by tightening the turn at constant speed.

This is natural-parameter continuation (Allgower and Georg, *Introduction to Numerical
Continuation Methods*, 2003, ch. 2), fixed in length so that it maps over many points and
compiles to C like the plain Newton point of :func:`~handling.trim.residual.point_function`. The
residual and the validity margins of every step are call nodes of the graph, not K inlined copies.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Sequence

from typing import Any

import casadi as ca

from ..model import VehicleModel, model_function
from ..typing import Value, Vector

#: the Functions every homotopy step calls (:func:`_parts`): the last step's and an intermediate step's
#: Newton solve, the scaled residual, the least validity margin and the outputs
_Parts = tuple[ca.Function, ca.Function, ca.Function, ca.Function, ca.Function]
from .options import TrimOptions
from .residual import nan_aware_max_norm, robust_residual, share_residual
from .validity import DIRECTION, margin_values, margins, steady_outputs

#: most a step's root may lie from its predictor (scaled max norm: speeds by V, the yaw rate by V/L,
#: a steer angle by 1 rad, a speed input by V)
TRUST = 0.1
#: ... or, where the predicted step is longer, within this share of it (the corrector of a step
#: stays closer to its predictor than the step is long: Allgower and Georg's distance criterion)
STEP_SHARE = 0.5
#: an intermediate step's iterate must have a scaled residual below this: near the branch, not lost
#: (it need not have converged: at a kink of the soft-ground model Newton can stall at 4e-3 between
#: roots it reaches on either side; the last step is verified like every trim)
STEP_TOLERANCE = 1e-2
#: Newton iterations of an intermediate step
LOOSE_ITERATIONS = 6


def unknown_scale(input_names: Sequence[str], speed: Value, span: Value, inputs: Iterable[Any],
                  fmax: Callable[[Value, Value], Value]) -> list[Value]:
    """The scale of each trim unknown (u, v, r, input_1, input_2): speeds by the speed V (at least
    1 m/s), the yaw rate by V/L (L the span of the axles), a steer angle by 1 rad, a speed input
    by V or by its own size where larger (``inputs``, the unknowns' inputs: a track that spins at
    many times the ground speed near saturation). Plain arithmetic and ``fmax``: for CasADi
    symbols and NumPy arrays alike (``fmax`` is ``casadi.fmax`` or ``numpy.fmax``)."""
    return [speed, speed, speed / span, *[1.0 + 0.0 * speed if name == "steer_angle" else fmax(speed, abs(value))
                                         for name, value in zip(input_names, inputs)]]


def axle_span(model: VehicleModel, p: Vector) -> Vector:
    """L, the distance from the first to the last axle, from the parameter vector."""
    names = model.parameter_names
    return p[names.index("position_1")] - p[names.index(f"position_{model.axle_count}")]


def homotopy_function(model: VehicleModel, options: TrimOptions, keys: tuple[str, str], steps: int,
                      iterations: int, compiled: bool | None, grading: int = 1) -> ca.Function:
    """The fused trim of one point along the turn, ``(w_start, w_end, c0, c, p) -> (w, residual, y, reached)``.

    Parameters
    ----------
    model : VehicleModel
    options : TrimOptions
        Its validity limits hold at every step (:mod:`handling.trim.validity`).
    keys : pair of str
        The canonical specified quantities.
    steps : int
        K, the steps from straight driving.
    grading : int
        g of the steps' ends t_k = 1 − (1 − k/K)^g: 1 uniform, 2 finer towards the point (a
        branch whose inputs grow without bound as the ground saturates).
    iterations : int
        Newton iterations of each solve (the straight one and every step).
    compiled : bool or None
        As :func:`~handling.trim.residual.point_function`.

    Notes
    -----
    ``w_start`` and ``w_end`` are the linear model's guesses at c₀ and c (5 each); ``reached`` is 1
    when every step converged within :data:`TRUST` of its predictor (module docstring), else 0.
    ``residual`` is the scaled residual at the last root; callers verify it
    (:func:`handling.trim.acceptance.verify`) like every other root.
    """
    def build() -> ca.Function:
        layout = model.trim_layout
        newton, loose, step_residual, least_margin, outputs = _parts(model, options, keys, iterations)
        w_start, w_end = ca.SX.sym("w_start", layout.base), ca.SX.sym("w_end", layout.base)
        c0, c = ca.SX.sym("c0", 2), ca.SX.sym("c", 2)
        p = ca.SX.sym("p", len(model.parameter_names))

        def start(w: ca.SX) -> ca.SX:
            return layout.start(model, w, p)

        speed = ca.fmax(ca.sqrt(w_start[0] ** 2 + w_start[1] ** 2), 1.0)
        span = axle_span(model, p)
        reached: ca.SX | int = 1
        z_prev: ca.SX = start(w_start)
        z: ca.SX | None = None
        t = [1.0 - (1.0 - k / steps) ** grading for k in range(steps + 1)]
        for k in range(1, steps + 1):
            ck = c0 + t[k] * (c - c0)
            if z is None:  # from the linear model's straight guess along its change over the turn
                guess = start(w_start + t[1] * (w_end - w_start))
            else:  # the secant through the last two roots
                guess = z + (t[k] - t[k - 1]) / (t[k - 1] - t[k - 2]) * (z - z_prev)
            solve = newton if k == steps else loose
            z_prev, z = (z_prev if z is None else z), solve(guess, ca.vertcat(ck, p))
            if k < steps:
                reached *= step_residual(z, ca.vertcat(ck, p)) <= STEP_TOLERANCE
            reached *= least_margin(z, p) > 0
            scale = ca.vertcat(*unknown_scale(model.input_names, speed, span,
                                              [layout.input(guess, 0), layout.input(guess, 1)], ca.fmax))
            step = ca.norm_inf((layout.steady(guess) - layout.steady(z_prev)) / scale)
            reached *= ca.norm_inf((layout.steady(z) - layout.steady(guess)) / scale) <= ca.fmax(TRUST, STEP_SHARE * step)
        if z is None:  # pragma: no cover - steps >= 1
            raise ValueError("a homotopy takes at least one step")
        q = ca.vertcat(c, p)
        scaled = step_residual(z, q)
        w = layout.steady(z)
        y = outputs(z, p)
        return ca.Function(f"trim_homotopy_{'_'.join(keys)}_{steps}_{iterations}_{grading}", [w_start, w_end, c0, c, p],
                           [w, scaled, y, reached], ["w_start", "w_end", "c0", "c", "p"],
                           ["w", "residual", "y", "reached"])

    return model_function(model, homotopy_key(options, keys, steps, iterations, grading), build, compiled=compiled)


def _parts(model: VehicleModel, options: TrimOptions, keys: tuple[str, str], iterations: int) -> _Parts:
    """The Functions every homotopy of ``keys`` calls (memoised on the model, shared by every K and
    grading): the last step's and an intermediate step's ``fast_newton``, the scaled residual,
    the least validity margin (forward travel aside: the direction is verified at the end) and
    the outputs, each a call node of the homotopy's graph rather than K inlined copies."""
    def build() -> _Parts:
        shares = share_residual(model, keys)  # the tracks' shares as calls, as the batched point has them
        residual = robust_residual(model, keys) if shares is None else shares.residual
        jacobian = {} if shares is None else {"jacobian_function": shares.jacobian}
        newton = ca.rootfinder("trim_step", "fast_newton", residual,
                               {"max_iter": int(iterations), "abstol": 1e-13, "abstolStep": 1e-15,
                                "error_on_fail": False, **jacobian})
        loose = ca.rootfinder("trim_step_loose", "fast_newton", residual,
                              {"max_iter": LOOSE_ITERATIONS, "abstol": 1e-9, "abstolStep": 1e-12,
                               "error_on_fail": False, **jacobian})
        z, q = ca.SX.sym("z", residual.size1_in(0)), ca.SX.sym("q", residual.size1_in(1))
        p = ca.SX.sym("p", len(model.parameter_names))
        if shares is None:
            y, loads = steady_outputs(model, z, p), None
        else:
            y, loads = shares.outputs(z, p, shares.forces(z, p)), shares.linear_loads(z, p)
        never = {"never_inline": True}
        step_residual = ca.Function("trim_step_residual", [z, q], [nan_aware_max_norm(residual(z, q))], never)
        inside = [h for margin, h in zip(margins(model, options), margin_values(model, options, z, p, y, loads))
                  if margin.reason != DIRECTION]
        least_margin = ca.Function("trim_step_margin", [z, p], [ca.mmin(ca.vertcat(*inside))], never)
        outputs = ca.Function("trim_step_outputs", [z, p], [y], never)
        return newton, loose, step_residual, least_margin, outputs

    return model.function(("trim_homotopy_parts", keys, int(iterations), options.max_steer_angle,
                           options.max_wheel_slip), build)


def homotopy_key(options: TrimOptions, keys: tuple[str, str], steps: int, iterations: int, grading: int) -> tuple:
    """The name of a :func:`homotopy_function` among the model's Functions."""
    return ("trim_homotopy", keys, int(steps), int(iterations), int(grading), options.max_steer_angle,
            options.max_wheel_slip)
