"""Response figures of a simulation, laid out like the thesis's (Figs 24, 35–44).

:func:`plot_response` draws one PNG with the inputs, the velocities, the yaw rate, the radius
of curvature, the path (equal axes), the slips, the forces and the normal loads against time,
every axis labelled with its unit. It uses Matplotlib's object interface with the Agg canvas
directly, so it never touches pyplot's global state or needs a display.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import SpecificationError
from ..simulate import SimulationResult
from ..typing import FloatArray
from ..vehicle import steering_kind
from ..units import label, to_shown
from .figures import save_figure

if TYPE_CHECKING:
    from matplotlib.axes import Axes

#: Radii beyond this (m) are drawn as gaps: straight driving has R = ±inf.
RADIUS_LIMIT = 1.0e4


def _contact_style(name: str) -> dict[str, Any]:
    """Colour by axle, solid for the left side, dashed for the right."""
    axle = int(name[:-1])
    colours = ["tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown", "tab:pink",
               "tab:grey", "tab:olive", "tab:cyan"]
    return {"color": colours[(axle - 1) % len(colours)], "linestyle": "-" if name.endswith("L") else "--",
            "linewidth": 1.0}


def _floor_range(ax: Axes, values: FloatArray, floor: float) -> None:
    """Keep at least ±floor around the data so that rounding noise (1e-20 in a point turn) is
    drawn as the zero it is, not blown up to fill the panel."""
    data = np.asarray(values, dtype=float)
    data = data[np.isfinite(data)]
    if data.size == 0:
        return
    low, high = float(data.min()), float(data.max())
    if high - low < 2 * floor:
        middle = 0.0 if max(abs(low), abs(high)) < floor else 0.5 * (low + high)
        ax.set_ylim(middle - floor, middle + floor)


def _per_contact(ax: Axes, result: SimulationResult, prefix: str) -> None:
    """One line per contact of the output ``prefix`` (in the unit shown, :mod:`handling.units`)."""
    for name in result.contact_names:
        key = f"{prefix}_{name}"
        if key in result.outputs:
            ax.plot(result.t, to_shown(key, result.outputs[key]), label=name,
                    **_contact_style(name))


def _panel_inputs(ax: Axes, result: SimulationResult) -> None:
    """The panel: Inputs."""
    t = result.t
    names = list(result.inputs)
    kind = steering_kind(result.steering)
    if kind.steers_wheels:  # a steer angle and one wheel speed
        ax.plot(t, kind.to_display(result.inputs[names[0]]), color="tab:blue", label=f"{kind.quantity} {kind.symbol}")
        ax.set_ylabel(kind.label, color="tab:blue")
        twin = ax.twinx()
        twin.plot(t, result.inputs[names[1]], color="tab:red", label="wheel speed")
        twin.set_ylabel("wheel peripheral speed [m/s]", color="tab:red")
    else:
        ax.plot(t, result.inputs[names[0]], label="left", color="tab:blue")
        ax.plot(t, result.inputs[names[1]], label="right", color="tab:red", linestyle="--")
        ax.set_ylabel(f"{names[0].rsplit('_', 1)[0].replace('_', ' ')} [m/s]")
        ax.legend(fontsize=8)
    ax.set_title("inputs")


def _panel_velocities(ax: Axes, result: SimulationResult) -> None:
    """The panel: Velocities."""
    t = result.t
    ax.plot(t, result.states["u"], label="u (longitudinal)")
    ax.plot(t, result.states["v"], label="v (lateral)")
    ax.plot(t, result.outputs["speed"], label="V", linestyle=":", color="k")
    _floor_range(ax, np.concatenate([result.states["u"], result.states["v"], result.outputs["speed"]]), 1e-3)
    ax.set_ylabel("velocity [m/s]")
    ax.set_title("body velocities")
    ax.legend(fontsize=8)


def _panel_yaw_rate(ax: Axes, result: SimulationResult) -> None:
    """The panel: Yaw rate."""
    t = result.t
    shown = to_shown("yaw_rate", np.asarray(result.states["r"]))  # deg/s, as every table shows it
    ax.plot(t, shown, color="tab:purple")
    _floor_range(ax, shown, to_shown("yaw_rate", 1e-4))
    ax.set_ylabel(label("yaw_rate", "yaw rate r"))
    ax.set_title("yaw rate")


def _panel_radius(ax: Axes, result: SimulationResult) -> None:
    """The panel: Radius."""
    t = result.t
    radius = np.array(result.outputs["radius"], dtype=float)
    radius[~np.isfinite(radius) | (np.abs(radius) > RADIUS_LIMIT)] = np.nan
    ax.plot(t, radius, color="tab:green")
    finite = radius[np.isfinite(radius)]
    if finite.size:
        # R → ±∞ as a turn starts from straight driving: scale to the bulk of the response
        low, high = np.percentile(finite, [2.0, 98.0])
        low, high = 1.2 * min(low, 0.0), 1.2 * max(high, 0.0)
        if high - low < 2.0:
            low, high = low - 1.0, high + 1.0
        ax.set_ylim(low, high)
    ax.set_ylabel("radius of curvature R = V/r [m]")
    ax.set_title(f"radius of curvature (|R| > {RADIUS_LIMIT / 1000:g} km not drawn)")


def _panel_path(ax: Axes, result: SimulationResult) -> None:
    """The panel: Path."""
    ax.plot(result.states["X"], result.states["Y"], color="k", linewidth=1.2)
    ax.plot(result.states["X"][:1], result.states["Y"][:1], "o", color="tab:green", label="start")
    ax.plot(result.states["X"][-1:], result.states["Y"][-1:], "s", color="tab:red", label="end")
    X, Y = result.states["X"], result.states["Y"]
    half = 0.55 * max(np.ptp(X), np.ptp(Y), 2.0)
    centre_x, centre_y = 0.5 * (X.min() + X.max()), 0.5 * (Y.min() + Y.max())
    ax.set_xlim(centre_x - half, centre_x + half)
    ax.set_ylim(centre_y - half, centre_y + half)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("X [m]")
    ax.set_ylabel("Y [m]")
    ax.set_title("path (equal axes)")
    ax.legend(fontsize=8)


def _panel_sideslip_and_lateral_acceleration(ax: Axes, result: SimulationResult) -> None:
    """The panel: Sideslip and lateral acceleration."""
    t = result.t
    # the sideslip atan2(v, u) is undefined at a standstill (and in a point turn): not drawn there
    sideslip = np.where(result.outputs["speed"] > 0.01, to_shown("sideslip", result.outputs["sideslip"]), np.nan)
    ax.plot(t, sideslip, color="tab:blue")
    _floor_range(ax, sideslip, 0.1)
    ax.set_ylabel(label("sideslip", "sideslip β"), color="tab:blue")
    twin = ax.twinx()
    twin.plot(t, result.outputs["lateral_acceleration"], color="tab:red", linestyle="--")
    _floor_range(twin, result.outputs["lateral_acceleration"], 1e-3)
    twin.set_ylabel("lateral acceleration a_y (body) [m/s²]", color="tab:red")
    ax.set_title("sideslip (V > 0.01 m/s) and lateral acceleration")


def plot_response(result: SimulationResult, path: str | os.PathLike[str], title: str | None = None,
                  dpi: int = 110) -> Path:
    """Write the response figure of a simulation as a PNG.

    Parameters
    ----------
    result : SimulationResult
        A (possibly partial) simulation result.
    path : str or path-like
        The PNG file to write.
    title : str, optional
        Figure title; default: vehicle and maneuver (and the stop message of a failed run).
    dpi : int
        Resolution.

    Returns
    -------
    pathlib.Path
        The file written.

    Raises
    ------
    SpecificationError
        If the result has no samples or the file cannot be written.

    Notes
    -----
    Twelve panels (thesis Figs 24, 35–44): inputs; u, v and V = √(u² + v²); yaw rate r;
    radius of curvature R = V/r (3.45; |R| > 10 km not drawn); path Y(X) with equal axes;
    sideslip β = atan2(v, u) and lateral acceleration a_y; longitudinal slips s_x and lateral
    slips s_y of every contact; sprocket (or wheel) torques; longitudinal F_x, lateral F_y and
    normal F_z forces of every contact (wheel frame, kN). Contacts: one colour per axle
    (numbered from the front), solid left, dashed right.
    """
    if len(result.t) == 0:
        raise SpecificationError("nothing to plot: the simulation has no samples")
    t = result.t
    figure = Figure(figsize=(15, 14), layout="constrained")
    FigureCanvasAgg(figure)
    axes = figure.subplots(4, 3)
    for ax in axes.ravel():
        ax.grid(True, linewidth=0.4, alpha=0.6)
    for ax in axes.ravel():
        ax.set_xlabel("time t [s]")

    _panel_inputs(axes[0, 0], result)
    _panel_velocities(axes[0, 1], result)
    _panel_yaw_rate(axes[0, 2], result)
    _panel_radius(axes[1, 0], result)
    _panel_path(axes[1, 1], result)
    _panel_sideslip_and_lateral_acceleration(axes[1, 2], result)

    # slips
    ax = axes[2, 0]
    _per_contact(ax, result, "sx")
    ax.set_ylabel("longitudinal slip s_x [-]")
    ax.set_title("longitudinal slips")
    ax = axes[2, 1]
    _per_contact(ax, result, "sy")
    ax.set_ylabel("lateral slip s_y [-]")
    ax.set_title("lateral slips")

    # torques
    ax = axes[2, 2]
    ax.plot(t, to_shown("torque_left", result.outputs["torque_left"]), label="left", color="tab:blue")
    ax.plot(t, to_shown("torque_right", result.outputs["torque_right"]), label="right", color="tab:red", linestyle="--")
    ax.set_ylabel(label("torque", "sprocket / wheel torque"))
    ax.set_title("drive torques per side")
    ax.legend(fontsize=8)

    # forces
    for ax, prefix, text, heading in ((axes[3, 0], "Fx", "longitudinal force F_x", "longitudinal forces"),
                                      (axes[3, 1], "Fy", "lateral force F_y", "lateral forces"),
                                      (axes[3, 2], "Fz", "normal force F_z", "normal loads")):
        _per_contact(ax, result, prefix)
        ax.set_ylabel(label(prefix, text))
        ax.set_title(heading)
    axes[3, 2].legend(fontsize=7, ncol=2, title="axle, side", title_fontsize=7)

    if len(t) > 1:
        for ax in axes.ravel():
            if ax is not axes[1, 1]:
                ax.set_xlim(t[0], t[-1])

    heading = title or f"{result.vehicle}: {result.maneuver}"
    if not result.success:
        heading += f"\n{_shorten(result.message, 160)}"
    figure.suptitle(heading, fontsize=12)
    return save_figure(figure, path, dpi)


def _shorten(text: str, width: int) -> str:
    return text if len(text) <= width else text[: width - 1] + "…"


__all__ = ["plot_response", "RADIUS_LIMIT"]
