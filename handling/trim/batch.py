"""Batched trims: thousands of operating points through one mapped, compiled Function.

:class:`BatchTrimmer` is a vehicle's :class:`~handling.trim.engine.TrimEngine` for one pair of
specified quantities, taking the points as arrays (their cross product, or pairs), and
:func:`batch_trim` the one-call version. The passes (batched, neighbour, robust) and the rule
that decides a verified steady state are those of every other door (:mod:`handling.trim.engine`).
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SpecificationError
from ..model import ModelOptions
from ..numbers import real_array
from ..vehicle.files import VehicleLike
from .engine import TrimEngine
from .options import TrimOptions
from .result import TrimBatch
from .spec import check_count

#: Older name of the batch result.
BatchResult = TrimBatch


class BatchTrimmer(TrimEngine):
    """Batched trims of one vehicle for one pair of specified quantities.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    keys : pair of str
        The specified quantities, e.g. ``("radius", "speed")`` (as in :func:`handling.trim.trim`).
    model_options : ModelOptions, optional
    options : TrimOptions, optional
    compiled : bool or None
        Compile the batched pass to C (True), run CasADi's virtual machine (False), or (None, the
        default) compile for runs of :data:`handling.trim.engine.COMPILE_AT` points or more and use
        the compiled library whenever it exists.
    threads : int, optional
        Threads of the map (default: every core).
    max_points : int, optional
        Most points of one call (default :data:`handling.trim.spec.MAX_POINTS`, ten million; and
        :data:`~handling.trim.spec.MAX_BATCH_MEMORY` bounds what a run keeps unless this is given).
    """

    def __init__(self, vehicle: VehicleLike, keys: Iterable[str] = ("radius", "speed"), *,
                 model_options: ModelOptions | None = None, options: TrimOptions | None = None,
                 compiled: bool | None = None, threads: int | None = None, max_points: int | None = None) -> None:
        super().__init__(vehicle, model_options, options, compiled=compiled, threads=threads, max_points=max_points)
        if isinstance(keys, (str, bytes)) or not hasattr(keys, "__iter__"):
            raise SpecificationError(f"keys must be a pair of trim quantities, e.g. ('radius', 'speed'), got {keys!r:.60}")
        self.user_keys = tuple(keys)
        self.specification({k: 1.0 for k in self.user_keys})  # checks the pair

    def solve_points(self, grid: bool = True, progress: bool | None = None, outputs: Iterable[str] | None = None,
                     **values: Any) -> TrimBatch:
        """Trim every point.

        Parameters
        ----------
        grid : bool
            True: the cross product of the two sequences (first one outer). False: equal-length
            sequences paired element by element.
        progress : bool, optional
            Progress bar over chunks (default: on a terminal).
        outputs : iterable of str, optional
            The model outputs the batch keeps (default every one: about 1.2 kB a point for the
            shipped 10RWTV); the others are computed from the steady states when read
            (:meth:`TrimBatch.output <handling.trim.result.TrimBatch.output>`). ``[]``: trims only,
            about 120 bytes a point.
        **values
            The two quantities named in ``keys``, each a sequence.
        """
        if set(values) != set(self.user_keys):
            raise SpecificationError(f"this batch trimmer takes {', '.join(self.user_keys)}; got "
                                     f"{', '.join(values) or 'nothing'}")
        a, b = (real_array(values[k], k) for k in self.user_keys)
        if grid:
            check_count(a.size * b.size, self.max_points)  # before the grid is built
            a, b = np.repeat(a, b.size), np.tile(b, a.size)
        elif a.size != b.size:
            raise SpecificationError("with grid=False both sequences must have the same length")
        spec = self.specification(dict(zip(self.user_keys, (a, b))))
        del a, b  # the specification holds its own copy: the grid is not kept through the run
        return self.run(spec, progress=progress, outputs=outputs)

    #: ``solve(grid=True, **values)``: as :meth:`solve_points` (the batch trimmer's own signature).
    solve = solve_points  # type: ignore[assignment]  # the batch's own solve (a grid), not the engine's one point


def batch_trim(vehicle: VehicleLike, *, grid: bool = True, compiled: bool | None = None,
               model_options: ModelOptions | None = None, max_points: int | None = None,
               outputs: Iterable[str] | None = None, **values: Any) -> TrimBatch:
    """Trims of many points at once (see :class:`BatchTrimmer` and its ``solve_points``, whose
    ``outputs`` this passes on; at most ``max_points`` points, default
    :data:`handling.trim.spec.MAX_POINTS`, and a batch's memory at most
    :data:`handling.trim.spec.MAX_BATCH_MEMORY` unless ``max_points`` is given).

    Examples
    --------
    >>> result = batch_trim("10rwtv", radius=np.geomspace(15, 1000, 100), speed=np.linspace(1, 10, 100))
    ... # doctest: +SKIP
    """
    return BatchTrimmer(vehicle, tuple(values), model_options=model_options, compiled=compiled,
                        max_points=max_points).solve_points(grid=grid, outputs=outputs, **values)
