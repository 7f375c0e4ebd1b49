"""ISO 7401 step-steer metrics against the closed form of the linear two-axle model.

A two-axle Ackermann vehicle with the linear force law, no CG height (no load transfer), no
rolling resistance and no drag is, for a small step, exactly the linear bicycle model of
docs/design.md §6 with the locked drive's yaw damping:

    m (v̇ + u r) = −C_1 ((v + x_1 r)/u − δ) − C_2 (v + x_2 r)/u
    I_z ṙ     = −x_1 C_1 ((v + x_1 r)/u − δ) − x_2 C_2 (v + x_2 r)/u − C_x t² r/(2u)
    a_y = v̇ + u r

with the axle loads of a beam on two supports, N_1 = W |x_2|/L, N_2 = W x_1/L, C_i = k_y,i N_i and
C_x = k_x W/2 per side. Its response to an ideal step and to a ramp is written here in closed
form (x = A⁻¹(e^{At} − I) B δ, and the ramp's A⁻²(e^{At} − I − A t) B δ/T superposed), and the
metrics are read from it on a fine grid — independently of the package, which simulates the full
non-linear model and applies :func:`handling.simulate.step_response_metrics`.
"""

import math

import numpy as np
import pytest
from scipy.linalg import expm

from handling.simulate import step_response_metrics, step_steer
from handling.vehicle import vehicle_from_dict

MASS, INERTIA, TRACK, X1, X2 = 10_000.0, 20_000.0, 2.0, 1.2, -1.8
KX, KY1, KY2, G = 15.0, 10.0, 14.0, 9.81
SPEED, STEP, START = 15.0, 0.002, 0.5

BICYCLE = {
    "name": "BICYCLE", "steering": "ackermann", "contact": "tyre", "driveline": "locked",
    "hull": {"mass": MASS, "yaw_inertia": INERTIA, "cg_height": 0.0, "track_width": TRACK, "frontal_area": 0.0,
             "drag_coefficient": 0.0},
    "axles": {"positions": [X1, X2], "suspension_stiffness": 1e5, "steered": [1], "ackermann": 0.0,
              "rolling_radius": 0.5},
    "ground": {"law": "linear", "longitudinal_stiffness": KX, "lateral_stiffness": [KY1, KY2],
               "rolling_resistance": 0.0, "rolling_resistance_speed": 0.0},
    "environment": {"grade": 0.0, "air_density": 1.2, "gravity": G},
}


def linear_model(u=SPEED):
    weight, span = MASS * G, X1 - X2
    n1, n2 = weight * abs(X2) / span, weight * X1 / span
    c1, c2, cx = KY1 * n1, KY2 * n2, KX * weight / 2
    a = np.array([[-(c1 + c2) / (MASS * u), -(c1 * X1 + c2 * X2) / (MASS * u) - u],
                  [-(c1 * X1 + c2 * X2) / (INERTIA * u), -(c1 * X1 ** 2 + c2 * X2 ** 2 + cx * TRACK ** 2 / 2) / (INERTIA * u)]])
    b = np.array([c1 / MASS, c1 * X1 / INERTIA])
    return a, b


def exponentials(a, s):
    """e^{A s} for every s, (N, 2, 2), from the eigendecomposition A = V Λ V⁻¹ (distinct
    eigenvalues: e^{A s} = V e^{Λ s} V⁻¹; the real part, A being real)."""
    values, vectors = np.linalg.eig(a)
    assert abs(values[0] - values[1]) > 1e-6 * np.abs(values).max()  # not defective: diagonalisable
    inverse = np.linalg.inv(vectors)
    return np.einsum("ij,nj,jk->nik", vectors, np.exp(np.outer(s, values)), inverse).real


def test_the_eigendecomposition_exponential_is_scipys_expm():
    a, _ = linear_model()
    s = np.array([0.0, 1e-3, 0.05, 0.5, 3.0, 6.0])
    np.testing.assert_allclose(exponentials(a, s), [expm(a * value) for value in s], rtol=1e-12, atol=1e-14)


def closed_form(t, ramp_time=0.0, u=SPEED):
    """(yaw rate, lateral acceleration) for a step of STEP at START (over ramp_time), closed form
    (the matrix exponentials of every sample at once, :func:`exponentials`)."""
    a, b = linear_model(u)
    ainv = np.linalg.inv(a)
    tau = t - START

    def exponential(s):  # e^{A s} for every s, (N, 2, 2)
        return exponentials(a, s)

    if ramp_time == 0.0:
        x = np.einsum("ij,njk,k->ni", ainv, exponential(tau) - np.eye(2), b) * STEP
        x[tau < 0] = 0.0
        delta = np.where(tau >= 0, STEP, 0.0)
    else:
        def rho(s):  # A^-2 (e^{As} - I - A s) B, zero before s = 0
            inner = exponential(s) - np.eye(2) - a[None] * s[:, None, None]
            out = np.einsum("ij,njk,k->ni", ainv @ ainv, inner, b)
            out[s <= 0] = 0.0
            return out
        x = (rho(tau) - rho(tau - ramp_time)) * STEP / ramp_time
        delta = STEP * np.clip(tau / ramp_time, 0.0, 1.0)
    xdot = x @ a.T + b[None, :] * delta[:, None]
    return np.vstack([x[:, 1], xdot[:, 0] + u * x[:, 1]])


@pytest.mark.parametrize("ramp_time", [0.0, 0.1])
def test_step_steer_metrics_match_the_linear_two_axle_closed_form(ramp_time):
    vehicle = vehicle_from_dict(BICYCLE, "bicycle")
    duration = START + 6.0
    result = step_steer(vehicle, speed=SPEED, step=STEP, duration=duration, start=START, ramp_time=ramp_time,
                        rate=1000.0).check()
    t = np.arange(0.0, duration + 1e-12, 1e-4)  # the closed form on a ten times finer grid
    exact = closed_form(t, ramp_time)
    reference = START + ramp_time / 2
    a, b = linear_model()
    steady = -np.linalg.solve(a, b) * STEP
    expected_gains = {"yaw_rate": steady[1] / STEP, "lateral_acceleration": SPEED * steady[1] / STEP}
    for row, name in enumerate(("yaw_rate", "lateral_acceleration")):
        mine = result.metrics[name]
        theirs = step_response_metrics(t, exact[row], reference, STEP, start=START, settle_window=0.6,
                                       corners=(START, START + ramp_time))
        # gains against the analytic steady state (achieved: 5e-7 — the simulation is the non-linear
        # model at δ = 0.002 rad — and 1e-15 for the closed form's own)
        assert mine["gain"] == pytest.approx(expected_gains[name], rel=5e-6), name
        assert theirs["gain"] == pytest.approx(expected_gains[name], rel=1e-12), name
        assert mine["initial"] == pytest.approx(0.0, abs=1e-12), name
        for key in ("response_time", "rise_time", "time_to_63_percent", "peak_response_time"):
            if math.isnan(theirs[key]):
                assert math.isnan(mine[key]), (name, key)
            else:
                # crossings interpolated between 1 ms samples against a 0.1 ms grid (achieved 5e-6 s)
                assert mine[key] == pytest.approx(theirs[key], abs=5e-5), (name, key, mine[key], theirs[key])
        assert mine["overshoot"] == pytest.approx(theirs["overshoot"], abs=1e-5), name  # achieved 8e-7
    # the lateral acceleration jumps with an ideal step (no tyre lag in this model): its times are
    # not a response's (null, with the reason), and the initial value is the one before the step
    if ramp_time == 0.0:
        jump = exact[1][np.searchsorted(t, START)]
        assert jump > 0.5 * SPEED * steady[1]
        metrics = result.metrics["lateral_acceleration"]
        assert math.isnan(metrics["peak_response_time"]) and "jumps" in metrics["reasons"]["peak_response_time"]
        assert not result.metrics["yaw_rate"]["reasons"]  # the yaw rate builds up: its times stand


def test_the_default_ideal_step_of_the_aswv_gives_a_positive_lateral_acceleration_gain():
    """The case the initial-value bug showed: δ = 2° at 10 m/s, ideal step. The gain is the
    steady-state a_y per radian, V r/δ with r/δ the yaw-rate gain of the same run."""
    result = step_steer("aswv", speed=10.0, step=math.radians(2.0)).check()
    metrics = result.metrics
    assert metrics["lateral_acceleration"]["gain"] > 0
    assert metrics["lateral_acceleration"]["gain"] == pytest.approx(10.0 * metrics["yaw_rate"]["gain"], rel=2e-3)
    assert 0 <= metrics["yaw_rate"]["overshoot"] < 0.1
