"""Layer 1, parameters: the vehicle description and its files.

:mod:`~handling.vehicle.parameters` (frozen dataclasses, one per subsystem),
:mod:`~handling.vehicle.files` (the one loader, the shipped vehicles),
:mod:`~handling.vehicle.steering` (the steering kinds), :mod:`~handling.vehicle.powertrain`
(engine, transmission, steering drive), :mod:`~handling.vehicle.laws` (which
parameters each force law takes) and :mod:`~handling.vehicle.checks` (validators).
"""

from .checks import PerAxle, per_axle
from .files import load_vehicle, shipped_vehicles, vehicle_from_dict, vehicle_toml, with_terrain
from .laws import FORCE_LAWS, LAW_PARAMETERS, LAW_SCHEMAS, LawSchema
from .parameters import CONTACT_KINDS, CONTACT_RELAXATION, DRIVELINES, Axles, Environment, Ground, Hull, Vehicle
from .powertrain import STEERING_DRIVES, Powertrain
from .steering import ACKERMANN, SIGMA_LIMIT, SKID, STEERING_KINDS, SteeringKind, steering_kind
from .terrain import TERRAIN_PARAMETERS, TERRAIN_UNITS, Terrain, load_terrain, shipped_terrains

__all__ = ["ACKERMANN", "CONTACT_KINDS", "CONTACT_RELAXATION", "DRIVELINES", "FORCE_LAWS", "LAW_PARAMETERS", "LAW_SCHEMAS", "SIGMA_LIMIT", "SKID",
           "STEERING_KINDS", "TERRAIN_PARAMETERS", "TERRAIN_UNITS", "Axles", "Environment", "Ground", "Hull", "LawSchema", "PerAxle", "Powertrain", "STEERING_DRIVES", "SteeringKind",
           "Terrain", "Vehicle", "load_vehicle", "per_axle", "shipped_vehicles", "steering_kind", "vehicle_from_dict",
           "with_terrain", "load_terrain", "shipped_terrains", "vehicle_toml"]
