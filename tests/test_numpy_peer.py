"""An independent NumPy re-implementation of the equations (the benchmark's peer) agrees with
the CasADi graph, and its SciPy trim agrees with the package's."""

import numpy as np
import pytest

from analysis.numpy_model import NumpyVehicle
from thesis_vehicles import thesis
from handling.trim import trim

from conftest import SHIPPED


@pytest.mark.parametrize("name", SHIPPED)
def test_numpy_right_hand_side_equals_the_casadi_graph(models, name):
    model = models[name]
    peer = NumpyVehicle(thesis(name))
    rng = np.random.default_rng(7)
    for _ in range(25):
        x = np.array([rng.uniform(-2, 12), rng.uniform(-1, 1), rng.uniform(-1, 1), 3.0, -1.0, rng.uniform(-3, 3)])
        u = np.array([rng.uniform(-0.5, 0.5), rng.uniform(0, 12)]) if name == "aswv" else rng.uniform(-10, 12, 2)
        a = np.array(model.f(x, u, model.p)).ravel()
        assert np.allclose(a, peer.rhs(x, u), rtol=1e-12, atol=1e-12)


def test_scipy_trim_agrees_with_the_package():
    vehicle = thesis("8rwtv")
    peer = NumpyVehicle(vehicle)
    result = trim(vehicle, radius=100.0, speed=7.0).check()
    guess = [0.0, 7.0 * 0.97, 7.0 * 1.03]
    solution, ok, _ = peer.trim(100.0, 7.0, guess)
    assert ok
    # fsolve stops once its step is below xtol = 1.5e-8 (relative); from this guess its last step is
    # quadratically small and the roots agree to rounding (measured), 1e-10 leaves room for other libm's
    assert solution[1] == pytest.approx(result.inputs["track_speed_left"], rel=1e-10)
    assert solution[2] == pytest.approx(result.inputs["track_speed_right"], rel=1e-10)


@pytest.mark.parametrize("name", ["10rwtv", "aswv"])
def test_python_control_trim_agrees_with_the_package_and_fsolve(name):
    """The benchmark's second peer: the NumPy model as a control.NonlinearIOSystem, trimmed by
    control.find_operating_point (derivatives zero, outputs V and r fixed), from fsolve's guess."""
    from analysis.control_peer import ControlPeer

    vehicle = thesis(name)
    peer = NumpyVehicle(vehicle)
    result = trim(vehicle, radius=100.0, speed=7.0).check()
    guess = [0.0, 0.05, 7.0] if name == "aswv" else [0.0, 7.0 * 0.97, 7.0 * 1.03]
    other = ControlPeer(peer)
    solution, ok, _ = other.trim(100.0, 7.0, guess)
    assert ok
    # scipy.optimize.root's hybrd with the fsolve peer's xtol = 1e-12: the roots agree to rounding
    # (measured 2e-15 relative); 1e-10 as for fsolve (1e-7 on python-control 0.10.1: root's default xtol)
    import control

    assert other.tolerance == (1e-10 if hasattr(control, "find_operating_point") else 1e-7)
    assert solution[1:] == pytest.approx(list(result.inputs.values()), rel=other.tolerance)
    assert solution[0] == pytest.approx(result.state["v"], rel=other.tolerance)
    assert solution == pytest.approx(peer.trim(100.0, 7.0, guess)[0], rel=other.tolerance, abs=1e-14)


def test_peer_report_agrees_with_the_package_study_on_a_small_grid():
    """The benchmark's report peer (finite differences and fsolve) against the package's exact
    derivatives: steady states, S, static margins, classes, gradients, modes, sensitivities."""
    from analysis import numpy_report
    from analysis.benchmark import _same_study
    from handling.report.stability import ReportGrid, study

    grid = ReportGrid(radii=(15.0, 100.0), speeds=(3.0, 7.0, 12.0), gain_speeds=(2.0, 8.0), points=((100.0, 7.0),),
                      refine=2)
    for name in ("aswv", "6rwtv"):
        vehicle = thesis(name)
        assert _same_study(study(vehicle, grid), numpy_report.study(vehicle, grid)) >= 6


def test_peer_cornering_stiffness_at_small_slip_is_peak_shape_friction_load():
    """Straight driving at zero slip (no rolling resistance or drag to overcome): C_axle =
    peak·E·μ·ΣF_z (docs/design.md §6), from the peer's finite differences of the force law."""
    import dataclasses

    from analysis.numpy_report import PeerAnalysis

    vehicle = thesis("8rwtv")
    vehicle = dataclasses.replace(
        vehicle, hull=dataclasses.replace(vehicle.hull, drag_coefficient=0.0),
        ground=dataclasses.replace(vehicle.ground, rolling_resistance=0.0, rolling_resistance_speed=0.0))
    analysis = PeerAnalysis(vehicle)
    state, inputs = analysis.radius_trim(float("inf"), 0.5, analysis.guess(float("inf"), 0.5))
    loads = analysis.peer.evaluate(np.array([*state, 0, 0, 0]), inputs)["fz"].reshape(-1, 2).sum(axis=1)
    expected = 0.94 * 10.7 * 0.8 * loads
    # the central difference over ±h = 1e-6 straddles the resultant slip's kink at zero: error E h / 2
    np.testing.assert_allclose(analysis.cornering_stiffness(state, inputs), expected, rtol=1e-5)
