"""Benchmark: the package (CasADi virtual machine, and compiled to C) against the SciPy peer.

``python -m handling_analysis.benchmark [--quick] [--repeat N]`` runs, in one process on this machine:

1. a single trim (10RWTV, 100 m, 7 m/s, warm-started from the 7.2 m/s solution);
2. a radius × speed sweep of the 10RWTV (100 × 100 = 10 000 points; 10 × 10 with ``--quick``);
3. a 20 s maneuver with outputs at 100 Hz (10RWTV, from straight driving at 7 m/s into the
   inputs of the 100 m trim);
4. the five-vehicle stability report (``handling report``): its computations — constant-radius
   and constant-input sweeps with the linear criteria, modes and understeer gradient at every
   trim, sensitivities at the operating points, for the five vehicles and the ASWV exponent
   variant — against :mod:`analysis.numpy_report`, then the whole report with its figures;

each with :mod:`analysis.numpy_model` (NumPy right-hand side, ``scipy.optimize.fsolve``,
``scipy.integrate.solve_ivp``), the package on CasADi's virtual machine, and the package with
its Functions compiled to C; the single trim and the 10RWTV sweep also with
:mod:`analysis.control_peer` (the same NumPy model as a python-control ``NonlinearIOSystem``,
trimmed by ``control.find_operating_point``; "not installed" without python-control). Every
case first checks that its implementations give the same answers. It prints a Markdown table
(median of repeated runs) with the ratios, the compile time, the import plus first trim of a
cached vehicle (a fresh process, started as an installed package: with its bytecode), and the
peak resident memory; without ``--quick`` also the
compiles of the open-differential ASWV and the first use of the 10RWTV on sandy loam (its first
trim, ``StabilityAnalyser(compiled=True)`` and first analysis), each from an empty cache.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import csv
import dataclasses
import math
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

from handling import load_vehicle
from handling.batch import BatchTrimmer, batch_trim
from handling.cli import main as cli_main
from handling.cli.arguments import number_list
from handling.model.compiled import compiler
from handling.simulate import Constant, simulate
from handling.report.stability import FULL_GRID, QUICK_GRID, VARIANT_SHAPES, study, write_report
from handling.stability import StabilityAnalyser
from handling.sweep import STABILITY_OUTPUTS, read_results
from handling.trim import Trimmer

from . import control_peer, numpy_report
from .numpy_model import NumpyVehicle

VEHICLE = "10rwtv"
#: The vehicle of the stability-output cases (the performance issue's 8RWTV).
STABILITY_VEHICLE = "8rwtv"

#: The command-line grid of the "one engine" target (49 591 points; a coarser one with --quick).
CLI_GRID = ("20:1000:2", "1:8:0.07")
CLI_GRID_QUICK = ("20:1000:20", "1:8:0.7")


#: The printed table's columns (the speed-ups are the peers' times over the package's).
COLUMNS = ("case", "SciPy peer", "python-control peer", "package, CasADi VM", "package, compiled C", "VM speed-up",
           "compiled speed-up", "compiled speed-up against python-control")


class Disagreement(RuntimeError):
    """Two implementations of one computation gave different answers."""


def agree(condition, message: str) -> None:
    """Raise :class:`Disagreement` unless ``condition`` (a check that ``python -O`` keeps)."""
    if not condition:
        raise Disagreement(message)


def _median_time(function, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def _peak_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def single_trim(repeat: int) -> dict:
    vehicle = load_vehicle(VEHICLE).as_thesis()
    vm, fast = Trimmer(vehicle, compiled=False), Trimmer(vehicle, compiled=True)
    start = vm.solve(radius=100.0, speed=7.2).check()
    guess = np.concatenate([start.x[:3], start.u])
    reference = vm.solve(radius=100.0, speed=7.0, guess=guess).check()
    peer = NumpyVehicle(vehicle)
    solution, ok, _ = peer.trim(100.0, 7.0, [start.state["v"], *start.u])
    agree(ok and np.allclose(solution[1:], reference.u, rtol=1e-8), "SciPy and package trims differ")
    compiled_result = fast.solve(radius=100.0, speed=7.0, guess=guess).check()
    agree(np.allclose(compiled_result.u, reference.u, rtol=1e-10, atol=1e-12), "compiled and VM trims differ")
    control_time = None  # python-control not installed
    if control_peer.available():
        other = control_peer.ControlPeer(peer)
        found, ok, _ = other.trim(100.0, 7.0, [start.state["v"], *start.u])
        # to ControlPeer.tolerance: 1e-10 (find_operating_point with the fsolve peer's xtol)
        agree(ok and np.allclose(found[1:], reference.u, rtol=other.tolerance, atol=0.0)
              and math.isclose(found[0], reference.state["v"], rel_tol=other.tolerance),
              "python-control and package trims differ")
        agree(np.allclose(found, solution, rtol=other.tolerance, atol=1e-14),
              "python-control and SciPy trims differ")
        control_time = _median_time(lambda: other.trim(100.0, 7.0, [start.state["v"], *start.u]), repeat)
    return {
        "scipy": _median_time(lambda: peer.trim(100.0, 7.0, [start.state["v"], *start.u]), repeat),
        "control": control_time,
        "vm": _median_time(lambda: vm.solve(radius=100.0, speed=7.0, guess=guess), repeat),
        "compiled": _median_time(lambda: fast.solve(radius=100.0, speed=7.0, guess=guess), repeat),
        "points": 1,
    }


def scipy_grid(vehicle, peer: NumpyVehicle | control_peer.ControlPeer, radii, speeds, value) -> np.ndarray:
    """The peer's radius x speed grid, as a SciPy user writes it: fsolve along each radius,
    warm-started from the previous speed (scaled to this one); ``value(radius, speed, solution)``
    of every converged point, nan elsewhere. With a :class:`~analysis.control_peer.ControlPeer`,
    the same grid and warm starts with python-control's ``find_operating_point``."""
    out = np.full(len(radii) * len(speeds), np.nan)
    engine = Trimmer(vehicle, compiled=False)
    for i, radius in enumerate(radii):
        previous = None
        for j, speed in enumerate(speeds):
            if previous is None:
                start = engine.guess(engine.specification({"radius": radius, "speed": speed}))[:, 0]
                guess = [start[1], start[3], start[4]]
            else:
                guess = previous[0] * speed / previous[1]
            solution, ok, _ = peer.trim(radius, speed, guess)
            if ok:
                out[i * len(speeds) + j] = value(radius, speed, solution)
                previous = (solution, speed)
            else:
                previous = None
    return out


def sweep(quick: bool, repeat: int) -> dict:
    n = 10 if quick else 100
    radii, speeds = np.geomspace(15.0, 1000.0, n), np.linspace(1.0, 10.0, n)
    vehicle = load_vehicle(VEHICLE).as_thesis()
    peer = NumpyVehicle(vehicle)
    vm = BatchTrimmer(vehicle, ("radius", "speed"), compiled=False)
    fast = BatchTrimmer(vehicle, ("radius", "speed"), compiled=True)

    def sigma(radius, speed, solution):
        return (solution[2] - solution[1]) / (0.5 * (solution[1] + solution[2]))

    def scipy_sweep():
        return scipy_grid(vehicle, peer, radii, speeds, sigma)

    start = time.perf_counter()
    sigma_scipy = scipy_sweep()
    scipy_time = time.perf_counter() - start
    control_time, sigma_control = None, None  # python-control not installed
    if control_peer.available():
        other = control_peer.ControlPeer(peer)
        start = time.perf_counter()
        sigma_control = scipy_grid(vehicle, other, radii, speeds, sigma)
        control_time = time.perf_counter() - start  # one run, as the fsolve peer's
    result_vm = vm.solve(radius=radii, speed=speeds)
    result_fast = fast.solve(radius=radii, speed=speeds)
    both = np.isfinite(sigma_scipy) & result_vm.success
    agree(both.sum() >= 0.95 * n * n, "too few points solved by both")
    agree(np.allclose(sigma_scipy[both], result_vm.steering_input[both], rtol=1e-7, atol=1e-10),
          "SciPy and package sweeps differ")
    if sigma_control is not None:
        both = np.isfinite(sigma_control) & result_vm.success
        agree(both.sum() >= 0.95 * n * n, "too few points solved by python-control and the package")
        agree(np.allclose(sigma_control[both], result_vm.steering_input[both], rtol=other.tolerance, atol=1e-12),
              "python-control and package sweeps differ")
    agree(np.allclose(result_fast.steering_input, result_vm.steering_input, rtol=1e-10, equal_nan=True),
          "compiled and VM sweeps differ")
    return {
        "scipy": scipy_time,  # one run: it is the slow one
        "control": control_time,
        "vm": _median_time(lambda: vm.solve(radius=radii, speed=speeds), max(1, repeat // 20)),
        "compiled": _median_time(lambda: fast.solve(radius=radii, speed=speeds), max(1, repeat // 10)),
        "points": n * n, "solved": int(result_fast.success.sum()), "passes": result_fast.passes,
    }


def stability_sweep(quick: bool, repeat: int) -> dict:
    """The 8RWTV radius x speed grid with the stability outputs of a sweep (classification, S,
    K, static margin) at every steady state, against the same grid with trim outputs only; the
    peer computes its criteria with central-difference stiffnesses (:mod:`analysis.numpy_report`)."""
    n = 10 if quick else 100
    radii, speeds = np.geomspace(15.0, 1000.0, n), np.linspace(1.0, 10.0, n)
    vehicle = load_vehicle(STABILITY_VEHICLE).as_thesis()
    peer = numpy_report.PeerAnalysis(vehicle)
    analysers = {mode: StabilityAnalyser(vehicle, compiled=mode) for mode in (False, True)}

    def package(compiled: bool, with_criteria: bool = True):
        an = analysers[compiled]
        trims = Trimmer(vehicle, model=an.model, compiled=compiled).grid(radius=radii, speed=speeds)
        if with_criteria:
            return trims, an.criteria(trims.state, trims.inputs, compiled=compiled)
        return trims, None

    def margin(radius, speed, solution):
        v = solution[0]
        state = [math.sqrt(max(speed ** 2 - v ** 2, 0.0)), v, speed / radius]
        return peer.criteria(state, solution[1:])["static_margin"]

    def scipy_sweep():
        return scipy_grid(vehicle, peer.peer, radii, speeds, margin)

    start = time.perf_counter()
    margin_scipy = scipy_sweep()
    scipy_time = time.perf_counter() - start
    (trims_vm, crit_vm), (_, crit_fast) = package(False), package(True)
    both = np.isfinite(margin_scipy) & trims_vm.success
    agree(both.sum() >= 0.95 * n * n, "too few points solved by both")
    agree(np.allclose(margin_scipy[both], crit_vm["static_margin"][both], rtol=1e-5, atol=1e-8),
          "SciPy and package static margins differ")
    agree(np.allclose(crit_fast["static_margin"], crit_vm["static_margin"], rtol=1e-10, equal_nan=True)
          and np.allclose(crit_fast["stability_factor"], crit_vm["stability_factor"], rtol=1e-10, equal_nan=True),
          "compiled and VM criteria differ")
    runs = max(1, repeat // 20)
    return {"scipy": scipy_time, "vm": _median_time(lambda: package(False), runs),
            "compiled": _median_time(lambda: package(True), runs),
            "trims_only": _median_time(lambda: package(True, with_criteria=False), runs), "points": n * n}


def maneuver(repeat: int) -> dict:
    vehicle = load_vehicle(VEHICLE).as_thesis()
    trimmer = Trimmer(vehicle, compiled=False)
    straight = trimmer.solve(radius=float("inf"), speed=7.0).check()
    turn = trimmer.solve(radius=100.0, speed=7.0).check()
    names = trimmer.model.input_names
    inputs = {name: Constant(float(value)) for name, value in zip(names, turn.u)}

    def package(compiled: bool):
        return simulate(vehicle, inputs, 20.0, straight.x, rate=100.0, compiled=compiled)

    peer = NumpyVehicle(vehicle)

    def scipy_run():
        return peer.simulate(straight.x, lambda t: turn.u, 20.0, rate=100.0, rtol=1e-10, atol=1e-10)

    reference, peer_outputs = scipy_run()
    result_vm = package(False).check()
    result_fast = package(True).check()
    final_vm = np.array([result_vm[n][-1] for n in ("u", "v", "r")])
    final_fast = np.array([result_fast[n][-1] for n in ("u", "v", "r")])
    agree(reference.success and np.allclose(reference.y[:3, -1], final_vm, rtol=1e-6, atol=1e-8),
          "SciPy and package maneuvers differ")
    agree(np.allclose(final_fast, final_vm, rtol=1e-10, atol=1e-12), "compiled and VM maneuvers differ")
    loads = np.array([result_vm[f"Fz_{c}"] for c in trimmer.model.contact_names]).T
    agree(np.allclose(peer_outputs[:, :loads.shape[1]], loads, rtol=1e-6), "SciPy and package loads differ")
    return {"scipy": _median_time(scipy_run, max(1, repeat // 50)),
            "vm": _median_time(lambda: package(False), max(3, repeat // 10)),
            "compiled": _median_time(lambda: package(True), max(3, repeat // 10)),
            "points": len(result_vm.t)}


REPORT_VEHICLES = ["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"]
#: the vehicle of the whole report in --quick (CI's smoke run: the report's drawing runs, no timing claim)
QUICK_REPORT_VEHICLES = ["8rwtv"]


def _report_vehicles() -> list:
    vehicles = [load_vehicle(name).as_thesis() for name in REPORT_VEHICLES]
    aswv = vehicles[0]
    variant = dataclasses.replace(aswv, name="ASWV E=12/10.7/9.4",
                                  ground=dataclasses.replace(aswv.ground, shape=VARIANT_SHAPES))
    return vehicles + [variant]


def _same_study(package, peer) -> int:
    """Check that a package study and the peer's agree; returns the number of trims compared."""
    compared = 0
    agree(abs(package.static.linear.static_margin - peer["static"]["static_margin"]) < 1e-8, "static margins differ")
    for radius, sweep_ in package.radius_sweeps.items():
        rows = peer["radius_sweeps"][radius]["points"]
        agree(len(rows) == len(sweep_.points), f"R = {radius} m: the peer has {len(rows)} steady states")
        for mine, theirs in zip(sweep_.points, rows):
            agree(math.isclose(mine.steering_input, theirs["steering_input"], rel_tol=1e-8, abs_tol=1e-12),
                  "steering inputs differ")
            agree(abs(mine.static_margin_linear - theirs["static_margin"]) < 1e-7, "static margins differ")
            agree(mine.classification_linear == theirs["classification"], "classifications differ")
            agree(math.isclose(mine.gradient_total, theirs["gradient_total"], rel_tol=1e-3), "gradients differ")
            compared += 1
    rows = peer["gains"]["points"]
    agree(len(rows) == len(package.gains.points), "the constant-input sweeps end at different speeds")
    for mine, theirs in zip(package.gains.points, rows):
        agree(math.isclose(mine.curvature / package.gains.steering_input, theirs["curvature_gain"], rel_tol=1e-8),
              "curvature gains differ")
        compared += 1
    for key, result in package.points.items():
        theirs = peer["points"].get(key)
        agree((theirs is not None) == result.success, f"{key}: one side found a steady state, the other not")
        if theirs is None:
            continue
        agree(math.isclose(result.linear.S, theirs["S"], rel_tol=1e-6), "S differs")
        eigen = np.sort_complex(result.linearisation.eigenvalues)
        agree(np.allclose(eigen, np.sort_complex(theirs["eigenvalues"]), rtol=1e-5), "eigenvalues differ")
        for name, numbers in theirs["sensitivities"].items():
            mine = result.sensitivities[name].steering
            agree(abs(mine - numbers["steering"]) <= 1e-3 * abs(mine) + 1e-9 * abs(result.trim.steering_input),
                  f"sensitivity to {name} differs")
        compared += 1
    return compared


def report(quick: bool, repeat: int) -> dict:
    """The report's computations (package VM, compiled, SciPy peer), then the full report."""
    grid = QUICK_GRID if quick else FULL_GRID
    vehicles = _report_vehicles()

    def package(compiled: bool):
        return [study(vehicle, grid, compiled=compiled) for vehicle in vehicles]

    def peer():
        return [numpy_report.study(vehicle, grid) for vehicle in vehicles]

    start = time.perf_counter()
    mine = package(False)
    middle = time.perf_counter()
    theirs = peer()
    first = {"vm": middle - start, "scipy": time.perf_counter() - middle}
    trims = sum(_same_study(a, b) for a, b in zip(mine, theirs))
    runs = max(1, repeat // 40)
    if quick:  # CI's smoke run makes no timing claims: the runs that were compared are the times
        data = {**first, "compiled": None, "points": trims}
    else:
        data = {"scipy": _median_time(peer, runs), "vm": _median_time(lambda: package(False), runs),
                "compiled": None, "points": trims}
    if not quick:  # compiling the analysis and trim Functions of four vehicle structures: 13-18 s each, once
        fast = package(True)
        for a, b in zip(fast, mine):
            for radius, sweep_ in a.radius_sweeps.items():
                agree(np.allclose([p.steering_input for p in sweep_.points],
                                  [p.steering_input for p in b.radius_sweeps[radius].points], rtol=1e-10, atol=1e-13),
                      "compiled and VM report sweeps differ")
        data["compiled"] = _median_time(lambda: package(True), runs)
    # the whole report with its figures; --quick (CI's smoke run, no timing claims) writes it for one
    # of the five vehicles (the report's own tests draw two and five)
    written = REPORT_VEHICLES if not quick else QUICK_REPORT_VEHICLES
    with tempfile.TemporaryDirectory() as folder:
        data["full_vm"] = _median_time(lambda: write_report(written, folder, quick=quick), 1)
    return data


def cli_grid(quick: bool, repeat: int) -> dict:
    """``handling trim`` on the grid of the one-engine target, as a user runs it, against
    ``batch_trim`` of the same points in the same process (the compiled libraries cached)."""
    radius_text, speed_text = CLI_GRID_QUICK if quick else CLI_GRID
    radii, speeds = number_list(radius_text), number_list(speed_text)
    points = len(radii) * len(speeds)
    argv = ["trim", "--thesis", "--vehicle", VEHICLE, "--radius", radius_text, "--speed", speed_text, "--quiet", "--no-progress"]
    with tempfile.TemporaryDirectory() as folder:
        csv_path = os.path.join(folder, "grid.csv")
        agree(cli_main(argv + ["--csv", csv_path]) == 0, "handling trim failed on the grid")
        batch = batch_trim(load_vehicle(VEHICLE).as_thesis(), radius=radii, speed=speeds)
        with open(csv_path, newline="") as handle:
            rows = list(csv.DictReader(handle))
        agree(len(rows) == points and all(row["success"] == "true" for row in rows) == bool(batch.success.all()),
              "handling trim and batch_trim disagree on success")
        sigma = np.array([float(row["sigma"]) for row in rows])
        agree(np.allclose(sigma, batch.steering_input, rtol=1e-12, atol=1e-15, equal_nan=True),
              "handling trim and batch_trim give different steering inputs")
        runs = max(1, repeat // 40)
        data = {"batch": _median_time(lambda: batch_trim(load_vehicle(VEHICLE).as_thesis(), radius=radii, speed=speeds), runs),
                "cli": _median_time(lambda: cli_main(argv), runs),
                "cli_csv": _median_time(lambda: cli_main(argv + ["--csv", csv_path]), runs),
                "points": points}
    code = ("import time; t = time.perf_counter(); from handling.cli import main; "
            f"main(['trim', '--thesis', '--vehicle', '{VEHICLE}', '--radius', '100', '--speed', '7', '--quiet']); "
            "print(time.perf_counter() - t)")
    data["startup"] = float(_started_as_installed(code)[0].stdout.strip().splitlines()[-1])
    return data


def _started_as_installed(code: str) -> tuple[subprocess.CompletedProcess, float]:
    """``code`` in a fresh interpreter started as an installed package starts, with the bytecode of
    what it imports (pip compiles it at install): the second of two runs, and its wall-clock time.
    The first writes that bytecode under a private folder (``PYTHONPYCACHEPREFIX``) and warms the
    compiled-code cache; where the environment asks for no bytecode (``PYTHONDONTWRITEBYTECODE``,
    set on this project's machine), a process run from a checkout would compile the package's
    70-odd modules again at every start, about 0.1 s of a 0.3 s start-up."""
    environment = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
    with tempfile.TemporaryDirectory() as bytecode:
        environment["PYTHONPYCACHEPREFIX"] = bytecode
        subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, env=environment)
        start = time.perf_counter()
        second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                                env=environment)
        return second, time.perf_counter() - start


def failed_points(quick: bool, repeat: int) -> dict:
    """A grid that crosses the limit: the ASWV with open differentials on radius 10-1000 m (log) x
    speed 1-20 m/s (50 x 50; quick 10 x 10, on the virtual machine), a third of its points beyond
    the friction limit, the steer lock or the engine's power. The whole grid against its solved
    points alone (the same engine, warm): what a point without a steady state costs, beside a solved
    one (the target: at most 10x)."""
    from handling.trim import TrimEngine

    vehicle = dataclasses.replace(load_vehicle("aswv"), driveline="open")
    engine = TrimEngine(vehicle, compiled=False if quick or compiler() is None else True)
    n = 10 if quick else 50
    radii, speeds = np.geomspace(10.0, 1000.0, n), np.linspace(1.0, 20.0, n)
    spec = engine.specification({"radius": np.repeat(radii, n), "speed": np.tile(speeds, n)})
    batch = engine.run(spec)
    solved = spec.subset(np.flatnonzero(batch.success))
    agree(engine.run(solved).success.all(), "the solved points alone do not all solve again")
    runs = max(1, repeat // 100)
    whole = min(_median_time(lambda: engine.run(spec), 1) for _ in range(runs))
    alone = min(_median_time(lambda: engine.run(solved), 1) for _ in range(runs))
    failed = len(spec) - len(solved)
    beyond = int(np.sum(~batch.success & (batch.reasons != "friction_limit")))
    return {"points": len(spec), "failed": failed, "beyond": beyond, "whole": whole, "solved": alone,
            "per_failed": (whole - alone) / max(failed, 1), "per_solved": alone / max(len(solved), 1)}


def batch_memory(quick: bool) -> dict:
    """The memory a batch of trims keeps, per point (tracemalloc: NumPy's arrays and the Python
    objects; CasADi's own work memory is not traced and does not grow with the points): the
    shipped 10RWTV on a radius x speed grid of 10^6 points (quick 2x10^4), keeping every output
    and keeping none (``outputs=[]``: trims only), and the peak of the lean run (its passes hold
    one chunk's every output). The target: at most 200 bytes a point for trims only."""
    import tracemalloc

    from handling.trim import TrimEngine

    engine = TrimEngine(VEHICLE, compiled=compiler() is not None)
    radii, speeds = np.geomspace(15.0, 1000.0, 100 if quick else 1000), np.linspace(1.0, 8.0, 200 if quick else 1000)
    spec = engine.specification({"radius": np.repeat(radii, speeds.size), "speed": np.tile(speeds, radii.size)})
    engine.run(spec.subset(np.arange(10)))  # the Functions built and loaded before measuring
    data: dict = {"points": len(spec)}
    for label, outputs in (("full", None), ("lean", [])):
        tracemalloc.start()
        try:
            batch = engine.run(spec, outputs=outputs)
            kept, peak = tracemalloc.get_traced_memory()
        finally:
            tracemalloc.stop()
        data[label], data[label + "_peak"] = kept / len(spec), peak / len(spec)
        data[label + "_outputs"] = len(batch.output_names)
        del batch
    return data


SWEEP_SPEC = """vehicle = "8rwtv"
outputs = {outputs}
[vary]
cg_height = {{start = 0.9, stop = {cg_stop}, step = 0.05}}
[points]
radius = [15.0, 20.0, 30.0, 50.0, 70.0, 100.0, 150.0, 200.0, 500.0, 1000.0]
speed = "1:10:{speed_step}"
"""
TRIM_OUTPUTS = ["steering_input", "torque_left", "torque_right"]


def cli_sweep(quick: bool, repeat: int) -> dict:
    """``handling sweep`` of the 8RWTV (10 CG heights x 10 radii x 91 speeds = 9100 points), with
    trim outputs only and with the stability outputs added, as a user runs it (Parquet chunks)."""
    data = {}
    with tempfile.TemporaryDirectory() as folder:
        for label, outputs in (("trims", TRIM_OUTPUTS), ("stability", TRIM_OUTPUTS + list(STABILITY_OUTPUTS))):
            spec = os.path.join(folder, f"{label}.toml")
            with open(spec, "w") as handle:
                handle.write(SWEEP_SPEC.format(outputs=json.dumps(outputs), cg_stop=1.0 if quick else 1.35,
                                               speed_step=0.9 if quick else 0.1))
            runs = iter(range(10 ** 6))

            def run():
                out = os.path.join(folder, f"{label}-{next(runs)}")  # a new folder: a sweep, not a restart
                with contextlib.redirect_stdout(io.StringIO()):
                    agree(cli_main(["sweep", spec, "--out", out, "--no-progress"]) == 0,
                          f"handling sweep ({label}) failed")
                return out

            data["points"] = len(read_results(run()))  # the first run compiles (once per structure)
            data[label] = _median_time(run, max(1, repeat // 40))
    return data


def _in_empty_cache(code: str) -> list[float] | None:
    """Run ``code`` in a fresh interpreter with an empty compiled-code cache; the numbers its last
    line prints (None without a C compiler: nothing would be compiled)."""
    if compiler() is None:
        return None
    with tempfile.TemporaryDirectory() as folder:
        environment = dict(os.environ, HANDLING_CACHE_DIR=folder)
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=environment,
                             check=True)
        return [float(value) for value in run.stdout.strip().splitlines()[-1].split()]


def compile_time() -> float | None:
    """Compiling the 10RWTV's batched trim Function into an empty cache."""
    times = _in_empty_cache(
        "import time; t = time.perf_counter(); from handling.batch import BatchTrimmer; "
        f"BatchTrimmer('{VEHICLE}', ('radius', 'speed'), compiled=True).solve(radius=[100.0], speed=[7.0]); "
        "print(time.perf_counter() - t)")
    return None if times is None else times[0]


def open_differential_compile() -> tuple[float, float] | None:
    """Compiling the batched trim of the ASWV with open differentials into an empty cache (its
    speed differences are unknowns of the trim's Newton system, not iterations unrolled in it),
    then its batched trim of a 30 x 30 radius x speed grid (30 to 1000 m, 1 to 10 m/s): (compile
    seconds, seconds per point, best of five)."""
    times = _in_empty_cache(
        "import dataclasses, time; import numpy as np; from handling import load_vehicle; "
        "from handling.trim import Trimmer; "
        "v = dataclasses.replace(load_vehicle('aswv'), driveline='open'); t = time.perf_counter(); "
        "trimmer = Trimmer(v, compiled=True); trimmer.solve(radius=100.0, speed=7.0).check(); "
        "first = time.perf_counter() - t; "
        "spec = trimmer.specification({'radius': np.repeat(np.geomspace(30.0, 1000.0, 30), 30), "
        "'speed': np.tile(np.linspace(1.0, 10.0, 30), 30)}); trimmer.run(spec); times = []\n"
        "for _ in range(5):\n"
        "    t = time.perf_counter(); batch = trimmer.run(spec); times.append(time.perf_counter() - t)\n"
        "assert batch.success.all()\n"
        "print(first, min(times) / len(spec))")
    return None if times is None else (times[0], times[1])


def soft_ground_first_use() -> tuple[float, float, float] | None:
    """The 10RWTV on sandy loam from an empty cache, in a fresh process: (its first compiled trim,
    import included; ``StabilityAnalyser(compiled=True)``; its first analysis at a trim, with the
    sensitivities), seconds — each compiling what it needs."""
    times = _in_empty_cache(
        "import time; t = time.perf_counter(); from handling.trim import Trimmer; "
        "from handling.vehicle import with_terrain; v = with_terrain('10rwtv', 'sandy_loam'); "
        "Trimmer(v, compiled=True).solve(radius=100.0, speed=4.0).check(); t1 = time.perf_counter(); "
        "from handling.stability import StabilityAnalyser; analyser = StabilityAnalyser(v, compiled=True); "
        "t2 = time.perf_counter(); analyser.at_trim(radius=50.0, speed=4.0).check(); "
        "print(t1 - t, t2 - t1, time.perf_counter() - t2)")
    return None if times is None else (times[0], times[1], times[2])


def import_and_first_trim() -> float:
    """A fresh process: import the package and trim a cached (already compiled) vehicle."""
    code = ("import time; t = time.perf_counter(); from handling.trim import Trimmer; "
            f"Trimmer('{VEHICLE}', compiled=True).solve(radius=100.0, speed=7.0).check(); "
            "print(time.perf_counter() - t)")
    return _started_as_installed(code)[1]


def _fmt_time(seconds: float | None, points: int | None) -> str:
    if seconds is None:
        return "–"
    text = _duration(seconds)
    if points and points > 1:
        text += f" ({_duration(seconds / points)}/point)"
    return text


def _duration(seconds: float) -> str:
    if seconds >= 1.0:
        return f"{seconds:.3g} s"
    return f"{seconds * 1e3:.3g} ms" if seconds >= 1e-3 else f"{seconds * 1e6:.3g} µs"


def _control_cell(data: dict, points: int | None) -> str:
    """The python-control peer's time: "–" where a case has none, "not installed" without python-control."""
    if "control" not in data:
        return "–"
    return "not installed" if data["control"] is None else _fmt_time(data["control"], points)


def _ratio(slow, fast) -> str:
    return f"{slow / fast:.3g}×" if slow and fast else "–"


def run(quick: bool = False, repeat: int = 200) -> tuple[list[list[str]], list[str]]:
    rows, memory = [], []
    cases = [("single trim, 10RWTV 100 m / 7 m/s (warm)", lambda: single_trim(repeat)),
             ("sweep, 10RWTV radius x speed", lambda: sweep(quick, repeat)),
             ("sweep with stability outputs, 8RWTV radius x speed", lambda: stability_sweep(quick, repeat)),
             ("20 s maneuver, outputs at 100 Hz", lambda: maneuver(repeat)),
             ("five-vehicle stability report, computations" + (" (quick grid)" if quick else ""),
              lambda: report(quick, repeat))]
    measured = {}
    for label, case in cases:
        before = _peak_mb()
        data = case()
        measured[label] = data
        memory.append(f"{label}: peak RSS {(_peak_mb()):.0f} MB (+{_peak_mb() - before:.0f} MB)")
        points = data.get("points")
        label_points = f"{label} ({points} points)" if points and points > 1 else label
        rows.append([label_points, _fmt_time(data["scipy"], points), _control_cell(data, points),
                     _fmt_time(data["vm"], points), _fmt_time(data["compiled"], points),
                     _ratio(data["scipy"], data["vm"]), _ratio(data["scipy"], data["compiled"]),
                     _ratio(data.get("control"), data["compiled"])])
    grid = cli_grid(quick, repeat)
    label = f"`handling trim` grid, 10RWTV ({grid['points']} points; batch_trim / the command / with --csv)"
    rows.append([label, "–", "–", "–",
                 f"{_fmt_time(grid['batch'], grid['points'])} / {_fmt_time(grid['cli'], grid['points'])}"
                 f" / {_fmt_time(grid['cli_csv'], grid['points'])}", "–",
                 f"command {grid['cli'] / grid['batch']:.2f}× batch_trim, {grid['cli_csv'] / grid['batch']:.2f}× with CSV",
                 "–"])
    swept = cli_sweep(quick, repeat)
    rows.append([f"`handling sweep`, 8RWTV ({swept['points']} points): trim outputs / with classification, S, K, "
                 "static margin", "–", "–", "–",
                 f"{swept['points'] / swept['trims']:,.0f} / {swept['points'] / swept['stability']:,.0f} points/s",
                 "–", f"stability outputs cost {swept['stability'] / swept['trims']:.2f}×", "–"])
    crossing = failed_points(quick, repeat)
    rows.append([f"grid crossing the limit, open-differential ASWV ({crossing['points']} points, {crossing['failed']} "
                 f"without a steady state, {crossing['beyond']} of them beyond the branch's end)", "–", "–", "–",
                 f"{_fmt_time(crossing['whole'], crossing['points'])}; a failed point {_duration(crossing['per_failed'])}, "
                 f"a solved one {_duration(crossing['per_solved'])}", "–",
                 f"a failed point costs {crossing['per_failed'] / crossing['per_solved']:.3g}× a solved one", "–"])
    held = batch_memory(quick)
    rows.append([f"memory of a batch, 10RWTV ({held['points']:,} points): every output kept ({held['full_outputs']}) / "
                 "trims only (`outputs=[]`)", "–", "–", "–",
                 f"{held['full']:,.0f} / {held['lean']:,.0f} bytes/point (peak {held['full_peak']:,.0f} / "
                 f"{held['lean_peak']:,.0f})", "–", f"trims only keep {held['full'] / held['lean']:.1f}× less", "–"])
    rows.append(["`handling trim` start-up: import, load and one cached trim, timed inside a fresh process "
                 "(its bytecode compiled, as installed)", "–", "–",
                 "–", f"{grid['startup']:.2f} s", "–", "–", "–"])
    report_data = measured[cases[-1][0]]
    rows.append([("five" if not quick else "one") + "-vehicle stability report with its figures and Markdown "
                 "(`handling report`)", "–", "–",
                 _fmt_time(report_data["full_vm"], None), "–", "–", "–", "–"])
    compile_seconds = compile_time()
    rows.append(["compile the batched trim of the 10RWTV (empty cache)", "–", "–", "–",
                 f"{compile_seconds:.2f} s" if compile_seconds is not None else "no compiler", "–", "–", "–"])
    if not quick:  # about a minute: the open-differential ASWV, then the 10RWTV on soft ground
        open_drive = open_differential_compile()
        rows.append(["compile the batched trim of the open-differential ASWV (empty cache)", "–", "–", "–",
                     f"{open_drive[0]:.1f} s" if open_drive is not None else "no compiler", "–", "–", "–"])
        if open_drive is not None:
            rows.append(["batched trim of the open-differential ASWV, radius x speed (900 points)", "–", "–", "–",
                         _fmt_time(open_drive[1] * 900, 900), "–", "–", "–"])
        soft = soft_ground_first_use()
        for k, what in enumerate(("first compiled trim, import included", "`StabilityAnalyser(compiled=True)`",
                                  "first compiled stability analysis at a trim, sensitivities included")):
            rows.append([f"10RWTV on sandy loam, empty cache: {what}", "–", "–", "–",
                         f"{soft[k]:.1f} s" if soft is not None else "no compiler", "–", "–", "–"])
    rows.append(["a fresh process with `Trimmer(...).solve`: interpreter, import, first trim (wall clock), its "
                 "bytecode compiled, as installed", "–", "–",
                 "–", f"{import_and_first_trim():.2f} s", "–", "–", "–"])
    stab = measured["sweep with stability outputs, 8RWTV radius x speed"]
    memory.insert(0, f"sweep with stability outputs: the compiled trims alone take {_duration(stab['trims_only'])}, "
                     f"with the criteria {_duration(stab['compiled'])} ({stab['compiled'] / stab['trims_only']:.2f}×)")
    sweep_data = measured["sweep, 10RWTV radius x speed"]
    notes = [f"sweep: {sweep_data['solved']}/{sweep_data['points']} points with a steady state; "
             f"solved by pass {sweep_data['passes']}"] + memory
    return rows, notes


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="reduced sizes (for CI); no timing claims")
    parser.add_argument("--repeat", type=int, default=200)
    args = parser.parse_args(argv)
    rows, notes = run(args.quick, args.repeat if not args.quick else 5)
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as handle:
            cpu = next(line.split(":", 1)[1].strip() for line in handle if line.startswith("model name"))
    except (OSError, StopIteration):
        pass
    import casadi
    print(f"Machine: {cpu}, {os.cpu_count()} cores; CPython {platform.python_version()}, casadi "
          f"{casadi.__version__}, numpy {np.__version__}\n")
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * len(COLUMNS))
    for row in rows:
        print("| " + " | ".join(row) + " |")
    print()
    for note in notes:
        print(f"- {note}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
