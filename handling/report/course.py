"""The figure of a closed-loop run: the path driven, the course's lanes and the footprint."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..simulate import Course, SimulationResult
from ..typing import FloatArray
from ..vehicle import Hull, Vehicle, steering_kind
from .figures import save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: a footprint is drawn every this many seconds
FOOTPRINT_EVERY = 0.5


def _outside(course: Course, x: FloatArray, y: FloatArray, psi: FloatArray, hull: Hull) -> np.ndarray:
    """Per sample: whether any corner or edge point of the footprint is beyond a lane's edge
    (the same footprint as :func:`~handling.simulate.closed_loop.course_metrics` checks)."""
    from ..simulate.closed_loop import footprint

    assert hull.overall_length is not None and hull.overall_width is not None  # checked by course_metrics
    X, Y = footprint(x, y, psi, hull.overall_length, hull.overall_width)
    out = np.zeros(len(x), dtype=bool)
    for lane in course.lanes:
        inside = (X >= lane.start) & (X <= lane.end)
        out |= np.any(inside & ((Y > lane.left) | (Y < lane.right)), axis=1)
    return out


def _draw_course(top: Axes, result: SimulationResult, course: Course, vehicle: Vehicle) -> None:
    """The lanes (cones at their ends), the reference path, the CG's path, the footprint every
    :data:`FOOTPRINT_EVERY` s (red where it is beyond a lane's edge) and a cross where each lane
    was first left."""
    ref = course.path
    top.plot(ref.x, ref.y, color="0.6", linewidth=0.8, linestyle="--", label="reference path")
    for k, lane in enumerate(course.lanes):
        for y in (lane.right, lane.left):
            top.plot([lane.start, lane.end], [y, y], color="tab:orange", linewidth=1.5, marker="o", markersize=4,
                     label="lane edges (cones at the ends)" if k == 0 and y == lane.right else None)
    states = result.states
    top.plot(states["X"], states["Y"], color="tab:blue", linewidth=1.4, label=f"{result.vehicle} (CG)")
    hull = vehicle.hull
    if hull.overall_length is not None and hull.overall_width is not None and len(result.t):
        step = max(int(round(FOOTPRINT_EVERY / max(result.t[1] - result.t[0], 1e-9))), 1) if len(result.t) > 1 else 1
        picks = np.arange(0, len(result.t), step)
        x, y, psi = (np.asarray(states[name])[picks] for name in ("X", "Y", "psi"))
        outside = _outside(course, x, y, psi, hull) if course.lanes else np.zeros(len(picks), dtype=bool)
        L, W = hull.overall_length / 2, hull.overall_width / 2
        corners = np.array([[L, W], [L, -W], [-L, -W], [-L, W], [L, W]])
        labelled = set()
        for j in range(len(picks)):
            c, s = np.cos(psi[j]), np.sin(psi[j])
            label = ("footprint beyond a lane" if outside[j] else f"footprint every {FOOTPRINT_EVERY:g} s")
            top.plot(x[j] + c * corners[:, 0] - s * corners[:, 1], y[j] + s * corners[:, 0] + c * corners[:, 1],
                     color="tab:red" if outside[j] else "tab:blue", linewidth=0.8 if outside[j] else 0.5,
                     alpha=0.8 if outside[j] else 0.35, label=None if label in labelled else label)
            labelled.add(label)
    for n, violation in enumerate(result.metrics.get("boundary_violations", [])):
        k = min(int(np.searchsorted(result.t, violation["time"])), len(result.t) - 1)
        top.plot(states["X"][k], states["Y"][k], "X", color="tab:red", markersize=9,
                 label="where a lane was first left" if n == 0 else None)
        top.annotate(f"{violation['lane']} ({violation['side']}), {violation['depth']:.2f} m", (states["X"][k], states["Y"][k]),
                     xytext=(4, 6), textcoords="offset points", fontsize=7, color="tab:red")


def course_figure(result: SimulationResult, course: Course, vehicle: Vehicle, path: str | os.PathLike[str],
                  title: str | None = None) -> Path:
    """Top: the course (lane edges, cones at their ends), the reference path, the path of the CG
    and the footprint every :data:`FOOTPRINT_EVERY` s (red where it is beyond a lane's edge, a
    cross where each lane was first left), the lateral scale stretched to the lanes (and said so in
    the axis label); a course without lanes (a circle, a path) at equal scales. Bottom: the
    steering input and the lateral acceleration against the path coordinate. Saved atomically."""
    figure = Figure(figsize=(12, 6.5), layout="constrained")  # constrained: it lays out the twin axis too
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, gridspec_kw={"height_ratios": [2.2, 1]})
    _draw_course(top, result, course, vehicle)
    top.set_xlabel("X [m]")
    if course.lanes:
        edges = [y for lane in course.lanes for y in (lane.left, lane.right)] + list(result.states["Y"])
        low, high = min(edges), max(edges)
        top.set_ylim(low - 0.25 * (high - low) - 1.0, high + 0.45 * (high - low) + 1.0)  # room for the legend
    else:
        top.set_aspect("equal", adjustable="datalim")
    top.set_ylabel("Y [m]")
    verdict = "passed" if result.metrics.get("passed") else "not passed"
    top.set_title(f"{result.maneuver}: {verdict}", fontsize=10)
    top.legend(fontsize=7, loc="upper left", ncol=3)
    s_axis = result.outputs["path_progress"]
    kind = steering_kind(result.steering)
    factor, unit = kind.display_factor, f"{kind.symbol} [{kind.display_unit}]"
    bottom.plot(s_axis, result.outputs["steering_input"] * factor, color="tab:blue", label=f"steering input {unit}")
    bottom.plot(s_axis, result.outputs["steering_command"] * factor, color="tab:blue", alpha=0.35,
                label="commanded")
    other = bottom.twinx()
    other.plot(s_axis, result.outputs["lateral_acceleration"], color="tab:green", label="a_y (body) [m/s²]")
    bottom.set_xlabel("path coordinate s [m]")
    bottom.set_ylabel(unit)
    other.set_ylabel("a_y (body) [m/s²]")
    bottom.grid(True, alpha=0.3)
    lines = bottom.get_legend_handles_labels()
    more = other.get_legend_handles_labels()
    bottom.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="best")
    figure.suptitle(title or f"{result.vehicle}: closed-loop run")
    if course.lanes:  # how much the lateral scale is stretched, once the layout has sized the panel
        figure.draw_without_rendering()
        box = top.get_position()
        width, height = figure.get_size_inches()
        (x0, x1), (y0, y1) = top.get_xlim(), top.get_ylim()
        stretch = ((x1 - x0) / (box.width * width)) / ((y1 - y0) / (box.height * height))
        top.set_ylabel(f"Y [m] (×{stretch:.2g} the X scale)")
    return save_figure(figure, path)
