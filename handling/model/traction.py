"""Straight-line traction: drawbar pull against slip under the static loads.

The curve every terramechanics user expects (Wong, *Theory of Ground Vehicles*, §4.2): the vehicle
drives straight with every track or wheel at the peripheral speed V_p and the vehicle at
V = V_p (1 − i), for slips i = 1 − V/V_p from 0 to 1; under the static loads (no load transfer:
the pull is taken by a drawbar, not by accelerating the vehicle) the model's force law gives the
tractive effort (the shear forces), its motion resistance (on soft ground the compaction
resistance plus the running gear's internal resistance, on firm ground the rolling resistance)
and the sinkage. Drawbar pull = tractive effort −
motion resistance; the motion resistance is that of the vehicle rolling forward (at i = 1, where
it stands, its value as the speed goes to zero); the aerodynamic drag is left out (a drawbar test
runs slowly).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import SpecificationError
from ..numbers import finite as as_number, real_array
from ..typing import FloatArray
from ..vehicle import load_vehicle
from ..vehicle.files import VehicleLike
from .evaluate import evaluate
from .graph import VehicleModel
from .options import ModelOptions
from .registry import shared_model


@dataclass
class TractionResult:
    """Drawbar pull against slip (vehicle totals, SI).

    Attributes
    ----------
    success, message : bool, str
    vehicle, ground : str
        The vehicle's name and its ground (the terrain's name, or the firm-ground law).
    peripheral_speed : float
        V_p of every track or wheel, m/s.
    slip, tractive_effort, compaction_resistance, drawbar_pull, sinkage : numpy.ndarray
        Per slip i: the shear forces' sum (N), the motion resistance (N, > 0), their difference
        (N) and the deepest sinkage of any contact (m; 0 on firm ground).
    """

    success: bool
    message: str
    vehicle: str
    ground: str
    peripheral_speed: float
    slip: np.ndarray = field(default_factory=lambda: np.zeros(0))
    tractive_effort: np.ndarray = field(default_factory=lambda: np.zeros(0))
    compaction_resistance: np.ndarray = field(default_factory=lambda: np.zeros(0))
    drawbar_pull: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sinkage: np.ndarray = field(default_factory=lambda: np.zeros(0))

    COLUMNS = ("slip", "tractive_effort", "compaction_resistance", "drawbar_pull", "sinkage")
    UNITS = {"slip": "-", "tractive_effort": "N", "compaction_resistance": "N", "drawbar_pull": "N", "sinkage": "m"}

    def rows(self) -> list[dict[str, float]]:
        """One dict per slip."""
        return [{name: float(getattr(self, name)[k]) for name in self.COLUMNS} for k in range(self.slip.size)]

    def to_dict(self) -> dict[str, Any]:
        return {"success": self.success, "message": self.message, "vehicle": self.vehicle, "ground": self.ground,
                "peripheral_speed": self.peripheral_speed, "units": dict(self.UNITS), "rows": self.rows()}


def straight_state(model: VehicleModel, speed: float, inputs: FloatArray, p: FloatArray) -> FloatArray:
    """The model state of straight driving at ``speed`` under ``inputs``: u = speed, every other
    hull state zero, every part's states at their steady values for those inputs (a drive's
    peripheral speeds at the commanded ones: :attr:`VehicleModel.steady_state`)."""
    state = np.zeros(len(model.state_names))
    state[model.state_names.index("u")] = speed
    return np.asarray(model.steady_state(state, inputs, p), dtype=float).ravel()


def traction(vehicle: VehicleLike, slips: ArrayLike, peripheral_speed: float = 1.0,
             model_options: ModelOptions | None = None) -> TractionResult:
    """Tractive effort, motion resistance, drawbar pull and sinkage against slip.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    slips : sequence of float
        Slips i = 1 − V/V_p in [0, 1].
    peripheral_speed : float
        V_p, m/s (> 0), the same for every track or wheel.
    model_options : ModelOptions, optional

    Returns
    -------
    TractionResult

    Notes
    -----
    The model graph's contact forces at the static loads (``VehicleModel.traction_forces``) in
    the state u = V_p (1 − i), v = r = 0 with both inputs (tracks, wheels) at V_p. For a track of
    length l and width b under the uniform pressure p = W/(b l) this is
    F = (A c + W tan φ)[1 − K/(i l)(1 − e^(−i l/K))] and R_c = b (k_c/b + k_φ) z₀^(n+1)/(n+1)
    with z₀ = (p/(k_c/b + k_φ))^(1/n) per track (Wong 4.2, 4.4, 4.9; tests/test_soft_ground.py);
    the motion resistance (the column ``compaction_resistance``) is R_c plus the running gear's
    internal resistance W (f_r + k_r V) (docs/design.md §10).
    """
    vehicle = load_vehicle(vehicle)
    slip = real_array(slips, "slips")  # booleans, strings, huge integers refused by name (handling.numbers)
    peripheral = as_number(peripheral_speed, "peripheral speed")
    if slip.size == 0 or not np.all((slip >= 0) & (slip <= 1)):
        raise SpecificationError("give slips i = 1 - V/V_p between 0 and 1 (e.g. 0:1:0.05)")
    if not (np.isfinite(peripheral) and peripheral > 0):
        raise SpecificationError(f"the peripheral speed must be a number > 0 m/s, got {peripheral_speed!r}")
    model = shared_model(vehicle, model_options)
    p = model.parameters(vehicle)
    ground = vehicle.ground.label
    # straight: no steering input, every wheel (both sides) at V_p
    inputs = np.array(vehicle.steering_kind.inputs(0.0, peripheral), dtype=float)
    columns = {name: np.empty(slip.size) for name in TractionResult.COLUMNS}
    columns["slip"] = slip.copy()
    for k, i in enumerate(slip):
        state = straight_state(model, peripheral * (1.0 - i), inputs, p)
        shear, load, resistance, sinkage = evaluate(model.traction_forces, [state, inputs, p])
        columns["tractive_effort"][k] = shear.sum()
        columns["compaction_resistance"][k] = resistance.sum()
        columns["sinkage"][k] = sinkage.max()
    columns["drawbar_pull"] = columns["tractive_effort"] - columns["compaction_resistance"]
    finite = all(np.all(np.isfinite(v)) for v in columns.values())
    message = (f"{vehicle.name} on {ground}: drawbar pull at {slip.size} slips, V_p = {peripheral:g} m/s"
               if finite else "the force law gave non-finite forces at some slip; check the ground parameters")
    if finite and vehicle.contact == "tyre" and vehicle.axles.wheel_diameter is not None \
            and columns["sinkage"].max() > 0.5 * vehicle.axles.wheel_diameter:
        message += (f"; the wheels sink {columns['sinkage'].max():.3g} m, deeper than their radius: the vehicle "
                    "is immobilised and these numbers are outside Bekker's rigid-wheel theory")
        finite = False
    clearance = vehicle.hull.ground_clearance
    if finite and vehicle.contact == "track" and clearance is not None and columns["sinkage"].max() > clearance:
        message += (f"; the tracks sink {columns['sinkage'].max():.3g} m, deeper than the hull's ground clearance "
                    f"{clearance:.3g} m: the belly rests on the soil and the vehicle is immobilised (not modelled)")
        finite = False
    return TractionResult(finite, message, vehicle.name, ground, peripheral, **columns)
