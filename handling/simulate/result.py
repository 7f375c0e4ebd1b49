"""The outcome of a simulation: time, states, inputs and every named output on the output grid."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SimulationError
from ..tabular import write_csv


@dataclass(eq=False)
class SimulationResult:
    """The outcome of a simulation, sampled on the output grid.

    Attributes
    ----------
    success : bool
        False if the simulation stopped early (see ``message``); the arrays then end where it
        stopped.
    message : str
        What happened, in the user's terms; on failure when and why.
    vehicle : str
        Vehicle name.
    maneuver : str
        What was simulated.
    t : numpy.ndarray
        Output times, s.
    states : dict of str to numpy.ndarray
        ``u, v, r, X, Y, psi`` (m/s, m/s, rad/s, m, m, rad).
    inputs : dict of str to numpy.ndarray
        The model's inputs by name, as applied.
    outputs : dict of str to numpy.ndarray
        Every named model output (per contact ``Fz_1L, Fx_1L, Fy_1L, sx_1L, sy_1L, alpha_1L,
        Vp_1L, delta_1L``, ...; ``speed, sideslip, radius, ...``; see
        :attr:`VehicleModel.output_names`).
    metrics : dict
        Maneuver-specific results (step-response metrics, trimmed targets, ...).
    stop_time : float or None
        On failure, the time at which the simulation stopped, s.
    contact_names : list of str
        ``['1L', '1R', ...]``.
    steering : str
        ``"skid"`` or ``"ackermann"``.

    Notes
    -----
    ``result[name]`` looks a name up in ``t``, the states, the inputs and the outputs, in this
    order; ``result.names`` lists them in the order of :meth:`to_csv`.
    """

    success: bool
    message: str
    vehicle: str
    maneuver: str
    t: np.ndarray
    states: dict[str, np.ndarray]
    inputs: dict[str, np.ndarray]
    outputs: dict[str, np.ndarray]
    metrics: dict[str, Any] = field(default_factory=dict)
    stop_time: float | None = None
    contact_names: list[str] = field(default_factory=list)
    steering: str = "skid"

    def __repr__(self) -> str:
        span = f"t = {self.t[0]:g}..{self.t[-1]:g} s" if len(self.t) else "no samples"
        return (f"SimulationResult(vehicle={self.vehicle!r}, maneuver={self.maneuver!r}, success={self.success}, "
                f"{len(self.t)} samples, {span}, message={self.message!r})")

    @property
    def names(self) -> list[str]:
        """Every column name, in CSV order: t, states, inputs, then the other outputs."""
        seen = ["t", *self.states, *self.inputs]
        return seen + [name for name in self.outputs if name not in seen]

    def __getitem__(self, name: str) -> np.ndarray:
        if name == "t":
            return self.t
        for group in (self.states, self.inputs, self.outputs):
            if name in group:
                return group[name]
        raise KeyError(f"{name!r} is not a state, input or output of this result; see .names")

    def __contains__(self, name: object) -> bool:
        return name == "t" or any(name in g for g in (self.states, self.inputs, self.outputs))

    def keys(self) -> list[str]:
        """Same as :attr:`names` (dict-like access)."""
        return self.names

    def __len__(self) -> int:
        return len(self.t)

    def final(self, name: str) -> float:
        """The last value of a named quantity.

        Raises
        ------
        SimulationError
            If the result has no samples.
        """
        values = self[name]
        if len(values) == 0:
            raise SimulationError(f"the simulation has no samples: {self.message}")
        return float(values[-1])

    def check(self) -> "SimulationResult":
        """Return self if the simulation ran to the end, else raise :class:`SimulationError`."""
        if not self.success:
            raise SimulationError(self.message)
        return self

    def to_csv(self, path: str | os.PathLike[str]) -> None:
        """Write every sample as a CSV row.

        The header is ``t,u,v,r,X,Y,psi``, then the model's inputs, then the other outputs
        (per-contact columns ``Fz_1L, Fx_1L, Fy_1L, ...``: axle number from the front, then L or
        R). SI units; booleans (``lift_off``) as 0/1; non-finite values (the radius of straight
        driving) as ``inf``/``nan``. Written vectorised and atomically (:mod:`handling.tabular`).

        Raises
        ------
        PathError
            If the file cannot be written.
        """
        names = self.names
        write_csv(path, names, [np.asarray(self[name], dtype=float) for name in names])

    def summary(self) -> dict[str, float]:
        """The last sample of the states and the main scalar outputs (SI).

        Returns
        -------
        dict
            ``t, u, v, r, X, Y, psi, speed, sideslip, radius, lateral_acceleration,
            torque_left, torque_right``; empty if there are no samples.
        """
        if len(self.t) == 0:
            return {}
        keys = ["speed", "sideslip", "radius", "lateral_acceleration", "torque_left", "torque_right"]
        data = {"t": float(self.t[-1])}
        data.update({k: float(self.states[k][-1]) for k in ("u", "v", "r", "X", "Y", "psi")})
        data.update({k: float(self.outputs[k][-1]) for k in keys if k in self.outputs})
        return data
