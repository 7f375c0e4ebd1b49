"""The stability report's text: the Markdown sections of :func:`handling.report.stability.write_report`
and the formatting of their numbers.
"""

from __future__ import annotations

import math
from typing import Callable, Mapping, Protocol, Sequence

import numpy as np

from ..errors import TrimError
from ..model import LinearCriteria
from ..stability import (GAIN_STEERING_INPUT, ConstantInputSweep, ConstantRadiusSweep, StabilityResult)
from ..vehicle import Vehicle, steering_kind
from .text import tidy_values


class Study(Protocol):
    """What the text reads of a vehicle's study (:class:`handling.report.stability.VehicleStudy`)."""

    @property
    def label(self) -> str: ...
    @property
    def vehicle(self) -> Vehicle: ...
    @property
    def static(self) -> StabilityResult: ...
    @property
    def points(self) -> Mapping[tuple[float, float], StabilityResult]: ...
    @property
    def radius_sweeps(self) -> Mapping[float, ConstantRadiusSweep]: ...
    @property
    def gains(self) -> ConstantInputSweep: ...


class Grid(Protocol):
    """What the text reads of the report's grid (:class:`handling.report.stability.ReportGrid`)."""

    @property
    def radii(self) -> tuple[float, ...]: ...
    @property
    def speeds(self) -> tuple[float, ...]: ...
    @property
    def gain_speeds(self) -> tuple[float, ...]: ...
    @property
    def points(self) -> tuple[tuple[float, float], ...]: ...


def linear_of(result: StabilityResult) -> LinearCriteria:
    """A point's linear criteria (:class:`TrimError` with its message where it has none)."""
    if result.linear is None:
        raise TrimError(result.message)
    return result.linear


def number_text(value: float | None, digits: int = 4, scale: float = 1.0) -> str:
    if value is None:
        return "–"
    value = float(value)
    if math.isnan(value):
        return "–"
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    return f"{value * scale:.{digits}g}"


def md_table(headers: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def steering_text(steering: str, value: float) -> str:
    return steering_kind(steering).format(value)


def first_change(sweep: ConstantRadiusSweep | ConstantInputSweep, which: str) -> str:
    change = sweep.leaves_neutral(which)
    if change is None:
        return "neutral throughout" if sweep.points else "–"
    if change["from"] is None:
        return f"{change['to']} from the first point ({number_text(change['speed'], 3)} m/s)"
    return f"→ {change['to']} at {number_text(change['speed'], 3)} m/s, a_y {number_text(change['lateral_acceleration'], 2)} m/s²"


def _summary_lines(studies: Sequence[Study], grid: Grid, section: Callable[[str], str]) -> list[str]:
    """The summary: each vehicle's classification at the operating points, where it leaves neutral, where its gains end."""
    lines: list = []
    lines += [section("Summary"), ""]
    headers = ["vehicle", "static (linear)"] + [f"{r:g} m / {v:g} m/s" for r, v in grid.points] + [
        "leaves neutral, 100 m (trims)", "leaves neutral, 100 m (linear)", "gains: end of steady states"]
    rows = []
    for s in studies:
        static = linear_of(s.static)
        row = [s.label, f"{static.classification} ({static.static_margin:.1e})"]
        for key in grid.points:
            res = s.points[key]
            row.append(f"{linear_of(res).classification} (SM {linear_of(res).static_margin:.3g})" if res.success else
                       "no steady state")
        row += [first_change(s.radius_sweeps[100.0], "trim"), first_change(s.radius_sweeps[100.0], "linear"),
                f"none above {s.gains.end_speed:.3g} m/s input" if s.gains.end_speed is not None else
                f"steady up to {max(grid.gain_speeds):g} m/s input"]
        rows.append(row)
    lines += [md_table(headers, rows), ""]
    return lines


def _points_lines(studies: Sequence[Study], grid: Grid, section: Callable[[str], str]) -> list[str]:
    """The linear criteria at the operating points (S, SM, K, L_eq, the eigenvalues)."""
    lines: list = []
    lines += [section("Linear criteria at the operating points"), ""]
    headers = ["vehicle", "point", "steering input", "a_y (body) [m/s²]", "S [kN m/rad]", "SM", "SM (load transfer)",
               "class", "K [s²/m²]", "K published [s²/m²]", "L_eq [m]", "char./crit. speed [m/s]",
               "eigenvalues [1/s]", "stable"]
    rows = []
    for s in studies:
        for key, res in [("static", s.static)] + [(f"{r:g} m / {v:g} m/s", s.points[(r, v)]) for r, v in grid.points]:
            if not res.success:
                rows.append([s.label, key, "no steady state"] + ["–"] * (len(headers) - 3))
                continue
            # straight driving's a_y, σ at rounding level (4.85e-30) are 0 (report.text.tidy_values)
            assert res.trim is not None and res.linearisation is not None and res.linear_effective is not None
            state, _, outputs = res.trim.solution()
            lin, out = linear_of(res), tidy_values({**outputs, "r": state["r"]})
            eig = ", ".join(f"{l.real:.3g}{l.imag:+.2g}j" if abs(l.imag) > 0 else f"{l.real:.3g}"
                            for l in res.linearisation.eigenvalues)
            rows.append([s.label, key, steering_text(s.vehicle.steering, out["steering_input"]),
                         number_text(out["lateral_acceleration"], 3), number_text(lin.S / 1e3, 4), number_text(lin.static_margin, 3),
                         number_text(res.linear_effective.static_margin, 3), lin.classification,
                         number_text(lin.stability_factor, 3), number_text(lin.stability_factor_published, 3),
                         number_text(lin.equivalent_wheelbase, 4), f"{lin.speed_kind} {number_text(lin.speed, 3)}", eig,
                         "yes" if res.linearisation.stable else "NO"])
    lines += [md_table(headers, rows), "",
              "K: Ackermann −mS/(C Q_eff − S²), skid K_skid = −mS/(CQ − S² + C C_x t²/2); 'published' is the "
              "thesis's −mS/(CQ − S²), which leaves out the yaw damping C_x t²/2 of the locked drive.", ""]
    return lines


def _stiffness_lines(studies: Sequence[Study], key: tuple[float, float], section: Callable[[str], str]) -> list[str]:
    """The axles' cornering and the sides' longitudinal stiffnesses at the point ``key``."""
    lines: list = []
    lines += [section(f"Cornering and longitudinal stiffness at {key[0]:g} m / {key[1]:g} m/s"), ""]
    n_max = max(s.vehicle.axle_count for s in studies)
    headers = ["vehicle"] + [f"axle {i + 1} C [kN/rad]" for i in range(n_max)] + [
        "static C_i/F_z,i spread", "C_x left [kN]", "C_x right [kN]"]
    rows = []
    for s in studies:
        res = s.points[key]
        if not res.success:
            rows.append([s.label] + ["–"] * (len(headers) - 1))
            continue
        axle, effective, sides = (res.axle_cornering_stiffness, res.axle_cornering_stiffness_effective,
                                  res.side_longitudinal_stiffness)
        assert axle is not None and effective is not None and sides is not None  # a point analysed at its trim
        stiff = [f"{c / 1e3:.4g} ({e / 1e3:.4g})" for c, e in zip(axle, effective)]
        stiff += ["–"] * (n_max - len(stiff))
        ratio = np.array([c.cornering / c.normal_force for c in s.static.contacts])
        rows.append([s.label] + stiff + [f"{(ratio.max() - ratio.min()) / ratio.mean():.1e}",
                                         number_text(sides["left"] / 1e3, 4),
                                         number_text(sides["right"] / 1e3, 4)])
    lines += [md_table(headers, rows), "",
              "In brackets: the effective stiffness with the loads following a sideslip perturbation (load transfer). "
              "'Static spread' is the relative spread of C/F_z over all contacts in straight running at 1 m/s: "
              "equal (peak·E·μ) for equal shape exponents, hence S ≈ 0.", ""]
    return lines


def _sensitivity_lines(studies: Sequence[Study], key: tuple[float, float], section: Callable[[str], str]) -> list[str]:
    """The parameters that matter most at the point ``key`` (exact elasticities)."""
    lines: list = []
    lines += [section(f"Parameters that matter most at {key[0]:g} m / {key[1]:g} m/s"), "",
              "Elasticity of the steering input (% per %) and change of S/(C L) per relative change of the parameter, "
              "exact derivatives with the trim re-solved.", ""]
    headers = ["vehicle", "steering input: top 5 (elasticity)", "S/(C L): top 5 (per relative change)"]
    rows = []
    for s in studies:
        res = s.points[key]
        if not res.success or res.sensitivities is None:
            rows.append([s.label, "–", "–"])
            continue
        sens = res.sensitivities
        rows.append([s.label, ", ".join(f"{p.key} {p.steering_elasticity:+.3g}" for p in sens.top(5, "steering")),
                     ", ".join(f"{p.key} {p.bayar_normalised:+.3g}" for p in sens.top(5, "bayar"))])
    lines += [md_table(headers, rows), ""]
    return lines


def _radius_lines(studies: Sequence[Study], grid: Grid, names: Mapping[str, str],
                  section: Callable[[str], str]) -> list[str]:
    """Constant radius: the last steady speeds and the agreement of trims and linear model."""
    lines: list = []
    lines += [section("Constant radius: steering input against speed"), "", f"![steering input]({names['steering']})", ""]
    headers = ["vehicle"] + [f"R {r:g} m: last steady speed [m/s]" for r in grid.radii] + [
        f"R {r:g} m: trims vs linear agree" for r in grid.radii]
    rows = []
    for s in studies:
        row = [s.label]
        for r in grid.radii:
            sw = s.radius_sweeps[r]
            last = sw.points[-1].speed if sw.points else math.nan
            row.append(f"{last:.3g}" + (f" (none above {sw.end_speed:.4g})" if sw.end_speed is not None else ""))
        row += [f"{100 * s.radius_sweeps[r].agreement:.0f} %" if s.radius_sweeps[r].points else "–" for r in grid.radii]
        rows.append(row)
    lines += [md_table(headers, rows), ""]
    return lines


def _gains_lines(studies: Sequence[Study], variant: Study | None, grid: Grid, names: Mapping[str, str],
                 section: Callable[[str], str]) -> list[str]:
    """Constant steering input: the gains against speed (and of the shape-exponent variant)."""
    lines: list = []
    lines += [section("Constant steering input: gains against speed"), "", f"![gains]({names['gains']})", ""]
    headers = ["vehicle", "r/δ at 1 m/s [1/s]", "r/δ at the last point [1/s]", "last vehicle speed [m/s]",
               "end of steady states", "leaves neutral (trims)", "leaves neutral (linear)", "agree"]
    rows = []
    for s in [*studies, *([variant] if variant else [])]:
        g = s.gains
        if not g.points:
            rows.append([s.label] + ["–"] * (len(headers) - 1))
            continue
        gains = g.gains()
        rows.append([s.label, number_text(gains["yaw_rate_gain"][0], 4), number_text(gains["yaw_rate_gain"][-1], 4),
                     number_text(gains["speed"][-1], 4),
                     f"no steady state above {g.end_speed:.4g} m/s speed input" if g.end_speed is not None else
                     "steady states over the whole range", first_change(g, "trim"), first_change(g, "linear"),
                     f"{100 * g.agreement:.0f} %"])
    lines += [md_table(headers, rows), ""]
    return lines


def markdown(studies: Sequence[Study], variant: Study | None, grid: Grid, tolerance: float, quick: bool,
             names: Mapping[str, str], claims: Sequence[Mapping[str, str]]) -> str:
    numbers = iter(range(1, 100))

    def section(title: str) -> str:
        return f"## {next(numbers)}. {title}"

    lines = ["# Handling stability report", "",
             "Vehicles (ground): " + ", ".join(f"{s.label} ({s.vehicle.ground.label})" for s in studies) + ". "
             f"Grid: {'quick (CI)' if quick else 'full'} — constant radius {', '.join(f'{r:g}' for r in grid.radii)} m at "
             f"{len(grid.speeds)} speeds {min(grid.speeds):g}–{max(grid.speeds):g} m/s; constant steering input "
             f"{GAIN_STEERING_INPUT:g} at {len(grid.gain_speeds)} speed inputs {min(grid.gain_speeds):g}–"
             f"{max(grid.gain_speeds):g} m/s.", "",
             f"Classification: static margin SM = −S/(C·L), S = Σ x_i C_i (Bayar), C = Σ C_i, L the contact span; "
             f"understeer SM > {tolerance:g}, oversteer SM < −{tolerance:g}, neutral in between. "
             "Linear: numeric cornering stiffnesses C = −∂F_y/∂α (slip and load held) at each trim. Trims: "
             "K_trim measured from the steady states (constant radius: (dδ/da_y)/(R δ₀); constant input: "
             "κ₀ d(1/κ)/d(V²)), shown on the same scale as SM = K_trim (C Q_eff − S²)/(m C L). "
             "Derivatives along the sweeps are exact (implicit-function theorem on the trim equations) "
             "with the speed-dependent rolling resistance and drag held (see Notes).", ""]
    key = (100.0, 7.0) if (100.0, 7.0) in grid.points else grid.points[0]  # the stiffnesses' and sensitivities' point
    lines += _summary_lines(studies, grid, section)
    lines += _points_lines(studies, grid, section)
    lines += _stiffness_lines(studies, key, section)
    lines += _sensitivity_lines(studies, key, section)
    lines += _radius_lines(studies, grid, names, section)
    lines += _gains_lines(studies, variant, grid, names, section)

    # 7. gradient and bands
    lines += [section("Understeer gradient against lateral acceleration"), "", f"![understeer gradient]({names['gradient']})",
              "", section("Classification bands"), "", f"![classification bands]({names['bands']})", ""]
    if variant is not None:
        lines += [section("Shape exponents 12 / 10.7 / 9.4 on the ASWV (thesis Fig. 50)"), "",
                  f"![variant]({names['variant']})", ""]

    # claims: only where the thesis's own vehicles are analysed
    if claims:
        lines += [section("The thesis's claims (docs/design.md §7), checked against these results"), "",
                  "For the vehicles of the thesis with their shipped parameters only.", ""]
        lines += [md_table(["claim", "verdict", "evidence"], [[c["claim"], c["verdict"], c["evidence"]]
                                                               for c in claims]),
                  "", "Claims 8 (point turn) and 9 (sprocket torques, μ_t) are outside this report.", ""]
    lines += ["## Notes", "",
              "- Speed-dependent resistances: along a sweep the rolling resistance F_z(f_r + k_r V) and the drag "
              "change with speed and shift the slips without any lateral acceleration; as a_y → 0 that dominates "
              "d(steering)/da_y. The gradients here hold them at their local values (exactly: a speed change dV acts "
              "as df_r = k_r dV and dρ/ρ = dV/V + du/u, whose effects are known from the parameter derivatives). The "
              "total derivative is kept in the data as `gradient_total`.",
              "- Below about 2 m/s the smoothing |V_p| ≈ sqrt(V_p² + ε²), ε = 0.01 m/s, of the slip definition still "
              "shifts the constant-input K_trim (by up to ~0.006 in SM at 1 m/s on the skid steerers).",
              "- All derivatives (Jacobians, stiffnesses, sensitivities, gradients) are CasADi's exact ones; no finite "
              "differences are used.", ""]
    return "\n".join(lines)


__all__ = ["first_change", "markdown", "md_table", "number_text", "steering_text"]
