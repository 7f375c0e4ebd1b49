"""Reading the user's TOML input files safely: the one owner for every reader of the package.

Five readers take TOML — vehicle files (:mod:`handling.vehicle.files`), terrain files
(:mod:`handling.vehicle.terrain`), sweep specifications (:mod:`handling.sweep.spec`), design
specifications (:mod:`handling.design.spec`) and driver files (:mod:`handling.simulate.driver`).
Each reads its file with :func:`read_toml` (or parses shipped text with :func:`parse_toml`) and
converts numbers with :func:`as_float`, so that every way a file can be unusable becomes the
reader's own error, with a message naming the file, the key and what to do:

- a file that cannot be read, or larger than :data:`MAX_BYTES`;
- bytes that are not UTF-8 (a leading byte-order mark is accepted and dropped);
- TOML syntax errors (tomllib's line and column are kept);
- arrays or tables nested deeper than :data:`MAX_DEPTH` (or so deep that the parser itself gives
  up with a ``RecursionError``);
- integers too large for a floating-point number (valid TOML: TOML integers have no size limit,
  but every number of these files is converted to a float, which would raise ``OverflowError``),
  and integers with more digits than Python converts (``ValueError`` inside the parser);
- NaN, which no key of any file accepts (infinities are left to the reader: an infinite radius
  is straight driving).

The error is built by :func:`input_error` from the reader's error class: a
:class:`~handling.errors.VehicleError` subclass gets the reason, the key and the file as its own
fields; any other class (:class:`~handling.errors.SpecificationError`) one message
``"<kind> '<file>': key '<key>': <reason>"``, the format every reader uses.
"""

from __future__ import annotations

import math
import numbers
import os
import re
import sys
import tomllib
from typing import Any, Callable

from .errors import SpecificationError, VehicleError

#: Deepest nesting of tables and arrays accepted. The inputs of the package need three levels at
#: most (a sweep's ``[vary]`` table holding a ``{start, stop, step}`` range; a ``[[targets]]``
#: list of tables); 16 leaves room for any layout TOML allows without letting a file of nested
#: brackets reach Python's recursion limit (tomllib recurses on each level: a few hundred levels
#: exhaust it).
MAX_DEPTH = 16

#: Largest input file read, bytes. A vehicle, terrain, driver or design file is a few kB; a sweep
#: specification with long explicit lists of values holds about a million numbers in 16 MiB.
MAX_BYTES = 16 * 2**20

#: The largest finite float, for messages.
LARGEST = sys.float_info.max


def input_error(error: type[Exception], kind: str, source: str, key: str | None, reason: str) -> Exception:
    """The reader's error for a problem with ``key`` (None: the file as a whole) of ``source``.

    A :class:`~handling.errors.VehicleError` subclass is built as ``error(reason, key, source)``
    (it formats the message itself); any other class gets the message
    ``"<kind> '<source>': key '<key>': <reason>"``.
    """
    if isinstance(error, type) and issubclass(error, VehicleError):
        return error(reason, key, source)
    return error(f"{kind} {source!r}: " + (f"key '{key}': " if key else "") + reason)


def read_toml(path: str | os.PathLike, error: type[Exception], kind: str, *,
              unreadable: type[Exception] | None = None) -> dict[str, Any]:
    """Read and parse a TOML input file; every failure is the reader's ``error``.

    Parameters
    ----------
    path : path-like
        The file.
    error : exception class
        The reader's error (:class:`~handling.errors.VehicleError`,
        :class:`~handling.errors.TerrainError`, :class:`~handling.errors.SpecificationError`);
        see :func:`input_error`.
    kind : str
        What the file is called in messages (``"sweep specification"``, ``"driver file"``).
    unreadable : exception class, optional
        The error for a file the operating system cannot read (default: ``error``), e.g.
        :class:`~handling.errors.PathError`.

    Returns
    -------
    dict
        The parsed contents: every integer fits a float, no value is NaN, nesting at most
        :data:`MAX_DEPTH`.
    """
    source = os.fspath(path)
    try:
        with open(path, "rb") as file:
            raw = file.read(MAX_BYTES + 1)
    except (OSError, ValueError) as error_:  # ValueError: a name the file system cannot hold (NUL)
        reason = getattr(error_, "strerror", None) or str(error_)
        raise input_error(unreadable or error, kind, source, None, f"cannot be read: {reason}") from None
    if len(raw) > MAX_BYTES:
        raise input_error(error, kind, source, None, f"is larger than {MAX_BYTES // 2**20} MiB, more than any input "
                                                     "file of handling needs; is it the right file?")
    try:
        text = raw.decode("utf-8-sig")  # a leading byte-order mark is accepted and dropped
    except UnicodeDecodeError as error_:
        raise input_error(error, kind, source, None, f"is not UTF-8 text (byte {error_.start} is "
                                                     f"{raw[error_.start:error_.start + 1]!r}); save it as UTF-8") from None
    return parse_toml(text, error, kind, source)


def parse_toml(text: str, error: type[Exception], kind: str, source: str) -> dict[str, Any]:
    """Parse TOML text (of ``source``) with the checks of :func:`read_toml`."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error_:
        raise input_error(error, kind, source, None, f"is not valid TOML: {error_}; fix it there") from None
    except RecursionError:
        raise input_error(error, kind, source, None, f"nests arrays or tables too deeply to read (the parser gave "
                                                     f"up); no input of handling nests more than {MAX_DEPTH} levels "
                                                     "deep, most need two") from None
    except ValueError as error_:  # an integer with more digits than Python converts (tomllib lets it through)
        raise input_error(error, kind, source, None, f"cannot be read: {error_}; give numbers in range, in SI "
                                                     "units") from None
    check_values(data, error, kind, source)
    return data


def check_values(data: Any, error: type[Exception], kind: str, source: str) -> None:
    """Walk parsed TOML (without recursion): nesting at most :data:`MAX_DEPTH`, every integer
    within a float's range, no NaN. Raises the reader's error naming the key."""
    stack: list[tuple[Any, str, int]] = [(data, "", 0)]
    while stack:
        value, key, depth = stack.pop()
        if isinstance(value, (dict, list)):
            if depth > MAX_DEPTH:
                raise input_error(error, kind, source, _nest_key(key), f"nests tables or arrays more than {MAX_DEPTH} "
                                                                      "levels deep; no input of handling needs that "
                                                                      "many: flatten it")
            items = value.items() if isinstance(value, dict) else ((f"[{i + 1}]", v) for i, v in enumerate(value))
            for name, item in items:
                child = key + name if isinstance(value, list) else (f"{key}.{name}" if key else str(name))
                stack.append((item, child, depth + 1))
        elif isinstance(value, bool):
            continue
        elif isinstance(value, int):
            if not _fits_float(value):
                raise input_error(error, kind, source, key, f"{_show_int(value)} is too large for a floating-point "
                                                            f"number (at most about {LARGEST:.3g}); give a value in "
                                                            "range, in SI units")
        elif isinstance(value, float) and math.isnan(value):
            raise input_error(error, kind, source, key, "is nan; give a number")


def _fits_float(value: int) -> bool:
    try:
        float(value)
    except OverflowError:
        return False
    return True


def _show_int(value: int) -> str:
    """A huge integer for a message: its first digits and how many it has."""
    digits = len(str(abs(value))) if value.bit_length() < 14000 else None
    sign = "-" if value < 0 else ""
    if digits is None:
        return f"the integer {sign}(over 4000 digits)"
    return f"the integer {sign}{str(abs(value))[:6]}... ({digits} digits)"


def _nest_key(key: str) -> str:
    """The key a too-deep nest of arrays starts at (``hull.mass`` for ``hull.mass[1][1]...``)."""
    return _shorten(re.sub(r"(\[\d+\])+$", "", key) or key)


def _shorten(key: str, limit: int = 60) -> str:
    return key if len(key) <= limit else key[:limit] + "..."


def _specification_error(reason: str, key: str) -> Exception:
    return SpecificationError(f"{key} {reason}")


def as_float(value: Any, key: str, error: Callable[[str, str], Exception] = _specification_error, *,
             infinite: bool = False) -> float:
    """A number of an input as a float: booleans, strings and other types refused, integers too
    large for a float refused (they would raise ``OverflowError``), NaN refused, infinities
    refused unless ``infinite``.

    Parameters
    ----------
    value : any
        The value read (an int, a float, a NumPy number).
    key : str
        Its key, for the message (``"hull.mass"``, ``"radius"``).
    error : callable (reason, key) -> exception
        Builds the reader's error: a :class:`~handling.errors.VehicleError` class itself (it takes
        reason and key), or a function. Default: a :class:`~handling.errors.SpecificationError`
        ``"<key> <reason>"`` (``"radius must be finite, got inf"``).
    infinite : bool
        Accept ±inf (an infinite radius is straight driving).

    Raises
    ------
    The error built by ``error``: the reason says what was given and what is expected.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise error(f"must be a number, got {type(value).__name__} {_show(value)}", key)
    try:
        number = float(value)
    except OverflowError:
        # typeshed's numbers.Real truncates to an integral protocol, not to int; int() takes any Real
        whole = int(value)  # type: ignore[call-overload]
        raise error(f"is too large for a floating-point number ({_show_int(whole)}, at most about "
                    f"{LARGEST:.3g}); give a value in range, in SI units", key) from None
    except (TypeError, ValueError):
        raise error(f"must be a number, got {type(value).__name__} {_show(value)}", key) from None
    if math.isnan(number) or (math.isinf(number) and not infinite):
        raise error(f"must be finite, got {number!r}", key)
    return number


def _show(value: Any, limit: int = 60) -> str:
    try:
        text = repr(value)
    except ValueError:  # an integer too long for repr
        return "(too long to show)"
    return text if len(text) <= limit else text[:limit] + "..."
