"""The trim front door: :class:`Trimmer`, :func:`trim` and :func:`sweep`.

A :class:`Trimmer` is a vehicle's :class:`~handling.trim.engine.TrimEngine`:
``solve(radius=100, speed=7)`` for one point, ``grid(radius=[...], speed=[...])`` and
``sweep(...)`` for the cross product of two axes, ``run(specification)`` for any set of points.
All of them run the same batched, compiled pipeline as :func:`handling.batch.batch_trim`, so
they give the same answers.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from typing import Any, Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SpecificationError
from ..model import ModelOptions
from ..model.registry import on_clear
from ..vehicle import load_vehicle
from ..vehicle.files import VehicleLike
from ..numbers import real_array
from .engine import TrimEngine
from .result import TrimBatch, TrimResult
from .spec import Specification, check_count


class Trimmer(TrimEngine):
    """Trims of one vehicle (parameters as :class:`~handling.trim.engine.TrimEngine`).

    Examples
    --------
    >>> trimmer = Trimmer("8rwtv")
    >>> trimmer.solve(radius=100.0, speed=7.0).success  # doctest: +SKIP
    True
    """

    def grid(self, progress: bool | None = None, **axes: Iterable[float]) -> TrimBatch:
        """Trims over the cross product of two quantities given as sequences (the first one
        outer), as one :class:`~handling.trim.result.TrimBatch`."""
        return self.run(grid_specification(self, axes), progress=progress)

    def sweep(self, progress: bool | None = None, **axes: Iterable[float]) -> list[TrimResult]:
        """Trims over the cross product of two quantities given as sequences.

        Example: ``sweep(radius=[15, 100, 1000], speed=[3, 7, 10])``, the first quantity outer.
        Failed points are in the list with ``success = False``; nothing is dropped.
        """
        return self.grid(progress, **axes).results()


def grid_specification(engine: TrimEngine, axes: dict[str, Iterable[float]]) -> Specification:
    """The cross product of two axes (the first one outer) as a specification."""
    if len(axes) != 2:
        raise SpecificationError(f"a grid needs exactly two quantities, got {', '.join(axes) or 'none'}")
    (outer_name, outer), (inner_name, inner) = axes.items()
    outer, inner = real_array(outer, outer_name), real_array(inner, inner_name)
    check_count(outer.size * inner.size, getattr(engine, "max_points", None))  # before the grid is built
    return engine.specification({outer_name: np.repeat(outer, inner.size), inner_name: np.tile(inner, outer.size)})


def trimmer(vehicle: VehicleLike, model_options: ModelOptions | None = None, compiled: bool | None = None) -> Trimmer:
    """A :class:`Trimmer` for a vehicle (cheap: the graph and its Functions come from the registry)."""
    return Trimmer(vehicle, model_options, compiled=compiled)


#: Engines :func:`trim` and :func:`sweep` keep between calls (a loop over points builds its
#: vehicle's engine once), the least recently used dropped beyond :data:`KEPT_ENGINES`.
_ENGINES: "OrderedDict[tuple, Trimmer]" = OrderedDict()
KEPT_ENGINES = 16
_ENGINES_LOCK = threading.Lock()


def _kept_trimmer(vehicle: VehicleLike, model_options: ModelOptions | None, compiled: bool | None) -> Trimmer:
    """The engine of ``(vehicle, model_options, compiled)``, built on first use and kept (an
    engine is read-only once built and serves several threads at once); emptied with
    :func:`handling.clear_caches`."""
    loaded = load_vehicle(vehicle)
    try:
        key = (loaded, model_options, compiled)
        hash(key)
    except TypeError:  # an unhashable variant: built each time, as trimmer() does
        return trimmer(loaded, model_options, compiled)
    with _ENGINES_LOCK:
        engine = _ENGINES.get(key)
        if engine is not None:
            _ENGINES.move_to_end(key)
            return engine
    engine = trimmer(loaded, model_options, compiled)
    with _ENGINES_LOCK:
        _ENGINES[key] = engine
        while len(_ENGINES) > KEPT_ENGINES:
            _ENGINES.popitem(last=False)
    return engine


def _forget_engines() -> None:
    with _ENGINES_LOCK:
        _ENGINES.clear()


on_clear(_forget_engines)


def trim(vehicle: VehicleLike, *, guess: Sequence[float] | None = None, model_options: ModelOptions | None = None,
         compiled: bool | None = None, **spec: Any) -> TrimResult:
    """Solve the steady state of a vehicle for two fixed quantities.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
        A vehicle, a shipped name (``"8rwtv"``) or a TOML path.
    guess : sequence of 5 floats, optional
        Initial (u, v, r, input_1, input_2); default: kinematic/linear estimate.
    model_options : ModelOptions, optional
    compiled : bool or None
        Run the batched pass compiled to C (True), on the virtual machine (False), or (None, the
        default) compiled for large runs and once compiled (:data:`handling.trim.engine.COMPILE_AT`);
        the same numbers either way.
    **spec
        Exactly two of ``speed`` (m/s, > 0), ``radius`` (m, signed, + left; ``inf`` = straight),
        ``curvature`` (1/m), ``yaw_rate`` (rad/s), ``lateral_acceleration`` (m/s²),
        ``steering_input`` (δ in rad, or σ), ``mean_speed_input`` (m/s), or the vehicle's input
        names (``track_speed_left``, ``track_speed_right``, ``steer_angle``, ``wheel_speed``).

    Returns
    -------
    TrimResult
        ``success`` is True only for a verified steady state; otherwise ``reason`` and
        ``message`` say why, and no solution is returned.

    Raises
    ------
    SpecificationError
        For an over- or under-determined or malformed specification.
    VehicleError
        For a bad vehicle name or file.

    Notes
    -----
    The equations are those of docs/design.md §5: ẋ = 0 of the model graph for
    w = (u, v, r, input_1, input_2), with the two specification equations; what counts as a
    verified steady state is :mod:`handling.trim.acceptance`.

    Examples
    --------
    >>> result = trim("8rwtv", radius=100.0, speed=7.0)
    >>> result.success, round(result.steering_input, 4)  # doctest: +SKIP
    """
    return _kept_trimmer(vehicle, model_options, compiled).solve(guess=guess, **spec)


def sweep(vehicle: VehicleLike, *, model_options: ModelOptions | None = None, progress: bool | None = None,
          **axes: Iterable[float]) -> list[TrimResult]:
    """Trims over the cross product of two quantities (see :meth:`Trimmer.sweep`)."""
    return _kept_trimmer(vehicle, model_options, None).sweep(progress=progress, **axes)
