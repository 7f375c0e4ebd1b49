"""Figures of straight-line traction: drawbar pull and sinkage against slip."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Sequence

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..model.traction import TractionResult
from .figures import save_figure
from .palette import vehicle_colour, vehicle_style


def traction_figure(results: Sequence[TractionResult], path: str | os.PathLike[str], title: str | None = None) -> Path:
    """Drawbar pull (kN, the tractive effort faint beside it) and sinkage (mm) against slip, one
    line per result (:class:`~handling.model.traction.TractionResult`), saved atomically."""
    figure = Figure(figsize=(11, 4.2))
    FigureCanvasAgg(figure)
    pull, sink = figure.subplots(1, 2)
    for index, result in enumerate(results):
        colour, style = vehicle_colour(result.vehicle, index), vehicle_style(result.vehicle)
        label = f"{result.vehicle} on {result.ground}"
        pull.plot(result.slip, result.drawbar_pull / 1e3, color=colour, linestyle=style, label=label)
        pull.plot(result.slip, result.tractive_effort / 1e3, color=colour, linestyle=style, alpha=0.35, linewidth=1.0)
        sink.plot(result.slip, result.sinkage * 1e3, color=colour, linestyle=style, label=label)
    pull.axhline(0.0, color="black", linewidth=0.8)
    pull.set_xlabel("slip i = 1 - V/V_p [-]")
    pull.set_ylabel("drawbar pull [kN] (faint: tractive effort)")
    sink.set_xlabel("slip i = 1 - V/V_p [-]")
    sink.set_ylabel("deepest sinkage [mm]")
    for ax in (pull, sink):
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    figure.suptitle(title or "Straight-line traction under the static loads")
    figure.tight_layout()
    return save_figure(figure, path)
