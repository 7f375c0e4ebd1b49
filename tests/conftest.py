import math
import os
import pathlib
import sys

import pytest

os.environ.setdefault("MPLBACKEND", "Agg")
# the studies and the benchmark (analysis/) are imported from the checkout; the package itself from
# where it is installed (appended, so an installed handling comes first: tests/test_architecture.py)
sys.path.append(str(pathlib.Path(__file__).resolve().parent.parent))

from handling import VehicleModel, load_vehicle  # noqa: E402
from handling.model import registry  # noqa: E402

# a worker of the suite goes through about 110 vehicle structures (a user's process, a few): kept
# all, a graph is built once per worker instead of again after 32 others (64 rebuilds, 9 s of work);
# a model with its trim Functions holds about 1.5 MB
registry.MODEL_CACHE_SIZE = 256

SHIPPED = ["aswv", "sswv", "6rwtv", "8rwtv", "10rwtv"]


@pytest.fixture(scope="session")
def models():
    """One built model per shipped vehicle as the thesis models it, without its powertrain
    (building is the expensive part): the tests of the equations use these."""
    return {name: VehicleModel(load_vehicle(name).as_thesis()) for name in SHIPPED}


@pytest.fixture(scope="session")
def vehicles():
    """The shipped vehicles without their powertrains (the thesis's model; see ``models``)."""
    return {name: load_vehicle(name).as_thesis() for name in SHIPPED}


def free_rolling_stiffness(vehicle, speed):
    """Straight driving on a level road at ``speed``, derived independently of the package:
    the drive slip s0 at which the flexible pad (thesis 2.9) on every wheel, loaded with
    F_z = m g/(2n) (3.27), overcomes rolling resistance and drag,
    2n·peak·μ·F_z(1 − e^(−E s0)) = m g (f_r + k_r V) + ½ρ A C_d V², and about it the per-wheel
    lateral (secant) stiffness k_y = peak μ F_z (1 − e^(−E s0))/s0 and longitudinal (tangent)
    stiffness k_x = peak μ F_z E e^(−E s0). Returns (s0, F_z, k_y, k_x); axle-1 peak and shape."""
    n = vehicle.axle_count
    m, g = vehicle.hull.mass, vehicle.environment.gravity
    mu, peak, shape = vehicle.ground.friction, vehicle.ground.peak[0], vehicle.ground.shape[0]
    fz = m * g / (2 * n)
    resistance = m * g * (vehicle.ground.rolling_resistance + vehicle.ground.rolling_resistance_speed * speed) \
        + 0.5 * vehicle.environment.air_density * vehicle.hull.frontal_area * vehicle.hull.drag_coefficient * speed ** 2
    s0 = -math.log(1 - resistance / (peak * mu * m * g)) / shape
    k_y = peak * mu * fz * (1 - math.exp(-shape * s0)) / s0
    k_x = peak * mu * fz * shape * math.exp(-shape * s0)
    return s0, fz, k_y, k_x
