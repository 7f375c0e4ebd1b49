"""The five vehicles on firm ground and on soft soils (the thesis's first future work, §6).

On firm ground (the flexible pad of the shipped vehicles) and on dry sand, sandy loam, clayey soil
and snow (Bekker–Wong soil law, ``bekker_janosi``; the terrains of ``handling terrains``):

- the steering input against speed on constant radius 15 m and 100 m, with the linear
  classification at every steady state and the trend of the steering input itself (rising: the
  trims understeer, falling: they oversteer);
- the straight-line traction: drawbar pull, motion resistance and sinkage against slip;
- the sprocket (or wheel) torques and powers of both sides on 15 m.

``python -m handling_analysis.soft_ground --out DIR [--quick]`` writes ``soft_ground_turns.csv``,
``soft_ground_traction.csv``, ``soft_ground_steering.png``, ``soft_ground_traction.png``,
``soft_ground_torques_15m.png`` and ``soft_ground_summary.json``.
"""

from __future__ import annotations

import math

import numpy as np

from handling.model.traction import traction
from handling.stability import StabilityAnalyser
from handling.vehicle import with_terrain

from . import common

GROUNDS = ("firm", "dry_sand", "sandy_loam", "clayey_soil", "snow")
RADII = (15.0, 100.0)
TURN_COLUMNS = ["vehicle", "ground", "radius", "speed", "success", "reason", "steering_input", "lateral_acceleration",
                "classification", "torque_left", "torque_right", "power_left", "power_right", "sinkage"]


def on_ground(vehicle: str, ground: str):
    return common.thesis(vehicle) if ground == "firm" else with_terrain(common.thesis(vehicle), ground)


def _sinkage(batch, k) -> float:
    names = [name for name in batch.output_names if name.startswith("sinkage_")]
    return max(batch.output(name)[k] for name in names) if names else 0.0


def _turns(vehicle: str, ground: str, speeds) -> tuple[list[dict], dict]:
    analyser = StabilityAnalyser(on_ground(vehicle, ground))
    rows, summary = [], {}
    for radius in RADII:
        batch = analyser.trimmer.grid(radius=[radius], speed=speeds)
        criteria = analyser.criteria(batch.state, batch.inputs)
        solved = np.flatnonzero(batch.success)
        for k in range(len(batch)):
            ok = bool(batch.success[k])
            row = {"vehicle": vehicle, "ground": ground, "radius": radius, "speed": float(speeds[k]), "success": int(ok),
                   "reason": str(batch.reasons[k])}
            if ok:
                row.update(steering_input=float(batch.steering_input[k]),
                           lateral_acceleration=float(batch.output("lateral_acceleration")[k]),
                           classification=str(criteria["classification"][k]), sinkage=_sinkage(batch, k),
                           **{name: float(batch.output(name)[k]) for name in
                              ("torque_left", "torque_right", "power_left", "power_right")})
            rows.append(row)
        values = [rows[-len(batch) + k]["steering_input"] for k in solved]
        classes = [rows[-len(batch) + k]["classification"] for k in solved]
        first_other = next((j for j in range(1, len(classes)) if classes[j] != classes[0]), None)
        change = None if first_other is None else float(speeds[solved[first_other]])
        rising = (values[-1] - values[0]) / abs(values[0]) if len(values) > 1 and values[0] else math.nan
        summary[f"{radius:g}m"] = {
            "solved": len(values), "highest_speed": float(speeds[solved[-1]]) if len(values) else math.nan,
            "input_low": values[0] if values else math.nan, "input_high": values[-1] if values else math.nan,
            "relative_change": rising,
            "trend": ("understeer" if rising > 0.01 else "oversteer" if rising < -0.01 else "near neutral")
            if rising == rising else "no steady state",
            "class_low": classes[0] if classes else None, "class_changes_at": change,
            "class_after_change": None if first_other is None else classes[first_other],
            "classes": sorted(set(classes)),
        }
    return rows, summary


def run(out, quick: bool = False) -> dict:
    speeds = np.array([1.0, 4.0, 7.0, 10.0] if quick else np.arange(1.0, 12.01, 0.5))
    slips = np.array([0.0, 0.1, 0.3, 0.6, 1.0] if quick else np.arange(0.0, 1.0001, 0.05))
    turn_rows, traction_rows = [], []
    summary: dict = {"turns": {}, "traction": {}}
    for ground in GROUNDS:
        summary["turns"][ground], summary["traction"][ground] = {}, {}
        for vehicle in common.VEHICLES:
            rows, per = _turns(vehicle, ground, speeds)
            turn_rows += rows
            summary["turns"][ground][vehicle] = per
            pull = traction(on_ground(vehicle, ground), slips, peripheral_speed=2.0)
            for row in pull.rows():
                traction_rows.append({"vehicle": vehicle, "ground": ground, **row})
            best = int(np.argmax(pull.drawbar_pull))
            summary["traction"][ground][vehicle] = {
                "success": pull.success, "message": pull.message,
                "motion_resistance": float(pull.compaction_resistance[0]),
                "motion_resistance_per_weight": float(pull.compaction_resistance[0] / common.thesis(vehicle).weight),
                "sinkage": float(pull.sinkage[0]), "max_drawbar_pull": float(pull.drawbar_pull[best]),
                "max_drawbar_pull_per_weight": float(pull.drawbar_pull[best] / common.thesis(vehicle).weight),
                "at_slip": float(pull.slip[best])}
    summary["less_steering_with_more_road_wheels"] = {
        ground: _fewer_wheels_need_more(turn_rows, ground) for ground in GROUNDS}
    common.write_csv(out / "soft_ground_turns.csv", TURN_COLUMNS, turn_rows)
    common.write_csv(out / "soft_ground_traction.csv", ["vehicle", "ground", "slip", "tractive_effort",
                                                        "compaction_resistance", "drawbar_pull", "sinkage"],
                     traction_rows)
    _plots(out, turn_rows, traction_rows)
    common.write_summary(out, "soft_ground", summary)
    return summary


def _fewer_wheels_need_more(rows, ground) -> dict:
    """At every point where the three tracked vehicles all have a steady state, is
    σ(10RWTV) < σ(8RWTV) < σ(6RWTV)? (claim 4 of the thesis, on this ground)."""
    table = {(r["vehicle"], r["radius"], r["speed"]): r.get("steering_input") for r in rows
             if r["ground"] == ground and r["success"]}
    points = {(radius, speed) for (_, radius, speed) in table}
    common_points = [p for p in sorted(points) if all((v, *p) in table for v in common.TRACKED)]
    ordered = [p for p in common_points
               if table[("10rwtv", *p)] < table[("8rwtv", *p)] < table[("6rwtv", *p)]]
    return {"points": len(common_points), "ordered": len(ordered)}


def _plots(out, turn_rows, traction_rows):
    fig, axes = common.figure(len(RADII), len(GROUNDS), size=(3.6, 3.2))
    for row_index, radius in enumerate(RADII):
        for col, ground in enumerate(GROUNDS):
            ax = axes[row_index, col]
            for vehicle in common.SKID:
                pts = [r for r in turn_rows if r["vehicle"] == vehicle and r["ground"] == ground
                       and r["radius"] == radius and r["success"]]
                ax.plot([r["speed"] for r in pts], [r["steering_input"] for r in pts], color=common.COLOURS[vehicle],
                        linestyle=common.STYLES[vehicle], label=common.LABELS[vehicle])
            ax.set(title=f"{ground.replace('_', ' ')}, R = {radius:g} m", xlabel="speed V [m/s]",
                   ylabel="skid-steering input σ [-]")
            ax.legend(fontsize=6)
    fig.suptitle("Skid steerers on firm and soft ground: the steering input a constant radius needs")
    common.save(fig, out / "soft_ground_steering.png")

    fig, axes = common.figure(1, len(GROUNDS), size=(3.6, 3.4))
    for col, ground in enumerate(GROUNDS):
        ax = axes[0, col]
        for vehicle in common.VEHICLES:
            pts = [r for r in traction_rows if r["vehicle"] == vehicle and r["ground"] == ground]
            weight = common.thesis(vehicle).weight
            ax.plot([r["slip"] for r in pts], [r["drawbar_pull"] / weight for r in pts], color=common.COLOURS[vehicle],
                    linestyle=common.STYLES[vehicle], label=common.LABELS[vehicle])
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set(title=ground.replace("_", " "), xlabel="slip i [-]", ylabel="drawbar pull / weight [-]")
        ax.legend(fontsize=6)
    fig.suptitle("Straight-line traction under the static loads")
    common.save(fig, out / "soft_ground_traction.png")

    fig, axes = common.figure(1, len(GROUNDS), size=(3.6, 3.4))
    for col, ground in enumerate(GROUNDS):
        ax = axes[0, col]
        for vehicle in common.SKID:
            pts = [r for r in turn_rows if r["vehicle"] == vehicle and r["ground"] == ground and r["radius"] == 15.0
                   and r["success"]]
            ax.plot([r["speed"] for r in pts], [r["torque_right"] / 1e3 for r in pts], color=common.COLOURS[vehicle],
                    linestyle=common.STYLES[vehicle], label=f"{common.LABELS[vehicle]} outer")
            ax.plot([r["speed"] for r in pts], [r["torque_left"] / 1e3 for r in pts], color=common.COLOURS[vehicle],
                    linestyle=common.STYLES[vehicle], alpha=0.45)
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set(title=f"{ground.replace('_', ' ')}, R = 15 m", xlabel="speed V [m/s]",
               ylabel="sprocket torque [kN m] (faint: inner)")
        ax.legend(fontsize=6)
    fig.suptitle("Sprocket (wheel) torques on a 15 m left turn: outer (right) side, inner (left) side faint")
    common.save(fig, out / "soft_ground_torques_15m.png")


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
