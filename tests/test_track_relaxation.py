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
from handling.errors import VehicleError
from handling.vehicle import vehicle_from_dict, with_terrain

EPS = ModelOptions().speed_scale


def _shares(vehicle, forward=True):
    """σ_i = |x_entry − x̄_i|/2 of every share, written out: the entry is the front of the ground
    contact driving forwards (V_p > 0), the rear in reverse."""
    positions, length = vehicle.axles.positions, vehicle.axles.contact_length
    centre = 0.5 * (positions[0] + positions[-1])
    entry = centre + (0.5 if forward else -0.5) * length
    share = length / len(positions)
    return [0.5 * abs(entry - (centre + 0.5 * length - (i + 0.5) * share)) for i in range(len(positions))]


def saturated(sigma, vehicle, trim, contact):
    """σ/(1 + q) at the trim's slips, q = |(s_x E, s_y E)|: on the flexible pad the law's small-slip
    stiffness over its limit is its shape E (peak μ E over peak μ); for another law the ratio of the
    stiffness and the limit the law declares (handling.model.force_laws.LAWS)."""
    axle = int(contact[:-1])
    if vehicle.ground.law == "flexible_pad":
        shape = vehicle.ground.shape
        inverse_x = inverse_y = shape[axle - 1] if isinstance(shape, tuple) else shape
    else:
        from handling.model.force_laws import LAWS, law_parameters

        law, par = LAWS[vehicle.ground.law], law_parameters(vehicle, axle - 1)
        inverse_x, inverse_y = (k / law.limit(par) for k in law.stiffness(par))
    q = math.hypot(trim.outputs[f"sx_{contact}"] * inverse_x, trim.outputs[f"sy_{contact}"] * inverse_y)
    return sigma / (1 + math.sqrt(q * q + 1e-12) - 1e-6)


def _lag_rows(vehicle, trim):
    """``(state, contact, |V_p|_ε, ∂ṡ'/∂s')`` of every relaxed slip (lateral, then longitudinal) from the
    exact Jacobian at ``trim``, and the largest entry between two of them."""
    model = VehicleModel(vehicle)
    lin = linearise(model, trim.x, trim.u)
    names = [n for n in lin.state_names if n.startswith(("lateral_slip_", "longitudinal_slip_"))]
    rows = [lin.state_names.index(n) for n in names]
    entries = []
    for name, row in zip(names, rows):
        contact = name.rsplit("_", 1)[1]
        passing = math.hypot(trim.outputs[f"Vp_{contact}"], EPS)  # the track's laying speed |V_p|_ε
        entries.append((name, contact, passing, lin.A[row, row]))
    between = max(abs(lin.A[i, j]) for i in rows for j in rows if i != j)
    return entries, between


@pytest.mark.parametrize("speed", [7.0, -5.0])
def test_on_firm_ground_each_share_relaxes_over_half_its_distance_from_the_entry(speed):
    """8RWTV (4.5 m on the ground, four road wheels): σ = 0.28, 0.84, 1.41, 1.97 m front to rear
    driving forwards, the other way round in reverse; ∂ṡ'/∂s' = −|V_p|_ε/σ_i exactly (1e-12) in a
    turn, nothing between contacts."""
    vehicle = load_vehicle("8rwtv").without_powertrain()
    assert vehicle.axles.relaxation_length == "contact"
    trimmer = Trimmer(vehicle)
    trim = trimmer.solve(steering_input=0.05, mean_speed_input=speed).check()
    assert trim.state["r"] != 0.0 and (trim.state["u"] > 0) == (speed > 0)
    entries, between = _lag_rows(vehicle, trim)
    sigma = _shares(vehicle, forward=speed > 0)
    assert sigma[0 if speed > 0 else -1] == pytest.approx(0.28125) and sigma[-1 if speed > 0 else 0] == pytest.approx(1.96875)
    assert len(entries) == 4 * vehicle.axle_count  # lateral and longitudinal, every contact
    for _, contact, speed_w, value in entries:
        assert value == pytest.approx(-speed_w / saturated(sigma[int(contact[:-1]) - 1], vehicle, trim, contact),
                                      rel=1e-12)
    assert between == 0.0
    # and trims as without the lag
    plain = Trimmer(vehicle.with_parts(lag=False)).solve(steering_input=0.05, mean_speed_input=speed).check()
    assert trim.state["r"] == pytest.approx(plain.state["r"], rel=1e-12)


def _renewal_length(sliding_x, lateral, peripheral, low, high, entry, modulus, points=4001, direction="lateral"):
    """The relaxation length the shear field's renewal gives, computed independently: each element at
    ξ behind the entry follows a lateral-sliding change as its moving average over ξ of travel,
    (1 − e^(−iωξ/V))/(iωξ/V), and weighs in by ξ ∂τ_y/∂j_y of the Janosi–Hanamoto stress
    (1 − e^(−|j|/K)) ĵ, by central differences; σ = −V φ/ω of the share's force at a small ω."""
    x = np.linspace(low, high, points)
    xi = np.abs(entry - x)
    j_x, j_y = sliding_x * xi / peripheral, lateral * xi / peripheral

    def tau(jx, jy):  # the stress in the force's direction
        size = np.hypot(jx, jy)
        return -np.expm1(-size / modulus) * (jy if direction == "lateral" else jx) / size

    h = 1e-7 * modulus
    if direction == "lateral":
        stiffness = (tau(j_x, j_y + h) - tau(j_x, j_y - h)) / (2 * h)
    else:
        stiffness = (tau(j_x + h, j_y) - tau(j_x - h, j_y)) / (2 * h)
    omega = 1e-4 * peripheral
    phase = omega * xi / peripheral
    average = np.ones_like(phase, dtype=complex)
    moving = phase > 0
    average[moving] = (1 - np.exp(-1j * phase[moving])) / (1j * phase[moving])
    response = np.trapezoid(stiffness * xi * average, x)
    return -peripheral * np.angle(response) / omega


@pytest.mark.parametrize("share", [0, 1, 3])
@pytest.mark.parametrize("slip", [(0.0, 0.0), (-0.3, 0.1), (-0.05, 0.4), (-3.0, 0.0), (-0.01, 1.0), (-0.3, 0.0)])
def test_on_soft_ground_the_share_s_length_is_the_renewal_of_its_shear_field(share, slip):
    """terramechanics.shear_relaxation_lengths (the model's 16 Gauss–Legendre points, graded toward the
    entry) against the renewal model evaluated on a dense grid, lateral and longitudinal (1e-4; 1e-3
    for the 8 mm boundary layer of a slip of 3): from free rolling, where it is (a² + ab + b²)/(3(a + b)),
    to a soil sheared far past K, where the lateral falls to (a + b)/4 behind the entry's share and to
    the boundary layer about K/|s| deep in that share (26 mm at a lateral slip of 1), while the
    longitudinal one, sheared past K along the force, shrinks toward the share's near end (a/2) —
    K (here 25 mm) sets where between."""
    low, high, front, rear = share_bounds(share, [1.8, 0.6, -0.6, -1.8], 4.5)
    peripheral, modulus = 5.0, 0.025
    sliding, lateral = slip[0] * peripheral, slip[1] * peripheral
    nodes, weights = terramechanics.gauss_legendre(RELAXATION_POINTS)
    sigma, longitudinal = (float(value) for value in terramechanics.shear_relaxation_lengths(
        sliding, lateral, 0.0, peripheral, low, high, front, rear, modulus, nodes, weights, EPS))
    a, b = front - high, front - low
    if slip == (0.0, 0.0):
        assert sigma == longitudinal == pytest.approx((a * a + a * b + b * b) / (3 * (a + b)), rel=1e-12)
    elif share and abs(slip[0]) > 0:  # |j| ≥ 0.05 a > 2 K behind the entry's share
        assert sigma == pytest.approx((a + b) / 4, rel=1e-6)
    for value, direction in ((sigma, "lateral"), (longitudinal, "longitudinal")):
        assert a / 2 <= value <= (a * a + a * b + b * b) / (3 * (a + b)) * (1 + 1e-12) or direction == "lateral"
        near = a * math.hypot(*slip) / modulus  # |j|/K at the share's near end
        if direction == "longitudinal" and slip[1] == 0.0 and near > 30:
            continue  # sheared past 30 K along the force: a stiffness below e^-30, which differences cannot resolve
        reference = _renewal_length(sliding, lateral, peripheral, low, high, front, modulus, direction=direction)
        assert value == pytest.approx(reference, rel=1e-3 if (share, slip) == (0, (-3.0, 0.0)) else 1e-4)
    if slip == (-0.01, 1.0) and not share:
        assert 0.5 * modulus < sigma < 2 * modulus


def test_on_soft_ground_the_jacobian_carries_the_soil_weighted_lengths():
    """The 8RWTV on sandy loam in a 60 m turn: the lag's diagonal is −|V_p|_ε/σ with σ the soil-weighted
    length at the trim's kinematics (1e-10), nothing between contacts, the trim that of the model
    without the lag."""
    vehicle = with_terrain(load_vehicle("8rwtv").without_powertrain(), "sandy_loam")
    trim = Trimmer(vehicle).solve(radius=60.0, speed=5.0).check()
    plain = Trimmer(vehicle.with_parts(lag=False)).solve(radius=60.0, speed=5.0).check()
    assert trim.steering_input == pytest.approx(plain.steering_input, rel=1e-12)
    entries, between = _lag_rows(vehicle, trim)
    assert between == 0.0
    u, v, r = (trim.state[k] for k in ("u", "v", "r"))
    half = 0.5 * vehicle.hull.track_width
    nodes, weights = terramechanics.gauss_legendre(RELAXATION_POINTS)
    positions, modulus = vehicle.axles.positions, vehicle.ground.shear_deformation_modulus
    for state, name, speed_w, value in entries:
        axle, y = int(name[:-1]) - 1, half if name.endswith("L") else -half
        low, high, front, rear = share_bounds(axle, positions, vehicle.axles.contact_length)
        peripheral = trim.outputs[f"Vp_{name}"]
        sigma = terramechanics.shear_relaxation_lengths(u - r * y - peripheral, v, r, peripheral, low, high, front,
                                                        rear, modulus, nodes, weights, EPS)
        length = saturated(float(sigma[0 if state.startswith("lateral") else 1]), vehicle, trim, name)
        assert value == pytest.approx(-speed_w / length, rel=1e-10)


def _longitudinal(vehicle, length):
    """``vehicle`` with its longitudinal relaxation length set (None: kinematic longitudinal slips)."""
    data = vehicle.to_dict()
    data["axles"].pop("longitudinal_relaxation_length", None)
    if length is not None:
        data["axles"]["longitudinal_relaxation_length"] = length
    return vehicle_from_dict(data, f"{vehicle.name} longitudinal {length}")


@pytest.mark.parametrize("name, length", [("8rwtv", "contact"), ("sswv", 0.4)])
def test_the_longitudinal_lag_takes_away_the_skid_steerer_s_instant_yaw_moment(name, length):
    """A skid steerer turns by its longitudinal forces: with their slips kinematic a step in the side
    speeds changes the yaw acceleration at once (∂ṙ/∂u ≠ 0: the yaw rate's phase tends to −90° at
    high frequency); with them relaxed it cannot (∂ṙ/∂u = 0 exactly, the phase tends to −180°). The
    longitudinal rows are −|V_p|_ε/σ (the tyres' 0.4 m; the tracks' shares as the lateral), the trims
    the same."""
    base = load_vehicle(name).without_powertrain()
    vehicle, plain = _longitudinal(base, length), _longitudinal(base, None)
    trims = [Trimmer(v).solve(radius=80.0, speed=6.0).check() for v in (vehicle, plain)]
    assert trims[0].steering_input == pytest.approx(trims[1].steering_input, rel=1e-12)
    phases = []
    for v, trim in zip((vehicle, plain), trims):
        lin = linearise(VehicleModel(v), trim.x, trim.u)
        r = lin.state_names.index("r")
        omega = 2 * math.pi * 300.0
        response = np.linalg.solve(1j * omega * np.eye(len(lin.A)) - lin.A, lin.B)[r]
        phases.append(np.degrees(np.angle(response @ np.array([-1.0, 1.0]))))  # a side-speed difference
        steady = [n for n in lin.state_names if n.startswith("longitudinal_slip_")]
        if v is vehicle:
            assert np.all(lin.B[r] == 0.0) and len(steady) == 2 * v.axle_count
        else:
            assert np.abs(lin.B[r]).max() > 0.0 and not steady
    assert abs(phases[0]) == pytest.approx(180.0, abs=10.0) and abs(phases[1]) == pytest.approx(90.0, abs=10.0)
    entries, between = _lag_rows(vehicle, trims[0])
    sigma = [length] * vehicle.axle_count if length != "contact" else _shares(vehicle)
    for state, contact, speed_w, value in entries:
        if state.startswith("longitudinal"):
            expected = saturated(sigma[int(contact[:-1]) - 1], vehicle, trims[0], contact)
            assert value == pytest.approx(-speed_w / expected, rel=1e-12)
    assert between == 0.0


def test_the_longitudinal_key_loads_round_trips_and_names_a_bad_value():
    data = load_vehicle("6rwtv").to_dict()
    assert data["axles"]["longitudinal_relaxation_length"] == "contact"
    assert vehicle_from_dict(data) == load_vehicle("6rwtv")
    tyres = load_vehicle("sswv").to_dict()
    assert "longitudinal_relaxation_length" not in tyres["axles"]  # no source for the 16.00 R20's: kinematic
    for value, needle in (("contact", "carcass"), (-1.0, "millimetres"), ([0.3, 0.3], "has 2 values for 3 axles")):
        with pytest.raises(VehicleError, match=needle) as info:
            vehicle_from_dict(dict(tyres, axles={**tyres["axles"], "longitudinal_relaxation_length": value}), "bad.toml")
        assert info.value.key.startswith("axles.longitudinal_relaxation_length")
    lagless = load_vehicle("6rwtv").with_parts(lag=False)
    assert lagless.axles.longitudinal_relaxation_length is None and not lagless.axles.lags


def test_the_stored_deflection_is_bounded_where_the_contact_slides():
    """relaxation.saturated_length: σ at zero slip; the deflection σ_eff s' rises with s' but never past
    σ s_sat (the flexible pad's E = 10.7: s_sat = 0.093); a law without a limit keeps σ."""
    from handling.model.relaxation import saturated_length

    sigma, shape = 0.8, 10.7
    slips = np.linspace(0.0, 50.0, 2001)
    lengths = np.array([float(saturated_length(sigma, (0.3 * s, s), (shape, shape))) for s in slips])
    deflection = lengths * np.hypot(0.3 * slips, slips)
    assert lengths[0] == pytest.approx(sigma, rel=1e-12) and np.all(np.diff(deflection) > 0)
    assert deflection.max() < sigma / shape and deflection[-1] > 0.99 * sigma / shape
    assert float(saturated_length(sigma, (0.5, 3.0), (0.0, 0.0))) == pytest.approx(sigma, rel=1e-12)


def test_below_walking_speed_the_force_law_sees_the_kinematic_slip():
    """relaxation.seen_slip: the kinematic slip at standstill, the relaxed one from V_low = 1 m/s on,
    the weight and its derivative continuous there (just below V_low the weight is π² h²/4, a
    tangency)."""
    from handling.model.relaxation import LOW_SPEED, seen_slip

    def weight(speed):
        return float(seen_slip(0.0, 1.0, speed))

    assert weight(0.0) == 1.0 and weight(LOW_SPEED) == 0.0 and weight(5.0) == 0.0
    assert weight(0.5 * LOW_SPEED) == pytest.approx(0.5, abs=1e-15)
    h = 1e-4
    assert weight(LOW_SPEED - h * LOW_SPEED) == pytest.approx(math.pi ** 2 * h * h / 4, rel=1e-6)
    speeds = np.linspace(0, 1.5, 301)
    assert np.all(np.diff([weight(v) for v in speeds]) <= 0)
