"""The command line's vocabulary: every option of every ``handling`` command, with the one
meaning and the one unit it has wherever it appears.

Written down once here; the README's table is this table (tests/test_cli_vocabulary.py checks
both ways), and the same test walks every subcommand's parser: an option that is not here, that is
a flag in one command and takes a value in another, or whose help does not state this unit, fails
it. Angles and angular rates are degrees on the command line (SI inside, :mod:`handling.units`).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Term:
    """One option: what it means, its unit (``-`` dimensionless, ``FILE``/``FOLDER`` a path, empty
    for a flag or a name), whether it takes a value, and the words its help must contain to state
    the unit (None: nothing to check)."""

    meaning: str
    unit: str = ""
    value: bool = True
    mention: str | None = None


#: option -> its term (alphabetical)
VOCABULARY: dict[str, Term] = {
    "--amplitude": Term("sine sweep: the steering input's amplitude", "deg or σ", mention="degrees"),
    "--contacts": Term("per-contact tables and CSV columns", value=False),
    "--course": Term("lane change: iso3888-1 or iso3888-2, scaled with the vehicle's width"),
    "--cross-slope": Term("the ground's slope across the vehicle (+: left side higher)", "deg", mention="degrees"),
    "--csv": Term("write the table as CSV to this file (- for standard output); SI units in the column names",
                  "FILE", mention="CSV"),
    "--direction": Term("the turn's direction: left or right"),
    "--driver": Term("closed loop: preview, a driver file or optimal"),
    "--dry-run": Term("check the specification and show the plan; solve nothing", value=False),
    "--duration": Term("simulated time", "s", mention="s"),
    "--equilibria": Term("every steady state at each point, with its stability and branch", value=False),
    "--find-max-speed": Term("the highest entry speed at which the course is passed", value=False),
    "--fraction": Term("inner-track slowdown: the inner side's final speed fraction", "-"),
    "--frequency": Term("a frequency range LOW:HIGH", "Hz", mention="Hz"),
    "--grade": Term("the road's grade (+ uphill)", "deg", mention="degrees"),
    "--input-table": Term("table maneuver: a CSV of the inputs against t", "FILE", mention="CSV"),
    "--integrator-tolerance": Term("cvodes's relative and absolute tolerance", "-", mention="tolerance"),
    "--json": Term("print the result as JSON (SI; null where undefined)", value=False, mention="JSON"),
    "--lateral-acceleration": Term("body-axis lateral acceleration a_y (ISO 8855)", "m/s^2", mention="m/s^2"),
    "--maneuver": Term("the maneuver simulated"),
    "--max-points": Term("refuse grids with more points", "-"),
    "--max-sideslip": Term("cap the envelope at this sideslip", "deg", mention="degrees"),
    "--max-variants": Term("refuse sweeps with more variants", "-"),
    "--max-yaw-rate": Term("cap the envelope at this yaw rate", "deg/s", mention="deg/s"),
    "--method": Term("the integrator: cvodes, rk or collocation"),
    "--mirror": Term("lane change: the mirror-image course", value=False),
    "--no-lag": Term("without the contacts' relaxation lengths", value=False),
    "--no-powertrain": Term("without the [powertrain] and the steering lock", value=False),
    "--no-progress": Term("no progress bar", value=False),
    "--no-roll": Term("without the [suspension]: the thesis's rigid load transfer", value=False),
    "--no-variant": Term("report: without the ASWV shape-exponent variant", value=False),
    "--out": Term("where the output goes: a folder (report, sweep) or a vehicle file (design)", "FOLDER or FILE"),
    "--overwrite": Term("sweep: replace another specification's results in the folder", value=False),
    "--path": Term("path maneuver: a CSV of X, Y (m) and optionally speed", "FILE", mention="CSV"),
    "--plot": Term("draw the figure to this file (.png, .pdf, .svg)", "FILE"),
    "--points": Term("how many frequencies in the range", "-"),
    "--quick": Term("report: a reduced speed grid", value=False),
    "--quiet": Term("print nothing on stdout (errors still on stderr; `--csv -` still writes)", value=False),
    "--radius": Term("turn radius R (+ left, - right, inf straight)", "m", mention="m"),
    "--ramp-time": Term("the rise time of a step or a spin-up", "s", mention="s"),
    "--rate": Term("output sample rate", "Hz", mention="Hz"),
    "--scheduler": Term("sweep: a Dask scheduler's address, tcp://host:port"),
    "--show": Term("one shipped name or TOML file, shown with every key"),
    "--sigma": Term("skid-steering input σ = (V_R - V_L)/((V_R + V_L)/2)", "-", mention="sigma"),
    "--slip": Term("slips i = 1 - V/V_p in [0, 1]", "-"),
    "--slowdown-time": Term("inner-track slowdown: its length", "s", mention="s"),
    "--speed": Term("vehicle speed V", "m/s", mention="m/s"),
    "--speed-ramp": Term("ramp: start and length of the speed ramp", "s", mention="s"),
    "--start": Term("the time the input change starts", "s", mention="s"),
    "--steer-angle": Term("Ackermann vehicles: steer angle δ", "deg", mention="degrees"),
    "--steering-ramp": Term("ramp: start and length of the steering ramp", "s", mention="s"),
    "--step-angle": Term("step steer, Ackermann vehicles: the steer-angle step", "deg", mention="degrees"),
    "--step-sigma": Term("step steer, skid steerers: the σ step", "-", mention="sigma"),
    "--step-size": Term("fixed-step integrators: the step", "s", mention="s"),
    "--table": Term("trim: print every point, not a summary, beyond a screenful", value=False),
    "--terrain": Term("drive on a soft terrain: a shipped name or a terrain file"),
    "--thesis": Term("the thesis's model: --no-powertrain --no-roll --no-lag", value=False),
    "--threads": Term("sweep: threads of each chunk's batched trim", "-"),
    "--tolerance": Term("half-width of the neutral band of the static margin -S/(C L)", "-", mention="neutral band"),
    "--top": Term("how many most-sensitive parameters to list", "-"),
    "--track-speed": Term("tracked vehicles: the mean track speed (V_left + V_right)/2", "m/s", mention="m/s"),
    "--track-speed-left": Term("skid-steered tracked vehicles: the left track's speed", "m/s", mention="m/s"),
    "--track-speed-right": Term("skid-steered tracked vehicles: the right track's speed", "m/s", mention="m/s"),
    "--transition": Term("constant radius: the ramp from straight to turn inputs", "s", mention="s"),
    "--vehicle": Term("shipped vehicles or vehicle files, comma-separated: each in turn", mention="comma-separated"),
    "--verbose": Term("also show the package's debug notices on stderr", value=False),
    "--wheel-speed": Term("wheeled vehicles: the wheels' peripheral speed (skid: the mean of both sides)", "m/s",
                          mention="m/s"),
    "--wheel-speed-left": Term("skid-steered wheeled vehicles: the left side's wheel speed", "m/s", mention="m/s"),
    "--wheel-speed-right": Term("skid-steered wheeled vehicles: the right side's wheel speed", "m/s", mention="m/s"),
    "--yaw-rate": Term("yaw rate r", "deg/s", mention="deg/s"),
}
