"""Non-linear steady-state behaviour from trims, not from linear formulas.

Trims along constant radius (ISO 4138 / SAE J266: steering input against lateral acceleration
and the understeer gradient dδ/da_y or dσ/da_y, :class:`ConstantRadiusSweep`) and along constant
steering input (yaw-rate, curvature and radius gains against speed, thesis Figs 45–47,
:class:`ConstantInputSweep`), one :class:`SteadyStatePoint` per trim with the linear criteria at
the same trim beside it. The sweeps are computed by :class:`handling.stability.sweeps.SteadyStateSweeps`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..model.linear import NEUTRAL, UNDERSTEER, finite_or_none
from ..errors import SpecificationError

@dataclass(frozen=True)
class SteadyStatePoint:
    """One trim of a sweep with its non-linear and linear classification.

    Attributes
    ----------
    speed, radius, lateral_acceleration, steering_input, yaw_rate, curvature, sideslip : float
        Of the trim (SI; steering input δ in rad or σ).
    mean_speed_input : float
        Wheel speed (Ackermann) or mean side speed (skid), m/s.
    gradient : float
        Constant-radius sweeps: understeer gradient d(steering)/da_y at constant R, rad/(m/s²)
        or σ/(m/s²). Constant-input sweeps: d(curvature)/dV along the constant input, 1/m/(m/s).
    stability_factor_trim : float
        K measured from the trims, s²/m² (see the sweep classes).
    static_margin_trim, classification_trim : float, str
        Its static-margin equivalent and classification.
    static_margin_linear, classification_linear, stability_factor_linear : float, str, float
        Bayar's criterion and K from the numeric stiffnesses at the same trim.
    stable : bool
        Modes of the exact Jacobian all decay.
    """

    speed: float
    radius: float
    lateral_acceleration: float
    steering_input: float
    yaw_rate: float
    curvature: float
    sideslip: float
    mean_speed_input: float
    gradient: float
    gradient_total: float
    stability_factor_trim: float
    static_margin_trim: float
    classification_trim: str
    static_margin_linear: float
    classification_linear: str
    stability_factor_linear: float
    stable: bool

    @property
    def agree(self) -> bool:
        return self.classification_trim == self.classification_linear

    def to_dict(self) -> dict[str, Any]:
        data = {k: (finite_or_none(v) if isinstance(v, float) else v) for k, v in self.__dict__.items()}
        data["agree"] = self.agree
        return data


@dataclass
class _Sweep:
    vehicle: str
    steering: str
    tolerance: float
    points: list[SteadyStatePoint]
    success: bool
    message: str
    end_speed: float | None
    end_message: str
    last_steady_speed: float | None = None

    def column(self, name: str) -> np.ndarray:
        """One quantity of every point, as an array."""
        return np.array([getattr(p, name) for p in self.points], dtype=float)

    def transitions(self, which: str = "trim") -> list[dict[str, Any]]:
        """Where the classification changes along the sweep (``which``: "trim" or "linear").

        The speed and lateral acceleration of a change are interpolated linearly to where the
        static margin crosses the band edge ±tolerance between the two bracketing trims.
        """
        key = {"trim": ("static_margin_trim", "classification_trim"),
               "linear": ("static_margin_linear", "classification_linear")}.get(which)
        if key is None:
            raise SpecificationError("which must be 'trim' or 'linear'")
        margin_name, class_name = key
        found = []
        for before, after in zip(self.points, self.points[1:]):
            a, b = getattr(before, class_name), getattr(after, class_name)
            if a == b or "undefined" in (a, b):
                continue
            m0, m1 = getattr(before, margin_name), getattr(after, margin_name)
            edge = self.tolerance if UNDERSTEER in (a, b) and NEUTRAL in (a, b) else (
                -self.tolerance if NEUTRAL in (a, b) else 0.0)
            share = (edge - m0) / (m1 - m0) if m1 != m0 else 0.5
            share = min(max(share, 0.0), 1.0)
            found.append({"from": a, "to": b,
                          "speed": float(before.speed + share * (after.speed - before.speed)),
                          "lateral_acceleration": float(before.lateral_acceleration + share * (
                              after.lateral_acceleration - before.lateral_acceleration))})
        return found

    def leaves_neutral(self, which: str = "trim") -> dict[str, Any] | None:
        """The first change away from neutral (or the behaviour at the first point if it is not
        neutral there, with ``"from": None``)."""
        if not self.points:
            return None
        class_name = "classification_trim" if which == "trim" else "classification_linear"
        first = getattr(self.points[0], class_name)
        if first != NEUTRAL:
            return {"from": None, "to": first, "speed": float(self.points[0].speed),
                    "lateral_acceleration": float(self.points[0].lateral_acceleration)}
        for change in self.transitions(which):
            if change["from"] == NEUTRAL:
                return change
        return None

    @property
    def agreement(self) -> float:
        """Share of the points where the trims and the linear criteria classify alike."""
        if not self.points:
            return math.nan
        return sum(p.agree for p in self.points) / len(self.points)

    def _base_dict(self) -> dict[str, Any]:
        return {"vehicle": self.vehicle, "steering": self.steering, "tolerance": self.tolerance,
                "success": self.success, "message": self.message, "end_speed": finite_or_none(self.end_speed),
                "last_steady_speed": finite_or_none(self.last_steady_speed),
                "end_message": self.end_message, "points": [p.to_dict() for p in self.points],
                "transitions_trim": self.transitions("trim"), "transitions_linear": self.transitions("linear"),
                "leaves_neutral_trim": self.leaves_neutral("trim"),
                "leaves_neutral_linear": self.leaves_neutral("linear"),
                "agreement": finite_or_none(self.agreement)}


@dataclass
class ConstantRadiusSweep(_Sweep):
    """Steering input against speed and lateral acceleration on one radius (ISO 4138, SAE J266).

    Attributes
    ----------
    radius : float
        R, m.
    reference_steering : float
        Steering input trimmed at :data:`REFERENCE_SPEED` on the same radius (the low-speed,
        "Ackermann" steering δ_0 or σ_0).
    end_speed : float or None
        Where the steady states end: the speed of the branch's fold or of the validity margin
        reaching zero, solved directly (``end_message`` says which) — where neither is found, the
        lowest speed found without a steady state by bisection. None if every speed had one.
    last_steady_speed : float or None
        The highest speed of the march that had a steady state, below the end (within 1/16 of a
        grid step of a directly solved end; the bisection's last good speed otherwise).

    Notes
    -----
    The understeer gradient d(steering)/da_y at constant R is exact: along the constant-radius
    trims, dw/dV = −(∂g/∂w)⁻¹ ∂g/∂V, and d(steering)/da_y = (d steering/dV)/(da_y/dV). The linear
    model gives steering = δ_0 (1 + K V²) = δ_0 + δ_0 K R a_y at constant radius (docs/design.md §6), so
    the trims measure K_trim = (d steering/da_y)/(R δ_0), on the static-margin scale
    SM_trim = K_trim (C Q_eff − S²)/(m C L) with the linear sums of the same trim.
    """

    radius: float = math.nan
    reference_steering: float = math.nan

    def to_dict(self) -> dict[str, Any]:
        data = self._base_dict()
        data.update({"kind": "constant_radius", "radius": self.radius,
                     "reference_steering": finite_or_none(self.reference_steering)})
        return data


@dataclass
class ConstantInputSweep(_Sweep):
    """Yaw-rate, curvature and radius gains against speed at a fixed steering input (thesis §4.4.1).

    Attributes
    ----------
    steering_input : float
        δ (rad) or σ held.
    reference_curvature_gain : float
        (1/R)/δ at :data:`REFERENCE_SPEED` of the speed input.
    end_speed : float or None
        Where the steady states end, as a speed *input* (wheel or mean track speed, m/s): the fold
        or the validity margin, solved directly — where neither is found, the lowest speed input
        found without a steady state by bisection. None if the whole range had one.
    last_steady_speed : float or None
        The highest speed input of the march with a steady state, below the end.
    end_vehicle_speed : float or None
        The vehicle speed of the last grid point with a steady state below it.

    Notes
    -----
    Gains: yaw rate r/δ (1/s), curvature (1/R)/δ (1/m), radius R/δ (m), per unit steering input.
    Linear model: (1/R)/δ = 1/(L_eq (1 + K V²)); K from the trims is measured locally as
    K_trim = κ_0 d(1/κ)/d(V²) with κ the curvature gain, κ_0 its low-speed value, and the
    derivative exact along the constant-input trims.
    """

    steering_input: float = math.nan
    reference_curvature_gain: float = math.nan
    end_vehicle_speed: float | None = None

    def gains(self) -> dict[str, np.ndarray]:
        """Arrays ``speed``, ``speed_input``, ``yaw_rate_gain``, ``curvature_gain``, ``radius_gain``."""
        s = self.steering_input
        return {"speed": self.column("speed"), "speed_input": self.column("mean_speed_input"),
                "yaw_rate_gain": self.column("yaw_rate") / s, "curvature_gain": self.column("curvature") / s,
                "radius_gain": self.column("radius") / s}

    def to_dict(self) -> dict[str, Any]:
        data = self._base_dict()
        gains = self.gains()
        data.update({"kind": "constant_input", "steering_input": self.steering_input,
                     "reference_curvature_gain": finite_or_none(self.reference_curvature_gain),
                     "end_vehicle_speed": finite_or_none(self.end_vehicle_speed),
                     "gains": {k: [finite_or_none(v) for v in values] for k, values in gains.items()}})
        return data
