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

from dataclasses import dataclass
from typing import Any

import casadi as ca

from . import physics, terramechanics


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


def soft_ground_forces(law_name: str, contact_kind: str, contacts: list, loads: list, u, v, r, par: dict,
                       positions: list, speed_scale: float, slip_scale: float, points: int,
                       point_law) -> list[GroundForces]:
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
    width = par.get("contact_width")
    soil = (par.get("sinkage_exponent"), par.get("cohesive_modulus"), par.get("frictional_modulus"))
    results = []
    if contact_kind == "track":
        for con, load in zip(contacts, loads):
            sliding = u - r * con.y - con.peripheral if con.longitudinal_sliding is None else con.longitudinal_sliding
            # the lateral speed at x = 0 the share's elements see: v, or the relaxed one at its centre less r x
            lateral = v if con.lateral_velocity is None else con.lateral_velocity - r * con.x
            f_x, f_y, m_z = segment_forces(law_name, con.axle, load, sliding, lateral, r, con.peripheral, con.x,
                                           par, positions, points, speed_scale, slip_scale)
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


def sinkage_limit(contact_kind: str, par: dict):
    """The deepest valid sinkage on soft ground, m: a wheel's radius D/2, or for a track the
    hull's ground clearance c (deeper, the hub or the belly ploughs the soil: docs/design.md §10).
    ``par`` holds the parameters by name (symbols or numbers)."""
    return 0.5 * par["wheel_diameter"] if contact_kind == "tyre" else par["ground_clearance"]


def sinkage_margins(sinkages, limit, contact_names) -> list:
    """``[("too_deep", contact, (limit − z)/limit), ...]`` of every contact's sinkage z, ≥ 0
    while it is no deeper than :func:`sinkage_limit`."""
    return [("too_deep", contact, (limit - sinkage) / limit) for contact, sinkage in zip(contact_names, sinkages)]


def segment_forces(law_name: str, axle: int, load, sliding, lateral_speed, yaw_rate, peripheral, x_axle, par: dict,
                   positions: list, points: int, speed_scale: float, slip_scale: float):
    """The shear forces (body frame) and the yaw moment about the road wheel of one road wheel's
    share of a track: ``(f_x, f_y, m_z)``.

    ``sliding`` is the track's longitudinal sliding speed u − r y − V_p and ``lateral_speed`` its
    lateral one at x = 0 (v); the share is the ``axle``-th of n equal lengths of the track's ground
    contact (front first), centred on the axle span, loaded uniformly by ``load``.
    """
    low, high, front, rear = share_bounds(axle, positions, par["contact_length"])
    share = high - low
    nodes, weights = terramechanics.gauss_legendre(points)
    if law_name == "bekker_janosi":
        width = par["contact_width"]
        strength = terramechanics.shear_strength(load / (width * share), par["cohesion"], par["friction_angle"])
        return terramechanics.track_segment_shear(sliding, lateral_speed, yaw_rate, peripheral, low, high, x_axle,
                                                  front, rear, strength, width, par["shear_deformation_modulus"],
                                                  nodes, weights, speed_scale, slip_scale)
    return terramechanics.track_segment_coulomb(sliding, lateral_speed, yaw_rate, peripheral, low, high, x_axle,
                                                load / share, par["friction"], par["smoothing_slip"], nodes, weights,
                                                speed_scale)


def share_bounds(axle: int, positions: list, length) -> tuple:
    """``(x_low, x_high, x_front, x_rear)``, m (body x): the ``axle``-th (0-based, front first) of
    n equal shares of a track's ground contact of length l, centred on the axle span, and the
    contact's ends."""
    n = len(positions)
    share = length / n
    centre = 0.5 * (positions[0] + positions[-1])
    front, rear = centre + 0.5 * length, centre - 0.5 * length
    return front - (axle + 1) * share, front - axle * share, front, rear


def _rut_resistance(contacts, results, u, width, soil, speed_scale) -> None:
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
