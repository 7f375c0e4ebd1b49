"""Courses for closed-loop maneuvers: the lanes a vehicle must stay in and the path its driver follows.

A :class:`Course` holds *lanes* (stretches [x_start, x_end] of the course whose boundaries the
vehicle's footprint must stay between; the standards mark them with cones on the boundaries) and
a reference :class:`Path` — the centre line through the lanes, sampled by arc length s with its
heading and curvature — that a driver follows.

* :func:`iso3888_1` — the double lane change of ISO 3888-1:2018 (*Passenger cars — Test track for
  a severe lane-change manoeuvre — Part 1: Double lane-change*, Table 1): sections of 15, 30, 25,
  25, 15 and 15 m; lane widths 1.1 b + 0.25, 1.2 b + 0.25 and 1.3 b + 0.25 m (b the vehicle's
  width); the middle lane offset by 3.5 m;
* :func:`iso3888_2` — the obstacle avoidance of ISO 3888-2:2011 (*Part 2: Obstacle avoidance*,
  Table 1): sections of 12, 13.5, 11, 12.5 and 12 m (61 m); widths 1.1 b + 0.25, b + 1 and
  1.3 b + 0.25 (at least 3) m; the middle lane 1 m beyond the first;
* :func:`circle` — a straight lead-in into a circle of a radius (a closed-loop constant-radius entry);
* :func:`read_path` — a path from a CSV file (columns X, Y and optionally speed).

*Decision* (the standards' figures show the offsets; their text does not say from which edge):
the offsets are taken between the right-hand (lower) edges of the first and the middle lane for
ISO 3888-1, and from the first lane's left edge to the middle lane's right edge for ISO 3888-2;
the exit lanes share the first lane's right edge. Both courses turn left first; ``mirror=True``
turns right. A lead-in of 30 m and a run-out of 40 m are added so that the driver starts settled
and the run ends after the last lane.
"""

from __future__ import annotations

import csv
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path as FilePath

import numpy as np
from numpy.typing import ArrayLike

from ..typing import FloatArray

from ..errors import PathError, SpecificationError
from ..units import to_shown

#: straight lead-in before a course's first lane and run-out after its last, m
LEAD_IN, RUN_OUT = 30.0, 40.0
#: arc-length spacing of a sampled path, m
SPACING = 0.25
#: the shortest path driven (a few samples: its splines need them; a driver needs somewhere to go), m
MIN_LENGTH = 1.0
#: the smallest radius of :func:`circle`, m
MIN_RADIUS = 1.0
#: the most samples a path holds (250 km at :data:`SPACING`); a run builds only what it can reach
MAX_SAMPLES = 1_000_000


@dataclass(frozen=True)
class Lane:
    """A stretch of a course: x from ``start`` to ``end`` (m), the footprint between ``right`` and
    ``left`` (y, m; + left)."""

    name: str
    start: float
    end: float
    right: float
    left: float

    def mirrored(self) -> "Lane":
        return Lane(self.name, self.start, self.end, -self.left, -self.right)


@dataclass(frozen=True, eq=False)
class Path:
    """A reference path sampled by arc length: ``s``, ``x``, ``y`` (m), ``heading`` (rad, unwrapped),
    ``curvature`` (1/m), and a ``speed`` (m/s) when the path prescribes one (else None)."""

    s: np.ndarray
    x: np.ndarray
    y: np.ndarray
    heading: np.ndarray
    curvature: np.ndarray
    speed: np.ndarray | None = None

    @property
    def length(self) -> float:
        return float(self.s[-1])

    @classmethod
    def through(cls, x: ArrayLike, y: ArrayLike, speed: ArrayLike | None = None) -> "Path":
        """The path through points (x, y), resampled every :data:`SPACING` m of arc length."""
        x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
        step = np.hypot(np.diff(x), np.diff(y))
        if np.any(step <= 0):
            raise SpecificationError("a path's consecutive points must differ (no repeated points)")
        s = np.concatenate([[0.0], np.cumsum(step)])
        if not s[-1] >= MIN_LENGTH:
            raise SpecificationError(f"the path is {s[-1]:.3g} m long; a path to drive must be at least "
                                     f"{MIN_LENGTH:g} m long")
        if s[-1] / SPACING > MAX_SAMPLES:
            raise SpecificationError(f"the path is {s[-1] / 1e3:.4g} km long; at most {MAX_SAMPLES * SPACING / 1e3:g} km "
                                     f"(sampled every {SPACING:g} m) are driven: shorten it")
        turn = np.abs(np.diff(np.unwrap(np.arctan2(np.diff(y), np.diff(x)))))
        if turn.size and turn.max() > 0.5 * math.pi:
            k = int(np.argmax(turn)) + 1
            raise SpecificationError(f"the path turns back on itself at point {k + 1} (X = {x[k]:g}, Y = {y[k]:g} m: "
                                     f"its direction changes by {to_shown('heading', turn.max()):.0f} degrees there); a "
                                     "driver follows a path forwards: split it or round the corner")
        grid = np.linspace(0.0, s[-1], max(int(round(s[-1] / SPACING)) + 1, 3))
        xs, ys = np.interp(grid, s, x), np.interp(grid, s, y)
        # second-order differences at the ends too: a path's end heading and curvature are what the
        # driver's preview continues with beyond it
        heading = np.unwrap(np.arctan2(np.gradient(ys, grid, edge_order=2), np.gradient(xs, grid, edge_order=2)))
        curvature = np.gradient(heading, grid, edge_order=2)
        v = None if speed is None else np.interp(grid, s, np.asarray(speed, dtype=float))
        return cls(grid, xs, ys, heading, curvature, v)

    def mirrored(self) -> "Path":
        return Path(self.s, self.x, -self.y, -self.heading, -self.curvature, self.speed)


@dataclass(frozen=True, eq=False)
class Course:
    """Lanes and the path through them (see the module docstring)."""

    name: str
    path: Path
    lanes: tuple = field(default_factory=tuple)
    vehicle_width: float | None = None

    def mirrored(self) -> "Course":
        return Course(f"{self.name} (mirrored)", self.path.mirrored(), tuple(l.mirrored() for l in self.lanes),
                      self.vehicle_width)


def _blend(x: FloatArray, x0: float, x1: float, y0: float, y1: float) -> FloatArray:
    """y from y0 to y1 between x0 and x1 with zero slope and curvature at both ends (a quintic)."""
    t = np.clip((x - x0) / (x1 - x0), 0.0, 1.0)
    return y0 + (y1 - y0) * t ** 3 * (10 - 15 * t + 6 * t * t)


def _lane_change(name: str, sections: Sequence[float], widths: tuple[float, float, float], middle_right: float,
                 width: float, mirror: bool) -> Course:
    """Lanes 1, 3, 5(, 6) of a lane-change course and the centre line through them."""
    edges = np.concatenate([[0.0], np.cumsum(sections)])
    first, middle, last = widths
    lanes = [Lane("entry lane", edges[0], edges[1], 0.0, first),
             Lane("middle lane", edges[2], edges[3], middle_right, middle_right + middle),
             Lane("exit lane", edges[4], edges[-1], 0.0, last)]
    centres = [first / 2, middle_right + middle / 2, last / 2]
    x = np.arange(edges[0] - LEAD_IN, edges[-1] + RUN_OUT + SPACING / 2, SPACING)
    y = np.full_like(x, centres[0])
    y = np.where(x > edges[1], _blend(x, edges[1], edges[2], centres[0], centres[1]), y)
    y = np.where(x > edges[3], _blend(x, edges[3], edges[4], centres[1], centres[2]), y)
    course = Course(name, Path.through(x, y), tuple(lanes), width)
    return course.mirrored() if mirror else course


def _width(width: float | str) -> float:
    width = float(width)
    if not (math.isfinite(width) and width > 0):
        raise SpecificationError(f"the vehicle width must be > 0 m, got {width!r}")
    return width


def iso3888_1(width: float, mirror: bool = False) -> Course:
    """The ISO 3888-1 double lane change for a vehicle ``width`` m wide (see the module docstring)."""
    b = _width(width)
    return _lane_change("ISO 3888-1 double lane change", [15.0, 30.0, 25.0, 25.0, 15.0, 15.0],
                        (1.1 * b + 0.25, 1.2 * b + 0.25, 1.3 * b + 0.25), 3.5, b, mirror)


def iso3888_2(width: float, mirror: bool = False) -> Course:
    """The ISO 3888-2 obstacle avoidance for a vehicle ``width`` m wide (see the module docstring)."""
    b = _width(width)
    first = 1.1 * b + 0.25
    return _lane_change("ISO 3888-2 obstacle avoidance", [12.0, 13.5, 11.0, 12.5, 12.0],
                        (first, b + 1.0, max(1.3 * b + 0.25, 3.0)), first + 1.0, b, mirror)


def circle(radius: float, lead_in: float = LEAD_IN, turns: float = 1.0, length: float | None = None) -> Course:
    """A straight lead-in along +x into a circle of signed ``radius`` (+ left), ``turns`` times round;
    with ``length`` (m), only the first ``length`` m of it (what a run of a given duration can
    reach: :func:`handling.simulate.closed_loop.reach_of`)."""
    radius = float(radius)
    if not (math.isfinite(radius) and radius != 0):
        raise SpecificationError(f"the circle's radius must be finite and non-zero, got {radius!r}")
    if abs(radius) < MIN_RADIUS:
        raise SpecificationError(f"a circle of radius {radius:g} m is too tight to drive along a path sampled every "
                                 f"{SPACING:g} m: give at least {MIN_RADIUS:g} m (a turn on the spot is the point-turn "
                                 "maneuver)")
    arc = 2 * math.pi * turns * abs(radius)
    if length is not None:
        arc = min(arc, max(float(length) - lead_in, 2 * SPACING))
    if arc / SPACING > MAX_SAMPLES:
        raise SpecificationError(f"a circle of {radius:g} m is {arc / 1e3:.4g} km round; at most "
                                 f"{MAX_SAMPLES * SPACING / 1e3:g} km are driven: give a --duration (the circle is "
                                 "then built as far as the run can reach)")
    straight = np.arange(-lead_in, 0.0, SPACING)
    angle = np.arange(0.0, arc + 1e-9, SPACING) / abs(radius)  # by arc length: no subnormal steps of angle
    x = np.concatenate([straight, abs(radius) * np.sin(angle)])
    y = np.concatenate([np.zeros_like(straight), radius * (2 * np.sin(0.5 * angle) ** 2)])
    return Course(f"circle of {radius:g} m", Path.through(x, y))


def straight(length: float = 100.0) -> Course:
    """A straight path along +x (a check: the driver keeps it)."""
    x = np.arange(-LEAD_IN, float(length) + SPACING / 2, SPACING)
    return Course(f"straight {length:g} m", Path.through(x, np.zeros_like(x)))


def read_path(path: str | os.PathLike[str]) -> Course:
    """A path from a CSV file with columns ``X`` and ``Y`` (m) and optionally ``speed`` (m/s)."""
    file = FilePath(path)
    try:
        with open(file, newline="", encoding="utf-8-sig") as handle:
            rows = list(csv.DictReader(handle))
    except OSError as error:
        raise PathError(f"path file {str(file)!r} cannot be read: {error.strerror or error}") from None
    except UnicodeDecodeError:
        raise SpecificationError(f"path file {str(file)!r} is not UTF-8 text") from None
    if not rows or not {"X", "Y"} <= set(rows[0]):
        raise SpecificationError(f"path file {str(file)!r} needs columns X and Y (m), and optionally speed (m/s)")
    try:
        columns = {key: np.array([float(row[key]) for row in rows]) for key in ("X", "Y", "speed") if key in rows[0]}
    except (TypeError, ValueError):
        raise SpecificationError(f"path file {str(file)!r}: every X, Y (and speed) must be a number") from None
    if len(rows) < 2 or not all(np.all(np.isfinite(v)) for v in columns.values()):
        raise SpecificationError(f"path file {str(file)!r}: at least two rows of finite numbers")
    if "speed" in columns and np.any(columns["speed"] <= 0):
        raise SpecificationError(f"path file {str(file)!r}: every speed must be > 0 m/s")
    return Course(f"path {file.name}", Path.through(columns["X"], columns["Y"], columns.get("speed")))
