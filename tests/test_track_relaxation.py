"""A track's relaxation lengths from its contact geometry (``axles.relaxation_length = "contact"``,
handling.model.relaxation.ContactRelaxation): each road wheel's share relaxes over half the mean
distance its elements have travelled since they touched down — alike on firm ground, weighted by
the soil's shear stiffness (its modulus K) on soft ground — checked against the geometry, against
the moving-average renewal of the shear field it stands for, and in the exact Jacobian."""

import math

import numpy as np
import pytest

from handling import ModelOptions, VehicleModel, load_vehicle
from handling.model import terramechanics
from handling.model.linearise import linearise
from handling.model.relaxation import RELAXATION_POINTS
from handling.model.soft_ground import share_bounds
from handling.trim import Trimmer
from handling.vehicle import with_terrain

EPS = ModelOptions().speed_scale


def _shares(vehicle, forward=True):
    """σ_i = |x_entry − x̄_i|/2 of every share, written out: the entry is the front of the ground
    contact driving forwards (V_p > 0), the rear in reverse."""
    positions, length = vehicle.axles.positions, vehicle.axles.contact_length
    centre = 0.5 * (positions[0] + positions[-1])
    entry = centre + (0.5 if forward else -0.5) * length
    share = length / len(positions)
    return [0.5 * abs(entry - (centre + 0.5 * length - (i + 0.5) * share)) for i in range(len(positions))]


def _lag_rows(vehicle, trim):
    """The lag's diagonal of the exact Jacobian and |u_w|_ε of each contact, with the rows' off-diagonal
    entries between contacts."""
    model = VehicleModel(vehicle)
    lin = linearise(model, trim.x, trim.u)
    rows = [lin.state_names.index(f"lateral_slip_{c}") for c in model.contact_names]
    u, r = trim.state["u"], trim.state["r"]
    half = 0.5 * vehicle.hull.track_width
    rolling = [math.hypot(u - r * (half if c.endswith("L") else -half), EPS) for c in model.contact_names]
    between = max(abs(lin.A[i, j]) for i in rows for j in rows if i != j)
    return model.contact_names, np.diag(lin.A)[rows], np.array(rolling), between


@pytest.mark.parametrize("speed", [7.0, -5.0])
def test_on_firm_ground_each_share_relaxes_over_half_its_distance_from_the_entry(speed):
    """8RWTV (4.5 m on the ground, four road wheels): σ = 0.28, 0.84, 1.41, 1.97 m front to rear
    driving forwards, the other way round in reverse; ∂ṡ'/∂s' = −|u_w|_ε/σ_i exactly (1e-12) in a
    turn, nothing between contacts."""
    vehicle = load_vehicle("8rwtv").without_powertrain()
    assert vehicle.axles.relaxation_length == "contact"
    trimmer = Trimmer(vehicle)
    trim = trimmer.solve(steering_input=0.05, mean_speed_input=speed).check()
    assert trim.state["r"] != 0.0 and (trim.state["u"] > 0) == (speed > 0)
    names, diagonal, rolling, between = _lag_rows(vehicle, trim)
    sigma = _shares(vehicle, forward=speed > 0)
    assert sigma[0 if speed > 0 else -1] == pytest.approx(0.28125) and sigma[-1 if speed > 0 else 0] == pytest.approx(1.96875)
    for name, value, speed_w in zip(names, diagonal, rolling):
        assert value == pytest.approx(-speed_w / sigma[int(name[:-1]) - 1], rel=1e-12)
    assert between == 0.0
    # and trims as without the lag
    plain = Trimmer(vehicle.with_parts(lag=False)).solve(steering_input=0.05, mean_speed_input=speed).check()
    assert trim.state["r"] == pytest.approx(plain.state["r"], rel=1e-12)


def _renewal_length(sliding_x, lateral, peripheral, low, high, entry, modulus, points=4001):
    """The relaxation length the shear field's renewal gives, computed independently: each element at
    ξ behind the entry follows a lateral-sliding change as its moving average over ξ of travel,
    (1 − e^(−iωξ/V))/(iωξ/V), and weighs in by ξ ∂τ_y/∂j_y of the Janosi–Hanamoto stress
    (1 − e^(−|j|/K)) ĵ, by central differences; σ = −V φ/ω of the share's force at a small ω."""
    x = np.linspace(low, high, points)
    xi = np.abs(entry - x)
    j_x, j_y = sliding_x * xi / peripheral, lateral * xi / peripheral

    def tau_y(jy):
        size = np.hypot(j_x, jy)
        return -np.expm1(-size / modulus) * jy / size

    h = 1e-7 * modulus
    stiffness = (tau_y(j_y + h) - tau_y(j_y - h)) / (2 * h)
    omega = 1e-4 * peripheral
    phase = omega * xi / peripheral
    average = np.ones_like(phase, dtype=complex)
    moving = phase > 0
    average[moving] = (1 - np.exp(-1j * phase[moving])) / (1j * phase[moving])
    response = np.trapezoid(stiffness * xi * average, x)
    return -peripheral * np.angle(response) / omega


@pytest.mark.parametrize("share", [0, 1, 3])
@pytest.mark.parametrize("slip", [(0.0, 0.0), (-0.3, 0.1), (-0.05, 0.4), (-3.0, 0.0), (-0.01, 1.0)])
def test_on_soft_ground_the_share_s_length_is_the_renewal_of_its_shear_field(share, slip):
    """terramechanics.shear_relaxation_length (the model's 16 Gauss–Legendre points) against the renewal
    model evaluated on a dense grid (1e-4): from free rolling, where it is (a² + ab + b²)/(3(a + b)),
    to a soil sheared far past K, where it falls to (a + b)/4 behind the entry's share and to the
    boundary layer K/|s| deep in that share (26 mm at a lateral slip of 1) — K (here 25 mm) sets
    where between."""
    low, high, front, rear = share_bounds(share, [1.8, 0.6, -0.6, -1.8], 4.5)
    peripheral, modulus = 5.0, 0.025
    sliding, lateral = slip[0] * peripheral, slip[1] * peripheral
    nodes, weights = terramechanics.gauss_legendre(RELAXATION_POINTS)
    sigma = float(terramechanics.shear_relaxation_length(sliding, lateral, 0.0, peripheral, low, high, front, rear,
                                                         modulus, nodes, weights, EPS))
    a, b = front - high, front - low
    if slip == (0.0, 0.0):
        assert sigma == pytest.approx((a * a + a * b + b * b) / (3 * (a + b)), rel=1e-12)
    elif share and abs(slip[0]) > 0:  # |j| ≥ 0.05 a > 2 K behind the entry's share
        assert sigma == pytest.approx((a + b) / 4, rel=1e-6)
    assert sigma == pytest.approx(_renewal_length(sliding, lateral, peripheral, low, high, front, modulus), rel=1e-4)
    if slip == (-0.01, 1.0) and not share:
        assert 0.5 * modulus < sigma < 2 * modulus


def test_on_soft_ground_the_jacobian_carries_the_soil_weighted_lengths():
    """The 8RWTV on sandy loam in a 60 m turn: the lag's diagonal is −|u_w|_ε/σ with σ the soil-weighted
    length at the trim's kinematics (1e-10), nothing between contacts, the trim that of the model
    without the lag."""
    vehicle = with_terrain(load_vehicle("8rwtv").without_powertrain(), "sandy_loam")
    trim = Trimmer(vehicle).solve(radius=60.0, speed=5.0).check()
    plain = Trimmer(vehicle.with_parts(lag=False)).solve(radius=60.0, speed=5.0).check()
    assert trim.steering_input == pytest.approx(plain.steering_input, rel=1e-12)
    names, diagonal, rolling, between = _lag_rows(vehicle, trim)
    assert between == 0.0
    u, v, r = (trim.state[k] for k in ("u", "v", "r"))
    half = 0.5 * vehicle.hull.track_width
    nodes, weights = terramechanics.gauss_legendre(RELAXATION_POINTS)
    positions, modulus = vehicle.axles.positions, vehicle.ground.shear_deformation_modulus
    for name, value, speed_w in zip(names, diagonal, rolling):
        axle, y = int(name[:-1]) - 1, half if name.endswith("L") else -half
        low, high, front, rear = share_bounds(axle, positions, vehicle.axles.contact_length)
        peripheral = trim.outputs[f"Vp_{name}"]
        sigma = float(terramechanics.shear_relaxation_length(u - r * y - peripheral, v, r, peripheral, low, high, front,
                                                             rear, modulus, nodes, weights, EPS))
        assert value == pytest.approx(-speed_w / sigma, rel=1e-10)
