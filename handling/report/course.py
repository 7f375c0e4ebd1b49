"""The figure of a closed-loop run: the path driven, the course's lanes and the footprint."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..vehicle import steering_kind
from .figures import save_figure

#: a footprint is drawn every this many seconds
FOOTPRINT_EVERY = 0.5


def course_figure(result, course, vehicle, path, title: str | None = None):
    """Top: the course (lane boundaries, cones at their ends), the reference path, the path of the
    CG and the footprint every :data:`FOOTPRINT_EVERY` s (red where it leaves a lane). Bottom: the
    steering input and the lateral acceleration against the path coordinate. Saved atomically."""
    figure = Figure(figsize=(12, 6.5))
    FigureCanvasAgg(figure)
    top, bottom = figure.subplots(2, 1, gridspec_kw={"height_ratios": [2.2, 1]})
    ref = course.path
    top.plot(ref.x, ref.y, color="0.6", linewidth=0.8, linestyle="--", label="reference path")
    for lane in course.lanes:
        for y in (lane.right, lane.left):
            top.plot([lane.start, lane.end], [y, y], color="tab:orange", linewidth=1.5)
            top.plot([lane.start, lane.end], [y, y], "o", color="tab:orange", markersize=4)
    states = result.states
    top.plot(states["X"], states["Y"], color="tab:blue", linewidth=1.4, label=f"{result.vehicle} (CG)")
    hull = vehicle.hull
    if hull.overall_length is not None and hull.overall_width is not None and len(result.t):
        step = max(int(round(FOOTPRINT_EVERY / max(result.t[1] - result.t[0], 1e-9))), 1) if len(result.t) > 1 else 1
        outside = {v["lane"] for v in result.metrics.get("boundary_violations", [])}
        for k in range(0, len(result.t), step):
            c, s = np.cos(states["psi"][k]), np.sin(states["psi"][k])
            L, W = hull.overall_length / 2, hull.overall_width / 2
            corners = np.array([[L, W], [L, -W], [-L, -W], [-L, W], [L, W]])
            X = states["X"][k] + c * corners[:, 0] - s * corners[:, 1]
            Y = states["Y"][k] + s * corners[:, 0] + c * corners[:, 1]
            top.plot(X, Y, color="tab:red" if outside else "tab:blue", linewidth=0.6, alpha=0.5)
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("X [m]")
    top.set_ylabel("Y [m]")
    verdict = "passed" if result.metrics.get("passed") else "not passed"
    top.set_title(f"{result.maneuver}: {verdict}", fontsize=10)
    top.legend(fontsize=8, loc="upper left")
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
    bottom.legend(lines[0] + more[0], lines[1] + more[1], fontsize=8, loc="upper right")
    figure.suptitle(title or f"{result.vehicle}: closed-loop run")
    figure.tight_layout()
    return save_figure(figure, path)
