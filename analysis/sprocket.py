"""Sprocket torques, lateral coefficient of friction and drive powers of the tracked vehicles
(thesis Figs 52–53, and the question of its Fig. 1: what the drive motors must deliver).

For every tracked vehicle and several speeds, about 100 turn radii (steady-state trims):
inner and outer sprocket torque T = r_s ΣF_x of that side, the lateral coefficient of friction
μ_t = 4 M_T/(W L) (Wong; thesis 2.8 printed inverted), and the powers P = ΣF_x V_track of each
side, with the steering power (F_o − F_i)(V_o − V_i)/2, the part of P_o + P_i that a steering
drive must carry between the sides (P_o + P_i = 2 F̄ V̄ + (F_o − F_i)(V_o − V_i)/2). The radius
below which the inner sprocket brakes is bisected between the grid's radii that bracket it (to
:data:`BRAKE_TOLERANCE`), not read off the grid.

``python -m handling_analysis.sprocket --out DIR [--quick]`` writes ``sprocket.csv``, ``sprocket_torque.png``,
``sprocket_friction.png``, ``sprocket_power.png`` and ``sprocket_summary.json``.
"""

from __future__ import annotations

import math

import numpy as np

from handling.trim import Trimmer

from . import common

#: the bisection of the radius below which the inner sprocket brakes stops within this, m
BRAKE_TOLERANCE = 0.01

COLUMNS = ["vehicle", "speed", "radius", "success", "lateral_acceleration", "torque_inner", "torque_outer",
           "lateral_friction_coefficient", "turning_moment", "power_inner", "power_outer", "steering_power",
           "track_speed_inner", "track_speed_outer"]


def grid(quick: bool):
    radii = list(np.geomspace(10.0, 1000.0, 12 if quick else 100))
    speeds = [2.0, 5.0] if quick else [2.0, 5.0, 8.0, 10.0]
    return radii, speeds


def run(out, quick: bool = False) -> dict:
    radii, speeds = grid(quick)
    rows, summary = [], {}
    for vehicle in common.TRACKED:
        trimmer = Trimmer(common.thesis(vehicle))
        r_s = trimmer.vehicle.axles.rolling_radius
        # outer loop speed, inner loop radius from large to small (warm start towards tight turns)
        results = trimmer.sweep(speed=speeds, radius=sorted(radii, reverse=True), progress=False)
        for res in results:
            row = {"vehicle": vehicle, "speed": res.spec["speed"], "radius": res.spec["radius"],
                   "success": int(res.success)}
            if res.success:
                out_ = res.outputs
                # a left turn: the left side is inside
                f_i, f_o = out_["torque_left"] / r_s, out_["torque_right"] / r_s
                v_i, v_o = res.inputs["track_speed_left"], res.inputs["track_speed_right"]
                row.update(lateral_acceleration=res.lateral_acceleration, torque_inner=out_["torque_left"],
                           torque_outer=out_["torque_right"],
                           lateral_friction_coefficient=out_["lateral_friction_coefficient"],
                           turning_moment=out_["turning_moment"], power_inner=out_["power_left"],
                           power_outer=out_["power_right"], steering_power=(f_o - f_i) * (v_o - v_i) / 2,
                           track_speed_inner=v_i, track_speed_outer=v_o)
            rows.append(row)
        summary[vehicle] = _summarise(rows, vehicle, speeds)
        for speed in speeds:
            if str(speed) in summary[vehicle]:
                summary[vehicle][str(speed)]["inner_brakes_below_radius"] = brake_radius(
                    trimmer, speed, [r for r in rows if r["vehicle"] == vehicle and r["speed"] == speed])
    common.write_csv(out / "sprocket.csv", COLUMNS, rows)
    _plots(out, rows, speeds)
    common.write_summary(out, "sprocket", summary)
    return summary


def inner_torque(trimmer: Trimmer, radius: float, speed: float) -> float:
    """The inner (left) sprocket torque of the left turn (radius, speed), N m (a verified trim)."""
    return trimmer.solve(radius=radius, speed=speed).check().outputs["torque_left"]


def brake_radius(trimmer: Trimmer, speed: float, rows: list[dict], tolerance: float = BRAKE_TOLERANCE):
    """The radius below which the inner sprocket brakes (its torque < 0), m, or None.

    Bisection between the largest grid radius of ``rows`` (one vehicle, one speed) where the inner
    torque is negative and the next larger one solved, until they are within ``tolerance``; the
    returned radius is the middle of that last bracket. Without a larger solved radius (braking
    over the whole grid) the largest braking one is returned.
    """
    solved = sorted((r for r in rows if r["success"]), key=lambda r: r["radius"])
    braking = [k for k, r in enumerate(solved) if r["torque_inner"] < 0]
    if not braking:
        return None
    k = braking[-1]
    if k + 1 == len(solved):
        return solved[k]["radius"]
    low, high = solved[k]["radius"], solved[k + 1]["radius"]  # brakes at low, drives at high
    while high - low > tolerance:
        middle = 0.5 * (low + high)
        if inner_torque(trimmer, middle, speed) < 0:
            low = middle
        else:
            high = middle
    return 0.5 * (low + high)


def _nearest(rows, radius):
    return min(rows, key=lambda r: abs(math.log(r["radius"] / radius)))


def _summarise(rows, vehicle, speeds) -> dict:
    result = {}
    for speed in speeds:
        pts = sorted((r for r in rows if r["vehicle"] == vehicle and r["speed"] == speed and r["success"]),
                     key=lambda r: r["radius"])
        if not pts:
            continue
        tight, wide = pts[0], pts[-1]
        at15 = _nearest(pts, 15.0)
        mu = [r["lateral_friction_coefficient"] for r in pts]
        result[str(speed)] = {
            "smallest_radius_solved": tight["radius"],
            "outer_torque_tight": tight["torque_outer"], "outer_torque_wide": wide["torque_outer"],
            "inner_torque_near_15m": at15["torque_inner"], "radius_near_15m": at15["radius"],
            "inner_to_outer_at_1000m": wide["torque_inner"] / wide["torque_outer"],
            "torque_difference_at_1000m_relative": (wide["torque_outer"] - wide["torque_inner"])
            / (0.5 * (wide["torque_outer"] + wide["torque_inner"])),
            "inner_brakes_below_radius": None,  # bisected in run (brake_radius)
            "mu_t_tight": mu[0], "mu_t_wide": mu[-1],
            "mu_t_monotone_falling_with_radius": all(b <= a + 1e-12 for a, b in zip(mu, mu[1:])),
            "mu_t_at_50m": _nearest(pts, 50.0)["lateral_friction_coefficient"],
            "max_steering_power": max(r["steering_power"] for r in pts),
            "max_outer_power": max(r["power_outer"] for r in pts),
        }
    mus = [result[str(s)]["mu_t_at_50m"] for s in speeds if str(s) in result]
    result["mu_t_at_50m_falls_with_speed"] = all(b < a for a, b in zip(mus, mus[1:]))
    return result


def _plots(out, rows, speeds):
    markers = dict(zip(speeds, ("-", "--", "-.", ":")))
    fig, axes = common.figure(1, 3, size=(5.0, 3.8))
    for ax, vehicle in zip(axes.ravel(), common.TRACKED):
        for speed in speeds:
            pts = sorted((r for r in rows if r["vehicle"] == vehicle and r["speed"] == speed and r["success"]),
                         key=lambda r: r["radius"])
            x = [r["radius"] for r in pts]
            ax.plot(x, [r["torque_outer"] / 1e3 for r in pts], color=common.COLOURS[vehicle],
                    linestyle=markers[speed], label=f"outer, {speed:g} m/s")
            ax.plot(x, [r["torque_inner"] / 1e3 for r in pts], color="0.4", linestyle=markers[speed],
                    label=f"inner, {speed:g} m/s")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set(title=common.LABELS[vehicle], xscale="log", xlabel="turn radius R [m]",
               ylabel="sprocket torque [kN m]")
        ax.legend(fontsize=6)
    common.save(fig, out / "sprocket_torque.png")
    fig, axes = common.figure(1, 1)
    ax = axes[0, 0]
    for vehicle in common.TRACKED:
        for speed in speeds:
            pts = sorted((r for r in rows if r["vehicle"] == vehicle and r["speed"] == speed and r["success"]),
                         key=lambda r: r["radius"])
            ax.plot([r["radius"] for r in pts], [r["lateral_friction_coefficient"] for r in pts],
                    color=common.COLOURS[vehicle], linestyle=markers[speed],
                    label=f"{common.LABELS[vehicle]}, {speed:g} m/s")
    ax.set(xscale="log", xlabel="turn radius R [m]", ylabel="lateral coefficient of friction μ_t [-]",
           title="μ_t = 4 M_T / (W L)")
    ax.legend(fontsize=6, ncol=2)
    common.save(fig, out / "sprocket_friction.png")
    fig, axes = common.figure(1, len(speeds), size=(4.5, 3.8))
    for ax, speed in zip(axes.ravel(), speeds):
        for vehicle in common.TRACKED:
            pts = sorted((r for r in rows if r["vehicle"] == vehicle and r["speed"] == speed and r["success"]),
                         key=lambda r: r["lateral_acceleration"])
            a = [r["lateral_acceleration"] for r in pts]
            colour = common.COLOURS[vehicle]
            ax.plot(a, [r["power_outer"] / 1e3 for r in pts], color=colour, label=f"{common.LABELS[vehicle]} outer")
            ax.plot(a, [r["power_inner"] / 1e3 for r in pts], color=colour, linestyle="--", label="inner")
            ax.plot(a, [r["steering_power"] / 1e3 for r in pts], color=colour, linestyle=":", label="steering")
        ax.axhline(0.0, color="k", lw=0.6)
        ax.set(title=f"V = {speed:g} m/s", xlabel="lateral acceleration a_y [m/s²]", ylabel="power [kW]")
        ax.legend(fontsize=6)
    common.save(fig, out / "sprocket_power.png")


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
