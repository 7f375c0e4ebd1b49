"""The linear n-axle handling model (docs/design.md §6), one for the whole package.

:class:`LinearCriteria` holds the axle stiffnesses of a vehicle and evaluates every linear
formula on them: the sums C, S, Q, P, Rk, Bayar's S and the static margin −S/(C L) with its
classification, the stability factor K (with the yaw damping of imposed side speeds, and the
published form), K_skid, the equivalent wheelbase, the characteristic or critical speed, and the
steady-state steering input and sideslip per unit curvature. Built from the numeric stiffnesses
at a trim (:mod:`handling.stability`) it gives the linear criteria there; built from the static
loads and the force law's small-slip stiffness (:meth:`LinearCriteria.static`) it gives the trim
solver its first guess.

The neutral band
----------------
Every classification uses one dimensionless number, the *static margin* SM = −S/(C·L): the
distance of the neutral-steer point behind the CG as a fraction of the contact span L (S/C is
the neutral-steer point's position; docs/design.md §6). SM > 0 understeer, SM < 0 oversteer.
"Neutral" means |SM| ≤ tolerance, default :data:`NEUTRAL_TOLERANCE` = 0.005 (the neutral-steer
point within 0.5 % of the span of the CG, 2 cm on the 3.9-m hull), an option of every function.
A trim-based (non-linear) understeer gradient is put on the same scale through the exact linear
identity SM = K (C Q_eff − S²)/(m C L), with K measured from the trims.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from collections.abc import Sequence
from typing import Any, SupportsFloat

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecificationError
from ..typing import FloatArray, Value
from ..vehicle import SteeringKind, Vehicle, per_axle, steering_kind
from . import physics
from .force_laws import LAWS, law_parameters

#: Default half-width of the neutral band of the static margin −S/(C·L) (dimensionless).
NEUTRAL_TOLERANCE = 0.005

#: The three classifications :func:`classify` returns.
UNDERSTEER, NEUTRAL, OVERSTEER = "understeer", "neutral", "oversteer"


def classify(static_margin: float, tolerance: float = NEUTRAL_TOLERANCE) -> str:
    """Understeer / neutral / oversteer from the static margin SM = −S/(C·L).

    Parameters
    ----------
    static_margin : float
        −S/(C·L), dimensionless.
    tolerance : float
        Half-width of the neutral band (≥ 0); 0 gives the exact sign test of the thesis.

    Notes
    -----
    Bayar's criterion for any number of axles (thesis §3.5; docs/design.md §6): understeer ⇔ S < 0
    ⇔ Σ_front x_i C_i < Σ_rear ``|x_i|`` C_i, with a neutral band ``|S|/(C·L)`` ≤ tolerance.
    """
    if not tolerance >= 0:
        raise SpecificationError(f"the neutral-band tolerance must be >= 0, got {tolerance!r}")
    if not math.isfinite(static_margin):
        return "undefined"
    if static_margin > tolerance:
        return UNDERSTEER
    if static_margin < -tolerance:
        return OVERSTEER
    return NEUTRAL


def speed_limit(stability_factor: float) -> tuple[str, float]:
    """Characteristic (K > 0) or critical (K < 0) speed, m/s: ``sqrt(1/|K|)``.

    Notes
    -----
    From r/δ = (V/L_eq)/(1 + K V²) (docs/design.md §6): an understeerer's yaw-rate gain peaks at the
    characteristic speed 1/sqrt(K); an oversteerer's gain grows without bound towards the
    critical speed 1/sqrt(−K), above which the linear model is unstable. K = 0 (neutral): inf.
    """
    if not math.isfinite(stability_factor):
        return "undefined", math.nan
    if stability_factor > 0:
        return "characteristic", 1.0 / math.sqrt(stability_factor)
    if stability_factor < 0:
        return "critical", 1.0 / math.sqrt(-stability_factor)
    return "none (neutral)", math.inf


#: The quantities :func:`linear_relations` gives, in order.
LINEAR_QUANTITIES = ("C", "S", "Q", "P", "Rk", "Q_eff", "static_margin", "stability_factor",
                     "stability_factor_published", "equivalent_wheelbase", "equivalent_wheelbase_published")


def linear_relations(cornering: Sequence[Value], positions: Sequence[Value], steer_ratios: Sequence[Value],
                     longitudinal: Value, mass: Value, track_width: Value, span: Value, imposed_side_speeds: bool,
                     kind: SteeringKind) -> dict[str, Any]:
    """The linear n-axle sums and criteria from the axle stiffnesses (docs/design.md §6).

    Written with arithmetic only, so that the same relations work on floats, on NumPy arrays (one
    value per operating point) and on CasADi symbols (the compiled stability outputs of sweeps).

    Parameters
    ----------
    cornering, positions, steer_ratios : sequences of one entry per axle
        C_i (N/rad), x_i (m, + forward), k_i = ∂δ_i/∂δ (zeros for skid steering).
    longitudinal : float or array
        C_x of one side, N per unit slip.
    mass, track_width, span : float or array
        m, t, L = x_1 − x_n.
    imposed_side_speeds : bool
        The sides' peripheral speeds are imposed (skid steering, a locked Ackermann drive).
    kind : SteeringKind
        Its linear steering terms (:meth:`~handling.vehicle.SteeringKind.linear_steering`):
        Ackermann the published K and the wheelbase from the steer moment; skid steering the
        skid-steering wheelbase (the ``_published`` entries are then nan).

    Notes
    -----
    C = ΣC_i, S = ΣC_i x_i, Q = ΣC_i x_i², P = ΣC_i k_i, Rk = ΣC_i k_i x_i, CQ − S² =
    Σ_{i<j} C_i C_j (x_i − x_j)² > 0; Q_eff = Q + C_x t²/2 with imposed side speeds (else Q);
    K = −mS/(C Q_eff − S²) (thesis 2.1 for two axles, 3.39 for four; K_skid of 3.62 for skid
    steering); static margin −S/(C L); Ackermann L_eq = (C Q_eff − S²)/(C Rk − S P), published
    K = −mS/(CQ − S²); skid L_eq = (C Q_eff − S²)/(C C_x t/2).
    """
    C = sum(cornering)
    S = sum(c * x for c, x in zip(cornering, positions))
    Q = sum(c * x * x for c, x in zip(cornering, positions))
    P = sum(c * k for c, k in zip(cornering, steer_ratios))
    Rk = sum(c * k * x for c, k, x in zip(cornering, steer_ratios, positions))
    Q_eff = Q + (longitudinal * track_width * track_width / 2 if imposed_side_speeds else 0.0)
    determinant = C * Q_eff - S * S
    values = {"C": C, "S": S, "Q": Q, "P": P, "Rk": Rk, "Q_eff": Q_eff, "static_margin": -S / (C * span),
              "stability_factor": -mass * S / determinant}
    values.update(kind.linear_steering(C, S, Q, P, Rk, determinant, mass, longitudinal, track_width))
    return values


def classify_many(static_margin: ArrayLike, tolerance: float = NEUTRAL_TOLERANCE) -> NDArray[np.str_]:
    """:func:`classify` of every entry of an array of static margins (the same rule)."""
    classify(0.0, tolerance)  # validates the tolerance
    margin = np.asarray(static_margin, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.select([~np.isfinite(margin), margin > tolerance, margin < -tolerance],
                         ["undefined", UNDERSTEER, OVERSTEER], NEUTRAL).astype(object)


@dataclass
class LinearCriteria:
    """The linear n-axle references for one set of axle stiffnesses (docs/design.md §6).

    Attributes
    ----------
    steering : {"ackermann", "skid"}
    mass, track_width, span : float
        m (kg), t (m), L = x_1 − x_n (m).
    positions : numpy.ndarray
        x_i, m, + forward.
    cornering_stiffness : numpy.ndarray
        C_i per axle, N/rad (> 0).
    steer_ratios : numpy.ndarray
        k_i = ∂δ_i/∂δ (Ackermann; zeros for skid steering).
    longitudinal_stiffness : float
        C_x of one side (mean of the two sides), N per unit slip.
    C, S, Q, P, Rk : float
        ΣC_i, ΣC_i x_i, ΣC_i x_i², ΣC_i k_i, ΣC_i k_i x_i.
    imposed_side_speeds : bool
        True where the two sides' peripheral speeds are imposed (skid steering and a locked
        Ackermann drive); False for open differentials, whose wheel speeds are free.
    resistance_slip : float
        The drive slip against rolling resistance at low speed, f_r m g/(2 C_x) (set by
        :meth:`static`, the first guess of the trim; 0 otherwise).
    Q_eff : float
        Q + C_x t²/2 with imposed side speeds (the yaw damping they add, docs/design.md §6), else Q.
    static_margin : float
        −S/(C·L).
    classification : str
        :func:`classify` of the static margin with :attr:`tolerance`.
    stability_factor : float
        K = −mS/(C Q_eff − S²), s²/m² — for skid steering this is K_skid
        = −mS/(CQ − S² + C C_x t²/2).
    stability_factor_published : float or None
        Ackermann only: K = −mS/(CQ − S²), the thesis's (2.1), (3.39) form without the drive's
        yaw damping.
    equivalent_wheelbase : float
        L_eq, m: Ackermann (C Q_eff − S²)/(C Rk − S P); skid (C Q_eff − S²)/(C C_x t/2), so that
        the yaw-rate gain per unit steering input is (V/L_eq)/(1 + K V²) for both.
    equivalent_wheelbase_published : float or None
        Ackermann, with Q instead of Q_eff.
    speed_kind, speed : str, float
        See :func:`speed_limit` (of :attr:`stability_factor`).
    """

    steering: str
    mass: float
    track_width: float
    span: float
    positions: np.ndarray
    cornering_stiffness: np.ndarray
    steer_ratios: np.ndarray
    longitudinal_stiffness: float
    tolerance: float = NEUTRAL_TOLERANCE
    imposed_side_speeds: bool = True
    resistance_slip: float = 0.0
    C: float = field(init=False)
    S: float = field(init=False)
    Q: float = field(init=False)
    P: float = field(init=False)
    Rk: float = field(init=False)
    Q_eff: float = field(init=False)
    static_margin: float = field(init=False)
    classification: str = field(init=False)
    stability_factor: float = field(init=False)
    stability_factor_published: float | None = field(init=False)
    equivalent_wheelbase: float = field(init=False)
    equivalent_wheelbase_published: float | None = field(init=False)
    speed_kind: str = field(init=False)
    speed: float = field(init=False)

    def __post_init__(self) -> None:
        """Evaluate the formulas.

        Notes
        -----
        docs/design.md §6: C = ΣC_i, S = ΣC_i x_i, Q = ΣC_i x_i², P = ΣC_i k_i, Rk = ΣC_i k_i x_i,
        CQ − S² = Σ_{i<j} C_i C_j (x_i − x_j)² > 0; K = −mS/(CQ − S²) (thesis 2.1 for two
        axles, 3.39 for four); K_skid = −mS/(CQ − S² + C C_x t²/2) (3.62); Q_eff = Q + C_x t²/2.
        """
        x = self.positions = np.asarray(self.positions, dtype=float)
        c = self.cornering_stiffness = np.asarray(self.cornering_stiffness, dtype=float)
        k = self.steer_ratios = np.asarray(self.steer_ratios, dtype=float)
        if not (x.shape == c.shape == k.shape):
            raise SpecificationError("positions, cornering stiffnesses and steer ratios need one value per axle")
        kind = steering_kind(self.steering)
        values = linear_relations([float(v) for v in c], [float(v) for v in x], [float(v) for v in k],
                                  float(self.longitudinal_stiffness), self.mass,
                                  self.track_width, self.span, self.imposed_side_speeds, kind)
        for name, value in values.items():
            setattr(self, name, float(value))
        if not kind.steers_wheels:
            self.stability_factor_published = self.equivalent_wheelbase_published = None
        self.classification = classify(self.static_margin, self.tolerance)
        self.speed_kind, self.speed = speed_limit(self.stability_factor)

    @classmethod
    def static(cls, vehicle: Vehicle, tolerance: float = NEUTRAL_TOLERANCE) -> "LinearCriteria":
        """The linear model at the static loads, with the force law's small-slip stiffnesses.

        Notes
        -----
        Static wheel loads of the rigid body on its springs with the grade (thesis 3.27, the
        same relation as the model graph, :func:`~handling.model.physics.heave_pitch_loads`);
        per wheel the lateral and longitudinal stiffness k_y F_z, k_x F_z of the law at zero
        slip (the flexible pad: peak·E·μ·F_z, docs/design.md §6); C_i = 2 k_y F_z,i per axle,
        C_x = Σ_i k_x F_z,i per side; steer ratios k_i = l_i/l_1 of the Ackermann geometry.
        """
        n = vehicle.axle_count
        g, m = vehicle.environment.gravity, vehicle.hull.mass
        x = np.array(vehicle.axles.positions)
        springs = per_axle(vehicle.axles.suspension_stiffness, n)
        grade = vehicle.environment.grade
        moment = physics.pitch_moment(m, vehicle.hull.cg_height, 0.0, 0.0, g, grade)
        normal = float(physics.normal_weight(m, g, grade, vehicle.environment.cross_slope))
        wheel = np.array([float(v) for v in physics.heave_pitch_loads(normal, moment, list(x), list(springs))])
        law = LAWS[vehicle.ground.law]
        per_unit = np.array([law.stiffness(law_parameters(vehicle, i)) for i in range(n)])
        ratios = np.zeros(n)
        if vehicle.axles.steered:
            reference = vehicle.axles.steering_reference
            base = x[vehicle.axles.steered[0] - 1] - reference
            for i in vehicle.axles.steered:
                ratios[i - 1] = (x[i - 1] - reference) / base
        side = float((per_unit[:, 0] * wheel).sum())
        return cls(vehicle.steering, m, vehicle.hull.track_width, vehicle.axles.span, x, 2 * per_unit[:, 1] * wheel,
                   ratios, side, tolerance, vehicle.steering_kind.imposes_side_speeds(vehicle.driveline),
                   resistance_slip=vehicle.ground.rolling_resistance * m * g / (2 * side))

    def steering_per_curvature(self, speed: ArrayLike) -> FloatArray:
        """Steady-state steering input per unit curvature, L_eq (1 + K V²) (rad·m or σ·m).

        Notes
        -----
        From the linear force and moment balances (docs/design.md §6): Ackermann,
        P δ − C β = (m V² + S) κ and Rk δ − S β = Q_eff κ give δ/κ = (C Q_eff − S² − m S V²)/(C Rk − S P);
        skid steering, with the side slips' yaw moment C_x t (σ − t κ)/2,
        σ/κ = t + 2 (Q + S β/κ)/(C_x t) — both L_eq (1 + K V²). Works on arrays of speeds.
        """
        speed = np.asarray(speed, dtype=float)
        return self.equivalent_wheelbase * (1.0 + self.stability_factor * speed ** 2)

    def sideslip_per_curvature(self, speed: ArrayLike) -> FloatArray:
        """Steady-state sideslip per unit curvature, β/κ = (P (δ/κ) − m V² − S)/C, rad·m."""
        speed = np.asarray(speed, dtype=float)
        return (self.P * self.steering_per_curvature(speed) - self.mass * speed ** 2 - self.S) / self.C

    @property
    def drive_slip(self) -> float:
        """Longitudinal slip that drives against the rolling resistance at low speed,
        f_r m g/(2 C_x) — set by :meth:`static` (0 for stiffnesses measured at a trim)."""
        return self.resistance_slip

    @property
    def neutral_steer_point(self) -> float:
        """x of the neutral-steer point, S/C, m (+ ahead of the CG: oversteer)."""
        return self.S / self.C

    def yaw_rate_gain(self, speed: float) -> float:
        """Linear r per unit steering input, (V/L_eq)/(1 + K V²), 1/s."""
        return speed / self.equivalent_wheelbase / (1.0 + self.stability_factor * speed ** 2)

    def to_dict(self) -> dict[str, Any]:
        return {
            "cornering_stiffness": self.cornering_stiffness.tolist(), "positions": self.positions.tolist(),
            "steer_ratios": self.steer_ratios.tolist(), "longitudinal_stiffness": self.longitudinal_stiffness,
            "C": self.C, "S": self.S, "Q": self.Q, "Q_eff": self.Q_eff, "P": self.P, "Rk": self.Rk,
            "static_margin": self.static_margin, "neutral_steer_point": self.neutral_steer_point,
            "classification": self.classification, "tolerance": self.tolerance,
            "stability_factor": finite_or_none(self.stability_factor),
            "stability_factor_published": finite_or_none(self.stability_factor_published),
            "equivalent_wheelbase": finite_or_none(self.equivalent_wheelbase),
            "equivalent_wheelbase_published": finite_or_none(self.equivalent_wheelbase_published),
            "speed_kind": self.speed_kind, "speed": finite_or_none(self.speed),
        }


def finite_or_none(value: SupportsFloat | None) -> float | None:
    """``value`` as a float, or None where it is missing or not finite (for JSON)."""
    if value is None:
        return None
    value = float(value)
    return value if math.isfinite(value) else None
