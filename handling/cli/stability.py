"""``handling stability``: linear criteria, stiffnesses, modes and sensitivities at one trim."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from typing import TYPE_CHECKING

from ..errors import SpecificationError, TrimError
from ..report.text import json_safe, number as shown, table, tidy_values
from ..stability import NEUTRAL_TOLERANCE, StabilityAnalyser, StabilityResult
from ..vehicle import steering_kind
from ..units import to_shown
from .arguments import (add_vehicle_argument, add_vehicle_options, number, number_list, one_or_list, progress,
                        vehicles_from_args)

if TYPE_CHECKING:
    from ..vehicle import SteeringKind


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    parser = sub.add_parser(
        "stability", help="understeer/oversteer, stiffnesses, stability factor and modes at a turn",
        description="Trim a steady turn and report, at that operating point: the numeric cornering "
                    "stiffness per contact and per axle (held and with load transfer), the longitudinal "
                    "slip stiffness per side, Bayar's S = sum x_i C_i with its classification, the "
                    "stability factor K (or K_skid), equivalent wheelbase and characteristic/critical "
                    "speed, the modes of the exact Jacobian, and the vehicle parameters that change the "
                    "steering input and S most.")
    add_vehicle_argument(parser)
    parser.add_argument("--radius", type=number_list, required=True,
                        help="turn radius R, m (+ left, - right, inf = straight); a list or start:stop:step")
    parser.add_argument("--speed", type=number_list, required=True, help="vehicle speed V, m/s; a list or start:stop:step")
    parser.add_argument("--tolerance", type=number, default=NEUTRAL_TOLERANCE,
                        help="half-width of the neutral band of the static margin -S/(C L) "
                             f"(dimensionless, default {NEUTRAL_TOLERANCE:g})")
    parser.add_argument("--top", type=int, default=5, help="how many most-sensitive parameters to list (default 5)")
    parser.add_argument("--json", action="store_true", help="print the full result as JSON")
    add_vehicle_options(parser)
    parser.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if not args.tolerance >= 0 or not math.isfinite(args.tolerance):
        raise SpecificationError(f"--tolerance must be a finite number >= 0, got {args.tolerance:g}")
    if args.top < 0:
        raise SpecificationError(f"--top must be >= 0, got {args.top}")
    # the vehicle the outermost loop, then the radius, then the speed
    points = [(vehicle, radius, speed) for vehicle in vehicles_from_args(args) for radius in args.radius
              for speed in args.speed]
    analysers = {id(vehicle): StabilityAnalyser(vehicle, tolerance=args.tolerance) for vehicle, _, _ in points}
    results = [analysers[id(vehicle)].at_trim(radius=radius, speed=speed)
               for vehicle, radius, speed in progress(args, points, "points")]
    if args.json:
        records = [json_safe(result.to_dict()) for result in results]
        print(json.dumps(one_or_list(records), indent=2, allow_nan=False))
    failed = 0
    for (vehicle, radius, speed), result in zip(points, results):
        if not result.success:
            failed += 1
            print(f"handling stability: {vehicle.name}, R = {radius:g} m, V = {speed:g} m/s: {result.message}",
                  file=sys.stderr)
        elif not args.json:
            if len(points) > 1:
                print(f"{'=' * 8} {vehicle.name}, R = {radius:g} m, V = {speed:g} m/s")
            print(format_result(result, args.top))
    return 1 if failed else 0


def _steering_text(outputs: Mapping[str, float], kind: SteeringKind) -> str:
    return f"{kind.quantity} {kind.format(outputs['steering_input'], 5)}"


def _powertrain_text(out: dict) -> str:
    """What the steady state asks of the powertrain, or that the vehicle has none."""
    if "engine_power" not in out:
        return "Powertrain: none (the vehicle file has no [powertrain], or --no-powertrain): not checked"
    text = (f"Powertrain: engine {to_shown('engine_power', out['engine_power']):.4g} kW, power margin "
            f"{out['engine_power_margin']:.3g}")
    if "steering_drive_power" in out:
        text += (f"; steering drive {to_shown('steering_drive_power', out['steering_drive_power']):.4g} kW, margin "
                 f"{out['steering_drive_margin']:.3g}")
    return text


def _roll_lines(result: StabilityResult) -> list[str]:
    """The roll model's numbers at the trim, and what the roll-stiffness distribution does to the
    static margin (none for the rigid load transfer)."""
    roll = result.roll
    if roll is None:
        return []
    lines = ["", f"Roll: angle {to_shown('roll_angle', roll['roll_angle']):.4g} deg, gradient "
                 f"{to_shown('roll_gradient', roll['roll_gradient']):.4g} deg/g, load transfer ratio "
                 f"{roll['load_transfer_ratio']:.4g}; rollover threshold {roll['rollover_threshold']:.4g} g "
                 f"(rigid t/(2h) {roll['static_stability_factor']:.4g})"]
    if "front_share" in roll:
        lines.append(f"  roll stiffness per axle [kN m/rad]: "
                     + ", ".join(f"{k / 1e3:.5g}" for k in roll["roll_stiffness"])
                     + f"; front share {roll['front_share']:.3g}; static margin {roll['static_margin_per_share']:+.3g} "
                       "per unit share moved from the last axle to the first")
    return lines


def format_result(result: StabilityResult, top: int = 5) -> str:
    """The plain-text stability report of one trim (SI; angles in degrees, labelled)."""
    lin, eff, lin_model, sides = result.linear, result.linear_effective, result.linearisation, \
        result.side_longitudinal_stiffness
    axles, axles_effective = result.axle_cornering_stiffness, result.axle_cornering_stiffness_effective
    if result.trim is None or lin is None or eff is None or lin_model is None or sides is None or axles is None \
            or axles_effective is None:
        raise TrimError(result.message)  # a point without a steady state has no report
    state, _, outputs = result.trim.solution()
    out = tidy_values({**outputs, "r": state["r"]})
    kind = steering_kind(result.steering)
    lines = [f"{result.vehicle} ({result.steering} steering) at R = {shown(out['radius'], 5)} m, V = "
             f"{shown(out['speed'], 4)} m/s: steady state, a_y = {shown(out['lateral_acceleration'], 4)} m/s^2, "
             f"{_steering_text(outputs, kind)}",
             "",
             f"Classification (Bayar, numeric stiffnesses at the trim; neutral if |S|/(C L) <= {lin.tolerance:g}): "
             f"{lin.classification.upper()}",
             f"  S = sum x_i C_i = {lin.S:.4g} N m/rad; static margin -S/(C L) = {lin.static_margin:.4g}; "
             f"neutral-steer point {lin.neutral_steer_point:+.4g} m from the CG (+ ahead)",
             f"  with the load-transfer (effective) stiffnesses: S = {eff.S:.4g} N m/rad, static margin "
             f"{eff.static_margin:.4g}: {eff.classification}"]
    if lin.stability_factor_published is not None:  # Ackermann steering: published and with the drive's damping
        lines.append(f"  K = -m S/(C Q_eff - S^2) = {lin.stability_factor:.4g} s^2/m^2 (drive yaw damping included); "
                     f"published -m S/(C Q - S^2) = {lin.stability_factor_published:.4g} s^2/m^2")
        lines.append(f"  L_eq = {lin.equivalent_wheelbase:.4g} m (published form {lin.equivalent_wheelbase_published:.4g} m)")
    else:
        lines.append(f"  K_skid = -m S/(C Q - S^2 + C C_x t^2/2) = {lin.stability_factor:.4g} s^2/m^2; "
                     f"L_eq = {lin.equivalent_wheelbase:.4g} m (r/sigma = (V/L_eq)/(1 + K V^2))")
    speed = "inf" if math.isinf(lin.speed) else f"{lin.speed:.4g} m/s"
    lines.append(f"  {lin.speed_kind} speed: {speed}")
    lines += ["", _powertrain_text(out)]
    lines += ["", "Per axle (C = -dFy/dalpha with slip and load held; C_eff with the loads following):"]
    rows = [[str(i + 1), f"{lin.positions[i]:+.4g}",
             f"{to_shown('cornering_stiffness', axles[i]):.5g}",
             f"{to_shown('cornering_stiffness', axles_effective[i]):.5g}",
             f"{lin.steer_ratios[i]:.4g}"]
            for i in range(len(lin.positions))]
    lines.append(table(["axle", "x [m]", "C [kN/rad]", "C_eff [kN/rad]", "steer ratio"], rows))
    lines += ["", f"Longitudinal slip stiffness dFx/ds per side: left "
                  f"{to_shown('longitudinal_stiffness', sides['left']):.5g} kN, "
                  f"right {to_shown('longitudinal_stiffness', sides['right']):.5g} kN (per unit slip)", "", "Per contact:"]
    rows = [[c.name, f"{to_shown('normal_force', c.normal_force):.5g}", f"{c.slip:.4g}",
             f"{to_shown('slip_angle', c.slip_angle):.4g}", f"{to_shown('cornering_stiffness', c.cornering):.5g}",
             f"{to_shown('cornering_stiffness', c.cornering_effective):.5g}",
             f"{to_shown('longitudinal_stiffness', c.longitudinal):.5g}"]
            for c in result.contacts]
    lines.append(table(["contact", "Fz [kN]", "slip [-]", "slip angle [deg]", "C [kN/rad]", "C_eff [kN/rad]",
                        "C_s [kN]"], rows))
    lines += _roll_lines(result)
    lines += ["", f"Modes of the exact Jacobian in ({', '.join(lin_model.state_names)}): "
                  f"{'stable' if lin_model.stable else 'UNSTABLE'}"]
    rows = [[f"{m.eigenvalue.real:.4g}{m.eigenvalue.imag:+.4g}j", f"{m.natural_frequency:.4g}",
             f"{m.damping_ratio:.4g}", "inf" if math.isinf(m.time_constant) else f"{m.time_constant:.4g}"]
            for m in lin_model.modes]
    lines.append(table(["eigenvalue [1/s]", "omega_n [rad/s]", "damping ratio", "time constant [s]"], rows))
    if result.sensitivities is not None and top > 0:
        sens = result.sensitivities
        unit = kind.unit
        if abs(sens.steering_input) < 1e-12:
            lines += ["", "Straight driving: the steering input is 0 by symmetry, and so are its sensitivities."]
        else:
            lines += ["", f"Parameters that matter most for the steering input ({sens.steering_input:.5g} {unit}): "
                          "elasticity = % change per % change"]
            rows = [[s.key, f"{s.value:.5g}", f"{s.steering:.4g}", f"{s.steering_elasticity:.4g}"]
                    for s in sens.top(top, "steering")]
            lines.append(table(["parameter", "value", "d steering/dp", "elasticity"], rows))
        lines += ["", "Parameters that matter most for S: change of S/(C L) per relative change of the parameter"]
        rows = [[s.key, f"{s.value:.5g}", f"{s.bayar:.4g}", f"{s.bayar_normalised:.4g}"] for s in sens.top(top, "bayar")]
        lines.append(table(["parameter", "value", "dS/dp", "p dS/dp / (C L)"], rows))
    return "\n".join(lines)
