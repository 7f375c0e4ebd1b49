"""What a trim is asked for: two fixed quantities per point, checked and put in canonical form.

A steady state has five unknowns, w = (u, v, r, input_1, input_2), and three equilibrium
equations; two *specified quantities* complete the system. They are chosen from
:data:`SPEC_QUANTITIES` — or the vehicle's own input names — for example the thesis's radius and
speed. :class:`Specification` holds N points of one pair of quantities as arrays, in the user's
terms (``radius``) and in the canonical form the solver uses (``curvature``, Ackermann inputs as
the handling inputs, the pair sorted); a single trim is N = 1. Everything that makes a point
*invalid input* — an unknown or repeated quantity, NaN, a zero radius, a speed that is not
positive — raises :class:`~handling.errors.SpecificationError` naming the point, through every
door alike. Whether a valid point has a steady state is the solver's question
(:mod:`handling.trim.acceptance`).
"""

from __future__ import annotations

from dataclasses import dataclass
from collections.abc import Sequence
from typing import Any, Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecificationError
from ..numbers import count, real_array
from ..typing import FloatArray
from ..vehicle import Vehicle

#: Quantities that may be fixed in a trim, with their SI units. ``radius`` is signed (+ left),
#: ``inf`` is straight driving. ``steering_input`` is δ (rad) for Ackermann steering and
#: σ = (V_R − V_L)/((V_R + V_L)/2) for skid steering. ``mean_speed_input`` is the wheel speed
#: (Ackermann) or the mean of the left and right peripheral speeds (skid).
SPEC_QUANTITIES = {
    "speed": "m/s",
    "radius": "m",
    "curvature": "1/m",
    "yaw_rate": "rad/s",
    "lateral_acceleration": "m/s^2",
    "steering_input": "rad or -",
    "mean_speed_input": "m/s",
}
#: Other names accepted for a quantity.
ALIASES = {"track_speed": "mean_speed_input", "wheel_speed_mean": "mean_speed_input"}
#: Quantities that are zero in straight driving.
TURNING = ("curvature", "yaw_rate", "lateral_acceleration", "steering_input")
#: Most points one specification may hold by default (a grid beyond it is refused before anything
#: is built; ``max_points=`` of :class:`~handling.trim.engine.TrimEngine`, :class:`~handling.trim.Trimmer`,
#: :class:`~handling.trim.batch.BatchTrimmer` and :func:`~handling.batch.batch_trim` raises it). Ten
#: million points of trims alone (``outputs=[]``: every model output on demand) keep about 1.2 GB;
#: what a batch keeps is bounded by :data:`MAX_BATCH_MEMORY` too (:func:`check_memory`). More
#: points are a sweep's work (:mod:`handling.sweep`: chunks written to disk as they finish) or the
#: command line's, which trims a grid in blocks (``--max-points``).
MAX_POINTS = 10_000_000
#: Bytes a batch holds for one point beside its kept outputs: the point (user and canonical, 32),
#: its five unknowns (40), residual (8), reason, message, pass and certificate (8 each) and counts
#: (4 each): 120, measured for 2x10^5 points of the shipped 10RWTV with ``outputs=[]``; a failed point
#: also keeps its nearest steady state (about 1.5 kB).
BATCH_BYTES = 144
#: Bytes one point takes while a run's passes hold it, beside every model output (8 bytes each):
#: its guesses, the parameters repeated for the mapped evaluation, the passes' temporaries
#: (measured: 1.4 kB for 65 536-point chunks of the 10RWTV, 1.8 kB for 4096-point ones of the 8RWTV).
PASS_BYTES = 2000
#: Most memory a batch may take by default, bytes (a run that would need more is refused before it
#: allocates, :func:`check_memory`; ``max_points=`` given lifts it).
MAX_BATCH_MEMORY = 2_000_000_000
#: Points a run solves at a time (:meth:`TrimEngine.run <handling.trim.engine.TrimEngine.run>`, and
#: ``handling trim``'s blocks): the passes hold every model output of this many points (the 10RWTV's
#: 50 MB), the batch only what it keeps.
RUN_CHUNK = 1 << 14


def batch_memory(points: int, kept_outputs: int, model_outputs: int) -> int:
    """Bytes a run of ``points`` points takes at its peak: the batch (:data:`BATCH_BYTES` and 8
    bytes per kept output a point) and the passes over one chunk (:data:`RUN_CHUNK` points with
    every one of the model's outputs)."""
    return points * (BATCH_BYTES + 8 * kept_outputs) + min(points, RUN_CHUNK) * (PASS_BYTES + 8 * model_outputs)


def check_memory(points: int, kept_outputs: int, model_outputs: int) -> None:
    """Refuse a run whose results would take more than :data:`MAX_BATCH_MEMORY`, before it allocates,
    saying how much and what to do."""
    need = batch_memory(points, kept_outputs, model_outputs)
    if need > MAX_BATCH_MEMORY:
        lean = batch_memory(points, 0, model_outputs)
        fewer = (f"keep fewer outputs (outputs=[...]: the others are computed when read; with none kept "
                 f"{lean / 1e9:.1f} GB), " if kept_outputs and lean <= MAX_BATCH_MEMORY else "")
        raise SpecificationError(
            f"{points:,} points keeping {kept_outputs} outputs each would take about {need / 1e9:.1f} GB of memory "
            f"(more than {MAX_BATCH_MEMORY / 1e9:g} GB); {fewer}split the work into a sweep (handling sweep: chunks "
            "written to disk as they finish), or give max_points=N (Trimmer, BatchTrimmer, batch_trim) if the "
            "memory is there")


def canonical_name(vehicle: Vehicle, key: str) -> str:
    """The canonical trim quantity for a user's key: ``radius`` -> ``curvature``, the aliases, and
    the inputs that are handling inputs (Ackermann ``steer_angle``/``wheel_speed``)."""
    name = vehicle.steering_kind.handling_name(ALIASES.get(key, key))
    return "curvature" if name == "radius" else name


def allowed_quantities(vehicle: Vehicle) -> dict[str, str]:
    """Every quantity a trim of ``vehicle`` may fix, with its unit."""
    allowed = dict(SPEC_QUANTITIES)
    for name in vehicle.input_names:
        allowed[name] = "rad" if name == "steer_angle" else "m/s"
    return allowed


@dataclass(frozen=True)
class Specification:
    """N operating points of one pair of specified quantities.

    Attributes
    ----------
    user_keys : pair of str
        The quantities as the user named them (``radius``, ``speed``).
    user_values : numpy.ndarray
        (2, N) their values, SI, as given (a radius as a radius, ``inf`` for straight).
    keys : pair of str
        The canonical quantities, sorted (``curvature``, ``speed``).
    values : numpy.ndarray
        (2, N) the canonical values (a radius as the curvature 1/R, 0 for straight).
    """

    user_keys: tuple[str, str]
    user_values: np.ndarray
    keys: tuple[str, str]
    values: np.ndarray

    @classmethod
    def of(cls, vehicle: Vehicle, points: Mapping[str, Any], max_points: int | None = None) -> "Specification":
        """Check and canonicalise points given as ``{quantity: value or sequence}``.

        Both quantities are broadcast against each other (a scalar and a sequence, or two
        sequences of one length). Keys whose value is None are ignored. At most ``max_points``
        points (default :data:`MAX_POINTS`: their results take memory).

        Raises
        ------
        SpecificationError
            Not exactly two quantities, an unknown or repeated one, non-numbers, NaN, a zero
            radius, a speed that is not > 0, a non-finite value other than an infinite radius,
            straight driving with a yaw rate.
        """
        allowed = allowed_quantities(vehicle)
        given = {k: v for k, v in points.items() if v is not None}
        canonical: dict[str, str] = {}
        for key in given:
            name = canonical_name(vehicle, key)
            if name not in allowed and name != "curvature":
                raise SpecificationError(
                    f"unknown trim quantity {key!r}; choose two of: {', '.join(sorted(allowed))}")
            if name in canonical.values():
                raise SpecificationError(f"{key!r} is given twice (as {name}); give two different quantities")
            canonical[key] = name
        if len(canonical) != 2:
            listed = ", ".join(canonical) or "nothing"
            raise SpecificationError(
                f"a trim needs exactly two quantities fixed, got {len(canonical)} ({listed}); "
                f"choose two of: {', '.join(sorted(allowed))} (e.g. radius and speed)")
        first, second = canonical  # exactly two
        user_keys = (first, second)
        columns = []
        for key in user_keys:
            columns.append(real_array(given[key], key))  # booleans, strings, huge integers refused by name
        try:
            user = (np.array(columns, dtype=float) if columns[0].size == columns[1].size
                    else np.vstack(np.broadcast_arrays(*columns)).astype(float))
        except ValueError:
            raise SpecificationError(f"{user_keys[0]} and {user_keys[1]} have {columns[0].size} and "
                                     f"{columns[1].size} values; give one each, or equally many") from None
        check_count(user.shape[1], max_points)
        values = np.empty_like(user)
        for row, key in enumerate(user_keys):
            values[row] = _canonical_column(key, canonical[key], user[row])
        order = sorted(range(2), key=lambda k: canonical[user_keys[k]])
        keys = (canonical[user_keys[order[0]]], canonical[user_keys[order[1]]])
        if order != [0, 1]:  # (no copy of a large grid already in order)
            values = values[order]
        if keys == ("curvature", "yaw_rate"):
            bad = (values[0] == 0.0) & (values[1] != 0.0)
            if bad.any():
                k = int(np.flatnonzero(bad)[0])
                raise SpecificationError(f"straight driving (infinite radius) with a yaw rate of {values[1, k]:g} "
                                         "rad/s is contradictory")
        return cls(user_keys, user, keys, values)

    # ------------------------------------------------------------------ views
    def __len__(self) -> int:
        return self.values.shape[1]

    def point(self, k: int) -> dict[str, float]:
        """Point ``k`` in the user's terms, ``{quantity: value}``."""
        return {key: float(self.user_values[row, k]) for row, key in enumerate(self.user_keys)}

    def canonical_point(self, k: int) -> dict[str, float]:
        """Point ``k`` in canonical form, ``{quantity: value}``."""
        return {key: float(self.values[row, k]) for row, key in enumerate(self.keys)}

    def column(self, key: str) -> np.ndarray | None:
        """The canonical values of one quantity (None if it is not specified)."""
        return self.values[self.keys.index(key)] if key in self.keys else None

    def fixed(self, key: str) -> np.ndarray:
        """The canonical values of a quantity the points fix (:meth:`column` of one that is there).

        Raises
        ------
        KeyError
            If ``key`` is not one of :attr:`keys`.
        """
        if key not in self.keys:
            raise KeyError(f"{key!r} is not fixed by the points (they fix {self.keys[0]} and {self.keys[1]})")
        return self.values[self.keys.index(key)]

    def subset(self, index: NDArray[np.bool_] | NDArray[np.integer[Any]] | Sequence[int]) -> "Specification":
        """The points at ``index`` (an index array or a boolean mask)."""
        return Specification(self.user_keys, self.user_values[:, index], self.keys, self.values[:, index])

    def describe(self, k: int) -> str:
        """Point ``k`` for a message: ``radius = 15 m, speed = 10 m/s``."""
        units = dict(SPEC_QUANTITIES)
        parts = []
        for key, value in self.point(k).items():
            unit = units.get(ALIASES.get(key, key), "m/s" if "speed" in key else "rad")
            parts.append(f"{key} = {value:g}" + (f" {unit}" if unit not in ("-", "rad or -") else ""))
        return ", ".join(parts)


def check_count(points: int, max_points: int | None = None) -> None:
    """Refuse more than ``max_points`` points (default :data:`MAX_POINTS`) in one batch, saying
    how much memory they would take and how to raise the limit. Callers that build a grid check
    its size with this before building it."""
    limit = MAX_POINTS if max_points is None else count(max_points, "max_points", none=False)
    if points > limit:
        default = " (the default maximum, MAX_POINTS)" if limit == MAX_POINTS else ""
        raise SpecificationError(
            f"{points:,} points is more than {limit:,} in one batch{default}: their results would take at least "
            f"{points * BATCH_BYTES / 1e9:.1f} GB of memory at once; split the work into a sweep (handling "
            "sweep: chunks written to disk as they finish), or raise the limit with max_points=N (Trimmer, "
            "BatchTrimmer, batch_trim) if the memory is there")


def check_guess(guess: Any, points: int, unknowns: int = 5) -> FloatArray:
    """First guesses (u, v, r, input_1, input_2) given by a caller as a (5, ``points``) array:
    five numbers (for every point), or a (5, N) array; anything else is refused naming what was
    given (it was a raw ``ValueError`` of NumPy's reshape). NaN is kept: a warm start from a
    failed trim is no guess, and the passes after the first decide the point."""
    what = "guess must be five numbers (u, v, r, input_1, input_2), or a (5, N) array of them for N points"
    if isinstance(guess, (str, bytes)):
        raise SpecificationError(f"{what}, got {guess!r:.60}")
    array = np.asarray(guess) if isinstance(guess, np.ndarray) else None
    if array is None:
        try:
            rows = [real_array(row, f"guess[{k}]") for k, row in enumerate(guess)]
        except TypeError:
            raise SpecificationError(f"{what}, got {type(guess).__name__} {guess!r:.60}") from None
        if len({row.size for row in rows}) > 1:
            raise SpecificationError(f"{what}; its rows have different lengths")
        array = np.array([row for row in rows]) if rows else np.empty((0,))
    else:
        if array.dtype.kind not in "fiu":
            raise SpecificationError(f"{what}, got an array of {array.dtype}")
        array = array.astype(float)
    if array.ndim == 2 and array.shape[1] == 1:
        array = array[:, 0]
    if array.shape == (unknowns,):
        array = array.reshape(unknowns, 1)
    if array.ndim != 2 or array.shape[0] != unknowns or array.shape[1] not in (1, points):
        raise SpecificationError(f"{what}, got shape {array.shape} for {points} point(s)")
    return np.array(np.broadcast_to(array, (unknowns, points)))  # NaN: no guess there (a failed warm start)


def _canonical_column(key: str, name: str, column: np.ndarray) -> np.ndarray:
    """One column checked and in canonical units (a radius as a curvature)."""
    if np.isfinite(column).all():  # the usual case at once: finite, and for a speed positive
        if name != "curvature" or key == "curvature":
            if name != "speed" or (column > 0.0).all():
                return column
        elif (column != 0.0).all():
            with np.errstate(over="ignore"):  # a radius so small that 1/R overflows: refused below
                curvature = 1.0 / column
            if np.isfinite(curvature).all():
                return curvature
    nan = np.isnan(column)
    if nan.any():
        raise SpecificationError(f"{key} is NaN (point {int(np.flatnonzero(nan)[0]) + 1}); give a number")
    if name == "curvature" and key != "curvature":
        zero = column == 0.0
        if zero.any():
            raise SpecificationError(
                "radius 0 is a point turn: it has no speed to fix; trim it with the two track "
                "(or wheel) speeds instead: --track-speed-left -7 --track-speed-right 7 on the command line, "
                "track_speed_left=-7, track_speed_right=7 in Python")
        with np.errstate(divide="ignore", over="ignore"):
            curvature = np.where(np.isinf(column), 0.0, 1.0 / column)
        overflow = ~np.isfinite(curvature) & np.isfinite(column)  # a radius so small that 1/R overflows
        if overflow.any():
            raise SpecificationError(f"{key} {column[np.flatnonzero(overflow)[0]]:g} is too small: its curvature 1/R is "
                                     "not a finite number; a turn on the spot is trimmed with the two track (or wheel) "
                                     "speeds")
        column = curvature
    infinite = ~np.isfinite(column)
    if infinite.any():
        raise SpecificationError(f"{key} must be finite, got {column[np.flatnonzero(infinite)[0]]:g}")
    if name == "speed":
        bad = column <= 0.0
        if bad.any():
            raise SpecificationError(f"speed must be > 0 m/s, got {column[np.flatnonzero(bad)[0]]:g}; a turn on "
                                     "the spot is trimmed with the two track speeds")
    return column


def implied_direction(vehicle: Vehicle, spec: Specification) -> tuple[np.ndarray, np.ndarray]:
    """The direction of travel each point asks for, and whether a speed input asks for it.

    Returns
    -------
    direction : numpy.ndarray
        (N,) +1 forward, −1 backwards, 0 none (a turn on the spot, or no speed at all).
    by_input : numpy.ndarray of bool
        (N,) the direction comes from a speed input (the mean speed input or the side speeds),
        rather than from the turning quantities.

    Notes
    -----
    In a steady state a_y = u r and the curvature is κ = r/V (V ≥ 0), so a lateral acceleration
    and a yaw rate of opposite signs, or a curvature and a lateral acceleration or yaw rate of
    opposite signs, can only be held driving backwards (u < 0). A speed (V > 0) fixes nothing
    about the direction and counts as forward.
    """
    n = len(spec)
    direction = np.ones(n)
    by_input = np.zeros(n, dtype=bool)
    keys = set(spec.keys)
    names = vehicle.input_names
    if "mean_speed_input" in keys:
        direction, by_input = np.sign(spec.fixed("mean_speed_input")), np.ones(n, dtype=bool)
    elif set(names) <= keys:
        direction = np.sign(vehicle.steering_kind.mean_speed_input(spec.fixed(names[0]), spec.fixed(names[1])))
        by_input = np.ones(n, dtype=bool)
    elif keys & set(names):
        side = next(k for k in spec.keys if k in names)
        value = spec.fixed(side)
        if "steering_input" in keys:  # V_L = V(1 - sigma/2), V_R = V(1 + sigma/2)
            sigma = spec.fixed("steering_input")
            value = value / ((1 - 0.5 * sigma) if side == names[0] else (1 + 0.5 * sigma))
        direction, by_input = np.sign(value), np.ones(n, dtype=bool)
    elif keys == {"yaw_rate", "lateral_acceleration"}:
        direction = np.sign(spec.fixed("yaw_rate") * spec.fixed("lateral_acceleration"))
    elif keys == {"curvature", "lateral_acceleration"}:
        direction = np.sign(spec.fixed("curvature") * spec.fixed("lateral_acceleration"))
    elif keys == {"curvature", "yaw_rate"}:
        direction = np.sign(spec.fixed("curvature") * spec.fixed("yaw_rate"))
    return direction, by_input


def straight_origin(vehicle: Vehicle, keys: tuple[str, str], values: np.ndarray) -> np.ndarray | None:
    """The same specification with the turn taken out (where continuation starts), or None if
    both quantities are turning ones (straight driving would not fix a speed).

    Both side speeds of a skid steerer go to their mean; turning quantities to 0.
    """
    if all(key in TURNING for key in keys):
        return None
    origin = np.array(values, dtype=float)
    for row, key in enumerate(keys):
        if key in TURNING:
            origin[row] = 0.0
    names = vehicle.input_names
    if set(names) <= set(keys):
        mean = vehicle.steering_kind.mean_speed_input(values[keys.index(names[0])], values[keys.index(names[1])])
        origin[keys.index(names[0])] = origin[keys.index(names[1])] = mean
    return origin
