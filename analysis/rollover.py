"""Rollover against the ground's limit: the five vehicles on their shipped suspensions in roll over CG
height and speed, on level ground and on a 30 % side slope, and the effect of the ASWV's front/rear
roll-stiffness share on its understeer (``python -m handling_analysis.rollover --out DIR [--quick]``).

For every vehicle (shipped suspension, no powertrain: the ground and the roll model alone):

1. the static rollover threshold (in g, from a slow straight trim on level ground) beside the static
   stability factor t/(2h), over the CG height;
2. the tightest steady turn per speed (``handling limits``) and what ends it — the ground
   (``friction``, ``wheel_spin``, ``wrong_direction``) or ``rollover`` — on level ground and on a
   30 % side slope (16.7°, the left side higher) turning uphill (left: the slope's gravity adds to
   the outward force) and downhill (right), with the load transfer ratio at the limit;
3. the ASWV with a 1.2e6 N m/rad anti-roll stiffness shared between its front and rear axle: the
   understeer (the stability factor K at 60 m and 10 m/s) and the steer angle of a 60 m turn at
   12 m/s against the front share, on firm ground and on dry sand.

Writes ``rollover_threshold.csv``, ``rollover_limits.csv``, ``rollover_share.csv``,
``rollover.png`` and ``rollover_summary.json``.
"""

from __future__ import annotations

import dataclasses
import math

from handling import load_vehicle
from handling.limits import limits
from handling.stability import StabilityAnalyser
from handling.trim import Trimmer
from handling.vehicle import with_terrain

from . import common

THRESHOLD_COLUMNS = ["vehicle", "cg_height", "rollover_threshold", "static_stability_factor"]
LIMIT_COLUMNS = ["vehicle", "cg_height", "slope", "direction", "speed", "tightest_radius", "lateral_acceleration",
                 "load_transfer_ratio", "limited_by"]
SHARE_COLUMNS = ["ground", "front_share", "stability_factor", "steer_angle", "roll_angle"]
#: the side slope of the study: 30 %
SLOPE = math.atan(0.30)
#: the ASWV's anti-roll stiffness shared between its front and rear axle, N m/rad
BAR = 1.2e6


def heights(quick: bool) -> list[float]:
    return [0.9, 1.5, 2.1] if quick else [0.9, 1.1, 1.3, 1.5, 1.7, 1.9, 2.1]


def speeds(quick: bool) -> list[float]:
    return [5.0, 12.0] if quick else [5.0, 8.0, 12.0, 16.0]


def rolling(name: str, cg_height: float | None = None, slope: float = 0.0):
    """The shipped vehicle without its powertrain (its suspension in roll kept), with a CG height
    and a cross slope."""
    vehicle = load_vehicle(name).without_powertrain()
    hull = vehicle.hull if cg_height is None else dataclasses.replace(vehicle.hull, cg_height=cg_height)
    return dataclasses.replace(vehicle, hull=hull,
                               environment=dataclasses.replace(vehicle.environment, cross_slope=slope))


def _thresholds(quick: bool) -> list[dict]:
    rows = []
    for name in common.VEHICLES:
        for h in heights(quick):
            out = Trimmer(rolling(name, h)).solve(radius=math.inf, speed=1.0).check().outputs
            rows.append({"vehicle": name, "cg_height": h, "rollover_threshold": out["rollover_threshold"],
                         "static_stability_factor": out["static_stability_factor"]})
    return rows


def _limits(quick: bool) -> list[dict]:
    rows = []
    for name in common.VEHICLES:
        for h in heights(quick):
            for slope, direction in ((0.0, "left"), (SLOPE, "left"), (SLOPE, "right")):
                for p in limits(rolling(name, h, slope), speeds=speeds(quick), direction=direction).points:
                    rows.append({"vehicle": name, "cg_height": h, "slope": slope, "direction": direction,
                                 "speed": p.speed, "tightest_radius": abs(p.radius) if p.success else None,
                                 "lateral_acceleration": abs(p.lateral_acceleration) if p.success else None,
                                 "load_transfer_ratio": abs(p.load_transfer_ratio) if p.success else None,
                                 "limited_by": p.limited_by if p.success else "none"})
    return rows


def shared(front: float, ground: str):
    """The ASWV with :data:`BAR` shared ``front`` : 1 − ``front`` between axles 1 and 3."""
    vehicle = rolling("aswv")
    suspension = dataclasses.replace(vehicle.suspension, anti_roll_stiffness=(front * BAR, 0.0, (1 - front) * BAR))
    vehicle = dataclasses.replace(vehicle, suspension=suspension)
    return vehicle if ground == "firm" else with_terrain(vehicle, ground)


def _share(quick: bool) -> list[dict]:
    rows = []
    fronts = [0.0, 0.5, 1.0] if quick else [0.0, 0.25, 0.5, 0.75, 1.0]
    for ground in ("firm", "dry_sand"):
        for front in fronts:
            vehicle = shared(front, ground)
            stability = StabilityAnalyser(vehicle).at_trim(radius=60.0, speed=10.0, sensitivities=False)
            trim = Trimmer(vehicle).solve(radius=60.0, speed=12.0)
            rows.append({"ground": ground, "front_share": front, "stability_factor": stability.stability_factor,
                         "steer_angle": trim.steering_input if trim.success else None,
                         "roll_angle": trim.outputs["roll_angle"] if trim.success else None})
    return rows


def _summary(thresholds: list, limit_rows: list, share: list, quick: bool) -> dict:
    first = {}
    for name in common.VEHICLES:
        first[name] = {}
        for slope, direction, label in ((0.0, "left", "level"), (SLOPE, "left", "uphill"),
                                        (SLOPE, "right", "downhill")):
            rows = [r for r in limit_rows if r["vehicle"] == name and r["slope"] == slope
                    and r["direction"] == direction]
            rolls = sorted({r["cg_height"] for r in rows if r["limited_by"] == "rollover"})
            first[name][label] = {"rollover_points": sum(r["limited_by"] == "rollover" for r in rows),
                                  "points": len(rows), "lowest_cg_rolling_over": rolls[0] if rolls else None}
    ratio = {name: [r["rollover_threshold"] / r["static_stability_factor"] for r in thresholds if r["vehicle"] == name]
             for name in common.VEHICLES}
    spread = {}
    for ground in ("firm", "dry_sand"):
        rows = [r for r in share if r["ground"] == ground]
        ks = [r["stability_factor"] for r in rows]
        spread[ground] = {"front_share": [r["front_share"] for r in rows], "stability_factor": ks,
                          "change": (ks[-1] - ks[0]) / abs(ks[0]) if ks[0] else None}
    return {"quick": quick, "slope": SLOPE, "heights": heights(quick), "speeds": speeds(quick),
            "threshold_over_ssf": {name: [min(v), max(v)] for name, v in ratio.items()},
            "thresholds": thresholds, "first": first, "share": spread}


def run(out, quick: bool = False) -> dict:
    thresholds, limit_rows, share = _thresholds(quick), _limits(quick), _share(quick)
    common.write_csv(out / "rollover_threshold.csv", THRESHOLD_COLUMNS, thresholds)
    common.write_csv(out / "rollover_limits.csv", LIMIT_COLUMNS, limit_rows)
    common.write_csv(out / "rollover_share.csv", SHARE_COLUMNS, share)
    data = _summary(thresholds, limit_rows, share, quick)
    fig, axes = common.figure(1, 2, size=(6.0, 4.2))
    left, right = axes[0]
    for name in common.VEHICLES:
        rows = [r for r in thresholds if r["vehicle"] == name]
        left.plot([r["cg_height"] for r in rows], [r["rollover_threshold"] for r in rows], marker="o", markersize=3,
                  color=common.COLOURS[name], linestyle=common.STYLES[name], label=common.LABELS[name])
    rows = [r for r in thresholds if r["vehicle"] == "aswv"]
    left.plot([r["cg_height"] for r in rows], [r["static_stability_factor"] for r in rows], color="0.4",
              linestyle=":", label="t/(2h), rigid")
    left.axhline(0.94 * 0.8, color="0.6", linewidth=1, label="the ground's 0.75 g")
    left.set(xlabel="CG height h [m]", ylabel="static rollover threshold [g]", title="rollover threshold, level ground")
    left.legend(fontsize=8)
    for ground, marker in (("firm", "o"), ("dry_sand", "s")):
        rows = [r for r in share if r["ground"] == ground]
        right.plot([r["front_share"] for r in rows], [r["stability_factor"] for r in rows], marker=marker,
                   color=common.COLOURS["aswv"], linestyle="-" if ground == "firm" else "--", label=ground)
    right.set(xlabel="front share of the anti-roll stiffness [-]", ylabel="stability factor K [s²/m²]",
              title="ASWV, 60 m at 10 m/s")
    right.legend(fontsize=8)
    common.save(fig, out / "rollover.png")
    common.write_summary(out, "rollover", data)
    return data


if __name__ == "__main__":
    raise SystemExit(common.study_main(run, __doc__))
