"""Steady-state gains at a fixed steering input (thesis §4.4.1, Figs 45–47).

δ = 0.1 rad for the ASWV and σ = 0.1 for the skid steerers, held while the wheel/track speed
input goes from 1 to 20 m/s; each point is a trim with the two inputs fixed (no simulation).
Yaw-rate gain r/input, curvature gain (1/R)/input and radius gain R/input; the sweep ends where
no steady state exists and that speed is reported.

``python -m handling_analysis.gains --out DIR [--quick]`` writes ``gains.csv``, ``gains.png`` and
``gains_summary.json``.
"""

from __future__ import annotations

import math

import numpy as np

from handling.trim import Trimmer

from . import common

STEERING_INPUT = 0.1
COLUMNS = ["vehicle", "speed_input", "success", "steering_input", "speed", "yaw_rate", "radius",
           "lateral_acceleration", "yaw_rate_gain", "curvature_gain", "radius_gain", "message"]


def speed_inputs(quick: bool) -> list[float]:
    return [1.0, 4.0, 8.0, 12.0, 16.0, 20.0] if quick else list(np.arange(1.0, 20.01, 0.5))


def run(out, quick: bool = False, vehicles=None, label: str = "gains", vehicle_objects=None) -> dict:
    """Run the sweep; ``vehicle_objects`` ({name: Vehicle}) overrides shipped vehicles (variants)."""
    rows, summary = [], {}
    for name in vehicles or common.VEHICLES:
        vehicle = (vehicle_objects or {}).get(name, name)
        trimmer = Trimmer(common.thesis(vehicle))
        results = trimmer.sweep(steering_input=[STEERING_INPUT], mean_speed_input=speed_inputs(quick),
                                progress=False)
        solved = []
        ended = None
        for res in results:
            row = {"vehicle": name, "speed_input": res.spec["mean_speed_input"], "success": int(res.success),
                   "steering_input": STEERING_INPUT, "message": "" if res.success else res.message}
            if res.success:
                curvature = res.yaw_rate / res.speed
                row.update(speed=res.speed, yaw_rate=res.yaw_rate, radius=res.radius,
                           lateral_acceleration=res.lateral_acceleration,
                           yaw_rate_gain=res.yaw_rate / STEERING_INPUT,
                           curvature_gain=curvature / STEERING_INPUT, radius_gain=res.radius / STEERING_INPUT)
                if ended is None:
                    solved.append(row)
            elif ended is None:
                ended = res.spec["mean_speed_input"]
            rows.append(row)
        curv = [r["curvature_gain"] for r in solved]
        summary[name] = {
            "last_speed_with_steady_state": solved[-1]["speed_input"] if solved else math.nan,
            "first_speed_without": ended,
            "curvature_gain_low": curv[0] if curv else math.nan,
            "curvature_gain_high": curv[-1] if curv else math.nan,
            "curvature_gain_change": (curv[-1] - curv[0]) / curv[0] if curv else math.nan,
            "behaviour": ("curvature grows with speed (oversteer)" if curv and curv[-1] > curv[0]
                          else "curvature falls with speed (understeer)"),
            "neutral_until": _neutral_until(solved),
        }
    common.write_csv(out / f"{label}.csv", COLUMNS, rows)
    _plot(out / f"{label}.png", rows)
    common.write_summary(out, label, summary)
    return summary


def _neutral_until(solved, band: float = 0.02) -> float:
    """Highest speed input up to which the curvature gain stays within ±band of its 1 m/s value."""
    if not solved:
        return math.nan
    first = solved[0]["curvature_gain"]
    last = solved[0]["speed_input"]
    for row in solved:
        if abs(row["curvature_gain"] / first - 1) > band:
            break
        last = row["speed_input"]
    return last


def _plot(path, rows):
    fig, axes = common.figure(1, 3, size=(5.0, 3.8))
    for vehicle in dict.fromkeys(r["vehicle"] for r in rows):
        pts = [r for r in rows if r["vehicle"] == vehicle and r["success"]]
        x = [r["speed"] for r in pts]
        kw = dict(color=common.COLOURS.get(vehicle), linestyle=common.STYLES.get(vehicle, "-"),
                  label=common.LABELS.get(vehicle, vehicle), marker="o", ms=2)
        axes[0, 0].plot(x, [r["yaw_rate_gain"] for r in pts], **kw)
        axes[0, 1].plot(x, [r["curvature_gain"] for r in pts], **kw)
        axes[0, 2].plot(x, [r["radius_gain"] for r in pts], **kw)
    axes[0, 0].set(xlabel="speed V [m/s]", ylabel="yaw-rate gain r/input [1/s]", title="yaw-rate gain (Fig. 45)")
    axes[0, 1].set(xlabel="speed V [m/s]", ylabel="curvature gain (1/R)/input [1/m]", title="curvature gain")
    axes[0, 2].set(xlabel="speed V [m/s]", ylabel="radius gain R/input [m]", title="radius gain (Figs 46-47)")
    for ax in axes.ravel():
        ax.legend(fontsize=7)
    fig.suptitle("input: δ = 0.1 rad (ASWV), σ = 0.1 (skid steerers)", fontsize=9)
    common.save(fig, path)


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
