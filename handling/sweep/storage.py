"""The files of a sweep's output folder: one Parquet file per chunk, the manifest, the combined CSV.

Layout (see :mod:`handling.sweep`): ``chunk-NNNNNN-HASH.parquet`` per chunk, ``_manifest.json``
and, on request, ``_results.csv``. Every file is written to a temporary name and renamed when
complete, so a folder never holds a half-written file under a final name; and a restarted run
(or :func:`read_results`) trusts a chunk file only after :func:`verify_chunk` has checked it: it
must open as Parquet, carry this sweep's hash and its own chunk index in its metadata, hold
exactly the chunk's rows, and match the SHA-256 the manifest recorded — or, for a file the
manifest does not list yet (the run was killed before it recorded the chunk, or the manifest is
gone), pass the CRC-32 checksum of every page (written into each file, checked on a full read:
one flipped bit in the data is found). A truncated, emptied, foreign, swapped or flipped file is
recomputed, and :func:`read_results` says which files it leaves out and why.
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import re
from typing import TYPE_CHECKING, Any, Callable, Sequence

import numpy as np

from .. import __version__
from ..errors import PathError, SpecificationError
from ..notices import notice
from ..tabular import atomic_write, path_error

if TYPE_CHECKING:  # pragma: no cover
    from .chunks import ChunkOutput

MANIFEST = "_manifest.json"
COMBINED_CSV = "_results.csv"
CHUNK_FILE = re.compile(r"^chunk-(\d+)-([0-9a-f]{12})\.parquet$")
STORAGE = "parquet"

_TYPES = ("int", "float", "bool", "str")
#: Metadata key of a chunk file whose pages carry CRC-32 checksums (files without it, from an
#: earlier version, are trusted only through the SHA-256 of the manifest).
PAGE_CHECKSUMS = "page_checksums"


def chunk_name(index: int, spec_hash: str) -> str:
    """File name of chunk ``index`` of the sweep with hash ``spec_hash``."""
    return f"chunk-{index:06d}-{spec_hash[:12]}.parquet"


def _arrow_types() -> dict[str, Any]:
    import pyarrow as pa

    return {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "str": pa.string()}


def arrow_table(columns: dict[str, np.ndarray], kinds: Sequence[tuple[str, str]],
                metadata: dict[str, str] | None = None) -> Any:
    """The rows of a chunk as a ``pyarrow.Table`` with the sweep's schema."""
    import pyarrow as pa

    types = _arrow_types()
    schema = pa.schema([pa.field(name, types[kind]) for name, kind in kinds], metadata=metadata)
    arrays = [pa.array(list(columns[name]) if kind == "str" else columns[name], type=types[kind])
              for name, kind in kinds]
    return pa.Table.from_arrays(arrays, schema=schema)


def file_checksum(path: pathlib.Path) -> str:
    """SHA-256 of a file's bytes."""
    digest = hashlib.sha256()
    with path.open("rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def write_chunk(folder: pathlib.Path, output: "ChunkOutput", kinds: Sequence[tuple[str, str]],
                spec_hash: str) -> tuple[pathlib.Path, str]:
    """Write one chunk atomically; returns its path and SHA-256.

    Raises
    ------
    PathError
        If the folder cannot be written (full disk, no permission).
    """
    import pyarrow.parquet as pq

    final = folder / chunk_name(output.chunk.index, spec_hash)
    metadata = {"handling_sweep_hash": spec_hash, "chunk": str(output.chunk.index), "rows": str(output.chunk.size),
                "handling": __version__, PAGE_CHECKSUMS: "crc32"}
    table = arrow_table(output.columns, kinds, metadata)
    with atomic_write(final, "wb", "Parquet file") as handle:
        pq.write_table(table, handle, write_page_checksum=True)
    return final, file_checksum(final)


def chunk_files(folder: pathlib.Path) -> list[tuple[int, str, pathlib.Path]]:
    """``(index, hash prefix, path)`` of every chunk file in ``folder``, in order."""
    files = []
    try:
        entries = list(folder.iterdir()) if folder.is_dir() else []
    except OSError as error:
        raise path_error(folder, error, "read") from None
    for path in entries:
        match = CHUNK_FILE.match(path.name)
        if match:
            files.append((int(match.group(1)), match.group(2), path))
    return sorted(files)


def verify_chunk(path: pathlib.Path, index: int, rows: int | None, spec_hash: str, checksum: str | None = None,
                 columns: Sequence[str] | None = None) -> str | None:
    """Why a chunk file cannot be trusted (None if it can).

    Parameters
    ----------
    path : pathlib.Path
    index : int
        The chunk it must be.
    rows : int or None
        How many rows it must hold (None: as many as its own metadata says).
    spec_hash : str
        The sweep's hash (in the file's metadata); its first 12 characters are enough for a file
        the manifest does not list.
    checksum : str, optional
        SHA-256 recorded in the manifest. Without one, every page is read and its CRC-32
        checked (a file written without page checksums is not trusted).
    columns : sequence of str, optional
        The column names it must have, in order.
    """
    return _verified(path, index, rows, spec_hash, checksum, columns)[1]


def _verified(path: pathlib.Path, index: int, rows: int | None, spec_hash: str, checksum: str | None,
              columns: Sequence[str] | None, read: Sequence[str] | None = ()) -> tuple[Any, str | None]:
    """``(table, problem)``: the verification of :func:`verify_chunk`, and the rows read (the
    columns ``read``; None: all; ``()``: none unless the check reads them anyway)."""
    import pyarrow.parquet as pq

    try:
        if checksum is not None and file_checksum(path) != checksum:
            return None, "its checksum differs from the manifest's"
        meta = pq.read_metadata(path)
        info = {k.decode(): v.decode() for k, v in (meta.metadata or {}).items()}
    except Exception as error:  # OSError, or pyarrow's own ArrowInvalid for a damaged file
        return None, f"it cannot be read as Parquet ({type(error).__name__})"
    own = info.get("handling_sweep_hash", "")
    if len(own) != 64 or not own.startswith(spec_hash):
        return None, "it belongs to another sweep specification"
    if info.get("chunk") != str(index):
        return None, f"it holds chunk {info.get('chunk')}, not chunk {index}"
    if rows is None:
        rows = int(info["rows"]) if info.get("rows", "").isdigit() else -1
    if meta.num_rows != rows:
        return None, f"it holds {meta.num_rows} rows, not {rows}"
    if columns is not None and list(meta.schema.to_arrow_schema().names) != list(columns):
        return None, "its columns are not the sweep's"
    table = None
    if checksum is None:
        if info.get(PAGE_CHECKSUMS) != "crc32":
            return None, "the manifest does not record it and it has no page checksums to verify it by"
        try:  # every page, its CRC-32 checked
            table = pq.read_table(path, page_checksum_verification=True)
        except Exception as error:
            return None, f"a page fails its checksum or cannot be read ({type(error).__name__}: {error})"
        if table.num_rows != rows:
            return None, f"it holds {table.num_rows} rows, not {rows}"
        if read is not None:
            table = table.select(list(read)) if read else None
    elif read != ():
        try:
            table = pq.read_table(path, columns=list(read) if read is not None else None,
                                  page_checksum_verification=True)
        except Exception as error:
            return None, f"it cannot be read as Parquet ({type(error).__name__})"
    return (table.replace_schema_metadata(None) if table is not None else None), None


def read_results(out: str | os.PathLike[str], columns: Sequence[str] | None = None, *,
                 log: Callable[[str], None] | None = None) -> Any:
    """All rows of a sweep's output folder as one ``pyarrow.Table``, in sweep order.

    Every chunk file is verified before its rows are read (:func:`verify_chunk`): against the
    manifest's SHA-256 where it recorded the chunk, else by the checksums of its pages — so the
    chunks finished before a kill -9 that the manifest had not recorded yet are read too, and so
    is a folder whose manifest is gone (the columns are then the files' own).

    Parameters
    ----------
    out : path-like
        The output folder of :func:`~handling.sweep.run_sweep`.
    columns : sequence of str, optional
        Read only these columns.
    log : callable, optional
        Receives a warning for each chunk file left out (foreign, damaged, unverifiable), for a
        missing manifest, and for chunks of the sweep that have no rows (default: the package's
        notices, :mod:`handling.notices`).

    Returns
    -------
    pyarrow.Table
        ``.to_pandas()`` gives a DataFrame. Chunks that failed, are missing or damaged are absent
        (the warnings say which; run the sweep again to compute them).

    Raises
    ------
    SpecificationError
        If the folder holds no sweep results, or a column is not one of them.
    """
    import pyarrow as pa

    log = log or (lambda text: notice(text, once=False))
    folder = pathlib.Path(out)
    manifest = read_manifest(folder)
    files = chunk_files(folder)
    if manifest is not None:
        spec_hash, names = manifest["spec_hash"], [c[0] for c in manifest["columns"]]
        records = {c["index"]: c for c in manifest.get("chunks", []) if isinstance(c, dict) and "index" in c}
    else:
        prefixes = sorted({prefix for _, prefix, _ in files})
        if not prefixes:
            raise SpecificationError(f"{folder} holds no sweep results (no readable {MANIFEST} and no chunk files)")
        if len(prefixes) > 1:
            raise SpecificationError(f"{folder} has no readable {MANIFEST} and holds the chunk files of "
                                     f"{len(prefixes)} sweeps ({', '.join(prefixes)}); run the sweep again to "
                                     "rebuild it, or move the files of the other sweeps away")
        spec_hash, names, records = prefixes[0], None, {}
        log(f"{folder} has no readable {MANIFEST}: reading its {len(files)} chunk files, each verified by the "
            "checksums of its pages")
    if names is not None:
        _check_columns(folder, columns, names)
    tables = []
    for index, prefix, path in files:
        if prefix != spec_hash[:12]:
            log(f"left out {path.name}: it belongs to another sweep specification")
            continue
        record = records.get(index) or {}
        done = record.get("status") == "done" and isinstance(record.get("rows"), int)
        read = list(columns) if columns is not None and names is not None else None
        table, problem = _verified(path, index, record["rows"] if done else None, spec_hash,
                                   record.get("sha256") if done else None, names, read)
        if problem is not None:
            log(f"left out {path.name}: {problem}; run the sweep again to compute it")
            continue
        if names is None:  # no manifest: the first file trusted gives the columns
            names = table.column_names
            _check_columns(folder, columns, names)
        if columns is not None and table.column_names != list(columns):
            table = table.select(list(columns))
        tables.append(table)
    if manifest is not None:
        expected = len(records)
        if expected and len(tables) < expected:
            log(f"{folder}: {expected - len(tables)} of {expected} chunks have no rows (not computed yet, failed, "
                "or left out); run the sweep again to compute only those")
    if not tables:
        if names is None:
            raise SpecificationError(f"{folder} holds no sweep results: no chunk file can be trusted")
        assert manifest is not None  # the column names came from it
        kinds: dict[str, str] = dict(tuple(c) for c in manifest["columns"])
        types = _arrow_types()
        schema = pa.schema([pa.field(name, types[kinds[name]]) for name in (columns or names)])
        return schema.empty_table()
    return pa.concat_tables(tables)


def _check_columns(folder: pathlib.Path, columns: Sequence[str] | None, names: Sequence[str]) -> None:
    unknown = [c for c in columns or () if c not in names]
    if unknown:
        raise SpecificationError(f"{unknown[0]!r} is not a column of {folder}; the columns are {', '.join(names)}")


def read_manifest(folder: pathlib.Path) -> dict[str, Any] | None:
    """The manifest of a folder, or None if it is missing or unreadable."""
    path = folder / MANIFEST
    try:
        if not path.is_file():
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError):
        return None
    if not isinstance(data, dict) or not isinstance(data.get("spec_hash"), str) or not isinstance(
            data.get("columns"), list):
        return None
    return data


def write_json(path: pathlib.Path, data: dict[str, Any]) -> None:
    """Write the manifest atomically: one line per top-level key, one line per chunk."""
    lines = []
    for key, value in data.items():
        if isinstance(value, list) and value and all(isinstance(v, (dict, list)) for v in value):
            items = ",\n    ".join(json.dumps(v, allow_nan=True) for v in value)
            lines.append(f"  {json.dumps(key)}: [\n    {items}\n  ]")
        else:
            lines.append(f"  {json.dumps(key)}: {json.dumps(value, allow_nan=True)}")
    with atomic_write(path, "w", "manifest") as handle:
        handle.write("{\n" + ",\n".join(lines) + "\n}\n")


def write_combined_csv(folder: pathlib.Path, files: list[pathlib.Path], kinds: Sequence[tuple[str, str]],
                       target: str | os.PathLike[str] | None = None) -> str | os.PathLike[str]:
    """Every row of the chunk files in one CSV file (``target``; default ``_results.csv`` in
    ``folder``; ``-``: standard output), atomically; returns where it went."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    target = folder / COMBINED_CSV if target is None else target
    with atomic_write(target, "wb", "CSV file") as handle:
        writer = None
        try:
            for path in files:
                table = pq.read_table(path).replace_schema_metadata(None)
                if writer is None:
                    writer = pacsv.CSVWriter(handle, table.schema)
                writer.write_table(table)
            if writer is None:
                handle.write((",".join(f'"{name}"' for name, _ in kinds) + "\n").encode("utf-8"))
        finally:
            if writer is not None:
                writer.close()
    return target


def count_failures(path: pathlib.Path) -> int:
    """Points without a steady state in a chunk file."""
    import pyarrow.parquet as pq

    column = pq.read_table(path, columns=["success"]).column("success").to_pylist()
    return sum(1 for value in column if not value)


__all__ = ["CHUNK_FILE", "COMBINED_CSV", "MANIFEST", "PAGE_CHECKSUMS", "PathError", "STORAGE", "arrow_table",
           "chunk_files", "chunk_name", "count_failures", "file_checksum", "read_manifest", "read_results", "verify_chunk",
           "write_chunk", "write_combined_csv", "write_json"]
