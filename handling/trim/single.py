"""The one-point path of the trim engine: a single trim without the batch around it.

:meth:`TrimEngine.solve <handling.trim.engine.TrimEngine.solve>` asks :class:`OnePoint` first.
It runs the first pass of :meth:`~handling.trim.engine.TrimEngine.run` for one point, with the
same rules, in the same order — :func:`~handling.trim.acceptance.precheck`,
:func:`~handling.trim.guess.initial_guess`, the fused Newton point
(:func:`~handling.trim.residual.point_function`, the batched pass's Function itself), the trust
region (:meth:`TrimEngine.within_trust <handling.trim.engine.TrimEngine.within_trust>`), :func:`~handling.trim.acceptance.verify`
and the one-step certificate (:func:`~handling.trim.connected.one_step`) — but calls the
Function through buffers set up once per thread and builds the :class:`TrimResult` directly,
without the run's per-point arrays. It answers only when that first pass decides the point: a
verified steady state, certified where the run would certify it. Everything else (a point the
prechecks refuse, a Newton solve that misses, a root the one step does not certify) is left to
:meth:`~handling.trim.engine.TrimEngine.run`, which decides it as it always did. So a single
trim gives what the batch of one gives, number for number (``tests/test_parity.py``).
"""

from __future__ import annotations

import threading
from typing import Protocol

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import interrupts
from ..model import LinearCriteria, VehicleModel
from ..typing import FloatArray
from ..vehicle import Vehicle
from . import connected as branch
from .acceptance import precheck, success_message, verify
from .guess import initial_guess
from .options import TrimOptions
from .result import TrimResult, steady_result
from .spec import Specification, check_guess, straight_origin


class Engine(Protocol):
    """What the one-point path uses of its :class:`~handling.trim.engine.TrimEngine`."""

    vehicle: Vehicle
    model: VehicleModel
    p: FloatArray
    options: TrimOptions
    linear: LinearCriteria

    def _point(self, keys: tuple[str, str], points: int = 1) -> ca.Function: ...
    def within_trust(self, keys: tuple[str, str], start: FloatArray, w: FloatArray) -> NDArray[np.bool_]: ...


class _Kernel:
    """One thread's buffers for one Function of one point: its inputs and outputs as NumPy
    arrays the Function reads and writes in place (CasADi's ``Function.buffer``, with its own
    work memory: a buffer is never shared between threads)."""

    __slots__ = ("function", "call", "buffer", "w0", "c", "p", "w", "residual", "y")

    def __init__(self, function: ca.Function, p: FloatArray) -> None:
        self.function = function
        self.buffer, self.call = function.buffer()
        self.w0, self.c = np.zeros(function.nnz_in(0)), np.zeros(function.nnz_in(1))
        self.p = np.array(p, dtype=float)
        self.w, self.residual, self.y = (np.zeros(function.nnz_out(i)) for i in range(3))
        for i, array in enumerate((self.w0, self.c, self.p)):
            self.buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg, arg-type]  # as in model.evaluate
        for i, array in enumerate((self.w, self.residual, self.y)):
            self.buffer.set_res(i, memoryview(array))  # type: ignore[call-arg, arg-type]


class OnePoint:
    """The one-point path of one engine (see the module docstring); serves several threads."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self._local = threading.local()  # per thread: {keys: _Kernel}

    def _kernel(self, keys: tuple[str, str]) -> _Kernel:
        function = self.engine._point(keys)  # the run's own choice of compiled or not, asked every time
        kernels = self._local.__dict__.setdefault("kernels", {})
        kernel = kernels.get(keys)
        if kernel is None or kernel.function is not function:
            kernel = kernels[keys] = _Kernel(function, self.engine.p)
        return kernel

    def solve(self, spec: Specification, guess: ArrayLike | None = None) -> TrimResult | None:
        """The trim of the one point of ``spec`` when the first pass decides it (a verified,
        and where asked certified, steady state), else None: the full run decides it."""
        engine = self.engine
        vehicle, model = engine.vehicle, engine.model
        codes, direction, _ = precheck(vehicle, spec)
        if codes[0] != "ok":
            return None
        start = (initial_guess(vehicle, engine.linear, spec, direction) if guess is None
                 else check_guess(guess, 1, model.trim_layout.base))
        kernel = self._kernel(spec.keys)
        kernel.w0[:] = start[:, 0]
        kernel.c[:] = spec.values[:, 0]
        with interrupts.solver_call() as call:
            kernel.call()
        if call.failed:
            return None
        w, residual, y = kernel.w.copy(), float(kernel.residual[0]), kernel.y.copy()
        if not engine.within_trust(spec.keys, start, w[:, None])[0]:
            return None
        if verify(model, engine.options, spec, w[:, None], np.array([residual]), y[:, None], direction)[0] != "ok":
            return None
        connected: bool | None = None
        if (guess is None and engine.options.connected_only and direction[0] != 0
                and straight_origin(vehicle, spec.keys, spec.values) is not None):
            if not branch.one_step(model, engine.p, w[:, None], start)[0]:
                return None  # the run follows it from straight driving
            connected = True
        return steady_result(vehicle.name, spec.point(0), success_message(w), w, residual,
                             dict(zip(model.output_names, y.tolist())), model, solved_by="batch", connected=connected)


__all__ = ["OnePoint"]
