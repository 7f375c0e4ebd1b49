"""Step-response metrics of a simulated signal (ISO 7401)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..typing import FloatArray


def step_response_metrics(t: ArrayLike, y: ArrayLike, reference_time: float, input_change: float, *,
                          start: float | None = None, settle_window: float = 1.0,
                          corners: tuple[float, ...] = ()) -> dict[str, float]:
    """Step-response metrics of a signal, ISO 7401 style.

    Parameters
    ----------
    t, y : array_like
        Time (s) and response samples.
    reference_time : float
        The 50 % point of the input change, s; times are measured from it.
    input_change : float
        The size of the input step (for the gain).
    start : float, optional
        Start of the input change: the initial value y_0 is the last sample *before* it (an ideal
        step makes some responses — the lateral acceleration — jump at that very instant, so the
        sample at ``start`` already holds part of the change); default ``reference_time``.
    settle_window : float
        The steady-state value y_ss is the mean of y over the last ``settle_window`` s.
    corners : tuple of float
        Times where the input kinks (the start and end of a ramp): a peak there is a corner of
        the response, taken as the sample, not refined by a parabola.

    Returns
    -------
    dict
        ``initial``, ``steady_state`` (y_0, y_ss), ``gain`` ((y_ss − y_0)/Δinput),
        ``response_time`` (t_ref to 90 % of the change), ``rise_time`` (10 % to 90 %),
        ``time_to_63_percent`` (t_ref to 63.2 %: the time constant of a first-order lag),
        ``peak_response_time`` (t_ref to the peak; NaN if the response does not overshoot),
        ``peak`` (peak value), ``overshoot`` ((peak − y_ss)/(y_ss − y_0), ≥ 0) and
        ``settled`` (1.0 if y changed by less than 1 % of the change over the final window) and
        ``reasons``: for a time metric that is NaN because the response has no lag — it jumps with
        the input, or crosses a level before the input's 50 % point — why (:func:`_honest`).

    Notes
    -----
    ISO 7401:2011 §9 (lateral transient response, step input): response time to 90 % of the
    steady-state value, peak response time, overshoot of the yaw rate and lateral
    acceleration, and steady-state gain. Crossing times are interpolated linearly between
    samples, the peak by the parabola through the highest sample and its neighbours. A peak
    counts as an overshoot if it exceeds the steady state by more than 0.1 % of the change.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    start = reference_time if start is None else start
    before = t < start
    initial = float(y[before][-1]) if before.any() else float(y[0])
    final = t >= t[-1] - settle_window
    steady = float(np.mean(y[final]))
    change = steady - initial
    nan = math.nan
    result = {"initial": initial, "steady_state": steady, "gain": change / input_change if input_change else nan,
              "response_time": nan, "rise_time": nan, "time_to_63_percent": nan, "peak_response_time": nan,
              "peak": nan, "overshoot": nan, "settled": nan}
    if not np.isfinite(change) or change == 0:
        return result
    after = t >= start
    ta, fraction = t[after], (y[after] - initial) / change

    def crossing(level: float) -> float:
        above = np.where(fraction >= level)[0]
        if not above.size:
            return nan
        k = int(above[0])
        if k == 0:
            return float(ta[0])
        f0, f1 = fraction[k - 1], fraction[k]
        return float(ta[k - 1] + (level - f0) / (f1 - f0) * (ta[k] - ta[k - 1]))

    t10, t63, t90 = crossing(0.1), crossing(1.0 - math.exp(-1.0)), crossing(0.9)
    k_peak = int(np.argmax(fraction))
    at_corner = any(abs(ta[k_peak] - corner) <= 1e-9 * max(1.0, abs(corner)) for corner in corners)
    peak_time, peak_fraction = (float(ta[k_peak]), float(fraction[k_peak])) if at_corner else _peak(ta, fraction, k_peak)
    result.update({"response_time": t90 - reference_time, "rise_time": t90 - t10,
                   "time_to_63_percent": t63 - reference_time, "peak": initial + peak_fraction * change})
    if peak_fraction > 1.001:
        result["overshoot"] = peak_fraction - 1.0
        result["peak_response_time"] = peak_time - reference_time
    else:
        result["overshoot"] = 0.0
    window = y[final]
    result["settled"] = float(abs(window[-1] - window[0]) < 0.01 * abs(change))
    return _honest(result, fraction[0] if fraction.size else 0.0)


#: The share of its change a response may have at the very instant its input starts to change
#: before its times are not a response's times (it follows the input without lag)
INSTANT = 0.1


def _honest(result: dict, at_start: float) -> dict:
    """The time metrics NaN, with the reason under ``reasons``, where they are not a response's: the
    response jumps by more than :data:`INSTANT` of its change at the instant the input starts (a
    contact that builds its force at once: no relaxation length), or a crossing comes before the
    input's 50 % point (the response follows a ramp with no lag)."""
    reasons = {}
    names = ("response_time", "rise_time", "time_to_63_percent", "peak_response_time")
    if at_start >= INSTANT:
        for name in names:
            if math.isfinite(result[name]):
                result[name] = math.nan
                reasons[name] = (f"the response jumps by {100 * at_start:.0f} % of its change at the instant the input "
                                 "does: it follows the input without lag (the contacts build their forces at once; "
                                 "give the vehicle a relaxation length, axles.relaxation_length)")
    for name in ("response_time", "time_to_63_percent", "peak_response_time"):
        if math.isfinite(result[name]) and result[name] < 0:
            result[name] = math.nan
            reasons[name] = ("reached before the input's 50 % point: the response follows the input without lag "
                             "(the contacts build their forces at once; axles.relaxation_length)")
    result["reasons"] = reasons
    return result


def _peak(t: np.ndarray, y: np.ndarray, k: int) -> tuple[float, float]:
    """Time and value of the maximum of sampled ``y`` at index ``k``, refined between the samples
    by the parabola through ``k`` and its neighbours (equally spaced samples; at an end, or where
    the spacing differs, the sample itself)."""
    if 0 < k < len(t) - 1:
        h0, h1 = t[k] - t[k - 1], t[k + 1] - t[k]
        curvature = y[k - 1] - 2 * y[k] + y[k + 1]
        if abs(h0 - h1) <= 1e-9 * max(h0, h1) and curvature < 0:
            shift = 0.5 * (y[k - 1] - y[k + 1]) / curvature
            return float(t[k] + shift * h0), float(y[k] - 0.25 * (y[k - 1] - y[k + 1]) * shift)
    return float(t[k]), float(y[k])


def roll_metrics(t: FloatArray, outputs: Mapping[str, FloatArray], contact_names: Iterable[str]) -> dict[str, Any]:
    """The roll model's metrics of a run (a vehicle with suspensions in roll, :mod:`handling.model.roll`;
    empty without one).

    Returns
    -------
    dict
        ``max_ltr`` (the largest |load transfer ratio|, 1 at rollover), ``max_roll_angle`` (rad,
        the largest |φ|) and ``wheel_lift``: per contact that lifted off, ``contact``, ``time``
        (first sample at zero load, s) and ``duration`` (s, summed over the samples at zero load,
        each standing for its interval).

    Notes
    -----
    LTR = (ΣF_z,R − ΣF_z,L)/ΣF_z (UMTRI's load transfer ratio; ±1 when every wheel of one side
    is off the ground).
    """
    if "load_transfer_ratio" not in outputs:
        return {}
    t = np.asarray(t, dtype=float)
    step = np.gradient(t) if t.size > 1 else np.zeros_like(t)
    lifts = []
    for contact in contact_names:
        lifted = np.asarray(outputs[f"Fz_{contact}"]) <= 0.0
        if lifted.any():
            lifts.append({"contact": contact, "time": float(t[np.argmax(lifted)]),
                          "duration": float(np.sum(step[lifted]))})
    return {"max_ltr": float(np.max(np.abs(outputs["load_transfer_ratio"]))),
            "max_roll_angle": float(np.max(np.abs(outputs["roll_angle"]))), "wheel_lift": lifts}


def transfer_estimate(t: ArrayLike, x: ArrayLike, y: ArrayLike, low: float, high: float) -> dict[str, Any]:
    """The transfer function from ``x`` to ``y`` estimated from their time histories, within
    ``low``–``high`` Hz.

    Parameters
    ----------
    t, x, y : array_like
        Equally spaced times (s), the input and the response: a transient test, both at rest (their
        first values) before the input changes, and settled again at the end of the record.
    low, high : float
        The band of frequencies kept, Hz.

    Returns
    -------
    dict
        ``frequency_hz``, ``gain`` (|H|), ``phase_deg`` (arg H, unwrapped) at the frequencies of the
        record's discrete Fourier transform within the band, and ``coherence`` there (γ² of Welch's
        spectra over quarter-record segments, interpolated: 1 where y is a linear response to x).

    Notes
    -----
    H(f) = Y(f)/X(f), the ratio of the Fourier transforms of the whole record's departures from
    their initial values (the transient-input method of ISO 7401 §6.2 and Bendat & Piersol,
    *Random Data*, ch. 6: exact for a linear response that has settled by the end of the record);
    γ² = |P_xy|²/(P_xx P_yy) from SciPy's ``signal.coherence`` (Hann windows, half overlap).
    """
    from scipy import signal

    from ..units import to_shown

    t, x, y = (np.asarray(v, dtype=float) for v in (t, x, y))
    step = float(np.mean(np.diff(t)))
    dx, dy = x - x[0], y - y[0]
    frequency = np.fft.rfftfreq(t.size, step)
    spectrum_x, spectrum_y = np.fft.rfft(dx), np.fft.rfft(dy)
    band = (frequency >= low) & (frequency <= high) & (np.abs(spectrum_x) > 0)
    h = spectrum_y[band] / spectrum_x[band]
    f_welch, coherence = signal.coherence(dx, dy, fs=1.0 / step, nperseg=max(16, t.size // 4))
    return {"frequency_hz": frequency[band], "gain": np.abs(h), "phase_deg": to_shown("phase", np.unwrap(np.angle(h))),
            "coherence": np.interp(frequency[band], f_welch, coherence)}
