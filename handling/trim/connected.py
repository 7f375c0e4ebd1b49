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

A root without a certificate is not returned: the point fails with reason ``not_connected``,
and its message gives the root's steering input, sideslip and wheel spin (``handling
equilibria`` lists every steady state there, and finds connected ones beyond both homotopies'
reach). Specifications with no straight-driving counterpart (two turning quantities) and trims
from a caller's guess are not assessed (``connected`` is None).
"""

from __future__ import annotations

import math

import numpy as np

from .acceptance import REASONS
from .guess import initial_guess
from .homotopy import TRUST, axle_span, unknown_scale
from .residual import UNKNOWNS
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


def scaled_distance(model, p, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) max |a − b| / scale over the five trim unknowns, scaled at b
    (:func:`~handling.trim.homotopy.unknown_scale`)."""
    speed = np.maximum(np.hypot(b[0], b[1]), 1.0)
    scale = unknown_scale(model.input_names, speed, axle_span(model, p), b[3:5], np.fmax)
    with np.errstate(invalid="ignore"):
        distance = np.abs(a[0] - b[0]) / scale[0]
        for row in range(1, UNKNOWNS):
            np.fmax(distance, np.abs(a[row] - b[row]) / scale[row], out=distance)
    return np.where(np.isfinite(a[:UNKNOWNS]).all(axis=0), distance, np.inf)


def one_step(model, p, roots: np.ndarray, guesses: np.ndarray) -> np.ndarray:
    """(N,) bool: the root lies within the trust region of its linear-model guess (step 1)."""
    return scaled_distance(model, p, roots, guesses) <= TRUST


def straight_start(vehicle, linear, spec: Specification, direction: np.ndarray):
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


def certification_spec(vehicle, along: str, held: str, w: np.ndarray, y: np.ndarray, output_index) -> Specification:
    """The specification of each root w along which it is certified (step 3): the root's value of
    ``along`` (``"steering_input"`` or ``"curvature"``) and of ``held`` (``"speed"`` or
    ``"mean_speed_input"``; the mean speed input also when driving backwards)."""
    turn = y[output_index(along)]
    if held == "mean_speed_input" or (w[0] < 0).any():
        return Specification.of(vehicle, {along: turn, "mean_speed_input": y[output_index("mean_speed_input")]})
    return Specification.of(vehicle, {along: turn, "speed": np.hypot(w[0], w[1])})


def off_branch_message(kind, contact: str, outputs: dict) -> str:
    """The message of a point whose only root found has no certificate (``contact``: ``"track"``
    or ``"tyre"``)."""
    slips = [abs(value) for name, value in outputs.items() if name.startswith("sx_") and math.isfinite(value)]
    spin = f", largest {'track' if contact == 'track' else 'wheel'} slip {max(slips):.0%}" if slips else ""
    return (f"{REASONS['not_connected']}: the solver found {kind.equation(outputs['steering_input'])} with sideslip "
            f"{math.degrees(outputs['sideslip']):.1f} deg{spin}, but neither tightening the turn nor turning the "
            "steering from straight driving at this speed arrives there (an isolated branch such as a power slide, "
            "or beyond a fold of the steady states); 'handling equilibria' lists every steady state here")
