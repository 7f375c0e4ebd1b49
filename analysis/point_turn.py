"""Point turns (thesis Table 2, Fig. 24): the four skid steerers at ±3, ±7 and ±10 m/s.

Each case is simulated from rest (:func:`handling.simulate.point_turn`) and, independently,
trimmed as a steady state with the two track speeds fixed. The study reports the settled yaw
rate from both, the largest |u|, |v| and radius, the spread of the normal loads, and the
sprocket torques; the response of the 6RWTV at 7 m/s is plotted like Fig. 24.

``python -m handling_analysis.point_turn --out DIR [--quick]`` writes ``point_turn.csv``,
``point_turn_6rwtv_7.png``, ``point_turn_yaw_rate.png`` and ``point_turn_summary.json``.
"""

from __future__ import annotations

import numpy as np

from handling.report.response import plot_response
from handling.simulate import point_turn
from handling.trim import trim

from . import common

COLUMNS = ["vehicle", "track_speed", "success", "yaw_rate_simulated", "yaw_rate_trimmed", "yaw_rate_kinematic",
           "max_abs_u", "max_abs_v", "final_radius", "normal_load_spread", "torque_left", "torque_right",
           "settling_time"]


def run(out, quick: bool = False) -> dict:
    speeds = [3.0, 7.0] if quick else [3.0, 7.0, 10.0]
    vehicles = ["sswv", "6rwtv"] if quick else common.SKID
    duration = 20.0
    rows, summary = [], {}
    for vehicle in vehicles:
        for speed in speeds:
            sim = point_turn(common.thesis(vehicle), track_speed=speed, duration=duration)
            names = [n for n in sim.names if n.startswith("Fz_")]
            steady = trim(common.thesis(vehicle), **{_left(vehicle): -speed, _right(vehicle): speed})
            yaw = np.asarray(sim["r"])
            final = yaw[-1]
            settled = np.flatnonzero(np.abs(yaw - final) > 0.02 * abs(final))
            t = np.asarray(sim.t)
            loads = np.array([sim[n][-1] for n in names])
            rows.append({
                "vehicle": vehicle, "track_speed": speed, "success": int(sim.success and steady.success),
                "yaw_rate_simulated": final, "yaw_rate_trimmed": steady.yaw_rate if steady.success else None,
                "yaw_rate_kinematic": 2 * speed / 2.72,
                "max_abs_u": float(np.max(np.abs(sim["u"]))), "max_abs_v": float(np.max(np.abs(sim["v"]))),
                "final_radius": float(abs(sim["speed"][-1] / final)),
                "normal_load_spread": float(loads.max() - loads.min()),
                "torque_left": float(sim["torque_left"][-1]), "torque_right": float(sim["torque_right"][-1]),
                "settling_time": float(t[settled[-1] + 1]) if settled.size else 0.0,
            })
            if vehicle == "6rwtv" and speed == 7.0:
                plot_response(sim, out / "point_turn_6rwtv_7.png")
    common.write_csv(out / "point_turn.csv", COLUMNS, rows)
    fig, axes = common.figure(1, 1)
    ax = axes[0, 0]
    for vehicle in vehicles:
        pts = [r for r in rows if r["vehicle"] == vehicle]
        ax.plot([r["track_speed"] for r in pts], [r["yaw_rate_simulated"] for r in pts], marker="o",
                color=common.COLOURS[vehicle], linestyle=common.STYLES[vehicle], label=common.LABELS[vehicle])
    ax.plot(speeds, [2 * s / 2.72 for s in speeds], color="k", lw=0.8, linestyle=":", label="kinematic 2V/t")
    ax.set(xlabel="track (wheel) speed ±V [m/s]", ylabel="settled yaw rate r [rad/s]", title="point turns")
    ax.legend(fontsize=7)
    common.save(fig, out / "point_turn_yaw_rate.png")
    for row in rows:
        summary.setdefault(row["vehicle"], {})[str(row["track_speed"])] = {
            k: row[k] for k in COLUMNS if k not in ("vehicle", "track_speed")}
    common.write_summary(out, "point_turn", summary)
    return summary


def _left(vehicle: str) -> str:
    return "track_speed_left" if vehicle != "sswv" else "wheel_speed_left"


def _right(vehicle: str) -> str:
    return "track_speed_right" if vehicle != "sswv" else "wheel_speed_right"


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
