"""A part of the model added in one module (tests/lateral_lag_part.py) trims, simulates and
linearises through every door, with nothing in the package knowing it (docs/design.md §13.4).

The part lags every contact's lateral slip over a relaxation length σ. Independent checks: in a
steady state the lag is at its steady value, so every trim, stiffness and linear criterion is the
model's without the part (to rounding); the linearisation gains one mode per contact whose
diagonal entry is the closed form −|u_w|/σ; the zero-frequency gains are unchanged (−A⁻¹B); the
exact Jacobian agrees with central differences of f; a step steer no longer moves the lateral
acceleration at the instant of the step.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
import threading
from pathlib import Path

import numpy as np
import pytest

from handling.errors import SpecificationError
from handling.model import ModelOptions, linearise, shared_model
from handling.simulate import Simulator
from handling.simulate.closed_loop import follow
from handling.simulate import courses
from handling.simulate.maneuvers import step_steer
from handling.stability import StabilityAnalyser
from handling.trim import Trimmer, batch_trim, trim
from handling.vehicle import with_terrain

from lateral_lag_part import LateralLag
from thesis_vehicles import thesis

LENGTH = 0.8  # m, the relaxation length of the tests
LAG = ModelOptions(parts=(LateralLag(LENGTH),))
OPEN_ASWV = dataclasses.replace(thesis("aswv"), driveline="open", name="aswv_open")
VEHICLES = {"aswv": thesis("aswv"), "aswv_open": OPEN_ASWV, "8rwtv": thesis("8rwtv"), "sswv": thesis("sswv")}


def close(a, b, rel=1e-9, abs_=1e-12):
    return np.allclose(np.asarray(a, float), np.asarray(b, float), rtol=rel, atol=abs_)


def test_the_part_declares_its_states_parameters_and_outputs():
    model = shared_model(thesis("aswv"), LAG)
    lagged = [f"lagged_lateral_slip_{c}" for c in model.contact_names]
    assert model.state_names == ["u", "v", "r", "X", "Y", "psi", *lagged]
    assert model.linear_state_names == ["u", "v", "r", *lagged]
    assert model.parameter_names[-1] == "relaxation_length" and model.p[-1] == LENGTH
    assert all(model.output_units[name] == "-" and model.state_units[name] == "-" for name in lagged)
    assert model.trim_layout.names == shared_model(thesis("aswv")).trim_layout.names  # the trim solves the same unknowns
    assert shared_model(thesis("aswv")).state_names == ["u", "v", "r", "X", "Y", "psi"]  # off by default


@pytest.mark.parametrize("name", list(VEHICLES))
def test_a_trim_with_the_part_is_the_trim_without_it(name):
    vehicle = VEHICLES[name]
    for spec in ({"radius": 100.0, "speed": 10.0}, {"radius": 30.0, "speed": 5.0}):
        lagged, plain = trim(vehicle, model_options=LAG, **spec), trim(vehicle, **spec)
        assert lagged.success and plain.success, (lagged.message, plain.message)
        assert close(list(lagged.inputs.values()), list(plain.inputs.values()))
        assert close([lagged.outputs[k] for k in plain.outputs], list(plain.outputs.values()), abs_=1e-9)
        model = shared_model(vehicle, LAG)
        assert lagged.x.size == len(model.state_names)
        for contact in model.contact_names:  # the lag at its steady value: the kinematic slip
            assert lagged.state[f"lagged_lateral_slip_{contact}"] == pytest.approx(lagged.outputs[f"sy_{contact}"],
                                                                                    rel=1e-12, abs=1e-15)
        xdot = np.array(model.f(lagged.x, lagged.u, model.p)).ravel()
        assert np.max(np.abs(xdot[:3])) < 1e-8 and np.max(np.abs(xdot[6:])) < 1e-9  # a steady state of f


def test_a_batch_and_a_trimmer_from_threads_agree_with_the_single_trim():
    radii, speeds = [40.0, 100.0, 400.0], [4.0, 9.0]
    batch = batch_trim(thesis("8rwtv"), radius=radii, speed=speeds, model_options=LAG)
    assert batch.success.all()
    assert close(batch.w, batch_trim(thesis("8rwtv"), radius=radii, speed=speeds).w)
    trimmer = Trimmer(thesis("8rwtv"), LAG)
    points = [(r, v) for r in radii for v in speeds]
    serial = [trimmer.solve(radius=r, speed=v).x for r, v in points]
    out = {}

    def work(k):
        out[k] = [trimmer.solve(radius=r, speed=v).x for r, v in points]

    threads = [threading.Thread(target=work, args=(k,)) for k in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert all(np.array_equal(np.array(out[k]), np.array(serial)) for k in range(4))
    k = 3
    assert close(batch.point(k).x, serial[k])


@pytest.mark.parametrize("name", ["aswv", "aswv_open", "8rwtv"])
def test_the_linearisation_gains_one_lag_mode_per_contact(name):
    vehicle = VEHICLES[name]
    model, plain = shared_model(vehicle, LAG), shared_model(vehicle)
    lagged, base = trim(vehicle, radius=100.0, speed=10.0, model_options=LAG), trim(vehicle, radius=100.0, speed=10.0)
    lin, lin0 = linearise(model, lagged.x, lagged.u), linearise(plain, base.x, base.u)
    n = len(model.contact_names)
    assert lin.A.shape == (3 + n, 3 + n) and lin.state_names == model.linear_state_names
    eps = model.options.speed_scale
    # closed form: d(s_y')/dt = |u_w|/σ (s_y − s_y'), u_w = V_p − s_x |V_p|_ε (sliding slips); with
    # open differentials the wheel speeds, and so s_y, follow the lagged forces: no closed form
    for k, contact in enumerate(model.contact_names if model.vehicle.driveline != "open" else ()):
        peripheral, slip = lagged.outputs[f"Vp_{contact}"], lagged.outputs[f"sx_{contact}"]
        rolling = peripheral - slip * math.hypot(peripheral, eps)
        assert lin.A[3 + k, 3 + k] == pytest.approx(-math.hypot(rolling, eps) / LENGTH, rel=1e-9)
    for of in ("r", "lateral_acceleration", "sideslip"):  # zero-frequency gains: the steady state's
        by = model.input_names[0]
        assert lin.steady_state_gain(of, by) == pytest.approx(lin0.steady_state_gain(of, by), rel=1e-7)
    # the exact Jacobian against central differences of f
    f = lambda x: np.array(model.f(x, lagged.u, model.p)).ravel()  # noqa: E731
    rows = [model.state_names.index(s) for s in model.linear_state_names]
    for j, column in enumerate(rows):
        step = 1e-6 * max(1.0, abs(lagged.x[column]))
        plus, minus = lagged.x.copy(), lagged.x.copy()
        plus[column] += step
        minus[column] -= step
        numeric = (f(plus) - f(minus))[rows] / (2 * step)
        assert np.allclose(lin.A[:, j], numeric, rtol=1e-5, atol=1e-5 * np.abs(lin.A).max())


def test_the_stability_analysis_reads_the_steady_stiffnesses():
    lagged = StabilityAnalyser(thesis("aswv"), LAG).at_trim(radius=100.0, speed=10.0)
    plain = StabilityAnalyser(thesis("aswv")).at_trim(radius=100.0, speed=10.0)
    assert lagged.success and plain.success
    for a, b in zip(lagged.contacts, plain.contacts):
        assert a.cornering == pytest.approx(b.cornering, rel=1e-9)
        assert a.cornering_effective == pytest.approx(b.cornering_effective, rel=1e-7)
    for a, b in ((lagged.linear, plain.linear), (lagged.linear_effective, plain.linear_effective)):
        assert a.static_margin == pytest.approx(b.static_margin, rel=1e-7)
        assert a.stability_factor == pytest.approx(b.stability_factor, rel=1e-7)
    assert lagged.bayar == pytest.approx(plain.bayar, rel=1e-7)
    assert lagged.classification == plain.classification
    assert len(lagged.linearisation.modes) == 3 + 6 and len(plain.linearisation.modes) == 3


def test_a_step_steer_builds_the_lateral_force_over_the_relaxation_length():
    lagged = step_steer(thesis("aswv"), speed=10.0, step=0.02, duration=4.0, model_options=LAG)
    plain = step_steer(thesis("aswv"), speed=10.0, step=0.02, duration=4.0)
    assert lagged.success and plain.success
    after = np.searchsorted(plain.t, 1.0 + 1e-9)  # the first sample after the step at t = 1 s
    final = plain.outputs["lateral_acceleration"][-1]
    assert plain.outputs["lateral_acceleration"][after] > 0.2 * final  # the force is there at once
    # with the lag it builds over about σ/V = 0.08 s: at 0.01 s after the step far less of it
    assert lagged.outputs["lateral_acceleration"][after] < 0.5 * plain.outputs["lateral_acceleration"][after]
    assert lagged.outputs["lateral_acceleration"][-1] == pytest.approx(final, rel=1e-3)  # the same steady state


def test_a_closed_loop_run_and_a_run_from_a_trim_hold_the_steady_state():
    sim = Simulator(thesis("aswv"), LAG)
    start = sim.trim(radius=100.0, speed=10.0)
    run = sim.run(dict(start.inputs), 2.0, start)
    assert run.success
    for name in sim.model.state_names[6:]:
        assert np.max(np.abs(run.states[name] - start.state[name])) < 1e-9
    circle = follow(thesis("aswv"), courses.circle(60.0, turns=0.25), 8.0, model_options=LAG)
    plain = follow(thesis("aswv"), courses.circle(60.0, turns=0.25), 8.0)
    assert circle.success and plain.success
    assert abs(circle.metrics["max_path_error"] - plain.metrics["max_path_error"]) < 0.05


def test_bad_parts_are_refused_with_the_reason():
    with pytest.raises(SpecificationError, match="not a model part"):
        ModelOptions(parts=("lag",))
    with pytest.raises(SpecificationError, match="relaxation_length"):
        LateralLag(0.0)
    with pytest.raises(SpecificationError, match="declared twice"):
        shared_model(thesis("sswv"), ModelOptions(parts=(LateralLag(0.5), LateralLag(0.6))))
    soft = with_terrain((thesis("8rwtv")), "sandy_loam")
    with pytest.raises(SpecificationError, match="along the contact"):
        shared_model(soft, LAG)


def test_the_guide_shows_the_part_as_it_is_tested():
    """docs/design.md §13.4's example is this module's class, word for word."""
    guide = (Path(__file__).parents[1] / "docs" / "design.md").read_text()
    section = guide[guide.index("### 13.4"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    assert inspect.getsource(LateralLag).strip() in code
