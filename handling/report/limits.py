"""The envelope figure: the limits of several vehicles side by side."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..limits import LimitsResult
from .figures import save_figure
from .palette import vehicle_colour, vehicle_style

#: marker of a limit point by what ends the branch
MARKERS = {"friction": "o", "fold": "s", "lift_off": "^", "steer_limit": "D", "wheel_spin": "v", "too_deep": "x",
           "wrong_direction": "P", "none": ".", "engine_power": "*", "sprocket_speed": ">", "steering_drive": "<",
           "rollover": "X", "steer_lock": "d", "max_sideslip": "h", "max_yaw_rate": "H"}


def envelope_figure(results: Sequence[LimitsResult], path: str | os.PathLike[str], title: str | None = None) -> Path:
    """Per speed (or radius) the tightest radius (or highest speed) and the highest lateral
    acceleration, one line per vehicle (:class:`~handling.limits.LimitsResult`), the marker saying
    what limits each point; saved atomically."""
    figure = Figure(figsize=(12, 4.4))
    FigureCanvasAgg(figure)
    left, right = figure.subplots(1, 2)
    seen = set()
    for index, result in enumerate(results):
        colour, style = vehicle_colour(result.vehicle, index), vehicle_style(result.vehicle)
        points = [p for p in result.points if p.success]
        if not points:
            continue
        speed = np.array([p.speed for p in points])
        radius = np.array([abs(p.radius) for p in points])
        accel = np.array([abs(p.centripetal_acceleration) for p in points])
        x, y = (speed, radius) if result.mode == "speed" else (radius, speed)
        left.plot(x, y, color=colour, linestyle=style, label=f"{result.vehicle} ({result.ground})")
        right.plot(x, accel, color=colour, linestyle=style)
        for p, xi, yi, ai in zip(points, x, y, accel):
            marker = MARKERS.get(p.limited_by, ".")
            seen.add(p.limited_by)
            left.plot([xi], [yi], marker=marker, color=colour, linestyle="none", markersize=4)
            right.plot([xi], [ai], marker=marker, color=colour, linestyle="none", markersize=4)
    mode = results[0].mode if results else "speed"
    if mode == "speed":
        left.set_xlabel("speed V [m/s]")
        left.set_ylabel("tightest steady radius [m]")
        left.set_yscale("log")
        right.set_xlabel("speed V [m/s]")
    else:
        left.set_xlabel("radius R [m]")
        left.set_ylabel("highest steady speed [m/s]")
        left.set_xscale("log")
        right.set_xlabel("radius R [m]")
        right.set_xscale("log")
    right.set_ylabel("highest centripetal acceleration V²/R [m/s²]")
    for ax in (left, right):
        ax.grid(True, alpha=0.3, which="both")
    left.legend(fontsize=8)
    handles = [Line2D([], [], marker=MARKERS.get(code, "."), color="black", linestyle="none", markersize=5,
                      label=code.replace("_", " ")) for code in MARKERS if code in seen]
    right.legend(handles=handles, fontsize=7, title="limited by", title_fontsize=7)
    figure.suptitle(title or "Limits of the steady states connected to straight driving")
    figure.tight_layout()
    return save_figure(figure, path)
