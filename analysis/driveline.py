"""What the driveline does to the ASWV: locked (one peripheral speed for every wheel, the
thesis's ASWV) against an open differential on each axle (equal torque left and right).

Two questions, both from verified steady states (:mod:`handling.trim`, :mod:`handling.stability`):

*Understeer.* The steer angle needed on R = 100 m and 1000 m against speed, the understeer
gradient dδ/da_y along each radius (ISO 4138; exact, from the implicit-function theorem on the
trims, with the speed-dependent resistances held — :class:`handling.stability.ConstantRadiusSweep`),
and the classification at each point: from the trims (the gradient's static-margin equivalent)
and from the linear criteria at the trim (Bayar's S = Σ x_i C_i with the numeric stiffnesses).
:mod:`handling.stability` puts the trim gradient on the static-margin scale with
Q_eff = Q + C_x t²/2, the yaw damping of imposed wheel speeds; an open differential has no
such damping, so this study also gives the margin with the driveline's own yaw stiffness
(Q_eff locked, Q open; docs/design.md §6): ``static_margin_driveline``.

*Tightest radius.* At each speed, the smallest radius of a stable steady state: a
constant-speed sweep of the steer angle up to the trim's 60° validity limit, refined at the
curvature maximum (:func:`tightest_turn`), with what limits it. For comparison, the nearest
steady state that a trim's continuation in curvature reaches from straight driving
(``TrimResult.closest`` of a trim asked for a radius just inside the friction bound), and
whether it is stable: beyond a fold in δ that path runs onto unstable drifting states.

``python -m handling_analysis.driveline --out DIR [--quick]`` writes ``driveline_radius.csv`` (one row
per driveline × radius × speed: :data:`RADIUS_COLUMNS`), ``driveline_tightest.csv`` (one row per
driveline × speed: :data:`TIGHTEST_COLUMNS`), ``driveline_understeer.png``,
``driveline_tightest.png`` and ``driveline_summary.json``.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np


from handling.model.force_laws import LAWS
from handling.stability import StabilityAnalyser, classify

from . import common

DRIVELINES = ("locked", "open")
RADII = [100.0, 1000.0]
#: speeds of the numbers quoted in the summary, m/s
REPORT_SPEEDS = (3.0, 7.0, 10.0, 15.0)
STYLES = {"locked": "-", "open": "--"}
MARKERS = {"locked": "o", "open": "s"}
LABELS = {"locked": "ASWV, locked drive", "open": "ASWV, open differentials"}

RADIUS_COLUMNS = ["driveline", "radius", "speed", "success", "steer_angle", "steer_angle_deg", "lateral_acceleration",
                  "yaw_rate", "sideslip", "wheel_speed", "understeer_gradient_deg", "understeer_gradient_total_deg",
                  "stability_factor_trim", "static_margin_trim", "classification_trim", "static_margin_driveline",
                  "classification_driveline", "static_margin_linear", "classification_linear", "stable",
                  "differential_1", "torque_left", "torque_right", "message"]
TIGHTEST_COLUMNS = ["driveline", "speed", "success", "radius", "steer_angle_deg", "lateral_acceleration", "yaw_rate",
                    "sideslip_deg", "wheel_speed", "max_friction_use", "inner_rear_slip", "limit", "radius_continuation",
                    "steer_continuation_deg", "stable_continuation", "message"]


def vehicles() -> dict:
    """The shipped ASWV (locked) and the same vehicle with open differentials."""
    aswv = common.thesis("aswv")
    return {"locked": aswv, "open": dataclasses.replace(aswv, name="ASWV open", driveline="open")}


def speeds(quick: bool) -> list[float]:
    """Speeds of the constant-radius sweeps, m/s."""
    return [1.0, 3.0, 7.0, 10.0, 15.0] if quick else list(np.arange(1.0, 20.01, 1.0))


def tightest_speeds(quick: bool) -> list[float]:
    """Speeds at which the tightest radius is searched, m/s."""
    return [3.0, 10.0] if quick else [1.0, 2.0, 3.0, 4.0, 5.0, 7.0, 10.0, 12.0, 15.0, 17.5, 20.0]


def _friction_use(trimmer, outputs: dict) -> float:
    """Largest share of its friction limit that any contact uses."""
    law = LAWS[trimmer.vehicle.ground.law]
    use = 0.0
    for name in trimmer.model.contact_names:
        capacity = law.limit(trimmer.vehicle.ground.axle_parameters(int(name[:-1]) - 1)) * outputs[f"Fz_{name}"]
        force = math.hypot(outputs[f"Fx_{name}"], outputs[f"Fy_{name}"])
        use = max(use, force / capacity if capacity > 0 else 1.0)
    return use


def tightest_turn(analyser: StabilityAnalyser, speed: float, step_deg: float = 1.0, refine: int = 8,
                  continuation: bool = True) -> dict:
    """The smallest radius (left turn) of a stable, verified steady state at ``speed``.

    Notes
    -----
    *Steer sweep* (the answer). At constant speed the steer angle is raised from ``step_deg``
    to the trim's validity limit (TrimOptions.max_steer_angle, 60°) in steps of ``step_deg``,
    each trim warm-started from the last, until no steady state follows; every point is
    checked for stability with the exact Jacobian (:meth:`StabilityAnalyser.at_point`). The
    tightest stable point of the sweep is refined by ``refine`` golden-section steps on δ
    between its two neighbours. Its limit is: the steer-angle limit (tightest at 60°), the
    curvature maximum (more steer widens the turn: the front axle saturates), or the end of the
    steady states (no steady state at the next step).

    *Continuation* (for comparison). A trim asked for 0.999 of the friction bound
    V²/R ≤ max_i(|F|/F_z)_max g cos θ follows the curvature from straight driving and returns
    the nearest converged steady state (``TrimResult.closest``). Its path can pass a fold in δ
    onto unstable, large-sideslip states that no constant steer input reaches; its radius and
    stability are reported as ``radius_continuation`` and ``stable_continuation``.
    """
    trimmer = analyser.trimmer
    limit_deg = math.degrees(trimmer.options.max_steer_angle)
    grid = list(np.arange(step_deg, limit_deg + 1e-9, step_deg))
    points, guess, ended = [], None, None
    for delta in grid:
        result = trimmer.solve(guess=guess, steering_input=math.radians(delta), speed=speed)
        if not result.success:
            ended = (delta, result.message)
            break
        guess = np.concatenate([result.x[:3], result.u])
        stable = analyser.at_point(result.x, result.u, trim=result).linearisation.stable
        points.append((delta, result, stable))
    row: dict = {"speed": speed}
    stable_points = [(d, r) for d, r, s in points if s and r.radius > 0]
    if not stable_points:
        row.update(success=0, message=ended[1] if ended else "no stable steady state on the steer sweep")
        return row
    k = min(range(len(stable_points)), key=lambda i: stable_points[i][1].radius)
    delta_best, best = stable_points[k]
    low = stable_points[k - 1][0] if k > 0 else max(delta_best - step_deg, 0.1 * step_deg)
    high = stable_points[k + 1][0] if k + 1 < len(stable_points) else delta_best
    ratio = (math.sqrt(5.0) - 1.0) / 2.0
    warm = np.concatenate([best.x[:3], best.u])

    def radius_at(delta):
        trial = trimmer.solve(guess=warm, steering_input=math.radians(delta), speed=speed)
        if not trial.success or trial.radius <= 0:
            return math.inf, None
        if not analyser.at_point(trial.x, trial.u, trim=trial).linearisation.stable:
            return math.inf, None
        return trial.radius, trial

    if high > low:
        a, b = high - ratio * (high - low), low + ratio * (high - low)
        fa, fb = radius_at(a), radius_at(b)
        for _ in range(refine):
            if fa[0] < fb[0]:
                high, b, fb = b, a, fa
                a = high - ratio * (high - low)
                fa = radius_at(a)
            else:
                low, a, fa = a, b, fb
                b = low + ratio * (high - low)
                fb = radius_at(b)
        for radius, trial in (fa, fb):
            if trial is not None and radius < best.radius:
                best = trial
    steer = math.degrees(best.steering_input)
    if k + 1 == len(stable_points) and ended is None and len(points) == len(grid):
        limit = f"steer-angle limit of the trim ({limit_deg:.0f} deg)"
    elif k + 1 == len(stable_points) and ended is not None:
        limit = f"no steady state beyond: none at {ended[0]:.1f} deg"
    elif k + 1 == len(stable_points):
        limit = "the next steady state of the sweep is unstable"
    else:
        limit = "curvature maximum: more steer widens the turn"
    n = trimmer.vehicle.axle_count
    row.update(success=1, radius=best.radius, steer_angle_deg=steer, lateral_acceleration=best.lateral_acceleration,
               yaw_rate=best.yaw_rate, sideslip_deg=math.degrees(best.sideslip), wheel_speed=best.inputs["wheel_speed"],
               max_friction_use=_friction_use(trimmer, best.outputs), inner_rear_slip=best.outputs[f"sx_{n}L"],
               limit=limit, message=best.message)
    if continuation:
        vehicle = trimmer.vehicle
        law = LAWS[vehicle.ground.law]
        coefficient = max(law.limit(vehicle.ground.axle_parameters(i)) for i in range(n))
        bound = coefficient * vehicle.environment.gravity * math.cos(vehicle.environment.grade)
        first = trimmer.solve(radius=speed ** 2 / (0.999 * bound), speed=speed)
        reached = first if first.success else first.closest
        if reached is not None and reached.success:
            row.update(radius_continuation=reached.radius,
                       steer_continuation_deg=math.degrees(reached.steering_input),
                       stable_continuation=int(analyser.at_point(reached.x, reached.u, trim=reached)
                                               .linearisation.stable))
    return row


def _radius_rows(name: str, analyser: StabilityAnalyser, grid: list[float], refine: int) -> list[dict]:
    vehicle, trimmer = analyser.vehicle, analyser.trimmer
    rows = []
    for radius in RADII:
        sweep = analyser.constant_radius(radius, grid, refine=refine)
        by_speed = {round(p.speed, 9): p for p in sweep.points}
        guess = None
        for speed in grid:
            row = {"driveline": name, "radius": radius, "speed": speed}
            point = by_speed.get(round(speed, 9))
            result = trimmer.solve(guess=guess, radius=radius, speed=speed) if point is not None else None
            if point is None or not result.success:
                row.update(success=0, message=(result.message if result is not None else
                                               sweep.end_message or "no steady state"))
                rows.append(row)
                continue
            guess = np.concatenate([result.x[:3], result.u])
            linear = analyser.at_point(result.x, result.u, trim=result).linear
            # the trim's K on the static-margin scale with this driveline's yaw stiffness
            q_driveline = linear.Q_eff if vehicle.driveline == "locked" else linear.Q
            margin = point.stability_factor_trim * (linear.C * q_driveline - linear.S ** 2) / (
                linear.mass * linear.C * linear.span)
            out = result.outputs
            row.update(success=1, steer_angle=point.steering_input, steer_angle_deg=math.degrees(point.steering_input),
                       lateral_acceleration=point.lateral_acceleration, yaw_rate=point.yaw_rate,
                       sideslip=point.sideslip, wheel_speed=point.mean_speed_input,
                       understeer_gradient_deg=math.degrees(point.gradient),
                       understeer_gradient_total_deg=math.degrees(point.gradient_total),
                       stability_factor_trim=point.stability_factor_trim, static_margin_trim=point.static_margin_trim,
                       classification_trim=point.classification_trim, static_margin_driveline=margin,
                       classification_driveline=classify(margin, analyser.tolerance),
                       static_margin_linear=point.static_margin_linear,
                       classification_linear=point.classification_linear, stable=int(point.stable),
                       differential_1=out.get("differential_1", 0.0), torque_left=out["torque_left"],
                       torque_right=out["torque_right"], message="")
            rows.append(row)
    return rows


def run(out, quick: bool = False) -> dict:
    grid = speeds(quick)
    radius_rows, tightest_rows = [], []
    for name, vehicle in vehicles().items():
        analyser = StabilityAnalyser(vehicle)
        radius_rows += _radius_rows(name, analyser, grid, refine=2 if quick else 6)
        for speed in tightest_speeds(quick):
            row = tightest_turn(analyser, speed, step_deg=4.0 if quick else 1.0, refine=4 if quick else 10)
            tightest_rows.append(dict(row, driveline=name))
    common.write_csv(out / "driveline_radius.csv", RADIUS_COLUMNS, radius_rows)
    common.write_csv(out / "driveline_tightest.csv", TIGHTEST_COLUMNS, tightest_rows)
    _plots(out, radius_rows, tightest_rows)
    summary = _summary(radius_rows, tightest_rows)
    common.write_summary(out, "driveline", summary)
    return summary


def _summary(radius_rows, tightest_rows) -> dict:
    summary = {}
    for name in DRIVELINES:
        entry = {}
        for radius in RADII:
            solved = [r for r in radius_rows if r["driveline"] == name and r["radius"] == radius and r["success"]]
            at = {str(r["speed"]): r for r in solved}
            entry[f"radius_{radius:g}m"] = {
                "speeds_solved": len(solved),
                "steer_angle_deg": {f"{s:g}": at[str(s)]["steer_angle_deg"] if str(s) in at else None
                                    for s in REPORT_SPEEDS},
                "understeer_gradient_deg_per_mps2": {f"{s:g}": at[str(s)]["understeer_gradient_deg"]
                                                     if str(s) in at else None for s in REPORT_SPEEDS},
                "classification_trim": {f"{s:g}": at[str(s)]["classification_trim"] if str(s) in at else None
                                        for s in REPORT_SPEEDS},
                "classification_driveline": {f"{s:g}": at[str(s)]["classification_driveline"]
                                             if str(s) in at else None for s in REPORT_SPEEDS},
                "classification_linear": {f"{s:g}": at[str(s)]["classification_linear"] if str(s) in at else None
                                          for s in REPORT_SPEEDS},
                "steer_grows_with_speed": bool(solved) and solved[-1]["steer_angle"] > solved[0]["steer_angle"],
                "steer_low_speed_deg": solved[0]["steer_angle_deg"] if solved else None,
                "steer_high_speed_deg": solved[-1]["steer_angle_deg"] if solved else None,
                "highest_speed": solved[-1]["speed"] if solved else None,
            }
        entry["tightest_radius"] = {f"{r['speed']:g}": r.get("radius") for r in tightest_rows if r["driveline"] == name}
        entry["tightest_limit"] = {f"{r['speed']:g}": r.get("limit") for r in tightest_rows if r["driveline"] == name}
        summary[name] = entry
    ratio = {}
    for row in tightest_rows:
        if row["driveline"] == "open" and row.get("success"):
            locked = next((r for r in tightest_rows if r["driveline"] == "locked" and r["speed"] == row["speed"]
                           and r.get("success")), None)
            if locked is not None:
                ratio[f"{row['speed']:g}"] = row["radius"] / locked["radius"]
    summary["tightest_radius_open_over_locked"] = ratio
    steer = {}
    for radius in RADII:
        pairs = {}
        for speed in REPORT_SPEEDS:
            a = summary["open"][f"radius_{radius:g}m"]["steer_angle_deg"][f"{speed:g}"]
            b = summary["locked"][f"radius_{radius:g}m"]["steer_angle_deg"][f"{speed:g}"]
            pairs[f"{speed:g}"] = a / b if a is not None and b is not None else None
        steer[f"radius_{radius:g}m"] = pairs
    summary["steer_angle_open_over_locked"] = steer
    return summary


def _plots(out, radius_rows, tightest_rows):
    colour = common.COLOURS["aswv"]
    fig, axes = common.figure(1, 3, size=(5.0, 3.8))
    for ax, radius in zip(axes[0, :2], RADII):
        for name in DRIVELINES:
            pts = [(r["speed"], r["steer_angle_deg"]) for r in radius_rows
                   if r["driveline"] == name and r["radius"] == radius and r["success"]]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], color=colour, linestyle=STYLES[name],
                    marker=MARKERS[name], ms=3, label=LABELS[name])
        ax.set(title=f"R = {radius:g} m", xlabel="speed V [m/s]", ylabel="steer angle δ [deg]")
        ax.legend(fontsize=7)
    ax = axes[0, 2]
    for name in DRIVELINES:
        for radius, marker in zip(RADII, "o^"):
            pts = [(r["lateral_acceleration"], r["understeer_gradient_deg"]) for r in radius_rows
                   if r["driveline"] == name and r["radius"] == radius and r["success"]]
            ax.plot([p[0] for p in pts], [p[1] for p in pts], color=colour, linestyle=STYLES[name], marker=marker,
                    ms=3, label=f"{LABELS[name]}, R = {radius:g} m")
    ax.axhline(0.0, color="k", lw=0.6)
    ax.set(title="understeer gradient (resistances held)", xlabel="lateral acceleration a_y [m/s²]",
           ylabel="dδ/da_y [deg/(m/s²)]", xscale="log")
    ax.legend(fontsize=6)
    common.save(fig, out / "driveline_understeer.png")

    fig, axes = common.figure(1, 2, size=(5.5, 3.8))
    for name in DRIVELINES:
        pts = [r for r in tightest_rows if r["driveline"] == name and r.get("success")]
        axes[0, 0].plot([r["speed"] for r in pts], [r["radius"] for r in pts], color=colour, linestyle=STYLES[name],
                        marker=MARKERS[name], ms=4, label=LABELS[name])
        axes[0, 1].plot([r["speed"] for r in pts], [r["lateral_acceleration"] for r in pts], color=colour,
                        linestyle=STYLES[name], marker=MARKERS[name], ms=4, label=LABELS[name])
    axes[0, 0].set(title="tightest steady-state radius", xlabel="speed V [m/s]", ylabel="radius R [m]")
    axes[0, 1].set(title="lateral acceleration there", xlabel="speed V [m/s]", ylabel="a_y [m/s²]")
    for ax in axes[0]:
        ax.legend(fontsize=7)
    common.save(fig, out / "driveline_tightest.png")


def main(argv=None) -> int:
    return common.study_main(run, __doc__, argv)


if __name__ == "__main__":
    raise SystemExit(main())
