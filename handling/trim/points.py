"""What one run of the trim engine knows of each of its points, and the batch it becomes.

:class:`RunPoints` holds, for every point of one :meth:`~handling.trim.engine.TrimEngine.run`,
its code and message, the pass that solved it, its steady state once one is verified, whether it
is certified as connected to straight driving, and the nearest steady state of a failed
continuation. The engine's passes write into it; :meth:`RunPoints.batch` gives the
:class:`~handling.trim.result.TrimBatch`, also the partial one an interrupt carries.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import NDArray

from .. import interrupts
from ..model import VehicleModel
from ..tabular import object_column
from ..typing import FloatArray
from .acceptance import REASONS, success_message
from .outputs import OutputSource
from .result import TrimBatch, TrimResult
from .spec import Specification


class RunPoints:
    """The per-point state of one run (see the module docstring).

    Parameters
    ----------
    model : VehicleModel
        For the names of the inputs, outputs and contacts.
    vehicle_name : str
    spec : Specification
    codes, direction, messages
        The prechecks' codes, directions of travel and messages (:func:`~handling.trim.acceptance.precheck`),
        updated in place by the passes.
    """

    def __init__(self, model: VehicleModel, vehicle_name: str, spec: Specification, codes: NDArray[np.object_],
                 direction: FloatArray, messages: list[str | None], keep: Sequence[str] | None = None,
                 source: OutputSource | None = None) -> None:
        n = len(spec)
        self.model, self.vehicle_name, self.spec = model, vehicle_name, spec
        self.kept_outputs, self.source = keep, source  # the outputs the batch keeps (None: every one) and where the others come from
        self.unknowns = model.trim_layout.base  # a steady state's own unknowns
        self.codes, self.direction, self.messages = codes, direction, messages
        self.solved_by = object_column(n, "")
        self.iterations = np.zeros(n, dtype=np.int32)
        self.steps = np.zeros(n, dtype=np.int32)
        self.connected = object_column(n, None)
        self.closest: dict[int, TrimResult] = {}
        self._arrays: dict[str, np.ndarray] = {}  # allocated when a pass leaves points out

    def __len__(self) -> int:
        return len(self.spec)

    # -------------------------------------------------------------- the steady states
    def allocate(self) -> None:
        """The arrays of the steady states, NaN until a pass keeps a point (unless the first pass
        solved every point and its arrays were kept whole)."""
        if not self._arrays:
            n = len(self)
            self._arrays.update(w=np.full((self.unknowns, n), np.nan, order="F"), residual=np.full(n, np.nan),
                                y=np.full((len(self.model.output_names), n), np.nan, order="F"))

    @property
    def w(self) -> np.ndarray:
        self.allocate()
        return self._arrays["w"]

    @property
    def residual(self) -> np.ndarray:
        self.allocate()
        return self._arrays["residual"]

    @property
    def y(self) -> np.ndarray:
        self.allocate()
        return self._arrays["y"]

    def keep(self, index: NDArray[np.intp], good: NDArray[np.bool_], w: FloatArray, residual: FloatArray, y: FloatArray,
             label: str) -> None:
        """Keep the verified roots ``good`` of a pass over the points ``index``, solved by ``label``."""
        chosen = index[good]
        if index.size == len(self) and label == "batch" and not self._arrays:  # the first pass over every point
            # its arrays are kept whole (no second full-size copy), the points it did not solve emptied
            w[:, ~good], residual[~good], y[:, ~good] = np.nan, np.nan, np.nan
            self._arrays.update(w=w, residual=residual, y=y)
            self.codes[chosen], self.solved_by[chosen] = "ok", label
            return
        self.w[:, chosen], self.residual[chosen], self.y[:, chosen] = w[:, good], residual[good], y[:, good]
        self.codes[chosen], self.solved_by[chosen] = "ok", label

    def set_point(self, k: int, w: FloatArray, residual: float, y: FloatArray) -> None:
        self.w[:, k], self.residual[k], self.y[:, k] = w, residual, y

    def clear(self, k: int, code: str | None = None, message: str | None = None) -> None:
        """Forget point ``k``'s root (with a new code and message, if given)."""
        self.w[:, k], self.residual[k], self.y[:, k], self.solved_by[k] = np.nan, np.nan, np.nan, ""
        if code is not None:
            self.codes[k], self.messages[k] = code, message

    # -------------------------------------------------------------- the result
    def batch(self) -> TrimBatch:
        """The :class:`TrimBatch` of the run as it stands."""
        w = self.w
        text = np.array(self.messages, dtype=object)
        ok = (self.codes == "ok") & np.equal(text, None)  # type: ignore[call-overload]  # numpy's stubs: no None operand (an object array compares elementwise)
        forward, backwards = success_message(np.ones(1)), success_message(-np.ones(1))
        text[ok & ~(w[0] < 0)] = forward
        text[ok & (w[0] < 0)] = backwards
        model = self.model
        y, names = self.y, list(model.output_names)
        if self.kept_outputs is not None:  # only the outputs asked for (a copy: the run's full array is let go)
            names = list(self.kept_outputs)
            y = y[[model.output_index(name) for name in names]]
        return TrimBatch(vehicle=self.vehicle_name, spec=self.spec, w=w, residual=self.residual, y=y,
                         reasons=self.codes, messages=text.tolist(), iterations=self.iterations, steps=self.steps,
                         solved_by=self.solved_by, connected=self.connected, input_names=list(model.input_names),
                         output_names=names, contact_names=list(model.contact_names),
                         closest=self.closest, state_names=list(model.state_names), source=self.source)

    def stopped(self, caught: BaseException, unfinished: list, uncertified: np.ndarray | None) -> KeyboardInterrupt:
        """The interrupt ``caught`` (however it arrived; anything else is raised again), carrying
        the finished points as ``partial``: the points ``unfinished`` and, where certificates are
        asked for (``uncertified``, the assessed points), the roots not yet certified are
        ``interrupted``."""
        stop = caught if isinstance(caught, KeyboardInterrupt) else interrupts.disguised(caught)
        if stop is None:
            raise caught
        for k in unfinished:
            self.clear(k, "interrupted", REASONS["interrupted"])
        if uncertified is not None:  # roots found but not yet certified are not kept
            uncertain = np.equal(self.connected, None)  # type: ignore[call-overload]  # as in batch()
            for k in np.flatnonzero((self.codes == "ok") & uncertain & uncertified):
                self.clear(int(k), "interrupted", REASONS["interrupted"])
        setattr(stop, "partial", self.batch())  # for whoever catches it (getattr(stop, "partial", None))
        return stop


__all__ = ["RunPoints"]
