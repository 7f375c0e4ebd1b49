"""The bifurcation picture and the handling diagram of the steady states along the steering input."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Sequence

import numpy as np
from numpy.typing import NDArray
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from ..limits import SteadyStateDiagram
from ..typing import FloatArray
from ..vehicle import ACKERMANN, SKID, STEERING_KINDS, SteeringKind
from .figures import save_figure
from .palette import vehicle_colour

if TYPE_CHECKING:
    from matplotlib.axes import Axes


def _kind(diagram: SteadyStateDiagram) -> SteeringKind:
    """The steering kind of a diagram (it carries the kind's symbol)."""
    return next(kind for kind in STEERING_KINDS.values() if kind.symbol == diagram.symbol)


def _segments(ax: Axes, x: FloatArray, y: FloatArray, stable: NDArray[np.bool_], colour: str,
              label: str | None) -> None:
    """Stable parts solid, unstable parts dashed."""
    start = 0
    for k in range(1, len(x) + 1):
        if k == len(x) or stable[k] != stable[start]:
            ax.plot(x[start:k + 1], y[start:k + 1], color=colour, linestyle="-" if stable[start] else "--",
                    linewidth=1.6 if stable[start] else 1.1, label=label if start == 0 else None)
            start = k


def diagram_figure(diagrams: Sequence[SteadyStateDiagram], path: str | os.PathLike[str],
                   title: str | None = None) -> Path:
    """Left: lateral acceleration V²/R against the steering input at a fixed mean speed input
    (the bifurcation picture), stable solid, unstable dashed, turning points of the steering input
    (saddle-node bifurcations) as circles, changes of stability as crosses. Right: the handling
    diagram at the fixed speed, V²/R against L_eq/R − steering input, its tightest turn as a star.
    One row per steering kind (δ in degrees, σ), one line per
    :class:`~handling.limits.diagram.SteadyStateDiagram`; saved atomically."""
    kinds = [k for k in (ACKERMANN, SKID) if any(_kind(d) is k for d in diagrams)] or [SKID]
    figure = Figure(figsize=(12, 4.3 * len(kinds)))
    FigureCanvasAgg(figure)
    axes = np.atleast_2d(figure.subplots(len(kinds), 2))
    for row, kind in enumerate(kinds):
        left, right = axes[row]
        unit = f"{kind.symbol} [{kind.display_unit}]"
        for index, d in enumerate(diagrams):
            if _kind(d) is not kind:
                continue
            repeated = sum(other.vehicle == d.vehicle for other in diagrams) > 1
            colour = f"C{index % 10}" if repeated else vehicle_colour(d.vehicle, index)
            factor = kind.display_factor
            label = f"{d.vehicle}, {d.speed:g} m/s"
            along, at = d.along_input, d.at_speed
            _segments(left, along.steering_input * factor, along.lateral_acceleration, along.stable, colour, label)
            _segments(right, d.handling_abscissa * factor, at.lateral_acceleration, at.stable, colour, label)
            for fold in along.folds:
                left.plot(fold["steering_input"] * factor, fold["lateral_acceleration"], "o", color=colour,
                          markersize=7, markerfacecolor="none")
            for k in along.stability_changes:
                left.plot(along.steering_input[k] * factor, along.lateral_acceleration[k], "x", color=colour,
                          markersize=7)
            k = at.tightest
            right.plot(d.handling_abscissa[k] * factor, at.lateral_acceleration[k], "*", color=colour, markersize=10)
        left.set_xlabel(f"steering input {unit} (mean speed input held)")
        right.set_xlabel(f"L_eq/R − {unit} (speed held)")
        right.axvline(0.0, color="black", linewidth=0.8)
        for ax in (left, right):
            ax.set_ylabel("centripetal acceleration V²/R [m/s²]")
            ax.grid(True, alpha=0.3)
        left.legend(fontsize=7)
    handles = [Line2D([], [], color="black", linestyle="-", label="stable"),
               Line2D([], [], color="black", linestyle="--", label="unstable"),
               Line2D([], [], color="black", marker="o", markerfacecolor="none", linestyle="none",
                      label="input turns back (saddle-node)"),
               Line2D([], [], color="black", marker="x", linestyle="none", label="stability changes"),
               Line2D([], [], color="black", marker="*", linestyle="none", label="tightest turn")]
    axes[0][1].legend(handles=handles, fontsize=7, loc="best")
    axes[0][1].set_title("handling diagram: neutral on the axis, understeer left of it", fontsize=9)
    figure.suptitle(title or "Steady states connected to straight driving, along the steering input")
    figure.tight_layout()
    return save_figure(figure, path)


def diagram_section(diagrams: Sequence[SteadyStateDiagram], name: str, speed: float,
                    md_table: Callable[..., str]) -> str:
    """The report's appendix on the steady states along the steering input (the bifurcation picture
    and the handling diagram of ``diagrams``, from straight driving at ``speed``; the figure
    ``name``; ``md_table(headers, rows)`` writes the report's tables)."""
    rows = []
    for d in diagrams:
        along, at = d.along_input, d.at_speed
        kind = _kind(d)

        def shown(value: float, kind: SteeringKind = kind) -> str:
            return f"{kind.to_display(value):.3g}" + ("°" if kind.display_unit == "deg" else "")

        folds = "; ".join(f"{d.symbol} {shown(f['steering_input'])} at V²/R {f['lateral_acceleration']:.3g}"
                          for f in along.folds) or "none"
        k = at.tightest
        if all(along.stable):
            stability = "yes"
        elif along.stability_changes:
            stability = f"no: unstable from {d.symbol} {shown(along.steering_input[along.stability_changes[0] + 1])}"
        else:
            stability = "no"
        rows.append([d.vehicle, folds, stability,
                     f"{abs(1 / at.curvature[k]):.4g} m, V²/R {abs(at.lateral_acceleration[k]):.3g} m/s², "
                     f"{'stable' if at.stable[k] else 'unstable'}",
                     "the end of the range followed" if along.end == "bound" else along.end.replace("_", " ")])
    lines = ["", "## Appendix: steady states along the steering input", "",
             f"From straight driving at {speed:g} m/s, the branch of steady states followed by continuation "
             "(handling.limits.steady_state_diagram): left, along the steering input with the mean speed input held "
             "(the driver's inputs; a turning point of the input is a saddle-node bifurcation, det A = 0); right, "
             "the handling diagram at the speed held — V²/R against L_eq/R − steering input, L_eq the low-speed "
             "steering input per curvature (neutral on the axis, understeer to its left).", "",
             f"![steady states]({name})", "",
             md_table(["vehicle", "saddle-nodes along the input", "stable all along",
                        f"tightest turn at {speed:g} m/s", "input trace ends at"], rows), ""]
    return "\n".join(lines)
