"""The exceptions raised by :mod:`handling`.

All of them derive from :class:`HandlingError`, so a caller (the CLI among them) can catch every
error that the package raises on purpose with one ``except`` clause, and tell bad input
(``ValueError`` subclasses) from a computation that did not succeed (``RuntimeError`` subclasses).
"""

from __future__ import annotations

__all__ = ["HandlingError", "PathError", "SimulationError", "SpecificationError", "TerrainError", "TrimError",
           "VehicleError"]


class HandlingError(Exception):
    """Base class of every error raised on purpose by :mod:`handling`."""


class VehicleError(HandlingError, ValueError):
    """A vehicle description is malformed or non-physical.

    Parameters
    ----------
    reason : str
        What is wrong and what to do about it.
    key : str, optional
        The offending key, dotted as in the file (``"hull.mass"``).
    source : str, optional
        The file (or shipped vehicle name) the description came from.
    """

    #: what the source is called in the message
    described = "vehicle"

    def __init__(self, reason: str, key: str | None = None, source: str | None = None) -> None:
        self.reason = reason
        self.key = key
        self.source = source
        super().__init__(self._format())

    def _format(self) -> str:
        where = f"{self.described} file {self.source!r}: " if self.source else f"{self.described}: "
        what = f"key '{self.key}': " if self.key else ""
        return f"{where}{what}{self.reason}"

    def with_source(self, source: str) -> "VehicleError":
        """Return the same error, naming the file it came from."""
        return type(self)(self.reason, self.key, source)


class TerrainError(VehicleError):
    """A terrain description is malformed or non-physical (a :class:`VehicleError`: the terrain is
    the vehicle's ground)."""

    described = "terrain"


class SpecificationError(HandlingError, ValueError):
    """An operating point or a maneuver is specified inconsistently (over/under-determined,
    unknown quantity, value out of range)."""


class PathError(HandlingError, ValueError):
    """A file or folder named by the user cannot be read or written (the message names the path
    and the operating system's reason)."""


class TrimError(HandlingError, RuntimeError):
    """A steady state could not be found (no steady state exists, or the solver failed)."""


class SimulationError(HandlingError, RuntimeError):
    """A time simulation left the model's valid range or its integrator failed."""
