"""Closed-loop maneuvers (handling.simulate.closed_loop): a straight path stays straight; on a
circle the driver settles into the trim of the radius and speed it drives (the rootfinder as the
reference); mirror-image courses give mirror-image runs; ISO 3888-1 is passed at low speed and not
far above the friction limit; the highest passing speed brackets pass and fail; the command line
says what the API says."""

import csv
import json
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from handling import load_vehicle
from handling.cli import main
from handling.errors import SpecificationError
from handling.simulate import courses
from handling.simulate.closed_loop import find_max_speed, follow
from handling.simulate.driver import load_driver
from handling.trim import Trimmer
from thesis_vehicles import thesis


def test_a_straight_path_stays_straight():
    for name in ("aswv", "8rwtv"):
        run = follow(name, courses.straight(80.0), 10.0)
        assert run.success and run.metrics["passed"]
        assert np.max(np.abs(run.states["Y"])) < 1e-9 and np.max(np.abs(run.states["psi"])) < 1e-9
        assert np.max(np.abs(run.outputs["speed"] - 10.0)) < 1e-6


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_on_a_circle_the_driver_settles_into_the_trim_of_what_it_drives(name):
    course = courses.circle(50.0, turns=3)
    run = follow(name, course, 8.0)
    assert run.success
    k = int(np.searchsorted(run.outputs["path_progress"], 0.8 * course.path.length))  # settled, before the end
    assert np.ptp(run.states["r"][k - 100:k]) < 1e-5  # steady over the last 2 s
    radius, speed = run.outputs["radius"][k], run.outputs["speed"][k]
    assert radius == pytest.approx(50.0, abs=0.5) and speed == pytest.approx(8.0, abs=1e-3)
    trim = Trimmer(load_vehicle(name).without_powertrain()).solve(radius=radius, speed=speed).check()
    assert run.outputs["steering_input"][k] == pytest.approx(trim.steering_input, rel=1e-5)
    assert run.states["roll_angle"][k] == pytest.approx(trim.outputs["roll_angle"], rel=1e-5)  # the roll settles too
    assert run.outputs["mean_speed_input"][k] == pytest.approx(trim.outputs["mean_speed_input"], rel=1e-6)


def test_mirror_courses_give_mirror_runs():
    width = load_vehicle("8rwtv").hull.overall_width
    left = follow("8rwtv", courses.iso3888_1(width), 7.0)
    right = follow("8rwtv", courses.iso3888_1(width, mirror=True), 7.0)
    assert len(left.t) == len(right.t)
    # CVODES at 1e-8 (relative and absolute) integrates each on its own steps: agreement to ~1e-7
    assert np.allclose(right.states["Y"], -left.states["Y"], atol=1e-6)
    assert np.allclose(right.outputs["steering_input"], -left.outputs["steering_input"], atol=1e-6)
    assert right.metrics["passed"] == left.metrics["passed"]
    assert right.metrics["max_path_error"] == pytest.approx(left.metrics["max_path_error"], rel=1e-6)


@pytest.mark.parametrize("name", ["aswv", "10rwtv"])
def test_iso3888_1_is_passed_slowly_and_not_far_above_the_friction_limit(name):
    width = thesis(name).hull.overall_width
    slow = follow(thesis(name), courses.iso3888_1(width), 4.0)
    assert slow.metrics["passed"] and slow.metrics["max_path_error"] < 0.3
    fast = follow(thesis(name), courses.iso3888_1(width), 25.0)
    assert not fast.metrics["passed"] and fast.metrics["boundary_violations"]


def test_the_highest_passing_speed_brackets_a_pass_and_a_fail():
    course = courses.iso3888_1(thesis("8rwtv").hull.overall_width)
    found = find_max_speed(thesis("8rwtv"), course)
    top = found["max_speed"]
    assert found["run"].metrics["passed"] and found["run"].success
    failed = [t["speed"] for t in found["tried"] if not t["passed"]]
    assert min(failed) - top <= 0.1 + 1e-12 and all(t["passed"] for t in found["tried"] if t["speed"] <= top)


def test_the_iso_courses_have_the_standards_dimensions():
    b = 3.0
    one = courses.iso3888_1(b)
    assert [(l.start, l.end) for l in one.lanes] == [(0, 15), (45, 70), (95, 125)]
    assert [l.left - l.right for l in one.lanes] == pytest.approx([1.1 * b + 0.25, 1.2 * b + 0.25, 1.3 * b + 0.25])
    assert one.lanes[1].right == 3.5
    two = courses.iso3888_2(b)
    assert [(l.start, l.end) for l in two.lanes] == [(0, 12), (25.5, 36.5), (49, 61)]
    assert [l.left - l.right for l in two.lanes] == pytest.approx([1.1 * b + 0.25, b + 1, 1.3 * b + 0.25])
    assert two.lanes[1].right == pytest.approx(1.1 * b + 0.25 + 1.0)
    assert courses.iso3888_2(1.5).lanes[2].left == 3.0  # the exit lane is at least 3 m wide


def test_closed_loop_on_the_command_line(tmp_path, capsys):
    csv_path, plot = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "lane-change", "--course", "iso3888-1",
                 "--speed", "6", "--json", "--csv", str(csv_path), "--plot", str(plot)]) == 0
    data = json.loads(capsys.readouterr().out)
    for key in ("passed", "boundary_violations", "max_path_error", "max_yaw_rate", "max_lateral_acceleration",
                "max_sideslip", "steering_effort"):
        assert key in data["metrics"]
    api = follow("aswv", courses.iso3888_1(load_vehicle("aswv").hull.overall_width), 6.0)
    assert data["metrics"]["max_path_error"] == pytest.approx(api.metrics["max_path_error"], rel=1e-12)
    with open(csv_path, newline="") as handle:
        header = next(csv.reader(handle))
    assert {"path_progress", "path_error", "steering_command"} <= set(header)
    assert plot.stat().st_size > 20_000
    path = tmp_path / "path.csv"
    path.write_text("X,Y\n" + "\n".join(f"{x},{0.0}" for x in range(0, 60, 5)) + "\n")
    assert main(["simulate", "--vehicle", "8rwtv", "--maneuver", "path", "--path", str(path), "--speed", "5"]) == 0
    assert "passed: yes" in capsys.readouterr().out


def test_a_course_not_passed_exits_1_as_a_point_without_a_steady_state_does(capsys):
    """Exit 1 when what was asked for does not hold (the meaning trim's exit 1 has): the ASWV through
    ISO 3888-1 at 20 m/s leaves two lanes; the JSON still printed, the lanes named on stderr."""
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "lane-change", "--course", "iso3888-1",
                 "--speed", "20", "--json"]) == 1
    captured = capsys.readouterr()
    data = json.loads(captured.out)
    assert data["success"] and not data["metrics"]["passed"]
    assert "not passed at 20 m/s" in captured.err and "middle lane (left)" in captured.err


@pytest.mark.parametrize("argv, fragment", [
    (["--maneuver", "lane-change", "--speed", "5"], "needs --course"),
    (["--maneuver", "lane-change", "--course", "iso3888-1"], "needs --speed"),
    (["--maneuver", "lane-change", "--course", "iso3888-9", "--speed", "5"], "invalid choice"),
    (["--maneuver", "path", "--speed", "5"], "needs --path"),
    (["--maneuver", "path", "--path", "nowhere.csv", "--speed", "5"], "nowhere.csv"),
    (["--maneuver", "circle", "--speed", "5"], "needs --radius"),
    (["--maneuver", "circle", "--radius", "30", "--speed", "5", "--course", "iso3888-1"], "does not apply"),
    (["--maneuver", "lane-change", "--course", "iso3888-1", "--speed", "5", "--driver", "nobody"], "nobody"),
    (["--maneuver", "step-steer", "--speed", "5", "--course", "iso3888-1"], "closed-loop"),
])
def test_bad_closed_loop_arguments_give_one_line_and_status_2(capsys, argv, fragment):
    assert main(["simulate", "--vehicle", "8rwtv", *argv]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err


def test_a_driver_file_is_validated_like_every_parameter(tmp_path):
    path = tmp_path / "slow.toml"
    path.write_text('name = "slow"\npreview_time = 2.0\nminimum_preview = 8.0\nsteering_gain = 1.0\n'
                    'steering_time_constant = 0.2\nsteer_rate_limit = 0.2\nsigma_rate_limit = 0.5\nspeed_gain = 1.0\n'
                    'speed_integral_gain = 0.2\n')
    assert load_driver(path).preview_time == 2.0
    path.write_text(path.read_text().replace("preview_time = 2.0", "preview_time = -1.0"))
    with pytest.raises(SpecificationError, match="preview_time"):
        load_driver(path)
    path.write_text('name = "x"\n')
    with pytest.raises(SpecificationError, match="missing"):
        load_driver(path)


def test_the_optimal_driver_passes_where_the_preview_driver_no_longer_does():
    """The model-predictive driver with the course as its horizon, judged by simulating its inputs:
    it passes ISO 3888-1 above the preview driver's highest passing speed (so its own is higher)."""
    from handling.simulate.optimal import optimal_run

    course = courses.iso3888_1(thesis("8rwtv").hull.overall_width)
    top = find_max_speed(thesis("8rwtv"), course)["max_speed"]
    faster = top + 1.0
    assert not follow(thesis("8rwtv"), course, faster).metrics["passed"]
    # as a user asks it: from the preview driver's highest passing run, one rung up (a single
    # optimisation from the failing preview run is not robust: a 1e-14 change of that first guess
    # turned Solve_Succeeded into Restoration_Failed)
    run = optimal_run(thesis("8rwtv"), course, faster)
    assert [rung["speed"] for rung in run.metrics["continuation"]][-1] == faster
    assert run.success and run.metrics["passed"] and not run.metrics["boundary_violations"]
    assert run.metrics["optimiser"] in ("Solve_Succeeded", "Solved_To_Acceptable_Level")
    # the verdict is the simulation's: the run ends at the course's end, within every lane
    assert run.states["X"][-1] > course.lanes[-1].end


def test_a_path_with_speeds_is_driven_at_them(tmp_path, capsys):
    path = tmp_path / "speeds.csv"
    path.write_text("X,Y,speed\n0,0,6\n40,0,6\n80,0,9\n160,0,9\n")
    course = courses.read_path(path)
    run = follow("8rwtv", course, 6.0)
    assert run.success and run.outputs["speed"][-1] == pytest.approx(9.0, abs=0.05)
    assert main(["simulate", "--vehicle", "8rwtv", "--maneuver", "path", "--path", str(path), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["maneuver"].endswith("6 m/s")  # the entry speed: the path's first


def test_a_vehicle_without_a_footprint_loads_but_cannot_run_a_course():
    import dataclasses

    vehicle = load_vehicle("8rwtv")
    bare = dataclasses.replace(vehicle, hull=dataclasses.replace(vehicle.hull, overall_length=None, overall_width=None))
    assert "overall_length" not in bare.to_dict()["hull"]
    assert follow(bare, courses.straight(40.0), 5.0).success  # no lanes: no footprint needed
    with pytest.raises(SpecificationError, match="overall_length and overall_width"):
        follow(bare, courses.iso3888_1(3.2), 5.0)


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_a_slow_path_entered_fast_is_driven_forwards_to_its_end(tmp_path, name):
    """Entered at 8 m/s, a path that asks for 0.3 m/s: the driver brakes (at most to a standstill of
    the wheels or tracks, never reverse drive), then holds 0.3 m/s to the path's end (it ran away
    in reverse to u = -150 m/s: the speed error used |V|, and the speed input went negative)."""
    path = tmp_path / "slow.csv"
    path.write_text("X,Y,speed\n0,0,0.3\n10,0,0.3\n")
    run = follow(name, courses.read_path(path), 8.0)
    assert run.success and run.metrics["passed"]
    assert run.states["X"][-1] == pytest.approx(10.0, abs=0.01) and np.all(run.states["u"] > 0)
    assert run.outputs["speed"][-1] == pytest.approx(0.3, abs=1e-3)
    assert np.min(run.outputs["mean_speed_input"]) >= 0.0
    assert run.metrics["max_sideslip"] < 1e-6 and np.all(np.isfinite(run.outputs["steering_input"]))


def test_the_slow_path_of_the_issue_on_the_command_line(tmp_path, capsys):
    path = tmp_path / "slow.csv"
    path.write_text("X,Y,speed\n0,0,0.3\n30,0,0.3\n")  # the issue's path was 200 m long: 650 s to drive
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "path", "--path", str(path), "--speed", "8",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] and data["metrics"]["passed"] and data["metrics"]["max_sideslip"] < 1e-6


@pytest.mark.parametrize("name", ["aswv", "8rwtv"])
def test_a_circle_reports_its_own_yaw_rate_not_an_end_of_path_swerve(name):
    """The preview beyond a path's end continues the path at its final curvature: to the end of a
    50 m circle at 8 m/s the yaw rate stays at the circle's V/R (the aim point closed in on the end
    point and the skid steerers swerved to 26 deg/s, the settled circle being 9.1 deg/s)."""
    course = courses.circle(50.0)
    run = follow(thesis(name), course, 8.0)  # the driver's own logic: without the drive's lag
    assert run.success
    steady = 8.0 / 50.0
    last = run.t >= run.t[-1] - 2.0
    assert np.allclose(run.states["r"][last], run.outputs["speed"][last] / run.outputs["radius"][last], rtol=1e-9)
    assert np.allclose(run.states["r"][last], steady, rtol=0.01)  # to the very end
    # the maximum is the entry into the circle (a curvature step taken with the driver's preview)
    assert run.metrics["max_yaw_rate"] < 1.2 * steady


def test_a_circle_is_built_only_as_far_as_the_run_reaches(capsys):
    """A 5 s run on a circle of 1000 km builds a few metres of it (it built all of it: 981 s for
    100 km, 5.6 GB for 1000 km, deaf to Ctrl-C); the whole circle is refused with what to give."""
    from handling.simulate.closed_loop import reach_of

    reach = reach_of(8.0, 5.0, load_driver("preview"))
    assert reach < 100.0
    assert len(courses.circle(1e6, length=reach).path.s) <= reach / courses.SPACING + 2
    with pytest.raises(SpecificationError, match="give a --duration"):
        courses.circle(1e6)
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "circle", "--radius", "1e6", "--speed", "8",
                 "--duration", "5", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["success"] and "drove 5.00 s of" in data["message"]
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "circle", "--radius", "1e5", "--speed", "8"]) == 2
    assert "longer than the 3600 s one simulation may take" in capsys.readouterr().err


@pytest.mark.parametrize("rows, fragment", [
    ("0,0\n0.001,0\n", "at least 1 m long"),
    ("0,0\n10,0\n0,0.1\n", "turns back on itself at point 2 (X = 10,"),
    ("0,0\n1e9,0\n", "at most 250 km"),
    ("0,0\n0,0\n", "must differ"),
])
def test_short_or_degenerate_paths_are_refused(tmp_path, capsys, rows, fragment):
    path = tmp_path / "path.csv"
    path.write_text("X,Y\n" + rows)
    assert main(["simulate", "--vehicle", "8rwtv", "--maneuver", "path", "--path", str(path), "--speed", "5"]) == 2
    err = capsys.readouterr().err
    assert fragment in err and "Traceback" not in err


def test_the_continuation_in_speed_climbs_where_a_cold_start_fails():
    """climb() (the optimal driver's continuation) on a stand-in optimiser that passes only within
    30 % above its warm start's speed and nowhere above 30 m/s: it reaches 24 m/s from 3 m/s, each
    rung warm-started from the fastest passing one and no rung more than 1.4 times the one below;
    it returns the run at the target, a failed one where the target is out of reach or the effort
    bound is spent, and None when the first rung fails."""
    from handling.simulate.optimal import CLIMB_RATIO, climb

    class Run:
        def __init__(self, speed, passed, start):
            self.speed, self.start, self.metrics = speed, start, {"passed": passed}

    def trial(v, best):
        reach = 1.3 * (best.speed if best is not None else 3.0)
        return Run(v, v <= reach and v <= 30.0, best)

    assert not trial(24.0, None).metrics["passed"]  # the cold start fails there
    run, rungs = climb(trial, 3.0, 24.0, most=100)
    assert run.speed == 24.0 and run.metrics["passed"] and rungs[-1] == {"speed": 24.0, "passed": True}
    passing = [r["speed"] for r in rungs if r["passed"]]
    assert passing == sorted(passing) and all(b <= CLIMB_RATIO * a + 1e-12 for a, b in zip(passing, passing[1:]))
    assert run.start.speed == passing[-2] and run.start.metrics["passed"]  # warm from the rung below
    far, _ = climb(trial, 3.0, 40.0, most=100)
    assert far.speed == 40.0 and not far.metrics["passed"] and far.start.speed <= 30.0
    assert climb(lambda v, best: Run(v, False, best), 3.0, 24.0) == (None, [{"speed": 3.0, "passed": False}])
    bounded, rungs = climb(trial, 3.0, 24.0, most=8)  # a bounded effort: then one last trial at the target
    assert len(rungs) <= 9 and bounded.speed == 24.0 and rungs[-1]["speed"] == 24.0


@pytest.mark.slow
def test_the_optimal_drivers_command_reaches_what_the_study_reports(capsys):
    """FINDINGS.md: the 8RWTV passes ISO 3888-1 with the optimal driver at 24 m/s (the study's scan
    warm-starts every speed from the fastest passing one). The single command reaches it by its
    own continuation in speed (about a minute; one optimisation from the preview driver's run ran
    out of iterations in 1.5-4 minutes and said 'not passed')."""
    assert main(["simulate", "--vehicle", "8rwtv", "--maneuver", "lane-change", "--course", "iso3888-1",
                 "--speed", "24", "--driver", "optimal", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["metrics"]["passed"] and not data["metrics"]["boundary_violations"]
    assert data["metrics"]["continuation"][-1] == {"speed": 24.0, "passed": True}


#: The command line in a child process that says on stderr each time the closed loop has integrated
#: a piece (the test waits for that, not for a guessed number of seconds).
_TRACED_CLI = """
import contextlib, sys, types
import handling.interrupts as real
import handling.simulate.closed_loop as closed_loop
@contextlib.contextmanager
def solver_call():
    with real.solver_call() as call:
        yield call
    if not call.failed:
        print("closed loop: integrated a piece", file=sys.stderr, flush=True)
closed_loop.interrupts = types.SimpleNamespace(check=real.check, solver_call=solver_call)
from handling.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_long_run_on_a_huge_circle_starts_at_once_and_stops_on_a_signal(tmp_path, sig):
    """--radius 1e5 --duration 3000: the run starts integrating within seconds (building the whole
    circle took 981 s, deaf to Ctrl-C) and a signal ends it with status 130 within a few seconds."""
    process = subprocess.Popen([sys.executable, "-c", _TRACED_CLI, "simulate", "--vehicle", "aswv", "--maneuver",
                                "circle", "--radius", "1e5", "--speed", "8", "--duration", "3000"], cwd=tmp_path,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines = []
    reader = threading.Thread(target=lambda: lines.extend(process.stderr), daemon=True)
    reader.start()
    end = time.monotonic() + 120.0
    while time.monotonic() < end and process.poll() is None and sum("integrated a piece" in l for l in lines) < 3:
        time.sleep(0.05)
    assert process.poll() is None, "".join(lines)
    assert sum("integrated a piece" in l for l in lines) >= 3, "the run never started integrating"
    sent = time.monotonic()
    process.send_signal(sig)
    status = process.wait(timeout=60)
    reader.join(10)
    assert time.monotonic() - sent < 5.0 and status == 130
    assert "Traceback" not in "".join(lines)


def test_the_drivers_and_the_inputs_keep_the_callers_steer_angle_bound():
    """A Simulator's trim options carry the steer-angle bound to its inputs and its drivers (the
    closed loop read TrimOptions() defaults, whatever the caller's options said): with a 4° bound
    the ASWV on a 15 m circle (which needs more) never steers beyond 4°, and a 5° input is refused
    naming the bound."""
    import math

    from handling.simulate import Constant, Simulator
    from handling.trim import TrimOptions

    bound = math.radians(4.0)
    sim = Simulator("aswv", trim_options=TrimOptions(max_steer_angle=bound))
    run = follow(sim, courses.circle(15.0, turns=1), 5.0, duration=6.0, to_end=False)
    steering = np.abs(run.outputs["steering_input"])
    assert steering.max() <= bound * (1 + 1e-9) and steering.max() > 0.99 * bound  # held at the bound
    with pytest.raises(SpecificationError, match="validity bound of 4°"):
        sim.run({"steer_angle": Constant(math.radians(5.0)), "wheel_speed": Constant(5.0)}, 1.0)
    free = follow("aswv", courses.circle(15.0, turns=1), 5.0, duration=6.0, to_end=False)
    assert np.abs(free.outputs["steering_input"]).max() > 1.5 * bound  # what the default bound lets it steer


def test_the_optimal_driver_predicts_without_the_contacts_lags_and_is_judged_with_them():
    """The shipped 8RWTV (with relaxation lengths): the optimiser's model is the vehicle's without its
    lags (the stiff σ/V states), the simulation that judges its inputs is the vehicle's own — its
    states include the relaxed slips (a short straight course: the split, not the verdict, which
    the thesis's 8RWTV's test above checks)."""
    from handling.simulate import Simulator
    from handling.simulate.optimal import SOLVED, optimal_run, prediction

    vehicle = load_vehicle("8rwtv").without_powertrain()
    sim = Simulator(vehicle)
    assert not any(n.startswith("lateral_slip") for n in prediction(sim).model.state_names)
    assert prediction(Simulator(thesis("8rwtv"))).vehicle == thesis("8rwtv")
    run = optimal_run(sim, courses.straight(60.0), 8.0)
    assert run.metrics["optimiser"] in SOLVED and "lateral_slip_1L" in run.states and len(run.t) > 100


def test_the_speed_search_shows_its_runs_on_a_terminal(capsys, monkeypatch):
    """highest_passing's bar on stderr counts the runs (the CLI's --find-max-speed asks for it)."""
    import sys

    from handling.simulate.closed_loop import highest_passing

    class Run:
        def __init__(self, passed):
            self.metrics = {"passed": passed}

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    found = highest_passing(lambda v, best: Run(v <= 7.3), 2.0, 20.0, 0.5, progress=None)
    assert 7.0 <= found["max_speed"] <= 7.3 and len(found["tried"]) >= 5
    assert "run" in capsys.readouterr().err  # the bar's unit
    highest_passing(lambda v, best: Run(v <= 7.3), 2.0, 20.0, 0.5, progress=False)
    assert capsys.readouterr().err == ""
