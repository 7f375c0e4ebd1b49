"""Input signals of a simulation: functions of time written with CasADi operations.

A :class:`Signal` gives its value at time t as a CasADi expression, so that the integrator of
:mod:`handling.simulate` sees the exact input inside the integrated graph (no sample-and-hold),
and lists its *breakpoints*, the times where it or its slope jumps, where the integrator is
stopped and restarted:

* :class:`Constant`, :class:`Step`, :class:`Ramp` and :class:`Sine`;
* :class:`Table`, linear interpolation in (time, value) rows, e.g. read from a CSV file by
  :func:`read_input_table`;
* :func:`as_signal` turns a plain number into a :class:`Constant`.

The built-in signals are frozen dataclasses: equal signals compare and hash equal, which lets a
:class:`~handling.simulate.Simulator` reuse the integrator it built for them.
"""

from __future__ import annotations

import csv
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import SpecificationError
from ..numbers import finite
from ..typing import FloatArray, Symbol

#: Largest input table read, rows and bytes.
MAX_TABLE_ROWS = 100_000
MAX_TABLE_BYTES = 50_000_000

__all__ = ["Signal", "Constant", "Step", "Ramp", "Sine", "Chirp", "Table", "as_signal", "read_input_table"]


# ============================================================================ input signals
class Signal:
    """An input as a function of time, written with CasADi operations.

    Subclasses provide :meth:`expression` and :attr:`breakpoints`. The built-in signals are
    frozen dataclasses: equal signals compare (and hash) equal, which lets a
    :class:`Simulator` reuse the integrator it built for them (a custom subclass that is not
    a dataclass is reused per object).
    """

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Times where the signal or its slope is discontinuous, s."""
        return ()

    @property
    def bounds(self) -> tuple[float, float] | None:
        """The smallest and largest value the signal takes at any time (None where unknown: a
        custom signal), for the simulator's check of the inputs' validity range."""
        return None

    def expression(self, t: Symbol, segment_time: Symbol) -> Symbol:
        """The signal at time ``t`` as a CasADi expression.

        Parameters
        ----------
        t : casadi.SX
            Time, s.
        segment_time : casadi.SX
            Any time inside the same smooth piece as ``t`` (between two consecutive
            breakpoints). Jumps are selected with it, not with ``t``, so that the integrator,
            which evaluates f at the very end of a step, never sees the value of the next piece.
            ``segment_time = t`` gives the right-continuous value.
        """
        raise NotImplementedError

    def __call__(self, t: ArrayLike) -> float | FloatArray:
        """Numeric value(s) at time(s) ``t`` (right-continuous at jumps)."""
        times = np.asarray(t, dtype=float)
        symbol = ca.SX.sym("t")
        function = ca.Function("signal", [symbol], [self.expression(symbol, symbol)])
        values = np.array(function.map(times.size)(times.ravel()[None, :])).ravel()
        return values.reshape(times.shape) if times.shape else float(values[0])


@dataclass(frozen=True)
class Constant(Signal):
    """A constant input.

    Parameters
    ----------
    value : float
        The value (SI: m/s, rad, or σ).
    """

    value: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "value", finite(self.value, "Constant.value"))

    @property
    def bounds(self) -> tuple[float, float] | None:
        """See :attr:`Signal.bounds`."""
        return (self.value, self.value)

    def expression(self, t: Symbol, segment_time: Symbol) -> Symbol:
        """See :meth:`Signal.expression`; the constant itself."""
        return self.value + 0 * t


@dataclass(frozen=True)
class Step(Signal):
    """A step from ``initial`` to ``final`` at ``time``.

    Parameters
    ----------
    initial, final : float
        Values before and from ``time`` on.
    time : float
        Step time, s.

    Notes
    -----
    :math:`u(t) = u_0` for :math:`t < t_s`, :math:`u_1` for :math:`t \\ge t_s`. The
    integrator is restarted at :math:`t_s`, so the jump is integrated exactly.
    """

    initial: float
    final: float
    time: float

    def __post_init__(self) -> None:
        for name in ("initial", "final", "time"):
            object.__setattr__(self, name, finite(getattr(self, name), f"Step.{name}"))

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The step time."""
        return (self.time,)

    @property
    def bounds(self) -> tuple[float, float] | None:
        """See :attr:`Signal.bounds`."""
        return (min(self.initial, self.final), max(self.initial, self.final))

    def expression(self, t: Symbol, segment_time: Symbol) -> Symbol:
        """See :meth:`Signal.expression`."""
        return ca.if_else(segment_time < self.time, self.initial, self.final) + 0 * t


@dataclass(frozen=True)
class Ramp(Signal):
    """A linear change from ``initial`` to ``final`` between ``start`` and ``start + duration``.

    Parameters
    ----------
    initial, final : float
        Values before the ramp and after it.
    start : float
        Start of the ramp, s.
    duration : float
        Length of the ramp, s (0: a step at ``start``).

    Notes
    -----
    :math:`u(t) = u_0 + (u_1 - u_0)\\,\\min(\\max((t - t_0)/T, 0), 1)`, continuous with kinks at
    :math:`t_0` and :math:`t_0 + T`, where the integrator is restarted.
    """

    initial: float
    final: float
    start: float
    duration: float

    def __post_init__(self) -> None:
        for name in ("initial", "final", "start", "duration"):
            object.__setattr__(self, name, finite(getattr(self, name), f"Ramp.{name}"))
        if self.duration < 0:
            raise SpecificationError(f"Ramp.duration must be >= 0 s, got {self.duration:g}")

    @property
    def end(self) -> float:
        """End of the ramp, s."""
        return self.start + self.duration

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Start and end of the ramp."""
        return (self.start,) if self.duration == 0 else (self.start, self.end)

    @property
    def bounds(self) -> tuple[float, float] | None:
        """See :attr:`Signal.bounds`."""
        return (min(self.initial, self.final), max(self.initial, self.final))

    def expression(self, t: Symbol, segment_time: Symbol) -> Symbol:
        """See :meth:`Signal.expression`."""
        if self.duration == 0:
            return Step(self.initial, self.final, self.start).expression(t, segment_time)
        ramp = self.initial + (self.final - self.initial) * (t - self.start) / self.duration
        return ca.if_else(segment_time < self.start, self.initial,
                          ca.if_else(segment_time < self.end, ramp, self.final))


@dataclass(frozen=True)
class Sine(Signal):
    """A sine wave, optionally starting at a given time.

    Parameters
    ----------
    amplitude : float
        A.
    frequency : float
        f, Hz (> 0).
    offset : float
        Mean value u_0.
    start : float
        Time t_0 at which the oscillation starts, s; before it the value is
        :math:`u_0 + A\\sin\\varphi`.
    phase : float
        φ, rad.

    Notes
    -----
    :math:`u(t) = u_0 + A \\sin(2\\pi f (t - t_0) + \\varphi)` for :math:`t \\ge t_0` (a
    sinusoidal steering input, ISO 7401 §6.2 / ISO 13674).
    """

    amplitude: float
    frequency: float
    offset: float = 0.0
    start: float = 0.0
    phase: float = 0.0

    def __post_init__(self) -> None:
        for name in ("amplitude", "frequency", "offset", "start", "phase"):
            object.__setattr__(self, name, finite(getattr(self, name), f"Sine.{name}"))
        if not self.frequency > 0:
            raise SpecificationError(f"Sine.frequency must be > 0 Hz, got {self.frequency:g}")

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The start of the oscillation."""
        return (self.start,)

    @property
    def bounds(self) -> tuple[float, float] | None:
        """See :attr:`Signal.bounds` (the whole wave's range)."""
        return (self.offset - abs(self.amplitude), self.offset + abs(self.amplitude))

    def expression(self, t: Symbol, segment_time: Symbol) -> Symbol:
        """See :meth:`Signal.expression`."""
        wave = self.offset + self.amplitude * ca.sin(2 * math.pi * self.frequency * (t - self.start) + self.phase)
        return ca.if_else(segment_time < self.start, self.offset + self.amplitude * math.sin(self.phase), wave)


@dataclass(frozen=True)
class Chirp(Signal):
    """A logarithmic sine sweep (a chirp) from ``low`` to ``high`` Hz over ``sweep_time`` s.

    Parameters
    ----------
    amplitude : float
        A.
    low, high : float
        The frequencies at the start and the end of the sweep, Hz (0 < low < high).
    sweep_time : float
        T, s.
    offset : float
        Mean value u_0 (the value before and after the sweep).
    start : float
        Time t_0 at which the sweep starts, s.

    Notes
    -----
    :math:`u = u_0 + A\\sin\\phi(t)`, :math:`\\phi = 2\\pi f_0 T (k^{(t-t_0)/T} - 1)/\\ln k`,
    k = f_1/f_0, so that the instantaneous frequency φ'/2π rises exponentially from f_0 to f_1
    (equal time per octave; ISO 7401 §6.2's random or swept input); u_0 outside [t_0, t_0 + T].
    """

    amplitude: float
    low: float
    high: float
    sweep_time: float
    offset: float = 0.0
    start: float = 0.0

    def __post_init__(self) -> None:
        for name in ("amplitude", "low", "high", "sweep_time", "offset", "start"):
            object.__setattr__(self, name, finite(getattr(self, name), f"Chirp.{name}"))
        if not 0 < self.low < self.high:
            raise SpecificationError(f"Chirp needs 0 < low < high, got {self.low:g} and {self.high:g} Hz")
        if not self.sweep_time > 0:
            raise SpecificationError(f"Chirp.sweep_time must be > 0 s, got {self.sweep_time:g}")

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The start and the end of the sweep."""
        return (self.start, self.start + self.sweep_time)

    @property
    def bounds(self) -> tuple[float, float] | None:
        """See :attr:`Signal.bounds`."""
        return (self.offset - abs(self.amplitude), self.offset + abs(self.amplitude))

    def expression(self, t: Symbol, segment_time: Symbol) -> Symbol:
        """See :meth:`Signal.expression`."""
        ratio = self.high / self.low
        phase = (2 * math.pi * self.low * self.sweep_time / math.log(ratio)
                 * (ca.power(ratio, (t - self.start) / self.sweep_time) - 1.0))
        inside = ca.logic_and(segment_time >= self.start, segment_time < self.start + self.sweep_time)
        return ca.if_else(inside, self.offset + self.amplitude * ca.sin(phase), self.offset)


@dataclass(frozen=True)
class Table(Signal):
    """Linear interpolation in a table of (time, value) rows, constant beyond its ends.

    Parameters
    ----------
    times : sequence of float
        Strictly increasing times, s.
    values : sequence of float
        Values at those times.

    Notes
    -----
    Built on ``casadi.interpolant(..., 'linear', ...)`` evaluated at
    :math:`\\min(\\max(t, t_1), t_N)`. Every row time is a breakpoint (a kink), where the
    integrator is restarted.
    """

    times: tuple[float, ...]
    values: tuple[float, ...]

    def __post_init__(self) -> None:
        times = tuple(finite(t, "Table time") for t in self.times)
        values = tuple(finite(v, "Table value") for v in self.values)
        if len(times) != len(values):
            raise SpecificationError(f"a table needs as many values as times, got {len(values)} and {len(times)}")
        if len(times) < 1:
            raise SpecificationError("a table needs at least one row")
        for a, b in zip(times, times[1:]):
            if not b > a:
                raise SpecificationError(f"table times must be strictly increasing; {b:g} s follows {a:g} s")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "values", values)

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """The row times."""
        return self.times

    @property
    def bounds(self) -> tuple[float, float] | None:
        """See :attr:`Signal.bounds` (linear interpolation stays within the rows' values)."""
        return (min(self.values), max(self.values))

    def expression(self, t: Symbol, segment_time: Symbol) -> Symbol:
        """See :meth:`Signal.expression`."""
        if len(self.times) == 1:
            return self.values[0] + 0 * t
        table = ca.interpolant("table", "linear", [list(self.times)], list(self.values))
        return table(ca.fmin(ca.fmax(t, self.times[0]), self.times[-1]))


def as_signal(value: Signal | float, name: str = "input") -> Signal:
    """A :class:`Signal` from a signal or a number.

    Parameters
    ----------
    value : Signal or float
        A signal (returned as is) or a finite number (a :class:`Constant`).
    name : str
        The input's name, for the error message.

    Returns
    -------
    Signal

    Raises
    ------
    SpecificationError
        If ``value`` is neither a signal nor a finite number.
    """
    if isinstance(value, Signal):
        return value
    return Constant(finite(value, name))


def read_input_table(path: str | os.PathLike[str], input_names: Sequence[str] | None = None) -> dict[str, Table]:
    """Read input tables from a CSV file: a time column and one column per input.

    Parameters
    ----------
    path : str or path-like
        CSV file with a header row. The time column is ``t`` or ``time`` (s); the other columns
        are input names (SI: m/s, rad, σ), e.g. ``track_speed_left,track_speed_right`` or
        ``steering_input,mean_speed_input``. Blank lines and lines starting with ``#`` are
        skipped.
    input_names : sequence of str, optional
        If given, only these columns are returned, and each must be present.

    Returns
    -------
    dict of str to Table

    Raises
    ------
    SpecificationError
        For a missing file, a missing time or input column, a non-number, or times that do not
        increase.
    """
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_TABLE_BYTES:
            raise SpecificationError(f"input table {str(path)!r} has {size / 1e6:.0f} MB; at most "
                                     f"{MAX_TABLE_BYTES / 1e6:.0f} MB ({MAX_TABLE_ROWS} rows) are read")
        raw = path.read_bytes()
    except OSError as error:
        raise SpecificationError(f"cannot read input table {str(path)!r}: {error.strerror or error}") from None
    try:
        text = raw.decode("utf-8-sig")  # a leading byte-order mark is accepted
    except UnicodeDecodeError as error:
        raise SpecificationError(f"input table {str(path)!r} is not UTF-8 text (byte {error.start}); save it as "
                                 "UTF-8 CSV with a header row") from None
    if "\0" in text:
        raise SpecificationError(f"input table {str(path)!r} is not a text file (it holds NUL bytes); give a CSV "
                                 "file with a header row")
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if len(lines) < 2:
        raise SpecificationError(f"input table {str(path)!r} needs a header row and at least one data row")
    rows = list(csv.reader(lines))
    header = [h.strip() for h in rows[0]]
    repeated = sorted({h for h in header if header.count(h) > 1})
    if repeated:
        raise SpecificationError(f"input table {str(path)!r}: the column {repeated[0]!r} appears "
                                 f"{header.count(repeated[0])} times; give each column once")
    time_columns = [k for k, h in enumerate(header) if h.lower() in ("t", "time")]
    if len(time_columns) != 1:
        raise SpecificationError(f"input table {str(path)!r}: the header needs exactly one time column "
                                 f"'t' or 'time', got {header}")
    k_time = time_columns[0]
    wanted = list(input_names) if input_names is not None else [h for k, h in enumerate(header) if k != k_time]
    if not wanted:
        raise SpecificationError(f"input table {str(path)!r} has only a time column; add a column per input "
                                 "(e.g. track_speed_left,track_speed_right)")
    missing = [n for n in wanted if n not in header]
    if missing:
        raise SpecificationError(f"input table {str(path)!r} has no column {', '.join(missing)}; "
                                 f"its columns are {', '.join(header)}")
    data = []
    for number, row in enumerate(rows[1:], start=2):
        if len(row) != len(header):
            raise SpecificationError(f"input table {str(path)!r}, data row {number - 1}: {len(row)} fields "
                                     f"for {len(header)} columns")
        try:
            data.append([float(item) for item in row])
        except ValueError:
            raise SpecificationError(f"input table {str(path)!r}, data row {number - 1}: not a number in "
                                     f"{row}") from None
    if len(data) > MAX_TABLE_ROWS:
        raise SpecificationError(f"input table {str(path)!r} has {len(data)} rows; at most {MAX_TABLE_ROWS} (every "
                                 "row is a corner where the integrator restarts); resample it")
    table = np.array(data)
    if not np.all(np.isfinite(table)):
        raise SpecificationError(f"input table {str(path)!r} has non-finite entries")
    times = table[:, k_time]
    if np.any(np.diff(times) <= 0):
        raise SpecificationError(f"input table {str(path)!r}: times must be strictly increasing")
    return {name: Table(tuple(times), tuple(table[:, header.index(name)])) for name in wanted}
