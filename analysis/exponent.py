"""The ASWV with shape exponents 12 / 10.7 / 9.4 on axles 1 / 2 / 3 (thesis Fig. 50).

The thesis reports that this ASWV oversteers up to 15 m/s. Here: the radius and curvature
gains at δ = 0.1 rad from 1 to 20 m/s (as :mod:`analysis.gains`), and the steer angle needed
for a 100 m turn against speed, for the default exponents and for 12 / 10.7 / 9.4.

``python -m handling_analysis.exponent --out DIR [--quick]`` writes ``exponent.csv``, ``exponent.png``,
``exponent_radius.csv`` and ``exponent_summary.json``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


from handling.trim import Trimmer

from . import common, gains

SHAPES = (12.0, 10.7, 9.4)


def variant():
    vehicle = common.thesis("aswv")
    return dataclasses.replace(vehicle, name="ASWV 12/10.7/9.4",
                               ground=dataclasses.replace(vehicle.ground, shape=SHAPES))


def run(out, quick: bool = False) -> dict:
    vehicles = {"aswv": common.thesis("aswv"), "aswv_12_10.7_9.4": variant()}
    gain_summary = gains.run(out, quick, vehicles=list(vehicles), label="exponent", vehicle_objects=vehicles)
    rows, radius_summary = [], {}
    speeds = [1.0, 5.0, 10.0, 15.0, 20.0] if quick else list(np.arange(1.0, 20.01, 1.0))
    for name, vehicle in vehicles.items():
        results = Trimmer(vehicle).sweep(radius=[100.0], speed=speeds, progress=False)
        solved = [r for r in results if r.success]
        for res in results:
            rows.append({"vehicle": name, "radius": 100.0, "speed": res.spec["speed"], "success": int(res.success),
                         "steer_angle_deg": math.degrees(res.steering_input) if res.success else ""})
        delta = [math.degrees(r.steering_input) for r in solved]
        falling_until = None
        for a, b, res in zip(delta, delta[1:], solved[1:]):
            if b < a:
                falling_until = res.spec["speed"]
            else:
                break
        radius_summary[name] = {"delta_low_deg": delta[0], "delta_high_deg": delta[-1],
                                "delta_falls_until_speed": falling_until}
    common.write_csv(out / "exponent_radius.csv", ["vehicle", "radius", "speed", "success", "steer_angle_deg"], rows)
    summary = {"gains": gain_summary, "radius_100m": radius_summary,
               "oversteer_until_speed": _oversteer_until(out / "exponent.csv")}
    common.write_summary(out, "exponent", summary)
    return summary


def _oversteer_until(path) -> float | None:
    """Highest speed input up to which the variant's curvature gain keeps rising (oversteer)."""
    import csv
    rows = [r for r in csv.DictReader(open(path)) if r["vehicle"] == "aswv_12_10.7_9.4" and r["success"] == "1"]
    gains_ = [float(r["curvature_gain"]) for r in rows]
    until = None
    for k in range(1, len(gains_)):
        if gains_[k] > gains_[k - 1]:
            until = float(rows[k]["speed_input"])
        else:
            break
    return until


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
