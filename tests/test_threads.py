"""Thread safety: every public entry point called from several threads at once gives what it gives
alone, and the interpreter survives (docs/decisions.md D16).

The ASWV's robust path (CasADi's ``newton`` rootfinder, whose linear solver keeps memory of its own)
killed the interpreter when two threads called one instance; the memo of the model graph gives each
thread its own copy of such solvers (:mod:`handling.model.memo`). Each case runs serially first, then
the same calls from four threads at once; the answers must be identical (the same code on the same
numbers), and a crash would end the test process.
"""

import threading
from concurrent.futures import ThreadPoolExecutor

import casadi as ca
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from distributed import Client, LocalCluster

from handling import sweep
from handling.batch import batch_trim
from handling.limits import equilibria, limits
from handling.model import shared_model
from handling.model.memo import FunctionMemo, shared_between_threads
from handling.simulate import Constant, simulate, step_steer
from handling.stability import StabilityAnalyser
from handling.trim import Trimmer, trim
from handling.trim.residual import robust_solvers

THREADS = 4
#: ASWV points: a turn the batched pass solves, two beyond the limit (the robust path and its
#: continuation: where the interpreter died) and a creeping tight turn
ASWV_POINTS = [(100.0, 7.0), (15.0, 7.0), (12.0, 9.0), (30.0, 2.0)]


def in_threads(calls):
    """Run every zero-argument callable of ``calls`` at once on :data:`THREADS` threads (a barrier
    lines them up: give a multiple of :data:`THREADS` calls, or the last round waits its timeout),
    return their results in order."""
    barrier = threading.Barrier(min(THREADS, len(calls)))

    def run(call):
        try:
            barrier.wait(timeout=60)
        except threading.BrokenBarrierError:
            pass
        return call()

    with ThreadPoolExecutor(THREADS) as pool:
        return list(pool.map(run, calls))


def same_trim(a, b):
    assert (a.success, a.reason, a.message) == (b.success, b.reason, b.message)
    if a.success:
        assert a.steering_input == b.steering_input and a.inputs == b.inputs and a.state == b.state


def test_one_trimmer_shared_by_four_threads_gives_the_serial_answers():
    shared = Trimmer("aswv")
    serial = [shared.solve(radius=r, speed=v) for r, v in ASWV_POINTS]
    assert [s.success for s in serial] == [True, False, False, True]
    threaded = in_threads([lambda r=r, v=v: shared.solve(radius=r, speed=v) for r, v in ASWV_POINTS] * 2)
    for a, b in zip(threaded, serial * 2):
        same_trim(a, b)


def test_a_trimmer_per_thread_and_the_trim_function_give_the_serial_answers():
    serial = [trim("aswv", radius=r, speed=v) for r, v in ASWV_POINTS]
    calls = [lambda r=r, v=v: Trimmer("aswv").solve(radius=r, speed=v) for r, v in ASWV_POINTS]
    calls += [lambda r=r, v=v: trim("aswv", radius=r, speed=v) for r, v in ASWV_POINTS]
    for a, b in zip(in_threads(calls), serial * 2):
        same_trim(a, b)


#: shared Trimmers of the generated cases, one per vehicle
_SHARED: dict = {}

#: a point of any kind: a turn within, near or beyond the limit, to either side, by any pair the
#: hostile cases used (radius and speed; speed and the mean speed input; radius and yaw rate)
_points = st.lists(st.tuples(st.sampled_from(["radius_speed", "speed_input", "radius_yaw_rate"]),
                             st.floats(8.0, 400.0), st.floats(0.5, 14.0), st.booleans()), min_size=THREADS,
                   max_size=THREADS)  # a whole number of barrier rounds (in_threads)


def _ask(trimmer, kind, radius, speed, right):
    radius = -radius if right else radius
    if kind == "radius_speed":
        return trimmer.solve(radius=radius, speed=speed)
    if kind == "speed_input":
        return trimmer.solve(speed=speed, mean_speed_input=speed * 1.01)
    return trimmer.solve(radius=radius, yaw_rate=speed / radius)


@settings(max_examples=6, deadline=None, derandomize=True)
@given(name=st.sampled_from(["aswv", "8rwtv", "sswv"]), points=_points)
def test_generated_points_from_four_threads_on_one_trimmer_give_the_serial_answers(name, points):
    """Hypothesis's strategy of the class: any mix of points (the robust and traced paths of the
    ASWV were where the interpreter died) solved on one Trimmer serially, then from four threads."""
    shared = _SHARED.setdefault(name, Trimmer(name))
    serial = [_ask(shared, *point) for point in points]
    for a, b in zip(in_threads([lambda point=point: _ask(shared, *point) for point in points] * 2), serial * 2):
        same_trim(a, b)


def test_batches_from_four_threads_equal_the_serial_batch():
    radius, speed = np.repeat([12.0, 30.0, 100.0], 3), np.tile([3.0, 7.0, 9.0], 3)
    serial = batch_trim("aswv", radius=radius, speed=speed, grid=False)
    for batch in in_threads([lambda: batch_trim("aswv", radius=radius, speed=speed, grid=False)] * THREADS):
        assert list(batch.reasons) == list(serial.reasons)
        np.testing.assert_array_equal(batch.w, serial.w)


def test_lean_batches_and_their_outputs_on_demand_from_four_threads():
    """Batches keeping no outputs, and each one's outputs computed when read, from four threads at
    once (and one batch's read by four threads): what they give alone."""
    radius, speed = np.repeat([12.0, 30.0, 100.0], 3), np.tile([3.0, 7.0, 9.0], 3)
    names = ["sideslip", "torque_left", "Fz_1L", "engine_power"]
    serial = batch_trim("aswv", radius=radius, speed=speed, grid=False, outputs=[])
    expected = serial.outputs_named(names)

    def lean():
        batch = batch_trim("aswv", radius=radius, speed=speed, grid=False, outputs=[])
        return list(batch.reasons), batch.outputs_named(names)
    for reasons, values in in_threads([lean] * THREADS):
        assert reasons == list(serial.reasons)
        for name in names:
            np.testing.assert_array_equal(values[name], expected[name])
    shared = batch_trim("aswv", radius=radius, speed=speed, grid=False, outputs=[])
    for values in in_threads([lambda: shared.outputs_named(names)] * THREADS):
        for name in names:
            np.testing.assert_array_equal(values[name], expected[name])


def test_simulations_from_four_threads_equal_the_serial_runs():
    def point_turn():
        return simulate("6rwtv", {"track_speed_left": Constant(-3.0), "track_speed_right": Constant(3.0)}, 2.0)

    def step():
        return step_steer("aswv", speed=10.0, step=0.02, duration=2.0)

    serial = [point_turn(), step()]
    for run, expected in zip(in_threads([point_turn, step] * 2), serial * 2):
        assert run.success == expected.success and run.states.keys() == expected.states.keys()
        for name, values in expected.states.items():
            np.testing.assert_array_equal(run.states[name], values)


def test_one_stability_analyser_shared_by_four_threads():
    shared = StabilityAnalyser("aswv")
    points = [(100.0, 7.0), (50.0, 5.0)]
    serial = [shared.at_trim(radius=r, speed=v, sensitivities=False) for r, v in points]
    threaded = in_threads([lambda r=r, v=v: shared.at_trim(radius=r, speed=v, sensitivities=False)
                           for r, v in points] * 2)
    for a, b in zip(threaded, serial * 2):
        assert a.classification == b.classification and a.bayar == b.bayar
        np.testing.assert_array_equal(a.linearisation.A, b.linearisation.A)
        np.testing.assert_array_equal(a.axle_cornering_stiffness, b.axle_cornering_stiffness)


def test_limits_and_equilibria_from_four_threads():
    serial_limits = limits("aswv", speeds=[5.0])
    serial_equilibria = equilibria("aswv", 30.0, 7.0)
    calls = [lambda: limits("aswv", speeds=[5.0]), lambda: equilibria("aswv", 30.0, 7.0)] * 2
    for result, expected in zip(in_threads(calls), [serial_limits, serial_equilibria] * 2):
        assert repr(result) == repr(expected)


def test_performance_and_capped_limits_from_four_threads():
    """The tractive-effort diagram with its gradeability (trims on grades) and the limits with a
    controllability cap (a model part of its own) give the serial answers from four threads."""
    from handling.limits.performance import performance
    from handling.model import ModelOptions
    from handling.model.controllability import ControllabilityLimit
    from handling.trim import Trimmer

    capped = ModelOptions(parts=(ControllabilityLimit(max_sideslip=0.1),))
    serial = [performance("8rwtv", [2.0, 10.0]).to_dict(),
              limits("6rwtv", speeds=[3.0], trimmer=Trimmer("6rwtv", capped))]
    calls = [lambda: performance("8rwtv", [2.0, 10.0]).to_dict(),
             lambda: limits("6rwtv", speeds=[3.0], trimmer=Trimmer("6rwtv", capped))] * 2
    for result, expected in zip(in_threads(calls), serial * 2):
        assert repr(result) == repr(expected)


def test_the_memo_builds_once_and_copies_only_the_solvers_casadi_cannot_share():
    memo = FunctionMemo(8)
    builds = []
    x = ca.SX.sym("x")
    plain = ca.Function("plain", [x], [x ** 2 - 2])

    def build_plain():
        builds.append("plain")
        return plain

    def build_newton():
        builds.append("newton")
        return ca.rootfinder("root", "newton", plain)

    plain_seen = in_threads([lambda: memo.get("plain", build_plain)] * THREADS)
    newtons = in_threads([lambda: (threading.get_ident(), memo.get("newton", build_newton),
                                   memo.get("newton", build_newton)) for _ in range(THREADS)])
    assert builds == ["plain", "newton"]  # one build each, however many threads asked at once
    assert all(f is plain for f in plain_seen) and shared_between_threads(plain)
    assert not shared_between_threads(newtons[0][1])
    for ident, first, again in newtons:
        assert first is again  # a thread keeps its own copy
    by_thread = {ident: first for ident, first, _ in newtons}
    assert len({id(f) for f in by_thread.values()}) == len(by_thread)  # and no two threads share one
    assert all(float(f(1.0)) == pytest.approx(2 ** 0.5, abs=1e-12) for f in by_thread.values())


@pytest.mark.parametrize("compiled", [False, True])
def test_the_robust_newton_solver_is_a_copy_per_thread_of_one_build(compiled):
    model = shared_model("aswv")
    keys = ("curvature", "speed")
    mine = robust_solvers(model, keys, 60, compiled)[0]
    theirs = in_threads([lambda: robust_solvers(model, keys, 60, compiled)[0]] * THREADS)
    assert all(f is not mine for f in theirs) and len({id(f) for f in theirs}) == len(theirs)
    w0, q = np.array([7.0, 0.0, 0.07, 0.05, 7.0]), np.concatenate([[0.01, 7.0], model.p])
    expected = np.array(mine(w0, q))
    for f in theirs:
        np.testing.assert_array_equal(np.array(f(w0, q)), expected)


ASWV_SWEEP = {
    "vehicle": "aswv",
    "outputs": ["steering_input", "sideslip", "residual"],
    "chunk_size": 4,
    "vary": {"cg_height": [0.9, 1.3]},
    "points": {"radius": [12.0, 15.0, 30.0, 100.0], "speed": [3.0, 7.0]},
}


def test_an_aswv_sweep_on_a_dask_worker_with_four_threads_gives_the_local_rows(tmp_path, monkeypatch):
    monkeypatch.setenv("HANDLING_CACHE_DIR", str(tmp_path / "cache"))
    local = sweep.run_sweep(ASWV_SWEEP, tmp_path / "local", progress=False, log=lambda text: None)
    assert local.success or local.failures  # points beyond the limit fail alone, with their reason
    with LocalCluster(n_workers=1, threads_per_worker=THREADS, processes=True, dashboard_address=":0") as cluster, \
            Client(cluster) as client:
        result = sweep.run_sweep(ASWV_SWEEP, tmp_path / "dask", client=client, progress=False, log=lambda text: None)
        assert all(worker.nthreads == THREADS for worker in cluster.workers.values())
    assert result.computed == local.computed and result.mode.startswith("dask tcp://")
    threaded, expected = sweep.read_results(tmp_path / "dask"), sweep.read_results(tmp_path / "local")
    assert threaded.column_names == expected.column_names and threaded.num_rows == expected.num_rows == 16
    for name in expected.column_names:
        a, b = threaded.column(name).to_pylist(), expected.column(name).to_pylist()
        if isinstance(b[0], float):
            np.testing.assert_allclose(np.array(a, dtype=float), np.array(b, dtype=float), rtol=0, atol=1e-12)
        else:
            assert a == b


def test_frequency_responses_sine_sweeps_and_rollover_trims_from_four_threads():
    """The frequency response, a sine sweep (with the roll model and the contacts' lags of the shipped
    ASWV) and a trim beyond rollover give the serial answers from four threads."""
    import dataclasses

    from handling import load_vehicle
    from handling.simulate import sine_sweep
    from handling.stability.frequency import frequency_grid, frequency_response
    from handling.trim import Trimmer

    vehicle = load_vehicle("aswv").without_powertrain()
    high = dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, cg_height=1.9),
                               ground=dataclasses.replace(vehicle.ground, friction=1.2))
    grid = frequency_grid(0.1, 3.0, 21)

    def calls():
        return [lambda: frequency_response(vehicle, speed=10.0, frequency_hz=grid).to_dict(),
                lambda: sine_sweep(vehicle, speed=10.0, amplitude=0.002, low=0.2, high=2.0, duration=24.0).metrics,
                lambda: Trimmer(high).solve(radius=30.0, speed=16.0).to_dict(),
                lambda: Trimmer(high).solve(radius=30.0, speed=10.0).to_dict()]

    serial = [call() for call in calls()]
    assert serial[2]["reason"] == "rollover" and serial[3]["success"]
    for result, expected in zip(in_threads(calls()), serial):
        assert repr(result) == repr(expected)
