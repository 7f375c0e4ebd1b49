"""Which parameters each ground-force law takes in a vehicle file's ``[ground]`` table.

This is the file schema only; the laws themselves (their equations, small-slip stiffnesses and
force bounds) are in :mod:`handling.model.force_laws`, which checks at import that it implements
exactly the laws and parameters listed here.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class LawSchema:
    """The vehicle-file parameters of one force law.

    Attributes
    ----------
    scalar : tuple of str
        Parameters with one value for the vehicle.
    per_axle : tuple of str
        Parameters with one value, or one per axle.
    signed : tuple of str
        Those that may be zero or negative (all others must be > 0).
    non_negative : tuple of str
        Those that may be zero.
    geometry : bool
        The law needs the contact geometry of ``[axles]`` (:data:`CONTACT_GEOMETRY`).
    contacts : tuple of str
        The contact kinds (``track``, ``tyre``) the law applies to.
    """

    scalar: tuple[str, ...]
    per_axle: tuple[str, ...]
    signed: tuple[str, ...] = ()
    non_negative: tuple[str, ...] = ()
    geometry: bool = False
    contacts: tuple[str, ...] = ("track", "tyre")

    @property
    def names(self) -> tuple[str, ...]:
        return self.scalar + self.per_axle


#: Bekker, Mohr-Coulomb and Janosi-Hanamoto parameters of a soft terrain (handling.vehicle.terrain)
_TERRAIN = ("sinkage_exponent", "cohesive_modulus", "frictional_modulus", "cohesion", "friction_angle",
            "shear_deformation_modulus")

_MF = tuple(f"{name}_{axis}" for axis in ("x", "y")
            for name in ("stiffness_factor", "shape_factor", "peak_factor", "curvature_factor"))

#: Force law name -> its parameters (README "Force laws"; equations in handling.model.force_laws).
LAW_SCHEMAS: dict[str, LawSchema] = {
    "flexible_pad": LawSchema(("friction",), ("peak", "shape")),
    "linear": LawSchema((), ("longitudinal_stiffness", "lateral_stiffness")),
    "coulomb": LawSchema(("friction", "smoothing_slip"), ()),
    "tanh": LawSchema(("friction", "slip_threshold", "slip_angle_threshold"), ("peak",)),
    "kitano": LawSchema((), ("coefficient", "exponent")),
    "magic_formula": LawSchema(("friction",), _MF, signed=("curvature_factor_x", "curvature_factor_y")),
    "bekker_janosi": LawSchema(_TERRAIN, (), non_negative=("cohesive_modulus", "frictional_modulus", "cohesion",
                                                            "friction_angle"), geometry=True),
    "merritt_steeds": LawSchema(("friction", "smoothing_slip"), (), geometry=True, contacts=("track",)),
}

#: The ``[axles]`` keys of the contact geometry, by contact kind: the width b of a track or tyre,
#: and the length of a track's ground contact or the diameter of a wheel (m).
CONTACT_GEOMETRY = {"track": ("contact_width", "contact_length"), "tyre": ("contact_width", "wheel_diameter")}

#: The names of the force laws a vehicle file's ``[ground] law`` may name.
FORCE_LAWS = tuple(LAW_SCHEMAS)

#: every law parameter a [ground] table may hold (each law takes its own subset)
LAW_PARAMETERS = tuple(dict.fromkeys(name for schema in LAW_SCHEMAS.values() for name in schema.names))
