"""The tractive effort–speed diagram and the gradeability of one vehicle (:mod:`handling.limits.performance`)."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..units import to_shown
from .figures import save_figure


def performance_figure(result, path):
    """Left: the adhesion and engine limits of the tractive effort, the motion resistance plus the
    drag, against speed (kN); right: the gradeability (degrees). Saved atomically."""
    figure = Figure(figsize=(12, 4.4))
    FigureCanvasAgg(figure)
    left, right = figure.subplots(1, 2)
    speed = result.speed
    kilo = lambda values: to_shown("tractive_effort", np.asarray(values, dtype=float))  # noqa: E731
    left.plot(speed, kilo(result.adhesion_effort), color="tab:blue", label="adhesion limit")
    if np.all(np.isfinite(result.engine_effort)):
        left.plot(speed, kilo(result.engine_effort), color="tab:red", label="engine limit")
    left.plot(speed, kilo(result.motion_resistance + result.aerodynamic_drag), color="black", linestyle="--",
              label="motion resistance + drag")
    left.set(xlabel="speed V [m/s]", ylabel="tractive effort [kN]", title=f"{result.vehicle} on {result.ground}")
    left.legend(fontsize=8)
    right.plot(speed, to_shown("grade", result.gradeability), color="tab:green", marker="o", markersize=3)
    right.set(xlabel="speed V [m/s]", ylabel="steepest grade with a steady state [deg]", title="gradeability")
    for ax in (left, right):
        ax.grid(True, alpha=0.3)
    figure.tight_layout()
    save_figure(figure, path)
    return figure
