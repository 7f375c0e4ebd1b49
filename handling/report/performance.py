"""The tractive effort–speed diagram and the gradeability of one vehicle (:mod:`handling.limits.performance`)."""

from __future__ import annotations

import os

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..limits.performance import PerformanceResult
from ..units import to_shown
from .figures import save_figure
from .palette import vehicle_colour


def performance_figure(results: PerformanceResult | list[PerformanceResult] | tuple[PerformanceResult, ...],
                       path: str | os.PathLike[str]) -> Figure:
    """Left: the adhesion and engine limits of the tractive effort, the motion resistance plus the
    drag, against speed (kN); right: the gradeability (degrees); one colour per vehicle
    (:mod:`handling.report.palette`). ``results``: one
    :class:`~handling.limits.performance.PerformanceResult` or several. Saved atomically."""
    results = list(results) if isinstance(results, (list, tuple)) else [results]
    figure = Figure(figsize=(12, 4.4))
    FigureCanvasAgg(figure)
    left, right = figure.subplots(1, 2)
    kilo = lambda values: to_shown("tractive_effort", np.asarray(values, dtype=float))  # noqa: E731
    several = len(results) > 1
    for index, result in enumerate(results):
        speed = result.speed
        colour = vehicle_colour(result.vehicle, index) if several else None
        name = f"{result.vehicle}: " if several else ""
        left.plot(speed, kilo(result.adhesion_effort), color=colour or "tab:blue", label=f"{name}adhesion limit")
        if np.all(np.isfinite(result.engine_effort)):
            left.plot(speed, kilo(result.engine_effort), color=colour or "tab:red", linestyle="-.",
                      label=f"{name}engine limit")
        left.plot(speed, kilo(result.motion_resistance + result.aerodynamic_drag), color=colour or "black",
                  linestyle="--", label=f"{name}motion resistance + drag")
        right.plot(speed, to_shown("grade", result.gradeability), color=colour or "tab:green", marker="o",
                   markersize=3, label=result.vehicle)
    grounds = sorted({result.ground for result in results})
    left.set(xlabel="speed V [m/s]", ylabel="tractive effort [kN]",
             title=(f"{results[0].vehicle} on " if not several else "on ") + ", ".join(grounds))
    left.legend(fontsize=7 if several else 8)
    right.set(xlabel="speed V [m/s]", ylabel="steepest grade with a steady state [deg]", title="gradeability")
    if several:
        right.legend(fontsize=8)
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    figure.tight_layout()
    save_figure(figure, path)
    return figure
