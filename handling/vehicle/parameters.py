"""The vehicle description: frozen parameter dataclasses, one per subsystem.

:class:`Hull`, :class:`Axles`, :class:`Ground` and :class:`Environment` validate themselves in
``__post_init__`` and :class:`Vehicle` checks that they fit together; every check raises
:class:`~handling.errors.VehicleError` naming the key and the reason. Variants are made with
:func:`dataclasses.replace`, which validates again. Files are read by :mod:`handling.vehicle.files`.

All quantities are SI (kg, m, N, rad, s); docs/design.md §2 gives the defaults and their sources.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any

from ..errors import VehicleError
from .checks import (PerAxle, bounded, law_positive, non_negative, number, per_axle, per_axle_value, positive,
                     within)
from .laws import CONTACT_GEOMETRY, FORCE_LAWS, LAW_PARAMETERS, LAW_SCHEMAS
from .powertrain import Powertrain
from .steering import STEERING_KINDS, SteeringKind
from .suspension import Suspension
from .terrain import check_soil, shipped_terrains

#: The contact kinds a vehicle file's top-level ``contact`` key names: tracks or tyres.
CONTACT_KINDS = ("track", "tyre")
#: drivelines of an Ackermann-steered (wheeled) vehicle; see :class:`Vehicle`
DRIVELINES = ("locked", "open")
#: Smallest distance between neighbouring axles, m: no wheel (or road wheel) is narrower, so
#: closer axles are one; below it the pitch equations of the loads lose their lever arms.
MIN_AXLE_GAP = 0.01
#: Most axles (road-wheel stations) of one vehicle. The largest wheeled vehicles have about a dozen
#: axles and tracked ones about ten road wheels a side; 100 leaves room for long modular
#: transporters. The model's graph and its Jacobians grow with the axle count: one trim takes
#: about 1.4 s at 100 axles and 22 s at 1 000, and a few thousand axles trim for minutes with no
#: sign of progress, so a count beyond this is refused as a mistake rather than run.
MAX_AXLES = 100
#: ``axles.relaxation_length = "contact"``: a track's relaxation lengths from its contact geometry
CONTACT_RELAXATION = "contact"


def _set(obj: object, name: str, value: object) -> None:
    object.__setattr__(obj, name, value)


@dataclass(frozen=True)
class Hull:
    """The rigid sprung body (thesis §3.2).

    Attributes
    ----------
    mass : float
        Total mass m, kg.
    yaw_inertia : float
        Yaw moment of inertia I_z about the CG, kg m².
    cg_height : float
        Height h_cg of the CG above the ground, m.
    track_width : float
        Lateral distance t between left and right contact centres, m.
    frontal_area : float
        Frontal area A for the aerodynamic drag, m².
    drag_coefficient : float
        Aerodynamic drag coefficient C_d (0 allowed).
    overall_length, overall_width : float, optional
        The footprint of the hull, m, centred on the CG: only closed-loop courses use it (whether
        the vehicle touches a cone); at least the track width wide.
    ground_clearance : float, optional
        Height of the hull's belly above the ground the tracks stand on, m (tracked vehicles; needed
        on soft ground, where a track that sinks deeper than this puts the belly on the soil: the
        trim is refused, ``too_deep``, docs/design.md §10).
    """

    mass: float
    yaw_inertia: float
    cg_height: float
    track_width: float
    frontal_area: float
    drag_coefficient: float
    overall_length: float | None = None
    overall_width: float | None = None
    ground_clearance: float | None = None

    def __post_init__(self) -> None:
        _set(self, "mass", bounded(self.mass, "hull.mass"))
        _set(self, "yaw_inertia", positive(self.yaw_inertia, "hull.yaw_inertia"))
        _set(self, "cg_height", non_negative(self.cg_height, "hull.cg_height"))
        _set(self, "track_width", positive(self.track_width, "hull.track_width"))
        _set(self, "frontal_area", non_negative(self.frontal_area, "hull.frontal_area"))
        _set(self, "drag_coefficient", non_negative(self.drag_coefficient, "hull.drag_coefficient"))
        for key in ("overall_length", "overall_width", "ground_clearance"):
            if getattr(self, key) is not None:
                _set(self, key, positive(getattr(self, key), f"hull.{key}"))
        if self.overall_width is not None and self.overall_width < self.track_width:
            raise VehicleError(f"must be at least the track width {self.track_width:g} m, got {self.overall_width:g}",
                               "hull.overall_width")


def _relaxation_length(value: Any, key: str) -> PerAxle | str:
    """A relaxation-length key's value: one length or one per axle (0: none), or ``"contact"``."""
    if isinstance(value, str):
        if value.strip().lower() != CONTACT_RELAXATION:
            raise VehicleError(f"must be a length in m (one, or one per axle) or \"{CONTACT_RELAXATION}\" (a track's "
                               f"shares from its contact geometry), got {value!r}", key)
        return CONTACT_RELAXATION

    def length(item: Any, item_key: str) -> float:  # 0: that axle's forces follow its slips at once
        item = number(item, item_key)
        return item if item == 0.0 else within(item, item_key, 1e-3, 20.0, "a contact builds its force over "
                                               "millimetres to metres of rolling (heavy tyres 0.5-1 m; 0 for none)", "m")
    return per_axle_value(value, key, length)


@dataclass(frozen=True)
class Axles:
    """Axle (road-wheel station) layout, suspension and steering geometry.

    Attributes
    ----------
    positions : tuple of float
        Signed longitudinal positions x_i of the axles from the CG, m, + forward, axle 1 first
        (strictly decreasing). The CG must lie strictly between the first and the last axle.
    suspension_stiffness : float or tuple of float
        Vertical stiffness k_i of the suspension at each wheel, N/m (one value or one per axle).
    rolling_radius : float
        Tyre rolling radius or sprocket radius, m; converts forces to wheel/sprocket torques.
    steered : tuple of int
        1-based indices of the steered axles (Ackermann steering only, else empty).
    ackermann : float or None
        Ackermann factor, 0 parallel steer .. 1 full Ackermann (Ackermann steering only).
    contact_width : float or None
        Width b of a track or a tyre, m (needed by the soft-ground laws).
    contact_length : float or None
        Length of a track's ground contact, m, centred on the axle span and at least as long
        (tracked vehicles, soft-ground laws).
    wheel_diameter : float or None
        Wheel diameter D, m (wheeled vehicles, soft-ground laws).
    max_steer_angle : float or None
        The steering lock, rad (Ackermann steering only): the largest angle any steered wheel
        turns to, a property of the vehicle's steering gear (heavy 6x6 vehicles lock at about
        30-40°), distinct from the model's validity bound on the steer angle (60°,
        ``TrimOptions.max_steer_angle``). Without it no lock is checked.
    relaxation_length : float, tuple of float, "contact" or None
        σ_i, the distance a contact rolls while its lateral force builds up to the slip's (the
        single-point contact with relaxation length; Pacejka, *Tyre and Vehicle Dynamics*, ch. 7), m,
        one value or one per axle: heavy tyres 0.5-1 m; 0 on an axle whose forces follow its slips
        at once. ``"contact"`` (tracks): each road wheel's share its own length from the contact
        geometry — half the mean distance its track elements have travelled since they touched
        down, weighted on soft ground by the soil's shear stiffness at their shear displacement
        (the shear deformation modulus K; :mod:`handling.model.relaxation`). Without it (or with
        every value 0) the forces follow the slips at once, exactly the thesis's model; trims are
        the same either way, transients and the linearisation gain a state per contact.
    longitudinal_relaxation_length : float, tuple of float, "contact" or None
        σ_x,i, the same for the longitudinal slip, m (a tyre's is its longitudinal slip stiffness
        over its carcass's longitudinal stiffness, Pacejka §7.2, shorter than the lateral: heavy
        tyres about 0.2-0.5 m; a track's ``"contact"`` as for the lateral, weighted on soft ground by
        the soil's longitudinal shear stiffness). Without it the longitudinal slips are kinematic:
        a skid steerer's yaw moment, made by its longitudinal forces, then follows its track or
        wheel speeds at once.
    """

    positions: tuple[float, ...]
    suspension_stiffness: PerAxle
    rolling_radius: float
    steered: tuple[int, ...] = ()
    ackermann: float | None = None
    contact_width: float | None = None
    contact_length: float | None = None
    wheel_diameter: float | None = None
    max_steer_angle: float | None = None
    relaxation_length: PerAxle | str | None = None
    longitudinal_relaxation_length: PerAxle | str | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.positions, (list, tuple)):
            raise VehicleError("must be a list of axle positions, front first", "axles.positions")
        if len(self.positions) > MAX_AXLES:
            raise VehicleError(f"has {len(self.positions)} axles; at most {MAX_AXLES} (the model grows with the "
                               "axle count and trims would take minutes each)", "axles.positions")
        positions = tuple(number(x, f"axles.positions[{i + 1}]") for i, x in enumerate(self.positions))
        if len(positions) < 2:
            raise VehicleError(f"needs at least 2 axles, got {len(positions)}", "axles.positions")
        for i in range(len(positions) - 1):
            if positions[i + 1] >= positions[i]:
                raise VehicleError(
                    "axle positions must be strictly decreasing from the front axle (+ forward); "
                    f"axle {i + 1} at {positions[i]:g} m and axle {i + 2} at {positions[i + 1]:g} m "
                    "are unordered or duplicate", "axles.positions")
            if positions[i] - positions[i + 1] < MIN_AXLE_GAP:
                raise VehicleError(
                    f"axles {i + 1} and {i + 2} are {positions[i] - positions[i + 1]:g} m apart; axles must be at "
                    f"least {MIN_AXLE_GAP:g} m apart (no wheel or road wheel is narrower: closer axles are one "
                    "axle; with count and span: span / (count - 1))", "axles.positions")
        if not positions[0] > 0.0 > positions[-1]:
            raise VehicleError(
                f"the CG (x = 0) must lie strictly between the first axle ({positions[0]:g} m) and "
                f"the last ({positions[-1]:g} m); positions are measured from the CG, + forward",
                "axles.positions")
        _set(self, "positions", positions)
        stiffness = per_axle_value(self.suspension_stiffness, "axles.suspension_stiffness", bounded)
        if isinstance(stiffness, tuple) and len(stiffness) != len(positions):
            raise VehicleError(f"has {len(stiffness)} values for {len(positions)} axles",
                               "axles.suspension_stiffness")
        _set(self, "suspension_stiffness", stiffness)
        _set(self, "rolling_radius", positive(self.rolling_radius, "axles.rolling_radius"))
        if not isinstance(self.steered, (list, tuple)):
            raise VehicleError("must be a list of 1-based axle indices", "axles.steered")
        steered = []
        for item in self.steered:
            if isinstance(item, bool) or not isinstance(item, int):
                raise VehicleError(f"axle indices must be integers, got {item!r}", "axles.steered")
            if not 1 <= item <= len(positions):
                raise VehicleError(f"axle {item} is out of range 1..{len(positions)}", "axles.steered")
            if item in steered:
                raise VehicleError(f"axle {item} is listed twice", "axles.steered")
            steered.append(item)
        _set(self, "steered", tuple(sorted(steered)))
        if self.ackermann is not None:
            value = number(self.ackermann, "axles.ackermann")
            if not 0.0 <= value <= 1.0:
                raise VehicleError(f"must be in [0, 1] (0 parallel steer, 1 full Ackermann), got {value:g}",
                                   "axles.ackermann")
            _set(self, "ackermann", value)
        for name in ("contact_width", "contact_length", "wheel_diameter"):
            if getattr(self, name) is not None:
                _set(self, name, positive(getattr(self, name), f"axles.{name}"))
        if self.max_steer_angle is not None:
            lock = number(self.max_steer_angle, "axles.max_steer_angle")
            if not 0.0 < lock < math.pi / 2:
                raise VehicleError(f"must be a steering lock in radians in (0, pi/2), got {lock:g} (heavy 6x6 "
                                   "vehicles lock at about 0.52-0.70 rad, 30-40 degrees)", "axles.max_steer_angle")
            _set(self, "max_steer_angle", lock)
        for name in ("relaxation_length", "longitudinal_relaxation_length"):
            if getattr(self, name) is not None:
                _set(self, name, _relaxation_length(getattr(self, name), f"axles.{name}"))

    @property
    def lags(self) -> bool:
        """Whether any contact builds its force over a relaxation length (the relaxation part is on)."""
        return any(isinstance(lengths, str) or (lengths is not None and any(per_axle(lengths, len(self.positions))))
                   for lengths in (self.relaxation_length, self.longitudinal_relaxation_length))

    @property
    def count(self) -> int:
        """Number of axles n."""
        return len(self.positions)

    @property
    def span(self) -> float:
        """First-to-last axle distance L (contact span), m."""
        return self.positions[0] - self.positions[-1]

    @property
    def steering_reference(self) -> float:
        """x of the point about which the Ackermann geometry is laid out: the mean position of
        the unsteered axles (docs/design.md §2: the mid-point of axles 2–3 for the ASWV)."""
        fixed = [x for i, x in enumerate(self.positions, start=1) if i not in self.steered]
        return sum(fixed) / len(fixed)


@dataclass(frozen=True)
class Ground:
    """The ground-contact force law and resistances (thesis 2.9, 3.18; :mod:`handling.model.force_laws`).

    Attributes
    ----------
    law : str
        Force law, one of :data:`FORCE_LAWS`: ``"flexible_pad"`` (Maclaurin, thesis 2.9, the
        default of the shipped vehicles), ``"linear"``, ``"coulomb"`` (Merritt/Steeds),
        ``"tanh"`` (Galvagno et al.), ``"kitano"`` (Kitano & Kuma 2.2), ``"magic_formula"``
        (Pacejka & Bakker 1992).
    rolling_resistance : float
        Rolling-resistance coefficient f_r (3.18).
    rolling_resistance_speed : float
        Speed coefficient k_r of the rolling resistance, s/m (3.18).
    friction, peak, shape, ... : float or tuple of float, optional
        The law's parameters (see :data:`handling.vehicle.laws.LAW_SCHEMAS`): exactly those of the chosen
        law must be given; per-axle ones take one value or one per axle. ``flexible_pad``:
        friction μ, peak factor (0.94), shape exponent E (10.7).
    """

    law: str
    rolling_resistance: float
    rolling_resistance_speed: float
    friction: float | None = None
    peak: PerAxle | None = None
    shape: PerAxle | None = None
    longitudinal_stiffness: PerAxle | None = None
    lateral_stiffness: PerAxle | None = None
    smoothing_slip: float | None = None
    slip_threshold: float | None = None
    slip_angle_threshold: float | None = None
    coefficient: PerAxle | None = None
    exponent: PerAxle | None = None
    stiffness_factor_x: PerAxle | None = None
    shape_factor_x: PerAxle | None = None
    peak_factor_x: PerAxle | None = None
    curvature_factor_x: PerAxle | None = None
    stiffness_factor_y: PerAxle | None = None
    shape_factor_y: PerAxle | None = None
    peak_factor_y: PerAxle | None = None
    curvature_factor_y: PerAxle | None = None
    sinkage_exponent: float | None = None
    cohesive_modulus: float | None = None
    frictional_modulus: float | None = None
    cohesion: float | None = None
    friction_angle: float | None = None
    shear_deformation_modulus: float | None = None
    terrain: str | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        if not isinstance(self.law, str) or self.law not in LAW_SCHEMAS:
            raise VehicleError(f"unknown force law {self.law!r}; choose one of {', '.join(FORCE_LAWS)}",
                               "ground.law")
        law = LAW_SCHEMAS[self.law]
        for name in LAW_PARAMETERS:
            value = getattr(self, name)
            key = f"ground.{name}"
            if name not in law.scalar and name not in law.per_axle:
                if value is not None:
                    raise VehicleError(f"is not a parameter of the {self.law!r} law (its parameters: "
                                       f"{', '.join(law.scalar + law.per_axle)})", key)
                continue
            if value is None:
                raise VehicleError(f"missing: the {self.law!r} law needs it", key)
            check = number if name in law.signed else non_negative if name in law.non_negative else law_positive
            if name in law.scalar:
                _set(self, name, check(value, key))
            else:
                _set(self, name, per_axle_value(value, key, check))
        if self.terrain is not None and self.law != "bekker_janosi":
            raise VehicleError(f"a terrain is the ground of the 'bekker_janosi' law, not of {self.law!r}; set "
                               "law = \"bekker_janosi\" or remove the key", "ground.terrain")
        if self.law == "bekker_janosi":
            check_soil(self, "ground", VehicleError)
            if self.cohesion == 0 and self.friction_angle == 0:
                raise VehicleError("the soil has neither cohesion nor friction (tau_max = c + p tan(phi) = 0): "
                                   "no track or wheel can drive on it; give cohesion > 0 or friction_angle > 0",
                                   "ground.cohesion")
        _set(self, "rolling_resistance", non_negative(self.rolling_resistance, "ground.rolling_resistance"))
        _set(self, "rolling_resistance_speed",
             non_negative(self.rolling_resistance_speed, "ground.rolling_resistance_speed"))

    @property
    def label(self) -> str:
        """What the ground is called in reports: the terrain's name on a named terrain, else the force law."""
        return self.terrain or self.law

    def parameters(self) -> dict[str, PerAxle]:
        """The chosen law's parameters by name."""
        return {name: getattr(self, name) for name in LAW_SCHEMAS[self.law].names}

    def axle_parameters(self, axle: int) -> dict[str, float]:
        """The law's parameters on axle ``axle`` (0-based), per-axle values resolved."""
        return {name: (value[axle] if isinstance(value, tuple) else value)
                for name, value in self.parameters().items()}


@dataclass(frozen=True)
class Environment:
    """Road grade, cross slope and air.

    Attributes
    ----------
    grade : float
        Longitudinal grade θ of the road in the direction of the vehicle's x axis, rad
        (+ uphill), ``|θ| < π/4``.
    cross_slope : float
        The road's slope across the vehicle, θ_c, rad (+: the left side higher, so that gravity
        pulls the vehicle to its right), ``|θ_c| < π/4``. A file without the key stands on ground level
        across (0). Grade and cross slope are those under the vehicle at the heading ψ = 0 (every
        trim); the ground is a plane, so at another heading of a transient they turn with the
        vehicle (docs/design.md §4).
    air_density : float
        Air density ρ, kg/m³.
    gravity : float
        Gravitational acceleration g, m/s².
    """

    grade: float
    air_density: float
    gravity: float
    cross_slope: float = 0.0

    def __post_init__(self) -> None:
        for key in ("grade", "cross_slope"):
            slope = number(getattr(self, key), f"environment.{key}")
            if abs(slope) >= math.pi / 4:
                raise VehicleError(f"must be a slope in radians with |{key}| < pi/4, got {slope:g}",
                                   f"environment.{key}")
            _set(self, key, slope)
        _set(self, "air_density", non_negative(self.air_density, "environment.air_density"))
        _set(self, "gravity", bounded(self.gravity, "environment.gravity"))


@dataclass(frozen=True)
class Vehicle:
    """A complete, validated vehicle description.

    Attributes
    ----------
    name : str
        Display name (``"8RWTV"``).
    steering : {"skid", "ackermann"}
        Skid steering (left/right peripheral-speed inputs) or Ackermann steering (steer angle and
        a wheel-speed input, distributed to the wheels by the :attr:`driveline`).
    contact : {"track", "tyre"}
        Tracked (road wheels on a track, one track speed per side) or wheeled.
    hull, axles, ground, environment
        The subsystem parameters.
    driveline : {"locked", "open"} or None
        How the wheel-speed input of an Ackermann-steered vehicle reaches the wheels (top-level
        key ``driveline`` of the vehicle file; a configuration, not a physical quantity):

        ``"locked"``
            one peripheral speed r_w ω = V_w for every wheel (the thesis's ASWV, §3.1). The
            default: a file without the key gets it, and :meth:`to_dict` writes it out.
        ``"open"``
            an open differential on each axle: equal drive torque on the left and right wheel
            (massless wheels: equal shear force F_x), wheel speeds free, and the axle's mean
            peripheral speed (V_L,i + V_R,i)/2 equal to the wheel-speed input; the axles
            stay locked to each other. See :class:`~handling.model.VehicleModel`.

        Skid-steered vehicles (tracks, SSWV) have no driveline choice — each side's peripheral
        speed is an input, which is their steering — so the key must be absent for them and
        the attribute is None.
    powertrain : Powertrain or None
        Engine, transmission and steering drive (the file's optional ``[powertrain]`` table;
        :class:`~handling.vehicle.powertrain.Powertrain`). Without it nothing limits the power,
        the peripheral speeds or the steering drive of a steady state or a maneuver.
    suspension : Suspension or None
        The suspensions in roll (the file's optional ``[suspension]`` table;
        :class:`~handling.vehicle.suspension.Suspension`): with it the sprung mass rolls, the
        lateral load transfer follows the roll stiffnesses and roll centres of the axles, wheels
        may lift off and the limit is rollover (:mod:`handling.model.roll`). Without it the load
        transfer is the thesis's rigid one (3.28) and a wheel's lift-off ends the model's validity.
    description : str
        Free text (the file's optional ``description``); not a parameter.
    source : str
        Where the description came from (file path or ``"shipped:<name>"``); not a parameter.
    """

    name: str
    steering: str
    contact: str
    hull: Hull
    axles: Axles
    ground: Ground
    environment: Environment
    driveline: str | None = None
    powertrain: Powertrain | None = None
    suspension: Suspension | None = None
    description: str = field(default="", compare=False)
    source: str = field(default="<memory>", compare=False)

    def __hash__(self) -> int:
        """The hash of the compared fields, computed once: a vehicle is frozen, and every cache keyed
        on it (the engines :func:`handling.trim.trim` keeps, the friction limit) asks at every call."""
        cached = self.__dict__.get("_hash")
        if cached is None:
            cached = hash(tuple(getattr(self, f.name) for f in dataclasses.fields(self) if f.compare))
            object.__setattr__(self, "_hash", cached)
        return cached

    def __getstate__(self) -> dict[str, object]:
        """The fields without the cached hash (a string's hash differs between processes)."""
        return {key: value for key, value in self.__dict__.items() if key != "_hash"}

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name.strip():
            raise VehicleError("must be a non-empty string", "name")
        if not isinstance(self.description, str):
            raise VehicleError(f"must be a string of free text, got {type(self.description).__name__} "
                               f"{self.description!r}", "description")
        if not isinstance(self.steering, str) or self.steering not in STEERING_KINDS:
            raise VehicleError(f"must be one of {', '.join(map(repr, STEERING_KINDS))}, got {self.steering!r}",
                               "steering")
        if not isinstance(self.contact, str) or self.contact not in CONTACT_KINDS:
            raise VehicleError(f"must be one of {', '.join(map(repr, CONTACT_KINDS))}, got {self.contact!r}",
                               "contact")
        for name, cls in (("hull", Hull), ("axles", Axles), ("ground", Ground), ("environment", Environment)):
            if not isinstance(getattr(self, name), cls):
                raise VehicleError(f"must be a {cls.__name__}", name)
        n = self.axles.count
        expanded: dict[str, Any] = {}
        for name in LAW_SCHEMAS[self.ground.law].per_axle:
            value = getattr(self.ground, name)
            if isinstance(value, tuple) and len(value) != n:
                raise VehicleError(f"has {len(value)} values for {n} axles", f"ground.{name}")
            expanded[name] = per_axle(value, n)
        # per-axle values are stored one per axle, so that equal vehicles compare equal
        lengths: dict[str, Any] = {name: self._relaxation_lengths(name, n) for name in ("relaxation_length",
                                                                                        "longitudinal_relaxation_length")}
        _set(self, "axles", dataclasses.replace(
            self.axles, suspension_stiffness=per_axle(self.axles.suspension_stiffness, n), **lengths))
        _set(self, "ground", dataclasses.replace(self.ground, **expanded))
        self._check_contact_geometry()
        if self.steering_kind.steers_wheels:  # a driveline to choose for the wheel-speed input
            driveline = "locked" if self.driveline is None else self.driveline
            if not isinstance(driveline, str) or driveline not in DRIVELINES:
                raise VehicleError(f"must be one of {', '.join(map(repr, DRIVELINES))} (one peripheral speed "
                                   "for every wheel, or an open differential on each axle), got "
                                   f"{driveline!r}", "driveline")
            _set(self, "driveline", driveline)
            if self.contact != "tyre":
                raise VehicleError("Ackermann steering needs contact = 'tyre'; a track is skid-steered",
                                   "steering")
            if not self.axles.steered:
                raise VehicleError("an Ackermann-steered vehicle needs at least one steered axle",
                                   "axles.steered")
            if len(self.axles.steered) == n:
                raise VehicleError("at least one axle must be unsteered (it fixes the Ackermann "
                                   "turn centre)", "axles.steered")
            if self.axles.ackermann is None:
                raise VehicleError("missing: give the Ackermann factor (0 parallel .. 1 full)",
                                   "axles.ackermann")
            reference = self.axles.steering_reference
            for i in self.axles.steered:
                if abs(self.axles.positions[i - 1] - reference) < 1e-9:
                    raise VehicleError(f"steered axle {i} sits at the Ackermann reference point of the "
                                       "unsteered axles; it cannot steer a turn", "axles.steered")
        else:
            if self.driveline is not None:
                raise VehicleError(f"a skid-steered vehicle has no driveline choice (got {self.driveline!r}): "
                                   "each side's peripheral speed is an input, and that is its steering; "
                                   "remove the key (it applies to Ackermann steering only)", "driveline")
            if self.axles.steered:
                raise VehicleError("only an Ackermann-steered vehicle has steered axles", "axles.steered")
            if self.axles.ackermann is not None:
                raise VehicleError("only an Ackermann-steered vehicle has an Ackermann factor",
                                   "axles.ackermann")
            if self.axles.max_steer_angle is not None:
                raise VehicleError("only an Ackermann-steered vehicle has a steering lock (a skid steerer steers by "
                                   "its sides' speeds)", "axles.max_steer_angle")
        if self.powertrain is not None:
            if not isinstance(self.powertrain, Powertrain):
                raise VehicleError("must be a Powertrain", "powertrain")
            self.powertrain.check_steering(not self.steering_kind.steers_wheels)
        if self.suspension is not None:
            if not isinstance(self.suspension, Suspension):
                raise VehicleError("must be a Suspension", "suspension")
            _set(self, "suspension", self.suspension.for_axles(n))
            self.suspension.check_vehicle(self.hull.mass, self.hull.cg_height, self.axles.rolling_radius,
                                          self.steering_kind.steers_wheels, self.contact == "tyre")

    def _check_contact_geometry(self) -> None:
        schema = LAW_SCHEMAS[self.ground.law]
        if self.contact not in schema.contacts:
            raise VehicleError(f"the {self.ground.law!r} law is for {' and '.join(schema.contacts)} contacts, and this "
                               f"vehicle has {self.contact!r} contacts", "ground.law")
        other = {"track": "wheel_diameter", "tyre": "contact_length"}[self.contact]
        if getattr(self.axles, other) is not None:
            raise VehicleError(f"is not a key of a vehicle with {self.contact!r} contacts (the geometry of a "
                               f"{self.contact} is {' and '.join(CONTACT_GEOMETRY[self.contact])})", f"axles.{other}")
        if schema.geometry:
            for key in CONTACT_GEOMETRY[self.contact]:
                if getattr(self.axles, key) is None:
                    raise VehicleError(f"missing: the {self.ground.law!r} law needs the contact geometry "
                                       f"({', '.join(CONTACT_GEOMETRY[self.contact])}, m)", f"axles.{key}")
        if self.contact == "tyre" and self.hull.ground_clearance is not None:
            raise VehicleError("is a key of tracked vehicles (a track sinks until the belly touches the soil); a "
                               "wheel's sinkage limit is its radius: remove the key", "hull.ground_clearance")
        if self.contact == "track" and self.ground.law == "bekker_janosi" and self.hull.ground_clearance is None:
            raise VehicleError("missing: a tracked vehicle on soft ground needs the hull's ground clearance (m), the "
                               "sinkage at which its belly reaches the soil", "hull.ground_clearance")
        length = self.axles.contact_length
        if length is not None and length < self.axles.span:
            raise VehicleError(f"must be at least the axle span ({self.axles.span:g} m): the road wheels stand on "
                               f"the track's ground contact, got {length:g} m", "axles.contact_length")

    def _relaxation_lengths(self, name: str, n: int) -> tuple[float, ...] | str | None:
        """``axles.<name>`` checked against this vehicle: one value per axle, or ``"contact"`` on a
        track with its length on the ground."""
        value, key = getattr(self.axles, name), f"axles.{name}"
        if isinstance(value, tuple) and len(value) != n:
            raise VehicleError(f"has {len(value)} values for {n} axles", key)
        if value == CONTACT_RELAXATION and self.contact != "track":
            raise VehicleError("\"contact\" derives a track's relaxation lengths from its ground contact; a tyre's "
                               "comes from its carcass's compliance, not its contact patch: give it in m "
                               "(heavy tyres 0.5-1 m laterally, about the rolling radius; Pacejka, Tyre and Vehicle "
                               "Dynamics, ch. 7)", key)
        if value == CONTACT_RELAXATION and self.axles.contact_length is None:
            raise VehicleError("\"contact\" needs the track's length on the ground, axles.contact_length (m)", key)
        return value if value is None or value == CONTACT_RELAXATION else per_axle(value, n)

    def without_powertrain(self) -> "Vehicle":
        """The vehicle as the thesis models it: no ``[powertrain]`` and no steering lock, so that
        only the ground and the model's validity limit a steady state (``--no-powertrain``)."""
        return dataclasses.replace(self, powertrain=None, axles=dataclasses.replace(self.axles, max_steer_angle=None))

    def as_thesis(self) -> "Vehicle":
        """The vehicle as the thesis models it: no powertrain, no steering lock, the rigid load
        transfer and forces that follow the slips at once (:meth:`without_powertrain`,
        :meth:`without_suspension`, no relaxation length)."""
        return self.with_parts(powertrain=False, roll=False, lag=False)

    def with_parts(self, powertrain: bool = True, roll: bool = True, lag: bool = True) -> "Vehicle":
        """The vehicle with or without its powertrain and steering lock, its suspensions in roll and its
        contacts' relaxation lengths (the specifications' ``powertrain``, ``roll`` and ``lag``
        switches, the CLI's ``--no-powertrain``, ``--no-roll`` and ``--no-lag``)."""
        vehicle = self if powertrain else self.without_powertrain()
        vehicle = vehicle if roll else vehicle.without_suspension()
        return vehicle if lag else dataclasses.replace(vehicle, axles=dataclasses.replace(
            vehicle.axles, relaxation_length=None, longitudinal_relaxation_length=None))

    def without_suspension(self) -> "Vehicle":
        """The vehicle with the thesis's rigid load transfer: no ``[suspension]`` (``--no-roll``)."""
        return dataclasses.replace(self, suspension=None)

    # ----------------------------------------------------------------- derived quantities
    @property
    def axle_count(self) -> int:
        return self.axles.count

    @property
    def weight(self) -> float:
        """W = m g, N."""
        return self.hull.mass * self.environment.gravity

    @property
    def steering_kind(self) -> SteeringKind:
        """The steering kind (:mod:`handling.vehicle.steering`): input names, units, conversions."""
        return STEERING_KINDS[self.steering]

    @property
    def input_names(self) -> tuple[str, str]:
        """Names of the two control inputs of this vehicle."""
        return self.steering_kind.input_names(self.contact)

    @property
    def structure(self) -> tuple:
        """What decides the shape of the model graph: axle count, steering, contact, steered axles,
        force law, driveline, whether it has a powertrain (and its steering drive), a steering
        lock and suspensions in roll. Vehicles of one structure share one graph (and one compiled library); their values
        enter it as the parameter vector."""
        drive = None if self.powertrain is None else ("powertrain", self.powertrain.steering_drive)
        lock = None if self.axles.max_steer_angle is None else "steering_lock"
        roll = None if self.suspension is None else "roll"
        def relaxing(lengths: PerAxle | str | None) -> tuple[bool, ...] | str | None:  # which axles relax, or "contact"
            if lengths is None or isinstance(lengths, str):
                return lengths
            return tuple(v > 0 for v in per_axle(lengths, self.axle_count))
        lag = (("relaxation", relaxing(self.axles.relaxation_length),
                relaxing(self.axles.longitudinal_relaxation_length)) if self.axles.lags else None)
        return (self.axle_count, self.steering, self.contact, self.axles.steered, self.ground.law, self.driveline,
                drive, lock, roll, lag)

    def to_dict(self) -> dict[str, Any]:
        """The resolved parameters, keyed exactly as in a vehicle file (per-axle lists expanded)."""
        n = self.axle_count
        axles: dict[str, Any] = {
            "positions": list(self.axles.positions),
            "suspension_stiffness": list(per_axle(self.axles.suspension_stiffness, n)),
        }
        if self.axles.ackermann is not None:
            axles["steered"] = list(self.axles.steered)
            axles["ackermann"] = self.axles.ackermann
        axles["rolling_radius"] = self.axles.rolling_radius
        for key in ("contact_width", "contact_length", "wheel_diameter", "max_steer_angle"):
            if getattr(self.axles, key) is not None:
                axles[key] = getattr(self.axles, key)
        for key in ("relaxation_length", "longitudinal_relaxation_length"):
            lengths = getattr(self.axles, key)
            if lengths is not None:
                axles[key] = lengths if lengths == CONTACT_RELAXATION else list(per_axle(lengths, n))
        ground: dict[str, Any] = {"law": self.ground.law}
        if self.ground.terrain is not None and self.ground.terrain.lower() in shipped_terrains():
            ground["terrain"] = self.ground.terrain  # a terrain of another file: its parameters stand alone
        for name, value in self.ground.parameters().items():
            ground[name] = list(value) if isinstance(value, tuple) else value
        ground["rolling_resistance"] = self.ground.rolling_resistance
        ground["rolling_resistance_speed"] = self.ground.rolling_resistance_speed
        data: dict[str, Any] = {"name": self.name, "steering": self.steering, "contact": self.contact}
        if self.driveline is not None:
            data["driveline"] = self.driveline
        if self.description:
            data["description"] = self.description
        tables = {
            **data,
            "hull": {k: v for k, v in dataclasses.asdict(self.hull).items() if v is not None},
            "axles": axles,
            "ground": ground,
            "environment": dataclasses.asdict(self.environment),
        }
        if self.powertrain is not None:
            tables["powertrain"] = self.powertrain.to_dict()
        if self.suspension is not None:
            tables["suspension"] = self.suspension.to_dict()
        return tables


