"""The powertrain of a vehicle file: engine power, transmission, top peripheral speed and, for
skid steerers, the steering drive (the ``[powertrain]`` table).

The model of it (what a steady state asks of the engine and of the steering drive, and the
limits it sets) is :mod:`handling.model.powertrain`; docs/design.md §14 gives the equations.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import VehicleError
from .checks import positive, within

#: How a skid steerer's transmission makes the sides' speeds differ: ``regenerative`` (a double
#: differential or a hydrostatic steering drive: power passes from the slower side to the faster
#: one through the steering path, with its efficiency) or ``braked`` (clutch and brake: the slower
#: side is braked, and its power is dissipated in the brake).
STEERING_DRIVES = ("regenerative", "braked")


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class Powertrain:
    """Engine, transmission and steering drive (Wong, *Theory of Ground Vehicles*, 4th ed. 2008,
    ch. 3 on the power plant and transmission, ch. 7 on the steering of tracked vehicles).

    Attributes
    ----------
    max_power : float
        The engine's maximum net power P_max, W.
    transmission_efficiency : float
        η_t, from the engine to the sprockets or wheels (0 < η_t ≤ 1).
    max_peripheral_speed : float
        The top peripheral speed of a sprocket or wheel, m/s: the engine's governed speed in the
        top gear over the overall ratio, times the rolling radius. The engine's maximum power is
        taken to be available at every peripheral speed up to it (the transmission keeps the
        engine at its power: Wong's ideal characteristic, a constant-power hyperbola of
        tractive effort against speed); at low speed the ground's adhesion limits the effort.
    driveline_inertia : float
        The rotating driveline (engine, transmission, sprockets or wheels) as an equivalent mass
        at the sprockets or wheels, kg: what the drive accelerates besides the vehicle (Wong's mass
        factor γ_m less one, times the vehicle's mass).
    speed_response_time : float
        τ, s: the time constant with which the drive's mean peripheral speed follows the commanded
        one while the engine's power allows (the engine and transmission's speed governor).
    steering_drive : {"regenerative", "braked"} or None
        Skid steerers only (:data:`STEERING_DRIVES`).
    steering_efficiency : float or None
        η_s of the regenerative steering path (regenerative only).
    max_steering_power : float or None
        The rating of the steering drive, W (skid steerers): the most power the steering path
        of a regenerative drive carries, or the most a braked drive's steering brake dissipates.
    steering_response_time : float or None
        τ_s, s (skid steerers): the time constant with which the sides' speed difference follows
        the commanded one (the steering unit's, faster than the main drive's).
    """

    max_power: float
    transmission_efficiency: float
    max_peripheral_speed: float
    driveline_inertia: float
    speed_response_time: float
    steering_drive: str | None = None
    steering_efficiency: float | None = None
    max_steering_power: float | None = None
    steering_response_time: float | None = None

    def __post_init__(self) -> None:
        _set(self, "max_power", positive(self.max_power, "powertrain.max_power"))
        _set(self, "transmission_efficiency",
             within(self.transmission_efficiency, "powertrain.transmission_efficiency", 1e-3, 1.0,
                    "an efficiency is a fraction of the engine's power (0.8-0.9 for the transmissions of heavy "
                    "vehicles)"))
        _set(self, "max_peripheral_speed", positive(self.max_peripheral_speed, "powertrain.max_peripheral_speed"))
        _set(self, "driveline_inertia", positive(self.driveline_inertia, "powertrain.driveline_inertia"))
        _set(self, "speed_response_time", within(self.speed_response_time, "powertrain.speed_response_time", 1e-3,
                                                 60.0, "a drive's speed follows its command within seconds"))
        if self.steering_drive is not None and self.steering_drive not in STEERING_DRIVES:
            raise VehicleError(f"must be one of {', '.join(map(repr, STEERING_DRIVES))}, got {self.steering_drive!r}",
                               "powertrain.steering_drive")
        if self.steering_drive == "regenerative":
            if self.steering_efficiency is None:
                raise VehicleError("missing: a regenerative steering drive needs the efficiency of its steering "
                                   "path (0.7-0.85 for hydrostatic steering units)", "powertrain.steering_efficiency")
            _set(self, "steering_efficiency",
                 within(self.steering_efficiency, "powertrain.steering_efficiency", 1e-3, 1.0,
                        "an efficiency is a fraction of the power through the steering path"))
        elif self.steering_efficiency is not None:
            raise VehicleError("only a regenerative steering drive has a steering efficiency (a braked one "
                               "dissipates the slower side's power); remove the key", "powertrain.steering_efficiency")
        if self.steering_drive is None and self.max_steering_power is not None:
            raise VehicleError("a steering-drive rating needs a steering_drive (skid steerers)",
                               "powertrain.max_steering_power")
        if self.steering_drive is not None:
            if self.max_steering_power is None:
                raise VehicleError("missing: give the steering drive's rating, W", "powertrain.max_steering_power")
            _set(self, "max_steering_power", positive(self.max_steering_power, "powertrain.max_steering_power"))
            if self.steering_response_time is None:
                raise VehicleError("missing: give the steering drive's time constant, s",
                                   "powertrain.steering_response_time")
            _set(self, "steering_response_time",
                 within(self.steering_response_time, "powertrain.steering_response_time", 1e-3, 60.0,
                        "a steering drive follows its command within seconds"))
        elif self.steering_response_time is not None:
            raise VehicleError("a steering time constant needs a steering_drive (skid steerers)",
                               "powertrain.steering_response_time")

    def check_steering(self, skid: bool) -> None:
        """A skid steerer's powertrain has a steering drive; an Ackermann-steered one has none."""
        if skid and self.steering_drive is None:
            raise VehicleError(f"missing: a skid steerer's powertrain steers by its sides' speeds; give "
                               f"steering_drive ({' or '.join(map(repr, STEERING_DRIVES))})",
                               "powertrain.steering_drive")
        if not skid and self.steering_drive is not None:
            raise VehicleError("an Ackermann-steered vehicle steers its wheels; its powertrain has no steering drive: "
                               "remove steering_drive, steering_efficiency and max_steering_power",
                               "powertrain.steering_drive")

    def to_dict(self) -> dict:
        """The keys of the ``[powertrain]`` table."""
        keys = ("max_power", "transmission_efficiency", "max_peripheral_speed", "driveline_inertia",
                "speed_response_time", "steering_drive", "steering_efficiency", "max_steering_power",
                "steering_response_time")
        return {key: getattr(self, key) for key in keys if getattr(self, key) is not None}
