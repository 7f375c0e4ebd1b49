"""The results of trims: :class:`TrimBatch` for many points (arrays), :class:`TrimResult` for one.

Every door returns these: a single trim is point 0 of a batch of one, a grid is a batch, a sweep
chunk is a batch, and the command line prints and writes batches. So one point has one result:
success, reason code, message and numbers.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, Protocol, TypeVar

import numpy as np
from numpy.typing import ArrayLike

from ..errors import TrimError
from ..model.hull import STATE_NAMES
from ..model.layout import TrimLayout
from ..tabular import object_column
from ..typing import FloatArray
from .outputs import OutputSource
from .spec import Specification

_T = TypeVar("_T")


def _clean(value: _T) -> _T | None:
    """A number for JSON: non-finite values become None."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


#: The keys of a trim's JSON that say what it asks of the powertrain (handling.model.powertrain)
POWERTRAIN_KEYS = ("engine_power", "engine_power_margin", "steering_drive_power")
#: The keys of a trim's JSON from the roll model (handling.model.roll; None without one)
ROLL_KEYS = ("roll_angle", "roll_gradient", "load_transfer_ratio", "rollover_threshold", "static_stability_factor")


def lifted_contacts(outputs: Mapping[str, float], contact_names: Iterable[str]) -> list[str] | None:
    """The contacts of a roll model's state that carry no load (lifted off), or None for a vehicle
    with the rigid load transfer (where a valid state has none)."""
    if "load_transfer_ratio" not in outputs:
        return None
    return [contact for contact in contact_names if outputs[f"Fz_{contact}"] <= 0.0]


class NamedValues(Mapping[str, float]):
    """``{name: value}`` read from one array by a shared index of names: a steady state's outputs
    at 8 bytes each (a ``dict`` of floats takes about 40), for the nearest steady states a batch keeps
    for its failed points. Read-only; equal to any mapping with the same items."""

    __slots__ = ("_index", "_values")

    def __init__(self, index: Mapping[str, int], values: FloatArray) -> None:
        self._index, self._values = index, np.asarray(values, dtype=float)

    def __getitem__(self, name: str) -> float:
        return float(self._values[self._index[name]])

    def __iter__(self) -> Iterator[str]:
        return iter(self._index)

    def __len__(self) -> int:
        return len(self._index)

    def __repr__(self) -> str:
        return repr(dict(self))


@dataclass
class TrimResult:
    """The outcome of one trim.

    Attributes
    ----------
    success : bool
        True only for a steady state verified against the equations of motion
        (:mod:`handling.trim.acceptance`).
    message : str
        What happened, in the user's terms (the reason for a failure, with its numbers).
    reason : str
        The outcome code: ``"ok"`` or one of :data:`handling.trim.acceptance.REASONS`.
    vehicle : str
        Vehicle name.
    spec : dict
        The specified quantities as given (``{name: value}``, SI; a radius as a radius).
    state : dict or None
        ``{"u", "v", "r"}`` of the steady state and the steady values of the model's parts'
        states (:mod:`handling.model.parts`; None on failure).
    inputs : dict or None
        The inputs by name (``steer_angle``/``wheel_speed`` or ``track_speed_left``/...).
    outputs : mapping or None
        Every named model output at the steady state (a ``dict``; the nearest state of a failed
        point of a batch holds a read-only :class:`NamedValues`).
    residual : float
        Scaled residual (max norm) of the returned point; NaN if no point was returned.
    iterations : int
        Newton iterations of the robust path (0 when the batched pass solved the point).
    continuation_steps : int
        Solves on the way from straight driving (1 when no continuation was needed).
    solved_by : str
        The pass that solved the point: ``"batch"``, ``"homotopy"``, ``"neighbour"``,
        ``"robust"`` or ``"traced"`` (the branch traced from straight driving,
        :mod:`handling.trim.connected`; ``""`` on failure).
    connected : bool or None
        True: the steady state is certified to lie on the branch connected to straight driving
        (:mod:`handling.trim.connected`); None: not assessed (a failure, a trim from a given
        guess, a specification without a straight-driving counterpart, or
        ``TrimOptions(connected_only=False)``).
    closest : TrimResult or None
        On failure after continuation, the verified steady state nearest the request along the
        continuation path (a real steady state of a *different* operating point).
    contact_names, state_names : list of str
        The model's contacts and states.
    """

    success: bool
    message: str
    vehicle: str
    spec: dict[str, float]
    reason: str = "ok"
    state: dict[str, float] | None = None
    inputs: dict[str, float] | None = None
    outputs: Mapping[str, float] | None = None
    residual: float = math.nan
    iterations: int = 0
    continuation_steps: int = 0
    solved_by: str = ""
    connected: bool | None = None
    closest: "TrimResult | None" = field(default=None, repr=False)
    contact_names: list[str] = field(default_factory=list, repr=False)
    state_names: list[str] = field(default_factory=lambda: list(STATE_NAMES), repr=False)

    # ------------------------------------------------------------ convenient views
    def solution(self) -> tuple[dict[str, float], dict[str, float], Mapping[str, float]]:
        """The steady state's ``(state, inputs, outputs)``.

        Raises
        ------
        TrimError
            If the trim has no steady state (its message).
        """
        if not self.success or self.state is None or self.inputs is None or self.outputs is None:
            raise TrimError(f"no steady state: {self.message}")
        return self.state, self.inputs, self.outputs

    def _out(self, name: str) -> float:
        return self.solution()[2][name]

    @property
    def x(self) -> np.ndarray:
        """The model state (``state_names``: u, v, r, X, Y, ψ and the states of the model's
        parts) with X = Y = ψ = 0, for starting a simulation."""
        state = self.solution()[0]
        return np.array([state.get(name, 0.0) for name in self.state_names])

    @property
    def u(self) -> np.ndarray:
        """Input vector, ordered as the model's ``input_names``."""
        return np.array(list(self.solution()[1].values()))

    @property
    def w(self) -> np.ndarray:
        """The trim unknowns (u, v, r, input_1, input_2), e.g. to warm-start another trim."""
        return np.concatenate([self.x[:3], self.u])

    @property
    def speed(self) -> float:
        return self._out("speed")

    @property
    def yaw_rate(self) -> float:
        return self.solution()[0]["r"]

    @property
    def radius(self) -> float:
        return self._out("radius")

    @property
    def sideslip(self) -> float:
        return self._out("sideslip")

    @property
    def lateral_acceleration(self) -> float:
        return self._out("lateral_acceleration")

    @property
    def steering_input(self) -> float:
        return self._out("steering_input")

    @property
    def backwards(self) -> bool:
        """The steady state drives backwards (u < 0; asked for by a negative speed input)."""
        return self.solution()[0]["u"] < 0

    @property
    def contacts(self) -> list[dict[str, Any]]:
        """Per-contact values: axle, side, normal force, forces, slips, slip angle."""
        outputs = self.solution()[2]
        rows = []
        for name in self.contact_names:
            rows.append({
                "axle": int(name[:-1]), "side": name[-1],
                "normal_force": outputs[f"Fz_{name}"],
                "longitudinal_force": outputs[f"Fx_{name}"],
                "lateral_force": outputs[f"Fy_{name}"],
                "slip": outputs[f"sx_{name}"],
                "lateral_slip": outputs[f"sy_{name}"],
                "slip_angle": outputs[f"alpha_{name}"],
            })
        return rows

    def check(self) -> "TrimResult":
        """Return self if the trim succeeded, else raise :class:`TrimError` with the message."""
        if not self.success:
            raise TrimError(self.message)
        return self

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready dict: SI values, non-finite numbers as None; the specified point is always
        there, the solution only on success."""
        data: dict[str, Any] = {"vehicle": self.vehicle, "success": self.success, "reason": self.reason,
                                "message": self.message, "spec": {k: _clean(v) for k, v in self.spec.items()},
                                "residual": _clean(self.residual), "iterations": self.iterations,
                                "solved_by": self.solved_by, "connected": self.connected}
        if self.success:
            state, inputs, out = self.solution()
            data.update({
                "speed": out["speed"], "radius": _clean(out["radius"]),
                "steering_input": _clean(out["steering_input"]), "yaw_rate": state["r"],
                "sideslip": out["sideslip"], "lateral_acceleration": out["lateral_acceleration"],
                "state": dict(state), "inputs": dict(inputs),
                "torque_left": out["torque_left"], "torque_right": out["torque_right"],
                "power_left": out["power_left"], "power_right": out["power_right"],
                "turning_moment": out["turning_moment"],
                "lateral_friction_coefficient": out["lateral_friction_coefficient"],
                # what the state asks of the powertrain (None: the vehicle has none)
                **{key: _clean(out[key]) if key in out else None for key in POWERTRAIN_KEYS},
                # the roll model's (None: the rigid load transfer), and the wheels lifted off
                **{key: _clean(out[key]) if key in out else None for key in ROLL_KEYS},
                "lifted_contacts": lifted_contacts(out, [f"{c['axle']}{c['side']}" for c in self.contacts]),
                "wheels": self.contacts,
                "outputs": {k: _clean(v) for k, v in out.items()},
            })
        else:
            data.update({key: None for key in ("speed", "radius", "steering_input", "yaw_rate", "sideslip",
                                               "lateral_acceleration", "state", "inputs", "wheels",
                                               *POWERTRAIN_KEYS, *ROLL_KEYS, "lifted_contacts")})
        # on failure after continuation, the verified steady state nearest the request (another
        # operating point: its own spec, inputs and state; its outputs through the Python result)
        data["closest"] = None if self.success or self.closest is None else {
            key: value for key, value in self.closest.to_dict().items() if key not in ("outputs", "wheels", "closest")}
        return data


class Names(Protocol):
    """What names a steady state's numbers: a model (:class:`~handling.model.VehicleModel`) or a
    batch (:class:`TrimBatch`)."""

    @property
    def input_names(self) -> Sequence[str]: ...
    @property
    def output_names(self) -> Sequence[str]: ...
    @property
    def contact_names(self) -> Sequence[str]: ...
    @property
    def state_names(self) -> Sequence[str]: ...


@functools.lru_cache(maxsize=64)
def _layout(input_names: tuple[str, ...], state_names: tuple[str, ...]) -> TrimLayout:
    return TrimLayout(input_names, (), state_names)


def steady_result(vehicle: str, point: dict[str, float], message: str, w: FloatArray, residual: float,
                  outputs: dict[str, float], names: Names, *, solved_by: str, connected: bool | None,
                  iterations: int = 0, continuation_steps: int = 0) -> TrimResult:
    """The :class:`TrimResult` of a verified steady state: the trim unknowns ``w`` (u, v, r and the
    two inputs), its scaled ``residual`` and every model output (``{name: value}``), for the
    ``point`` asked for (``{quantity: value}`` as given)."""
    state, inputs = _layout(tuple(names.input_names), tuple(names.state_names)).named(w, outputs)
    return TrimResult(True, message, vehicle, point, state=state, inputs=inputs, outputs=outputs, residual=residual,
                      iterations=iterations, continuation_steps=continuation_steps, solved_by=solved_by,
                      connected=connected, contact_names=list(names.contact_names),
                      state_names=list(names.state_names))


@dataclass
class TrimBatch:
    """Trims of many points, as arrays (column or row k is point k).

    Attributes
    ----------
    vehicle : str
    spec : Specification
        The points (user and canonical form).
    w : numpy.ndarray
        (5, N) u, v, r and the two inputs (NaN where a point has no steady state).
    residual : numpy.ndarray
        (N,) scaled residual (NaN where failed).
    y : numpy.ndarray
        (len(output_names), N) the model outputs the batch keeps (NaN where failed), rows as
        ``output_names``: every one by default, or those a run was asked for
        (:meth:`TrimEngine.run(outputs=...) <handling.trim.engine.TrimEngine.run>`); :meth:`output`
        and :meth:`point` compute any other from the steady states (``source``).
    reasons : numpy.ndarray of str
        (N,) outcome codes (``"ok"`` on success).
    messages : list of str
        (N,) the message of every point.
    iterations, steps : numpy.ndarray of int
        (N,) robust-path Newton iterations and continuation steps.
    solved_by : numpy.ndarray of str
        (N,) ``"batch"``, ``"homotopy"``, ``"neighbour"``, ``"robust"`` or ``""``.
    connected : numpy.ndarray of object
        (N,) True, or None where not assessed (see :attr:`TrimResult.connected`).
    input_names, output_names, contact_names : list of str
    closest : dict
        Point index -> the nearest verified steady state on its continuation path (failed points).
    state_names : list of str
        The model's states (:attr:`TrimResult.x`).
    source : OutputSource or None
        Computes the model outputs the batch does not keep, when they are read (None: the batch
        has only those it keeps).
    """

    vehicle: str
    spec: Specification
    w: np.ndarray
    residual: np.ndarray
    y: np.ndarray
    reasons: np.ndarray
    messages: list[str]
    iterations: np.ndarray
    steps: np.ndarray
    solved_by: np.ndarray
    connected: np.ndarray
    input_names: list[str]
    output_names: list[str]
    contact_names: list[str]
    closest: dict[int, TrimResult] = field(default_factory=dict, repr=False)
    state_names: list[str] = field(default_factory=lambda: list(STATE_NAMES))
    source: OutputSource | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        self._computed: dict[str, np.ndarray] = {}  # outputs computed on demand (source), by name

    def __len__(self) -> int:
        return self.w.shape[1]

    @property
    def model_output_names(self) -> list[str]:
        """Every output the batch can give: those it keeps and, with a ``source``, the model's others."""
        if self.source is None:
            return list(self.output_names)
        return self.source.names

    @classmethod
    def concatenate(cls, batches: "list[TrimBatch]") -> "TrimBatch":
        """One batch of the points of several (of one vehicle and one pair of quantities), in order."""
        first = batches[0]
        spec = Specification(first.spec.user_keys, np.hstack([b.spec.user_values for b in batches]), first.spec.keys,
                             np.hstack([b.spec.values for b in batches]))
        closest, offset = {}, 0
        for batch in batches:
            closest.update({offset + k: value for k, value in batch.closest.items()})
            offset += len(batch)
        return cls(vehicle=first.vehicle, spec=spec, w=np.hstack([b.w for b in batches]),
                   residual=np.concatenate([b.residual for b in batches]), y=np.hstack([b.y for b in batches]),
                   reasons=np.concatenate([b.reasons for b in batches]),
                   messages=[m for b in batches for m in b.messages],
                   iterations=np.concatenate([b.iterations for b in batches]),
                   steps=np.concatenate([b.steps for b in batches]),
                   solved_by=np.concatenate([b.solved_by for b in batches]),
                   connected=np.concatenate([b.connected for b in batches]), input_names=first.input_names,
                   output_names=first.output_names, contact_names=first.contact_names, closest=closest,
                   state_names=first.state_names, source=first.source)

    @classmethod
    def allocate(cls, like: "TrimBatch", spec: Specification, message: str) -> "TrimBatch":
        """A batch of the points of ``spec`` with the names and kept outputs of ``like``, every point
        ``interrupted`` (with ``message``) until :meth:`fill` gives it its result: a run in chunks
        fills it chunk by chunk, never holding its points twice."""
        n = len(spec)
        return cls(vehicle=like.vehicle, spec=spec, w=np.full((like.w.shape[0], n), np.nan),
                   residual=np.full(n, np.nan), y=np.full((like.y.shape[0], n), np.nan),
                   reasons=object_column(n, "interrupted"), messages=[message] * n,
                   iterations=np.zeros(n, dtype=like.iterations.dtype), steps=np.zeros(n, dtype=like.steps.dtype),
                   solved_by=object_column(n, ""), connected=object_column(n, None),
                   input_names=like.input_names, output_names=like.output_names, contact_names=like.contact_names,
                   state_names=like.state_names, source=like.source)

    def fill(self, start: int, chunk: "TrimBatch") -> None:
        """Make points ``start`` to ``start + len(chunk)`` those of ``chunk`` (the same names)."""
        stop = start + len(chunk)
        for name in ("w", "y"):
            getattr(self, name)[:, start:stop] = getattr(chunk, name)
        for name in ("residual", "reasons", "iterations", "steps", "solved_by", "connected"):
            getattr(self, name)[start:stop] = getattr(chunk, name)
        self.messages[start:stop] = chunk.messages
        self.closest.update({start + k: value for k, value in chunk.closest.items()})
        self._computed.clear()

    @property
    def success(self) -> np.ndarray:
        """(N,) bool: a verified steady state."""
        return self.reasons == "ok"

    @property
    def keys(self) -> tuple[str, str]:
        """The two specified quantities as the user named them."""
        return self.spec.user_keys

    @property
    def points(self) -> np.ndarray:
        """(N, 2) the specified values as given, columns as :attr:`keys`."""
        return self.spec.user_values.T

    @property
    def state(self) -> np.ndarray:
        """(N, 3) u, v, r."""
        return TrimLayout(self.input_names).state(self.w).T

    @property
    def inputs(self) -> np.ndarray:
        """(N, 2) the inputs, columns as ``input_names``."""
        return TrimLayout(self.input_names).inputs(self.w).T

    @property
    def outputs(self) -> np.ndarray:
        """(N, n_outputs) every model output, columns as ``output_names``."""
        return self.y.T

    def output(self, name: str) -> np.ndarray:
        """One named output for every point (NaN where failed): kept, or computed from the steady
        states the first time it is read (``source``)."""
        return self.outputs_named([name])[name]

    def outputs_named(self, names: Iterable[str]) -> dict[str, np.ndarray]:
        """Named outputs for every point, ``{name: (N,) array}``: those kept, the others computed
        from the steady states together, once (``source``).

        Raises
        ------
        KeyError
            For a name that is no output of the model.
        """
        names = list(names)
        known = set(self.model_output_names)
        unknown = [name for name in names if name not in known]
        if unknown:
            raise KeyError(f"{unknown[0]!r} is not an output of the model; see model_output_names")
        kept = {name: k for k, name in enumerate(self.output_names)}
        missing = [name for name in dict.fromkeys(names) if name not in kept and name not in self._computed]
        if missing:
            assert self.source is not None  # a name neither kept nor known to a source is refused above
            self._computed.update(zip(missing, self.source.compute(self.w, missing)))
        return {name: self.y[kept[name]] if name in kept else self._computed[name] for name in names}

    @property
    def steering_input(self) -> np.ndarray:
        return self.output("steering_input")

    @property
    def passes(self) -> dict[str, int]:
        """How many points each pass solved."""
        return {name: int(np.sum(self.solved_by == name))
                for name in ("batch", "homotopy", "neighbour", "robust", "traced")}

    def point(self, k: int) -> TrimResult:
        """Point ``k`` as a :class:`TrimResult`."""
        connected = None if self.connected[k] is None else bool(self.connected[k])
        if self.reasons[k] == "ok":
            outputs = dict(zip(self.output_names, self.y[:, k].tolist()))
            if self.source is not None and len(outputs) < len(self.source.names):  # the others from the state
                computed = self.source.compute(self.w[:, k:k + 1])[:, 0].tolist()
                outputs = {**dict(zip(self.source.names, computed)), **outputs}
                outputs = {name: outputs[name] for name in self.source.names}  # in the model's order
            return steady_result(self.vehicle, self.spec.point(k), self.messages[k], self.w[:, k],
                                 float(self.residual[k]), outputs, self, solved_by=str(self.solved_by[k]),
                                 connected=connected, iterations=int(self.iterations[k]),
                                 continuation_steps=int(self.steps[k]))
        return TrimResult(False, self.messages[k], self.vehicle, self.spec.point(k), reason=str(self.reasons[k]),
                          iterations=int(self.iterations[k]), continuation_steps=int(self.steps[k]),
                          solved_by=str(self.solved_by[k]), closest=self.closest.get(k), connected=connected,
                          contact_names=list(self.contact_names), state_names=list(self.state_names))

    def set_point(self, k: int, result: TrimResult) -> None:
        """Make point ``k`` the trim ``result`` (of the same point): its state, inputs, outputs,
        reason and message (NaN for a failure; its closest state kept as :attr:`closest`)."""
        self.reasons[k], self.messages[k] = result.reason, result.message
        self.connected[k] = result.connected
        self._computed.clear()  # computed from the states before
        if result.success:
            state, inputs, outputs = result.solution()
            self.w[:, k] = [state["u"], state["v"], state["r"], *[inputs[name] for name in self.input_names]]
            self.y[:, k] = [outputs[name] for name in self.output_names]
            self.residual[k] = result.residual
            self.closest.pop(k, None)
        else:
            self.w[:, k], self.y[:, k], self.residual[k] = np.nan, np.nan, np.nan
            if result.closest is not None:
                self.closest[k] = result.closest
        self.iterations[k] += result.iterations
        self.steps[k] += result.continuation_steps

    def results(self) -> list[TrimResult]:
        """Every point as a :class:`TrimResult`."""
        return [self.point(k) for k in range(len(self))]

    def failures(self) -> list[int]:
        """Indices of the points without a steady state."""
        return np.flatnonzero(~self.success).tolist()

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready arrays (non-finite numbers as None)."""
        def listed(array: ArrayLike) -> list[list[float | None]]:
            return [[_clean(float(v)) for v in row] for row in np.atleast_2d(array)]

        return {"vehicle": self.vehicle, "keys": list(self.keys), "points": listed(self.points),
                "success": self.success.tolist(), "reasons": self.reasons.tolist(), "messages": list(self.messages),
                "state": listed(self.state), "inputs": listed(self.inputs), "input_names": self.input_names,
                "residual": [_clean(float(v)) for v in self.residual], "passes": self.passes,
                "connected": [None if c is None else bool(c) for c in self.connected]}
