"""Writing tables and files: vectorised CSV through pyarrow, atomically, with clear errors.

:func:`write_csv` writes named columns (NumPy arrays) as one CSV file in C (pyarrow's CSV
writer) — tens of nanoseconds per value, where Python's :mod:`csv` module costs microseconds.
Every file the package writes for the user goes through :func:`atomic_write`: the data lands in a
temporary file next to the target and is renamed into place when complete, so a run that is
stopped (or a full disk) never leaves a half-written file under the target's name, and the
temporary file is removed whatever happens. A target that is not a regular file (``/dev/stdout``,
a pipe) is written directly, and the name ``-`` is standard output (:data:`STANDARD_OUTPUT`); a
symbolic link is followed — its target is replaced, atomically in the target's folder, and the
link stays. An empty name, or one that names a folder (an existing
folder, or a name ending in ``/``), is refused. Operating-system errors become
:class:`~handling.errors.PathError` naming the path and the reason.
"""

from __future__ import annotations

import contextlib
import contextvars
import os
import pathlib
import sys
import threading
from typing import IO, Any, Iterator, Sequence

import numpy as np
from numpy.typing import ArrayLike

from .errors import PathError


def object_column(size: int, value: str | None) -> np.ndarray:
    """(size,) object array whose every entry is ``value`` (a string or None) itself: 8 bytes an entry.

    ``np.full(size, "ok", dtype=object)`` converts the string to a NumPy string first and makes a
    new Python string of it for every entry (about 50-60 bytes each: 60 MB for a million points of
    ``"interrupted"``); this holds one object, referenced ``size`` times."""
    column = np.empty(size, dtype=object)
    column[:] = value
    return column


def path_error(path: str | os.PathLike[str], error: OSError, doing: str = "write") -> PathError:
    """A :class:`PathError` for an operating-system error on ``path``."""
    reason = error.strerror or str(error)
    return PathError(f"cannot {doing} {str(path)!r}: {reason}")


def check_file_name(path: str | os.PathLike[str], what: str = "file") -> None:
    """Refuse a name that cannot be a file: empty, or ending in a path separator (a folder).

    Raises
    ------
    PathError
        Naming the name and what to give instead.
    """
    name = os.fspath(path)
    if isinstance(name, bytes):
        name = os.fsdecode(name)
    if not name.strip():
        raise PathError(f"cannot write {name!r}: the name is empty; name a {what}")
    if name.endswith(tuple(sep for sep in (os.sep, os.altsep) if sep)):
        raise PathError(f"cannot write {name!r}: the name ends in {name[-1]!r}, so it names a folder; name a {what} "
                        "in it")


#: The name that writes to standard output (``--csv -``)
STANDARD_OUTPUT = "-"
#: Where :data:`STANDARD_OUTPUT` writes: the process's standard output, or the stream a command
#: line set aside while its own messages go to stderr (None: ``sys.stdout``)
standard_output: contextvars.ContextVar = contextvars.ContextVar("standard_output", default=None)


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike[str], mode: str = "w", what: str = "file") -> Iterator[IO[Any]]:
    """Open ``path`` for writing so that it appears only when complete (``-``: standard output).

    Raises
    ------
    PathError
        The folder does not exist, is not writable, the disk is full, ...
    """
    if os.fspath(path) == STANDARD_OUTPUT:
        stream = standard_output.get() or sys.stdout
        stream.flush()
        handle = stream if "b" not in mode else stream.buffer
        yield handle
        handle.flush()
        return
    check_file_name(path, what)
    target = pathlib.Path(path)
    text = "b" not in mode
    kwargs: dict[str, Any] = {"encoding": "utf-8", "newline": ""} if text else {}
    try:
        special = target.exists() and not target.is_file() and not target.is_dir()
        if target.is_symlink() and not special:  # write the link's target; the link stays
            target = pathlib.Path(os.path.realpath(target))
        folder = target.is_dir()
    except OSError as error:
        raise path_error(target, error) from None
    if special:  # a device or a pipe: no rename possible
        try:
            with open(target, mode, **kwargs) as handle:
                yield handle
        except OSError as error:
            raise path_error(target, error) from None
        return
    if folder:
        raise PathError(f"cannot write {str(path)!r}: it is a folder; name a {what} in it")
    temporary = target.with_name(f".{target.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        with open(temporary, mode, **kwargs) as handle:
            yield handle
        os.replace(temporary, target)
    except OSError as error:
        raise path_error(target, error) from None
    finally:
        with contextlib.suppress(OSError):
            temporary.unlink()


def remove_stale_temporaries(folder: str | os.PathLike[str]) -> int:
    """Remove the temporary files that writers killed before their rename left in ``folder`` (the
    ``.NAME.PID.THREAD.tmp`` of :func:`atomic_write` whose process is no longer alive); returns how
    many. A live writer's file is left alone."""
    removed = 0
    for path in pathlib.Path(folder).glob(".*.tmp"):
        parts = path.name.rsplit(".", 3)
        if len(parts) != 4 or not parts[1].isdigit():
            continue
        pid = int(parts[1])
        if pid == os.getpid():
            continue
        try:
            os.kill(pid, 0)
            continue  # alive (or not ours to signal): still writing
        except ProcessLookupError:
            pass
        except PermissionError:
            continue
        with contextlib.suppress(OSError):
            path.unlink()
            removed += 1
    return removed


def _arrow_column(values: ArrayLike) -> Any:
    import pyarrow as pa

    array = np.asarray(values)
    if array.dtype == object:
        try:  # strings and None (missing) at once
            return pa.array(array, type=pa.string())
        except (pa.ArrowTypeError, pa.ArrowInvalid):  # other objects: their text
            return pa.array([None if v is None else str(v) for v in array], type=pa.string())
    if array.dtype == bool:
        return pa.array(array, type=pa.bool_())
    if np.issubdtype(array.dtype, np.integer):
        return pa.array(array, type=pa.int64())
    return pa.array(array.astype(float), type=pa.float64())


def csv_bytes(names: Sequence[str], columns: Sequence, header_lines: Sequence[str] = ()) -> bytes:
    """The CSV text of named columns (UTF-8 bytes): optional extra header lines (each written as
    its own line after the column names), then one row per element. Floats are written in full
    precision (shortest round-trip form), NaN as ``nan``, infinities as ``inf``/``-inf``, booleans
    as ``true``/``false``, missing strings as empty fields."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    table = pa.Table.from_arrays([_arrow_column(c) for c in columns], names=list(names))
    sink = pa.BufferOutputStream()
    pacsv.write_csv(table, sink, pacsv.WriteOptions(include_header=False, quoting_style="needed"))
    header = ",".join(_quote(n) for n in names) + "\n"
    header += "".join(line + "\n" for line in header_lines)
    return header.encode("utf-8") + sink.getvalue().to_pybytes()


def _quote(name: str) -> str:
    return f'"{name}"' if any(c in name for c in ',"\n') else name


def stack_tables(key: str, tables: Sequence[tuple[str, Sequence[str], Sequence]]) -> tuple[list[str], list]:
    """Named tables stacked row-wise under a first column ``key`` that names each one's rows.

    Parameters
    ----------
    key : str
        The first column's name (``"vehicle"``).
    tables : sequence of (str, names, columns)
        Each table's key value, column names and columns (equal lengths).

    Returns
    -------
    names, columns
        ``key`` then the union of the tables' columns in the order they first appear; a column a
        table lacks is NaN on its rows (numbers) or empty (text).
    """
    names = [key]
    for _, table_names, _ in tables:
        names += [name for name in table_names if name not in names]
    sizes = [len(columns[0]) if len(columns) else 0 for _, _, columns in tables]
    stacked = [np.repeat(np.array([value for value, _, _ in tables], dtype=object), sizes)]
    for name in names[1:]:
        present = [np.asarray(columns[list(table_names).index(name)])
                   for _, table_names, columns in tables if name in table_names]
        text = any(part.dtype == object or part.dtype.kind in "US" for part in present)
        parts = []
        for (_, table_names, columns), size in zip(tables, sizes):
            if name in table_names:
                parts.append(np.asarray(columns[list(table_names).index(name)], dtype=object if text else None))
            else:
                parts.append(np.full(size, None if text else np.nan, dtype=object if text else float))
        stacked.append(np.concatenate(parts))
    return names, stacked


def write_csv(path: str | os.PathLike[str], names: Sequence[str], columns: Sequence[ArrayLike],
              header_lines: Sequence[str] = ()) -> None:
    """Write named columns to ``path`` as CSV (see :func:`csv_bytes`), atomically.

    Raises
    ------
    PathError
        If the file cannot be written.
    """
    data = csv_bytes(names, columns, header_lines)
    with atomic_write(path, "wb", "CSV file") as handle:
        handle.write(data)
