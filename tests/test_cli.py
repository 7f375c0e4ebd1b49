"""The command line, called as main([...]) and once as a real subprocess."""

import csv
import json
import math
import subprocess
import sys

import pytest

from handling.cli import main
from handling.cli.arguments import attach_negative_values, number_list


def test_trim_single_point_prints_the_table(capsys):
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7"]) == 0
    out = capsys.readouterr().out
    assert "skid-steering input σ [-]" in out and "track_speed_left [m/s]" in out and "torque L [kN m]" in out
    assert "Fz [kN]" in out and "slip angle [deg]" in out and "4R" in out


def test_trim_ackermann_shows_degrees(capsys):
    assert main(["trim", "--vehicle", "aswv", "--radius", "100", "--speed", "7", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["steering_input_kind"] == "steer_angle_rad" and data["steering_input_unit"] == "rad"
    assert main(["trim", "--vehicle", "aswv", "--radius", "100", "--speed", "7"]) == 0
    out = capsys.readouterr().out
    assert "steer angle δ [deg]" in out
    assert f"{math.degrees(data['steering_input']):.5g}" in out


def test_trim_matrix_json_and_csv(tmp_path, capsys):
    path = tmp_path / "m.csv"
    code = main(["trim", "--vehicle", "10rwtv", "--radius", "100,1000", "--speed", "3:7:2", "--json",
                 "--csv", str(path), "--contacts"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    assert isinstance(data, list) and len(data) == 6
    assert [(d["spec"]["radius"], d["spec"]["speed"]) for d in data] == [(100, 3), (100, 5), (100, 7),
                                                                       (1000, 3), (1000, 5), (1000, 7)]
    for item in data:
        assert item["success"] and item["vehicle"] == "10RWTV" and item["reason"] == "ok"
        assert set(item["wheels"][0]) >= {"axle", "side", "normal_force", "longitudinal_force",
                                          "lateral_force", "slip", "slip_angle"}
    rows = list(csv.DictReader(path.open()))
    assert len(rows) == 6 and rows[0]["success"] == "true" and "Fz_5R_N" in rows[0]
    assert float(rows[0]["sigma"]) == pytest.approx(data[0]["steering_input"], rel=1e-12)
    assert float(rows[0]["radius_m"]) == 100 and float(rows[0]["speed_m_s"]) == 3


def test_csv_has_one_column_per_quantity_with_units_and_the_point_on_failed_rows(tmp_path, capsys):
    path = tmp_path / "a.csv"
    assert main(["trim", "--vehicle", "aswv", "--radius", "15,100", "--speed", "10", "--csv", str(path)]) == 1
    header = path.read_text().splitlines()[0].split(",")
    assert len(header) == len(set(header)), "a quantity repeated"
    assert header[:4] == ["radius_m", "speed_m_s", "success", "reason"]
    assert "steer_angle_rad" in header and "yaw_rate_rad_s" in header and "torque_left_N_m" in header
    rows = list(csv.DictReader(path.open()))
    failed = next(r for r in rows if r["success"] == "false")
    assert failed["radius_m"] == "15" and failed["speed_m_s"] == "10" and failed["reason"] == "engine_power"
    assert failed["message"].startswith("no valid steady state") and "engine" in failed["message"]
    assert "Traceback" not in capsys.readouterr().err


def test_negative_radius_is_a_right_turn_and_negative_lists_and_ranges_parse(capsys):
    assert main(["trim", "--vehicle", "6rwtv", "--radius", "-100", "--speed", "7", "--json"]) == 0
    right = json.loads(capsys.readouterr().out)
    assert main(["trim", "--vehicle", "6rwtv", "--radius", "100", "--speed", "7", "--json"]) == 0
    left = json.loads(capsys.readouterr().out)
    assert right["steering_input"] == pytest.approx(-left["steering_input"], rel=1e-9)
    assert right["yaw_rate"] < 0
    for radius in ("-15,-100", "-1e3", "-100:-15:85", "-inf"):
        assert main(["trim", "--vehicle", "8rwtv", "--radius", radius, "--speed", "7", "--json"]) == 0, radius
        capsys.readouterr()
    assert main(["trim", "--vehicle", "8rwtv", "--sigma", "-1e-2", "--speed", "7", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["yaw_rate"] < 0


def test_attach_negative_values_only_for_value_options():
    options = {"--radius", "--speed"}
    assert attach_negative_values(["--radius", "-15,-100", "--speed", "7"], options) == [
        "--radius=-15,-100", "--speed", "7"]
    assert attach_negative_values(["--json", "-h"], options) == ["--json", "-h"]
    assert attach_negative_values(["--radius", "-x"], options) == ["--radius", "-x"]


def test_track_speed_instead_of_speed(capsys):
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "100", "--track-speed", "7", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    inputs = data["inputs"]
    assert (inputs["track_speed_left"] + inputs["track_speed_right"]) / 2 == pytest.approx(7.0, rel=1e-9)


def test_failed_point_exits_non_zero_but_reports_the_rest(capsys):
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "10,100", "--speed", "15"]) == 1
    captured = capsys.readouterr()
    assert "none: beyond friction limit" in captured.out and "ok" in captured.out
    assert "lateral acceleration of 22.50" in captured.err and "Traceback" not in captured.err


def test_a_large_grid_prints_a_summary_not_every_row(tmp_path, capsys):
    path = tmp_path / "grid.csv"
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "20:200:20", "--speed", "2:8:1", "--csv", str(path),
                 "--no-progress"]) == 0
    out = capsys.readouterr().out
    assert out.count("\n") < 10 and "70 points: 70 steady states" in out and f"wrote {path}" in out
    assert "largest steering input: σ" in out
    assert len(path.read_text().splitlines()) == 71
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "20:200:20", "--speed", "2:8:1", "--table"]) == 0
    assert capsys.readouterr().out.count("\n") > 70
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "20:200:20", "--speed", "2:8:1", "--quiet"]) == 0
    assert capsys.readouterr().out == ""


def test_straight_driving_prints_no_rounding_noise(capsys):
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "inf", "--speed", "10"]) == 0
    out = capsys.readouterr().out
    row = out.splitlines()[3]
    assert "∞" in row and "e-" not in row and "e+" not in row
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "inf", "--speed", "10", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["radius"] is None and data["curvature"] == 0 and data["yaw_rate"] == 0
    assert data["sideslip"] == 0 and data["lateral_acceleration"] == 0


@pytest.mark.parametrize("argv,needle", [
    (["trim", "--vehicle", "8rwtv", "--radius", "100"], "exactly two"),
    (["trim", "--vehicle", "8rwtv", "--radius", "abc", "--speed", "7"], "not a number"),
    (["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "10:1:1"], "step"),
    (["trim", "--vehicle", "8rwtv", "--radius", "0", "--speed", "7"], "point turn"),
    (["trim", "--vehicle", "nosuch", "--radius", "100", "--speed", "7"], "no such vehicle"),
    (["trim", "--vehicle", "8rwtv", "--radius", "100", "--wheel-speed", "7"], "tracked"),
    (["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--grade", "60"], "grade"),
    (["trim", "--vehicle", "8rwtv", "--steer-angle", "2", "--speed", "7"], "use --sigma"),
    (["trim", "--vehicle", "aswv", "--sigma", "0.1", "--speed", "7"], "use --steer-angle"),
    (["trim", "--vehicle", "aswv", "--steering-input", "2", "--speed", "7"], "--steer-angle"),
    (["trim", "--vehicle", "8rwtv", "--radius", "1:100000:1", "--speed", "1:100000:1"], "--max-points"),
    (["trim", "--vehicle", "8rwtv", "--radius", "1:10000000:1", "--speed", "7"], "at most"),
    (["trim", "--vehicle", "8rwtv", "--radius", "0:1e308:1e-308", "--speed", "7"], "too many values; at most 1,000,0"),
    (["trim", "--vehicle", "8rwtv", "--radius", "1:2:1e-320", "--speed", "7"], "too many values; at most 1,000,000"),
    (["trim", "--radius", "100", "--speed", "7"], "--vehicle"),
    (["fly"], "invalid choice"),
    ([], "COMMAND"),
])
def test_bad_arguments_give_a_message_and_status_2(argv, needle, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err


def test_unwritable_output_is_a_clean_status_2(tmp_path, capsys):
    target = tmp_path / "no" / "such" / "folder" / "out.csv"
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--csv", str(target)]) == 2
    err = capsys.readouterr().err
    assert str(target) in err and "Traceback" not in err


def test_number_list_ranges_include_the_stop():
    assert number_list("1:2:0.5") == [1.0, 1.5, 2.0]
    assert number_list("0.1:0.3:0.1") == [0.1, 0.2, 0.3]
    assert number_list("15,100,1000") == [15.0, 100.0, 1000.0]
    assert number_list("inf,-50") == [float("inf"), -50.0]


def test_help_exits_zero(capsys):
    assert main(["trim", "--help"]) == 0
    assert "--radius" in capsys.readouterr().out


def test_real_subprocess():
    run = subprocess.run([sys.executable, "-m", "handling", "trim", "--vehicle", "6rwtv", "--radius", "15",
                          "--speed", "3", "--json"], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert json.loads(run.stdout)["success"] is True
    bad = subprocess.run([sys.executable, "-m", "handling", "trim", "--vehicle", "6rwtv", "--speed", "3"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr and "exactly two" in bad.stderr
    full = subprocess.run([sys.executable, "-m", "handling", "trim", "--vehicle", "6rwtv", "--radius", "15,100",
                           "--speed", "3", "--json"], capture_output=True, text=True, timeout=120,
                          stdin=subprocess.DEVNULL)
    assert full.returncode == 0
    with open("/dev/full", "w") as sink:
        jammed = subprocess.run([sys.executable, "-m", "handling", "trim", "--vehicle", "6rwtv", "--radius",
                                 "15,100", "--speed", "3", "--json"], stdout=sink, stderr=subprocess.PIPE,
                                text=True, timeout=120)
    assert jammed.returncode == 2 and "Traceback" not in jammed.stderr and "cannot write" in jammed.stderr


def test_each_command_is_registered_by_its_module_and_a_run_imports_only_its_own():
    """``handling --help`` lists every command of COMMANDS, each registered by the module COMMANDS
    names; a run builds the parser of its command alone, so ``handling trim`` imports neither the
    simulation, the sweep nor the stability layers — and its parser is the whole parser's."""
    import argparse
    import importlib

    from handling.cli.main import COMMANDS, build_parser

    def commands(parser):
        return next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction)).choices

    whole = commands(build_parser())
    assert list(whole) == list(COMMANDS)
    for name, module in COMMANDS.items():
        alone = commands(build_parser(name))
        assert list(alone) == [name] and importlib.import_module(f"handling.cli.{module}").register
        assert alone[name].format_help() == whole[name].format_help()
    assert list(commands(build_parser("no-such-command"))) == list(COMMANDS)
    code = ("import sys; from handling.cli import main; "
            "status = main(['trim', '--vehicle', '8rwtv', '--radius', '100', '--speed', '7', '--quiet']); "
            "print(status, sorted(m for m in sys.modules if m.split('.')[:2] in "
            "(['handling', 'simulate'], ['handling', 'sweep'], ['handling', 'stability'], ['handling', 'design'])))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, check=True).stdout
    assert out.split(None, 1) == ["0", "[]\n"], out


def test_an_unknown_command_or_none_lists_every_command(capsys):
    assert main(["trimm", "--vehicle", "8rwtv"]) == 2
    err = capsys.readouterr().err
    assert "invalid choice: 'trimm'" in err and "traction" in err and "Traceback" not in err
    assert main([]) == 2
    assert "traction" in capsys.readouterr().err


# ----------------------------------------------------------------------------- interrupts keep every row
def _interrupt_on_call(monkeypatch, owner, name, call, partial=False):
    """Make ``owner.name`` raise KeyboardInterrupt on its ``call``-th call (1-based); with
    ``partial`` the interrupted call first solves its points and hands them back as the engine does
    (its last point 'interrupted')."""
    real, calls = getattr(owner, name), []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) < call:
            return real(*args, **kwargs)
        stop = KeyboardInterrupt()
        if partial:
            done = real(*args, **kwargs)
            done.set_point(len(done) - 1, _unfinished_point(done))
            stop.partial = done
        raise stop

    monkeypatch.setattr(owner, name, interrupted)


def _unfinished_point(batch):
    from handling.trim import REASONS, TrimResult
    k = len(batch) - 1
    return TrimResult(False, REASONS["interrupted"], batch.vehicle, batch.spec.point(k), reason="interrupted")


@pytest.mark.parametrize("partial", [False, True])
def test_an_interrupted_grid_writes_every_row_and_says_what_finished(tmp_path, capsys, monkeypatch, partial):
    from handling.cli import trim as trim_command
    from handling.trim import TrimEngine
    monkeypatch.setattr(trim_command, "BLOCK", 4)  # 12 points: three blocks, the second interrupted
    _interrupt_on_call(monkeypatch, TrimEngine, "run", 2, partial)
    path = tmp_path / "grid.csv"
    argv = ["trim", "--vehicle", "8rwtv", "--radius", "50,100,200", "--speed", "3:6:1", "--no-progress"]
    assert main(argv + ["--csv", str(path)]) == 130
    err = capsys.readouterr().err
    rows = list(csv.DictReader(path.open()))
    assert [(float(r["radius_m"]), float(r["speed_m_s"])) for r in rows] == [
        (radius, speed) for radius in (50, 100, 200) for speed in (3, 4, 5, 6)]
    finished = 7 if partial else 4
    assert [r["reason"] for r in rows] == ["ok"] * finished + ["interrupted"] * (12 - finished)
    assert all(r["sigma"] == "nan" and r["message"].startswith("the run was interrupted") for r in rows[finished:])
    assert f"all 12 rows are written to {path}: the {finished} points trimmed with their results, the other " \
           f"{12 - finished} with reason 'interrupted'" in err and "Traceback" not in err
    assert not list(tmp_path.glob(".*.tmp"))
    monkeypatch.undo()
    monkeypatch.setattr(trim_command, "BLOCK", 4)
    _interrupt_on_call(monkeypatch, TrimEngine, "run", 2, partial)
    assert main(argv) == 130  # no --csv: says how many were finished, and that none is written
    assert f"{finished} of 12 points had been trimmed (none written: no --csv)" in capsys.readouterr().err


def test_an_interrupted_equilibria_search_keeps_the_points_searched(tmp_path, capsys, monkeypatch):
    import handling.limits
    _interrupt_on_call(monkeypatch, handling.limits, "check_trim", 3)
    path = tmp_path / "eq.csv"
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "50,100", "--speed", "4,6", "--equilibria", "--csv",
                 str(path)]) == 130
    err = capsys.readouterr().err
    rows = list(csv.DictReader(path.open()))
    assert [r["reason"] for r in rows] == ["ok", "ok", "interrupted", "interrupted"]
    assert rows[2]["sigma"] == "nan" and float(rows[1]["sigma"]) > 0
    assert "the 2 points searched with their results, the other 2 with reason 'interrupted'" in err


def test_an_interrupted_report_names_the_figures_it_wrote(tmp_path, capsys, monkeypatch):
    from handling.report import stability as report
    _interrupt_on_call(monkeypatch, report, "_figure_gradient", 1)
    out = tmp_path / "report"
    assert main(["report", "--vehicle", "8rwtv", "--quick", "--no-variant", "--out", str(out)]) == 130
    err = capsys.readouterr().err
    assert "nothing was finished" not in err
    assert f"2 figures were written (steering_input_vs_speed.png, gains_vs_speed.png in {out}); " \
           "stability_report.md was not" in err
    assert sorted(p.name for p in out.iterdir()) == ["gains_vs_speed.png", "steering_input_vs_speed.png"]


# ----------------------------------------------------------------------------- JSON, output paths, streams
def test_trim_json_gives_null_for_an_infinite_value(capsys, monkeypatch):
    from handling.trim import TrimEngine
    real = TrimEngine.run

    def run(self, *args, **kwargs):  # a power and a normal force beyond any float
        batch = real(self, *args, **kwargs)
        for name in ("power_left", "Fz_1L"):
            batch.y[batch.output_names.index(name)] = math.inf
        return batch

    monkeypatch.setattr(TrimEngine, "run", run)
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--json"]) == 0
    captured = capsys.readouterr()

    def refuse(constant):
        raise AssertionError(f"{constant} is not JSON")

    data = json.loads(captured.out, parse_constant=refuse)
    assert data["power_left"] is None and data["outputs"]["power_left"] is None
    assert data["wheels"][0]["normal_force"] is None and data["power_right"] > 0
    assert "Traceback" not in captured.err


def _strict_json(text):
    def refuse(constant):
        raise AssertionError(f"{constant} is not JSON")

    return json.loads(text, parse_constant=refuse)


def test_simulate_json_gives_null_for_a_non_finite_metric(capsys, monkeypatch):
    """The one owner of the JSON rule (report.text.json_safe) for the simulation's output too
    (its own copy did not convert NumPy values or tuples)."""
    import numpy as np

    from handling.simulate import maneuvers

    real = maneuvers.MANEUVERS["step-steer"]

    def step(*args, **kwargs):  # a metric that was never reached, a NumPy NaN in a tuple
        result = real(*args, **kwargs)
        result.metrics["response_time"] = math.inf
        result.metrics["pair"] = (np.float64("nan"), 1.0)
        return result

    monkeypatch.setitem(maneuvers.MANEUVERS, "step-steer", step)
    assert main(["simulate", "--vehicle", "aswv", "--maneuver", "step-steer", "--speed", "10", "--step-angle", "2",
                 "--duration", "2", "--json"]) == 0
    data = _strict_json(capsys.readouterr().out)
    assert data["metrics"]["response_time"] is None and data["metrics"]["pair"] == [None, 1.0]


@pytest.mark.parametrize("argv", [["vehicles", "--json"], ["vehicles", "--show", "8rwtv", "--json"],
                                  ["terrains", "--json"], ["terrains", "--show", "snow", "--json"]])
def test_every_listing_in_json_is_strict_json(argv, capsys):
    assert main(argv) == 0
    assert _strict_json(capsys.readouterr().out)


@pytest.mark.parametrize("argv, needle", [
    (["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--csv", ""], "--csv '': the name is empty"),
    (["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--csv", "newdir/"],
     "--csv 'newdir/' names a folder; name a file, e.g. --csv newdir/results.csv"),
    (["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--csv", "."], "--csv '.' names a folder"),
    (["limits", "--vehicle", "8rwtv", "--speed", "5", "--plot", ""], "--plot '': the name is empty"),
    (["traction", "--vehicle", "8rwtv", "--csv", " "], "--csv ' ': the name is empty"),
    (["simulate", "--vehicle", "aswv", "--maneuver", "step-steer", "--csv", ""], "--csv '': the name is empty"),
    (["simulate", "--vehicle", "aswv", "--maneuver", "step-steer", "--plot", "figs/"], "names a folder"),
    (["design", "spec.toml", "--out", ""], "--out '': the name is empty; name a file"),
    (["report", "--vehicle", "8rwtv", "--out", ""], "--out '': the name is empty; name a folder"),
    (["sweep", "spec.toml", "--out", ""], "--out '': the name is empty; name a folder"),
])
def test_an_output_path_that_names_no_file_is_refused_before_anything_runs(tmp_path, capsys, monkeypatch, argv,
                                                                            needle):
    monkeypatch.chdir(tmp_path)
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert needle in err and "Traceback" not in err
    assert list(tmp_path.iterdir()) == [], "something was written"


def test_atomic_writes_refuse_names_of_folders_and_follow_links(tmp_path):
    from handling.errors import PathError
    from handling.tabular import write_csv
    for name in ("", str(tmp_path) + "/", str(tmp_path / "new") + "/", str(tmp_path)):
        with pytest.raises(PathError, match="empty|folder"):
            write_csv(name, ["a"], [[1.0]])
    assert list(tmp_path.iterdir()) == []
    (tmp_path / "data").mkdir()
    target, link = tmp_path / "data" / "target.csv", tmp_path / "link.csv"
    target.write_text("old\n")
    link.symlink_to(target)
    write_csv(link, ["a"], [[1.0, 2.0]])
    assert link.is_symlink() and link.resolve() == target and target.read_text() == "a\n1\n2\n"
    assert sorted(p.name for p in tmp_path.rglob("*")) == ["data", "link.csv", "target.csv"]


def test_trim_csv_through_a_link_writes_the_links_target(tmp_path, capsys):
    target, link = tmp_path / "target.csv", tmp_path / "link.csv"
    target.write_text("old\n")
    link.symlink_to(target.name)
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--csv", str(link), "--quiet"]) == 0
    assert link.is_symlink() and list(csv.DictReader(target.open()))[0]["reason"] == "ok"


@pytest.mark.parametrize("argv, first", [
    (["trim", "--vehicle", "aswv", "--radius", "100,200", "--speed", "5"], "radius_m"),
    (["limits", "--vehicle", "aswv", "--speed", "5"], "vehicle"),
    (["simulate", "--vehicle", "aswv", "--maneuver", "step-steer", "--speed", "10", "--step-angle", "2",
      "--duration", "2"], "t")])
def test_csv_dash_is_standard_output_and_the_rest_goes_to_stderr(tmp_path, capsys, argv, first):
    """``--csv -``: standard output holds the CSV alone (the same rows as a file gets), the command's
    table and notes go to stderr; beside ``--json``, which writes there too, it is refused (exit 2)."""
    assert main([*argv, "--csv", "-"]) == 0
    captured = capsys.readouterr()
    rows = list(csv.reader(captured.out.splitlines()))
    assert rows[0][0] == first and len(rows) >= 2 and captured.err
    path = tmp_path / "file.csv"
    assert main([*argv, "--csv", str(path)]) == 0
    capsys.readouterr()
    assert list(csv.reader(path.read_text().splitlines())) == rows
    assert not (tmp_path / "-").exists()
    assert main([*argv, "--csv", "-", "--json"]) == 2
    assert "both write to standard output" in capsys.readouterr().err
    assert main([*argv, "--csv", str(path), "--json"]) == 0  # a file and JSON together
    assert json.loads(capsys.readouterr().out) and list(csv.reader(path.read_text().splitlines())) == rows


def test_a_point_turn_is_trimmed_from_the_side_speeds_on_the_command_line(capsys):
    """``--track-speed-left/-right`` (``--wheel-speed-left/-right`` on the SSWV) hold a skid steerer's
    two inputs: the thesis's 6RWTV spinning at ±7 m/s is the Python trim's; radius 0 names the options;
    the Ackermann vehicle and the other contact's options are refused with the right ones named."""
    from thesis_vehicles import thesis

    from handling.trim import trim

    expected = trim(thesis("6rwtv"), track_speed_left=-7.0, track_speed_right=7.0).check()
    assert main(["trim", "--vehicle", "6rwtv", "--thesis", "--track-speed-left", "-7", "--track-speed-right", "7",
                 "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["yaw_rate"] == pytest.approx(expected.yaw_rate, rel=1e-12) and abs(data["state"]["u"]) < 1e-9
    assert main(["trim", "--vehicle", "6rwtv", "--radius", "0", "--speed", "8"]) == 2
    assert "--track-speed-left -7 --track-speed-right 7" in capsys.readouterr().err
    for vehicle, option, needle in (("aswv", "--track-speed-left", "--steer-angle and --wheel-speed"),
                                    ("sswv", "--track-speed-left", "--wheel-speed-left and --wheel-speed-right"),
                                    ("6rwtv", "--wheel-speed-right", "--track-speed-left and --track-speed-right")):
        assert main(["trim", "--vehicle", vehicle, option, "5", "--speed", "5"]) == 2
        assert needle in capsys.readouterr().err


def _shell(command, cwd):
    return subprocess.run(["sh", "-c", command], cwd=cwd, capture_output=True, text=True, timeout=120)


def test_a_closed_stdout_or_stderr_is_no_traceback(tmp_path):
    handling = f"'{sys.executable}' -m handling trim --vehicle 8rwtv --radius 100,200 --speed 7"
    closed = _shell(f"{handling} >&-", tmp_path)
    assert closed.returncode == 2 and "Traceback" not in closed.stderr
    assert "cannot write the output (standard output is closed)" in closed.stderr
    quiet = _shell(f"{handling} --quiet --csv out.csv >&-", tmp_path)  # nothing to print: fine
    assert quiet.returncode == 0, quiet.stderr
    assert [row["reason"] for row in csv.DictReader((tmp_path / "out.csv").open())] == ["ok", "ok"]
    failing = f"'{sys.executable}' -m handling trim --vehicle 8rwtv --radius 10,100 --speed 15"
    no_stderr = _shell(f"{failing} 2>&-", tmp_path)
    assert no_stderr.returncode == 1 and "none: beyond friction limit" in no_stderr.stdout
    assert "lateral acceleration" not in no_stderr.stdout  # the messages for stderr are not sent to stdout


def test_every_command_takes_quiet_and_verbose(capsys):
    """``--quiet`` prints nothing on stdout in any command (``--csv -`` still writes: asked for by
    name); ``--verbose`` puts the handling logger at DEBUG, the default INFO, --quiet WARNING."""
    import logging

    from handling.notices import logger

    assert main(["vehicles", "--quiet"]) == 0 and capsys.readouterr().out == ""
    assert main(["limits", "--vehicle", "aswv", "--speed", "5", "--quiet"]) == 0 and capsys.readouterr().out == ""
    assert logger.level == logging.WARNING
    assert main(["trim", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--quiet", "--csv", "-"]) == 0
    assert capsys.readouterr().out.startswith("radius_m,speed_m_s")
    assert main(["terrains", "--verbose"]) == 0 and logger.level == logging.DEBUG
    assert main(["terrains"]) == 0 and logger.level == logging.INFO
    capsys.readouterr()
