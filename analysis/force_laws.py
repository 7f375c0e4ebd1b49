"""The ground-force laws compared (thesis §4.4.1, Figs 48–49; §6 future work).

Every law is given parameters that match the flexible pad where the source leaves them open:
the same peak force per unit load (0.94 μ = 0.752) and, where a law has one, the same small-slip
stiffness per unit load and slip (0.94 · 10.7 · μ = 8.05). Kitano and Kuma's law with
E_1 = 0.94 μ and E_2 = 10.7 *is* the flexible pad (shown here, not assumed). The tanh law keeps
its source's thresholds (0.3, 30°). Two studies:

- the track-speed difference ΔV = V_R − V_L a 6RWTV needs for a 15 m turn against speed, with
  Coulomb friction at the road wheels (``coulomb``), Coulomb friction along the track as Merritt
  and Steeds model it (``merritt_steeds``, uniform pressure under each road wheel's share) and
  the flexible pad (Figs 48–49);
- the five vehicles' steering input against speed at 100 m under each law.

``python -m handling_analysis.force_laws --out DIR [--quick]`` writes ``force_laws_15m.csv``,
``force_laws_100m.csv``, the figures and ``force_laws_summary.json``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


from handling.report.palette import LAW_MARKERS, LAW_STYLES
from handling.trim import Trimmer
from handling.vehicle import Ground

from . import common

PEAK = 0.94 * 0.8
STIFFNESS = 0.94 * 10.7 * 0.8

#: the compared laws and their parameters ([ground] keys of a vehicle file)
LAWS = {
    "flexible_pad": dict(friction=0.8, peak=0.94, shape=10.7),
    "coulomb": dict(friction=PEAK, smoothing_slip=0.005),
    "linear": dict(longitudinal_stiffness=STIFFNESS, lateral_stiffness=STIFFNESS),
    "tanh": dict(friction=0.8, peak=0.94, slip_threshold=0.3, slip_angle_threshold=math.radians(30.0)),
    "kitano": dict(coefficient=PEAK, exponent=10.7),
    "magic_formula": dict(friction=0.8, stiffness_factor_x=STIFFNESS / (1.65 * PEAK), shape_factor_x=1.65,
                          peak_factor_x=0.94, curvature_factor_x=0.0, stiffness_factor_y=STIFFNESS / (1.3 * PEAK),
                          shape_factor_y=1.3, peak_factor_y=0.94, curvature_factor_y=0.0),
}


#: laws that act along a track (tracked vehicles only), compared on the 15 m turn
TRACK_LAWS = {"merritt_steeds": dict(friction=PEAK, smoothing_slip=0.005)}
#: the laws of the 15 m comparison (Figs 48–49)
TURN_LAWS = ("coulomb", "merritt_steeds", "flexible_pad")


def with_law(vehicle, law: str):
    vehicle = common.thesis(vehicle)
    ground = Ground(law=law, rolling_resistance=vehicle.ground.rolling_resistance,
                    rolling_resistance_speed=vehicle.ground.rolling_resistance_speed, **{**LAWS, **TRACK_LAWS}[law])
    return dataclasses.replace(vehicle, ground=ground)


def run(out, quick: bool = False) -> dict:
    speeds15 = [1.0, 3.0, 5.0, 7.0, 9.0] if quick else list(np.arange(1.0, 10.51, 0.5))
    rows15, summary = [], {"15m": {}, "100m": {}}
    for law in TURN_LAWS:
        trimmer = Trimmer(with_law("6rwtv", law))
        results = trimmer.sweep(radius=[15.0], speed=speeds15, progress=False)
        solved = []
        for res in results:
            row = {"law": law, "speed": res.spec["speed"], "success": int(res.success)}
            if res.success:
                row.update(track_speed_difference=res.inputs["track_speed_right"] - res.inputs["track_speed_left"],
                           sigma=res.steering_input, lateral_acceleration=res.lateral_acceleration,
                           turning_moment=res.outputs["turning_moment"])
                solved.append(row)
            rows15.append(row)
        dv = [r["track_speed_difference"] for r in solved]
        sigma = [r["sigma"] for r in solved]
        peak = int(np.argmax(sigma)) if sigma else 0
        summary["15m"][law] = {
            "sigma_low": sigma[0] if sigma else math.nan, "sigma_peak": sigma[peak] if sigma else math.nan,
            "sigma_peak_speed": solved[peak]["speed"] if sigma else math.nan,
            "sigma_peak_lateral_acceleration": solved[peak]["lateral_acceleration"] if sigma else math.nan,
            "speeds_solved": len(solved), "max_speed": solved[-1]["speed"] if solved else math.nan,
            "dv_low": dv[0] if dv else math.nan, "dv_high": dv[-1] if dv else math.nan,
            "dv_max_at_speed": solved[int(np.argmax(dv))]["speed"] if dv else math.nan,
            "sigma_change": (solved[-1]["sigma"] - solved[0]["sigma"]) / solved[0]["sigma"] if solved else math.nan,
        }
    common.write_csv(out / "force_laws_15m.csv",
                     ["law", "speed", "success", "track_speed_difference", "sigma", "lateral_acceleration",
                      "turning_moment"], rows15)
    speeds = [1.0, 5.0, 10.0, 15.0] if quick else list(np.arange(1.0, 20.01, 1.0))
    rows100 = []
    for law in LAWS:
        summary["100m"][law] = {}
        for vehicle in common.VEHICLES:
            results = Trimmer(with_law(vehicle, law)).sweep(radius=[100.0], speed=speeds, progress=False)
            solved = [r for r in results if r.success]
            for res in results:
                rows100.append({"law": law, "vehicle": vehicle, "speed": res.spec["speed"],
                                "success": int(res.success),
                                "steering_input": res.steering_input if res.success else None})
            values = [r.steering_input for r in solved]
            change = (values[-1] - values[0]) / values[0] if values else math.nan
            summary["100m"][law][vehicle] = {
                "input_low": values[0] if values else math.nan, "input_high": values[-1] if values else math.nan,
                "relative_change": change, "max_speed": solved[-1].spec["speed"] if solved else math.nan,
                "trend": "understeer" if change > 0.01 else ("oversteer" if change < -0.01 else "near neutral")}
    common.write_csv(out / "force_laws_100m.csv", ["law", "vehicle", "speed", "success", "steering_input"], rows100)
    _plots(out, rows15, rows100)
    common.write_summary(out, "force_laws", summary)
    return summary


def _plots(out, rows15, rows100):
    fig, axes = common.figure(1, 2)
    for law in TURN_LAWS:
        pts = [r for r in rows15 if r["law"] == law and r["success"]]
        axes[0, 0].plot([r["speed"] for r in pts], [r["track_speed_difference"] for r in pts], marker="o", ms=3,
                        linestyle=LAW_STYLES[law], color=common.COLOURS["6rwtv"], label=law)
        axes[0, 1].plot([r["lateral_acceleration"] for r in pts], [r["turning_moment"] / 1e3 for r in pts],
                        marker="o", ms=3, linestyle=LAW_STYLES[law], color=common.COLOURS["6rwtv"], label=law)
    axes[0, 0].set(xlabel="speed V [m/s]", ylabel="track speed difference V_R − V_L [m/s]",
                   title="6RWTV, 15 m turn (Figs 48–49)")
    axes[0, 1].set(xlabel="lateral acceleration a_y [m/s²]", ylabel="turning moment M_T [kN m]",
                   title="6RWTV, 15 m turn")
    for ax in axes.ravel():
        ax.legend(fontsize=7)
    common.save(fig, out / "force_laws_15m.png")
    fig, axes = common.figure(2, 3, size=(5.0, 3.6))
    for ax, vehicle in zip(axes.ravel(), common.VEHICLES):
        for law in LAWS:
            pts = [r for r in rows100 if r["law"] == law and r["vehicle"] == vehicle and r["success"]]
            if not pts:
                continue
            first = pts[0]["steering_input"]
            ax.plot([r["speed"] for r in pts], [r["steering_input"] / first for r in pts], color=common.COLOURS[vehicle],
                    linestyle=LAW_STYLES[law], marker=LAW_MARKERS[law], markevery=max(1, len(pts) // 6), ms=4,
                    label=law)
        ax.axhline(1.0, color="k", lw=0.6)
        ax.set(title=f"{common.LABELS[vehicle]}, R = 100 m", xlabel="speed V [m/s]",
               ylabel="steering input / value at 1 m/s [-]")
        ax.legend(fontsize=6)
    axes[1, 2].axis("off")
    common.save(fig, out / "force_laws_100m.png")


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
