"""One chunk of a sweep: one variant and a block of its points, trimmed in one batched call.

:func:`solve_chunk` is what runs on a worker (locally, or as a Dask task): it trims the chunk's
points with the vehicle's :class:`~handling.trim.TrimEngine` — the same batched, compiled
pipeline as every other door, so a row equals the single trim of its point — and, where the
specification asks for them, adds the stability outputs at every steady state.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from .. import __version__
from ..model.compiled import cache_dir, compiler
from ..stability import StabilityAnalyser
from ..tabular import object_column
from ..trim import TrimBatch, TrimEngine
from ..vehicle import Vehicle
from .spec import STABILITY_OUTPUTS, Chunk
from .variations import Setting

#: Test hook: called with the chunk index at the start of :func:`solve_chunk` (in local mode).
CHUNK_HOOK: Callable[[int], None] | None = None


@dataclass(frozen=True)
class ChunkTask:
    """Everything a worker needs to solve one chunk (picklable; sent to Dask workers).

    Attributes
    ----------
    chunk : Chunk
    vehicle : Vehicle
        The variant.
    values : tuple of (str, number)
        Its varied parameters (the columns), in order.
    point_keys : pair of str
    point_axes : pair of tuple of float
        The variant's full point axes; the chunk takes its block of their cross product.
    outputs : tuple of str
    model_outputs : tuple of str
        Those of ``outputs`` that the variant's model computes.
    columns : tuple of (str, str)
        The result columns and their kinds (:meth:`SweepSpec.columns`).
    threads : int
        Threads of the batched trim.
    compiled : bool or None
        The chunk engine's compile setting: that of a run of the whole sweep's points
        (:func:`~handling.trim.engine.compile_for`), so that a sweep of many small chunks runs compiled
        where a batch of its points would (each worker compiles once, or loads the disk cache).
    """

    chunk: Chunk
    vehicle: Vehicle
    values: tuple[tuple[str, Setting], ...]
    point_keys: tuple[str, str]
    point_axes: tuple[tuple[float, ...], tuple[float, ...]]
    outputs: tuple[str, ...]
    model_outputs: tuple[str, ...]
    columns: tuple[tuple[str, str], ...]
    threads: int
    compiled: bool | None = None


@dataclass
class ChunkOutput:
    """The rows of one solved chunk.

    Attributes
    ----------
    chunk : Chunk
    columns : dict
        Column name -> numpy array (one entry per point), ordered as the task's columns.
    failures : int
        Points without a steady state.
    seconds : float
        Time spent solving (on the worker).
    passes : dict
        How many points each pass of the batched trim solved.
    worker : str
        Host and process that solved it.
    """

    chunk: Chunk
    columns: dict[str, np.ndarray]
    failures: int
    seconds: float
    passes: dict[str, int]
    worker: str


def solve_chunk(task: ChunkTask) -> ChunkOutput:
    """Trim the points of one chunk (the function that runs on a worker).

    Returns
    -------
    ChunkOutput
        One entry per point in every column; a point without a steady state has
        ``success = False``, NaN outputs, its reason code in ``reason`` and its message in
        ``message``. A point is never lost for another point's sake.
    """
    if CHUNK_HOOK is not None:
        CHUNK_HOOK(task.chunk.index)
    started = time.perf_counter()
    chunk, vehicle = task.chunk, task.vehicle
    first, second = (np.asarray(axis, dtype=float) for axis in task.point_axes)
    index = np.arange(chunk.start, chunk.stop)
    a, b = first[index // second.size], second[index % second.size]
    engine = TrimEngine(vehicle, threads=task.threads, compiled=task.compiled)
    # the chunk keeps the outputs its columns take (the others are not computed)
    kept = [name for name, _ in task.columns if name in task.model_outputs]
    result = engine.run(engine.specification({task.point_keys[0]: a, task.point_keys[1]: b}), progress=False,
                        outputs=kept)
    n = index.size
    success = result.success
    stability = stability_columns(engine, result, task.outputs)
    values = dict(task.values)
    columns: dict[str, np.ndarray] = {}
    for name, kind in task.columns:
        if name == "variant":
            column = np.full(n, chunk.variant, dtype=np.int64)
        elif name == "point":
            column = index.astype(np.int64)
        elif name in values:
            column = np.full(n, values[name], dtype={"int": np.int64, "float": float}.get(kind, object))
        elif name == task.point_keys[0]:
            column = a
        elif name == task.point_keys[1]:
            column = b
        elif name == "success":
            column = success
        elif name == "reason":
            column = np.asarray(result.reasons, dtype=object)
        elif name == "message":
            column = np.array(["" if ok else message for ok, message in zip(success, result.messages)], dtype=object)
        elif name in stability:
            column = stability[name]
        elif name in task.model_outputs:
            column = result.output(name)
        elif name in result.input_names:
            column = result.inputs[:, result.input_names.index(name)]
        elif name == "yaw_rate":
            column = result.state[:, 2]
        elif name == "residual":
            column = result.residual
        elif kind == "str":  # an output this structure does not have
            column = object_column(n, "")
        else:
            column = np.full(n, np.nan)
        columns[name] = np.array(column, copy=True)
    return ChunkOutput(chunk=chunk, columns=columns, failures=int(n - success.sum()),
                       seconds=time.perf_counter() - started, passes=dict(result.passes), worker=worker_name())


def stability_columns(engine: TrimEngine, result: TrimBatch, outputs: Iterable[str]) -> dict[str, np.ndarray]:
    """Classification, S, K and the static margin at every steady state of a chunk, in one mapped
    call (:meth:`StabilityAnalyser.criteria <handling.stability.StabilityAnalyser.criteria>`);
    empty (nan, "") where the point has no steady state."""
    names = [name for name in outputs if name in STABILITY_OUTPUTS]
    if not names:
        return {}
    analyser = StabilityAnalyser(engine.vehicle, model=engine.model)
    criteria = analyser.criteria(result.state, result.inputs, compiled=engine.compiled, threads=engine.threads)
    source = {"classification": "classification", "S": "S", "K": "stability_factor", "static_margin": "static_margin"}
    failed = ~np.asarray(result.success, dtype=bool)
    columns = {}
    for name in names:
        column = np.array(criteria[source[name]], copy=True)
        column[failed] = "" if name == "classification" else np.nan
        columns[name] = column
    return columns


def worker_name() -> str:
    """Host and process of this worker."""
    return f"{socket.gethostname()}:{os.getpid()}"


def worker_info() -> dict[str, Any]:
    """What a worker has: package version, C compiler, cache folder (run on every Dask worker)."""
    return {"handling": __version__, "compiler": compiler(), "cache": str(cache_dir()), "worker": worker_name()}
