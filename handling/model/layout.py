"""The trim unknowns of a model, by name: the one owner of their order.

A steady state of the planar model is the body velocities (u, v, r) and the vehicle's two
inputs; with open differentials the trim also solves each axle's half speed difference d_i
(:mod:`handling.model.differential`). :class:`TrimLayout` says which is where in the vector
``z`` of trim unknowns and gives each part by name, for NumPy arrays (one point ``(k,)`` or
points as columns ``(k, N)``) and CasADi symbols alike; nobody else writes an index of ``z``.
It also owns the choice between the model's two forms (d solved in the graph, or d given).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, overload

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..typing import FloatArray, Symbolic, Vector
from .declarations import Variable
from .hull import STATE_NAMES

#: the body velocities of a steady state (the position and heading are free)
STEADY_STATE = ("u", "v", "r")


@dataclass(frozen=True)
class TrimForm:
    """The Functions a trim solves on, with the driveline's own unknowns d given (none for a
    locked drive or a skid steerer: d is then empty; the open differentials' half speed
    differences, one per axle).

    Attributes
    ----------
    steady : casadi.Function
        ``(x, u, d, p) -> xdot``: the steady form of the equations of motion (the forces at the
        loads of the steady accelerations, docs/design.md §5), the first three rows of ẋ.
    gap : casadi.Function
        ``(x, u, d, p) -> gap``: the driveline's own equations at the steady loads (the
        equal-torque condition per open axle, N; empty without).
    outputs, linear_loads : casadi.Function
        ``(x, u, d, p)``: every model output, and the normal loads before the clamp at zero.
    start : casadi.Function
        ``(x, u, p) -> d0``: the first guess of d (the kinematic split; empty without).
    unknowns : tuple of Variable
        d's entries, declared with their units (:mod:`handling.model.declarations`).
    """

    steady: ca.Function
    gap: ca.Function
    outputs: ca.Function
    linear_loads: ca.Function
    start: ca.Function
    unknowns: tuple[Variable, ...]


class ModelForms(Protocol):
    """What a layout reads of a :class:`~handling.model.VehicleModel` (which is built with it)."""

    @property
    def parts(self) -> Sequence[object]: ...
    @property
    def steady_state(self) -> ca.Function: ...
    @property
    def trim_form(self) -> TrimForm: ...


class TrimLayout:
    """Where each trim unknown is in ``z``.

    Parameters
    ----------
    input_names : sequence of str
        The vehicle's two inputs (:attr:`VehicleModel.input_names`).
    split_names : sequence of str
        The driveline's own unknowns solved by the trim (the open differentials' speed
        differences ``differential_1`` …; none without them).
    state_names : sequence of str, optional
        The model's states (:attr:`VehicleModel.state_names`; default the hull's six): the
        length of :meth:`x`.

    Attributes
    ----------
    names : list of str
        Every unknown in order: ``u``, ``v``, ``r``, the inputs, ``differential_1`` … .
    size : int
        len(names).
    base : int
        The unknowns every steady state has (the state and the inputs): a trim's ``w``.
    """

    def __init__(self, input_names: Iterable[str], split_names: Iterable[str] = (),
                 state_names: Sequence[str] = STATE_NAMES) -> None:
        self.input_names = list(input_names)
        self.state_names = list(state_names)
        self.state_count = len(state_names)
        #: the states of the model's parts (after the hull's), whose steady values are outputs
        self.part_state_names = self.state_names[len(STATE_NAMES):]
        self.split_names = list(split_names)
        self.names = [*STEADY_STATE, *self.input_names, *self.split_names]
        self.size = len(self.names)
        self.base = len(STEADY_STATE) + len(self.input_names)
        self._state = slice(0, len(STEADY_STATE))
        self._inputs = slice(len(STEADY_STATE), self.base)
        self._split = slice(self.base, self.size)

    @property
    def has_split(self) -> bool:
        """Whether the trim solves speed differences of open differentials."""
        return bool(self.split_names)

    def index(self, name: str) -> int:
        """The position of the unknown ``name``."""
        return self.names.index(name)

    # -------------------------------------------------------------- parts of z
    def state(self, z: Vector) -> Vector:
        """(u, v, r)."""
        return z[self._state]

    def inputs(self, z: Vector) -> Vector:
        """The two inputs."""
        return z[self._inputs]

    def input(self, z: Vector, k: int) -> Vector:
        """The ``k``-th input (0 or 1), by its place in :attr:`input_names`."""
        return z[self._inputs.start + k]

    def split(self, z: Vector) -> Vector:
        """The speed differences d (empty without open differentials)."""
        return z[self._split]

    def steady(self, z: Vector) -> Vector:
        """A steady state's own unknowns ``w`` (the state and the inputs)."""
        return z[:self.base]

    def x(self, z: Vector) -> Vector:
        """The model state of a steady state at the origin: (u, v, r, 0, 0, 0) and zeros for
        the states of the model's parts, which the steady forms hold at their steady values
        (:mod:`handling.model.parts`; the model state with those values:
        ``VehicleModel.steady_state``) — a CasADi column for symbols, a NumPy array (rows of the
        state, columns of the points) for numbers."""
        if isinstance(z, (ca.SX, ca.MX, ca.DM)):
            return ca.vertcat(z[0], z[1], z[2], *([0] * (self.state_count - len(STEADY_STATE))))
        z = np.asarray(z, dtype=float)
        state = np.zeros((self.state_count,) + z.shape[1:])
        state[:len(STEADY_STATE)] = z[self._state]
        return state

    def model_state(self, model: ModelForms, z: ArrayLike, p: FloatArray) -> FloatArray:
        """The model state of the steady state ``z`` (or ``w``) of one point: :meth:`x` with the
        states of the model's parts at their steady values (``model.steady_state``), as NumPy."""
        x = self.x(np.asarray(z, dtype=float).ravel())
        return np.array(model.steady_state(x, self.inputs(np.asarray(z, dtype=float).ravel()), p)).ravel() \
            if model.parts else x

    def named(self, w: FloatArray,
              outputs: Mapping[str, Any] | None = None) -> tuple[dict[str, float], dict[str, float]]:
        """The state and the inputs of one steady state ``w`` as ``{name: float}``; with its
        ``outputs`` (``{name: value}``) the state holds the model's parts' states too (their
        steady values are outputs of the same names)."""
        state = dict(zip(STEADY_STATE, map(float, self.state(w))))
        if outputs is not None:
            state.update({name: float(outputs[name]) for name in self.part_state_names})
        return state, dict(zip(self.input_names, map(float, self.inputs(w))))

    # -------------------------------------------------------------- the trim's form
    @overload
    def outputs(self, model: ModelForms, z: ca.SX, p: ca.SX) -> ca.SX: ...
    @overload
    def outputs(self, model: ModelForms, z: ca.MX, p: ca.MX) -> ca.MX: ...
    @overload
    def outputs(self, model: ModelForms, z: FloatArray, p: FloatArray) -> ca.DM: ...
    @overload
    def outputs(self, model: ModelForms, z: ca.DM, p: ca.DM) -> ca.DM: ...
    def outputs(self, model: ModelForms, z: Vector, p: Vector) -> Symbolic:
        """Every model output at the trim unknowns ``z`` (the driveline's d as ``z`` holds them:
        :attr:`VehicleModel.trim_form`)."""
        return model.trim_form.outputs(self.x(z), self.inputs(z), self.split(z), p)

    @overload
    def linear_loads(self, model: ModelForms, z: ca.SX, p: ca.SX) -> ca.SX: ...
    @overload
    def linear_loads(self, model: ModelForms, z: ca.MX, p: ca.MX) -> ca.MX: ...
    @overload
    def linear_loads(self, model: ModelForms, z: FloatArray, p: FloatArray) -> ca.DM: ...
    @overload
    def linear_loads(self, model: ModelForms, z: ca.DM, p: ca.DM) -> ca.DM: ...
    def linear_loads(self, model: ModelForms, z: Vector, p: Vector) -> Symbolic:
        """The normal loads before the clamp at zero, likewise."""
        return model.trim_form.linear_loads(self.x(z), self.inputs(z), self.split(z), p)

    @overload
    def start(self, model: ModelForms, w: ca.SX, p: ca.SX) -> ca.SX: ...
    @overload
    def start(self, model: ModelForms, w: ca.MX, p: ca.MX) -> ca.MX: ...
    @overload
    def start(self, model: ModelForms, w: FloatArray, p: FloatArray) -> FloatArray: ...
    @overload
    def start(self, model: ModelForms, w: ca.DM, p: ca.DM) -> FloatArray: ...
    def start(self, model: ModelForms, w: Vector, p: Vector) -> FloatArray | ca.SX | ca.MX:
        """The trim unknowns ``z`` for a steady state's ``w``: w and the driveline's first guess of d
        (w itself where the driveline has no speed differences among the unknowns: its guess of d is
        empty, and a numeric call of the Function that gives it costs 80 µs)."""
        if not self.has_split:
            return w if isinstance(w, (ca.SX, ca.MX)) else np.array(w, dtype=float).ravel()
        d0 = model.trim_form.start(self.x(w), self.inputs(w), p)
        if isinstance(w, (ca.SX, ca.MX)):
            return ca.vertcat(w, d0)
        return np.concatenate([np.asarray(w, dtype=float), np.array(d0).ravel()])


__all__ = ["STEADY_STATE", "TrimForm", "TrimLayout"]
