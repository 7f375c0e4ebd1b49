"""Trim results for people and for tools: tables, summaries, CSV columns and JSON records.

Everything here starts from a :class:`~handling.trim.TrimBatch` (a single trim is a batch of one)
and goes through :func:`tidy` first, which applies the package's one convention for numbers that
are undefined or at rounding level (:func:`handling.report.text.tidy_values`):

* a yaw rate below :data:`NOISE_YAW_RATE` (1e-12 rad/s) is straight driving: the yaw rate is 0,
  the curvature 0 and the radius ∞;
* in straight driving, a lateral velocity, sideslip or lateral acceleration below
  :data:`NOISE_LATERAL` (1e-10 in SI units) is 0;
* a speed below :data:`NOISE_SPEED` (1e-9 m/s) is no speed: the speed and u, v are 0, the
  radius is 0 (a turn on the spot) and the sideslip, which has no direction, is undefined.

In text ∞ is ``∞`` and undefined is ``—``; in JSON both are ``null`` (with the curvature and the
yaw rate saying which it is); in CSV ``inf`` and ``nan``. All values in CSV and JSON are SI; the
steering input is named by its kind (``steer_angle_rad`` for an Ackermann vehicle, ``sigma`` for
a skid steerer) and every row carries the point that was asked for.
"""

from __future__ import annotations

import math
import os
from typing import Any, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..tabular import stack_tables, write_csv
from ..units import label, shown_unit, to_shown
from ..model import VehicleModel
from ..trim import SHORT_REASONS, TrimBatch, TrimResult
from ..trim.acceptance import short_reason
from ..vehicle import SteeringKind
from .text import NOISE_LATERAL, NOISE_SPEED, NOISE_YAW_RATE, UNDEFINED, number, table, tidy_values


#: Points up to which the command line prints the whole table (beyond it, a summary).
SCREENFUL = 40

#: The solution columns of a trim table and CSV, with their units, in order.
MAIN_OUTPUTS = ("speed", "radius", "lateral_acceleration", "sideslip", "torque_left", "torque_right", "power_left",
                "power_right", "turning_moment", "lateral_friction_coefficient")
#: What a steady state asks of the powertrain (vehicles with one: handling.model.powertrain), in order.
POWERTRAIN_OUTPUTS = ("engine_power", "engine_power_margin", "steering_drive_power", "steering_drive_margin",
                      "peripheral_speed_margin_left", "peripheral_speed_margin_right")
#: The roll model's (vehicles with suspensions in roll: handling.model.roll), in order.
ROLL_OUTPUTS = ("roll_angle", "load_transfer_ratio", "roll_gradient", "rollover_threshold", "static_stability_factor",
                "rollover_margin")
#: Per-contact quantities (``--contacts``), in order.
CONTACT_OUTPUTS = ("Fz", "Fx", "Fy", "sx", "sy", "alpha", "Vp", "delta")

_SUFFIX = {"m": "_m", "m/s": "_m_s", "rad/s": "_rad_s", "m/s^2": "_m_s2", "rad/s^2": "_rad_s2", "rad": "_rad",
           "N": "_N", "N m": "_N_m", "W": "_W", "1/m": "_1_m", "-": ""}


def column_name(name: str, unit: str) -> str:
    """A CSV column name with its unit: ``radius_m``, ``speed_m_s``, ``Fz_1L_N``, ``sigma``."""
    return name + _SUFFIX.get(unit, "_" + unit.replace("/", "_").replace(" ", "_"))


#: The outputs the noise rules of :func:`handling.report.text.tidy_values` read besides the state.
TIDIED = ("speed", "curvature", "radius", "sideslip", "lateral_acceleration", "steering_input", "roll_angle",
          "load_transfer_ratio")


def tidy(batch: TrimBatch, names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """The batch's state, inputs and outputs by name, with rounding-level noise made exact
    (:func:`handling.report.text.tidy_values`, which copies them).

    Parameters
    ----------
    batch : TrimBatch
    names : sequence of str, optional
        The outputs wanted (with those the noise rules read, :data:`TIDIED`); default every one.

    Returns
    -------
    dict
        ``u, v, r``, every input and the outputs asked for -> (N,) array (NaN where no steady state).
    """
    values = {name: batch.w[k] for k, name in enumerate(("u", "v", "r"))}
    values.update({name: batch.w[3 + k] for k, name in enumerate(batch.input_names)})
    wanted = None if names is None else set(names) | set(TIDIED)
    values.update(batch.outputs_named([name for name in batch.model_output_names if wanted is None or name in wanted]))
    return tidy_values(values)


def table_outputs(output_names: Sequence[str], contacts: bool = False) -> list[str]:
    """The model outputs a table of trims shows (:func:`csv_table`, :func:`summary_table`,
    :func:`grid_summary`) among ``output_names`` (a model's): what a run that only writes tables
    keeps (``TrimEngine.run(outputs=...)``)."""
    wanted = [*MAIN_OUTPUTS, *POWERTRAIN_OUTPUTS, *ROLL_OUTPUTS, *TIDIED, "yaw_rate", "mean_speed_input"]
    if contacts:
        wanted += [name for name in output_names if name.split("_")[0] in CONTACT_OUTPUTS]
    present = set(output_names)
    return [name for name in dict.fromkeys(wanted) if name in present]


def steering_column(kind: SteeringKind) -> str:
    """The CSV/JSON name of the steering input: ``steer_angle_rad`` or ``sigma``."""
    return kind.column


#: The quantities of a trim that may be specified, in the order of a table: key -> (unit, output).
_QUANTITY_ORDER = ("radius", "curvature", "speed", "steering_input", "mean_speed_input", "yaw_rate",
                   "lateral_acceleration")


def quantities(batch: TrimBatch, kind: SteeringKind, values: dict[str, np.ndarray]) -> list[tuple[str, str, np.ndarray]]:
    """One column per quantity: the two requested ones first (their values as asked, on every row),
    then the solved ones. Returns ``(key, SI unit, values)`` in order."""
    units = {"radius": "m", "curvature": "1/m", "speed": "m/s", "steering_input": kind.unit, "mean_speed_input": "m/s",
             "yaw_rate": "rad/s", "lateral_acceleration": "m/s^2"}
    requested = {}
    for row, key in enumerate(batch.spec.user_keys):
        name = "mean_speed_input" if key in ("track_speed", "wheel_speed_mean") else key
        name = kind.handling_name(name)
        requested[name] = batch.spec.user_values[row]
    columns = [(key, units.get(key, "rad" if key == "steer_angle" else "m/s"), value)
               for key, value in requested.items()]
    solved = {"r": "yaw_rate"}
    for key in _QUANTITY_ORDER:
        if key not in requested and key != "curvature":
            columns.append((key, units[key], values[next((k for k, v in solved.items() if v == key), key)]))
    for name in batch.input_names:
        if kind.handling_name(name) == name and name not in requested:
            columns.append((name, "m/s", values[name]))
    return columns


def _csv_key(key: str, kind: SteeringKind) -> str:
    return steering_column(kind) if key == "steering_input" else key


def csv_table(batch: TrimBatch, kind: SteeringKind, units: dict[str, str],
              contacts: bool = False) -> tuple[list[str], list[Any]]:
    """The CSV columns of a batch: ``(names, columns)``.

    One column per quantity, SI units in the names: the two requested quantities first (as asked,
    on every row), ``success``, ``reason``, then the solved quantities (radius, speed, the steering
    input — :func:`steering_column` —, the mean speed input, yaw rate, lateral acceleration, the
    side speeds), the sideslip, torques, powers, turning moment, μ_t, what the state asks of the
    powertrain (:data:`POWERTRAIN_OUTPUTS`, where the vehicle has one), the roll model's
    (:data:`ROLL_OUTPUTS`, where the vehicle has one), the residual and the pass
    that solved the point, with ``contacts`` every per-contact quantity, and ``message`` last.
    """
    names = [*_QUANTITY_ORDER, *MAIN_OUTPUTS, *POWERTRAIN_OUTPUTS, *ROLL_OUTPUTS]
    if contacts:
        names += [f"{label}_{contact}" for contact in batch.contact_names for label in CONTACT_OUTPUTS]
    values = tidy(batch, names)
    columns_by_quantity = quantities(batch, kind, values)
    names = []
    columns: list[Any] = []

    def add(name: str, column: ArrayLike) -> None:
        names.append(name)
        columns.append(column)

    for key, unit, column in columns_by_quantity[:2]:
        add(column_name(_csv_key(key, kind), unit if key != "steering_input" else "-"), column)
    add("success", batch.success)
    add("reason", np.asarray(batch.reasons, dtype=object))
    for key, unit, column in columns_by_quantity[2:]:
        add(column_name(_csv_key(key, kind), unit if key != "steering_input" else "-"), column)
    for name in MAIN_OUTPUTS:
        if name not in ("speed", "radius", "lateral_acceleration"):
            add(column_name(name, units[name]), values[name])
    for name in POWERTRAIN_OUTPUTS + ROLL_OUTPUTS:
        if name in values:
            add(column_name(name, units[name]), values[name])
    add("residual", batch.residual)
    add("solved_by", np.asarray(batch.solved_by, dtype=object))
    if contacts:
        for contact in batch.contact_names:
            for label in CONTACT_OUTPUTS:
                name = f"{label}_{contact}"
                add(column_name(name, units[name]), values[name])
    add("message", np.array(batch.messages, dtype=object))
    return names, columns


def write_trim_csv(path: str | os.PathLike[str], batch: TrimBatch, kind: SteeringKind, units: dict[str, str],
                   contacts: bool = False) -> None:
    """Write :func:`csv_table` to ``path`` (vectorised, atomically; :func:`handling.tabular.write_csv`)."""
    names, columns = csv_table(batch, kind, units, contacts)
    write_csv(path, names, columns)


def write_trims_csv(path: str | os.PathLike[str], trims: Sequence[tuple[TrimBatch, SteeringKind, dict[str, str]]],
                    contacts: bool = False) -> None:
    """Write the batches of several vehicles to one CSV: :func:`csv_table` of each under a first
    column ``vehicle``, the union of their columns (one vehicle: :func:`write_trim_csv`'s table,
    no ``vehicle`` column); see :func:`handling.tabular.stack_tables`."""
    if len(trims) == 1:
        write_trim_csv(path, *trims[0], contacts=contacts)
        return
    tables = [(batch.vehicle, *csv_table(batch, kind, units, contacts)) for batch, kind, units in trims]
    names, columns = stack_tables("vehicle", tables)
    last = names.index("message")  # the message last, as in one vehicle's table
    write_csv(path, names[:last] + names[last + 1:] + ["message"], columns[:last] + columns[last + 1:] + [columns[last]])


def _json_number(value: float) -> float | None:
    value = float(value)
    return value if math.isfinite(value) else None


def json_record(batch: TrimBatch, k: int, kind: SteeringKind, values: dict[str, np.ndarray] | None = None,
                contacts: bool = True) -> dict[str, Any]:
    """Point ``k`` as a JSON-ready dict (SI; ``null`` where a value is undefined or infinite)."""
    values = values if values is not None else tidy(batch)
    result = batch.point(k)
    data = result.to_dict()
    data["steering_input_kind"] = steering_column(kind)
    data["steering_input_unit"] = kind.unit
    if result.success:
        for key in ("speed", "radius", "sideslip", "yaw_rate", "lateral_acceleration", "steering_input"):
            data[key] = _json_number(values["r" if key == "yaw_rate" else key][k])
        data["curvature"] = _json_number(values["curvature"][k])
        data["state"] = {name: _json_number(values[name][k]) for name in ("u", "v", "r")}
        data["outputs"] = {name: _json_number(values[name][k]) for name in batch.output_names}
        if not contacts:
            data.pop("wheels", None)
    return data


def json_records(batch: TrimBatch, kind: SteeringKind, contacts: bool = True) -> list[dict[str, Any]]:
    """Every point as :func:`json_record`."""
    values = tidy(batch)
    return [json_record(batch, k, kind, values, contacts) for k in range(len(batch))]


def summary_table(batch: TrimBatch, kind: SteeringKind, model: VehicleModel | None = None) -> str:
    """One row per point, one column per quantity (the two requested ones first), in the units a
    person reads (degrees for angles and the yaw rate, kN m for torques, kW for the engine power),
    and the status (the few words of :func:`~handling.trim.acceptance.short_reason`; ``model``: the
    model whose parts explain their own codes)."""
    values = tidy(batch)
    columns = quantities(batch, kind, values)
    display = {"radius": "R [m]", "curvature": "curvature [1/m]", "speed": "V [m/s]", "steering_input": kind.label,
               "mean_speed_input": "mean speed input [m/s]", "yaw_rate": label("yaw_rate"),
               "lateral_acceleration": "a_y (body) [m/s^2]", "steer_angle": label("steer_angle", "steer angle δ")}
    headers = [display.get(key, f"{key} [m/s]") for key, _, _ in columns]
    headers += [label("sideslip"), label("torque_left", "torque L"), label("torque_right", "torque R")]
    engine = "engine_power" in values
    if engine:
        headers += [label("engine_power", "engine"), "power margin [-]"]
    rolling = "roll_angle" in values
    if rolling:
        headers += [label("roll_angle", "roll"), "LTR [-]"]
    headers.append("status")
    rows = []
    for k in range(len(batch)):
        ok = bool(batch.success[k])
        row = []
        for position, (key, _, column) in enumerate(columns):
            row.append(number(_shown(key, column[k], kind), 5) if (ok or position < 2) else UNDEFINED)
        if ok:
            row += [number(to_shown("sideslip", values["sideslip"][k]), 3),
                    number(to_shown("torque_left", values["torque_left"][k]), 4),
                    number(to_shown("torque_right", values["torque_right"][k]), 4)]
            if engine:
                row += [number(to_shown("engine_power", values["engine_power"][k]), 4),
                        number(values["engine_power_margin"][k], 3)]
            lifted = []
            if rolling:
                row += [number(to_shown("roll_angle", values["roll_angle"][k]), 3),
                        number(values["load_transfer_ratio"][k], 3)]
                lifted = [c for c in batch.contact_names if values[f"Fz_{c}"][k] <= 0.0]
            row.append(f"ok, {', '.join(lifted)} lifted" if lifted else "ok")
        else:
            code = str(batch.reasons[k])
            short = short_reason(model, code) if model is not None else SHORT_REASONS.get(code, code)
            row += [UNDEFINED] * (3 + 2 * engine + 2 * rolling) + [f"none: {short}"]
        rows.append(row)
    return table(headers, rows)


def contact_table(result: TrimResult) -> str:
    """Per-contact normal force, forces, slips and slip angle of one trim."""
    headers = ["contact", label("Fz"), label("Fx"), label("Fy"), "slip [-]", "lat. slip [-]", label("slip_angle")]
    rows = []
    for row in result.contacts:
        rows.append([f"{row['axle']}{row['side']}", number(to_shown("normal_force", row["normal_force"]), 5),
                     number(to_shown("longitudinal_force", row["longitudinal_force"]), 4),
                     number(to_shown("lateral_force", row["lateral_force"]), 4),
                     number(row["slip"], 4), number(row["lateral_slip"], 4),
                     number(to_shown("slip_angle", row["slip_angle"]), 4)])
    return table(headers, rows)


def grid_summary(batch: TrimBatch, kind: SteeringKind, written: Sequence[str] = ()) -> str:
    """A few lines for a grid too large to print: points, failures by reason, where the steering
    input is largest, the files written."""
    n = len(batch)
    ok = batch.success
    lines = [f"{n} points: {int(ok.sum())} steady states, {n - int(ok.sum())} without one"]
    reasons, counts = np.unique(np.asarray(batch.reasons[~ok], dtype=str), return_counts=True)
    for reason, count in sorted(zip(reasons, counts), key=lambda item: -item[1]):
        lines.append(f"  {count} x {reason}")
    if ok.any():
        values = tidy(batch, ("steering_input", "lateral_acceleration"))
        steering = np.where(ok, np.abs(values["steering_input"]), -np.inf)
        k = int(np.argmax(steering))
        point = ", ".join(f"{key} = {_display_point(key, batch.spec.user_values[row, k], kind)} "
                          f"{_display_unit(key, kind)}" for row, key in enumerate(batch.spec.user_keys))
        lines.append(f"largest steering input: {kind.format(values['steering_input'][k], 5)} at {point} (a_y = "
                     f"{number(values['lateral_acceleration'][k], 4)} m/s^2)")
    for path in written:
        lines.append(f"wrote {path}")
    if not written:
        lines.append("(--table prints every point; --csv FILE or --json give them to tools)")
    return "\n".join(lines)


def _display_unit(key: str, kind: SteeringKind) -> str:
    if key == "steering_input":
        return kind.display_unit
    return shown_unit(key, {"radius": "m", "curvature": "1/m", "lateral_acceleration": "m/s^2"}.get(key, "m/s"))


def _shown(key: str, value: float, kind: SteeringKind) -> float:
    """A trim quantity's value in the unit a person reads (:mod:`handling.units`; the steering
    input in its kind's)."""
    return kind.to_display(value) if key == "steering_input" else to_shown(key, value)


def _display_point(key: str, value: float, kind: SteeringKind) -> str:
    return number(_shown(key, value, kind), 5)
