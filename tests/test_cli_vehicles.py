"""``--vehicle A,B`` in every command: each vehicle in turn, the same numbers as one at a time
(one question, one answer), one CSV with a vehicle column, one JSON list, one figure per vehicle
where a figure is one vehicle's."""

import csv
import json
import math

import pytest

from handling.cli import main


def _csv(path):
    with open(path, newline="") as handle:
        return list(csv.DictReader(handle))


def _close(a: str, b: str) -> bool:
    """Two CSV fields the same value (numbers to 1e-12: the batch of two vehicles is solved
    independently of the one of one)."""
    try:
        x, y = float(a), float(b)
    except ValueError:
        return a == b
    return (math.isnan(x) and math.isnan(y)) or x == y or abs(x - y) <= 1e-12 * max(abs(x), abs(y))


def test_trim_of_two_vehicles_is_each_trimmed_alone(tmp_path, capsys):
    both, alone = tmp_path / "both.csv", tmp_path / "alone.csv"
    assert main(["trim", "--vehicle", "aswv,8rwtv", "--radius", "100", "--speed", "5,7", "--csv", str(both)]) == 0
    out = capsys.readouterr().out
    assert "ASWV: steady-state trims" in out and "8RWTV: steady-state trims" in out
    rows = _csv(both)
    assert [row["vehicle"] for row in rows] == ["ASWV", "ASWV", "8RWTV", "8RWTV"]
    assert list(rows[0])[-1] == "message"
    # the Ackermann vehicle's steer angle and the skid steerer's sigma each on its own rows, empty elsewhere
    assert rows[0]["steer_angle_rad"] != "nan" and rows[2]["steer_angle_rad"] == "nan"
    assert rows[2]["sigma"] != "nan" and rows[0]["sigma"] == "nan"
    for name, first in (("aswv", 0), ("8rwtv", 2)):
        assert main(["trim", "--vehicle", name, "--radius", "100", "--speed", "5,7", "--csv", str(alone)]) == 0
        for row, single in zip(rows[first:first + 2], _csv(alone)):
            assert all(_close(row[key], value) for key, value in single.items()), name
    capsys.readouterr()
    assert main(["trim", "--vehicle", "aswv,8rwtv", "--radius", "100", "--speed", "5", "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["vehicle"] for r in records] == ["ASWV", "8RWTV"] and all(r["success"] for r in records)


def test_a_failure_names_its_vehicle_and_the_status_is_one(capsys):
    assert main(["trim", "--vehicle", "8rwtv,10rwtv", "--radius", "100", "--speed", "5,400"]) == 1
    err = capsys.readouterr().err
    assert "8RWTV, radius = 100 m, speed = 400 m/s" in err and "10RWTV, radius = 100 m, speed = 400 m/s" in err
    assert "2 of 4 points have no steady state" in err


@pytest.mark.parametrize("command", [
    ["traction", "--slip", "0,0.5"],
    ["performance", "--speed", "2,8"],
])
def test_straight_line_commands_take_several_vehicles(command, tmp_path, capsys):
    path = tmp_path / "out.csv"
    assert main([*command, "--vehicle", "8rwtv,sswv", "--csv", str(path), "--plot", str(tmp_path / "f.png")]) == 0
    rows = _csv(path)
    assert [row["vehicle"] for row in rows] == ["8RWTV", "8RWTV", "SSWV", "SSWV"]
    assert (tmp_path / "f.png").read_bytes()[:4] == b"\x89PNG"
    alone = tmp_path / "alone.csv"
    assert main([*command, "--vehicle", "sswv", "--csv", str(alone)]) == 0
    for row, single in zip(rows[2:], _csv(alone)):
        assert all(_close(row[key], value) for key, value in single.items())
    capsys.readouterr()
    assert main([*command, "--vehicle", "8rwtv,sswv", "--json"]) == 0
    assert [r["vehicle"] for r in json.loads(capsys.readouterr().out)] == ["8RWTV", "SSWV"]


def test_stability_and_equilibria_take_several_vehicles(capsys):
    assert main(["stability", "--vehicle", "aswv,8rwtv", "--radius", "100", "--speed", "7", "--top", "0",
                 "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["vehicle"] for r in records] == ["ASWV", "8RWTV"]
    assert main(["stability", "--vehicle", "8rwtv", "--radius", "100", "--speed", "7", "--top", "0", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["linear"] == records[1]["linear"]
    assert main(["equilibria", "--vehicle", "8rwtv,sswv", "--radius", "100", "--speed", "7", "--json"]) == 0
    assert [r["vehicle"] for r in json.loads(capsys.readouterr().out)] == ["8RWTV", "SSWV"]


def test_simulate_of_two_vehicles_writes_one_csv_and_a_figure_each(tmp_path, capsys):
    path, figure = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["simulate", "--thesis", "--vehicle", "6rwtv,sswv", "--maneuver", "point-turn",
                 "--track-speed-left", "3", "--track-speed-right", "-3", "--duration", "1", "--csv", str(path),
                 "--plot", str(figure), "--json"]) == 2  # the SSWV has wheels: its sides are wheel speeds
    assert "the SSWV's sides are --wheel-speed-left and --wheel-speed-right" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())  # refused before either vehicle ran
    assert main(["simulate", "--thesis", "--vehicle", "6rwtv,8rwtv", "--maneuver", "point-turn",
                 "--track-speed-left", "3", "--track-speed-right", "-3", "--duration", "1", "--csv", str(path),
                 "--plot", str(figure), "--json"]) == 0
    records = json.loads(capsys.readouterr().out)
    assert [r["vehicle"] for r in records] == ["6RWTV", "8RWTV"]
    assert all(r["final"]["r"] < 0 for r in records)  # the left track forwards, the right backwards: a right turn
    rows = _csv(path)
    assert {row["vehicle"] for row in rows} == {"6RWTV", "8RWTV"} and len(rows) == 2 * 101
    # the 6RWTV has no fourth axle: its rows leave the 8RWTV's columns empty
    assert rows[0]["Fz_4L"] == "nan" and rows[-1]["Fz_4L"] != "nan"
    for name in ("6RWTV", "8RWTV"):
        assert (tmp_path / f"run_{name}.png").read_bytes()[:4] == b"\x89PNG"
    assert not figure.exists()


def test_long_commands_show_progress_on_a_terminal_only(capsys, monkeypatch):
    """A bar on stderr over the points (stability, equilibria), the vehicles (simulate, performance,
    frequency-response), the speeds or radii (limits) and the report's stages — none off a terminal
    or with --quiet."""
    import sys

    from handling.cli.arguments import progress
    from handling.limits import limits

    class Args:
        quiet = False

    assert list(progress(Args(), [1, 2, 3], "points")) == [1, 2, 3]
    assert capsys.readouterr().err == ""  # stderr is not a terminal here
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    assert list(progress(Args(), [1, 2, 3], "points")) == [1, 2, 3]
    assert "0/3 [" in capsys.readouterr().err  # the bar started (leave=False clears it at the end)
    Args.quiet = True
    assert list(progress(Args(), [1, 2, 3], "points")) == [1, 2, 3]
    assert capsys.readouterr().err == ""
    limits("8rwtv", speeds=[4.0, 8.0], progress=True)
    assert "/2 [" in capsys.readouterr().err
