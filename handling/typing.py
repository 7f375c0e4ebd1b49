"""The type aliases of the package's annotations, stated once (the public API is typed, PEP 561, and
checked by mypy: ``tests/test_types.py``).

The model's relations are written with arithmetic and CasADi's functions only, so one function
computes on plain numbers, NumPy arrays, CasADi numbers and the symbols of the model's graph alike
(:mod:`handling.model.physics`): :data:`Value` is what they take and give (:data:`Expression` where
the same relation is built on ``MX`` too). The graph is built on
``SX`` symbols; ``MX`` symbols (the closed-loop and design problems, which call the graph's
Functions) are a :data:`Symbolic` of their own, since CasADi does not mix ``SX`` and ``MX`` in one
expression.
"""

from __future__ import annotations

from typing import TypeAlias, TypeVar

import casadi as ca
import numpy as np
from numpy.typing import NDArray

__all__ = ["Expression", "FloatArray", "Quantity", "Symbol", "Symbolic", "Value", "Vector"]

#: An array of floats.
FloatArray: TypeAlias = NDArray[np.float64]
#: A number or an array of numbers, and the same kind back (:func:`handling.units.to_shown`).
Quantity = TypeVar("Quantity", float, FloatArray)
#: A CasADi matrix: a graph's symbols (``SX``, ``MX``) or numbers (``DM``).
Symbolic: TypeAlias = ca.SX | ca.MX | ca.DM
#: What the model's relations compute on: a number, an array of numbers, CasADi numbers or the
#: model graph's ``SX`` symbols (their arithmetic mixes freely; ``MX`` does not mix with ``SX``).
Value: TypeAlias = float | FloatArray | ca.DM | ca.SX
#: One kind of :data:`Value` or ``MX`` symbols throughout a call, and the same kind back: the
#: relations written with arithmetic only that the closed-loop and design problems also build on
#: ``MX`` (a steering kind's two inputs from the handling inputs,
#: :meth:`handling.vehicle.SteeringKind.inputs`).
Expression = TypeVar("Expression", float, FloatArray, ca.DM, ca.SX, ca.MX)
#: ``SX`` or ``MX`` symbols, one kind throughout a call and the same kind back: an input signal's
#: expression in the simulator's graphs (:meth:`handling.simulate.Signal.expression`).
Symbol = TypeVar("Symbol", ca.SX, ca.MX)
#: A column of numbers or symbols, one kind throughout a call: the trim unknowns of one point, or
#: of points as columns (:class:`handling.model.TrimLayout`).
Vector = TypeVar("Vector", FloatArray, ca.DM, ca.SX, ca.MX)
