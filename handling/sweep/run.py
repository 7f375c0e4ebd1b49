"""Running a sweep: every missing chunk, locally or on a Dask cluster, into a restartable folder.

:func:`run_sweep` cuts the specification into chunks (:meth:`SweepSpec.chunks`), checks which
chunks the output folder already holds — each file verified (:func:`~handling.sweep.storage.verify_chunk`)
before it is trusted — and solves the others (:func:`~handling.sweep.chunks.solve_chunk`), one
after the other on this machine (each batched over every core) or as tasks of a Dask cluster;
the chunking is the same either way, and so are the rows. Every finished chunk is written at
once (atomically, with page checksums) and recorded in the manifest as it finishes — the manifest
is rewritten after each chunk, atomically, except that a very large manifest is rewritten at most
as often as keeps its writing under a tenth of the run, several chunks at a time. A chunk file
that the manifest does not list yet (a kill -9 between the two) is verified by its page checksums
and kept, by the next run and by :func:`~handling.sweep.storage.read_results`: nothing finished is
lost. A chunk that raises is reported and the others kept; Ctrl-C or SIGTERM stops the run within
a chunk's time, writes the manifest and passes the interrupt on; a full disk stops it with the path
and the reason. Run again to compute only what is missing.
"""

from __future__ import annotations

import contextlib
import math
import os
import pathlib
import re
import sys
import time
import traceback
import uuid
from dataclasses import dataclass, field
from collections.abc import Iterable, Mapping, Sized
from typing import Any, Callable, Protocol, Sequence

from .. import __version__, interrupts
from ..errors import HandlingError, PathError, SpecificationError
from ..notices import notice
from ..tabular import path_error, remove_stale_temporaries
from ..trim.engine import compile_for
from .chunks import ChunkOutput, ChunkTask, solve_chunk, worker_info
from .spec import INSTALL_HINT, Chunk, SweepSpec, load_spec, parse_spec, show_value
from .storage import (COMBINED_CSV, MANIFEST, STORAGE, chunk_files, chunk_name, count_failures, file_checksum,
                      read_manifest, read_results, verify_chunk, write_chunk, write_combined_csv, write_json)
from .variations import Setting

#: The manifest is rewritten after a chunk unless the last write took more than this fraction of
#: the time since (a sweep of very many chunks: then several chunks are recorded per write).
MANIFEST_SHARE = 0.1

#: Scheduler addresses Dask understands: ``tcp://host:port`` (or another protocol), or ``host:port``.
class ProgressBar(Protocol):
    """The chunks' progress bar: a tqdm bar, or one that shows nothing."""

    def update(self, n: int = 1) -> object: ...
    def set_postfix_str(self, text: str) -> object: ...
    def close(self) -> None: ...


SCHEDULER_ADDRESS = re.compile(r"^(?:(?:tcp|tls|inproc|ucx|ws|wss)://[^\s/][^\s]*|[A-Za-z0-9_.\-\[\]]+:\d+)$")


@dataclass(frozen=True)
class ChunkFailure:
    """A chunk that raised instead of returning rows.

    Attributes
    ----------
    index, variant : int
    start, stop : int
        Its block of points.
    values : dict
        The variant's varied parameters.
    error : str
        ``ExceptionType: message``.
    details : str
        The traceback, where there is one.
    """

    index: int
    variant: int
    start: int
    stop: int
    values: dict[str, Setting]
    error: str
    details: str = field(default="", repr=False)

    def describe(self) -> str:
        values = ", ".join(f"{k} = {show_value(v)}" for k, v in self.values.items()) or "base vehicle"
        return (f"chunk {self.index} (variant {self.variant}: {values}; points {self.start}..{self.stop - 1}) "
                f"failed: {self.error}")


@dataclass
class SweepResult:
    """What a sweep did.

    Attributes
    ----------
    success : bool
        True when every chunk has its rows (points without a steady state are rows too, with
        ``success = False``; they do not make the sweep fail).
    message : str
        One line saying so.
    out : pathlib.Path
        The output folder.
    spec_hash : str
    storage : str
        Format of the chunk files (``"parquet"``).
    mode : str
        ``"local"`` or ``"dask <scheduler address>"``.
    chunks : int
        Chunks in the sweep.
    computed : int
        Chunks solved by this run.
    reused : int
        Chunks whose verified file was already there (an earlier run) and were not recomputed.
    damaged : int
        Chunk files that failed verification and were recomputed.
    failed : list of ChunkFailure
    points : int
        Points in the sweep.
    points_computed : int
        Points solved by this run.
    point_failures : int
        Points without a steady state, over every chunk that has its rows.
    elapsed : float
        Wall time of this run, s.
    files : list of pathlib.Path
        The chunk files, in order.
    csv : pathlib.Path or None
        The combined CSV file, if written.
    notes : list of str
        Notices given during the run.
    """

    success: bool
    message: str
    out: pathlib.Path
    spec_hash: str
    storage: str
    mode: str
    chunks: int
    computed: int
    reused: int
    failed: list[ChunkFailure]
    points: int
    points_computed: int
    point_failures: int
    elapsed: float
    files: list[pathlib.Path]
    csv: str | os.PathLike[str] | None = None
    notes: list[str] = field(default_factory=list)
    damaged: int = 0

    @property
    def points_per_second(self) -> float:
        """Points solved by this run per second of wall time."""
        return self.points_computed / self.elapsed if self.elapsed > 0 else math.nan

    def summary(self) -> str:
        """A few lines for the terminal."""
        lines = [f"{self.points} points in {self.chunks} chunks ({self.mode}): {self.computed} chunks computed, "
                 f"{self.reused} reused from an earlier run, {len(self.failed)} failed"
                 + (f" ({self.damaged} damaged chunk files recomputed)" if self.damaged else ""),
                 f"{self.point_failures} points without a steady state (success = false, reason in 'reason' and "
                 "'message')",
                 f"{self.points_computed} points in {self.elapsed:.1f} s: {self.points_per_second:,.0f} points/s"
                 if self.points_computed else f"nothing to compute ({self.elapsed:.1f} s)",
                 f"results: {self.out}/ ({self.storage}, one file per chunk; {MANIFEST})"]
        if self.csv is not None:
            lines.append(f"combined CSV: {self.csv}")
        return "\n".join(lines)

    def table(self, columns: Sequence[str] | None = None) -> Any:
        """The rows as a ``pyarrow.Table`` (see :func:`read_results`)."""
        return read_results(self.out, columns)


def check_scheduler(address: str) -> str:
    """A Dask scheduler address, checked for form (``tcp://host:8786``, ``host:8786``).

    Raises
    ------
    SpecificationError
        Naming the address and the form expected.
    """
    if not isinstance(address, str) or not SCHEDULER_ADDRESS.match(address.strip()) or " " in address:
        raise SpecificationError(f"--scheduler {address!r} is not a Dask scheduler address; write it as "
                                 "tcp://HOST:PORT (for example tcp://10.0.0.5:8786)")
    return address.strip()


def _client(scheduler: Any, connect_timeout: float = 20.0) -> tuple[Any, bool]:
    """A Dask client for an address (we own it) or the client given (the caller owns it)."""
    try:
        import distributed  # noqa: F401
    except ImportError:
        raise SpecificationError(f"running on a Dask cluster needs dask[distributed]: {INSTALL_HINT}") from None
    from distributed import Client

    if not isinstance(scheduler, str):
        if not isinstance(scheduler, Client):
            raise SpecificationError(f"client must be a dask.distributed.Client, got {type(scheduler).__name__}")
        return scheduler, False
    address = check_scheduler(scheduler)
    try:
        return Client(address, timeout=f"{connect_timeout}s", set_as_default=False), True
    except KeyboardInterrupt:
        raise
    except Exception as error:  # OSError, TimeoutError, ValueError: one message, no traceback
        raise HandlingError(f"cannot connect to the Dask scheduler at {address} within {connect_timeout:g} s "
                            f"({type(error).__name__}: {error}); check the address and that the scheduler "
                            "runs") from None


def _check_workers(client: Any) -> list[dict[str, Any]]:
    try:
        client.wait_for_workers(1, timeout=60)
    except Exception as error:
        raise HandlingError(f"the Dask cluster has no workers ({type(error).__name__}: {error})") from None
    try:
        info = client.run(worker_info)
    except Exception as error:
        raise HandlingError(f"the Dask workers cannot run handling ({type(error).__name__}: {error}); install "
                            f"handling {__version__} on every worker") from None
    for address, data in info.items():
        if data.get("handling") != __version__:
            raise HandlingError(f"the Dask worker {address} has handling {data.get('handling')}, this machine "
                                f"{__version__}: install the same version everywhere so that the results agree")
    return list(info.values())


def _progress(total: int, initial: int, enabled: bool | None) -> ProgressBar:
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        class _Quiet:
            def update(self, n: int = 1) -> None:
                pass

            def set_postfix_str(self, text: str) -> None:
                pass

            def close(self) -> None:
                pass
        return _Quiet()
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="chunk", file=sys.stderr, leave=False, dynamic_ncols=True)


def _error_text(error: BaseException) -> str:
    return f"{type(error).__name__}: {error}"


def _prepare_folder(folder: pathlib.Path) -> None:
    """Create the output folder; a clean :class:`PathError` if it cannot be made or written."""
    if folder.exists() and not folder.is_dir():
        raise PathError(f"--out {str(folder)!r} is a file, not a folder; name a folder for the results")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise path_error(folder, error, "create the output folder") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise PathError(f"cannot write in the output folder {str(folder)!r}: permission denied; choose a writable "
                        "folder")


def run_sweep(spec: SweepSpec | str | os.PathLike[str], out: str | os.PathLike[str], *, client: Any = None,
              scheduler: str | None = None, csv: bool | str | os.PathLike[str] = False, progress: bool | None = None,
              threads: int | None = None, overwrite: bool = False, connect_timeout: float = 20.0,
              log: Callable[[str], None] | None = None) -> SweepResult:
    """Run a sweep: every missing chunk, locally or on a Dask cluster; write the results.

    Parameters
    ----------
    spec : SweepSpec, path-like or dict
        The specification (a file path is read with :func:`load_spec`).
    out : path-like
        Output folder (created). A folder that already holds this sweep's chunks is continued:
        only the missing or damaged chunks are computed.
    client : dask.distributed.Client, optional
        Run the chunks on this cluster (the caller keeps the client open).
    scheduler : str, optional
        Address of a Dask scheduler (``tcp://host:8786``); the client is opened and closed here.
    csv : bool or path-like
        Also write every row into one CSV file: True, ``_results.csv`` in ``out``; a path, that file
        (``-``: standard output).
    progress : bool or None
        Progress bar over chunks on stderr; None: only when stderr is a terminal.
    threads : int, optional
        Threads of each chunk's batched trim; default every core locally, 1 on a cluster (its
        workers run chunks side by side). The results do not depend on it.
    overwrite : bool
        Replace the results of another specification in ``out`` (else that is an error).
    connect_timeout : float
        Seconds to wait for the scheduler at ``scheduler``.
    log : callable, optional
        Receives notices (default: the package's notices, :mod:`handling.notices`).

    Returns
    -------
    SweepResult

    Raises
    ------
    SpecificationError
        A malformed specification, ``out`` holding another sweep, Dask not installed, a malformed
        scheduler address.
    PathError
        ``out`` cannot be created or written (also mid-run, e.g. a full disk: the finished chunks
        are kept).
    HandlingError
        The scheduler cannot be reached, or its workers cannot run handling.
    KeyboardInterrupt
        Passed on after the finished chunks and the manifest are written.
    """
    log = log or (lambda text: notice(text, once=False))
    if isinstance(spec, SweepSpec):
        pass
    elif isinstance(spec, dict):
        spec = parse_spec(spec)
    else:
        spec = load_spec(spec)
    if client is not None and scheduler is not None:
        raise SpecificationError("give either a Dask client or a scheduler address, not both")
    if scheduler is not None:
        check_scheduler(scheduler)
    if threads is not None and (isinstance(threads, bool) or not isinstance(threads, int) or threads < 1):
        raise SpecificationError(f"threads must be an integer >= 1, got {threads!r}")
    folder = pathlib.Path(out)
    _prepare_folder(folder)
    spec_hash = spec.hash
    notes: list[str] = []
    _claim_folder(folder, spec, spec_hash, overwrite)
    kinds = tuple(spec.columns())
    chunks = spec.chunks()
    status, done, damaged = _verified_chunks(folder, spec_hash, chunks, kinds, notes, log)
    pending = [chunk for chunk in chunks if chunk.index not in done]
    mode = "local"
    own_client, dask_client = False, None
    if pending and (client is not None or scheduler is not None):
        dask_client, own_client = _client(client if client is not None else scheduler, connect_timeout)
        mode = f"dask {dask_client.scheduler.address}"
    threads = threads or (1 if dask_client is not None else (os.cpu_count() or 1))
    ledger = _Ledger(folder, spec, spec_hash, kinds, chunks, status, mode)

    def task(chunk: Chunk) -> ChunkTask:  # compiled as a batch of the whole sweep's points would be
        return ChunkTask(chunk=chunk, vehicle=spec.variants[chunk.variant],
                         values=tuple(spec.variant_values(chunk.variant).items()), point_keys=spec.point_keys,
                         point_axes=spec.point_axes, outputs=spec.outputs,
                         model_outputs=spec.model_outputs(chunk.variant), columns=kinds, threads=threads,
                         compiled=compile_for(spec.total_points, None))

    ledger.manifest("running", 0.0)
    bar = _progress(len(chunks), len(done), progress)
    state = "stopped"
    try:
        with interrupts.watch():
            if dask_client is None:
                _run_locally(pending, task, ledger, bar)
            else:
                _run_on_dask(dask_client, pending, task, ledger.record, ledger.fail, bar, ledger.failures)
        state = "finished"
    except KeyboardInterrupt:
        state = "interrupted"
        raise
    finally:
        bar.close()
        with contextlib.suppress(PathError):  # a full disk: the chunks already written are verified on restart
            ledger.manifest(state, ledger.elapsed())
        if own_client and dask_client is not None:
            with contextlib.suppress(Exception):
                dask_client.close()
    files = [folder / status[c.index]["file"] for c in chunks if status[c.index]["status"] == "done"]
    combined = (write_combined_csv(folder, files, kinds, None if csv is True else csv)
                if csv is not False and csv is not None else None)
    point_failures = _point_failures(folder, chunks, status)
    elapsed = ledger.elapsed()
    ledger.manifest("finished", elapsed)
    failures = ledger.failures
    points_computed = sum(c.size for c in pending if status[c.index]["status"] == "done")
    message = (f"all {len(chunks)} chunks have their rows" if not failures
               else f"{len(failures)} of {len(chunks)} chunks failed; run again to retry them")
    return SweepResult(success=not failures, message=message, out=folder, spec_hash=spec_hash, storage=STORAGE,
                       mode=mode, chunks=len(chunks), computed=ledger.computed, reused=len(done), failed=failures,
                       points=spec.total_points, points_computed=points_computed, point_failures=point_failures,
                       elapsed=elapsed, files=files, csv=combined, notes=notes, damaged=damaged)


def _point_failures(folder: pathlib.Path, chunks: Sequence[Chunk], status: Mapping[int, dict[str, Any]]) -> int:
    """The points without a steady state in every finished chunk (counted from a chunk's file
    where its record does not say)."""
    total = 0
    for chunk in chunks:
        entry = status[chunk.index]
        if entry["status"] == "done":
            if entry.get("failures") is None:
                entry["failures"] = count_failures(folder / entry["file"])
            total += entry["failures"]
    return total


def _verified_chunks(folder: pathlib.Path, spec_hash: str, chunks: Sequence[Chunk], kinds: Sequence[tuple[str, str]],
                     notes: list[str],
                     log: Callable[[str], None]) -> tuple[dict[int, dict[str, Any]], set[int], int]:
    """Every chunk's manifest record, the chunks whose files in ``folder`` are verified (kept),
    and how many files were damaged (removed, with a notice: computed again)."""
    remove_stale_temporaries(folder)  # a killed run's half-written files (never renamed into place)
    previous = read_manifest(folder) or {}
    records = {c["index"]: c for c in previous.get("chunks", []) if isinstance(c, dict) and "index" in c}
    existing = {index: path for index, file_hash, path in chunk_files(folder) if file_hash == spec_hash[:12]}
    status: dict[int, dict[str, Any]] = {}
    done: set[int] = set()
    damaged = 0
    for chunk in chunks:
        record = {"index": chunk.index, "variant": chunk.variant, "start": chunk.start, "stop": chunk.stop,
                  "file": chunk_name(chunk.index, spec_hash), "status": "pending"}
        path = existing.get(chunk.index)
        if path is not None:
            old = records.get(chunk.index, {})
            recorded = old.get("sha256") if old.get("status") == "done" else None
            problem = verify_chunk(path, chunk.index, chunk.size, spec_hash, recorded,
                                   [name for name, _ in kinds])
            if problem is None:  # a file the manifest did not record passed its page checksums
                done.add(chunk.index)
                record.update(status="done", rows=chunk.size, failures=old.get("failures") if recorded else None,
                              seconds=old.get("seconds"), worker=old.get("worker"),
                              sha256=recorded or file_checksum(path))
            else:
                damaged += 1
                text = f"chunk file {path.name} cannot be trusted ({problem}); computing the chunk again"
                notes.append(text)
                log(text)
                with contextlib.suppress(OSError):
                    path.unlink()
        status[chunk.index] = record
    return status, done, damaged


class _Ledger:
    """The manifest of a running sweep: every chunk's record, rewritten atomically as chunks
    finish (throttled: see MANIFEST_SHARE), the failures and the count of chunks computed."""

    def __init__(self, folder: pathlib.Path, spec: SweepSpec, spec_hash: str, kinds: Sequence[tuple[str, str]],
                 chunks: Sequence[Chunk], status: dict[int, dict[str, Any]], mode: str) -> None:
        self.folder, self.spec, self.spec_hash, self.kinds = folder, spec, spec_hash, kinds
        self.chunks, self.status, self.mode = chunks, status, mode
        self.path = folder / MANIFEST
        self.failures: list[ChunkFailure] = []
        self.computed = 0
        self.started = time.perf_counter()
        self.written_at, self.cost = 0.0, 0.0

    def elapsed(self) -> float:
        return time.perf_counter() - self.started

    def manifest(self, state: str, elapsed: float) -> None:
        spec = self.spec
        write_json(self.path, {
            "format": "handling-sweep/2", "spec_hash": self.spec_hash, "state": state, "source": spec.source,
            "description": spec.description, "handling": __version__, "storage": STORAGE, "mode": self.mode,
            "columns": [list(c) for c in self.kinds], "spec": spec.canonical(), "points": spec.total_points,
            "elapsed_this_run": elapsed, "chunks": [self.status[c.index] for c in self.chunks]})

    def checkpoint(self) -> None:
        """The manifest with every chunk finished so far (at most MANIFEST_SHARE of the time)."""
        now = time.perf_counter()
        if now - self.written_at >= self.cost / MANIFEST_SHARE:
            self.manifest("running", now - self.started)
            self.written_at = time.perf_counter()
            self.cost = self.written_at - now

    def record(self, output: ChunkOutput) -> None:
        _, checksum = write_chunk(self.folder, output, self.kinds, self.spec_hash)
        self.status[output.chunk.index].update(status="done", rows=output.chunk.size, failures=output.failures,
                                               seconds=round(output.seconds, 6), worker=output.worker,
                                               passes=output.passes, sha256=checksum, error=None)
        self.computed += 1
        self.checkpoint()

    def fail(self, chunk: Chunk, error: BaseException | str, details: str = "") -> None:
        text = error if isinstance(error, str) else _error_text(error)
        self.failures.append(ChunkFailure(chunk.index, chunk.variant, chunk.start, chunk.stop,
                                          self.spec.variant_values(chunk.variant), text, details))
        self.status[chunk.index].update(status="failed", error=text)
        self.checkpoint()


def _run_locally(pending: Iterable[Chunk], task: Callable[[Chunk], ChunkTask], ledger: _Ledger,
                 bar: ProgressBar) -> None:
    """Each pending chunk in this process; a failing chunk is reported and the others go on."""
    for chunk in pending:
        try:
            output = solve_chunk(task(chunk))
        except (KeyboardInterrupt, PathError):
            raise
        except Exception as error:
            stop = interrupts.disguised(error)  # Ctrl-C inside compiled code surfaces as another error
            if stop is not None:
                raise stop from error
            ledger.fail(chunk, error, traceback.format_exc())
        else:
            ledger.record(output)
        bar.update(1)
        if ledger.failures:
            bar.set_postfix_str(f"{len(ledger.failures)} failed")


def _claim_folder(folder: pathlib.Path, spec: SweepSpec, spec_hash: str, overwrite: bool) -> None:
    """Refuse (or, with overwrite, clear) a folder that holds another specification's results."""
    manifest = read_manifest(folder)
    foreign = [path for _, file_hash, path in chunk_files(folder) if file_hash != spec_hash[:12]]
    other = manifest is not None and manifest.get("spec_hash") != spec_hash
    if not (foreign or other):
        return
    if not overwrite:
        old = manifest.get("spec_hash", "?")[:12] if other and manifest is not None else foreign[0].name.split("-")[2].split(".")[0]
        raise SpecificationError(
            f"{folder} holds the results of another sweep specification (hash {old}, this one {spec_hash[:12]}); "
            "choose another output folder, or overwrite them (--overwrite)")
    try:
        for path in foreign:
            path.unlink()
        for name in (MANIFEST, COMBINED_CSV):
            if (folder / name).exists():
                (folder / name).unlink()
    except OSError as error:
        raise path_error(folder, error, "clear the output folder") from None


def _run_on_dask(client: Any, pending: list[Chunk], task: Callable[[Chunk], ChunkTask],
                 record: Callable[[ChunkOutput], None], fail: Callable[..., None], bar: ProgressBar,
                 failures: Sized) -> None:
    """Submit the chunks to the cluster, a bounded window at a time, and collect them as they finish."""
    from distributed import as_completed

    if not pending:
        return
    _check_workers(client)
    slots = max(sum(client.nthreads().values()), 1)
    window = max(2 * slots, 4)
    token = uuid.uuid4().hex[:8]
    queue = list(pending)
    by_key: dict[str, Chunk] = {}

    def submit(chunk: Chunk) -> Any:
        future = client.submit(solve_chunk, task(chunk), key=f"handling-sweep-{token}-chunk-{chunk.index}",
                               pure=False)
        by_key[future.key] = chunk
        return future

    first = [submit(queue.pop(0)) for _ in range(min(window, len(queue)))]
    running = as_completed(first, loop=client.loop)
    try:
        for future in running:
            chunk = by_key.pop(future.key)
            if future.status == "finished":
                try:
                    output = future.result()
                except Exception as error:  # pragma: no cover - finished futures hold results
                    fail(chunk, error)
                else:
                    record(output)
            else:
                problem = future.exception()
                details = "".join(traceback.format_tb(future.traceback())) if future.traceback() else ""
                fail(chunk, problem if problem is not None else f"the task ended as {future.status}", details)
            future.release()
            bar.update(1)
            if failures:
                bar.set_postfix_str(f"{len(failures)} failed")
            if queue:
                running.add(submit(queue.pop(0)))
    except BaseException:
        for future in list(running.futures):
            future.cancel()
        raise


__all__ = ["ChunkFailure", "SweepResult", "check_scheduler", "run_sweep"]
