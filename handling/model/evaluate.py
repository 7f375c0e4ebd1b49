"""Calling a CasADi Function on NumPy arrays without conversions.

Converting a large dense result of a CasADi Function to NumPy (``DM.full()``) costs as much as
computing it; :func:`evaluate` uses CasADi's zero-copy ``Function.buffer`` interface instead and
writes the results straight into NumPy arrays — given ones, or new ones.
"""

from __future__ import annotations

from collections import OrderedDict
from typing import Callable, Hashable, Sequence

import casadi as ca
import numpy as np

from .. import interrupts
from ..errors import HandlingError
from ..typing import FloatArray
from .graph import VehicleModel


def _flat(array: np.ndarray) -> memoryview:
    """A writable, contiguous column-major view of ``array`` (no copy), for a result buffer."""
    flat = array.reshape(-1, order="F")
    if not np.shares_memory(flat, array):  # pragma: no cover - callers pass column-major blocks
        raise HandlingError("internal: a result buffer must be a contiguous column-major block")
    return memoryview(flat)  # type: ignore[arg-type]  # numpy's stubs give ndarray a buffer from Python 3.12 on


#: Input and output sizes of recently evaluated Functions, keyed by ``id`` (each entry keeps its
#: Function alive, so an id is not reused while cached). Asking CasADi costs microseconds per
#: call, which a single trim notices.
_SIZES: OrderedDict[int, tuple] = OrderedDict()
_SIZES_KEPT = 256


def _sizes(function: ca.Function) -> tuple[list[int], list[tuple[int, int]], list[int]]:
    entry = _SIZES.get(id(function))
    if entry is None or entry[0] is not function:
        entry = (function, [function.nnz_in(i) for i in range(function.n_in())],
                 [function.size_out(i) for i in range(function.n_out())],
                 [function.nnz_out(i) for i in range(function.n_out())])
        _SIZES[id(function)] = entry
        if len(_SIZES) > _SIZES_KEPT:
            _SIZES.popitem(last=False)
    return entry[1], entry[2], entry[3]


def evaluate(function: ca.Function, arguments: Sequence, results: Sequence[np.ndarray] | None = None
             ) -> list[np.ndarray]:
    """Evaluate a dense Function on NumPy arrays straight into NumPy arrays.

    Parameters
    ----------
    function : casadi.Function
    arguments : sequence of array_like
        One per input, with as many values as the input has (column-major order).
    results : sequence of numpy.ndarray, optional
        Column-major (``order="F"``) blocks to write the outputs into, one per output, each of the
        output's shape; default new arrays.

    Returns
    -------
    list of numpy.ndarray
        The outputs, shaped as the Function's (the given blocks, where given).
    """
    nnz_in, shapes_out, nnz_out = _sizes(function)
    buffer, call = function.buffer()
    keep = []
    for i, value in enumerate(arguments):
        data = np.array(np.asarray(value, dtype=float).ravel(order="F"))
        if data.size != nnz_in[i]:
            raise HandlingError(f"internal: argument {i} of {function.name()} has {data.size} values, "
                                f"expected {nnz_in[i]}")
        keep.append(data)
        # casadi's stubs ask for the size beside the buffer (its binding takes it from the memoryview)
        buffer.set_arg(i, memoryview(data))  # type: ignore[call-arg, arg-type]  # and numpy's: see _flat
    out = []
    for i, shape in enumerate(shapes_out):
        block = results[i] if results is not None else np.zeros(shape, order="F")
        if block.shape != shape or block.size != nnz_out[i]:
            raise HandlingError(f"internal: result {i} of {function.name()} has shape {block.shape}, "
                                f"expected {shape}")
        out.append(block)
        buffer.set_res(i, _flat(block))  # type: ignore[call-arg]  # the size from the memoryview, as set_arg
    call()
    return out


#: Points per call of a mapped Function (bounded memory; a progress bar and Ctrl-C between calls).
BLOCK = 4096


#: Fewer points than this per call are mapped serially: a threaded map starts its threads at every
#: call (about 150 µs on the project's 2-core machine), more than a few hundred trims' worth of
#: work split in two wins back (8RWTV trim point, compiled: 39 points 189 µs serial, 222 µs on two
#: threads; 320 points 1.38 ms against 0.84 ms)
THREADED_AT = 256


def mapped(model: VehicleModel, point: ca.Function, key: Hashable, n: int, threads: int) -> ca.Function:
    """``point`` mapped over ``n`` points on ``threads`` threads (serially below
    :data:`THREADED_AT` points), memoised on ``model``."""
    if n == 1:
        return point
    if n < THREADED_AT:
        threads = 1
    kind = "compiled" if point.is_a("External") else "vm"
    return model.function(("map", key, kind, n, threads),
                          lambda: point.map(n, "thread", threads) if threads > 1 else point.map(n))


def evaluate_points(model: VehicleModel, point: ca.Function, key: Hashable, columns: Sequence[FloatArray], threads: int,
                    after_block: Callable[[int], object] | None = None) -> list[FloatArray]:
    """Evaluate a one-point Function on N points, block by block, straight into NumPy arrays.

    Parameters
    ----------
    model : VehicleModel
        Memoises the mapped Functions (under ``key``).
    point : casadi.Function
        One point: every input and output a column.
    key : hashable
        Names ``point`` among the model's Functions.
    columns : sequence of numpy.ndarray
        One (rows, N) array per input, or a 1-D array for an input that is the same at every
        point (the parameters ``p``; repeated per block, not per point).
    threads : int
    after_block : callable, optional
        Called with the number of points of each finished block (a progress bar).

    Returns
    -------
    list of numpy.ndarray
        One (rows, N) column-major array per output ((rows, cols * N) for a matrix output: point
        k's matrix is columns k * cols to (k + 1) * cols). A block whose evaluation fails (CasADi
        reports an evaluation error) is NaN — callers verify every point — unless the failure is
        the user's interrupt, which is raised.
    """
    n = next(c.shape[1] for c in columns if np.ndim(c) == 2)
    widths = [point.size2_out(i) for i in range(point.n_out())]  # a matrix output maps to (rows, cols * N)
    outputs = [np.empty((point.size1_out(i), widths[i] * n), order="F") for i in range(point.n_out())]
    repeated = {k: np.repeat(np.asarray(c, dtype=float)[:, None], min(n, BLOCK), axis=1)
                for k, c in enumerate(columns) if np.ndim(c) == 1}
    for start in range(0, n, BLOCK):
        stop = min(start + BLOCK, n)
        blocks = [out[:, start * width:stop * width] for out, width in zip(outputs, widths)]
        arguments = [repeated[k][:, :stop - start] if k in repeated else c[:, start:stop]
                     for k, c in enumerate(columns)]
        with interrupts.solver_call() as call:
            evaluate(mapped(model, point, key, stop - start, threads), arguments, blocks)
        if call.failed:
            for block in blocks:
                block[...] = np.nan
        if after_block is not None:
            after_block(stop - start)
    return outputs
