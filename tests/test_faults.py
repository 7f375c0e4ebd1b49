"""Faults: interrupts, kill -9, damaged or unusable caches, lift-off through every command.

Each case is run as a user meets it — a real process receiving a signal, a real cache folder that
is a file or full — and checked for what must hold: nothing finished is lost, no traceback, a
clear message and the right exit status, the same numbers as an undisturbed run.
"""

import json
import os
import pathlib
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import handling
from handling import notices, sweep
from handling.batch import batch_trim
from handling.cli import main
from handling.model import compiled
from thesis_vehicles import thesis

ROOT = pathlib.Path(__file__).resolve().parent.parent


def _handling(args, cwd, env=None, **kwargs):
    return subprocess.Popen([sys.executable, "-m", "handling", *args], cwd=cwd, env=env or dict(os.environ),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, **kwargs)


def _wait_for(predicate, timeout=120.0):
    """Poll ``predicate`` until it holds (True) or ``timeout`` seconds pass (False)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        time.sleep(0.05)
    return False


#: The command line in a child process that says on stderr each time it starts a point on the
#: trim's robust path (one by one, after the batched pass): the test waits for that line, not for a
#: guessed number of seconds, so that a loaded machine only makes it slower.
_TRACED_CLI = """
import sys
from handling.trim.robust import RobustSolver
real = RobustSolver.solve
def solve(self, *args, **kwargs):
    print("robust path: solving a point", file=sys.stderr, flush=True)
    return real(self, *args, **kwargs)
RobustSolver.solve = solve
from handling.cli.main import main
sys.exit(main(sys.argv[1:]))
"""


class _Child:
    """A traced command line (:data:`_TRACED_CLI`) whose stderr is read as it comes."""

    def __init__(self, args, cwd):
        self.process = subprocess.Popen([sys.executable, "-c", _TRACED_CLI, *args], cwd=cwd,
                                        stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.lines: list[str] = []
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self):
        for line in self.process.stderr:
            self.lines.append(line)

    def wait_for_lines(self, needle, count, timeout=300.0):
        """Until ``count`` lines of stderr hold ``needle`` (True), or the child ended or timed out."""
        return _wait_for(lambda: sum(needle in line for line in self.lines) >= count or
                         self.process.poll() is not None, timeout) and self.process.poll() is None

    def finish(self, timeout=120.0):
        """The exit status and the whole stderr."""
        status = self.process.wait(timeout=timeout)
        self._reader.join(timeout)
        return status, "".join(self.lines)


# A grid whose failing points go through the robust path one by one (tens of ms each): long enough
# to be interrupted in the middle.
SLOW_GRID = ["trim", "--vehicle", "aswv", "--radius", "15:30:0.5", "--speed", "6:12:0.25", "--no-progress"]
#: Longest time from the signal to the end of the process (under load; the rest of the grid takes
#: tens of seconds).
STOP_WITHIN = 5.0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_an_interrupted_trim_grid_stops_at_once_keeps_its_rows_and_exits_130(tmp_path, sig):
    csv_path = tmp_path / "grid.csv"
    child = _Child(SLOW_GRID + ["--csv", str(csv_path)], tmp_path)
    assert child.wait_for_lines("robust path: solving a point", 3), "the child never reached the robust path"
    sent = time.monotonic()
    child.process.send_signal(sig)
    status, err = child.finish()
    assert time.monotonic() - sent < STOP_WITHIN, f"took more than {STOP_WITHIN} s to stop"
    assert status == 130, err
    assert "Traceback" not in err and ("interrupted" in err or "SIGTERM" in err)
    assert "written to" in err and csv_path.is_file()
    rows = csv_path.read_text().splitlines()[1:]
    reasons = [row.split(",")[3] for row in rows]
    assert len(rows) == 775 and '"interrupted"' in reasons and '"ok"' in reasons
    unfinished = reasons.count('"interrupted"')
    assert f"all 775 rows are written to {csv_path}: the {775 - unfinished} points trimmed" in err
    assert f"the other {unfinished} with reason 'interrupted'" in err
    assert not list(tmp_path.glob(".*.tmp")), "a temporary file was left behind"


def _sweep_spec(tmp_path, chunk_size=8):
    path = tmp_path / "spec.toml"
    path.write_text('vehicle = "aswv"\nchunk_size = %d\n[vary]\ncg_height = [0.9, 1.0, 1.1, 1.2]\n'
                    '[points]\nradius = [15.0, 20.0, 25.0, 40.0]\nspeed = [6.0, 8.0, 10.0, 12.0]\n' % chunk_size)
    return path


def test_a_sweep_interrupted_or_killed_keeps_its_chunks_and_a_restart_gives_the_reference_rows(tmp_path):
    spec = _sweep_spec(tmp_path)
    reference = tmp_path / "reference"
    assert main(["sweep", str(spec), "--out", str(reference), "--no-progress"]) == 0
    expected = sweep.read_results(reference).to_pylist()
    for sig in (signal.SIGINT, signal.SIGKILL):
        out = tmp_path / f"run-{sig}"
        process = _handling(["sweep", str(spec), "--out", str(out), "--no-progress"], tmp_path)
        assert _wait_for(lambda: len(list(out.glob("chunk-*.parquet"))) >= 1)
        process.send_signal(sig)
        _, err = process.communicate(timeout=60)
        if sig == signal.SIGINT:
            assert process.returncode == 130 and "Traceback" not in err and "run the same command again" in err
            manifest = json.loads((out / "_manifest.json").read_text())
            assert manifest["state"] == "interrupted"
        kept = len(list(out.glob("chunk-*.parquet")))
        assert 1 <= kept < 8
        assert main(["sweep", str(spec), "--out", str(out), "--no-progress"]) == 0
        rows = sweep.read_results(out).to_pylist()
        assert rows == expected or _same(rows, expected)
        assert not list(out.glob(".*.tmp"))


def _same(rows, expected):
    for row, want in zip(rows, expected):
        for key, value in want.items():
            got = row[key]
            if isinstance(value, float) and np.isnan(value):
                assert np.isnan(got)
            elif isinstance(value, float):
                assert got == pytest.approx(value, rel=1e-12, abs=1e-15), key
            else:
                assert got == value, key
    return len(rows) == len(expected)


# ----------------------------------------------------------------------------- the compiled-code cache
@pytest.fixture()
def fresh(monkeypatch):
    handling.clear_caches()
    notices.forget()
    yield
    handling.clear_caches()
    notices.forget()


def _reference():
    return batch_trim("8rwtv", radius=[20.0, 100.0], speed=[3.0, 9.0], compiled=False)


def _cache_problem(tmp_path, case, monkeypatch):
    if case == "a file":
        target = tmp_path / "cache"
        target.write_text("not a folder")
    elif case == "under a file":
        (tmp_path / "blocker").write_text("a file")
        target = tmp_path / "blocker" / "cache"
    elif case == "no permission":
        target = tmp_path / "cache"
        target.mkdir()
        real = os.access
        monkeypatch.setattr(os, "access", lambda path, mode: False if str(path) == str(target) else real(path, mode))
    elif case == "full disk":
        target = tmp_path / "cache"

        def full(*args, **kwargs):
            raise OSError(28, "No space left on device")
        monkeypatch.setattr(compiled.shutil, "copyfile", full)
    elif case == "broken record":
        target = tmp_path / "cache"
        monkeypatch.setenv("HANDLING_CACHE_DIR", str(target))
        batch_trim("8rwtv", radius=[20.0], speed=[3.0], compiled=True)  # builds the library
        for record in target.glob("*.json"):
            record.write_text("[]")
        handling.clear_caches()
    elif case == "failing compiler":
        target = tmp_path / "cache"
        script = tmp_path / "cc"
        script.write_text("#!/bin/sh\necho 'cc: internal compiler error' >&2\nexit 1\n")
        script.chmod(0o755)
        monkeypatch.setenv("CC", str(script))
    monkeypatch.setenv("HANDLING_CACHE_DIR", str(target))
    return target


@pytest.mark.parametrize("case, notice", [
    ("a file", "a file is in its place"), ("under a file", "cannot be used"), ("no permission", "no permission"),
    ("full disk", "No space left on device"), ("broken record", "corrupt or incomplete"),
    ("failing compiler", "internal compiler error")])
def test_an_unusable_cache_gives_one_notice_and_the_same_numbers(tmp_path, monkeypatch, caplog, fresh, case, notice):
    expected = _reference()
    target = _cache_problem(tmp_path, case, monkeypatch)
    result = batch_trim("8rwtv", radius=[20.0, 100.0], speed=[3.0, 9.0], compiled=True)
    again = batch_trim("8rwtv", radius=[20.0, 100.0], speed=[3.0, 9.0], compiled=True)
    assert result.success.all() and again.success.all()
    np.testing.assert_allclose(result.w, expected.w, rtol=1e-10, atol=1e-13)
    assert caplog.text.count(notice) == 1, caplog.text
    if case not in ("broken record",):
        assert str(target) in caplog.text or "compiler" in caplog.text
    leftovers = [p for p in tmp_path.rglob("*") if p.name.endswith(".tmp")]
    assert not leftovers, leftovers


def test_concurrent_compiles_into_one_empty_cache_agree(tmp_path):
    env = dict(os.environ, HANDLING_CACHE_DIR=str(tmp_path / "cache"))
    code = ("import json, sys; from handling.batch import batch_trim; "
            "r = batch_trim('sswv', radius=[30.0, 200.0], speed=[4.0, 8.0], compiled=True); "
            "print(json.dumps(r.w.tolist()))")
    runs = [subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                             text=True) for _ in range(3)]
    outputs = [run.communicate(timeout=300) for run in runs]
    assert all(run.returncode == 0 for run in runs), [err for _, err in outputs]
    assert len({out for out, _ in outputs}) == 1
    assert not list((tmp_path / "cache").glob(".*.tmp"))


# ----------------------------------------------------------------------------- lift-off, every command
@pytest.fixture(scope="module")
def tall_vehicle(tmp_path_factory):
    """The shipped 8RWTV with the CG at 1.3 m (the README's sweep raises it that far): the inner
    front wheel lifts off on the way to 15 m at 10.5 m/s."""
    from importlib import resources

    path = tmp_path_factory.mktemp("tall") / "tall.toml"
    shipped = (resources.files("handling.vehicle") / "shipped" / "8rwtv.toml").read_text()
    path.write_text(shipped.replace("cg_height = 1.1 ", "cg_height = 1.3 ").split("[powertrain]")[0])  # the thesis's
    return path


@pytest.mark.parametrize("argv, status, needle", [
    (["trim", "--radius", "15", "--speed", "10.5"], 1, "lift-off at 1L"),
    (["trim", "--radius", "15", "--speed", "1:12:0.5"], 1, "lift-off at 1L"),
    (["stability", "--radius", "15", "--speed", "10.5"], 1, "lift-off at 1L"),
    (["simulate", "--maneuver", "constant-radius", "--radius", "15", "--speed", "10.5"], 1, "lift-off"),
])
def test_a_wheel_lifting_off_during_continuation_is_a_reason_in_every_command(tall_vehicle, capsys, argv, status,
                                                                                 needle):
    assert main([argv[0], "--vehicle", str(tall_vehicle), *argv[1:]]) == status
    captured = capsys.readouterr()
    assert needle in captured.err and "Traceback" not in captured.err
    if argv[-1] == "1:12:0.5":  # the points up to 10 m/s are printed
        assert captured.out.count(" ok") == 19


def test_the_report_keeps_a_vehicle_whose_wheel_lifts_off(tall_vehicle, tmp_path, capsys):
    assert main(["report", "--vehicle", f"{tall_vehicle},8rwtv", "--out", str(tmp_path / "report"), "--quick",
                 "--no-variant"]) == 0
    text = (tmp_path / "report" / "stability_report.md").read_text()
    assert "TALL" in text or "8RWTV'" in text or text.count("8RWTV") >= 2
    assert "Traceback" not in capsys.readouterr().err


def _system_error_from_an_interrupt():
    """What NumPy raises when Ctrl-C lands inside ``DM.__array__`` (Python called from C)."""
    try:
        try:
            raise KeyboardInterrupt()
        except KeyboardInterrupt:
            raise SystemError("<function DM.__array__> returned a result with an exception set")
    except SystemError as error:
        return error


def test_an_interrupt_disguised_as_another_error_is_recognised():
    from handling import interrupts
    assert isinstance(interrupts.disguised(_system_error_from_an_interrupt()), KeyboardInterrupt)
    assert isinstance(interrupts.disguised(RuntimeError("Error in Function::call: KeyboardInterrupt")),
                      KeyboardInterrupt)
    assert interrupts.disguised(SystemError("a bug")) is None


def test_a_solver_call_records_a_failure_and_raises_an_interrupt_however_it_arrives():
    from handling import interrupts

    with interrupts.solver_call() as call:
        raise RuntimeError("Error in Function::call for 'newton': the solver did not converge")
    assert call.failed and "did not converge" in str(call.error)
    with interrupts.solver_call() as call:
        value = 1.0
    assert not call.failed and value == 1.0
    for arrived in (RuntimeError("Error in Function::call: KeyboardInterrupt"), _system_error_from_an_interrupt()):
        with pytest.raises(KeyboardInterrupt):
            with interrupts.solver_call():
                raise arrived
    with pytest.raises(SystemError, match="a bug"):  # not an interrupt and not a solver failure
        with interrupts.solver_call():
            raise SystemError("a bug")
    with pytest.raises(ZeroDivisionError):
        with interrupts.solver_call():
            1 / 0


def test_an_interrupt_on_the_robust_path_keeps_the_finished_points_whatever_error_it_arrives_as(monkeypatch):
    """Ctrl-C inside a NumPy conversion on the robust path arrives as a SystemError: the trims
    finished before it are kept (the caller writes them), the rest are 'interrupted'."""
    from handling.trim import Trimmer
    from handling.trim.robust import RobustSolver
    real, calls, lock = RobustSolver.solve, [], threading.Lock()

    def solve(self, one, *args, **kwargs):
        with lock:
            calls.append(one.values[1, 0])
            second = len(calls) == 2
        if second:
            raise _system_error_from_an_interrupt()
        return real(self, one, *args, **kwargs)

    monkeypatch.setattr(RobustSolver, "solve", solve)
    for threads in (1, 2):  # one thread: in order; two: the two speeds' branches at once, either first
        calls.clear()
        trimmer = Trimmer(thesis("aswv"), threads=threads)
        spec = trimmer.specification({"radius": [100.0, 15.0, 15.0], "speed": [7.0, 7.0, 8.0]})  # two need the robust path
        with pytest.raises(KeyboardInterrupt) as stop:
            trimmer.run(spec)
        partial = stop.value.partial
        first = [7.0, 8.0].index(calls[0])  # the point whose robust path finished
        expected = ["interrupted", "interrupted"]
        expected[first] = "no_steady_state"
        assert partial.success[0] and list(partial.reasons[1:]) == expected, threads


@pytest.mark.parametrize("command, figure, output, kept", [
    (["limits", "--vehicle", "8rwtv", "--speed", "5"], "handling.report.limits.envelope_figure", [],
     "the limits are printed; no figure was written"),
    (["limits", "--vehicle", "8rwtv", "--speed", "5"], "handling.report.limits.envelope_figure", ["--json"],
     "the limits are printed (JSON); no figure was written"),
    (["limits", "--vehicle", "8rwtv", "--speed", "5"], "handling.report.limits.envelope_figure", ["--csv", "out.csv"],
     "the limits are written to out.csv; no figure was written"),
    (["traction", "--vehicle", "8rwtv", "--terrain", "dry_sand"], "handling.report.traction.traction_figure", [],
     "the curve is printed; no figure was written"),
    (["traction", "--vehicle", "8rwtv", "--terrain", "dry_sand"], "handling.report.traction.traction_figure",
     ["--csv", "out.csv"], "the curve is written to out.csv; no figure was written"),
])
def test_limits_and_traction_interrupted_while_drawing_say_what_was_finished(tmp_path, monkeypatch, capsys,
                                                                             command, figure, output, kept):
    """Ctrl-C while the figure is drawn: the table, JSON or CSV already given is named (it was
    'nothing was finished'), and the exit status is 130."""
    module, name = figure.rsplit(".", 1)

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(__import__(module, fromlist=[name]), name, interrupted)
    assert main([*command, *output, "--plot", "figure.png"]) == 130
    err = capsys.readouterr().err
    assert f"interrupted; {kept}" in err and "Traceback" not in err
    assert not (tmp_path / "figure.png").exists()
    if "--csv" in output:
        assert (tmp_path / "out.csv").read_text().count("\n") >= 2


@pytest.mark.parametrize("command", [["limits", "--vehicle", "8rwtv", "--speed", "5"],
                                     ["traction", "--vehicle", "8rwtv", "--terrain", "dry_sand"]])
def test_limits_and_traction_interrupted_while_computing_say_nothing_was_finished(tmp_path, monkeypatch, capsys,
                                                                                  command):
    import handling.cli.traction
    import handling.limits

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(handling.limits, "limits", interrupted)  # imported when the command runs
    monkeypatch.setattr(handling.cli.traction, "traction", interrupted)
    assert main([*command, "--csv", "out.csv"]) == 130
    assert "interrupted; nothing was finished" in capsys.readouterr().err
    assert not list(tmp_path.iterdir())
