"""handling: steady-state and transient handling analysis of heavy wheeled and tracked vehicles.

The package is layered; each layer imports only the ones before it (checked by a test):

``vehicle`` → ``model`` → ``trim`` → ``simulate`` → ``stability`` → ``limits`` → ``design`` → ``report`` → ``sweep`` → ``cli``

with the foundation modules beneath them all: :mod:`handling.errors`, :mod:`handling.notices`,
:mod:`handling.interrupts`, :mod:`handling.numbers`, :mod:`handling.tabular`,
:mod:`handling.inputs`, :mod:`handling.units` and :mod:`handling.typing`. README.md's layout table says what each layer
holds. ``docs/design.md`` gives the conventions, the modelling decisions and the default
parameters, and §13 how the code is put together.
"""

#: The package's version (as installed: ``importlib.metadata.version("handling")``).
__version__ = "0.2.0"

from .errors import HandlingError, SimulationError, SpecificationError, TerrainError, TrimError, VehicleError  # noqa: E402
from .model import ModelOptions, VehicleModel  # noqa: E402
from .model.registry import clear as clear_caches  # noqa: E402
from .vehicle import Axles, Environment, Ground, Hull, Vehicle, load_vehicle, shipped_vehicles  # noqa: E402

__all__ = ["Axles", "Environment", "Ground", "HandlingError", "Hull", "ModelOptions", "SimulationError",
           "SpecificationError", "TerrainError", "TrimError", "Vehicle", "VehicleError", "VehicleModel", "__version__",
           "clear_caches", "load_vehicle", "shipped_vehicles"]
