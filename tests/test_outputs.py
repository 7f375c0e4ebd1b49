"""A batch's outputs on demand (handling.trim.outputs): a run asked to keep some outputs, or none,
gives every other one when it is read, equal to what a run that keeps them all holds; a run in
chunks gives the run whole; a batch sent to another process keeps its source."""

import dataclasses
import math
import pickle

import numpy as np
import pytest

import handling.trim.engine as engine_module
from handling import load_vehicle
from handling.report.trims import table_outputs, tidy
from handling.trim import TrimEngine

RADII = np.array([-30.0, 15.0, 40.0, 100.0, math.inf])
SPEEDS = np.array([2.0, 7.0, 12.0, 17.0])  # with points beyond the engine's power and the friction limit


def _engine(name):
    vehicle = dataclasses.replace(load_vehicle("aswv"), driveline="open") if name == "aswv-open" else name
    return TrimEngine(vehicle, compiled=False)


def _grid(engine):
    return engine.specification({"radius": np.repeat(RADII, SPEEDS.size), "speed": np.tile(SPEEDS, RADII.size)})


@pytest.fixture(scope="module", params=["8rwtv", "aswv-open"])
def runs(request):
    engine = _engine(request.param)
    spec = _grid(engine)
    return engine, spec, engine.run(spec), engine.run(spec, outputs=[]), engine.run(spec, outputs=["sideslip", "Fz_1L"])


def test_outputs_read_on_demand_are_the_kept_ones(runs):
    """Every output of the model, read from a batch that kept none, equals the kept one to
    rounding (the model graph's outputs at w against the fused point's at its root: measured
    1.2e-14 of the value, 5e-13 with open differentials, which the graph solves by iteration)."""
    engine, _, full, lean, some = runs
    assert not full.success.all() and full.success.sum() >= 12
    assert lean.y.shape == (0, len(full)) and some.output_names == ["sideslip", "Fz_1L"]
    assert lean.model_output_names == full.output_names == list(engine.model.output_names)
    for name in full.output_names:
        kept, computed = full.output(name), lean.output(name)
        assert np.array_equal(np.isnan(kept), np.isnan(computed)), name
        assert np.allclose(computed, kept, rtol=1e-11, atol=1e-9, equal_nan=True), name
    assert np.array_equal(some.output("sideslip"), full.output("sideslip"), equal_nan=True)  # kept: as solved
    for name in ("reasons", "messages", "solved_by"):
        assert list(getattr(lean, name)) == list(getattr(full, name))


def test_a_point_of_a_lean_batch_has_every_output(runs):
    _, _, full, lean, some = runs
    for k in np.flatnonzero(full.success)[:4]:
        a, b, c = full.point(int(k)), lean.point(int(k)), some.point(int(k))
        assert list(a.outputs) == list(b.outputs) == list(c.outputs)
        assert c.outputs["sideslip"] == a.outputs["sideslip"]
        for name, value in a.outputs.items():
            assert b.outputs[name] == pytest.approx(value, rel=1e-11, abs=1e-9), name
        assert (a.inputs, a.message, a.connected) == (b.inputs, b.message, b.connected)
        assert a.state.keys() == b.state.keys()  # u, v, r from w; the parts' states are outputs
        assert all(b.state[key] == pytest.approx(value, rel=1e-11, abs=1e-12) for key, value in a.state.items())


def test_tables_read_what_a_lean_batch_computes(runs):
    engine, _, full, lean, _ = runs
    names = table_outputs(engine.model.output_names, contacts=True)
    assert {"sideslip", "torque_left", "Fz_1L", "alpha_1R"} <= set(names)
    a, b = tidy(full, names), tidy(lean, names)
    assert a.keys() == b.keys()
    for name in a:
        assert np.allclose(a[name], b[name], rtol=1e-11, atol=1e-9, equal_nan=True), name
    with pytest.raises(KeyError, match="no_such_output"):
        lean.output("no_such_output")


def test_a_run_in_chunks_is_the_run_whole(runs, monkeypatch):
    """Seven points at a time (RUN_CHUNK), the grid's failures included: the same reasons, messages,
    states and certificates as the run whole."""
    engine, spec, full, _, _ = runs
    monkeypatch.setattr(engine_module, "RUN_CHUNK", 7)
    chunked = engine.run(spec, outputs=[])
    assert list(chunked.reasons) == list(full.reasons) and chunked.messages == full.messages
    assert np.array_equal(chunked.w, full.w, equal_nan=True) and list(chunked.connected) == list(full.connected)
    assert sorted(chunked.closest) == sorted(full.closest)


def test_a_lean_batch_sent_to_another_process_keeps_its_source(runs):
    _, _, full, lean, _ = runs
    again = pickle.loads(pickle.dumps(lean))
    assert np.allclose(again.output("lateral_acceleration"), full.output("lateral_acceleration"), rtol=1e-11,
                       equal_nan=True)


def test_an_interrupted_run_in_chunks_keeps_the_chunks_it_finished(runs, monkeypatch):
    """Ctrl-C in the third chunk: the interrupt carries the batch of every point, the first two
    chunks' as the run whole gives them, the rest ``interrupted``."""
    engine, spec, full, _, _ = runs
    monkeypatch.setattr(engine_module, "RUN_CHUNK", 7)
    original, calls = TrimEngine._run, []

    def interrupted(self, *args, **kwargs):
        calls.append(1)
        if len(calls) == 3:
            raise KeyboardInterrupt
        return original(self, *args, **kwargs)
    monkeypatch.setattr(TrimEngine, "_run", interrupted)
    with pytest.raises(KeyboardInterrupt) as info:
        engine.run(spec, outputs=["sideslip"])
    partial = info.value.partial
    assert len(partial) == len(spec) and list(partial.reasons[:14]) == list(full.reasons[:14])
    assert set(partial.reasons[14:]) == {"interrupted"} and np.isnan(partial.w[:, 14:]).all()
    # the rows not reached hold one string, not a copy each (8 bytes a point, not 68: tabular.object_column)
    assert len({id(reason) for reason in partial.reasons[14:]}) == 1
    assert np.array_equal(partial.output("sideslip")[:14], full.output("sideslip")[:14], equal_nan=True)
