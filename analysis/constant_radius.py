"""Constant-radius turns (thesis Table 3, Figs 25–34): the steering input every vehicle needs
at 15, 100 and 1000 m against speed, the vehicles compared at 3, 7 and 10 m/s, yaw rates.

``python -m handling_analysis.constant_radius --out DIR [--quick]`` writes ``constant_radius.csv``
(one row per vehicle × radius × speed), the figures, and ``constant_radius_summary.json``.
"""

from __future__ import annotations

import math

import numpy as np

from handling.trim import Trimmer

from . import common

RADII = [15.0, 100.0, 1000.0]
COLUMNS = ["vehicle", "radius", "speed", "success", "steering_input", "steering_input_deg", "input_left",
           "input_right", "yaw_rate", "sideslip", "lateral_acceleration", "torque_left", "torque_right",
           "message"]


def speeds(quick: bool) -> list[float]:
    return [1.0, 3.0, 5.0, 7.0, 10.0] if quick else list(np.arange(1.0, 20.01, 0.5))


def run(out, quick: bool = False) -> dict:
    rows, summary = [], {}
    grid = speeds(quick)
    for vehicle in common.VEHICLES:
        trimmer = Trimmer(common.thesis(vehicle))
        names = trimmer.model.input_names
        summary[vehicle] = {}
        results = trimmer.sweep(radius=RADII, speed=grid, progress=False)
        for res in results:
            radius, speed = res.spec["radius"], res.spec["speed"]
            row = {"vehicle": vehicle, "radius": radius, "speed": speed, "success": int(res.success),
                   "message": "" if res.success else res.message}
            if res.success:
                left, right = (res.inputs[names[0]], res.inputs[names[1]]) if vehicle != "aswv" else (
                    res.inputs["wheel_speed"], res.inputs["wheel_speed"])
                row.update(steering_input=res.steering_input,
                           steering_input_deg=math.degrees(res.steering_input) if vehicle == "aswv" else "",
                           input_left=left, input_right=right, yaw_rate=res.yaw_rate, sideslip=res.sideslip,
                           lateral_acceleration=res.lateral_acceleration,
                           torque_left=res.outputs["torque_left"], torque_right=res.outputs["torque_right"])
            rows.append(row)
        for radius in RADII:
            solved = [r for r in rows if r["vehicle"] == vehicle and r["radius"] == radius and r["success"]]
            v = [r["speed"] for r in solved]
            s = [r["steering_input"] for r in solved]
            low, high = (s[0], s[-1]) if s else (math.nan, math.nan)
            summary[vehicle][str(int(radius))] = {
                "speeds_solved": len(solved), "max_speed": max(v) if v else math.nan,
                "input_low_speed": low, "input_high_speed": high, "speed_low": v[0] if v else math.nan,
                "speed_high": v[-1] if v else math.nan,
                "relative_change": (high - low) / low if s else math.nan,
                "trend": "grows with speed (understeer)" if high > low else "falls with speed (oversteer)",
                "input_at": {str(int(sp)): next((r["steering_input"] for r in solved if r["speed"] == sp), None)
                             for sp in (3.0, 7.0, 10.0)},
            }
    common.write_csv(out / "constant_radius.csv", COLUMNS, rows)
    _plots(out, rows)
    common.write_summary(out, "constant_radius", summary)
    return summary


def _series(rows, vehicle, radius, key):
    pts = [(r["speed"], r[key]) for r in rows if r["vehicle"] == vehicle and r["radius"] == radius and r["success"]]
    return [p[0] for p in pts], [p[1] for p in pts]


def _plots(out, rows):
    # Figs 25-29: each vehicle's input against speed at the three radii, relative to its value at
    # the lowest speed (rising = understeer, falling = oversteer); absolute values in the legend
    fig, axes = common.figure(2, 3, size=(5.0, 3.6))
    for ax, vehicle in zip(axes.ravel(), common.VEHICLES):
        for radius, marker in zip(RADII, "os^"):
            x, y = _series(rows, vehicle, radius, "steering_input")
            if not y:
                continue
            first = math.degrees(y[0]) if vehicle == "aswv" else y[0]
            unit = "deg" if vehicle == "aswv" else ""
            ax.plot(x, [v / y[0] for v in y], marker=marker, ms=3, color=common.COLOURS[vehicle],
                    linestyle=("-", "--", ":")[RADII.index(radius)],
                    label=f"R = {radius:g} m ({first:.4g} {unit} at {x[0]:g} m/s)")
        ax.axhline(1.0, color="k", lw=0.6)
        ax.set(title=common.LABELS[vehicle], xlabel="speed V [m/s]",
               ylabel=("δ" if vehicle == "aswv" else "σ") + " / value at lowest speed [-]")
        ax.legend(fontsize=7)
    axes[1, 2].axis("off")
    common.save(fig, out / "constant_radius_by_vehicle.png")
    # Figs 30-32: vehicles compared at 3, 7 and 10 m/s against radius (skid steerers share sigma)
    fig, axes = common.figure(1, 3, size=(5.0, 3.8))
    for ax, speed in zip(axes.ravel(), (3.0, 7.0, 10.0)):
        for vehicle in common.SKID:
            pts = [(r["radius"], r["steering_input"]) for r in rows
                   if r["vehicle"] == vehicle and r["speed"] == speed and r["success"]]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o", ms=3, color=common.COLOURS[vehicle],
                    linestyle=common.STYLES[vehicle], label=common.LABELS[vehicle])
        ax.set(title=f"V = {speed:g} m/s", xlabel="turn radius R [m]", ylabel="steering input σ [-]",
               xscale="log", yscale="log")
        ax.legend(fontsize=7)
    common.save(fig, out / "constant_radius_compared.png")
    # Figs 33-34 show the yaw rates; on a constant radius r = V/R for every vehicle, so the curves
    # would coincide. What differs between the vehicles at the same r is the sideslip they need.
    fig, axes = common.figure(1, 3, size=(5.0, 3.8))
    for ax, radius in zip(axes.ravel(), RADII):
        for vehicle in common.VEHICLES:
            x, y = _series(rows, vehicle, radius, "sideslip")
            ax.plot(x, [math.degrees(v) for v in y], color=common.COLOURS[vehicle],
                    linestyle=common.STYLES[vehicle], label=common.LABELS[vehicle])
        ax.set(title=f"R = {radius:g} m (yaw rate V/R for all)", xlabel="speed V [m/s]", ylabel="sideslip β [deg]")
        ax.legend(fontsize=7)
    common.save(fig, out / "constant_radius_sideslip.png")


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
