"""The contact forces of the laws that act along a track or in a rut: the soft-ground law
(``bekker_janosi``) and the distributed Coulomb law of Merritt and Steeds (``merritt_steeds``).

The model graph (:class:`~handling.model.VehicleModel`) computes the loads of every contact from
the accelerations; :func:`soft_ground_forces` turns loads and kinematics into each contact's shear
forces, its yaw moment about the contact point, its motion resistance and its sinkage. The
relations themselves are :mod:`handling.model.terramechanics`; docs/design.md §10 says what is
chosen.

*Tracks.* The ground contact of a track has the length l (``contact_length``), centred on the
axle span; each road wheel carries an equal share l/n of it, over which its load spreads
uniformly (so equal road-wheel loads give the track a uniform pressure). The shear acts along
the whole track with the shear displacement growing from the point where the track touches
down (Wong's general theory of skid steering), integrated by Gauss–Legendre quadrature over each
share. *Wheels* are rigid wheels, each its own contact patch. *Ruts.* The contacts of one side
run in one rut: each compacts it from the deepest sinkage ahead of it to its own. *Motion
resistance*: that compaction plus the running gear's internal resistance.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

import casadi as ca

from ..typing import Value
from . import physics, terramechanics
from .force_laws import LawFunction


class Contact(Protocol):
    """What the soft-ground laws read of a contact, a
    :class:`handling.model.contacts.ContactKinematics` (which imports this module)."""

    @property
    def axle(self) -> int: ...
    @property
    def side(self) -> float: ...
    @property
    def x(self) -> Value: ...
    @property
    def y(self) -> Value: ...
    @property
    def peripheral(self) -> Value: ...
    @property
    def u_w(self) -> Value: ...
    @property
    def s_x(self) -> Value: ...
    @property
    def s_y(self) -> Value: ...
    @property
    def slip_angle(self) -> Value: ...
    @property
    def lateral_velocity(self) -> Value | None: ...
    @property
    def longitudinal_sliding(self) -> Value | None: ...


@dataclass
class GroundForces:
    """One contact's forces from the soft-ground or track laws (symbols of the graph): the shear
    forces ``f_x``, ``f_y`` (wheel frame, N), the yaw moment ``m_z`` about the contact point (N m),
    the motion resistance ``f_roll`` along the rolling direction (N, negative = opposing), its
    magnitude ``resistance`` (N, ≥ 0) and the ``sinkage`` (m, None for the Merritt/Steeds law)."""

    f_x: Any
    f_y: Any
    m_z: Any
    sinkage: Any
    f_roll: Any = 0.0
    resistance: Any = 0.0


class Shares:
    """The road wheels' shares of the tracks in a graph being built, kept apart: each share's
    forces enter the graph as three symbols (f_x, f_y, m_z) and the values its quadrature reads
    are kept, a column per share — so that a trim can compute them by calls of one small
    Function (its quadrature once in the generated code, not once per share and per
    derivative) and differentiate through them by the chain rule
    (:class:`handling.model.drivelines.ShareForm`, :mod:`handling.trim.residual`).

    Attributes
    ----------
    inputs : list of list
        Each share's values of the quadrature (:func:`terramechanics.track_segment_shear`'s or
        :func:`terramechanics.track_segment_coulomb`'s leading arguments), symbols of the graph.
    symbols : list of casadi.SX
        Each share's (f_x, f_y, m_z), the symbols the graph holds for them.
    function : casadi.Function or None
        The quadrature of one share (:func:`terramechanics.template`), the same for every share.
    """

    def __init__(self) -> None:
        self.inputs: list[list[Value]] = []
        self.symbols: list[ca.SX] = []
        self.function: ca.Function | None = None

    def add(self, relation: Any, values: Sequence[Value], nodes: Any, weights: Any,
            settings: Sequence[float]) -> tuple[Value, Value, Value]:
        """Keep one share (``relation(*values, nodes, weights, *settings)``); its three symbols."""
        function = terramechanics.template(relation, len(values), nodes, weights, settings)
        if self.function is not None and self.function is not function:
            raise ValueError("the shares of one graph follow one quadrature (one law, rule and smoothing)")
        self.function = function
        symbol = ca.SX.sym(f"share_{len(self.symbols)}", 3)
        self.inputs.append(list(values))
        self.symbols.append(symbol)
        return symbol[0], symbol[1], symbol[2]


def soft_ground_forces(law_name: str, contact_kind: str, contacts: Sequence[Contact], loads: Sequence[Value],
                       u: Value, v: Value, r: Value, par: Mapping[str, Any], positions: Sequence[Value],
                       speed_scale: float, slip_scale: float, points: int,
                       point_law: LawFunction, shares: Shares | None = None) -> list[GroundForces]:
    """Shear forces, yaw moments, motion resistance and sinkage of every contact.

    Parameters
    ----------
    law_name : {"bekker_janosi", "merritt_steeds"}
    contact_kind : {"track", "tyre"}
    contacts : list of ContactKinematics
        The graph's contacts, axle by axle, left then right (:mod:`handling.model.contacts`).
    loads : list
        Normal load of each contact, N (≥ 0).
    u, v, r
        Body-frame velocities, m/s and rad/s.
    par : dict
        The model's parameters by name (soil, contact geometry, friction).
    positions : list
        Axle positions, m.
    speed_scale, slip_scale : float
        ε (m/s) and η of the smoothed magnitudes.
    points : int
        Gauss–Legendre points per road wheel's share of a track.
    point_law : callable
        The law at a point (wheels): ``(s_x, s_y, alpha, F_z, par) -> (F_x, F_y)``.
    shares : Shares, optional
        Keep the tracks' shares apart there (their forces symbols, :class:`Shares`) instead of
        writing their quadratures into the graph.

    Returns
    -------
    list of GroundForces
        One per contact.

    Notes
    -----
    The motion resistance of a contact is the compaction of its rut (Bekker; the soil's part, zero
    for the Merritt/Steeds law) plus the running gear's internal resistance F_z (f_r + k_r V) of
    the vehicle file's rolling-resistance coefficients (thesis 3.18; on firm ground that is the
    whole motion resistance): the internal losses of a track or a tyre do not vanish on soft
    ground (Wong ch. 4: external plus internal motion resistance).
    """
    n = len(positions)
    width = par["contact_width"]
    # the soil's Bekker parameters (none under the Merritt/Steeds law, which has no soil)
    soil: tuple[Any, Any, Any] = (par.get("sinkage_exponent"), par.get("cohesive_modulus"),
                                  par.get("frictional_modulus"))
    results = []
    if contact_kind == "track":
        for con, load in zip(contacts, loads):
            sliding = u - r * con.y - con.peripheral if con.longitudinal_sliding is None else con.longitudinal_sliding
            # the lateral speed at x = 0 the share's elements see: v, or the relaxed one at its centre less r x
            lateral = v if con.lateral_velocity is None else con.lateral_velocity - r * con.x
            f_x, f_y, m_z = segment_forces(law_name, con.axle, load, sliding, lateral, r, con.peripheral, con.x,
                                           par, positions, points, speed_scale, slip_scale, shares)
            sinkage = (terramechanics.plate_sinkage(load / (width * par["contact_length"] / n), width, *soil)
                       if law_name == "bekker_janosi" else None)
            results.append(GroundForces(f_x=f_x, f_y=f_y, m_z=m_z, sinkage=sinkage))
    else:
        law_par = dict(par, slip_scale=slip_scale)
        for con, load in zip(contacts, loads):
            f_x, f_y = point_law(con.s_x, con.s_y, con.slip_angle, load, law_par)
            sinkage = terramechanics.rigid_wheel_sinkage(load, width, par["wheel_diameter"], *soil)
            results.append(GroundForces(f_x=f_x, f_y=f_y, m_z=0.0, sinkage=sinkage))
    if law_name == "bekker_janosi":  # the soil's part: the compaction of the ruts
        _rut_resistance(contacts, results, u, width, soil, speed_scale)
    # the running gear's own part, on soft ground as on firm (thesis 3.18): a track's internal
    # resistance, a tyre's internal losses — added to the compaction, not replaced by it
    speed = physics.smooth_abs(ca.sqrt(u * u + v * v), speed_scale)
    for con, load, result in zip(contacts, loads, results):
        result.f_roll = result.f_roll + physics.rolling_resistance(
            load, con.u_w, speed, par["rolling_resistance"], par["rolling_resistance_speed"], speed_scale)
        result.resistance = result.resistance + load * (par["rolling_resistance"]
                                                        + par["rolling_resistance_speed"] * speed)
    return results


def sinkage_limit(contact_kind: str, par: Mapping[str, Any]) -> Value:
    """The deepest valid sinkage on soft ground, m: a wheel's radius D/2, or for a track the
    hull's ground clearance c (deeper, the hub or the belly ploughs the soil: docs/design.md §10).
    ``par`` holds the parameters by name (symbols or numbers)."""
    return 0.5 * par["wheel_diameter"] if contact_kind == "tyre" else par["ground_clearance"]


def sinkage_margins(sinkages: Iterable[Value], limit: Value,
                    contact_names: Iterable[str]) -> list[tuple[str, str, Value]]:
    """``[("too_deep", contact, (limit − z)/limit), ...]`` of every contact's sinkage z, ≥ 0
    while it is no deeper than :func:`sinkage_limit`."""
    return [("too_deep", contact, (limit - sinkage) / limit) for contact, sinkage in zip(contact_names, sinkages)]


def segment_forces(law_name: str, axle: int, load: Value, sliding: Value, lateral_speed: Value, yaw_rate: Value,
                   peripheral: Value, x_axle: Value, par: Mapping[str, Any], positions: Sequence[Value], points: int,
                   speed_scale: float, slip_scale: float,
                   shares: Shares | None = None) -> tuple[Value, Value, Value]:
    """The shear forces (body frame) and the yaw moment about the road wheel of one road wheel's
    share of a track: ``(f_x, f_y, m_z)``.

    ``sliding`` is the track's longitudinal sliding speed u − r y − V_p and ``lateral_speed`` its
    lateral one at x = 0 (v); the share is the ``axle``-th of n equal lengths of the track's ground
    contact (front first), centred on the axle span, loaded uniformly by ``load``. With ``shares``
    the quadrature is kept there and its three symbols returned (:class:`Shares`).
    """
    low, high, front, rear = share_bounds(axle, positions, par["contact_length"])
    share = high - low
    nodes, weights = terramechanics.gauss_legendre(points)
    # declared with the Coulomb relation's settings (lists: the relations take different numbers of values)
    relation: Callable[..., tuple[Value, Value, Value]] = terramechanics.track_segment_coulomb
    settings: list[float] = [speed_scale]
    values: list[Value]
    if law_name == "bekker_janosi":
        width = par["contact_width"]
        strength = terramechanics.shear_strength(load / (width * share), par["cohesion"], par["friction_angle"])
        relation, settings = terramechanics.track_segment_shear, [speed_scale, slip_scale]
        values = [sliding, lateral_speed, yaw_rate, peripheral, low, high, x_axle, front, rear, strength, width,
                  par["shear_deformation_modulus"]]
    else:
        values = [sliding, lateral_speed, yaw_rate, peripheral, low, high, x_axle, load / share, par["friction"],
                  par["smoothing_slip"]]
    if shares is not None:
        return shares.add(relation, values, nodes, weights, settings)
    return relation(*values, nodes, weights, *settings)


def share_bounds(axle: int, positions: Sequence[Value], length: Value) -> tuple[Value, Value, Value, Value]:
    """``(x_low, x_high, x_front, x_rear)``, m (body x): the ``axle``-th (0-based, front first) of
    n equal shares of a track's ground contact of length l, centred on the axle span, and the
    contact's ends."""
    n = len(positions)
    share = length / n
    centre = 0.5 * (positions[0] + positions[-1])
    front, rear = centre + 0.5 * length, centre - 0.5 * length
    return front - (axle + 1) * share, front - axle * share, front, rear


def _rut_resistance(contacts: Sequence[Contact], results: Sequence[GroundForces], u: Value, width: Value,
                    soil: tuple[Any, Any, Any], speed_scale: float) -> None:
    """The compaction resistance of each contact: the two sides are two ruts, run front first
    when driving forward and rear first in reverse."""
    for side in (1.0, -1.0):
        row = [k for k, con in enumerate(contacts) if con.side == side]  # front first
        sinkages = [results[k].sinkage for k in row]
        forward = terramechanics.incremental_compaction(sinkages, width, *soil)
        backward = terramechanics.incremental_compaction(sinkages[::-1], width, *soil)[::-1]
        for k, ahead, behind in zip(row, forward, backward):
            resistance = ca.if_else(u >= 0, ahead, behind)
            rolling = contacts[k].u_w
            direction = rolling / physics.smooth_abs(rolling, speed_scale)
            results[k].f_roll = results[k].f_roll - resistance * direction
            results[k].resistance = results[k].resistance + resistance
