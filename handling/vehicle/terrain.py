"""Soft-ground terrains: Bekker pressure–sinkage, Mohr–Coulomb strength and Janosi–Hanamoto shear.

A terrain is described in a small TOML file (top-level keys ``name``, ``description`` and the six
parameters of :data:`TERRAIN_PARAMETERS`, SI units); the soils of Wong's tables ship inside the
package (``handling/vehicle/terrains/``). :func:`load_terrain` accepts a shipped name, a path or a
:class:`Terrain` and returns a validated terrain. Every problem raises
:class:`~handling.errors.TerrainError` (a ``VehicleError``) naming the file, the key (``terrain.<parameter>``) and the
reason.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field
from importlib import resources
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any

from ..errors import TerrainError, VehicleError
from ..inputs import parse_toml, read_toml
from .checks import non_negative, number, shipped_names, within

#: The parameters of a terrain (Bekker's pressure–sinkage, Mohr–Coulomb strength and Janosi–Hanamoto
#: shear values).
TERRAIN_PARAMETERS = ("sinkage_exponent", "cohesive_modulus", "frictional_modulus", "cohesion",
                      "friction_angle", "shear_deformation_modulus")
#: the SI unit of each parameter (n is the sinkage exponent)
TERRAIN_UNITS = {
    "sinkage_exponent": "-",
    "cohesive_modulus": "N/m^(n+1)",
    "frictional_modulus": "N/m^(n+2)",
    "cohesion": "Pa",
    "friction_angle": "rad",
    "shear_deformation_modulus": "m",
}
_KEYS = ("name", "description") + TERRAIN_PARAMETERS
#: the order in which the shipped terrains are listed (that of Wong's table)
_SHIPPED_ORDER = ("dry_sand", "sandy_loam", "clayey_soil", "heavy_clay", "lean_clay", "lete_sand", "snow")


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class Terrain:
    """A validated soft-ground terrain (J. Y. Wong, *Theory of Ground Vehicles*, ch. 2).

    Under a plate (or contact patch) of smaller dimension b, sunk by z, the normal pressure is
    Bekker's

        p = (k_c / b + k_phi) z^n,

    the shear strength of the soil is Mohr–Coulomb's

        tau_max = c + p tan(phi),

    and the shear stress developed at a shear displacement j is Janosi–Hanamoto's

        tau = tau_max (1 − exp(−j / K)).

    Variants are made with :func:`dataclasses.replace`, which validates again.

    Attributes
    ----------
    name : str
        Identifier (``"dry_sand"``).
    sinkage_exponent : float
        Bekker's exponent n, 0.1 <= n < 3 (:data:`SINKAGE_EXPONENT_RANGE`: measured soils span
        0.13 to 1.6; the rigid-wheel sinkage formula has 3 − n in it).
    cohesive_modulus : float
        Bekker's cohesive modulus k_c, N/m^(n+1) (0 allowed).
    frictional_modulus : float
        Bekker's frictional modulus k_phi, N/m^(n+2) (0 allowed, but not together with k_c).
    cohesion : float
        Mohr–Coulomb cohesion c, Pa (0 allowed: a dry sand).
    friction_angle : float
        Mohr–Coulomb angle of internal friction phi, rad, 0 <= phi < pi/2.
    shear_deformation_modulus : float
        Janosi–Hanamoto shear deformation modulus K, m (> 0).
    description : str
        Free text: what the soil is and where its values come from; not a parameter.
    source : str
        Where the terrain came from (file path or ``"shipped:<name>"``); not a parameter.

    Raises
    ------
    TerrainError
        For a value that is mistyped or non-physical, naming the key (``terrain.cohesion``).
    """

    name: str
    sinkage_exponent: float
    cohesive_modulus: float
    frictional_modulus: float
    cohesion: float
    friction_angle: float
    shear_deformation_modulus: float
    description: str = field(default="", compare=False)
    source: str = field(default="<memory>", compare=False)

    def __post_init__(self) -> None:
        try:
            self._validate()
        except TerrainError:
            raise
        except VehicleError as error:  # from the shared number checks
            raise TerrainError(error.reason, error.key, None if self.source == "<memory>" else self.source) from None

    def _validate(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise TerrainError(f"must be a non-empty string, got {self.name!r}", "terrain.name")
        if not isinstance(self.description, str):
            raise TerrainError(f"must be a string of free text, got {type(self.description).__name__} "
                               f"{self.description!r}", "terrain.description")
        check_soil(self, "terrain", TerrainError)

    def to_dict(self) -> dict[str, Any]:
        """The parameters, keyed exactly as in a terrain file (SI units)."""
        return {key: getattr(self, key) for key in _KEYS}


#: Accepted range of Bekker's sinkage exponent n. The soils of Wong's table span 0.13 (heavy clay)
#: to 1.6 (snow). Below 0.1 the pressure hardly depends on the sinkage, and the sinkage
#: z = (p / k)^(1/n) changes by more than a factor 2.6 for a 10 % change of load (for n = 1e-9 it
#: is 0 or hundreds of metres): no plate test measures such a soil. Above, 3 - n must stay > 0
#: (Bekker's rigid-wheel sinkage has 3 - n in it).
SINKAGE_EXPONENT_RANGE = (0.1, 3.0)

#: Smallest Janosi-Hanamoto shear deformation modulus K, m: measured soils lie between about a
#: millimetre and a few centimetres; below a micrometre the small-slip stiffness l / (2 K) of the
#: contact overflows any solver's scale.
MIN_SHEAR_DEFORMATION_MODULUS = 1e-6


def check_soil(soil: Any, prefix: str, error: type[VehicleError]) -> None:
    """Check and store (as floats) the six soil parameters of ``soil`` (a :class:`Terrain`, or a
    ``bekker_janosi`` :class:`~handling.vehicle.Ground`), keys ``<prefix>.<parameter>``.

    Raises ``error`` naming the key and the accepted range: n in :data:`SINKAGE_EXPONENT_RANGE`,
    k_c, k_phi >= 0 and not both 0, c >= 0, 0 <= phi < pi/2, K >= :data:`MIN_SHEAR_DEFORMATION_MODULUS`.
    (phi = 0 is a purely cohesive soil, an undrained clay; it has a small-slip stiffness from its
    cohesion.)
    """
    low, high = SINKAGE_EXPONENT_RANGE
    n = number(soil.sinkage_exponent, f"{prefix}.sinkage_exponent")
    if not low <= n < high:
        raise error(f"must be in [{low:g}, {high:g}), got {n:g}: measured soils span 0.13 (heavy clay) to 1.6 "
                    "(snow); below 0.1 the sinkage z = (p/k)^(1/n) is not measurable (a 10 % change of load "
                    "changes it by a factor 2.6 or more), and Bekker's rigid-wheel sinkage "
                    "z0 = [3 W / ((3 - n)(k_c + b k_phi) sqrt(D))]^(2/(2n+1)) has (3 - n) in it",
                    f"{prefix}.sinkage_exponent")
    _set(soil, "sinkage_exponent", n)
    _set(soil, "cohesive_modulus", non_negative(soil.cohesive_modulus, f"{prefix}.cohesive_modulus"))
    _set(soil, "frictional_modulus", non_negative(soil.frictional_modulus, f"{prefix}.frictional_modulus"))
    if soil.cohesive_modulus == 0.0 and soil.frictional_modulus == 0.0:
        raise error("cohesive_modulus and frictional_modulus are both zero: the soil would carry "
                    "no pressure at any sinkage; give at least one > 0", f"{prefix}.cohesive_modulus")
    _set(soil, "cohesion", non_negative(soil.cohesion, f"{prefix}.cohesion"))
    phi = number(soil.friction_angle, f"{prefix}.friction_angle")
    if not 0.0 <= phi < math.pi / 2:
        hint = " (did you give degrees?)" if phi > math.pi / 2 else ""
        raise error(f"must be an angle in radians in [0, pi/2), got {phi:g}{hint}", f"{prefix}.friction_angle")
    _set(soil, "friction_angle", phi)
    _set(soil, "shear_deformation_modulus",
         within(soil.shear_deformation_modulus, f"{prefix}.shear_deformation_modulus",
                MIN_SHEAR_DEFORMATION_MODULUS, None, "measured soils lie between about 1 mm and a few cm; "
                "below a micrometre the contact's small-slip stiffness l/(2K) overflows", "m"))


def _shipped_folder() -> Traversable:
    return resources.files("handling.vehicle") / "terrains"


def shipped_terrains() -> list[str]:
    """Names of the terrains that ship with the package (``dry_sand``, ``sandy_loam``, ...)."""
    return list(shipped_names("terrains", _SHIPPED_ORDER))


def load_terrain(terrain: str | Path | Terrain, base: Path | None = None) -> Terrain:
    """Load a terrain: a shipped name (``"dry_sand"``, case-insensitive) or a path to a TOML file.

    Parameters
    ----------
    terrain : str, Path or Terrain
        A :class:`Terrain` passes through unchanged.
    base : Path, optional
        The folder a relative path is resolved against (the current directory if None).

    Raises
    ------
    TerrainError
        If the name is neither shipped nor an existing file, the file cannot be read, the TOML is
        malformed, or a key is unknown, missing, mistyped or non-physical.
    """
    if isinstance(terrain, Terrain):
        return terrain
    if not isinstance(terrain, (str, Path)):
        raise TerrainError(f"a terrain is a shipped name, a TOML path or a Terrain, got {type(terrain).__name__}")
    text_name = str(terrain)
    shipped = shipped_terrains()
    if text_name.lower() in shipped and not Path(text_name).suffix:
        return _shipped(text_name.lower())
    path = Path(text_name)
    if base is not None and not path.is_absolute():
        path = Path(base) / path
    source = str(path)
    try:
        exists = path.is_file()
    except (OSError, ValueError) as error:  # a name the file system cannot hold (NUL, too long)
        raise TerrainError(f"is not a usable path: {error}", source=source) from None
    if not exists:
        what = "a folder, not a file" if path.is_dir() else "not an existing TOML file"
        raise TerrainError(f"no such terrain: not one of the shipped terrains ({', '.join(shipped)}) and {what}",
                           source=source)
    return _parse(read_toml(path, TerrainError, "terrain file"), source)


@functools.lru_cache(maxsize=None)
def _shipped(name: str) -> Terrain:
    """A shipped terrain, parsed once per process (terrains are frozen, so one object serves all)."""
    source = f"shipped:{name}"
    text = (_shipped_folder() / f"{name}.toml").read_text(encoding="utf-8")
    return _parse(parse_toml(text, TerrainError, "terrain file", source), source)


def _parse(data: dict[str, Any], source: str) -> Terrain:
    """A terrain from the parsed contents of its file (:func:`handling.inputs.read_toml`)."""
    try:
        for key in data:
            if key not in _KEYS:
                raise TerrainError(f"unknown key; allowed: {', '.join(_KEYS)}", f"terrain.{key}")
        for key in ("name",) + TERRAIN_PARAMETERS:
            if key not in data:
                unit = f" (in {TERRAIN_UNITS[key]})" if key in TERRAIN_UNITS else ""
                raise TerrainError(f"missing{unit}", f"terrain.{key}")
        return Terrain(**data, source=source)
    except TerrainError as error:
        raise error.with_source(source) from None
