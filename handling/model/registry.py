"""The one registry of model graphs and the Functions built on them.

A :class:`~handling.model.VehicleModel` is built once per vehicle *structure* and model options
(:attr:`Vehicle.structure <handling.vehicle.Vehicle.structure>`: axle count, steering, contact,
steered axles, force law, driveline); every vehicle of that structure shares it, its own values
entering as the parameter vector ``p``. Every Function derived from a graph — trim residuals and
solvers, the fused batched trim point, Jacobians, stiffnesses, integrators — is memoised on the
model (:meth:`VehicleModel.function <handling.model.VehicleModel.function>`), and compiled
versions are loaded from the disk cache of :mod:`handling.model.compiled`. So the per-vehicle
objects of the other layers (trimmers, simulators, analysers) hold nothing but a model and a
parameter vector, and are cheap to make.

:func:`clear` forgets every model, Function and loaded library (the disk cache stays).
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Sequence
from typing import Callable, Hashable

import casadi as ca

from ..vehicle import load_vehicle
from ..vehicle.files import VehicleLike
from .compiled import cached_function, compile_function, compile_functions, forget_loaded
from .graph import VehicleModel
from .options import ModelOptions

#: How many model graphs (vehicle structures × model options) are kept.
MODEL_CACHE_SIZE = 32

_MODELS: "OrderedDict[tuple, VehicleModel]" = OrderedDict()
_LOCK = threading.RLock()


def shared_model(vehicle: VehicleLike, options: ModelOptions | None = None) -> VehicleModel:
    """The model graph of a vehicle's structure, built on first use.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    options : ModelOptions, optional

    Returns
    -------
    VehicleModel
        The graph of the structure — built once, shared by every vehicle of the same structure
        and options, with every Function memoised on it — bound to this vehicle: its ``vehicle``
        and ``p`` are this vehicle's.
    """
    vehicle = load_vehicle(vehicle)
    options = options or ModelOptions()
    key = (vehicle.structure, options)
    with _LOCK:
        model = _MODELS.get(key)
        if model is None:
            model = _MODELS[key] = VehicleModel(vehicle, options)
        else:
            _MODELS.move_to_end(key)
        while len(_MODELS) > MODEL_CACHE_SIZE:
            _MODELS.popitem(last=False)
    return model if model.vehicle == vehicle else model.bound_to(vehicle)


def model_function(model: VehicleModel, key: Hashable, build: Callable[[], ca.Function], *,
                   compiled: bool | None = False, jacobian: bool = False) -> ca.Function:
    """A Function built on ``model`` (memoised under ``key``), optionally compiled to C.

    ``compiled=True`` returns it from :func:`~handling.model.compiled.compile_function` (with its
    Jacobian when ``jacobian``); where it cannot be compiled that is the same Function on the
    virtual machine. ``compiled=None``: the compiled one if it already is (in this process or
    in the disk cache, :func:`cached_model_function`), else the virtual machine's.
    """
    if compiled is None:
        return cached_model_function(model, key, build, jacobian=jacobian) or model.function(key, build)
    if not compiled:
        return model.function(key, build)
    return model.function(("compiled", jacobian, key),
                          lambda: compile_function(model.function(key, build), jacobian=jacobian))


#: What :func:`model_function` takes to build one Function: its memo key and its build.
Request = tuple[Hashable, Callable[[], ca.Function]]


def compiled_model_functions(model: VehicleModel, requests: Sequence[Request],
                             jacobian: bool = False) -> list[ca.Function]:
    """``model_function(model, key, build, compiled=True)`` of each ``(key, build)``, the C
    compilers of those not compiled yet in this process running side by side
    (:func:`~handling.model.compiled.compile_functions`): a first use that needs several large
    libraries (a stability analysis: its Jacobians, stiffnesses and trim derivatives) waits for
    the largest, not for their sum. The Functions themselves are built here, one after another."""
    missing = [(key, build) for key, build in requests if not model.has(("compiled", jacobian, key))]
    if missing:
        built = [model.function(key, build) for key, build in missing]
        for (key, _), function in zip(missing, compile_functions(built, jacobian=jacobian)):
            model.function(("compiled", jacobian, key), _given(function))
    return [model_function(model, key, build, compiled=True, jacobian=jacobian) for key, build in requests]


def _given(function: ca.Function) -> Callable[[], ca.Function]:
    return lambda: function


def loaded_compiled(model: VehicleModel, key: Hashable, jacobian: bool = False) -> bool:
    """Whether the compiled version of the Function under ``key`` is loaded in this process
    (asking costs nothing; asking the disk cache costs a serialization of the graph)."""
    return model.has(("compiled", jacobian, key))


def cached_model_function(model: VehicleModel, key: Hashable, build: Callable[[], ca.Function], *,
                          jacobian: bool = False) -> ca.Function | None:
    """The compiled version of a Function built on ``model`` if it is already compiled (in this
    process or in the disk cache), else None — it is never compiled here."""
    memo = ("compiled", jacobian, key)
    if model.has(memo):
        return model.function(memo, build)  # already loaded (or compiled) in this process
    absent = ("not compiled", jacobian, key)
    if model.has(absent):  # looked for once in this process: serializing the graph to look again costs
        return None
    found = cached_function(model.function(key, build), jacobian=jacobian)
    if found is not None:
        model.function(memo, lambda: found)
    else:
        model.function(absent, lambda: None)
    return found


#: What else forgets its models with :func:`clear` (the layers above register theirs: the trim
#: front door's engines).
_ON_CLEAR: list[Callable[[], object]] = []


def on_clear(forget: Callable[[], object]) -> None:
    """Call ``forget()`` whenever :func:`clear` runs (a cache of objects that hold models)."""
    _ON_CLEAR.append(forget)


def clear() -> None:
    """Forget every model graph, the Functions built on them and the loaded compiled libraries.

    The next use rebuilds them (compiled ones from the disk cache). Objects that already hold a
    model keep it; the caches registered with :func:`on_clear` are emptied.
    """
    with _LOCK:
        _MODELS.clear()
    forget_loaded()
    for forget in _ON_CLEAR:
        forget()


def cached_models() -> int:
    """How many model graphs the registry holds."""
    return len(_MODELS)
