"""The steering kinds: what the two inputs of a vehicle are and how the steering input is read.

Every vehicle has two inputs. For an Ackermann-steered vehicle they are the steer angle δ and
the wheel speed (one peripheral speed r_w ω for the drive); for a skid steerer the peripheral
speeds of the left and right side (tracks, or the wheels of a skid-steered wheeled vehicle). The
*handling inputs* are the same two numbers read as a steering input and a mean speed input:

================  ===============================  =======================================
kind              steering input                   mean speed input
================  ===============================  =======================================
``ackermann``     δ, rad (degrees at the CLI)      the wheel speed V_w, m/s
``skid``          σ = (V_R − V_L)/((V_R + V_L)/2)   (V_L + V_R)/2, m/s
================  ===============================  =======================================

One small object per kind (:data:`ACKERMANN`, :data:`SKID`) owns the names, the units, the
conversions between the vehicle's inputs and the handling inputs (written with arithmetic only,
so they work on CasADi symbols and NumPy arrays alike), the bounds of the steering input
(:meth:`SteeringKind.steering_limit`, :data:`SIGMA_LIMIT`), its kinematics — every contact's
wheel angle and peripheral speed from the two inputs (:meth:`SteeringKind.contact_inputs`, with
the Ackermann geometry :func:`ackermann_wheel_angles`) — and how a value is shown to a person.
Nothing else in the package compares a kind's name (``tests/test_architecture.py`` checks it):
code that differs by kind asks the kind.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
from numpy.typing import NDArray

from ..errors import SpecificationError
from ..typing import Expression, FloatArray, Quantity, Value
from ..units import ANGLE

#: The skid-steering input at which the inner side stands still (V_L = 0 in a left turn: σ = 2);
#: beyond it the inner side runs backwards, towards a pivot turn (σ → ∞). The bound of the
#: drivers' σ and of the equilibria's search.
SIGMA_LIMIT = 2.0
#: How far past :data:`SIGMA_LIMIT` a steady-state diagram traces the branch along σ: a quarter
#: into the inner side's reversing.
SIGMA_DIAGRAM = 1.25 * SIGMA_LIMIT


def ackermann_wheel_angles(steer_angle: Value, wheelbase: Value, track_width: Value,
                           ackermann: Value) -> tuple[Value, Value]:
    r"""Left and right road-wheel angles of a steered axle.

    Parameters
    ----------
    steer_angle : float or casadi symbol
        Steering input δ: the angle of a virtual wheel on the vehicle centre line of this axle
        (bicycle-model angle), rad, + to the left.
    wheelbase : float or casadi symbol
        Distance l from the Ackermann reference point (the mean position of the unsteered axles)
        to this axle, m, + if the axle is ahead of it.
    track_width : float or casadi symbol
        t, m.
    ackermann : float or casadi symbol
        Ackermann factor A, 0 (parallel steer) .. 1 (full Ackermann).

    Returns
    -------
    left, right
        Wheel angles δ_L, δ_R, rad.

    Notes
    -----
    Full Ackermann puts the normal of every wheel through one turn centre on the line of the
    reference point: :math:`\cot\delta_{L,R} = \cot\delta \mp t/(2l)`, written without the
    cotangent as :math:`\delta_{L,R} = \operatorname{atan2}(\sin\delta,\ \cos\delta \mp
    t\sin\delta/(2l))` so that it is smooth through δ = 0, right for axles behind the reference
    (l < 0) and mirror-exact, δ_L(−δ) = −δ_R(δ). Partial Ackermann blends linearly: δ_j = δ + A (δ_j^Ack − δ). The thesis
    is silent on the geometry (docs/design.md §2 decision).
    """
    s, c = ca.sin(steer_angle), ca.cos(steer_angle)
    offset = 0.5 * track_width * s / wheelbase
    full_left = ca.atan2(s, c - offset)
    full_right = ca.atan2(s, c + offset)
    left = steer_angle + ackermann * (full_left - steer_angle)
    right = steer_angle + ackermann * (full_right - steer_angle)
    return left, right


@dataclass(frozen=True)
class SteeringKind:
    """A steering kind (use :data:`ACKERMANN` or :data:`SKID`, or :func:`steering_kind`).

    Attributes
    ----------
    name : str
        ``"ackermann"`` or ``"skid"`` (the ``steering`` key of a vehicle file).
    symbol : str
        ``"δ"`` or ``"σ"``.
    quantity : str
        What the steering input is called in text.
    unit, display_unit : str
        SI unit of the steering input (Python API, JSON, CSV) and the unit a person sees.
    display_factor : float
        Display value per SI value (:data:`handling.units.ANGLE`'s 180/π for degrees, 1 for σ).
    option, step_option : str
        Command-line options that take the steering input in the display unit: the held input
        (``steer-angle``/``sigma``) and the step of a step steer (``step-angle``/``step-sigma``).
    point_turn : bool
        Whether the vehicle can turn on the spot (opposite side speeds).
    limits_wheel_slip : bool
        Whether a steady state that needs a wheel to spin or lock is outside the model's validity
        (Ackermann steering: such roots are power slides of the drive, not turns the steer angle
        holds; skid steerers slip their inner side by design, up to a pivot turn).
    steers_wheels : bool
        Whether the steering input is an angle of the wheels (Ackermann: the steer ratios of the
        axles, the published K and wheelbase of the linear model, a steer-angle validity bound
        and a driveline to choose) or a ratio of the sides' speeds (skid steering).
    column : str
        The steering input's name in CSV and JSON tables, with its SI unit where it has one.
    gain_unit : str
        What a gain is per: ``rad`` of δ, or a ``unit σ``.
    """

    name: str
    symbol: str
    quantity: str
    unit: str
    display_unit: str
    display_factor: float
    option: str
    step_option: str
    point_turn: bool
    limits_wheel_slip: bool
    steers_wheels: bool
    column: str
    gain_unit: str

    # -------------------------------------------------------------- the inputs
    def input_names(self, contact: str) -> tuple[str, str]:
        """Names of the vehicle's two inputs (for skid steering they depend on the contact)."""
        raise NotImplementedError

    def steering_input(self, first: Expression, second: Expression) -> Expression:
        """The steering input from the vehicle's two inputs (numbers, arrays or symbols)."""
        raise NotImplementedError

    def mean_speed_input(self, first: Expression, second: Expression) -> Expression:
        """The mean speed input from the vehicle's two inputs, m/s."""
        raise NotImplementedError

    def inputs(self, steering: Expression, mean: Expression) -> tuple[Expression, Expression]:
        """The vehicle's two inputs from a steering input and a mean speed input."""
        raise NotImplementedError

    def steering_residual(self, first: Value, second: Value, target: Value) -> Value:
        """A residual that is zero when the inputs hold the steering input ``target``.

        Notes
        -----
        Ackermann: δ − δ*. Skid: (V_R − V_L) − σ* (V_L + V_R)/2, i.e. σ's definition multiplied
        by the mean, so that it stays regular at a zero mean (a point turn).
        """
        raise NotImplementedError

    def handling_name(self, input_name: str) -> str:
        """The handling input an input of the vehicle *is*, where it is one (Ackermann:
        ``steer_angle`` is the steering input, ``wheel_speed`` the mean speed input); any other
        name is returned unchanged."""
        return input_name

    def beyond_limit(self, first: float | FloatArray, second: float | FloatArray,
                     max_steer_angle: float) -> np.bool_ | NDArray[np.bool_]:
        """Whether the inputs steer beyond the validity limit (an Ackermann steer angle larger
        than ``max_steer_angle``; skid steering has no such limit). Works on arrays."""
        raise NotImplementedError

    def margins(self, first: Value, second: Value, slips: Mapping[str, Value], max_steer_angle: float,
                max_wheel_slip: float) -> list[tuple[str, str | None, Value]]:
        """``[(reason, contact, margin), ...]``: the validity margins the steering kind sets on a
        steady state with inputs ``first``, ``second`` and longitudinal slips ``slips``
        (``{contact: s_x}``), each ≥ 0 inside validity (symbols or numbers).

        Notes
        -----
        Ackermann: δ_max ∓ δ (``steer_limit``) and s_max ∓ s_x of every contact (``wheel_spin``;
        docs/decisions.md D6 and D14). Skid steering: none (its side speeds are imposed).
        """
        return []

    def imposes_side_speeds(self, driveline: str | None) -> bool:
        """True where both sides' peripheral speeds are imposed by the inputs (skid steering,
        and a locked Ackermann drive): their slips then add yaw damping (docs/design.md §6)."""
        raise NotImplementedError

    def contact_inputs(self, first: Value, second: Value, positions: Sequence[Value], steered: tuple[int, ...],
                       track_width: Value, ackermann: Value | None = None,
                       split: ca.SX | None = None) -> tuple[list[Value], list[Value], Value | None]:
        """Every contact's wheel angle and peripheral speed from the vehicle's two inputs (front
        first, left first), and the drive's one wheel-speed input where it has one (else None).

        Parameters
        ----------
        first, second
            The vehicle's two inputs (symbols or numbers).
        positions : list
            Axle positions x_i, m.
        steered : tuple of int
            The steered axles (1-based).
        track_width, ackermann
            t, m, and the Ackermann share A (where wheels are steered).
        split : optional
            The open differentials' half speed differences d_i (V_w ∓ d_i per axle).
        """
        raise NotImplementedError

    def linear_steering(self, C: Value, S: Value, Q: Value, P: Value, Rk: Value, determinant: Value, mass: Value,
                        longitudinal: Value, track_width: Value) -> dict[str, Value]:
        """The linear model's steering terms of this kind (docs/design.md §6): the equivalent
        wheelbase L_eq (steering input per curvature at low speed) and the thesis's published K
        and L_eq where the kind has them (NaN otherwise); arithmetic only, so it works on floats,
        arrays and symbols.

        Notes
        -----
        Ackermann: L_eq = (C Q_eff − S²)/(C Rk − S P), published K = −mS/(CQ − S²) and
        L_eq = (CQ − S²)/(C Rk − S P). Skid: L_eq = (C Q_eff − S²)/(C C_x t/2).
        """
        raise NotImplementedError

    def steering_limit(self, max_steer_angle: float) -> float:
        """The largest steering input either way that a driver commands or a search tries: the
        steer-angle bound ``max_steer_angle`` (rad) of an Ackermann vehicle, :data:`SIGMA_LIMIT`
        of a skid steerer."""
        raise NotImplementedError

    def diagram_bound(self) -> float:
        """How far a steady-state diagram traces the branch along the steering input (an
        Ackermann branch ends at the steer-angle bound itself: no bound here)."""
        raise NotImplementedError

    # -------------------------------------------------------------- people
    def to_display(self, value: Quantity) -> Quantity:
        """SI -> the unit a person sees (degrees of δ, or σ itself)."""
        return value * self.display_factor

    def from_display(self, value: Quantity) -> Quantity:
        """The unit a person types -> SI."""
        return value / self.display_factor

    @property
    def label(self) -> str:
        """Axis or column label, e.g. ``steer angle δ [deg]``."""
        return f"{self.quantity} {self.symbol} [{self.display_unit}]"

    def format(self, value: float, digits: int = 4) -> str:
        """A value for text: ``2.254°`` or ``σ 0.06371``."""
        raise NotImplementedError

    def equation(self, value: float, digits: int = 4) -> str:
        """A value with its symbol: ``δ = 2.254°`` or ``σ = 0.06371``."""
        shown = f"{self.to_display(value):.{digits}g}"
        return f"{self.symbol} = {shown}{'°' if self.display_unit == 'deg' else ''}"

    def check_option(self, option: str, contact: str = "track") -> None:
        """Refuse a command-line steering option that belongs to the other kind.

        Raises
        ------
        SpecificationError
            Naming the option this kind takes instead.
        """
        other = SKID if self is ACKERMANN else ACKERMANN
        if option in (other.option, other.step_option):
            mine = self.option if option == other.option else self.step_option
            raise SpecificationError(
                f"--{option} is for {other.name}-steered vehicles ({other.quantity} {other.symbol} in "
                f"{other.display_unit}); this vehicle is {self.name}-steered: use --{mine} "
                f"({self.quantity} {self.symbol} in {self.display_unit})")


class _Ackermann(SteeringKind):
    def input_names(self, contact: str) -> tuple[str, str]:
        return ("steer_angle", "wheel_speed")

    def steering_input(self, first: Expression, second: Expression) -> Expression:
        return first

    def mean_speed_input(self, first: Expression, second: Expression) -> Expression:
        return second

    def inputs(self, steering: Expression, mean: Expression) -> tuple[Expression, Expression]:
        return steering, mean

    def steering_residual(self, first: Value, second: Value, target: Value) -> Value:
        return first - target

    def handling_name(self, input_name: str) -> str:
        return {"steer_angle": "steering_input", "wheel_speed": "mean_speed_input"}.get(input_name, input_name)

    def beyond_limit(self, first: float | FloatArray, second: float | FloatArray,
                     max_steer_angle: float) -> np.bool_ | NDArray[np.bool_]:
        return np.abs(first) > max_steer_angle

    def margins(self, first: Value, second: Value, slips: Mapping[str, Value], max_steer_angle: float,
                max_wheel_slip: float) -> list[tuple[str, str | None, Value]]:
        steer = first  # the steering input (steering_input) is the steer angle
        out: list[tuple[str, str | None, Value]] = [("steer_limit", None, max_steer_angle - steer),
                                                     ("steer_limit", None, max_steer_angle + steer)]
        for contact, slip in slips.items():
            out += [("wheel_spin", contact, max_wheel_slip - slip), ("wheel_spin", contact, max_wheel_slip + slip)]
        return out

    def imposes_side_speeds(self, driveline: str | None) -> bool:
        return driveline != "open"

    def contact_inputs(self, first: Value, second: Value, positions: Sequence[Value], steered: tuple[int, ...],
                       track_width: Value, ackermann: Value | None = None,
                       split: ca.SX | None = None) -> tuple[list[Value], list[Value], Value | None]:
        # δ of the first steered axle; the others about one turn centre on the unsteered axles'
        # mean position, tan δ_i = (l_i / l_1) tan δ; each split into left and right by the
        # Ackermann share (docs/decisions.md D5); every wheel at V_w, or V_w ∓ d_i when open
        steer, wheel_speed = first, second
        n = len(positions)
        reference = sum(positions[i] for i in range(n) if i + 1 not in steered) / (n - len(steered))
        base = positions[steered[0] - 1] - reference
        angles: list[Value] = []
        peripheral: list[Value] = []
        for i in range(n):
            if i + 1 in steered:
                wheelbase = positions[i] - reference
                axle_angle = ca.atan2(wheelbase / base * ca.sin(steer), ca.cos(steer))
                if ackermann is None:
                    raise TypeError("a steered axle needs the Ackermann share")
                left, right = ackermann_wheel_angles(axle_angle, wheelbase, track_width, ackermann)
            else:
                left = right = 0.0
            angles += [left, right]
            peripheral += [wheel_speed - split[i], wheel_speed + split[i]] if split is not None else [wheel_speed] * 2
        return angles, peripheral, wheel_speed

    def linear_steering(self, C: Value, S: Value, Q: Value, P: Value, Rk: Value, determinant: Value, mass: Value,
                        longitudinal: Value, track_width: Value) -> dict[str, Value]:
        published = C * Q - S * S
        steer_moment = C * Rk - S * P
        return {"stability_factor_published": -mass * S / published,
                "equivalent_wheelbase": determinant / steer_moment,
                "equivalent_wheelbase_published": published / steer_moment}

    def steering_limit(self, max_steer_angle: float) -> float:
        return max_steer_angle

    def diagram_bound(self) -> float:
        return math.inf

    def format(self, value: float, digits: int = 4) -> str:
        return f"{self.to_display(value):.{digits}g}°"


class _Skid(SteeringKind):
    def input_names(self, contact: str) -> tuple[str, str]:
        speed = "track_speed" if contact == "track" else "wheel_speed"
        return (f"{speed}_left", f"{speed}_right")

    def steering_input(self, first: Expression, second: Expression) -> Expression:
        return (second - first) / (0.5 * (first + second))

    def mean_speed_input(self, first: Expression, second: Expression) -> Expression:
        return 0.5 * (first + second)

    def inputs(self, steering: Expression, mean: Expression) -> tuple[Expression, Expression]:
        # sigma = (V_R - V_L)/((V_R + V_L)/2)  =>  V_L = V(1 - sigma/2), V_R = V(1 + sigma/2)
        return mean * (1 - 0.5 * steering), mean * (1 + 0.5 * steering)

    def steering_residual(self, first: Value, second: Value, target: Value) -> Value:
        return (second - first) - target * 0.5 * (first + second)

    def handling_name(self, input_name: str) -> str:
        return "steering_input" if input_name == "sigma" else input_name

    def beyond_limit(self, first: float | FloatArray, second: float | FloatArray,
                     max_steer_angle: float) -> np.bool_ | NDArray[np.bool_]:
        return np.zeros(np.shape(first), dtype=bool)

    def imposes_side_speeds(self, driveline: str | None) -> bool:
        return True

    def contact_inputs(self, first: Value, second: Value, positions: Sequence[Value], steered: tuple[int, ...],
                       track_width: Value, ackermann: Value | None = None,
                       split: ca.SX | None = None) -> tuple[list[Value], list[Value], Value | None]:
        # no wheel is steered: each side's contacts run at that side's peripheral speed
        n = len(positions)
        return [0.0] * (2 * n), [first, second] * n, None

    def linear_steering(self, C: Value, S: Value, Q: Value, P: Value, Rk: Value, determinant: Value, mass: Value,
                        longitudinal: Value, track_width: Value) -> dict[str, Value]:
        return {"stability_factor_published": math.nan,
                "equivalent_wheelbase": determinant / (C * longitudinal * track_width / 2),
                "equivalent_wheelbase_published": math.nan}

    def steering_limit(self, max_steer_angle: float) -> float:
        return SIGMA_LIMIT

    def diagram_bound(self) -> float:
        return SIGMA_DIAGRAM

    def format(self, value: float, digits: int = 4) -> str:
        return f"σ {value:.{digits}g}"


#: Ackermann steering: the inputs are the steer angle δ (rad; degrees at the CLI), the steering
#: input, and the wheel speed V_w.
ACKERMANN: SteeringKind = _Ackermann("ackermann", "δ", "steer angle", ANGLE.si, ANGLE.shown, ANGLE.factor,
                                     "steer-angle", "step-angle", point_turn=False, limits_wheel_slip=True,
                                     steers_wheels=True, column="steer_angle_rad", gain_unit="rad")
#: Skid steering: the inputs are the two sides' peripheral speeds V_L and V_R; the steering input
#: is σ = (V_R − V_L)/((V_R + V_L)/2).
SKID: SteeringKind = _Skid("skid", "σ", "skid-steering input", "-", "-", 1.0, "sigma", "step-sigma",
                           point_turn=True, limits_wheel_slip=False, steers_wheels=False, column="sigma",
                           gain_unit="unit sigma")

#: The kinds by their vehicle-file name.
STEERING_KINDS: dict[str, SteeringKind] = {kind.name: kind for kind in (SKID, ACKERMANN)}


def steering_kind(name: str) -> SteeringKind:
    """The kind for a vehicle file's ``steering`` value."""
    try:
        return STEERING_KINDS[name]
    except KeyError:
        raise SpecificationError(f"unknown steering kind {name!r}; one of {', '.join(STEERING_KINDS)}") from None
