"""Bode figures of the handling's frequency response (:mod:`handling.stability.frequency`)."""

from __future__ import annotations

import math
import os
from typing import Callable, Mapping, Sequence

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..stability.frequency import FrequencyResponse, shown_gain
from .figures import save_figure
from .palette import vehicle_colour, vehicle_style


def bode_figure(results: Sequence[FrequencyResponse], path: str | os.PathLike[str]) -> Figure:
    """Gain (top) and phase (bottom) of each response against frequency, one column per response,
    every vehicle of ``results`` (FrequencyResponse) in its colour; a resonance marked. Saved atomically."""
    results = [r for r in results if r.success]
    names = [name for name in ("yaw_rate", "lateral_acceleration", "sideslip", "roll_angle")
             if any(name in r.responses for r in results)]
    figure = Figure(figsize=(3.6 * max(len(names), 1), 6.0))
    FigureCanvasAgg(figure)
    axes = figure.subplots(2, max(len(names), 1), squeeze=False, sharex=True)
    for column, name in enumerate(names):
        top, bottom = axes[0][column], axes[1][column]
        for index, result in enumerate(results):
            if name not in result.responses:
                continue
            response = result.responses[name]
            factor, _ = shown_gain(name, result.steering_unit)
            colour, style = vehicle_colour(result.vehicle, index), vehicle_style(result.vehicle)
            top.loglog(result.frequency_hz, factor * response.gain, color=colour, linestyle=style, label=result.vehicle)
            bottom.semilogx(result.frequency_hz, response.phase_deg, color=colour, linestyle=style)
            if math.isfinite(response.resonance_frequency):
                k = int(np.argmin(np.abs(result.frequency_hz - response.resonance_frequency)))
                top.plot(result.frequency_hz[k], factor * response.gain[k], "o", color=colour, markersize=4)
        units = {shown_gain(name, r.steering_unit)[1] for r in results if name in r.responses}
        top.set(title=name.replace("_", " "), ylabel=f"gain [{' or '.join(sorted(units))}]")
        bottom.set(xlabel="frequency [Hz]", ylabel="phase [deg]")
        for ax in (top, bottom):
            ax.grid(True, which="both", alpha=0.3)
    if names:
        axes[0][0].legend(fontsize=8)
    figure.tight_layout()
    save_figure(figure, path)
    return figure


#: The speeds of the report's frequency-response section, m/s (straight running)
REPORT_SPEEDS = (5.0, 10.0, 15.0)


def frequency_section(results: Mapping[tuple[str, float], FrequencyResponse], name: str,
                      md_table: Callable[..., str]) -> str:
    """The report's section on the frequency response (ISO 7401, straight running): the Bode figure
    ``name`` (at the middle speed) and, per vehicle and speed, the yaw rate's steady-state gain,
    −3 dB bandwidth and phase at 1 Hz, the lateral acceleration's peak ratio and resonance, and its
    lag behind the yaw rate at 1 Hz; ``results`` maps (vehicle, speed) to a FrequencyResponse."""
    rows = []
    for (vehicle, speed), result in results.items():
        if not result.success:
            rows.append([vehicle, f"{speed:g}", *(["—"] * 6), result.message])
            continue
        yaw, lateral = result.responses["yaw_rate"], result.responses["lateral_acceleration"]
        factor, unit = shown_gain("yaw_rate", result.steering_unit)

        def f(value: float, digits: int = 3) -> str:
            return f"{value:.{digits}g}" if math.isfinite(value) else "—"
        rows.append([vehicle, f"{speed:g}", f"{factor * yaw.steady_state_gain:.4g} {unit}", f(yaw.bandwidth),
                     f(yaw.phase_1hz_deg), f(lateral.resonance_frequency), f(lateral.peak_ratio),
                     f(result.yaw_to_lateral_lag), ""])
    return "\n".join([
        "", "## Frequency response (ISO 7401, straight running)", "",
        "From the exact linearisation at each speed's straight-running trim (`handling frequency-response`): "
        "gain and phase per unit steering input (per degree of steer angle, or per unit σ). Every part of the "
        "vehicles as given is in it: their drives' speeds, the roll and the contacts' relaxation where they "
        "have them.", "", f"![frequency response]({name})", "",
        md_table(["vehicle", "V [m/s]", "yaw-rate gain", "yaw bandwidth −3 dB [Hz]", "yaw phase at 1 Hz [deg]",
                  "a_y resonance [Hz]", "a_y peak ratio", "a_y lag behind r at 1 Hz [s]", "note"], rows), ""])
