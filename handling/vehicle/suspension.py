"""The suspension in roll of a vehicle file: the sprung mass's roll inertia and, per axle (road-wheel
station), the unsprung mass, the roll-centre height, the anti-roll stiffness, the damping and the
roll steer (the ``[suspension]`` table).

The model of it (the sprung mass rolling on the suspensions, the lateral load transfer per axle,
lift-off and rollover) is :mod:`handling.model.roll`; docs/design.md §15 gives the equations.
Without the table the vehicle keeps the rigid load transfer of the thesis (3.28).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

from ..errors import VehicleError
from .checks import PerAxle, non_negative, per_axle, positive, within


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


def _per_axle(value: Any, key: str, check: Callable[[Any, str], float]) -> PerAxle:
    """One checked value, or a tuple of them (one per axle)."""
    if isinstance(value, (list, tuple)):
        if not value:
            raise VehicleError("must be one value or one per axle, got an empty list", key)
        return tuple(check(item, key) for item in value)
    return check(value, key)


@dataclass(frozen=True)
class Suspension:
    """The suspensions in roll (Gillespie, *Fundamentals of Vehicle Dynamics*, 1992, ch. 7 on suspensions and ch. 9 on rollover; Segel's
    yaw-roll model).

    Attributes
    ----------
    roll_inertia : float
        I_xs, the sprung mass's roll moment of inertia about the longitudinal axis through its own
        centre of gravity, kg m².
    unsprung_mass : float or tuple of float
        m_u,i, the unsprung mass of each axle (both sides: wheels, hubs, brakes and the moving part
        of the links; on a tracked vehicle the road wheels, road arms and the track's share), kg.
        Its centre of gravity is at the wheel centres, the rolling radius above the ground. The
        sprung mass is the vehicle's mass less their sum.
    roll_centre_height : float or tuple of float
        h_rc,i, the height of each axle's roll centre above the ground, m (0 for trailing arms and
        the road arms of a tracked vehicle, whose wheels move in vertical planes; 0.1-0.4 m for
        double wishbones): the lateral force of the axle's share of the sprung mass reaches the
        wheels there, without rolling the body. Below the sprung mass's centre of gravity.
    anti_roll_stiffness : float or tuple of float
        K_arb,i, each axle's anti-roll bar, N m/rad of body roll (0 without one). The springs add
        their own ½ k_i t² (the axles' ``suspension_stiffness`` at the track width).
    damping : float or tuple of float
        c_i, the vertical damping at each wheel, N s/m (0 where a station has no damper): the
        roll damping of the axle is ½ c_i t².
    roll_steer : float or tuple of float
        ε_i, the steer angle each axle's wheels gain per unit body roll, rad/rad (+: toward the left
        when the body rolls to the right, i.e. into a left turn: oversteering on a front axle).
        Wheeled vehicles only; 0 for none.
    roll_camber : float or tuple of float
        The inclination of each axle's wheels to the ground per unit body roll, rad/rad (+: leaning
        with the body, outward in a turn; 1 for a wheel fixed to the body, 0 for a beam axle whose
        wheels stay upright, about 0.5-0.8 for double wishbones). Tyres only; 0 for none.
    camber_stiffness : float or tuple of float
        C_γ, each axle's tyres' camber thrust per unit load and per radian of inclination, 1/rad
        (F_y = −C_γ F_z γ for a wheel leaning to the right; 0.3-1 /rad for heavy tyres, about a
        tenth to a twentieth of their cornering stiffness per unit load). Tyres only; 0 for none.
    """

    roll_inertia: float
    unsprung_mass: PerAxle
    roll_centre_height: PerAxle
    anti_roll_stiffness: PerAxle
    damping: PerAxle
    roll_steer: PerAxle = 0.0
    roll_camber: PerAxle = 0.0
    camber_stiffness: PerAxle = 0.0

    #: the per-axle keys, in the order of the file
    PER_AXLE = ("unsprung_mass", "roll_centre_height", "anti_roll_stiffness", "damping", "roll_steer", "roll_camber",
                "camber_stiffness")
    #: the keys a file may leave out (0: none)
    OPTIONAL = ("roll_steer", "roll_camber", "camber_stiffness")

    def __post_init__(self) -> None:
        _set(self, "roll_inertia", positive(self.roll_inertia, "suspension.roll_inertia"))
        _set(self, "unsprung_mass", _per_axle(self.unsprung_mass, "suspension.unsprung_mass", non_negative))
        _set(self, "roll_centre_height",
             _per_axle(self.roll_centre_height, "suspension.roll_centre_height",
                       lambda value, key: within(value, key, 0.0, None, "a roll centre is at or above the ground "
                                                 "in this model (the roll moment shared by the springs is then "
                                                 "the rest)", "m")))
        _set(self, "anti_roll_stiffness",
             _per_axle(self.anti_roll_stiffness, "suspension.anti_roll_stiffness", non_negative))
        _set(self, "damping", _per_axle(self.damping, "suspension.damping", non_negative))
        _set(self, "roll_steer",
             _per_axle(self.roll_steer, "suspension.roll_steer",
                       lambda value, key: within(value, key, -1.0, 1.0, "a wheel steers by a fraction of the body's "
                                                 "roll (0.05-0.25 rad/rad on trucks)", "rad/rad")))
        _set(self, "roll_camber",
             _per_axle(self.roll_camber, "suspension.roll_camber",
                       lambda value, key: within(value, key, -1.5, 1.5, "a wheel leans with the body by up to about "
                                                 "its roll (1: fixed to the body; swing axles a little more)",
                                                 "rad/rad")))
        _set(self, "camber_stiffness",
             _per_axle(self.camber_stiffness, "suspension.camber_stiffness",
                       lambda value, key: within(value, key, 0.0, 5.0, "a tyre's camber thrust per unit load is "
                                                 "well under its cornering stiffness (0.3-1 /rad for heavy tyres)",
                                                 "1/rad")))

    def for_axles(self, count: int) -> "Suspension":
        """The suspension with every per-axle key one value per axle (``count`` axles), checked."""
        values = {}
        for key in self.PER_AXLE:
            value = getattr(self, key)
            if isinstance(value, tuple) and len(value) != count:
                raise VehicleError(f"has {len(value)} values for {count} axles", f"suspension.{key}")
            values[key] = per_axle(value, count)
        return Suspension(roll_inertia=self.roll_inertia, **values)

    def _expanded(self, key: str) -> tuple[float, ...]:
        """The per-axle key ``key``, one value per axle (the suspension expanded, :meth:`for_axles`)."""
        value = getattr(self, key)
        if not isinstance(value, tuple):
            raise TypeError(f"suspension.{key} is not expanded per axle (Suspension.for_axles)")
        return value

    def check_vehicle(self, mass: float, cg_height: float, wheel_centre: float, steers_wheels: bool,
                      tyres: bool) -> None:
        """The suspension (expanded per axle, :meth:`for_axles`) fits the vehicle: the unsprung
        masses well under the vehicle's mass, the sprung mass's centre of gravity above every roll
        centre, roll steer only where the wheels steer, roll camber and camber thrust only on tyres."""
        unsprung = sum(self._expanded("unsprung_mass"))
        if unsprung >= 0.5 * mass:
            raise VehicleError(f"sum to {unsprung:g} kg of the vehicle's {mass:g} kg: the unsprung masses are the "
                               "wheels and links, well under half of the mass (10-15 % on heavy vehicles)",
                               "suspension.unsprung_mass")
        sprung_height = (mass * cg_height - unsprung * wheel_centre) / (mass - unsprung)
        roll_centre_height = self._expanded("roll_centre_height")
        if max(roll_centre_height) >= sprung_height:
            raise VehicleError(f"puts the sprung mass's centre of gravity (the unsprung masses at the wheel centres, "
                               f"{wheel_centre:g} m up) at {sprung_height:.3g} m, not above the highest roll centre "
                               f"({max(roll_centre_height):g} m, suspension.roll_centre_height): the body would "
                               "roll into the turn; raise the CG or lower the roll centres", "hull.cg_height")
        roll_camber = self._expanded("roll_camber")
        if not tyres and any(value != 0.0 for value in roll_camber + self._expanded("camber_stiffness")):
            key = "roll_camber" if any(roll_camber) else "camber_stiffness"
            raise VehicleError("is a key of wheeled vehicles (tyres lean with the body and give camber thrust; a "
                               "track's road wheels do not): remove it", f"suspension.{key}")
        if not steers_wheels and any(value != 0.0 for value in self._expanded("roll_steer")):
            raise VehicleError("is a key of wheeled vehicles whose wheels steer (Ackermann steering): a skid "
                               "steerer's wheels and road wheels do not turn with the body's roll; remove it",
                               "suspension.roll_steer")

    def to_dict(self) -> dict[str, Any]:
        """The keys of the ``[suspension]`` table (per-axle values as lists)."""
        data: dict[str, Any] = {"roll_inertia": self.roll_inertia}
        for key in self.PER_AXLE:
            value = getattr(self, key)
            data[key] = list(value) if isinstance(value, tuple) else value
        return data
