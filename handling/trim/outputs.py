"""A batch's model outputs on demand: :class:`OutputSource`.

A :class:`~handling.trim.result.TrimBatch` keeps the outputs it was asked for
(``TrimEngine.run(spec, outputs=[...])``) as they were solved; any other output of the model is
computed from its steady states w when it is read (:func:`~handling.trim.residual.steady_outputs_function`,
mapped over the solved points on the virtual machine, block by block). A grid of trims only then
holds about 120 bytes a point instead of one row per model output (1.2 kB for the shipped 10RWTV).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..model import VehicleModel, shared_model
from ..model.evaluate import evaluate_points
from ..typing import FloatArray
from .residual import steady_outputs_function

#: Points whose every output is computed at once (16 384 points of 150 outputs: 20 MB)
BLOCK = 1 << 14


class OutputSource:
    """Computes a model's outputs at steady states (see the module docstring).

    Parameters
    ----------
    model : VehicleModel
    p : numpy.ndarray
        The vehicle's parameters (the steady states' own).
    threads : int
        Threads of the mapped evaluation.
    """

    def __init__(self, model: VehicleModel, p: FloatArray, threads: int) -> None:
        self.model, self.p, self.threads = model, np.array(p, dtype=float), int(threads)

    def __reduce__(self) -> tuple[Any, ...]:  # a batch sent between processes takes its model by its vehicle
        return (_rebuilt, (self.model.vehicle, self.model.options, self.p, self.threads))

    @property
    def names(self) -> list[str]:
        """Every output the model has, in its order."""
        return list(self.model.output_names)

    def compute(self, w: FloatArray, names: Sequence[str] | None = None) -> FloatArray:
        """The outputs ``names`` (default every one) at the steady states w, (len(names), N):
        NaN where a column of ``w`` is not finite (no steady state)."""
        model = self.model
        rows = None if names is None else [model.output_index(name) for name in names]
        n = w.shape[1]
        out = np.full((len(model.output_names) if rows is None else len(rows), n), np.nan)
        solved = np.flatnonzero(np.isfinite(w).all(axis=0))
        function = steady_outputs_function(model)
        for start in range(0, solved.size, BLOCK):  # every output of a block at a time: bounded memory
            block = solved[start:start + BLOCK]
            (y,) = evaluate_points(model, function, ("steady_outputs",), [np.asfortranarray(w[:, block]), self.p],
                                   self.threads)
            out[:, block] = y if rows is None else y[rows]
        return out


def _rebuilt(vehicle: Any, options: Any, p: FloatArray, threads: int) -> OutputSource:
    return OutputSource(shared_model(vehicle, options), p, threads)


__all__ = ["OutputSource"]
