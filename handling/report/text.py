"""Numbers and tables for people: one convention for what is shown.

A number on the screen is right, or it is not shown: :func:`number` prints ``∞``/``−∞`` for
infinities and ``—`` for values that are undefined (NaN, None); :mod:`handling.report.trims`
turns rounding-level noise into the exact value it stands for (a straight-driving yaw rate of
1e-27 rad/s is 0, and the radius ∞) before anything is shown or written.
"""

from __future__ import annotations

import math
from typing import Any, Iterable, Sequence

import numpy as np
from numpy.typing import NDArray

#: Shown for a value that is undefined (NaN) or missing.
UNDEFINED = "—"

#: Yaw rate (rad/s) and speed (m/s) at rounding level.
NOISE_YAW_RATE = 1e-12
NOISE_SPEED = 1e-9
#: Lateral velocity (m/s), sideslip (rad), lateral acceleration (m/s²) and steering input at
#: rounding level in straight driving (the solver's tolerance is 1e-9 of g on the accelerations).
NOISE_LATERAL = 1e-10
#: A ground position below this (m) is at the origin.
NOISE_POSITION = 1e-9


def json_safe(value: Any) -> Any:
    """``value`` (dicts, lists, tuples, numbers, NumPy scalars and arrays) with every number that
    JSON cannot hold — ``inf``, ``-inf``, NaN — as ``None`` (``null``; docs/decisions.md D15), NumPy
    numbers as Python ones, and everything else as it is."""
    if isinstance(value, dict):
        return {key: json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(item) for item in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    return value


#: What :func:`tidy_values` may change (each copied before it is).
_TIDIED = frozenset(("r", "yaw_rate", "curvature", "radius", "v", "sideslip", "lateral_acceleration", "steering_input",
                     "roll_angle", "load_transfer_ratio", "X", "Y", "u", "speed"))


def tidy_values(values: dict) -> dict:
    """Rounding-level noise in a state made exact (docs/decisions.md D15), in place and returned.

    ``values`` maps names to NumPy arrays (or numbers): ``r`` or ``yaw_rate``, ``speed`` and,
    where present, ``u``, ``v``, ``curvature``, ``radius``, ``sideslip``,
    ``lateral_acceleration``, ``steering_input``, ``roll_angle``, ``load_transfer_ratio``. A yaw rate below :data:`NOISE_YAW_RATE` is
    straight driving (r = κ = 0, R = ∞, and lateral quantities below :data:`NOISE_LATERAL` are 0);
    a speed below :data:`NOISE_SPEED` is none (V = u = v = 0, R = 0, sideslip undefined, a lateral
    acceleration below :data:`NOISE_LATERAL` 0); a ground position X, Y below
    :data:`NOISE_POSITION` is 0. Turning on the spot (no speed, a yaw rate) is R = 0 and κ = ±∞.
    """
    scalar = not isinstance(values.get("speed"), np.ndarray)
    # the quantities the rules below change are copies; the others are the arrays given (read them only)
    arrays = {name: np.atleast_1d(np.asarray(value, dtype=float)) for name, value in values.items()
              if isinstance(value, (int, float, np.ndarray, np.floating))}
    for name in _TIDIED.intersection(arrays):
        arrays[name] = arrays[name].copy()
    yaw = "r" if "r" in arrays else "yaw_rate"
    with np.errstate(invalid="ignore"):
        straight = np.abs(arrays[yaw]) < NOISE_YAW_RATE if yaw in arrays else np.zeros(1, dtype=bool)
        still = arrays["speed"] < NOISE_SPEED if "speed" in arrays else np.zeros_like(straight)

        def set_(name: str, mask: NDArray[np.bool_], value: float) -> None:
            if name in arrays:
                arrays[name][mask] = value

        set_(yaw, straight, 0.0)
        set_("curvature", straight, 0.0)
        set_("radius", straight, math.inf)
        for name in ("v", "sideslip", "lateral_acceleration", "steering_input", "roll_angle", "load_transfer_ratio"):
            if name in arrays:
                arrays[name][straight & (np.abs(arrays[name]) < NOISE_LATERAL)] = 0.0
        if "lateral_acceleration" in arrays:
            arrays["lateral_acceleration"][still & (np.abs(arrays["lateral_acceleration"]) < NOISE_LATERAL)] = 0.0
        for name in ("X", "Y"):
            if name in arrays:
                arrays[name][np.abs(arrays[name]) < NOISE_POSITION] = 0.0
        for name in ("u", "v", "speed"):
            set_(name, still, 0.0)
        set_("radius", still & ~straight, 0.0)
        if "curvature" in arrays and yaw in arrays:  # turning on the spot: R = 0, κ = ±∞ (null in JSON)
            turning = still & ~straight
            arrays["curvature"][turning] = np.copysign(math.inf, arrays[yaw][turning])
        set_("sideslip", still, math.nan)
    for name, array in arrays.items():
        values[name] = float(array[0]) if scalar and array.size == 1 else array
    return values


def number(value: float | None, digits: int = 4, scale: float = 1.0) -> str:
    """A number for a person: ``digits`` significant digits, ``∞``/``−∞``, ``—`` when undefined."""
    if value is None:
        return UNDEFINED
    value = float(value)
    if math.isnan(value):
        return UNDEFINED
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    text = f"{value * scale:.{digits}g}"
    return "0" if text in ("-0", "0") else text


def table(headers: Sequence[str], rows: Iterable[Sequence[str]]) -> str:
    """A right-aligned text table."""
    rows = [list(map(str, row)) for row in rows]
    widths = [max(len(h), *(len(r[i]) for r in rows)) if rows else len(h) for i, h in enumerate(headers)]
    lines = ["  ".join(h.rjust(w) for h, w in zip(headers, widths)),
             "  ".join("-" * w for w in widths)]
    lines += ["  ".join(c.rjust(w) for c, w in zip(row, widths)) for row in rows]
    return "\n".join(lines)
