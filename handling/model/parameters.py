"""The symbolic parameter vector ``p`` of a vehicle: names and values, and the vehicle-file key
each name stands for."""

from __future__ import annotations

import re

import numpy as np

from ..vehicle import Vehicle, per_axle
from ..vehicle.files import file_keys
from ..vehicle.laws import CONTACT_GEOMETRY
from .force_laws import LAWS


def parameter_vector(vehicle: Vehicle) -> tuple[list[str], np.ndarray]:
    """Names and values of the symbolic parameter vector ``p`` of a vehicle.

    Per-axle quantities are expanded to one entry per axle (``position_1``, ``shape_3``, ...).
    """
    n = vehicle.axle_count
    entries: list[tuple[str, float | None]] = [  # None: an optional key (the vehicle requires those used here)
        ("mass", vehicle.hull.mass),
        ("yaw_inertia", vehicle.hull.yaw_inertia),
        ("cg_height", vehicle.hull.cg_height),
        ("track_width", vehicle.hull.track_width),
        ("frontal_area", vehicle.hull.frontal_area),
        ("drag_coefficient", vehicle.hull.drag_coefficient),
    ]
    entries += [(f"position_{i + 1}", x) for i, x in enumerate(vehicle.axles.positions)]
    entries += [(f"suspension_stiffness_{i + 1}", k)
                for i, k in enumerate(per_axle(vehicle.axles.suspension_stiffness, n))]
    entries += [("rolling_radius", vehicle.axles.rolling_radius)]
    if vehicle.axles.ackermann is not None:
        entries += [("ackermann", vehicle.axles.ackermann)]
    law = LAWS[vehicle.ground.law]
    entries += [(name, getattr(vehicle.ground, name)) for name in law.scalar]
    for name in law.per_axle:
        entries += [(f"{name}_{i + 1}", v) for i, v in enumerate(per_axle(getattr(vehicle.ground, name), n))]
    if law.geometry:  # the contact geometry of the soft-ground laws
        entries += [(name, getattr(vehicle.axles, name)) for name in CONTACT_GEOMETRY[vehicle.contact]]
    if vehicle.ground.law == "bekker_janosi" and vehicle.contact == "track":  # a track's sinkage limit
        entries += [("ground_clearance", vehicle.hull.ground_clearance)]
    entries += [
        ("rolling_resistance", vehicle.ground.rolling_resistance),
        ("rolling_resistance_speed", vehicle.ground.rolling_resistance_speed),
        ("grade", vehicle.environment.grade),
        ("air_density", vehicle.environment.air_density),
        ("gravity", vehicle.environment.gravity),
        ("cross_slope", vehicle.environment.cross_slope),
    ]
    return [name for name, _ in entries], np.array([value for _, value in entries], dtype=float)


def file_key(name: str) -> str:
    """The vehicle-file key that a sweep or design specification takes for the parameter ``name``:
    ``position_1`` -> ``positions[1]``, ``shape_4`` -> ``shape[4]``, ``mass`` -> ``mass``; a name that
    is not a file key (a part's derived parameter) as it is."""
    match = re.fullmatch(r"(.+)_(\d+)", name)
    if match is not None:
        stem = "positions" if match.group(1) == "position" else match.group(1)
        if stem in file_keys():
            return f"{stem}[{match.group(2)}]"
    return name
