"""The powertrain against the thesis's model: envelopes, power-limited speeds, braked against
regenerative steering, top speeds and gradeability (``python -m handling_analysis.powertrain --out DIR [--quick]``).

For the five vehicles with their shipped powertrains and the ASWV's steering lock (and the thesis's
rigid load transfer, so that the powertrain's effect stands alone: :func:`powered`) and as the
thesis models them (:func:`analysis.common.thesis`):

1. the tightest steady radius per speed (``handling limits``) and what limits it;
2. the highest steady speed on 15 m and 100 m, and whether the powertrain limits it;
3. for the tracked vehicles on 15 m and 30 m, the engine power a regenerative and a braked
   (clutch-and-brake) steering drive need for the same steady state, and the power the brake wastes;
4. the top speed and the gradeability at 2, 5 and 10 m/s (``handling performance``).

Writes ``powertrain_envelope.csv``, ``powertrain_steering.csv``, ``powertrain_envelope.png`` and
``powertrain_summary.json``.
"""

from __future__ import annotations

import dataclasses
import math

from handling import load_vehicle
from handling.limits import limits
from handling.limits.performance import performance
from handling.trim import Trimmer

from . import common

ENVELOPE_COLUMNS = ["vehicle", "powertrain", "speed", "tightest_radius", "sideslip", "engine_power", "limited_by"]
STEERING_COLUMNS = ["vehicle", "radius", "speed", "power_inner", "power_outer", "engine_regenerative",
                    "engine_braked", "brake_power", "braked_reason"]


def speeds(quick: bool) -> list[float]:
    return [1.0, 5.0, 12.0] if quick else [1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 12.0, 15.0, 18.0]


def powered(name: str):
    """The shipped vehicle with its powertrain and steering lock, on the thesis's rigid load transfer
    (the roll model's own study is :mod:`analysis.rollover`)."""
    return load_vehicle(name).without_suspension()


def braked(name: str):
    """The shipped tracked vehicle with a clutch-and-brake steering drive of the same rating."""
    vehicle = powered(name)
    drive = dataclasses.replace(vehicle.powertrain, steering_drive="braked", steering_efficiency=None)
    return dataclasses.replace(vehicle, name=f"{vehicle.name} braked", powertrain=drive)


def _envelopes(quick: bool) -> tuple[list, dict]:
    rows, summary = [], {}
    for name in common.VEHICLES:
        summary[name] = {}
        for label, vehicle in (("shipped", powered(name)), ("thesis", common.thesis(name))):
            points = limits(vehicle, speeds=speeds(quick)).points
            summary[name][label] = [{"speed": p.speed, "radius": abs(p.radius), "sideslip": p.sideslip,
                                     "limited_by": p.limited_by} for p in points if p.success]
            rows += [{"vehicle": name, "powertrain": int(label == "shipped"), "speed": p.speed,
                      "tightest_radius": abs(p.radius), "sideslip": p.sideslip,
                      "engine_power": None if math.isnan(p.engine_power) else p.engine_power,
                      "limited_by": p.limited_by} for p in points if p.success]
            on = limits(vehicle, radii=[15.0, 100.0]).points
            summary[name][label + "_on"] = {f"{r:g}m": {"speed": p.speed, "limited_by": p.limited_by}
                                            for r, p in zip((15, 100), on) if p.success}
    return rows, summary


def _steering(quick: bool) -> tuple[list, dict]:
    rows, summary = [], {}
    cases = [(15.0, 3.0), (30.0, 5.0)] if quick else [(15.0, 2.0), (15.0, 4.0), (30.0, 3.0), (30.0, 6.0)]
    for name in common.TRACKED:
        regen, brake = Trimmer(powered(name)), Trimmer(braked(name))
        for radius, speed in cases:
            a, b = regen.solve(radius=radius, speed=speed), brake.solve(radius=radius, speed=speed)
            if not a.success:
                continue
            out_a, out_b = a.outputs, (b.outputs if b.success else {})
            rows.append({"vehicle": name, "radius": radius, "speed": speed, "power_inner": out_a["power_left"],
                         "power_outer": out_a["power_right"], "engine_regenerative": out_a["engine_power"],
                         "engine_braked": out_b.get("engine_power"), "brake_power": out_b.get("steering_drive_power"),
                         "braked_reason": b.reason})
        summary[name] = [r for r in rows if r["vehicle"] == name]
    return rows, summary


def _straight(quick: bool) -> dict:
    out = {}
    for name in common.VEHICLES:
        top = limits(powered(name), radii=[math.inf]).points[0]
        result = performance(powered(name), [2.0, 5.0, 10.0], gradeability=True)
        out[name] = {"top_speed": top.speed, "top_limited_by": top.limited_by,
                     "gradeability": {f"{v:g}": (None if math.isnan(g) else g)
                                      for v, g in zip(result.speed, result.gradeability)},
                     "grade_limited_by": dict(zip((f"{v:g}" for v in result.speed), result.grade_limited_by))}
    return out


def run(out, quick: bool = False) -> dict:
    envelope, summary = _envelopes(quick)
    steering, steering_summary = _steering(quick)
    data = {"envelopes": summary, "steering": steering_summary, "straight": _straight(quick)}
    common.write_csv(out / "powertrain_envelope.csv", ENVELOPE_COLUMNS, envelope)
    common.write_csv(out / "powertrain_steering.csv", STEERING_COLUMNS, steering)
    fig, axes = common.figure(1, 2, size=(6.0, 4.2))
    for ax, label in zip(axes[0], ("thesis", "shipped")):
        for name in common.VEHICLES:
            pts = summary[name][label]
            ax.plot([p["speed"] for p in pts], [p["radius"] for p in pts], marker="o", markersize=3,
                    color=common.COLOURS[name], linestyle=common.STYLES[name], label=common.LABELS[name])
        ax.set(xlabel="speed V [m/s]", ylabel="tightest steady radius [m]", yscale="log",
               title="the thesis's model" if label == "thesis" else "with the powertrain and steering lock")
        ax.legend(fontsize=8)
    common.save(fig, out / "powertrain_envelope.png")
    common.write_summary(out, "powertrain", data)
    return data


if __name__ == "__main__":
    raise SystemExit(common.study_main(run, __doc__))
