"""One question, one answer: the single trim, the batch, a sweep row and the CLI's JSON agree on
success, reason and numbers for the same point — including failures, driving backwards, zero
speed, wheel lift-off and the friction limit.

Each vehicle gets three grids (about 130 points): radius × speed (left and right turns, straight
driving, up to beyond the friction limit), steering input × mean speed input (with a negative
speed input, which asks for driving backwards, and zero, which is standstill) and yaw rate ×
lateral acceleration (with combinations that only a vehicle driving backwards could hold).
"""

import dataclasses
import json
import math
import threading
from importlib import resources

import numpy as np
import pytest

from handling import load_vehicle, sweep
from handling.batch import batch_trim
from handling.cli import main
from handling.trim import Trimmer
from thesis_vehicles import thesis, violated

VEHICLES = ["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"]
RADII = [-200.0, -40.0, -25.0, -15.0, 15.0, 25.0, 40.0, 200.0, 1000.0, math.inf]
SPEEDS = [0.5, 3.0, 7.0, 10.0, 13.0, 17.0]
STEERING = [-0.1, 0.02, 0.1]                  # rad (Ackermann) or sigma
MEAN_SPEEDS = [-5.0, 0.0, 2.0, 8.0, 15.0]     # m/s: backwards, standstill, forwards
YAW_RATES = [0.1, -0.07]                      # rad/s
LATERAL = [0.49, 0.7]                         # m/s^2

#: Numbers agree to this (relative, and absolute for values near zero): the doors run one
#: algorithm, so only the order of floating-point operations in the compiled maps can differ.
RTOL, ATOL = 1e-9, 1e-10


def grids(name):
    kind = load_vehicle(name).steering_kind
    speed_option = "--track-speed" if load_vehicle(name).contact == "track" else "--wheel-speed"
    steering_values = [kind.to_display(s) for s in STEERING]
    return [
        ("turns", {"radius": RADII, "speed": SPEEDS},
         ["--radius", _cli_list(RADII), "--speed", _cli_list(SPEEDS)]),
        ("inputs", {"steering_input": STEERING, "mean_speed_input": MEAN_SPEEDS},
         [f"--{kind.option}", _cli_list(steering_values), speed_option, _cli_list(MEAN_SPEEDS)]),
        ("yaw", {"yaw_rate": YAW_RATES, "lateral_acceleration": LATERAL},
         ["--yaw-rate", _cli_list([math.degrees(r) for r in YAW_RATES]), "--lateral-acceleration", _cli_list(LATERAL)]),
    ]


def _sweep_key(name, key):
    kind = load_vehicle(name).steering_kind
    return kind.option.replace("-", "_") if key == "steering_input" else key


def _cli_list(values):
    return ",".join(repr(float(v)) for v in values)


def _close(a, b):
    return math.isclose(a, b, rel_tol=RTOL, abs_tol=ATOL)


@pytest.fixture(scope="module")
def doors(tmp_path_factory):
    """Every point of every grid of every vehicle through each door."""
    folder = tmp_path_factory.mktemp("parity")
    found = {}
    for name in VEHICLES:
        trimmer = Trimmer(name)
        for label, axes, cli_args in grids(name):
            (k1, v1), (k2, v2) = axes.items()
            points = [(a, b) for a in v1 for b in v2]
            single = [trimmer.solve(**{k1: a, k2: b}) for a, b in points]
            batch = batch_trim(name, **axes)
            out = folder / f"{name}-{label}"
            point_keys = [_sweep_key(name, k) for k in (k1, k2)]  # the sweep names the steering input by unit
            sweep.run_sweep({"vehicle": name, "points": {point_keys[0]: list(v1), point_keys[1]: list(v2)},
                             "outputs": ["steering_input", "yaw_rate", *load_vehicle(name).input_names]},
                            out, progress=False)
            rows = sweep.read_results(out).to_pylist()
            found[(name, label)] = (points, single, batch, rows, cli_args)
    return found


@pytest.mark.parametrize("name", VEHICLES)
@pytest.mark.parametrize("label", ["turns", "inputs", "yaw"])
def test_single_batch_sweep_and_cli_agree(doors, name, label, capsys):
    points, single, batch, rows, cli_args = doors[(name, label)]
    assert main(["trim", "--vehicle", name, *cli_args, "--json"]) in (0, 1)
    cli = json.loads(capsys.readouterr().out)
    assert len(single) == len(batch) == len(rows) == len(cli) == len(points)
    inputs = load_vehicle(name).input_names
    for k, (one, row, record) in enumerate(zip(single, rows, cli)):
        where = f"{name} {label} point {points[k]}"
        assert one.reason == batch.reasons[k] == row["reason"] == record["reason"], where
        assert one.success == bool(batch.success[k]) == row["success"] == record["success"], where
        assert one.message == batch.messages[k] == record["message"], where
        assert row["message"] == ("" if one.success else one.message), where
        assert one.connected == batch.point(k).connected == record["connected"], where
        if not one.success:
            assert np.isnan(batch.w[:, k]).all() and math.isnan(row["steering_input"]) and record["inputs"] is None
            continue
        for n, input_name in enumerate(inputs):
            value = one.inputs[input_name]
            assert _close(batch.inputs[k, n], value) and _close(row[input_name], value), where
            assert _close(record["inputs"][input_name], value), where
        assert _close(batch.steering_input[k], one.steering_input), where
        assert _close(row["steering_input"], one.steering_input), where
        assert _close(row["yaw_rate"], one.yaw_rate) and _close(record["yaw_rate"], one.yaw_rate), where


#: The points without a steady state of the thesis's model (no powertrain), and why, per vehicle
#: (radius × speed grid), for left and right turns alike. Beyond V²/R = 0.752 g = 7.38 m/s² (the flexible pad's 0.94 μ) no vehicle can
#: turn — the certain bound, found before solving; just below it, at 40 m and 17 m/s (7.2 m/s²),
#: the load transfer saturates the outer contacts first. The ASWV's locked drive (docs/decisions.md
#: D7) cannot follow the tight turns at speed: its tightest radius at 7 m/s is about 20 m.
FRICTION = {(r, v): "friction_limit" for r in RADII for v in SPEEDS if math.isfinite(r) and v * v / abs(r) > 0.752 * 9.81}
SATURATED = {(r, 17.0): "no_steady_state" for r in (-40.0, 40.0)}
LOCKED_DRIVE = {(sign * r, v): "no_steady_state" for sign in (-1, 1) for r, v in ((15.0, 7.0), (15.0, 10.0), (25.0, 10.0),
                                                                                  (25.0, 13.0))}
EXPECTED_TURN_FAILURES = {"aswv": {**FRICTION, **SATURATED, **LOCKED_DRIVE},
                          **{name: {**FRICTION, **SATURATED} for name in ("sswv", "6rwtv", "8rwtv", "10rwtv")}}


@pytest.mark.parametrize("name", VEHICLES)
def test_the_turns_without_a_steady_state_are_the_expected_ones(doors, name):
    """The thesis's model fails where the ground and its validity say; with the shipped suspensions
    in roll it fails at the same points (the grid stays short of rollover: these vehicles slide
    before they tip); the shipped vehicle, with its powertrain and steering lock too, fails there,
    and besides exactly where the roll model's steady state asks more of the powertrain than it
    gives (written out in tests/thesis_vehicles.py), with that reason; everywhere else it is the
    same steady state."""
    points, single, *_ = doors[(name, "turns")]
    bare = Trimmer(thesis(name))
    plain = [bare.solve(radius=r, speed=v) for r, v in points]
    assert {p: r.reason for p, r in zip(points, plain) if not r.success} == EXPECTED_TURN_FAILURES[name]
    vehicle = load_vehicle(name)
    rolling = Trimmer(vehicle.without_powertrain())
    rolled = [rolling.solve(radius=r, speed=v) for r, v in points]
    assert {p: r.reason for p, r in zip(points, rolled) if not r.success} == EXPECTED_TURN_FAILURES[name]
    for point, without, with_powertrain in zip(points, rolled, single):
        if not without.success:
            assert not with_powertrain.success, point
            continue
        codes = violated(vehicle, without.outputs)
        if codes:
            assert with_powertrain.reason in codes, (point, codes, with_powertrain.reason)
        else:
            assert with_powertrain.success and _close(with_powertrain.steering_input, without.steering_input), point


@pytest.mark.parametrize("name", VEHICLES)
def test_backwards_standstill_and_implied_reverse_have_one_reason(doors, name):
    points, single, *_ = doors[(name, "inputs")]
    for (steering, mean), result in zip(points, single):
        if mean == 0.0:
            assert result.reason == "at_rest" and "stands still" in result.message
        elif mean < 0:  # a negative speed input asks for driving backwards: accepted, and labelled
            assert result.success and result.backwards and "driving backwards" in result.message
            assert result.state["u"] < 0
        else:  # forwards: a steady state, unless the powertrain cannot hold the thesis's one
            if not result.success:
                without = Trimmer(thesis(name)).solve(steering_input=steering, mean_speed_input=mean)
                assert without.success and result.reason in violated(load_vehicle(name), without.outputs)
                continue
            assert not result.backwards
    points, single, *_ = doors[(name, "yaw")]
    for (yaw_rate, lateral), result in zip(points, single):
        if yaw_rate * lateral < 0:  # u = a_y / r < 0: only a vehicle driving backwards holds it
            assert result.reason == "reverse" and f"u = a_y/r = {lateral / yaw_rate:.3g}" in result.message
        elif not result.success:  # the thesis's steady state asks more than the powertrain gives
            without = Trimmer(thesis(name)).solve(yaw_rate=yaw_rate, lateral_acceleration=lateral)
            assert without.success and result.reason in violated(load_vehicle(name), without.outputs)
        else:
            assert result.state["u"] == pytest.approx(lateral / yaw_rate, rel=1e-12)


def test_a_wheel_that_lifts_off_during_continuation_is_one_failed_point_through_every_door(tmp_path, capsys):
    """The README's sweep raises the CG to 1.3 m: the 8RWTV then lifts its inner front wheel on the
    way to 15 m at 10.5 m/s. That point fails with its reason; the points up to 10 m/s are kept."""
    tall = dataclasses.replace(thesis("8rwtv"), name="TALL", hull=dataclasses.replace(thesis("8rwtv").hull, cg_height=1.3))
    speeds = [3.0, 7.0, 10.0, 10.5]
    single = [Trimmer(tall).solve(radius=15.0, speed=v) for v in speeds]
    assert [r.reason for r in single] == ["ok", "ok", "ok", "lift_off"]
    assert "wheel lift-off at 1L" in single[-1].message and single[-1].closest.success
    batch = batch_trim(tall, radius=[15.0], speed=speeds)
    assert list(batch.reasons) == ["ok", "ok", "ok", "lift_off"] and batch.messages[-1] == single[-1].message
    path = tmp_path / "tall.toml"  # the shipped file with the CG raised
    shipped = (resources.files("handling.vehicle") / "shipped" / "8rwtv.toml").read_text()
    path.write_text(shipped.replace("cg_height = 1.1 ", "cg_height = 1.3 ").split("[powertrain]")[0])  # the thesis's
    assert main(["trim", "--vehicle", str(path), "--radius", "15", "--speed", "3,7,10,10.5", "--json"]) == 1
    captured = capsys.readouterr()
    assert [r["reason"] for r in json.loads(captured.out)] == ["ok", "ok", "ok", "lift_off"]
    assert "Traceback" not in captured.err
    result = sweep.run_sweep({"vehicle": str(path), "vary": {"cg_height": [1.1, 1.3]},
                              "points": {"radius": [15.0], "speed": speeds}}, tmp_path / "out", progress=False)
    assert result.success and not result.failed and result.point_failures == 2
    rows = sweep.read_results(tmp_path / "out").to_pylist()
    # with the shipped CG the last point saturates instead (6.25 of 7.35 m/s^2 reached)
    assert [r["reason"] for r in rows] == ["ok"] * 3 + ["no_steady_state"] + ["ok"] * 3 + ["lift_off"]


def test_points_beyond_a_speeds_branch_end_share_its_path_and_keep_their_answer(monkeypatch):
    """A grid that crosses the limit follows the branch from straight driving once per speed
    (TrimEngine._robust_pass, RobustSolver.beyond): the ASWV on 8-30 m at 6, 9 and 12 m/s has ten
    points beyond its steer lock or engine power, three paths; each of those points gets the
    reason, the message and the nearest steady state its own single trim gives. A point the run
    assesses (connected to straight driving) follows its path at once: the seven derived points
    spend no Newton iteration of their own, and a path no solve from its guess first."""
    from handling.trim import TrimEngine
    from handling.trim.robust import RobustSolver

    calls, lock = {"solve": 0, "beyond": 0}, threading.Lock()  # the branches are decided on several threads
    for name in calls:
        original = getattr(RobustSolver, name)

        def counted(self, *args, _original=original, _name=name, **kwargs):
            with lock:
                calls[_name] += 1
            return _original(self, *args, **kwargs)
        monkeypatch.setattr(RobustSolver, name, counted)
    engine = TrimEngine("aswv")
    radii, speeds = np.array([8.0, 10.0, 12.0, 15.0, 20.0, 30.0]), np.array([6.0, 9.0, 12.0])
    spec = engine.specification({"radius": np.repeat(radii, 3), "speed": np.tile(speeds, 6)})
    batch = engine.run(spec)
    beyond = [k for k in np.flatnonzero(~batch.success) if batch.reasons[k] != "friction_limit"]
    assert len(beyond) == 10 and set(batch.reasons[beyond]) == {"steer_lock", "engine_power"}
    assert calls == {"solve": 3, "beyond": 7}  # one path per speed; the other seven points derived
    assert sorted(batch.iterations[beyond].tolist()).count(0) == 7 and (batch.steps[beyond] == 0).sum() == 7
    for k in beyond:
        alone = engine.run(spec.subset([k])).point(0)
        point = batch.point(int(k))
        assert (point.reason, point.message) == (alone.reason, alone.message)
        for key, value in alone.closest.outputs.items():
            assert point.closest.outputs[key] == pytest.approx(value, rel=1e-9, abs=1e-9), key


def _same_result(a, b):
    """Two TrimResults equal field by field (NaN equal to NaN; the closest state likewise)."""
    def same(x, y):
        if isinstance(x, float) and isinstance(y, float):
            return x == y or (math.isnan(x) and math.isnan(y))
        if isinstance(x, dict) and isinstance(y, dict):
            return x.keys() == y.keys() and all(same(x[k], y[k]) for k in x)
        if dataclasses.is_dataclass(x) and dataclasses.is_dataclass(y):
            return all(same(getattr(x, f.name), getattr(y, f.name)) for f in dataclasses.fields(x))
        return x == y
    return same(a, b)


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_the_one_point_path_gives_the_batch_of_one_exactly(name):
    """Trimmer.solve answers from its one-point path (handling.trim.single) when the first pass
    decides the point, else from the full run: either way the result is the run's for that point
    alone, field for field — from the linear guess and from a warm start, on the shipped vehicles
    (powertrain, roll, lags) over the parity grids, which hold points of both kinds."""
    trimmer = Trimmer(name)
    decided = left = 0
    for _, axes, _ in grids(name):
        (k1, v1), (k2, v2) = axes.items()
        warm = None
        for a in v1:
            for b in v2:
                spec = trimmer.specification({k1: a, k2: b})
                for guess in ([None] if warm is None else [None, warm]):
                    quick = trimmer.one_point.solve(spec, guess)
                    whole = trimmer.run(spec, guess).point(0)
                    if quick is None:
                        left += 1
                        assert _same_result(trimmer.solve(guess=guess, **{k1: a, k2: b}), whole), (a, b)
                    else:
                        decided += 1
                        assert _same_result(quick, whole), (a, b, guess is None)
                        warm = [quick.state["u"], quick.state["v"], quick.state["r"], *quick.u]
    assert decided > 40 and left > 20, (decided, left)


def test_the_branches_decided_on_several_threads_give_what_one_thread_gives():
    """The robust path decides the branches of a grid that crosses the limit (the open-differential
    ASWV: steer lock, engine power, the friction limit) on the engine's threads at once, each
    branch's points in order: on one, two and four threads the batch is the same, field for field."""
    from handling.trim import TrimEngine

    vehicle = dataclasses.replace(load_vehicle("aswv"), driveline="open")
    radii, speeds = np.geomspace(8.0, 200.0, 7), np.array([4.0, 9.0, 13.0, 17.0])
    batches = []
    for threads in (1, 2, 4):
        engine = TrimEngine(vehicle, compiled=False, threads=threads)
        spec = engine.specification({"radius": np.repeat(radii, speeds.size), "speed": np.tile(speeds, radii.size)})
        batches.append(engine.run(spec))
    one = batches[0]
    assert (one.solved_by == "robust").sum() + len(one.closest) >= 4  # the robust path had work on several branches
    for other in batches[1:]:
        assert list(other.reasons) == list(one.reasons) and other.messages == one.messages
        assert np.array_equal(other.w, one.w, equal_nan=True) and np.array_equal(other.y, one.y, equal_nan=True)
        assert list(other.iterations) == list(one.iterations) and sorted(other.closest) == sorted(one.closest)
        for k, closest in one.closest.items():
            assert _same_result(other.closest[k], closest)
