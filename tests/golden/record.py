"""Golden outputs of the landed model (issue 24, "What must not change"): the cases and the recorder.

The refactor of the model layer must leave every number unchanged. This module defines the cases
once — :data:`CASES`, each a group, a name and a function of the package — and :func:`compute`,
which runs one and flattens its result into ``{key: value}``; ``tests/test_golden.py`` imports
both, so the test recomputes exactly what was recorded.

Record from a clean checkout of the landed code, never from a working tree others are editing::

    git worktree add /tmp/golden_base HEAD
    PYTHONPATH=/tmp/golden_base .venv/bin/python -P tests/golden/record.py
    git worktree remove --force /tmp/golden_base

The file ``tests/golden/golden.json`` holds ``{"meta": {...}, "cases": {group: {case: {key: value}}}}``,
one value a line. Keys are paths into the result (``outputs.Fz_1L``, ``eigenvalues.0.1``,
``t=1.5.r``). Values are JSON numbers (floats written with ``repr`` precision, so they read back
bit for bit), booleans, integers, strings or null. A non-finite float is written as the string
``"inf"``, ``"-inf"`` or ``"nan"`` (:func:`encode`); a null is the package's own None (its
``to_dict`` methods already write a non-finite number as None, and that is recorded as it is).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

GOLDEN = pathlib.Path(__file__).resolve().with_name("golden.json")

SHIPPED = ("aswv", "sswv", "6rwtv", "8rwtv", "10rwtv")

#: Ground-law parameters of the variants (those of tests/test_force_laws.py).
LAW_PARAMETERS = {
    "linear": dict(longitudinal_stiffness=8.0, lateral_stiffness=6.0),
    "magic_formula": dict(friction=0.8, stiffness_factor_x=10.0, shape_factor_x=1.65, peak_factor_x=1.0,
                          curvature_factor_x=0.1, stiffness_factor_y=8.0, shape_factor_y=1.3, peak_factor_y=0.95,
                          curvature_factor_y=-1.0),
}

#: Key parts the test does not compare exactly: prose that quotes numbers (its wording may change
#: with the units table; the outcome it explains is the ``reason``/``success`` beside it, compared),
#: and the rounding residue of converged trims — the scaled residual and the yaw acceleration of a
#: steady state (the residual of its yaw equation), near 1e-13 (compared to an absolute 1e-9).
PROSE = ("message", "messages", "maneuver")
NOISE = ("residual", "yaw_acceleration")


# ----------------------------------------------------------------------------- vehicles
def vehicle(label: str):
    """A vehicle by label: a shipped name, ``aswv_open`` (the open differential), ``<name>_<law>``
    (the ground law of :data:`LAW_PARAMETERS`) or ``<name>_on_<terrain>`` (a soft terrain)."""
    from handling import load_vehicle
    from handling.vehicle import Ground, with_terrain

    if "_on_" in label:
        base, terrain = label.split("_on_")
        return with_terrain(vehicle(base), terrain)
    for law, parameters in LAW_PARAMETERS.items():
        if label.endswith("_" + law):
            base = vehicle(label[:-len(law) - 1])
            ground = Ground(law=law, rolling_resistance=base.ground.rolling_resistance,
                            rolling_resistance_speed=base.ground.rolling_resistance_speed, **parameters)
            return dataclasses.replace(base, ground=ground)
    if label.endswith("_open"):
        return dataclasses.replace(vehicle(label[:-len("_open")]), driveline="open")
    shipped = load_vehicle(label)
    # the thesis's model: the golden outputs were recorded before the vehicles had a powertrain
    return shipped.as_thesis() if hasattr(shipped, "as_thesis") else (
        shipped.as_thesis() if hasattr(shipped, "without_powertrain") else shipped)


# ----------------------------------------------------------------------------- flattening
def encode(value) -> Any:
    """A JSON value: floats as they are, non-finite ones as "inf", "-inf", "nan"; NumPy scalars as
    Python ones."""
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return value
    if value is None or isinstance(value, str):
        return value
    raise TypeError(f"cannot record a {type(value).__name__}")


def flatten(value, prefix: str = "", into: dict | None = None) -> dict[str, Any]:
    """``{path: value}`` of a nested result (dicts, lists, tuples, arrays, complex numbers)."""
    into = {} if into is None else into
    if isinstance(value, dict):
        for key, item in value.items():
            flatten(item, f"{prefix}.{key}" if prefix else str(key), into)
    elif isinstance(value, (list, tuple, np.ndarray)):
        for k, item in enumerate(np.asarray(value, dtype=object).tolist() if isinstance(value, np.ndarray)
                                 else value):
            flatten(item, f"{prefix}.{k}" if prefix else str(k), into)
    elif isinstance(value, complex):
        flatten([value.real, value.imag], prefix, into)
    else:
        into[prefix] = encode(value)
    return into


# ----------------------------------------------------------------------------- the kinds of result
def _trim(label, **spec):
    from handling.trim import Trimmer

    return Trimmer(vehicle(label), compiled=False).solve(**spec).to_dict()


def _batch(label, **values):
    from handling.batch import batch_trim

    batch = batch_trim(vehicle(label), compiled=False, **values)
    data = batch.to_dict()
    data["outputs"] = {name: batch.output(name) for name in batch.output_names}
    data["solved_by"] = batch.solved_by.tolist()
    data["iterations"] = batch.iterations.tolist()
    return data


#: samples of a transient that are recorded (every one is compared where it is)
TRANSIENT_OUTPUTS = ("speed", "sideslip", "lateral_acceleration", "radius", "steering_input")


def _run(result, every: int, outputs=TRANSIENT_OUTPUTS) -> dict:
    """A simulation: its outcome and every ``every``-th sample of the states, inputs, the ``outputs``
    and the first contact's forces and slips."""
    first = result.contact_names[0]
    names = [*outputs, *(f"{q}_{first}" for q in ("Fz", "Fx", "Fy", "sx", "sy", "alpha"))]
    data = {"success": result.success, "message": result.message, "maneuver": result.maneuver,
            "samples": len(result.t), "stop_time": result.stop_time}
    for k in range(0, len(result.t), every):
        row = {"t": result.t[k], **{n: v[k] for n, v in result.states.items()},
               **{n: v[k] for n, v in result.inputs.items()}, **{n: result.outputs[n][k] for n in names}}
        data[f"sample{k}"] = row
    data["metrics"] = {key: value for key, value in result.metrics.items() if not callable(value)}
    return data


def _step_steer(label, speed, step, duration):
    from handling.simulate import step_steer

    return _run(step_steer(vehicle(label), speed=speed, step=step, duration=duration, start=0.5, rate=20.0), 4)


def _simulate(label, inputs, duration):
    from handling.simulate import simulate

    # a turn on the spot: its radius V/r is the ratio of V's rounding residue to r, not recorded
    return _run(simulate(vehicle(label), inputs, duration, rate=20.0), 4,
                [name for name in TRANSIENT_OUTPUTS if name != "radius"])


def _stability(label, sensitivities=False, **spec):
    from handling.stability import analyse

    return analyse(vehicle(label), sensitivities=sensitivities, **spec).to_dict()


def _limits(label, **which):
    from handling.limits import limits

    return limits(vehicle(label), **which).to_dict()


def _equilibria(label, radius, speed):
    from handling.limits import equilibria

    return equilibria(vehicle(label), radius, speed).to_dict()


SWEEP = {"vehicle": "8rwtv", "powertrain": False, "roll": False, "lag": False, "outputs": ["steering_input", "sideslip", "torque_left", "torque_right", "classification",
                                         "S", "K"],
         "chunk_size": 4, "vary": {"cg_height": [0.9, 1.3]}, "points": {"radius": [15.0, 100.0], "speed": [3.0, 12.0]}}


def _sweep():
    from handling import sweep

    with tempfile.TemporaryDirectory() as out:
        result = sweep.run_sweep(SWEEP, out, progress=False, threads=1, log=lambda text: None)
        rows = sweep.read_results(out).to_pylist()
    return {"success": result.success, "rows": rows}


DESIGN = {"vehicle": "8rwtv", "powertrain": False, "roll": False, "lag": False, "vary": {"shape[1]": [8.0, 14.0]},
          "targets": [{"quantity": "static_margin", "radius": 100.0, "speed": 7.0, "value": 0.0}]}


def _design():
    from handling.design import design, spec_from_dict

    data = design(spec_from_dict(DESIGN)).to_dict()
    data.pop("file")
    return data


def _follow(label, course, speed, duration=None):
    from handling.simulate import closed_loop, courses

    path = {"circle": lambda: courses.circle(30.0, lead_in=10.0, length=40.0),
            "straight": lambda: courses.straight(20.0)}[course]()
    run = closed_loop.follow(vehicle(label), path, speed, duration=duration, rate=10.0)
    data = _run(run, 5)
    data["metrics"] = {key: value for key, value in run.metrics.items() if isinstance(value, (int, float, str, bool))}
    return data


# ----------------------------------------------------------------------------- the cases
@dataclass(frozen=True)
class Case:
    """One recorded computation: ``run(*args, **kwargs)`` gives a nested result."""

    group: str
    name: str
    run: Callable[..., Any]
    args: tuple = ()
    kwargs: dict = dataclasses.field(default_factory=dict)


def _cases() -> list[Case]:
    cases = []
    trims = {"r50_v8": dict(radius=50.0, speed=8.0), "r-30_v5": dict(radius=-30.0, speed=5.0),
             "straight_v10": dict(radius=math.inf, speed=10.0), "ay2_v10": dict(lateral_acceleration=2.0, speed=10.0),
             "yaw0.1_v6": dict(yaw_rate=0.1, speed=6.0), "r10_v15_beyond": dict(radius=10.0, speed=15.0),
             "r15_v12_beyond": dict(radius=15.0, speed=12.0)}
    firm = [*SHIPPED, "aswv_open", "aswv_linear", "aswv_magic_formula", "aswv_open_magic_formula", "8rwtv_linear",
            "8rwtv_magic_formula"]
    for label in firm:
        for name, spec in trims.items():
            cases.append(Case("trim", f"{label}/{name}", _trim, (label,), spec))
    grid = dict(radius=[15.0, 30.0, 100.0, 1000.0, math.inf], speed=[3.0, 8.0, 14.0])
    for label in [*SHIPPED, "aswv_open", "aswv_linear", "8rwtv_magic_formula"]:
        cases.append(Case("batch", label, _batch, (label,), grid))
    cases.append(Case("batch", "8rwtv_pairs", _batch, ("8rwtv",),
                      dict(grid=False, lateral_acceleration=[1.0, 3.0, 9.0], speed=[5.0, 10.0, 15.0])))
    soft = {"r50_v4": dict(radius=50.0, speed=4.0), "straight_v5": dict(radius=math.inf, speed=5.0),
            "r15_v8": dict(radius=15.0, speed=8.0)}
    for label in ("8rwtv_on_dry_sand", "8rwtv_on_sandy_loam", "aswv_on_sandy_loam", "sswv_on_dry_sand"):
        for name, spec in soft.items():
            cases.append(Case("soft_ground", f"{label}/{name}", _trim, (label,), spec))
    for label in [*SHIPPED, "aswv_open"]:
        for name, spec in {"r100_v7": dict(radius=100.0, speed=7.0), "r40_v10": dict(radius=40.0, speed=10.0)}.items():
            cases.append(Case("stability", f"{label}/{name}", _stability, (label,), spec))
    cases.append(Case("stability", "8rwtv/r100_v7_sensitivities", _stability, ("8rwtv",),
                      dict(sensitivities=True, radius=100.0, speed=7.0)))
    cases.append(Case("stability", "aswv_magic_formula/r100_v7", _stability, ("aswv_magic_formula",),
                      dict(radius=100.0, speed=7.0)))
    for label in [*SHIPPED, "aswv_open"]:
        cases.append(Case("limits", f"{label}/speeds", _limits, (label,), dict(speeds=[5.0, 12.0])))
    cases.append(Case("limits", "8rwtv/radii", _limits, ("8rwtv",), dict(radii=[30.0])))
    # 8RWTV: one root, and 1 % outside its tightest radius at 10 m/s (14.03 m) two, either side of the
    # fold; ASWV: roots off the branch connected to straight driving (tests/test_equilibria.py)
    for label, radius, speed in (("8rwtv", 20.0, 10.0), ("8rwtv", 14.171, 10.0), ("aswv", 36.398410737100335, 16.0)):
        cases.append(Case("equilibria", f"{label}/r{radius:g}_v{speed:g}", _equilibria, (label, radius, speed)))
    for label, step in (("aswv", 0.02), ("aswv_open", 0.02), ("8rwtv", 0.05), ("sswv", 0.05)):
        cases.append(Case("transient", f"{label}/step_steer", _step_steer, (label, 10.0, step, 1.5)))
    cases.append(Case("transient", "6rwtv/point_turn_from_rest", _simulate,
                      ("6rwtv", {"track_speed_left": -3.0, "track_speed_right": 3.0}, 1.0)))
    cases.append(Case("sweep", "8rwtv_cg_height", _sweep))
    cases.append(Case("design", "8rwtv_neutral_shape", _design))
    for label in ("8rwtv", "aswv"):
        cases.append(Case("closed_loop", f"{label}/circle", _follow, (label, "circle", 8.0)))
    cases.append(Case("closed_loop", "8rwtv/circle_cut_short", _follow, ("8rwtv", "circle", 6.0, 3.0)))
    return cases


CASES: list[Case] = _cases()


def compute(case: Case) -> dict[str, Any]:
    """The flattened result of one case."""
    return flatten(case.run(*case.args, **case.kwargs))


def groups() -> list[str]:
    """The case groups, in order."""
    return list(dict.fromkeys(case.group for case in CASES))


def main() -> None:
    import handling

    origin = pathlib.Path(handling.__file__).resolve().parent.parent
    try:
        commit = subprocess.run(["git", "-C", str(origin), "rev-parse", "HEAD"], capture_output=True, text=True,
                                check=True).stdout.strip()
        dirty = bool(subprocess.run(["git", "-C", str(origin), "status", "--porcelain", "--", "handling"],
                                    capture_output=True, text=True, check=True).stdout.strip())
    except (OSError, subprocess.CalledProcessError):
        commit, dirty = "unknown", None
    import casadi

    cases: dict[str, dict[str, dict]] = {}
    for case in CASES:
        cases.setdefault(case.group, {})[case.name] = compute(case)
        print(f"{case.group:12s} {case.name}", file=sys.stderr)
    meta = {"recorded_from": str(origin), "commit": commit, "handling_modified": dirty,
            "handling": handling.__version__, "casadi": casadi.__version__, "numpy": np.__version__,
            "values": sum(len(v) for g in cases.values() for v in g.values()),
            "encoding": "non-finite floats as the strings 'inf', '-inf', 'nan'; null is the package's None"}
    text = json.dumps({"meta": meta, "cases": cases}, indent=1, allow_nan=False, ensure_ascii=False)
    GOLDEN.write_text(text + "\n", encoding="utf-8")
    print(f"{meta['values']} values of {len(CASES)} cases from {origin} ({commit}) -> {GOLDEN}", file=sys.stderr)


if __name__ == "__main__":
    main()
