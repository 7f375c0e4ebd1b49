"""The benchmark runs in its reduced mode (no timing assertions): every case checks that the SciPy
peer, the virtual machine and the compiled code give the same answers before it is timed."""

import re

from analysis import benchmark, control_peer

TIME = re.compile(r"^[0-9.]+ (s|ms|µs)( \([0-9.]+ (s|ms|µs)/point\))?$")


def test_benchmark_quick_runs_and_reports_every_case(capsys):
    assert benchmark.main(["--quick"]) == 0
    out = capsys.readouterr().out
    for case in ("single trim", "sweep", "20 s maneuver", "stability report", "compile", "`handling trim` grid",
                 "start-up", "first trim (wall clock)", "memory of a batch"):
        assert case in out
    assert out.count("\n|") >= 8 and "peak RSS" in out
    table = [[cell.strip() for cell in line.strip().strip("|").split("|")] for line in out.splitlines()
             if line.startswith("|")]
    header = table[0]
    assert header == list(benchmark.COLUMNS) and all(len(row) == len(header) for row in table)
    control, speed_up = header.index("python-control peer"), header.index("compiled speed-up against python-control")
    # python-control (the test extra) times the single trim and the 10RWTV grid, after agreeing with the package
    rows = {row[0].split(" (")[0]: row for row in table[2:]}
    for case in ("single trim, 10RWTV 100 m / 7 m/s", "sweep, 10RWTV radius x speed"):
        assert TIME.match(rows[case][control]) and rows[case][speed_up].endswith("×"), rows[case]
    assert rows["20 s maneuver, outputs at 100 Hz"][control] == "–"


def test_python_control_column_says_not_installed_without_it(monkeypatch):
    monkeypatch.setattr(control_peer, "control", None)
    data = benchmark.single_trim(1)
    assert data["control"] is None and data["scipy"] > 0
    assert benchmark._control_cell(data, 1) == "not installed"
    assert benchmark._control_cell({"scipy": 1.0}, 1) == "–"
