"""The rule of every trim: the steady state returned is the one connected to straight driving.

The trim equations can have several roots at one operating point: near the friction limit a
second stable state with a much larger steering input, and isolated branches of power slides
(sideslip about 30°, spinning wheels) that no amount of steering from straight driving reaches.
Newton from a guess can converge to any of them. A trim therefore returns a root only with a
*certificate* that it lies on the branch of steady states that starts at straight driving at
the same speed (or the same speed input):

1. **one step** — the root lies within :data:`~handling.trim.homotopy.TRUST` of the linear
   model's prediction for the point (the linear model is that branch's tangent at straight
   driving); most points of a sweep are certified so, at no cost beyond the Newton solve;
2. **following the turn** — else the batched homotopy of :mod:`handling.trim.homotopy` tightens
   the turn from straight driving in :data:`FOLLOW_STEPS` steps, each within the trust region of
   its predictor; its root replaces whatever the first solve found;
3. **following the steering** — a root found otherwise (from a neighbour, or by the robust
   path) is kept only when a homotopy from straight driving arrives at the same root
   (:data:`SAME_ROOT`): the trim's own in finer steps, then in the *steering input* to the
   root's steering input and in finer, graded steps of the curvature and of the steering input
   (:data:`CERTIFICATION`), holding what the trim holds — its speed, or its mean speed input.
   Along the steering input the branch passes the folds of the curvature (where two stable turns
   coexist) that the first homotopy cannot; along the curvature it passes the folds of the
   steering input.

4. **tracing the branch** — where those homotopies fail (a kink of the soil model where their
   Newton steps stall, a branch bending towards its fold, or a track spinning ever faster towards
   the saturation asymptote), the branch itself is traced from straight driving by pseudo-arclength
   continuation (:class:`Traces`, the continuation of :mod:`handling.limits`, through its folds) at
   the root's speed (or mean speed input) until it meets the point: the trim's own equations are
   solved from that crossing and the root found there replaces the uncertified one. Points no
   pass solved get the same: the branch's crossing of the point is solved there (a pair such as a
   speed and a speed input, which the linear guess cannot place, is met on the left turn first; a
   pair of the curvature and another turning quantity is met on the branch along the speed on that
   radius, not assessed). Each branch is traced once per run.

A root without a certificate is not returned: the point fails with reason ``not_connected``,
and its message gives the root's steering input, sideslip and wheel spin (``handling
equilibria`` lists every steady state there, and finds connected ones beyond both homotopies'
reach). Specifications with no straight-driving counterpart (two turning quantities) and trims
from a caller's guess are not assessed (``connected`` is None).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import interrupts
from ..errors import TrimError
from ..model import LinearCriteria, VehicleModel
from ..typing import FloatArray
from ..units import to_shown
from ..vehicle import SteeringKind, Vehicle
from .acceptance import REASONS
from .branches import Branch
from .guess import initial_guess
from .homotopy import TRUST, axle_span, unknown_scale
from .options import TrimOptions
from .residual import robust_residual, robust_start
from .result import TrimBatch
from .spec import Specification, straight_origin

#: steps of the homotopy that follows the turn (step 2 of the module docstring)
FOLLOW_STEPS = 3
#: the homotopies of step 3, tried in turn on the roots not yet certified: (quantity followed —
#: None for the trim's own specification —, steps, grading). The graded ones take steps ever
#: finer towards the point, for branches whose inputs grow without bound as the ground saturates
#: (a track spinning at hundreds of times the ground speed in the tightest skid-steered turns).
CERTIFICATION = ((None, 32, 2), ("steering_input", 8, 1), ("curvature", 32, 2), ("steering_input", 32, 2),
                 ("curvature", 64, 3))
#: Newton iterations of a homotopy's last step
ITERATIONS = 8
#: two roots closer than this (scaled max norm) are the same steady state: distinct steady states
#: at one point differ by tenths (sheets of a fold, an isolated branch); one root solved from two
#: specifications can differ by far more than the trim tolerance where the branch is steep (near
#: a fold, or where a spinning track's speed grows without bound)
SAME_ROOT = 1e-2


def scaled_distance(model: VehicleModel, p: FloatArray, a: FloatArray, b: FloatArray) -> FloatArray:
    """(N,) max |a − b| / scale over the five trim unknowns, scaled at b
    (:func:`~handling.trim.homotopy.unknown_scale`)."""
    speed = np.maximum(np.hypot(b[0], b[1]), 1.0)
    layout = model.trim_layout
    scale = np.array(unknown_scale(model.input_names, speed, axle_span(model, p), layout.inputs(b), np.fmax))
    steady = layout.steady(a)
    with np.errstate(invalid="ignore"):  # NaN rows are ignored here and the point made infinitely far below
        distance = np.fmax.reduce(np.abs(steady - layout.steady(b)) / scale, axis=0)
    return np.where(np.isfinite(steady).all(axis=0), distance, np.inf)


def one_step(model: VehicleModel, p: FloatArray, roots: FloatArray, guesses: FloatArray) -> NDArray[np.bool_]:
    """(N,) bool: the root lies within the trust region of its linear-model guess (step 1)."""
    return scaled_distance(model, p, roots, guesses) <= TRUST


def straight_start(vehicle: Vehicle, linear: LinearCriteria, spec: Specification,
                   direction: FloatArray) -> tuple[FloatArray, FloatArray] | None:
    """The straight-driving counterpart of ``spec`` and the linear model's guesses there:
    ``(origin values, start guesses)``, or None when ``spec`` has no straight counterpart
    (:func:`~handling.trim.spec.straight_origin`). A homotopy runs from there to ``spec``, whose
    own guesses are :func:`~handling.trim.guess.initial_guess`."""
    origin = straight_origin(vehicle, spec.keys, spec.values)
    if origin is None:
        return None
    straight = Specification(spec.user_keys, spec.user_values, spec.keys, origin)
    return origin, initial_guess(vehicle, linear, straight, direction)


def held_quantity(keys: tuple[str, str]) -> str:
    """What a certification homotopy of a ``keys`` trim holds: the speed where ``keys`` fix it, else
    the mean speed input (a specification of inputs: the branch at a held speed input)."""
    return "speed" if "speed" in keys else "mean_speed_input"


def certification_spec(vehicle: Vehicle, along: str, held: str, w: FloatArray, y: FloatArray,
                       output_index: Callable[[str], int]) -> Specification:
    """The specification of each root w along which it is certified (step 3): the root's value of
    ``along`` (``"steering_input"`` or ``"curvature"``) and of ``held`` (``"speed"`` or
    ``"mean_speed_input"``; the mean speed input also when driving backwards)."""
    turn = y[output_index(along)]
    if held == "mean_speed_input" or (w[0] < 0).any():
        return Specification.of(vehicle, {along: turn, "mean_speed_input": y[output_index("mean_speed_input")]})
    return Specification.of(vehicle, {along: turn, "speed": np.hypot(w[0], w[1])})


def off_branch_message(kind: SteeringKind, contact: str, outputs: Mapping[str, float], held: str = "speed") -> str:
    """The message of a point whose only root found has no certificate (``contact``: ``"track"``
    or ``"tyre"``; ``held``: what the certificate held, :func:`held_quantity`)."""
    slips = [abs(value) for name, value in outputs.items() if name.startswith("sx_") and math.isfinite(value)]
    spin = f", largest {'track' if contact == 'track' else 'wheel'} slip {max(slips):.0%}" if slips else ""
    return (f"{REASONS['not_connected']}: the solver found {kind.equation(outputs['steering_input'])} with sideslip "
            f"{to_shown('sideslip', outputs['sideslip']):.1f} deg{spin}, but neither tightening the turn, turning the "
            f"steering nor tracing the branch from straight driving at this "
            f"{'speed' if held == 'speed' else 'mean speed input'} arrives there (an isolated branch such as a power "
            "slide, or beyond a fold of the steady states); 'handling equilibria' lists every steady state here")



#: the branch traced from straight driving for each held quantity (step 4 of the module docstring;
#: :data:`~handling.trim.branch_equations.MODES`): the curvature free at a speed, the steering input
#: free at a mean speed input
TRACED = {"speed": "curvature", "mean_speed_input": "steering_input"}


def connected_branch(vehicle: Vehicle, model: VehicleModel, p: FloatArray, options: TrimOptions, linear: LinearCriteria,
                     held: str, fixed: float) -> tuple[Branch, FloatArray] | None:
    """The branch of steady states connected to straight driving with ``held`` (``"speed"`` or
    ``"mean_speed_input"``) at ``fixed``, and its straight-driving start Y = (z, 0) — the start
    and the branch :mod:`handling.limits` follows — or None where straight driving forwards has
    no steady state the branch equations hold."""
    straight = Specification.of(vehicle, {"curvature": 0.0, "speed": fixed} if held == "speed"
                                else {"steering_input": 0.0, "mean_speed_input": fixed})
    w = initial_guess(vehicle, linear, straight, np.ones(1))[:, 0]
    traced = Branch(model, p, TRACED[held], fixed, options)
    try:
        start = traced.polish(np.concatenate([robust_start(model, w, p), [0.0]]))
    except TrimError:
        return None
    return traced, start


#: the speed at which the branch on a radius starts (m/s: the start of :mod:`handling.limits` on a
#: radius), and the slowest it is followed down to
RADIUS_START, SLOWEST = 1.0, 0.05


class Solver(Protocol):
    """What the traced pass asks of the robust path (:class:`handling.trim.robust.RobustSolver`)."""

    def _attempt(self, keys: tuple[str, str], values: FloatArray, guess: ArrayLike,
                 short: bool = False) -> tuple[FloatArray | None, float, int]: ...
    def _check(self, keys: tuple[str, str], values: FloatArray, w: FloatArray | None, residual: float,
               direction: float) -> tuple[str, FloatArray | None]: ...


class Engine(Protocol):
    """What the traced pass reads of the trim engine (:class:`handling.trim.engine.TrimEngine`, which
    runs it)."""

    @property
    def vehicle(self) -> Vehicle: ...
    @property
    def model(self) -> VehicleModel: ...
    @property
    def p(self) -> FloatArray: ...
    @property
    def options(self) -> TrimOptions: ...
    @property
    def linear(self) -> LinearCriteria: ...
    @property
    def robust(self) -> Solver: ...
    def run(self, spec: Specification) -> TrimBatch: ...


class Traces:
    """The branches connected to straight driving (step 4), each traced once per run: by pseudo-
    arclength continuation (:class:`~handling.trim.branches.Branch`, as :mod:`handling.limits`
    traces it) from straight driving towards one side, through its folds, until it ends at a
    validity limit or at the saturation asymptote, or returns to straight driving."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.paths: dict = {}

    def path(self, held: str, fixed: float, side: float) -> list[FloatArray]:
        """The points Y = (z, λ) of the branch at ``held`` = ``fixed`` towards λ·side > 0 ([] where
        it cannot be started). ``held`` ``"curvature"``: the branch on that radius with the speed
        free, from :data:`RADIUS_START` (side +1 faster, −1 slower, down to :data:`SLOWEST`)."""
        key = (held, fixed, side)
        if key not in self.paths:
            begun = self._begin(held, fixed)
            path = []
            if begun is not None:
                traced, start = begun
                bound = math.inf if held != "curvature" or side > 0 else -SLOWEST
                try:
                    path = traced.follow(start, side, bound=bound, return_share=0.0).path
                except TrimError:
                    path = [start]
            self.paths[key] = path
        return self.paths[key]

    def _begin(self, held: str, fixed: float) -> tuple[Branch, FloatArray] | None:
        engine = self.engine
        if held != "curvature":
            return connected_branch(engine.vehicle, engine.model, engine.p, engine.options, engine.linear, held, fixed)
        slow = engine.run(Specification.of(engine.vehicle, {"curvature": fixed, "speed": RADIUS_START}))
        if slow.reasons[0] != "ok":
            return None
        traced = Branch(engine.model, engine.p, "speed", fixed, engine.options)
        try:
            return traced, traced.polish(np.concatenate([robust_start(engine.model, slow.w[:, 0], engine.p),
                                                         [RADIUS_START]]))
        except TrimError:
            return None


def traced_root(engine: Engine, traces: Traces, keys: tuple[str, str], values: FloatArray, held: str, fixed: float,
                sides: tuple[float, ...] = (1.0, -1.0)) -> tuple[FloatArray, float, FloatArray] | None:
    """Step 4 for one point of canonical ``keys`` at ``values`` (2,): the first state, from straight
    driving, where the connected branch at ``held`` (``"speed"``, ``"mean_speed_input"``, or
    ``"curvature"``: the branch on a radius, :meth:`Traces.path`) = ``fixed`` meets the
    specification, solved there on the trim's own equations (Newton with line search from the
    crossing) and verified; ``(w, residual, y)``, or None where the traced branch meets the point
    nowhere (on either of ``sides``, in turn).

    The branch holds ``fixed``; the specification's other equation changes sign along it where it
    crosses the point. A root counts only within :data:`~handling.trim.homotopy.TRUST` of its
    crossing (the trust region by which every homotopy step keeps a root as the branch's own)."""
    if not (math.isfinite(fixed) and (fixed > 0 or (held == "curvature" and fixed != 0))):
        return None
    model, p = engine.model, engine.p
    watched = 3 + (keys.index(next(k for k in keys if k != held)))
    residual = robust_residual(model, keys)
    for side in sides:
        path = traces.path(held, fixed, side)
        if len(path) < 2:
            continue
        Z = np.array(path).T[:-1]
        q = np.repeat(np.concatenate([values, p])[:, None], Z.shape[1], axis=1)
        g = np.array(residual.map(Z.shape[1])(Z, q))[watched]
        for k in np.flatnonzero((g[:-1] * g[1:] <= 0) & (g[:-1] != g[1:])):
            guess = Z[:, k] + g[k] / (g[k] - g[k + 1]) * (Z[:, k + 1] - Z[:, k])
            w, res, _ = engine.robust._attempt(keys, values, model.trim_layout.steady(guess))
            interrupts.check()
            if w is None:
                continue
            code, y = engine.robust._check(keys, values, w, res, 1.0)
            if code == "ok" and scaled_distance(model, p, w[:, None], model.trim_layout.steady(guess)[:, None])[0] <= TRUST:
                assert y is not None  # verified (_check)
                return w, res, y
    return None
