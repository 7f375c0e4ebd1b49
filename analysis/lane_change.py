"""The five vehicles through the ISO 3888 lane changes, in closed loop, with two drivers.

For ISO 3888-2 (obstacle avoidance) and ISO 3888-1 (double lane change), scaled with each
vehicle's overall width, and each driver — the preview driver (``preview``, pure pursuit on the
linear model) and the optimal driver (the model-predictive driver with the whole course as its
horizon, within the same steering limits) — the highest entry speed at which the course is passed
(every speed of ``SCAN`` simulated, since passing need not be monotone in speed, then bisection
above the highest that passes), the path at that speed, and what limits it just above: the share
of the time the steering rate is at its limit, the steering input against its limit, the largest
use of friction at the front axle and the largest longitudinal slip of any contact (the one
nearest its limit, if within 10 % of it; else the driver's tracking limits it).

``python -m handling_analysis.lane_change --out DIR [--quick]`` writes ``lane_change.csv``,
``lane_change_paths.png`` and ``lane_change_summary.json`` (``--quick``: the ASWV and the 8RWTV,
the preview driver on both courses, the optimal driver on ISO 3888-1).
"""

from __future__ import annotations


import numpy as np

from handling.simulate import courses
from handling.simulate.closed_loop import find_max_speed, follow
from handling.simulate.driver import load_driver
from handling.simulate.optimal import find_max_speed_optimal, optimal_run
from handling.trim.acceptance import force_limits
from handling.trim.options import TrimOptions


from . import common

COURSES = {"iso3888-2": courses.iso3888_2, "iso3888-1": courses.iso3888_1}
#: entry speeds every search tries first (passing need not be monotone in speed), m/s
SCAN = (2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0, 17.0, 20.0, 24.0)
COLUMNS = ["vehicle", "course", "driver", "max_speed", "rate_limited_share", "steering_share", "front_friction",
           "largest_slip", "limited_by"]


def _limits(vehicle, run) -> dict:
    """How close a run came to each limit (shares of the limit, 1 = at it)."""
    kind = vehicle.steering_kind
    driver = load_driver("preview")
    rate = driver.steering_rate_limit(kind)
    limit = kind.steering_limit(TrimOptions().max_steer_angle)
    steering = run.outputs["steering_input"]
    slope = np.abs(np.gradient(steering, run.t)) if len(run.t) > 2 else np.zeros(1)
    capacity = force_limits(vehicle)[0]
    front = max(float(np.max(np.hypot(run.outputs[f"Fx_1{s}"], run.outputs[f"Fy_1{s}"])
                             / np.maximum(capacity * run.outputs[f"Fz_1{s}"], 1e-9))) for s in "LR")
    slip = max(float(np.max(np.abs(run.outputs[f"sx_{c}"]))) for c in run.contact_names)
    shares = {"rate_limited_share": float(np.mean(slope >= 0.98 * rate)),
              "steering_share": float(np.max(np.abs(steering)) / limit), "front_friction": front,
              "largest_slip": slip}
    candidates = {"steering rate": shares["rate_limited_share"] * 4, "steering range": shares["steering_share"],
                  "front axle friction": front, "track or wheel slip": slip / 0.5}
    name = max(candidates, key=candidates.get)
    shares["limited_by"] = name if candidates[name] >= 0.9 else "tracking (no input or friction limit reached)"
    return shares


def run(out, quick: bool = False) -> dict:
    names = ["aswv", "8rwtv"] if quick else common.VEHICLES
    rows, summary, paths = [], {}, {}
    for name in common.progress(names, "lane changes"):
        vehicle = common.thesis(name)
        for course_name, build in COURSES.items():
            course = build(vehicle.hull.overall_width)
            drivers = ["preview"] + (["optimal"] if not quick or course_name == "iso3888-1" else [])
            for driver in drivers:
                if driver == "preview":
                    found = find_max_speed(vehicle, course, tolerance=0.25 if quick else 0.1, scan=SCAN)
                else:
                    found = find_max_speed_optimal(vehicle, course, tolerance=0.5 if quick else 0.25, scan=SCAN)
                top = found["max_speed"]
                entry = {"max_speed": top, "tried": found["tried"], "at_bound": found["at_bound"]}
                if top is not None and not found["at_bound"]:
                    above = top + 0.5
                    failing = follow(vehicle, course, above) if driver == "preview" else optimal_run(vehicle, course,
                                                                                                     above, continuation=False)
                    entry.update(_limits(vehicle, failing))
                    paths[(name, course_name, driver)] = (found["run"].states["X"], found["run"].states["Y"])
                elif top is not None:
                    entry["limited_by"] = f"none found: it passes at the highest speed tried, {top:g} m/s"
                    paths[(name, course_name, driver)] = (found["run"].states["X"], found["run"].states["Y"])
                else:
                    entry.update(_limits(vehicle, found["run"]), limited_by="no speed tried passes")
                summary.setdefault(name, {}).setdefault(course_name, {})[driver] = entry
                rows.append({"vehicle": name, "course": course_name, "driver": driver,
                             **{k: entry.get(k) for k in COLUMNS[3:]}})
    common.write_csv(out / "lane_change.csv", COLUMNS, rows)
    fig, axes = common.figure(len(COURSES), 1, size=(11.0, 3.4))
    for ax, (course_name, build) in zip(axes[:, 0], COURSES.items()):
        course = build(max(common.thesis(n).hull.overall_width for n in names))
        for lane in course.lanes:
            for y in (lane.right, lane.left):
                ax.plot([lane.start, lane.end], [y, y], color="tab:orange", linewidth=1.2)
        for (name, cname, driver), (X, Y) in paths.items():
            if cname == course_name:
                shown = X <= course.lanes[-1].end + 10.0  # the course ends at its last lane
                X, Y = X[shown], Y[shown]
                ax.plot(X, Y, color=common.COLOURS[name], linestyle="-" if driver == "preview" else "--",
                        label=f"{common.LABELS[name]} {driver} "
                              f"{summary[name][cname][driver]['max_speed']:.1f} m/s")
        ax.set_title(f"{course.name} (lanes for the widest vehicle) — at each driver's highest passing speed",
                     fontsize=9)
        ax.set_xlabel("X [m]")
        ax.set_ylabel("Y [m]")
        if any(cname == course_name for _, cname, _ in paths):
            ax.legend(fontsize=7, ncol=2)
    common.save(fig, out / "lane_change_paths.png")
    common.write_summary(out, "lane_change", summary)
    return summary


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
