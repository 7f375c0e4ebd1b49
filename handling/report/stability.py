"""The stability-factor report: one Markdown file with tables and PNG plots, vehicles side by side.

:func:`write_report` analyses each vehicle (:mod:`handling.stability`) — linear criteria at static
conditions and at the thesis's operating points, constant-radius sweeps at 15, 100 and 1000 m,
constant-steering-input gains (δ = 0.1 rad, σ = 0.1) — and writes ``stability_report.md`` with
the figures

``steering_input_vs_speed.png``
    steering input against speed on each radius (thesis Figs 25–32);
``gains_vs_speed.png``
    yaw-rate, curvature and radius gains against speed (thesis Figs 45–47);
``understeer_gradient.png``
    static margin (trims and linear criteria) and understeer gradient against lateral acceleration;
``classification_bands.png``
    understeer / neutral / oversteer along speed, from the trims and from the linear criteria;
``shape_exponent_variant.png``
    the ASWV with shape exponents 12 / 10.7 / 9.4 (thesis Fig. 50), when the ASWV is analysed.

Every verdict on the thesis's claims (docs/design.md §7) is computed from the results, never written in.
The Markdown text is :mod:`handling.report.stability_text`.
Plots use matplotlib's Agg backend; each vehicle has one colour in every figure.
"""

from __future__ import annotations

import dataclasses
import math
import os
import textwrap
from dataclasses import dataclass, field
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from ..errors import PathError, SpecificationError
from ..tabular import atomic_write, path_error
from ..stability import (GAIN_STEERING_INPUT, NEUTRAL, NEUTRAL_TOLERANCE, OVERSTEER, UNDERSTEER,
                        ConstantInputSweep, ConstantRadiusSweep, StabilityAnalyser, StabilityResult)
from ..vehicle import ACKERMANN, SKID, SteeringKind, Vehicle, load_vehicle, steering_kind
from ..limits import steady_state_diagram
from ..model import VehicleModel
from ..trim.engine import ProgressBar, progress_bar
from ..vehicle.files import VehicleLike
from ..stability.frequency import frequency_response
from .diagram import diagram_figure, diagram_section
from .frequency import REPORT_SPEEDS, bode_figure, frequency_section
from .figures import save_figure
from .palette import CLASS_COLOURS, SPARE_COLOURS, VEHICLE_COLOURS, vehicle_style
from .stability_text import first_change, linear_of, markdown, md_table, number_text

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

_SPARE_COLOURS = list(SPARE_COLOURS)
_CLASS_COLOURS = CLASS_COLOURS
VARIANT_SHAPES = (12.0, 10.7, 9.4)
#: The thesis's vehicles with their shipped parameters (claims are checked for these only).
_THESIS_VEHICLES = tuple(load_vehicle(name) for name in ("aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"))


@dataclass(frozen=True)
class ReportGrid:
    """The operating points of a report.

    Attributes
    ----------
    radii : tuple of float
        Constant-radius sweeps, m (thesis: 15, 100, 1000).
    speeds : tuple of float
        Vehicle speeds of the constant-radius sweeps, m/s.
    gain_speeds : tuple of float
        Speed inputs of the constant-steering-input sweeps, m/s (thesis: 1 to 20).
    points : tuple of (radius, speed)
        Operating points with the full linear analysis (thesis §4.3: 100 m and 15 m at 7 m/s).
    refine : int
        Bisection steps that locate where steady states end.
    """

    radii: tuple[float, ...] = (15.0, 100.0, 1000.0)
    speeds: tuple[float, ...] = tuple(np.round(np.arange(1.0, 20.01, 0.5), 6))
    gain_speeds: tuple[float, ...] = tuple(np.round(np.arange(1.0, 20.01, 0.5), 6))
    points: tuple[tuple[float, float], ...] = ((100.0, 7.0), (15.0, 7.0))
    refine: int = 6


FULL_GRID = ReportGrid()
#: the speed of the report's steady-state diagrams (bifurcation picture, handling diagram), m/s
DIAGRAM_SPEED = 10.0
QUICK_GRID = ReportGrid(speeds=(1.0, 3.0, 5.0, 7.0, 10.0, 14.0, 20.0), gain_speeds=(1.0, 4.0, 7.0, 10.0, 14.0, 20.0),
                        refine=3)


@dataclass
class VehicleStudy:
    """Everything the report computes for one vehicle."""

    label: str
    vehicle: Vehicle
    colour: str
    static: StabilityResult
    points: dict[tuple[float, float], StabilityResult]
    radius_sweeps: dict[float, ConstantRadiusSweep]
    gains: ConstantInputSweep
    analyser: StabilityAnalyser | None = field(default=None, repr=False)


@dataclass
class Report:
    """What :func:`write_report` wrote."""

    markdown: Path
    figures: list[Path]
    studies: list[VehicleStudy]
    variant: VehicleStudy | None = None
    claims: list[dict[str, str]] = field(default_factory=list)


def study(vehicle: VehicleLike, grid: ReportGrid = FULL_GRID, tolerance: float = NEUTRAL_TOLERANCE,
          label: str | None = None, colour: str | None = None, static_speed: float = 1.0,
          model: VehicleModel | None = None, compiled: bool = False) -> VehicleStudy:
    """Analyse one vehicle on a grid (static point, operating points, sweeps, gains).

    ``model`` reuses the graph of a vehicle with the same structure (a parameter variant);
    ``compiled`` evaluates everything with Functions compiled to C (:class:`StabilityAnalyser`)."""
    vehicle = load_vehicle(vehicle)
    analyser = StabilityAnalyser(vehicle, tolerance=tolerance, model=model, compiled=compiled)
    static = analyser.at_trim(radius=math.inf, speed=static_speed, sensitivities=False)
    points = {(r, v): analyser.at_trim(radius=r, speed=v) for r, v in grid.points}
    sweeps = {r: analyser.constant_radius(r, grid.speeds, refine=grid.refine) for r in grid.radii}
    gains = analyser.constant_input(grid.gain_speeds, GAIN_STEERING_INPUT, refine=grid.refine + 2)
    label = label or vehicle.name
    return VehicleStudy(label, vehicle, colour or VEHICLE_COLOURS.get(label, "black"), static, points, sweeps, gains,
                        analyser)


def _analyser(study_: VehicleStudy) -> StabilityAnalyser:
    """The analyser a study was made with (:func:`study` keeps it)."""
    if study_.analyser is None:
        raise SpecificationError(f"the study of {study_.label} keeps no analyser: make it with study()")
    return study_.analyser


def _per_lateral_acceleration(kind: SteeringKind) -> str:
    """The unit of d(steering input)/da_y as a person reads it: ``deg/(m/s²)`` or ``1/(m/s²)``."""
    return f"{'1' if kind.display_unit == '-' else kind.display_unit}/(m/s²)"


# =============================================================================== figures
def _pyplot() -> ModuleType:
    import matplotlib
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt
    return plt


def _line_style(study_: VehicleStudy) -> dict[str, Any]:
    # SSWV and 6RWTV coincide (thesis §3.1): the palette draws the 6RWTV dashed (and thinner) so both show
    style = vehicle_style(study_.label)
    return {"linestyle": style, "linewidth": 1.2 if style != "-" else 2.0}


def _title(fig: Figure, text: str, bottom: float = 0.0) -> None:
    """A figure title wrapped to the figure's width, with the axes laid out below it (never clipped)."""
    width = fig.get_size_inches()[0]
    lines = textwrap.wrap(text, width=max(30, int(width * 9.5)))
    fig.suptitle("\n".join(lines), fontsize=11)
    fig.tight_layout(rect=(0, bottom, 1, 1 - 0.3 * len(lines) / fig.get_size_inches()[1]))


def _mark_end(ax: Axes, x: float, y: float, colour: str) -> None:
    ax.plot([x], [y], marker="x", color=colour, markersize=8, markeredgewidth=2, linestyle="none")


def _figure_steering(studies: Sequence[VehicleStudy], grid: ReportGrid, path: str | os.PathLike[str]) -> None:
    plt = _pyplot()
    kinds = [k for k in (ACKERMANN, SKID) if any(s.vehicle.steering_kind is k for s in studies)]
    fig, axes = plt.subplots(len(grid.radii), len(kinds), figsize=(6.0 * len(kinds), 3.2 * len(grid.radii)),
                             squeeze=False)
    for row, radius in enumerate(grid.radii):
        for col, kind in enumerate(kinds):
            ax = axes[row][col]
            for s in studies:
                if s.vehicle.steering_kind is not kind:
                    continue
                sweep = s.radius_sweeps[radius]
                if not sweep.points:
                    continue
                speed, steer = sweep.column("speed"), sweep.column("steering_input")
                values = kind.to_display(steer)
                ax.plot(speed, values, color=s.colour, label=s.label, **_line_style(s))
                if sweep.end_speed is not None:
                    _mark_end(ax, speed[-1], values[-1], s.colour)
            ax.set_xlabel("vehicle speed V [m/s]")
            ax.set_ylabel(kind.label)
            ax.set_title(f"R = {radius:g} m, {kind.name} steering")
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=8)
    _title(fig, "Steady-state steering input on constant radius (× = last speed with a steady state)")
    save_figure(fig, path)
    plt.close(fig)


def _figure_gains(studies: Sequence[VehicleStudy], path: str | os.PathLike[str],
                  extra: Sequence[VehicleStudy] = ()) -> None:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.4))
    labels = [("yaw_rate_gain", "yaw-rate gain r/δ [1/s per unit input]"),
              ("curvature_gain", "curvature gain (1/R)/δ [1/m per unit input]"),
              ("radius_gain", "radius gain R/δ [m per unit input]")]
    for s in list(studies) + list(extra):
        if not s.gains.points:
            continue
        gains = s.gains.gains()
        for ax, (key, _) in zip(axes, labels):
            # against the speed *input*, which the sweep raises: the vehicle speed itself can fall again
            # near the end, where the tracks or wheels slip more than the speed input grows
            ax.plot(gains["speed_input"], gains[key], color=s.colour, label=s.label, **_line_style(s))
            if s.gains.end_speed is not None:
                _mark_end(ax, gains["speed_input"][-1], gains[key][-1], s.colour)
    for ax, (_, label) in zip(axes, labels):
        ax.set_xlabel("speed input (wheel or mean track speed) [m/s]")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    _title(fig, f"Constant steering input δ = {GAIN_STEERING_INPUT:g} rad (Ackermann) / σ = {GAIN_STEERING_INPUT:g} (skid), "
                "speed input 1–20 m/s (thesis Figs 45–47; × = last steady state). Plotted against the speed input: "
                "near the end the vehicle speed falls again as the slip grows, so against the vehicle speed the "
                "curves would fold back")
    save_figure(fig, path)
    plt.close(fig)


def _figure_gradient(studies: Sequence[VehicleStudy], grid: ReportGrid, tolerance: float,
                     path: str | os.PathLike[str]) -> None:
    """Per steering kind two rows over the radii: the static margin −S/(C L) of the trims (solid)
    and of the linear criteria (dotted) with the neutral band, and the understeer gradient
    d(steering input)/da_y — each kind on its own scale (the ASWV's margin is two orders of
    magnitude above the skid steerers'), the legend beside the row."""
    plt = _pyplot()
    kinds = [k for k in (SKID, ACKERMANN) if any(s.vehicle.steering_kind is k for s in studies)]
    rows = 2 * len(kinds)
    fig, axes = plt.subplots(rows, len(grid.radii), figsize=(4.6 * len(grid.radii) + 1.6, 2.9 * rows), squeeze=False)
    for pair, kind in enumerate(kinds):
        members = [s for s in studies if s.vehicle.steering_kind is kind]
        margin_row, gradient_row = axes[2 * pair], axes[2 * pair + 1]
        for col, radius in enumerate(grid.radii):
            ax = margin_row[col]
            ax.axhspan(-tolerance, tolerance, color=_CLASS_COLOURS[NEUTRAL], alpha=0.5, label="neutral band")
            for s in members:
                sweep = s.radius_sweeps[radius]
                if not sweep.points:
                    continue
                ay = sweep.column("lateral_acceleration")
                ax.plot(ay, sweep.column("static_margin_trim"), color=s.colour, label=f"{s.label} trims",
                        marker=".", markersize=5, **_line_style(s))
                ax.plot(ay, sweep.column("static_margin_linear"), color=s.colour, linestyle=":", linewidth=1.5,
                        label=f"{s.label} linear")
            ax.set_ylabel("static margin [-]\n(+ understeer)")
            ax.set_title(f"{kind.name}, R = {radius:g} m: static margin", fontsize=10)
            ax = gradient_row[col]
            for s in members:
                sweep = s.radius_sweeps[radius]
                if not sweep.points:
                    continue
                ax.plot(sweep.column("lateral_acceleration"), kind.to_display(sweep.column("gradient")),
                        color=s.colour, label=s.label, marker=".", markersize=5, **_line_style(s))
            ax.axhline(0.0, color="black", linewidth=0.8)
            ax.set_ylabel(f"d{kind.symbol}/da_y\n[{_per_lateral_acceleration(kind)}]")
            ax.set_title(f"{kind.name}, R = {radius:g} m: understeer gradient", fontsize=10)
        for row in (margin_row, gradient_row):
            for ax in row:
                ax.set_xlabel("a_y (body) [m/s²]")
                ax.grid(True, alpha=0.3)
            handles, labels = row[0].get_legend_handles_labels()
            for ax in row[1:]:  # every vehicle drawn in some panel of the row, each once
                for handle, label in zip(*ax.get_legend_handles_labels()):
                    if label not in labels:
                        handles.append(handle)
                        labels.append(label)
            if handles:
                row[-1].legend(handles, labels, fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                               borderaxespad=0.0)
    _title(fig, "Understeer against lateral acceleration (ISO 4138 constant radius): the static margin −S/(C L) "
                "of the trims (solid) and of the linear criteria (dotted), and the understeer gradient")
    save_figure(fig, path)
    plt.close(fig)


def _figure_bands(studies: Sequence[VehicleStudy], grid: ReportGrid, path: str | os.PathLike[str]) -> None:
    plt = _pyplot()
    from matplotlib.patches import Patch

    Sweep = Callable[[VehicleStudy], ConstantRadiusSweep | ConstantInputSweep]

    def on_radius(radius: float) -> Sweep:
        return lambda s: s.radius_sweeps[radius]

    panels: list[tuple[str, Sweep]] = [(f"R = {r:g} m (constant radius)", on_radius(r)) for r in grid.radii]
    kinds = dict.fromkeys(steering_kind(s.vehicle.steering) for s in studies)
    held = ", ".join(kind.equation(GAIN_STEERING_INPUT, 3) for kind in kinds)
    panels.append((f"constant steering input ({held})", lambda s: s.gains))
    fig, axes = plt.subplots(len(panels), 1, figsize=(11, 1.6 + (0.5 + 0.45 * len(studies)) * len(panels)),
                             squeeze=False)
    for ax, (title, pick) in zip(axes[:, 0], panels):
        ticks, names = [], []
        for k, s in enumerate(studies):
            sweep = pick(s)
            base = (len(studies) - 1 - k) * 1.0
            for offset, key in ((0.22, "classification_trim"), (-0.22, "classification_linear")):
                runs = _class_runs(sweep.points, key)
                ax.barh([base + offset] * len(runs), [right - left for left, right, _ in runs],
                        left=[left for left, _, _ in runs], height=0.38,
                        color=[_CLASS_COLOURS[c] for _, _, c in runs], edgecolor="none")
            ticks.append(base)
            names.append(f"{s.label} (trims / linear)")
        ax.set_yticks(ticks)
        ax.set_yticklabels(names, fontsize=7)
        ax.set_ylim(-0.6, len(studies) - 0.4)
        for label, s in zip(ax.get_yticklabels(), studies):
            label.set_color(s.colour)
        ax.set_xlim(0, max(grid.speeds + grid.gain_speeds) + 0.5)
        ax.set_xlabel("vehicle speed V [m/s]")
        ax.set_title(title, fontsize=9)
    handles = [Patch(color=_CLASS_COLOURS[c], label=c) for c in (UNDERSTEER, NEUTRAL, OVERSTEER)]
    fig.legend(handles=handles, loc="lower center", ncol=3, fontsize=8, frameon=False)
    _title(fig, "Classification along speed: upper bar from the trims, lower bar from the linear criteria",
           bottom=0.06)
    save_figure(fig, path)
    plt.close(fig)


def _class_runs(points: Sequence[Any], key: str) -> list[tuple[float, float, str]]:
    """``(left, right, class)`` of the speed ranges of one class along a sweep: each point's range
    reaches halfway to its neighbours (its own speed at the ends), consecutive points of one class
    merged into one bar."""
    runs: list[tuple[float, float, str]] = []
    for i, point in enumerate(points):
        left = point.speed if i == 0 else 0.5 * (points[i - 1].speed + point.speed)
        right = point.speed if i == len(points) - 1 else 0.5 * (point.speed + points[i + 1].speed)
        kind = getattr(point, key)
        if runs and runs[-1][2] == kind and runs[-1][1] == left:
            runs[-1] = (runs[-1][0], right, kind)
        else:
            runs.append((left, right, kind))
    return runs


def _figure_variant(base: VehicleStudy, variant: VehicleStudy, path: str | os.PathLike[str]) -> None:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.2))
    for s in (base, variant):
        gains = s.gains.gains()
        axes[0].plot(gains["speed"], gains["radius_gain"], color=s.colour, label=s.label, linewidth=2)
        axes[1].plot(gains["speed"], s.gains.column("static_margin_trim"), color=s.colour, linewidth=2,
                     label=f"{s.label} trims")
        axes[1].plot(gains["speed"], s.gains.column("static_margin_linear"), color=s.colour, linestyle=":",
                     label=f"{s.label} linear")
    axes[1].axhspan(-linear_of(base.static).tolerance, linear_of(base.static).tolerance, color=_CLASS_COLOURS[NEUTRAL],
                    alpha=0.5)
    axes[0].set_ylabel("radius gain R/δ [m/rad]")
    axes[1].set_ylabel("static margin −S/(C L) [-] (+ understeer)")
    for ax in axes:
        ax.set_xlabel("vehicle speed V [m/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    _title(fig, f"ASWV with shape exponents {VARIANT_SHAPES} (thesis Fig. 50), δ = {GAIN_STEERING_INPUT:g} rad")
    save_figure(fig, path)
    plt.close(fig)


# =============================================================================== claims
def _trend(sweep: ConstantRadiusSweep) -> float:
    """Relative change of the steering input from the first to the last steady state."""
    if len(sweep.points) < 2:
        return math.nan
    first, last = sweep.points[0].steering_input, sweep.points[-1].steering_input
    return (last - first) / abs(first)


def _claims(studies: list[VehicleStudy], variant: VehicleStudy | None, grid: ReportGrid) -> list[dict[str, str]]:
    by = {s.label: s for s in studies}
    claims = []

    def add(number: int, text: str, verdict: str, evidence: str) -> None:
        claims.append({"claim": f"{number}. {text}", "verdict": verdict, "evidence": evidence})

    if "ASWV" in by:
        trends = {r: _trend(by["ASWV"].radius_sweeps[r]) for r in grid.radii}
        grows = [r for r, t in trends.items() if t > 0]
        add(1, "ASWV understeers: δ grows with speed at constant radius (Fig. 25)",
            "holds" if len(grows) == len(trends) else ("partly" if grows else "does not hold"),
            "; ".join(f"R {r:g} m: δ changes {100 * t:+.2f} % from {by['ASWV'].radius_sweeps[r].points[0].speed:g} to "
                      f"{by['ASWV'].radius_sweeps[r].points[-1].speed:.3g} m/s" if math.isfinite(t) else f"R {r:g} m: –"
                      for r, t in trends.items()))
    skid = [s for s in studies if not s.vehicle.steering_kind.steers_wheels]
    if skid:
        falls = {(s.label, r): _trend(s.radius_sweeps[r]) for s in skid for r in grid.radii}
        ok = [k for k, t in falls.items() if t < 0]
        add(2, "Skid steerers oversteer: σ falls with speed at constant radius (Figs 26–29)",
            "holds" if len(ok) == len(falls) else ("partly" if ok else "does not hold"),
            "; ".join(f"{k[0]} R {k[1]:g}: {100 * t:+.2f} %" for k, t in falls.items() if math.isfinite(t)))
    if "SSWV" in by and "6RWTV" in by:
        diffs = []
        for r in grid.radii:
            a, b = by["SSWV"].radius_sweeps[r], by["6RWTV"].radius_sweeps[r]
            n = min(len(a.points), len(b.points))
            diffs += [abs(a.points[i].steering_input - b.points[i].steering_input) for i in range(n)]
        largest = max(diffs) if diffs else math.nan
        add(3, "SSWV and 6RWTV need identical inputs (Figs 30–32)", "holds" if largest == 0.0 else
            ("holds to rounding" if largest < 1e-12 else "does not hold"), f"largest |Δσ| over all sweeps {largest:.3g}")
    order = [n for n in ("10RWTV", "8RWTV", "6RWTV") if n in by]
    if len(order) >= 2:
        total = held = 0
        for r in grid.radii:
            sweeps = [by[n].radius_sweeps[r] for n in order]
            count = min(len(s.points) for s in sweeps)
            for i in range(count):
                values = [s.points[i].steering_input for s in sweeps]
                total += 1
                held += all(values[k] < values[k + 1] for k in range(len(values) - 1))
        add(4, "More road wheels need less steering input: " + " < ".join(order) + " (Figs 30–32)",
            "holds" if held == total and total else ("partly" if held else "does not hold"),
            f"ordered at {held} of {total} common constant-radius trims")
    statics = {s.label: linear_of(s.static) for s in studies}
    neutral = [n for n, lin in statics.items() if lin.classification == NEUTRAL]
    add(5, "Linear criteria say neutral at static conditions for all (§3.5); behaviour leaves neutral with speed",
        "holds" if len(neutral) == len(statics) else "does not hold",
        "; ".join(f"{n}: |S|/(C L) = {abs(lin.static_margin):.2g}" for n, lin in statics.items()) +
        ". Leaves neutral on 100 m (trims): " + "; ".join(
            f"{s.label} {first_change(s.radius_sweeps[100.0], 'trim')}" for s in studies if 100.0 in s.radius_sweeps))
    if skid:
        parts = []
        for s in skid + [by[n] for n in ("ASWV",) if n in by]:
            counts = {c: sum(p.classification_trim == c for p in s.gains.points) for c in (UNDERSTEER, NEUTRAL, OVERSTEER)}
            end = (f"no steady state above a speed input of {s.gains.end_speed:.3g} m/s" if s.gains.end_speed is not None
                   else "steady states up to the end of the range")
            turn = next((c for c in s.gains.transitions("trim") if c["to"] == UNDERSTEER and c["from"] == OVERSTEER),
                        None)
            back = (f"; turns understeer at V ≈ {turn['speed']:.3g} m/s, a_y ≈ {turn['lateral_acceleration']:.2g} m/s² "
                    "(near the friction limit)" if turn else "")
            parts.append(f"{s.label}: {counts[OVERSTEER]} oversteer / {counts[NEUTRAL]} neutral / "
                         f"{counts[UNDERSTEER]} understeer points{back}, {end}")
        skid_over = all(sum(p.classification_trim == OVERSTEER for p in s.gains.points) > len(s.gains.points) / 2
                        for s in skid)
        aswv_ok = "ASWV" not in by or all(p.classification_trim in (NEUTRAL, UNDERSTEER) for p in by["ASWV"].gains.points)
        add(6, "Gains at σ = 0.1 / δ = 0.1 rad: skid steerers oversteer sharply past some speed; ASWV neutral to "
               "understeer (Figs 45–47)", "holds" if skid_over and aswv_ok else "partly", "; ".join(parts))
    if variant is not None:
        low = [p for p in variant.gains.points if p.speed <= 15.0]
        over = [p for p in low if p.classification_trim == OVERSTEER]
        static = linear_of(variant.static)
        add(7, "ASWV with shape exponents 12 / 10.7 / 9.4 oversteers up to 15 m/s at δ = 0.1 rad (Fig. 50)",
            "holds" if low and len(over) == len(low) else ("partly" if over or static.classification == OVERSTEER
                                                            else "does not hold"),
            f"static linear criteria: {static.classification} (static margin {static.static_margin:.3g}); at δ = 0.1 "
            f"rad, trims: {len(over)} of {len(low)} points up to 15 m/s oversteer, static margin from "
            f"{number_text(low[0].static_margin_trim if low else None, 3)} to {number_text(low[-1].static_margin_trim if low else None, 3)}"
            f"; constant radius 1000 m: {first_change(variant.radius_sweeps[max(grid.radii)], 'trim')}")
    return claims


# =============================================================================== the writer
def write_report(vehicles: Sequence[VehicleLike], out_dir: str | os.PathLike[str], quick: bool = False,
                 tolerance: float = NEUTRAL_TOLERANCE, grid: ReportGrid | None = None, variant: bool = True,
                 compiled: bool = False, written: list[Path] | None = None, progress: bool | None = False) -> Report:
    """Analyse the vehicles and write ``stability_report.md`` and its PNG figures into ``out_dir``.

    Parameters
    ----------
    vehicles : sequence
        Shipped names, TOML paths or :class:`~handling.vehicle.Vehicle` objects.
    out_dir : path-like
        Created if missing.
    quick : bool
        A reduced grid (:data:`QUICK_GRID`) for CI.
    tolerance : float
        Neutral band of the static margin.
    grid : ReportGrid, optional
        Overrides ``quick``.
    variant : bool
        Also analyse the ASWV with shape exponents 12 / 10.7 / 9.4 (thesis Fig. 50) when the ASWV is
        among the vehicles.
    compiled : bool
        Compute with Functions compiled to C (same results; faster once they are cached).
    written : list, optional
        Each file is appended to it as soon as it is written (so that a caller interrupted half
        way can say which files are complete).
    progress : bool or None
        A progress bar on stderr over the vehicles' studies and the figures (None: when stderr is
        a terminal).
    """
    written = [] if written is None else written
    if not str(out_dir).strip():
        raise PathError(f"cannot write the report into {str(out_dir)!r}: the name is empty; name a folder")
    if not vehicles:
        raise SpecificationError("give at least one vehicle for the report")
    grid = grid or (QUICK_GRID if quick else FULL_GRID)
    if 100.0 not in grid.radii:
        raise SpecificationError("the report grid must contain the 100 m radius")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise PathError(f"--out {str(out)!r} is a file, not a folder; name a folder for the report")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise path_error(out, error, "create the output folder") from None
    loaded = [load_vehicle(v) for v in vehicles]
    with_variant = variant and any(v.name == "ASWV" for v in loaded)
    # the stages: each vehicle's study (and the variant's), then the figures, diagrams and responses
    bar = progress_bar(len(loaded) + 8 + 2 * with_variant, progress, "stages")
    try:
        return _write_report(loaded, out, grid, tolerance, quick, variant, compiled, written, bar)
    finally:
        bar.close()


def _write_report(loaded: Sequence[Vehicle], out: Path, grid: ReportGrid, tolerance: float, quick: bool, variant: bool,
                  compiled: bool, written: list[Path], bar: ProgressBar) -> Report:
    """:func:`write_report` once its arguments are checked, ``bar`` moved on per stage."""
    studies, spare = [], iter(_SPARE_COLOURS)
    seen = set()
    for vehicle in loaded:
        label = vehicle.name
        while label in seen:
            label += "'"
        seen.add(label)
        colour = VEHICLE_COLOURS.get(label) or next(spare, "black")
        studies.append(study(vehicle, grid, tolerance, label=label, colour=colour, compiled=compiled))
        bar.update(1)
    variant_study = None
    base = next((s for s in studies if s.label == "ASWV"), None)
    if variant and base is not None:
        modified = dataclasses.replace(base.vehicle, ground=dataclasses.replace(base.vehicle.ground,
                                                                                shape=VARIANT_SHAPES))
        variant_study = study(modified, grid, tolerance, label="ASWV E=12/10.7/9.4", colour="tab:cyan",
                              model=_analyser(base).model, compiled=compiled)
        bar.update(1)

    figures = []

    def figure(name: str, draw: Callable[..., object], *args: Any) -> str:
        path = out / name
        draw(*args, path)
        figures.append(path)
        written.append(path)
        bar.update(1)
        return name

    names = {
        "steering": figure("steering_input_vs_speed.png", _figure_steering, studies, grid),
        "gains": figure("gains_vs_speed.png", _figure_gains, studies),
        "gradient": figure("understeer_gradient.png", _figure_gradient, studies, grid, tolerance),
        "bands": figure("classification_bands.png", _figure_bands, studies, grid),
    }
    if variant_study is not None:
        names["variant"] = figure("shape_exponent_variant.png", _figure_variant, base, variant_study)
    diagrams = [steady_state_diagram(s.vehicle, DIAGRAM_SPEED, trimmer=_analyser(s).trimmer) for s in studies]
    bar.update(1)
    names["diagram"] = figure("steady_states.png", diagram_figure, diagrams)
    thesis = [s for s in studies if s.vehicle in _THESIS_VEHICLES]
    claims = _claims(thesis, variant_study if base in thesis else None, grid) if thesis else []
    speeds = REPORT_SPEEDS[1:2] if quick else REPORT_SPEEDS
    responses = {(s.label, speed): frequency_response(s.vehicle, speed=speed, trimmer=_analyser(s).trimmer)
                 for s in studies for speed in speeds}
    bar.update(1)
    middle = speeds[len(speeds) // 2]
    names["frequency"] = figure("frequency_response.png", bode_figure,
                                [r for (_, speed), r in responses.items() if speed == middle])
    text = markdown(studies, variant_study, grid, tolerance, quick, names, claims) + diagram_section(
        diagrams, names["diagram"], DIAGRAM_SPEED, md_table) + frequency_section(responses, names["frequency"],
                                                                                md_table)
    report_path = out / "stability_report.md"
    with atomic_write(report_path, "w", "Markdown file") as handle:
        handle.write(text)
    written.append(report_path)
    return Report(report_path, figures, studies, variant_study, claims)
