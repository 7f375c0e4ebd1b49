"""Frequency response of the handling about a steady state (ISO 7401, the sinusoidal input): gain
and phase of the yaw rate, lateral acceleration, sideslip and roll angle per unit steering input,
from the exact linearisation at the trim, and the characteristic values a vehicle is compared by.

:func:`frequency_response` trims the vehicle (``radius = inf`` for straight running, the ISO 7401
case), linearises it there (:func:`handling.model.linearise.linearise`: the exact A, B, C, D with
every part's states — the drive's speeds, the roll, the contacts' force lag where the vehicle has
them) and evaluates G(jω) = C (jωI − A)⁻¹ b + d along the steering input's direction in the
inputs at a constant mean speed input (the steer angle of an Ackermann vehicle; the sides' speeds
apart by σ V̄ of a skid steerer).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from collections.abc import Mapping

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecificationError
from ..model import Linearisation, VehicleModel
from ..model.linearise import linearise
from ..model.linear import finite_or_none
from ..trim import Trimmer, TrimResult
from ..typing import FloatArray
from ..units import to_shown, to_si
from ..vehicle.files import VehicleLike

#: The responses of a frequency response, as outputs of the model (``roll_angle`` where it has one).
RESPONSES = ("yaw_rate", "lateral_acceleration", "sideslip", "roll_angle")
#: The default frequency range, Hz (ISO 7401: at least 0.1–2 Hz; the handling's resonances lie within).
DEFAULT_FREQUENCIES = (0.05, 5.0)
#: Points of the default logarithmic grid.
DEFAULT_POINTS = 121
#: The least peak ratio |G|max/|G(0)| that is a resonance (1 % above the steady state)
RESONANCE = 1.01


@dataclass
class Response:
    """One output's response to the steering input.

    Attributes
    ----------
    name : str
    gain, phase_deg : numpy.ndarray
        |G(j2πf)| (the output's SI unit per unit of steering input) and arg G in degrees, unwrapped
        from the steady-state phase (0 or ±180°).
    steady_state_gain : float
        G(0), signed.
    resonance_frequency, peak_ratio : float
        Where |G| is largest over the range, Hz, and that gain over |G(0)| (NaN for no peak at least
        :data:`RESONANCE` above the steady state: a response that only falls).
    bandwidth : float
        The lowest frequency at which |G| has fallen to |G(0)|/√2 (−3 dB), Hz; NaN if it stays above.
    phase_1hz_deg, time_lag_1hz : float
        The phase at 1 Hz relative to the steady state's, degrees, and the equivalent time lag
        −phase/(360° × 1 Hz), s (ISO 7401's phase lag at 1 Hz).
    """

    name: str
    gain: np.ndarray
    phase_deg: np.ndarray
    steady_state_gain: float
    resonance_frequency: float
    peak_ratio: float
    bandwidth: float
    phase_1hz_deg: float
    time_lag_1hz: float

    def to_dict(self) -> dict[str, Any]:
        return {"gain": [finite_or_none(v) for v in self.gain], "phase_deg": [finite_or_none(v) for v in self.phase_deg],
                **{key: finite_or_none(getattr(self, key)) for key in (
                    "steady_state_gain", "resonance_frequency", "peak_ratio", "bandwidth", "phase_1hz_deg",
                    "time_lag_1hz")}}


@dataclass
class FrequencyResponse:
    """The frequency response of one vehicle at one steady state (see the module docstring).

    Attributes
    ----------
    success : bool
    message : str
    vehicle, steering : str
    spec : dict
        The steady state asked for.
    frequency_hz : numpy.ndarray
    responses : dict
        ``{name: Response}`` of :data:`RESPONSES` the model has.
    steering_unit : str
        ``rad`` (δ) or ``-`` (σ): the gains are per unit of it.
    yaw_to_lateral_lag : float
        The lateral acceleration's time lag at 1 Hz less the yaw rate's, s.
    trim : TrimResult or None
    """

    success: bool
    message: str
    vehicle: str
    steering: str
    spec: dict
    frequency_hz: np.ndarray = field(default_factory=lambda: np.zeros(0))
    responses: dict = field(default_factory=dict)
    steering_unit: str = ""
    yaw_to_lateral_lag: float = math.nan
    trim: TrimResult | None = None

    def to_dict(self) -> dict[str, Any]:
        return {"vehicle": self.vehicle, "steering": self.steering, "success": self.success, "message": self.message,
                "spec": {k: finite_or_none(v) for k, v in self.spec.items()}, "steering_unit": self.steering_unit,
                "frequency_hz": [float(f) for f in self.frequency_hz],
                "responses": {name: r.to_dict() for name, r in self.responses.items()},
                "yaw_to_lateral_lag": finite_or_none(self.yaw_to_lateral_lag)}


def frequency_grid(low: float = DEFAULT_FREQUENCIES[0], high: float = DEFAULT_FREQUENCIES[1],
                   points: int = DEFAULT_POINTS) -> np.ndarray:
    """A logarithmic grid of ``points`` frequencies from ``low`` to ``high``, Hz, with 1 Hz on it
    when it lies inside (for the phase lag at 1 Hz)."""
    if not (math.isfinite(low) and math.isfinite(high) and 0 < low < high):
        raise SpecificationError(f"the frequency range must be 0 < low < high (Hz), got {low:g} to {high:g}")
    if not 2 <= points <= 100_000:
        raise SpecificationError(f"the frequency grid needs 2 to 100000 points, got {points}")
    grid = np.geomspace(low, high, points)
    return np.unique(np.append(grid, 1.0)) if low < 1.0 < high else grid


def steering_direction(model: VehicleModel, inputs: FloatArray) -> FloatArray:
    """d(inputs)/d(steering input) at the inputs, the mean speed input held (exact, CasADi)."""
    kind = model.steering

    def build() -> ca.Function:
        steering, mean = ca.SX.sym("steering"), ca.SX.sym("mean")
        return ca.Function("steering_direction", [steering, mean],
                           [ca.jacobian(ca.vertcat(*kind.inputs(steering, mean)), steering)])

    direction = model.function(("steering_direction",), build)
    value = kind.steering_input(*inputs), kind.mean_speed_input(*inputs)
    return np.array(direction(float(value[0]), float(value[1]))).ravel()


def transfer(lin: Linearisation, direction: FloatArray, rows: Mapping[str, tuple[str, int]],
             frequency_hz: FloatArray) -> dict[str, NDArray[np.complex128]]:
    """G(j2πf) of every row of ``rows`` (name -> ("state" or "output", index)), complex arrays."""
    b = lin.B @ direction
    d = lin.D @ direction
    n = lin.A.shape[0]
    out = {name: np.empty(frequency_hz.size, dtype=complex) for name in rows}
    for k, f in enumerate(frequency_hz):
        x = np.linalg.solve(2j * math.pi * f * np.eye(n) - lin.A, b)
        for name, (kind, i) in rows.items():
            out[name][k] = x[i] if kind == "state" else lin.C[i] @ x + d[i]
    return out


def _static(lin: Linearisation, direction: FloatArray, kind: str, i: int) -> float:
    x = -np.linalg.solve(lin.A, lin.B @ direction)
    return float(x[i] if kind == "state" else lin.C[i] @ x + lin.D[i] @ direction)


def characteristics(name: str, frequency_hz: np.ndarray, values: np.ndarray, static: float) -> Response:
    """The characteristic values of one response (:class:`Response`)."""
    gain = np.abs(values)
    reference = 0.0 if static >= 0 else to_shown("phase", math.pi)
    phase = to_shown("phase", np.unwrap(np.angle(values * (1.0 if static >= 0 else -1.0)))) + reference
    phase -= 360.0 * round((phase[0] - reference) / 360.0)
    top = int(np.argmax(gain))
    steady = abs(static)
    peak = gain[top] / steady if steady > 0 else math.inf
    resonance = float(frequency_hz[top]) if top > 0 and peak > RESONANCE else math.nan
    below = np.flatnonzero(gain < steady / math.sqrt(2.0))
    bandwidth = math.nan
    if below.size and below[0] > 0:
        k = below[0]  # interpolate the −3 dB crossing in log frequency
        f0, f1, g0, g1 = np.log(frequency_hz[k - 1]), np.log(frequency_hz[k]), gain[k - 1], gain[k]
        bandwidth = float(np.exp(f0 + (steady / math.sqrt(2.0) - g0) * (f1 - f0) / (g1 - g0)))
    at_1hz = np.flatnonzero(np.isclose(frequency_hz, 1.0, rtol=1e-12))
    phase_1hz = float(phase[at_1hz[0]] - reference) if at_1hz.size else math.nan
    return Response(name, gain, phase, static, resonance, float(peak) if math.isfinite(resonance) else math.nan,
                    bandwidth, phase_1hz, -phase_1hz / 360.0 if math.isfinite(phase_1hz) else math.nan)


def frequency_response(vehicle: VehicleLike, *, radius: float = math.inf, speed: float,
                       frequency_hz: ArrayLike | None = None, trimmer: Trimmer | None = None) -> FrequencyResponse:
    """The frequency response of ``vehicle`` about its steady state on ``radius`` at ``speed``.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    radius : float
        m (+ left; ``inf``: straight running, the ISO 7401 case).
    speed : float
        m/s.
    frequency_hz : array_like, optional
        Default :func:`frequency_grid` (0.05–5 Hz, logarithmic).
    trimmer : Trimmer, optional
        A trimmer of the vehicle to reuse.

    Returns
    -------
    FrequencyResponse
        ``success`` False with the trim's message when there is no steady state.

    Notes
    -----
    G(s) = C (sI − A)⁻¹ b + d with b = B e, d = D e, e = ∂(inputs)/∂(steering input) at the mean
    speed input held; A, B, C, D the exact Jacobians of the model at the trim (every part's states
    included). The gains are per unit of the steering input (rad of δ, or σ); the steady-state gains
    G(0) = −C A⁻¹ b + d are those of the constant-input sweep's yaw-rate gain (r/δ, r/σ).
    """
    trimmer = trimmer or Trimmer(vehicle)
    frequency_hz = frequency_grid() if frequency_hz is None else np.asarray(frequency_hz, dtype=float).ravel()
    if frequency_hz.size < 2 or not np.all(np.isfinite(frequency_hz)) or np.any(frequency_hz <= 0) \
            or np.any(np.diff(frequency_hz) <= 0):
        raise SpecificationError("frequencies must be at least two finite, strictly increasing values > 0 Hz")
    model = trimmer.model
    spec = {"radius": float(radius), "speed": float(speed)}
    result = trimmer.solve(radius=radius, speed=speed)
    name, steering = trimmer.vehicle.name, trimmer.vehicle.steering
    if not result.success:
        return FrequencyResponse(False, result.message, name, steering, spec, trim=result)
    lin = linearise(model, result.x, result.u, trimmer.p)
    direction = steering_direction(model, result.u)
    rows = {}
    for response in RESPONSES:
        state = "r" if response == "yaw_rate" else response
        if state in lin.state_names:
            rows[response] = ("state", lin.state_names.index(state))
        elif response in lin.output_names:
            rows[response] = ("output", lin.output_names.index(response))
    values = transfer(lin, direction, rows, frequency_hz)
    responses = {key: characteristics(key, frequency_hz, values[key], _static(lin, direction, *rows[key]))
                 for key in rows}
    lag = responses["lateral_acceleration"].time_lag_1hz - responses["yaw_rate"].time_lag_1hz
    where = "straight running" if math.isinf(radius) else f"R = {radius:g} m"
    message = (f"frequency response at {where}, V = {speed:g} m/s, {frequency_hz[0]:g}–{frequency_hz[-1]:g} Hz, "
               f"from the exact linearisation ({len(lin.state_names)} states)")
    return FrequencyResponse(True, message, name, steering, spec, frequency_hz, responses, model.steering.unit, lag,
                             trim=result)


def shown_gain(name: str, steering_unit: str) -> tuple[float, str]:
    """The factor and the unit a person reads a response's gain in (per degree of steer angle, or per
    unit σ; the yaw rate in deg/s, angles in degrees)."""
    per = "deg" if steering_unit == "rad" else "-"
    factor = 1.0 if per == "-" else to_si("steer_angle", 1.0)  # per degree of steer angle
    unit = {"yaw_rate": "deg/s", "lateral_acceleration": "m/s^2", "sideslip": "deg", "roll_angle": "deg"}[name]
    return factor * to_shown(name, 1.0), f"{unit}/{per}" if per != "-" else f"{unit} per unit σ"


__all__ = ["DEFAULT_FREQUENCIES", "RESPONSES", "FrequencyResponse", "Response", "characteristics", "frequency_grid",
           "frequency_response", "shown_gain", "steering_direction", "transfer"]
