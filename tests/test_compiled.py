"""Compiled (C) Functions, their cache, and batched trims."""

import dataclasses
import json

import numpy as np
import pytest

import handling
from handling import load_vehicle, notices
from handling.batch import BatchTrimmer
from handling.model import compiled
from handling.trim import Trimmer
from thesis_vehicles import thesis


def fresh():
    """A process-equivalent start: no model, Function or loaded library in memory."""
    handling.clear_caches()
    notices.forget()


@pytest.fixture()
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("HANDLING_CACHE_DIR", str(tmp_path / "cache"))
    fresh()
    yield tmp_path / "cache"
    fresh()


def is_compiled(engine, keys=("curvature", "speed")) -> bool:
    """Whether the engine's batched pass for ``keys`` runs compiled C (an external Function)."""
    return engine._point(keys).is_a("External")


def test_by_default_large_runs_compile_and_small_ones_use_the_library_once_it_exists(cache):
    from handling.trim.engine import COMPILE_AT

    small = dict(radius=[50.0, 200.0], speed=[4.0, 8.0])
    engine = BatchTrimmer("8rwtv", ("radius", "speed"))
    vm = engine.solve(**small)
    assert not list(cache.glob("*.so")) and not is_compiled(engine)  # a few points: no compile
    side = int(COMPILE_AT ** 0.5) + 1
    large = engine.solve(radius=np.geomspace(30.0, 1000.0, side), speed=np.linspace(2.0, 9.0, side))
    assert large.success.all() and len(list(cache.glob("*.so"))) == 1  # many points: compiled once
    fresh()
    again = BatchTrimmer("8rwtv", ("radius", "speed"))
    assert again.solve(**small).success.all() and is_compiled(again)  # now small runs load it
    np.testing.assert_allclose(again.solve(**small).w, vm.w, rtol=1e-12, atol=1e-14)


def test_compiled_and_virtual_machine_agree(cache):
    radii, speeds = np.geomspace(15.0, 1000.0, 7), np.linspace(1.0, 10.0, 6)
    fast = BatchTrimmer(thesis("8rwtv"), ("radius", "speed"), compiled=True)
    slow = BatchTrimmer(thesis("8rwtv"), ("radius", "speed"), compiled=False)
    a, b = fast.solve(radius=radii, speed=speeds), slow.solve(radius=radii, speed=speeds)
    assert is_compiled(fast) and not is_compiled(slow)
    assert a.success.all() and b.success.all()
    assert np.max(np.abs(a.outputs - b.outputs) / np.maximum(1.0, np.abs(b.outputs))) < 1e-10
    assert list(cache.glob("*.so"))


def test_batch_equals_single_trims_and_keeps_every_point():
    batch = BatchTrimmer(thesis("6rwtv"), ("radius", "speed"), compiled=False)
    radii, speeds = [15.0, 100.0, -100.0], [3.0, 10.0, 10.6]
    result = batch.solve(radius=radii, speed=speeds)
    assert len(result) == 9
    trimmer = Trimmer(thesis("6rwtv"), compiled=False)
    for k, (radius, speed) in enumerate(result.points):
        single = trimmer.solve(radius=radius, speed=speed)
        assert single.success == bool(result.success[k]) and single.reason == result.reasons[k]
        if single.success:
            assert result.steering_input[k] == pytest.approx(single.steering_input, rel=1e-9, abs=1e-12)
            assert result.residual[k] < 1e-9
        else:
            assert result.messages[k] == single.message and "no steady state" in result.messages[k]
            assert np.isnan(result.state[k]).all()
    assert sum(result.passes.values()) == int(result.success.sum())


def test_cache_is_reused_rebuilt_when_stale_and_when_corrupt(cache, monkeypatch, caplog):
    assert is_compiled(BatchTrimmer("10rwtv", ("radius", "speed"), compiled=True))
    libraries = sorted(cache.glob("*.so"))
    assert len(libraries) == 1
    stamp = libraries[0].stat().st_mtime_ns
    # a second process-equivalent (empty in-memory registry) reuses the file
    fresh()
    assert is_compiled(BatchTrimmer("10rwtv", ("radius", "speed"), compiled=True))
    assert libraries[0].stat().st_mtime_ns == stamp
    # a corrupt library is rebuilt, with a notice
    fresh()
    libraries[0].unlink()  # a new file: the loaded library stays mapped in this process
    libraries[0].write_bytes(b"not a shared library")
    again = BatchTrimmer("10rwtv", ("radius", "speed"), compiled=True)
    assert again.solve(radius=[100.0], speed=[7.0]).success.all() and is_compiled(again)
    assert "corrupt" in caplog.text
    # another package version: another key, so a new library
    fresh()
    monkeypatch.setattr(compiled, "__version__", "999.0")
    assert is_compiled(BatchTrimmer("10rwtv", ("radius", "speed"), compiled=True))
    assert len(list(cache.glob("*.so"))) == 2


def test_changed_vehicle_values_never_give_stale_results(cache):
    vehicle = load_vehicle("8rwtv")
    slippery = dataclasses.replace(vehicle, ground=dataclasses.replace(vehicle.ground, friction=0.5))
    a = BatchTrimmer(vehicle, ("radius", "speed"), compiled=True).solve(radius=[50.0], speed=[6.0])
    b = BatchTrimmer(slippery, ("radius", "speed"), compiled=True).solve(radius=[50.0], speed=[6.0])
    # the same structure shares one compiled graph; the values enter as p
    assert len(list(cache.glob("*.so"))) == 1
    expected = Trimmer(slippery, compiled=False).solve(radius=50.0, speed=6.0).steering_input
    assert b.steering_input[0] == pytest.approx(expected, rel=1e-9)
    assert abs(a.steering_input[0] - b.steering_input[0]) > 1e-4
    # another structure (five axles) is another graph
    BatchTrimmer("10rwtv", ("radius", "speed"), compiled=True).solve(radius=[50.0], speed=[6.0])
    assert len(list(cache.glob("*.so"))) == 2


def test_no_compiler_falls_back_with_one_notice(cache, monkeypatch, caplog):
    monkeypatch.setattr(compiled, "compiler", lambda: None)
    batch = BatchTrimmer("sswv", ("radius", "speed"), compiled=True)
    assert batch.solve(radius=[100.0], speed=[5.0]).success.all()
    assert BatchTrimmer("sswv", ("radius", "speed"), compiled=True).solve(radius=[100.0], speed=[5.0]).success.all()
    assert not is_compiled(batch)
    assert caplog.text.count("no C compiler") == 1


def test_compiled_right_hand_side_gives_the_same_transient(cache):
    from handling.simulate import Constant, Simulator

    trimmer = Trimmer("6rwtv", compiled=False)
    straight = trimmer.solve(radius=float("inf"), speed=6.0).check()
    turn = trimmer.solve(radius=60.0, speed=6.0).check()
    inputs = {name: Constant(float(v)) for name, v in zip(trimmer.model.input_names, turn.u)}
    fast = Simulator("6rwtv", compiled=True)
    slow = Simulator("6rwtv")
    assert fast.compiled and not slow.compiled
    a = fast.run(inputs, 10.0, straight.x).check()
    b = slow.run(inputs, 10.0, straight.x).check()
    # two roundings of one equation through cvodes at 1e-10: 1e-9 before the tracks' lags, 1.6e-8 with
    # their stiff shares (σ/|V_p| down to 0.05 s) — still a thousandth of any physical difference
    for name in ("u", "v", "r", "X", "Y", "Fz_1L", "Fy_3R"):
        scale = max(1.0, float(np.max(np.abs(b[name]))))
        assert np.max(np.abs(a[name] - b[name])) < 1e-7 * scale


def test_large_graphs_are_built_at_lower_optimisation_with_the_same_results(cache, monkeypatch):
    fast = BatchTrimmer(thesis("10rwtv"), ("radius", "speed"), compiled=True)
    points = dict(radius=[15.0, 100.0, 1000.0], speed=[3.0, 10.0])
    a = fast.solve(**points)
    # the batched trim (the homotopy of the points it does not certify in one step is compiled too)
    record = next(r for r in (json.loads(path.read_text()) for path in cache.glob("*.json"))
                  if r["function"].startswith("trim_point"))
    assert record["flags"][0] == "-O3"  # the 10RWTV's C is well below the size threshold
    fresh()
    monkeypatch.setattr(compiled, "OPTIMISATION", (("-O3", 0), ("-O1", 1)))
    cheap = BatchTrimmer(thesis("10rwtv"), ("radius", "speed"), compiled=True)
    b = cheap.solve(**points)
    records = [json.loads(path.read_text()) for path in cache.glob("*.json")]
    records = [r for r in records if r["function"].startswith("trim_point")]
    assert sorted(r["flags"][0] for r in records) == ["-O1", "-O3"]  # another rule, another key
    fresh()
    monkeypatch.setattr(compiled, "OPTIMISATION", (("-O3", 0), ("-O1", 1), ("-O0", 2)))
    c = BatchTrimmer(thesis("10rwtv"), ("radius", "speed"), compiled=True).solve(**points)
    records = [json.loads(path.read_text()) for path in cache.glob("*.json")]
    assert sorted(r["flags"][0] for r in records if r["function"].startswith("trim_point")) == ["-O0", "-O1", "-O3"]
    assert a.success.all() and b.success.all() and c.success.all()
    np.testing.assert_allclose(b.steering_input, a.steering_input, rtol=0, atol=1e-10)
    np.testing.assert_allclose(c.steering_input, a.steering_input, rtol=0, atol=1e-10)


def test_the_optimisation_level_falls_with_the_size_of_the_generated_code():
    """-O3 for small C, -O1 from 160 kB, -O0 from 1 MB (the rule of compiled.OPTIMISATION)."""
    assert [compiled.optimisation(size) for size in (0, 159_999, 160_000, 999_999, 1_000_000, 10**8)] == \
        ["-O3", "-O3", "-O1", "-O1", "-O0", "-O0"]


def _gone(pid: int) -> bool:
    """The process has exited (or is a zombie waiting to be reaped)."""
    try:
        with open(f"/proc/{pid}/status") as status:
            return any(line.startswith("State:") and "Z" in line.split()[1] for line in status)
    except FileNotFoundError:
        return True


def _wait_for(condition, limit: float = 30.0) -> bool:
    """Wait until ``condition()`` holds (polling), at most ``limit`` seconds."""
    import time
    deadline = time.monotonic() + limit
    while not condition():
        if time.monotonic() > deadline:
            return False
        time.sleep(0.02)
    return True


def test_a_compiler_that_never_returns_is_stopped_at_the_timeout_and_the_run_goes_on(cache, tmp_path, monkeypatch,
                                                                                      caplog):
    """A hung compiler (here a script whose child sleeps for ten minutes) is killed with its
    children after HANDLING_COMPILE_TIMEOUT; the trims run on the virtual machine, with one
    notice, and the compiler is not waited for again in the run."""
    import os
    import time
    script = tmp_path / "hung-cc"
    script.write_text(f"#!/bin/sh\necho $$ > {tmp_path}/cc.pid\nsleep 600 &\necho $! > {tmp_path}/child.pid\nwait\n")
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))
    monkeypatch.setenv("HANDLING_COMPILE_TIMEOUT", "0.5")
    assert compiled.compile_timeout() == 0.5
    started = time.monotonic()
    batch = BatchTrimmer("sswv", ("radius", "speed"), compiled=True)
    result = batch.solve(radius=[100.0], speed=[5.0])
    assert result.success.all() and not is_compiled(batch)
    assert time.monotonic() - started < 60  # not the script's 600 s
    assert caplog.text.count("did not finish compiling") == 1 and "HANDLING_COMPILE_TIMEOUT" in caplog.text
    for name in ("cc.pid", "child.pid"):  # the whole process group is stopped, not only the script
        pid = int((tmp_path / name).read_text())
        assert _wait_for(lambda: _gone(pid)), f"{name} {pid} still runs"
    # another graph in the same run does not wait again
    (tmp_path / "cc.pid").unlink()
    again = BatchTrimmer("10rwtv", ("radius", "speed"), compiled=True)
    assert again.solve(radius=[100.0], speed=[5.0]).success.all() and not is_compiled(again)
    assert not (tmp_path / "cc.pid").exists() and caplog.text.count("did not finish compiling") == 1


@pytest.mark.parametrize("text, expected", [("", compiled.COMPILE_TIMEOUT), ("none", None), ("0", None),
                                            ("12.5", 12.5), ("soon", compiled.COMPILE_TIMEOUT),
                                            ("-3", compiled.COMPILE_TIMEOUT)])
def test_the_compile_timeout_is_read_from_the_environment(monkeypatch, text, expected):
    monkeypatch.setenv("HANDLING_COMPILE_TIMEOUT", text)
    assert compiled.compile_timeout() == expected


def _two_functions():
    """Two small Functions of one name (their C files must not collide) and their inputs."""
    import casadi as ca
    x = ca.SX.sym("x", 3)
    return [ca.Function("pair", [x], [ca.sin(x) * x[0]]), ca.Function("pair", [x], [ca.exp(x) + x[2]])]


def test_several_functions_compile_side_by_side_to_the_same_numbers(cache, tmp_path, monkeypatch):
    """compile_functions starts every compiler before it waits for one: here a compiler that waits
    (at most 30 s) for the other to have started before it compiles — run one after another, the
    first would never see the second and say so."""
    import shutil

    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("no gcc on this machine")
    log = tmp_path / "starts.log"
    script = tmp_path / "waiting-cc"
    script.write_text(f"#!/bin/sh\necho start >> {log}\ni=0\n"
                      f"while [ $(grep -c start {log}) -lt 2 ] && [ $i -lt 600 ]; do sleep 0.05; i=$((i+1)); done\n"
                      f"[ $(grep -c start {log}) -ge 2 ] && echo together >> {log}\nexec {gcc} \"$@\"\n")
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))
    functions = _two_functions()
    built = compiled.compile_functions(functions)
    assert log.read_text().split().count("together") == 2
    assert all(f.is_a("External") for f in built) and len(list(cache.glob("pair-*.so"))) == 2
    for function, library in zip(functions, built):
        np.testing.assert_array_equal(np.array(library([0.3, -1.2, 2.0])), np.array(function([0.3, -1.2, 2.0])))
    assert all(a is b for a, b in zip(compiled.compile_functions(functions), built))  # loaded, not compiled again
    again = compiled.compile_functions([functions[0], functions[0]], rebuild=True)  # one graph twice: one library
    assert again[0] is again[1] and again[0].is_a("External") and len(list(cache.glob("pair-*.so"))) == 2


def test_an_interrupt_stops_every_compiler_running_side_by_side(cache, tmp_path, monkeypatch):
    """Ctrl-C while two compilers run: both process groups are stopped, nothing is cached, and the
    interrupt reaches the caller. The Ctrl-C arrives where the main thread waits for a compiler,
    once both have started their child: raised there, not sent from a thread (an interrupt sent
    with ``_thread.interrupt_main`` was lost once in a fresh-clone CI run, which then waited the
    compilers' 600 s; no test had changed the SIGINT handler, checked after every test of a run)."""
    import subprocess

    script = tmp_path / "slow-cc"
    script.write_text(f"#!/bin/sh\nsleep 600 &\necho $! >> {tmp_path}/children.pid\nwait\n")
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))
    pids, real_wait, pressed = tmp_path / "children.pid", subprocess.Popen.wait, []

    def wait(process, timeout=None):  # Ctrl-C once, in the wait for a compiler after both have started
        if not pressed and pids.exists() and len(pids.read_text().split()) == 2:
            pressed.append(True)
            raise KeyboardInterrupt
        return real_wait(process, timeout)
    monkeypatch.setattr(subprocess.Popen, "wait", wait)
    with pytest.raises(KeyboardInterrupt):
        compiled.compile_functions(_two_functions())
    for pid in map(int, (tmp_path / "children.pid").read_text().split()):
        assert _wait_for(lambda: _gone(pid)), f"compiler child {pid} still runs"
    assert not list(cache.glob("*.so"))


def test_one_compiler_failing_beside_another_leaves_that_function_on_the_virtual_machine(cache, tmp_path,
                                                                                         monkeypatch, caplog):
    """Side by side, one compile fails (here the compiler refuses one of the two sources): that
    Function comes back as it was, with one notice naming it; the other is compiled and cached."""
    import shutil

    import casadi as ca

    gcc = shutil.which("gcc")
    if gcc is None:
        pytest.skip("no gcc on this machine")
    script = tmp_path / "picky-cc"
    script.write_text("#!/bin/sh\nfor a in \"$@\"; do case $a in refused_*) echo \"error: refused\" >&2; exit 1;; "
                      f"esac; done\nexec {gcc} \"$@\"\n")
    script.chmod(0o755)
    monkeypatch.setenv("CC", str(script))
    x = ca.SX.sym("x", 2)
    kept, refused = ca.Function("kept", [x], [x * x]), ca.Function("refused", [x], [ca.cos(x)])
    out = compiled.compile_functions([kept, refused])
    assert out[0].is_a("External") and out[1] is refused
    assert caplog.text.count("failed on refused") == 1 and "failed on kept" not in caplog.text
    assert [p.name.split("-")[0] for p in cache.glob("*.so")] == ["kept"]
    np.testing.assert_array_equal(np.array(out[0]([1.5, -2.0])), np.array(kept([1.5, -2.0])))



def test_the_robust_path_of_a_compiled_run_solves_on_compiled_code_with_the_same_outcomes(cache, monkeypatch):
    """The robust path (Newton with line search, then continuation) of the open-differential ASWV
    evaluates the residual and its Jacobian as compiled C in a compiled run, with the virtual
    machine's outcomes: beyond the engine's power and the steer lock, and a turn it solves."""
    from handling.trim import TrimEngine
    from handling.trim.engine import COMPILE_AT
    from handling.trim.residual import robust_functions, robust_jacobian, robust_residual
    from handling.trim.robust import RobustSolver

    vehicle = dataclasses.replace(load_vehicle("aswv"), driveline="open")
    engine = TrimEngine(vehicle)
    assert engine.robust.compiled is None and engine.robust_solver(COMPILE_AT).compiled is True  # as the batched pass
    assert TrimEngine(vehicle, compiled=False).robust_solver(COMPILE_AT).compiled is False
    fast, slow = (RobustSolver(vehicle, engine.model, engine.p, engine.options, engine.linear, compiled)
                  for compiled in (True, False))
    keys = ("curvature", "speed")
    assert all(f.is_a("External") for f in robust_functions(engine.model, keys, True))
    assert not any(f.is_a("External") for f in robust_functions(engine.model, keys, False))
    spec = engine.specification({"radius": [10.0, 10.0, 60.0], "speed": [20.0, 6.0, 12.0]})
    guesses = engine.guess(spec)
    codes = []
    for k in range(len(spec)):
        one = spec.subset([k])
        a, b = (solver.solve(one, guesses[:, k], 1.0) for solver in (fast, slow))
        assert (a.code, a.message, a.steps) == (b.code, b.message, b.steps)
        if a.code == "ok":
            np.testing.assert_allclose(a.w, b.w, rtol=1e-9, atol=1e-12)
        codes.append(a.code)
    assert {"engine_power", "ok"} <= set(codes), codes
    # a compiled run compiles them in the calling thread before its branches go to worker threads
    import threading

    from handling.trim import robust as robust_module
    real, threads = robust_module.robust_functions, []

    def recorded(model, keys, compiled):
        threads.append((threading.current_thread() is threading.main_thread(), compiled))
        return real(model, keys, compiled)
    monkeypatch.setattr(robust_module, "robust_functions", recorded)
    grid = {"radius": np.repeat([8.0, 10.0, 15.0, 30.0], 3), "speed": np.tile([6.0, 9.0, 12.0], 4)}
    run, alone = (TrimEngine(vehicle, compiled=setting, threads=2) for setting in (True, False))
    a = run.run(run.specification(grid))
    assert threads and threads[0] == (True, True) and {compiled for _, compiled in threads} == {True}
    assert not all(main for main, _ in threads)  # and the branches then ran on worker threads
    b = alone.run(alone.specification(grid))
    assert a.reasons.tolist() == b.reasons.tolist() and list(a.messages) == list(b.messages)
    np.testing.assert_allclose(a.w[:, a.success], b.w[:, b.success], rtol=1e-9, atol=1e-12)
    # the Jacobian the Newton solves use is the residual's, by central differences
    z = engine.model.trim_layout.start(engine.model, np.array([8.0, 0.05, 0.16, 0.08, 8.04]), engine.p)
    q = np.concatenate([[0.02, 8.0], engine.p])
    jac, g = (np.array(v) for v in robust_jacobian(engine.model, keys)(z, q))
    residual = robust_residual(engine.model, keys)
    h = 1e-6 * np.maximum(1.0, np.abs(z))
    numeric = np.column_stack([(np.array(residual(z + h[k] * e, q)) - np.array(residual(z - h[k] * e, q))).ravel()
                               / (2 * h[k]) for k, e in enumerate(np.eye(z.size))])
    np.testing.assert_allclose(jac, numeric, rtol=1e-5, atol=1e-6)
    np.testing.assert_array_equal(g, np.array(residual(z, q)))
