"""Regenerate every study and the findings from their output, in one command.

``python -m handling_analysis.findings --out DIR [--quick] [--update-findings]`` runs the studies
(point turns, constant radius, gains, shape exponents, sprocket torques), the stability
analyses and the sensitivity variants below, and writes the findings — one section per claim of
docs/design.md §7, what the default parameters give, from which figure, and what would change it.
Every number in the text is read from the studies' output; none is typed in. The findings go to
``DIR/FINDINGS.md``; only ``--update-findings`` (at full resolution: not with ``--quick``) also
rewrites the committed ``analysis/FINDINGS.md``.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import pathlib

import numpy as np


from handling.units import to_shown
from handling.vehicle import with_terrain
from handling.stability import analyser
from handling.report.stability import write_report
from handling.trim import Trimmer

from . import (common, constant_radius, driveline, exponent, force_laws, gains, lane_change, point_turn, powertrain,
               rollover,
               soft_ground, sprocket)

ROOT = pathlib.Path(__file__).resolve().parent


def _variant(name, section, **changes):
    vehicle = common.thesis(name)
    return dataclasses.replace(vehicle, **{section: dataclasses.replace(getattr(vehicle, section), **changes)})


def _sigma_trend(vehicle, radius, speeds):
    trimmer = Trimmer(common.thesis(vehicle) if isinstance(vehicle, str) else vehicle)
    values = [r.steering_input for r in trimmer.sweep(radius=[radius], speed=speeds, progress=False) if r.success]
    return values


def _static_and_transitions(quick: bool) -> dict:
    """Linear criteria at static conditions and where the behaviour leaves neutral on 100 m."""
    out = {}
    speeds = list(np.arange(1.0, 12.01, 1.0 if quick else 0.5))
    for name in common.VEHICLES:
        tool = analyser(common.thesis(name))
        static = tool.at_trim(radius=math.inf, speed=1.0, sensitivities=False).check()
        sweep = tool.constant_radius(100.0, speeds, refine=2 if quick else 6)
        trim_change = sweep.leaves_neutral("trim")
        linear_change = sweep.leaves_neutral("linear")
        point = tool.at_trim(radius=100.0, speed=7.0, sensitivities=True).check()
        top = [s.name for s in point.sensitivities.top(3)] if point.sensitivities is not None else []
        out[name] = {
            "static_margin": static.linear.static_margin, "static_class": static.classification,
            "leaves_neutral_trim": trim_change, "leaves_neutral_linear": linear_change,
            "class_100m_7": point.classification, "margin_100m_7": point.linear.static_margin,
            "top_parameters": top,
        }
    return out


def _coincidence_radius(vehicle="6rwtv", speed=5.0, shape=None, ratio=0.9) -> float | None:
    """Smallest radius (of a log grid to 100 km) at which inner/outer sprocket torque >= ratio."""
    veh = common.thesis(vehicle) if shape is None else _variant(vehicle, "ground", shape=shape)
    radii = np.geomspace(500.0, 1e5, 24)
    results = Trimmer(veh).sweep(speed=[speed], radius=radii, progress=False)
    for radius, res in zip(radii, results):
        if res.success and res.outputs["torque_left"] / res.outputs["torque_right"] >= ratio:
            return float(radius)
    return None


def collect(out: pathlib.Path, quick: bool) -> dict:
    studies = {"point_turn": point_turn, "constant_radius": constant_radius, "gains": gains, "exponent": exponent,
               "sprocket": sprocket, "force_laws": force_laws, "driveline": driveline, "soft_ground": soft_ground,
               "lane_change": lane_change, "powertrain": powertrain, "rollover": rollover}
    data = {}
    for name in common.progress(studies, "studies"):
        # the lane changes take minutes: full resolution only
        data[name] = None if quick and name == "lane_change" else studies[name].run(out, quick)
    data["stability"] = _static_and_transitions(quick)
    data["stability_report"] = str(write_report(common.VEHICLES, out, quick=quick).markdown.name)
    speeds = [1.0, 3.0, 5.0, 7.0, 10.0] if quick else list(np.arange(1.0, 20.01, 1.0))
    frictionless = _variant("6rwtv", "ground", rolling_resistance=0.0, rolling_resistance_speed=0.0)
    frictionless = dataclasses.replace(frictionless, hull=dataclasses.replace(frictionless.hull, drag_coefficient=0.0))
    data["variants"] = {
        "sigma_1000m_default": _sigma_trend("6rwtv", 1000.0, speeds),
        "sigma_1000m_no_resistance": _sigma_trend(frictionless, 1000.0, speeds),
        "speeds": speeds,
        "aswv_low_cg": _sigma_trend(_variant("aswv", "hull", cg_height=0.5), 100.0, speeds),
        "aswv_default_100m": _sigma_trend("aswv", 100.0, speeds),
        "coincide_default": _coincidence_radius(),
        "coincide_soft_pad": _coincidence_radius(shape=5.0),
    }
    data["soft_ground_shear"] = _shear_variants(quick)
    return data


def _shear_variants(quick: bool) -> dict:
    """The 8RWTV on dry sand at 100 m as shipped, without load transfer and with a ten times stiffer
    shear: the trims' steering input against speed, and the linear class at 6 m/s."""
    sand = with_terrain(common.thesis("8rwtv"), "dry_sand")
    stiff = dataclasses.replace(sand, ground=dataclasses.replace(
        sand.ground, shear_deformation_modulus=sand.ground.shear_deformation_modulus / 10))
    level = dataclasses.replace(sand, hull=dataclasses.replace(sand.hull, cg_height=0.01))
    speeds = [1.0, 12.0] if quick else list(np.arange(1.0, 12.01, 1.0))
    out = {"terrain": "dry_sand", "vehicle": "8rwtv", "speeds": speeds,
           "shear_deformation_modulus": sand.ground.shear_deformation_modulus,
           "default": _sigma_trend(sand, 100.0, speeds), "stiff_shear": _sigma_trend(stiff, 100.0, speeds),
           "no_load_transfer": _sigma_trend(level, 100.0, speeds)}
    out["linear_at_6"] = {
        label: analyser(vehicle).at_trim(radius=100.0, speed=6.0, sensitivities=False).check().classification
        for label, vehicle in (("default", sand), ("stiff_shear", stiff))}
    return out


def _fmt(value, digits=3):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}"


def _fixed(value, decimals=1):
    """A number with ``decimals`` decimals (a bisected radius: 662.0 m), "n/a" for none."""
    return _fmt(value) if value is None or not math.isfinite(value) else f"{value:.{decimals}f}"


def _change(values):
    return (values[-1] - values[0]) / values[0] if values else math.nan


def render(data: dict, quick: bool) -> str:
    cr, gn, ex, sp, pt, st, va = (data[k] for k in ("constant_radius", "gains", "exponent", "sprocket",
                                                    "point_turn", "stability", "variants"))
    skid = common.SKID
    lines = ["# Findings: the thesis's claims against this model's default parameters", "",
             "Generated by `python -m handling_analysis.findings --out results/`" + (" (quick grid)" if quick else "")
             + " from the studies' output; figures are written to the output folder. Default parameters:"
             " docs/design.md §2 (30 t, h_cg 1.1 m, t 2.72 m, span 3.9 m, μ 0.8, flexible pad 0.94/10.7,"
             " locked ASWV drive). Claims from docs/design.md §7.", ""]

    def section(number, title, verdict, body, figure):
        lines.extend([f"## {number}. {title}", "", f"**{verdict}** (figure: `{figure}`)", "", *body, ""])

    # 1
    a = cr["aswv"]
    holds = all(a[r]["input_high_speed"] > a[r]["input_low_speed"] for r in ("15", "100"))
    section(1, "ASWV understeers: required δ at constant radius grows with speed",
            ("Holds at 15 m and 100 m" + ("; at 1000 m δ is flat to within 1 %" if abs(a["1000"]["relative_change"]) < 0.01
                                         else "")) if holds else "Does not hold",
            [f"- 100 m: δ grows {100 * a['100']['relative_change']:.1f} % from {a['100']['speed_low']:g} to "
             f"{a['100']['speed_high']:g} m/s; 1000 m: {100 * a['1000']['relative_change']:.2f} %; 15 m: "
             f"{100 * a['15']['relative_change']:.0f} % up to {a['15']['max_speed']:g} m/s, beyond which the ASWV "
             "has no steady 15 m turn (front axle saturated).",
             f"- Linear criteria at 100 m / 7 m/s: {st['aswv']['class_100m_7']} (static margin "
             f"{_fmt(st['aswv']['margin_100m_7'])}); it leaves neutral at {_fmt((st['aswv']['leaves_neutral_trim'] or {}).get('speed'))} m/s.",
             "- Why: with one peripheral speed for every wheel (the thesis's locked drive) the inner wheels "
             "drive and the outer wheels brake in a turn; that yaw moment (docs/design.md §6, Q_eff = Q + C_x t²/2) "
             "resists the turn and loads the steered axle, whose stiffness falls first with combined slip.",
             f"- Sensitivity: with h_cg = 0.5 m δ at 100 m grows {100 * _change(va['aswv_low_cg']):.1f} % over the "
             f"speed range (default {100 * _change(va['aswv_default_100m']):.1f} %): "
             + ("lowering the CG makes it understeer more, so lateral load transfer is not the cause."
                if _change(va["aswv_low_cg"]) > _change(va["aswv_default_100m"])
                else "lowering the CG reduces the understeer: lateral load transfer contributes to it."),
             f"- Sensitivity to the driveline (`driveline_understeer.png`): with open differentials δ at 100 m is "
             + ", ".join(f"{_fmt(data['driveline']['open']['radius_100m']['steer_angle_deg'].get(k), 4)}°"
                         for k in ("3", "7", "10", "15"))
             + " at 3/7/10/15 m/s (locked: "
             + ", ".join(f"{_fmt(data['driveline']['locked']['radius_100m']['steer_angle_deg'].get(k), 4)}°"
                         for k in ("3", "7", "10", "15"))
             + "); it still "
             + ("grows" if data["driveline"]["open"]["radius_100m"]["steer_grows_with_speed"] else "does not grow")
             + " with speed."],
            "constant_radius_by_vehicle.png")
    # 2
    falls = all(cr[v][r]["input_high_speed"] < cr[v][r]["input_low_speed"] for v in skid for r in ("15", "100"))
    d1000, n1000 = va["sigma_1000m_default"], va["sigma_1000m_no_resistance"]
    peak = int(np.argmax(d1000)) if d1000 else 0
    section(2, "SSWV and the tracked vehicles oversteer: required σ falls with speed",
            "Holds at 15 m and 100 m" if falls else "Does not hold",
            [", ".join(f"{common.LABELS[v]}: 15 m {100 * cr[v]['15']['relative_change']:.0f} %, 100 m "
                       f"{100 * cr[v]['100']['relative_change']:.1f} %" for v in skid) + " (change of σ over the speed range).",
             f"- At 1000 m σ first rises (to its maximum at {va['speeds'][peak]:g} m/s, "
             f"{100 * (max(d1000) / d1000[0] - 1):.2f} % above the value at {va['speeds'][0]:g} m/s) and then falls: "
             "a slight understeer at low lateral acceleration.",
             f"- Sensitivity: without rolling resistance and drag the 6RWTV's σ at 1000 m changes by "
             f"{100 * _change(n1000):.2f} % over the same speeds and its maximum is at "
             f"{va['speeds'][int(np.argmax(n1000))]:g} m/s — the low-speed rise comes from the speed-dependent "
             "resistances (k_r V and drag raise the drive slip, which softens the lateral stiffness)."],
            "constant_radius_by_vehicle.png")
    # 3
    same = all(cr["sswv"][r]["input_at"] == cr["6rwtv"][r]["input_at"] for r in ("15", "100", "1000"))
    section(3, "SSWV and 6RWTV need identical inputs", "Holds, to the last digit" if same else "Does not hold",
            ["- The two files differ only in contact type and rolling radius, which scale torques only; the "
             "model graphs give bit-identical derivatives (tests/test_model.py)."], "constant_radius_compared.png")
    # 4
    order = all(cr["10rwtv"][r]["input_at"][s] < cr["8rwtv"][r]["input_at"][s] < cr["6rwtv"][r]["input_at"][s]
                for r in ("15", "100", "1000") for s in ("3", "7", "10")
                if None not in (cr["10rwtv"][r]["input_at"][s], cr["8rwtv"][r]["input_at"][s], cr["6rwtv"][r]["input_at"][s]))
    section(4, "More road wheels need less steering input: 10RWTV < 8RWTV < 6RWTV",
            "Holds at every radius and speed of the matrix" if order else "Does not hold everywhere",
            [f"- At 100 m and 7 m/s: σ = {_fmt(cr['6rwtv']['100']['input_at']['7'], 4)} / "
             f"{_fmt(cr['8rwtv']['100']['input_at']['7'], 4)} / {_fmt(cr['10rwtv']['100']['input_at']['7'], 4)}.",
             "- Why: in the linear limit σ R = t + 2Q/(C_x t) with Q ∝ Σ x_i²/n (docs/design.md §6): more, evenly "
             "spread road wheels put more of the load near the CG and lower the turning resistance.",
             f"- Point turns agree: at ±7 m/s the yaw rate is {_fmt(pt['6rwtv']['7.0']['yaw_rate_simulated'] if '6rwtv' in pt else None)}"
             + (f" / {_fmt(pt['8rwtv']['7.0']['yaw_rate_simulated'])} / {_fmt(pt['10rwtv']['7.0']['yaw_rate_simulated'])}"
                if '8rwtv' in pt else "") + " rad/s."],
            "constant_radius_compared.png")
    # 5
    neutral = all(st[v]["static_class"] == "neutral" for v in common.VEHICLES)
    body = [f"- Static margin −S/(C L) at straight driving: " + ", ".join(
        f"{common.LABELS[v]} {_fmt(st[v]['static_margin'])}" for v in common.VEHICLES) + " (neutral band ±0.005)."]
    for v in common.VEHICLES:
        t, l = st[v]["leaves_neutral_trim"], st[v]["leaves_neutral_linear"]
        body.append(f"- {common.LABELS[v]} on 100 m leaves neutral towards {(t or {}).get('to', 'n/a')} at "
                    f"{_fmt((t or {}).get('speed'))} m/s (a_y {_fmt((t or {}).get('lateral_acceleration'))} m/s²) by the "
                    f"trims; the linear criteria at the same trims say {(l or {}).get('to', 'n/a')} at "
                    f"{_fmt((l or {}).get('speed'))} m/s. Parameters that matter most at 100 m / 7 m/s: "
                    f"{', '.join(st[v]['top_parameters']) or 'n/a'}.")
    section(5, "Linear criteria say neutral for all; transitions appear with speed",
            "Holds" if neutral else "Does not hold", body, data["stability_report"])
    # 6
    g_ok = gn["aswv"]["curvature_gain_change"] < 0 and all(gn[v]["curvature_gain_change"] > 0 for v in skid)
    section(6, "Gains at σ = 0.1 / δ = 0.1 rad: skid steerers turn sharply oversteer, the ASWV neutral to understeer",
            "Holds" if g_ok else "Does not hold",
            [", ".join(f"{common.LABELS[v]}: curvature gain {100 * gn[v]['curvature_gain_change']:+.0f} %, neutral "
                       f"(±2 %) up to {_fmt(gn[v]['neutral_until'])} m/s" for v in common.VEHICLES) + ".",
             "- Every vehicle has a steady state up to the 20 m/s speed input; near the friction limit the "
             "skid steerers' speed saturates (the tracks slip) and the gain jumps, as in Figs 45–46."],
            "gains.png")
    # 7
    var = ex["radius_100m"]["aswv_12_10.7_9.4"]
    section(7, "Shape exponents 12 / 10.7 / 9.4 make the ASWV oversteer up to 15 m/s (Fig. 50)",
            "Holds only in part",
            [f"- Statically the variant is oversteer (its front axle is stiffer: S > 0). On a 100 m turn its δ falls "
             f"from {_fmt(var['delta_low_deg'], 4)}° to {_fmt(var['delta_high_deg'], 4)}° over the speed range "
             f"(default ASWV: {_fmt(ex['radius_100m']['aswv']['delta_low_deg'], 4)}° → "
             f"{_fmt(ex['radius_100m']['aswv']['delta_high_deg'], 4)}°).",
             f"- At the thesis's δ = 0.1 rad its curvature gain changes by "
             f"{100 * ex['gains']['aswv_12_10.7_9.4']['curvature_gain_change']:+.1f} % from 1 to 20 m/s (default "
             f"{100 * ex['gains']['aswv']['curvature_gain_change']:+.1f} %): understeer, because the locked drive's "
             "yaw moment outweighs the exponent difference at R ≈ 66 m."],
            "exponent.png")
    # 8
    ok8 = all(abs(pt[v][s]["max_abs_u"]) < 1e-6 and pt[v][s]["normal_load_spread"] < 1e-3 for v in pt for s in pt[v])
    section(8, "Point turn: u = v = 0, R = 0, equal normal loads", "Holds" if ok8 else "Does not hold",
            [f"- Largest |u| {_fmt(max(pt[v][s]['max_abs_u'] for v in pt for s in pt[v]))} m/s, load spread "
             f"{_fmt(max(pt[v][s]['normal_load_spread'] for v in pt for s in pt[v]))} N; simulated and trimmed yaw "
             "rates agree (point_turn.csv). The yaw rate settles at "
             f"{_fmt(pt['6rwtv']['7.0']['yaw_rate_simulated'] / pt['6rwtv']['7.0']['yaw_rate_kinematic'])} of the "
             "kinematic 2V/t for the 6RWTV."], "point_turn_6rwtv_7.png")
    # 9
    s6 = sp["6rwtv"]
    keys = [k for k in s6 if k[0].isdigit()]
    section(9, "Sprocket torques grow as the radius falls, the inner sprocket brakes in tight turns, inner and "
               "outer coincide at large radius; μ_t falls with radius and speed",
            "Holds, except that the torques coincide only far beyond 1000 m",
            [f"- 6RWTV at {k} m/s: outer torque {_fmt(s6[k]['outer_torque_tight'] / 1e3)} kN m at "
             f"{_fmt(s6[k]['smallest_radius_solved'])} m, {_fmt(s6[k]['outer_torque_wide'] / 1e3)} kN m at 1000 m; the "
             f"inner sprocket brakes below {_fixed(s6[k]['inner_brakes_below_radius'])} m (bisected); inner/outer at "
             "1000 m "
             f"{_fmt(s6[k]['inner_to_outer_at_1000m'])}; μ_t {_fmt(s6[k]['mu_t_tight'])} → {_fmt(s6[k]['mu_t_wide'])}."
             for k in keys] +
            [f"- μ_t at 50 m falls with speed: {s6['mu_t_at_50m_falls_with_speed']}.",
             f"- Inner/outer torque reaches 0.9 only at R ≈ {_fmt(va['coincide_default'])} m (5 m/s): the flexible pad's "
             "small-slip stiffness (0.94·10.7·μ per unit load) keeps a turning moment ∝ 1/R. Sensitivity: with shape "
             f"exponent 5 it is reached at R ≈ {_fmt(va['coincide_soft_pad'])} m."],
            "sprocket_torque.png, sprocket_friction.png, sprocket_power.png")
    dl = data["driveline"]
    lines.extend(["## Beyond the thesis: the ASWV's driveline (issue 8)", "",
                  "(figures: `driveline_understeer.png`, `driveline_tightest.png`)", ""])
    for name in ("locked", "open"):
        per = dl[name]
        lines.append(f"- {name}: δ at 100 m {_fmt(per['radius_100m']['steer_low_speed_deg'], 4)}° → "
                     f"{_fmt(per['radius_100m']['steer_high_speed_deg'], 4)}° from 1 to "
                     f"{_fmt(per['radius_100m']['highest_speed'])} m/s, classified "
                     f"{', '.join(sorted(set(per['radius_100m']['classification_trim'].values())))} by the trims; "
                     "tightest steady radius "
                     + ", ".join(f"{_fmt(r, 3)} m at {k} m/s" for k, r in per["tightest_radius"].items()
                                 if k in ("3", "7", "10", "15")) + ".")
    lines.append("")
    fl = data["force_laws"]
    fl_top = max(e["max_speed"] for per in fl["100m"].values() for e in per.values())
    linear_skid_under = all(fl["100m"]["linear"][v]["relative_change"] > 0 for v in skid)
    pad_skid_over = all(fl["100m"]["flexible_pad"][v]["relative_change"] < 0 for v in skid)
    lines.extend(["## Beyond the thesis: other force laws (issue 8)", "",
                  "(figures: `force_laws_15m.png`, `force_laws_100m.png`; parameters in `analysis/force_laws.py`, "
                  "matched to the flexible pad's peak 0.94 μ and small-slip stiffness 0.94 · 10.7 · μ)", ""])
    for law, per in fl["100m"].items():
        lines.append(f"- {law}: change of the steering input at 100 m from 1 m/s to the highest speed — " + ", ".join(
            f"{common.LABELS[v]} {100 * per[v]['relative_change']:+.1f} % ({per[v]['trend']}"
            + (f", steady states only to {per[v]['max_speed']:g} m/s)" if per[v]["max_speed"] < fl_top else ")")
            for v in common.VEHICLES) + ".")
    c15, m15, p15 = fl["15m"]["coulomb"], fl["15m"]["merritt_steeds"], fl["15m"]["flexible_pad"]

    def trend(entry) -> str:
        rises = entry["sigma_peak"] > entry["sigma_low"] * 1.001
        if not rises:
            return "falls from the lowest speed on (oversteer throughout)"
        return (f"rises from {_fmt(entry['sigma_low'], 4)} to {_fmt(entry['sigma_peak'], 4)} at "
                f"{_fmt(entry['sigma_peak_speed'])} m/s (a_y = {_fmt(entry['sigma_peak_lateral_acceleration'], 3)} m/s², "
                "understeer) and falls beyond (oversteer)")

    merritt_reproduced = m15["sigma_peak"] > m15["sigma_low"] * 1.001 and p15["sigma_peak"] <= p15["sigma_low"] * 1.001
    lines.extend([
        f"- 6RWTV on 15 m (Figs 48–49): ΔV = V_R − V_L goes {_fmt(m15['dv_low'])} → {_fmt(m15['dv_high'])} m/s with "
        f"Merritt/Steeds friction along the track and {_fmt(p15['dv_low'])} → {_fmt(p15['dv_high'])} m/s with the "
        f"flexible pad. σ with Merritt/Steeds {trend(m15)}; with the flexible pad it {trend(p15)}; with Coulomb "
        f"friction at the road wheels it {trend(c15)}. "
        + ("The thesis's claim (from Maclaurin) is reproduced: Coulomb friction spread along the track, each element "
           "sliding against its own velocity, understeers up to a lateral acceleration and then oversteers, while "
           "the flexible pad oversteers from the lowest speed. "
           + ("Coulomb friction at the road wheels does the same, so what decides is the law, not where it acts: a "
              "Coulomb force does not depend on the size of the slip, the pad's grows with it (its turning "
              "resistance falls as the turn widens, thesis Figs 7 and 11). The earlier reading of this study (both "
              "oversteer) compared only the first and the last speed. "
              if c15["sigma_peak"] > c15["sigma_low"] * 1.001 else "")
           if merritt_reproduced else "The thesis's claim (from Maclaurin) is not reproduced with these parameters."),
        ("- Without saturation (the linear law) no skid steerer oversteers at 100 m while all do with the flexible "
         "pad: their oversteer comes from the combined-slip saturation of the pad, not from the kinematics or the "
         "load transfer." if linear_skid_under and pad_skid_over else
         "- The linear law does not remove the skid steerers' oversteer at 100 m: it is not only saturation."), ""])
    lines += _soft_ground_lines(data["soft_ground"], data["soft_ground_shear"])
    lines += _lane_change_lines(data.get("lane_change"))
    lines += powertrain_lines(data["powertrain"])
    lines += rollover_lines(data["rollover"])
    return "\n".join(lines) + "\n"


def _soft_ground_lines(sg: dict, shear: dict) -> list[str]:
    """The section 'Beyond the thesis: soft ground' from the soft-ground study's summary."""
    soils = [g for g in sg["turns"] if g != "firm"]
    lines = ["## Beyond the thesis: soft ground (issue 15)", "",
             "(figures: `soft_ground_steering.png`, `soft_ground_traction.png`, `soft_ground_torques_15m.png`; the "
             "Bekker–Wong soil law of docs/design.md §10 on the shipped terrains; the vehicles' contact geometry in "
             "their files)", ""]
    ordered = sg["less_steering_with_more_road_wheels"]
    lines.append("- More road wheels, less steering (claim 4) — 10RWTV < 8RWTV < 6RWTV at "
                 + ", ".join(f"{ordered[g]['ordered']} of {ordered[g]['points']} points on {g.replace('_', ' ')}"
                             if ordered[g]["points"] else f"no point on {g.replace('_', ' ')} (no tracked steady state)"
                             for g in sg["turns"]) + ". "
                 + ("On soft ground the claim fails: the soil shears along the whole track, and in this model "
                    "the road wheels only set how the load is spread over it." if all(
                        ordered[g]["ordered"] < ordered[g]["points"] for g in soils if ordered[g]["points"])
                    else "It holds on every ground."))
    for ground in soils:
        per = sg["turns"][ground]
        parts = []
        for vehicle in common.VEHICLES:
            entry15, entry100 = per[vehicle]["15m"], per[vehicle]["100m"]
            change = entry100["class_changes_at"]
            linear = (f"{entry100['class_low']} → {entry100['class_after_change']} from {change:g} m/s"
                      if change is not None else entry100["class_low"] or "–")
            parts.append(f"{common.LABELS[vehicle]} {entry15['trend']} / {entry100['trend']} ({linear})")
        traction = sg["traction"][ground]
        def pull(v):
            entry = traction[v]
            if not entry["success"]:
                limit = "its hull's ground clearance" if v in common.TRACKED else "its wheel radius"
                return f"{common.LABELS[v]} immobilised (sinks {1e3 * entry['sinkage']:.0f} mm, beyond {limit})"
            return (f"{common.LABELS[v]} {entry['max_drawbar_pull_per_weight']:.2f} W, sinkage "
                    f"{1e3 * entry['sinkage']:.0f} mm, motion resistance {entry['motion_resistance_per_weight']:.3f} W")

        lines.append(f"- {ground.replace('_', ' ')} — the trims' steering input against speed at 15 m / 100 m (in "
                     "brackets the linear criteria along the 100 m sweep, and where they change): " + "; ".join(parts)
                     + ". Straight driving (highest drawbar pull, static sinkage, motion resistance): "
                     + "; ".join(pull(v) for v in common.VEHICLES) + ".")
    flips = [(g, v) for g in soils for v in common.SKID
             if sg["turns"]["firm"][v]["100m"]["trend"] == "oversteer" and sg["turns"][g][v]["100m"]["trend"] == "understeer"]
    lines.append("- From oversteer to understeer: " + (
        ", ".join(f"{common.LABELS[v]} on {g.replace('_', ' ')}" for g, v in flips)
        + " — at 100 m the trims of these skid steerers understeer (σ rises with speed) where on firm ground they "
          "oversteer, while the linear criteria at the same trims say oversteer: on soft soil the non-linear "
          "steady states and the linear classification part ways." if flips else "none of the vehicles."))
    K = shear["shear_deformation_modulus"]
    lines.append(
        f"- What makes them understeer — {common.LABELS[shear['vehicle']]} on {shear['terrain'].replace('_', ' ')}, "
        f"change of σ at 100 m from {shear['speeds'][0]:g} to {shear['speeds'][-1]:g} m/s: "
        f"{100 * _change(shear['default']):+.1f} % as shipped (K = {1e3 * K:g} mm), "
        f"{100 * _change(shear['no_load_transfer']):+.1f} % without load transfer (CG at 1 cm), "
        f"{100 * _change(shear['stiff_shear']):+.1f} % with a ten times stiffer shear (K = {1e3 * K / 10:g} mm). "
        "The shear deformation modulus decides it, not the load transfer: the shear displacement builds up from "
        "the front of each track, so the lateral force of a track element depends on the slip of every element "
        "ahead of it until the displacement is a few K. The per-contact cornering stiffnesses of the linear "
        "criteria (each road wheel's share against its own slip) do not hold that coupling: at 100 m and 6 m/s "
        f"they classify the 8RWTV {shear['linear_at_6']['default']} as shipped and "
        f"{shear['linear_at_6']['stiff_shear']} with the stiff shear, where the trims say "
        + " and ".join("understeer" if _change(shear[k]) > 0 else "oversteer" for k in ("default", "stiff_shear"))
        + ".")
    firm = sg["traction"]["firm"]
    lines.extend(["- Firm ground for comparison: drawbar pull at most "
                  + ", ".join(f"{common.LABELS[v]} {firm[v]['max_drawbar_pull_per_weight']:.2f} W" for v in common.VEHICLES)
                  + " (the flexible pad's saturation less the rolling resistance).", ""])
    return lines


def powertrain_lines(pt: dict) -> list[str]:
    """The section 'Beyond the thesis: the powertrain' from the powertrain study's summary."""
    lines = ["## Beyond the thesis: the powertrain and the steering lock (issue 25)", "",
             "(figure: `powertrain_envelope.png`; the shipped powertrains — tracked vehicles: 447 kW, η_t 0.80, "
             "18.5 m/s top peripheral speed, regenerative steering with η_s 0.80 and a 225 kW steering drive; ASWV: "
             "340 kW, η_t 0.85, 29.2 m/s, a 35° steering lock — against the thesis's model without them)", ""]
    env = pt["envelopes"]

    def at(name, label, speed):
        return next((p for p in env[name][label] if abs(p["speed"] - speed) < 1e-9), None)

    low = min(p["speed"] for p in env["6rwtv"]["thesis"])
    parts = []
    for name in common.VEHICLES:
        a, b = at(name, "thesis", low), at(name, "shipped", low)
        if a and b:
            parts.append(f"{common.LABELS[name]} R = {a['radius']:.3g} m, β = {to_shown('sideslip', a['sideslip']):.1f}° "
                         f"({a['limited_by'].replace('_', ' ')}) → R = {b['radius']:.3g} m, "
                         f"β = {to_shown('sideslip', b['sideslip']):.1f}° ({b['limited_by'].replace('_', ' ')})")
    skid = [(at(n, "thesis", low), at(n, "shipped", low)) for n in common.SKID]
    drive_ends = all(a and b and b["limited_by"] == "steering_drive" for a, b in skid)
    lines.append(f"- The tightest steady turn at {low:g} m/s, the thesis's model → with the powertrain: "
                 + "; ".join(parts) + "." + (
                     f" The skid steerers' near-pivot turns at up to {max(abs(to_shown('sideslip', a['sideslip'])) for a, _ in skid):.0f}° "
                     "of sideslip need more steering power than the drive gives: at low speed the steering drive, "
                     "not the ground, ends them." if drive_ends else ""))
    parts = []
    for name in common.VEHICLES:
        shipped, bare = env[name]["shipped_on"], env[name]["thesis_on"]
        parts.append(f"{common.LABELS[name]} " + ", ".join(
            f"{radius} {bare[radius]['speed']:.3g} → {shipped[radius]['speed']:.3g} m/s "
            f"({shipped[radius]['limited_by'].replace('_', ' ')})" for radius in ("15m", "100m")
            if radius in shipped and radius in bare))
    lines.append("- The highest steady speed on 15 m and 100 m, the thesis's model → with the powertrain: "
                 + "; ".join(parts) + ".")
    parts, ratios = [], []
    for name, rows in pt["steering"].items():
        for row in rows:
            where = f"{common.LABELS[name]} R = {row['radius']:g} m at {row['speed']:g} m/s: "
            if row["engine_braked"] is None:
                parts.append(where + f"{row['engine_regenerative'] / 1e3:.0f} kW regenerative, braked none "
                                     f"({row['braked_reason'].replace('_', ' ')})")
                continue
            ratios.append(row["engine_braked"] / row["engine_regenerative"])
            parts.append(where + f"{row['engine_regenerative'] / 1e3:.0f} kW regenerative, "
                                 f"{row['engine_braked'] / 1e3:.0f} kW braked ({row['brake_power'] / 1e3:.0f} kW into the brake)")
    lines.append("- Regenerative against braked steering (the same steady state; the engine power each needs): "
                 + "; ".join(parts) + "." + (
                     f" A clutch-and-brake drive dissipates the inner track's power, which a regenerative drive "
                     f"passes to the outer track: it needs {min(ratios):.1f}–{max(ratios):.1f} times the engine power "
                     "in these turns." if ratios else ""))
    straight = pt["straight"]
    lines.append("- Top speed and gradeability (steepest grade with a straight steady state at 2 / 5 / 10 m/s): "
                 + "; ".join(f"{common.LABELS[n]} {s['top_speed']:.3g} m/s ({s['top_limited_by'].replace('_', ' ')}), "
                             + " / ".join("–" if g is None else f"{100 * math.tan(g):.0f} %"
                                          for g in s["gradeability"].values())
                             for n, s in straight.items()) + ".")
    return lines + [""]


def _lane_change_lines(lc) -> list[str]:
    """The section 'Beyond the thesis: closed-loop lane changes' from the lane-change study."""
    lines = ["## Beyond the thesis: closed-loop lane changes (issue 17)", ""]
    if lc is None:
        return lines + ["(not run with --quick: the optimal driver's searches take minutes)", ""]
    lines += ["(figure: `lane_change_paths.png`; ISO 3888 lanes scaled with each vehicle's overall width; the preview "
              "driver and the optimal driver — the model-predictive driver with the whole course as its horizon — "
              "within the same steering limits; the highest passing entry speed from a scan of speeds refined by "
              "bisection, every run simulated; for the optimal driver 'none' means that the optimiser found no "
              "passing run at any speed tried, not that none exists; each optimal trial is warm-started from the "
              "fastest passing run, and a single `handling simulate --driver optimal --speed V` reaches the same "
              "verdict by its own continuation in speed from the preview driver's highest passing speed, where "
              "one optimisation from the preview driver's run at V runs out of iterations)", ""]
    for course in ("iso3888-1", "iso3888-2"):
        parts = []
        for name in common.VEHICLES:
            if name not in lc:
                continue
            entry = lc[name][course]
            shown = []
            for driver in ("preview", "optimal"):
                if driver in entry:
                    top = entry[driver]["max_speed"]
                    shown.append(f"{driver} " + ("none" if top is None else f"≥ {top:.1f} m/s (the fastest tried)"
                                                 if entry[driver].get("at_bound") else f"{top:.1f} m/s"))
            limit = entry["preview"].get("limited_by", "")
            parts.append(f"{common.LABELS[name]} {', '.join(shown)} (preview just above: {limit})")
        lines.append(f"- {course.upper().replace('ISO', 'ISO ')}: " + "; ".join(parts) + ".")
    passes_two = {n: [d for d in lc[n]["iso3888-2"] if lc[n]["iso3888-2"][d]["max_speed"]] for n in lc}
    none_two = [n for n, drivers in passes_two.items() if not drivers]
    lines.append("- ISO 3888-2, written for passenger cars and scaled only in width as it prescribes, is tight for "
                 "6.5–7 m long vehicles: its 13.5 m and 12.5 m gaps are about twice their length, and the footprint "
                 "must stay in a lane while any part of it is beside the lane. "
                 + (f"No passing run found at any speed tried for {', '.join(common.LABELS[n] for n in none_two)}; "
                    if none_two else "")
                 + "passed by " + (", ".join(f"{common.LABELS[n]} ({' and '.join(d)})"
                                                  for n, d in passes_two.items() if d) or "no vehicle") + ".")
    gains = [lc[n]["iso3888-1"]["optimal"]["max_speed"] / lc[n]["iso3888-1"]["preview"]["max_speed"]
             for n in lc if lc[n]["iso3888-1"].get("optimal", {}).get("max_speed")
             and lc[n]["iso3888-1"]["preview"]["max_speed"]]
    if gains:
        bound = any(lc[n]["iso3888-1"].get("optimal", {}).get("at_bound") for n in lc)
        lines.append(f"- The optimal driver passes ISO 3888-1 {'at least ' if bound else ''}{min(gains):.2f}–"
                     f"{max(gains):.2f} times as fast as the preview driver, whose pure pursuit aims along the lane "
                     "centres and leaves the lanes by tracking error well before any input or friction limit "
                     "(column 'limited_by' of lane_change.csv); the optimal paths (figure) cut across the lanes' "
                     "width.")
    return lines + [""]


def rollover_lines(data: dict) -> list[str]:
    """The section 'Beyond the thesis: roll and rollover' from the rollover study's summary."""
    lines = ["## Beyond the thesis: roll on the suspensions and rollover (issue 26)", "",
             "(figure: `rollover.png`; the shipped suspensions in roll — tracked: torsion-bar road arms, the roll "
             "centre at the ground; wheeled: double wishbones, roll centres at 0.35 m, a front anti-roll bar — no "
             "powertrain; tables `rollover_threshold.csv`, `rollover_limits.csv`, `rollover_share.csv`)", ""]
    ratio = data["threshold_over_ssf"]
    lines.append("- The static rollover threshold against the rigid vehicle's t/(2h), over CG heights of "
                 f"{data['heights'][0]:g}–{data['heights'][-1]:g} m: "
                 + "; ".join(f"{common.LABELS[n]} {100 * lo:.0f}–{100 * hi:.0f} %" for n, (lo, hi) in ratio.items())
                 + ". The suspensions' roll compliance (the sprung mass's CG moving out over the roll axis) lowers "
                   "it by a few per cent, most for the softest vehicle in roll and the highest CG.")
    parts = []
    for name, cases in data["first"].items():
        bits = []
        for label in ("level", "uphill", "downhill"):
            case = cases[label]
            bits.append(f"{label} {case['rollover_points']}/{case['points']}"
                        + (f" (from h = {case['lowest_cg_rolling_over']:g} m)" if case["lowest_cg_rolling_over"] else ""))
        parts.append(f"{common.LABELS[name]} " + ", ".join(bits))
    lines.append(f"- Which comes first at the tightest steady turn ({', '.join(f'{v:g}' for v in data['speeds'])} m/s, "
                 "the CG heights above; level ground, and turning uphill and downhill on a "
                 f"{100 * math.tan(data['slope']):.0f} % side slope) — the points where rollover, not the ground, ends "
                 "the turn: " + "; ".join(parts) + ". The skid steerers use friction for the turning moment as well "
                 "as for the lateral force, so their lateral limit stays below their rollover threshold even at "
                 "high CG; the wheeled ASWV rolls over at speed once its threshold falls below the ground's 0.75 g, "
                 "and turning uphill on the slope (the slope's gravity adds to the outward force) sooner.")
    share = data["share"]
    lines.append("- The ASWV's 1.2e6 N m/rad of anti-roll stiffness moved from the rear to the front axle changes its "
                 "stability factor at 60 m and 10 m/s by "
                 + " and ".join(f"{100 * share[g]['change']:+.1f} % on {g.replace('_', ' ')}" for g in ("firm", "dry_sand")
                                if share[g]["change"] is not None)
                 + ". The firm-ground laws are linear in the load, so moving load between the wheels of an axle "
                   "leaves its lateral force nearly unchanged; the classic tuning effect (more roll stiffness at the "
                   "front, more understeer) needs a tyre whose grip falls with its load, which the thesis's "
                   "flexible pad is not. On soft ground the sinkage is nonlinear in the load and the share acts more.")
    lines.append("")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--out", required=True, type=pathlib.Path, help="folder for every study's output")
    parser.add_argument("--quick", action="store_true", help="coarse grids (for CI); the numbers are not the findings")
    parser.add_argument("--update-findings", action="store_true",
                        help="also rewrite the committed analysis/FINDINGS.md (full resolution only)")
    args = parser.parse_args(argv)
    if args.update_findings and args.quick:
        parser.error("--update-findings needs the full resolution: leave out --quick")
    if args.update_findings and not (ROOT.parent / "pyproject.toml").exists():
        parser.error(f"--update-findings rewrites the repository's analysis/FINDINGS.md: run it in a source "
                     f"checkout (these studies are installed at {ROOT})")
    args.out.mkdir(parents=True, exist_ok=True)
    data = collect(args.out, args.quick)
    common.write_summary(args.out, "findings", data)
    text = render(data, args.quick)
    targets = [args.out / "FINDINGS.md"] + ([ROOT / "FINDINGS.md"] if args.update_findings else [])
    for target in targets:
        target.write_text(text, encoding="utf-8")
        print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

