"""The results of the stability analysis at one operating point."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import SpecificationError, TrimError
from ..model import LinearCriteria, Linearisation, finite_or_none
from ..trim import TrimResult


@dataclass(frozen=True)
class ContactStiffness:
    """Numeric stiffnesses of one contact at an operating point.

    Attributes
    ----------
    name : str
        ``"2L"`` etc. (axle from the front, side).
    normal_force : float
        F_z, N.
    slip, lateral_slip, slip_angle : float
        s_x, s_y and α (rad) at the point.
    cornering : float
        C = −∂F_y/∂α with s_x and F_z held, N/rad.
    cornering_effective : float
        −(dF_y/dv)/(dα/dv) with the loads following (load transfer through the load/acceleration
        loop), N/rad.
    longitudinal : float
        C_s = ∂F_x/∂s_x with s_y and F_z held, N per unit slip.
    """

    name: str
    normal_force: float
    slip: float
    lateral_slip: float
    slip_angle: float
    cornering: float
    cornering_effective: float
    longitudinal: float

    def to_dict(self) -> dict[str, Any]:
        return {k: (finite_or_none(v) if isinstance(v, float) else v) for k, v in self.__dict__.items()}


@dataclass
class StabilityResult:
    """Linear criteria, stiffnesses, modes and sensitivities at one operating point.

    Attributes
    ----------
    success : bool
    message : str
    vehicle, steering : str
    spec : dict
        The trim specification (empty for a bare state/input point).
    trim : TrimResult or None
    contacts : list of ContactStiffness
    axle_cornering_stiffness, axle_cornering_stiffness_effective : numpy.ndarray
        Per axle, N/rad (sum of the axle's two contacts).
    side_longitudinal_stiffness : dict
        ``{"left": ..., "right": ...}``, N per unit slip.
    linear : LinearCriteria
        With the held stiffnesses (the thesis's cornering stiffness).
    linear_effective : LinearCriteria
        With the effective (load-transfer) stiffnesses.
    linearisation : Linearisation
    sensitivities : Sensitivities or None
    """

    success: bool
    message: str
    vehicle: str
    steering: str
    spec: dict[str, float]
    trim: TrimResult | None = None
    contacts: list[ContactStiffness] = field(default_factory=list)
    axle_cornering_stiffness: np.ndarray | None = None
    axle_cornering_stiffness_effective: np.ndarray | None = None
    side_longitudinal_stiffness: dict[str, float] | None = None
    linear: LinearCriteria | None = None
    linear_effective: LinearCriteria | None = None
    linearisation: Linearisation | None = None
    sensitivities: "Sensitivities | None" = None

    def _linear(self) -> LinearCriteria:
        """The linear criteria (:class:`TrimError` with the message where the point has none)."""
        if not self.success or self.linear is None:
            raise TrimError(self.message)
        return self.linear

    @property
    def classification(self) -> str:
        return self._linear().classification if self.success else "undefined"

    @property
    def bayar(self) -> float:
        return self._linear().S

    @property
    def stability_factor(self) -> float:
        return self._linear().stability_factor

    @property
    def roll(self) -> dict[str, Any] | None:
        """The roll model's numbers at the trim (None for the rigid load transfer): ``roll_angle``
        (rad), ``roll_gradient`` (rad per m/s²), ``load_transfer_ratio``, ``rollover_threshold`` (g),
        ``static_stability_factor`` and, with sensitivities, each axle's ``roll_stiffness``
        K_φ,i = ½ k_i t² + K_arb,i (N m/rad), the ``front_share`` K_φ,1/ΣK_φ and
        ``static_margin_per_share``: the static margin's change per unit of the total roll stiffness
        moved from the last axle to the first, (∂SM/∂K_1 − ∂SM/∂K_n) ΣK_φ (the anti-roll
        stiffnesses' exact sensitivities of the static margin SM = −S/(C L))."""
        outputs = None if not self.success or self.trim is None else self.trim.outputs
        if outputs is None or "roll_angle" not in outputs:
            return None
        out = outputs
        data: dict[str, Any] = {key: out[key] for key in ("roll_angle", "roll_gradient", "load_transfer_ratio",
                                                          "rollover_threshold", "static_stability_factor")}
        if self.sensitivities is not None:
            value = {row.name: row.value for row in self.sensitivities.parameters}
            n = len(self._linear().positions)
            stiffness = [0.5 * value[f"suspension_stiffness_{i + 1}"] * value["track_width"] ** 2
                         + value[f"anti_roll_stiffness_{i + 1}"] for i in range(n)]
            first, last = self.sensitivities["anti_roll_stiffness_1"], self.sensitivities[f"anti_roll_stiffness_{n}"]
            data.update(roll_stiffness=stiffness, front_share=stiffness[0] / sum(stiffness),
                        static_margin_per_share=(first.static_margin - last.static_margin) * sum(stiffness))
        return data

    def check(self) -> "StabilityResult":
        if not self.success:
            raise TrimError(self.message)
        return self

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dict; the keys ``classification``, ``bayar``, ``stability_factor``,
        ``cornering_stiffness`` (per axle, N/rad), ``longitudinal_stiffness`` (per side) and
        ``eigenvalues`` ([re, im] pairs) are always present (None on failure)."""
        data: dict[str, Any] = {"vehicle": self.vehicle, "steering": self.steering, "success": self.success,
                                "message": self.message, "spec": {k: finite_or_none(v) for k, v in self.spec.items()}}
        if not self.success:
            data.update({k: None for k in ("classification", "bayar", "static_margin", "stability_factor",
                                            "cornering_stiffness", "longitudinal_stiffness", "eigenvalues")})
            return data
        lin, effective, linearisation = self._linear(), self.linear_effective, self.linearisation
        axle, axle_effective, sides = (self.axle_cornering_stiffness, self.axle_cornering_stiffness_effective,
                                       self.side_longitudinal_stiffness)
        assert (effective is not None and linearisation is not None and axle is not None and axle_effective is not None
                and sides is not None)  # a point with its linear criteria has them all (StabilityAnalyser.at_point)
        data.update({
            "classification": lin.classification,
            "tolerance": lin.tolerance,
            "bayar": lin.S,
            "static_margin": lin.static_margin,
            "stability_factor": finite_or_none(lin.stability_factor),
            "stability_factor_published": finite_or_none(lin.stability_factor_published),
            "equivalent_wheelbase": finite_or_none(lin.equivalent_wheelbase),
            "speed_kind": lin.speed_kind, "speed_limit": finite_or_none(lin.speed),
            "cornering_stiffness": axle.tolist(),
            "cornering_stiffness_effective": axle_effective.tolist(),
            "longitudinal_stiffness": dict(sides),
            "eigenvalues": [[float(l.real), float(l.imag)] for l in linearisation.eigenvalues],
            "modes": [m.to_dict() for m in linearisation.modes],
            "stable": linearisation.stable,
            "linear": lin.to_dict(),
            "linear_effective": effective.to_dict(),
            "contacts": [c.to_dict() for c in self.contacts],
        })
        if self.trim is not None:
            state, inputs, out = self.trim.solution()
            data["operating_point"] = {
                "speed": out["speed"], "radius": finite_or_none(out["radius"]), "yaw_rate": state["r"],
                "sideslip": out["sideslip"], "lateral_acceleration": out["lateral_acceleration"],
                "steering_input": out["steering_input"], "inputs": dict(inputs)}
        if self.roll is not None:
            data["roll"] = {key: finite_or_none(v) if isinstance(v, float) else v for key, v in self.roll.items()}
        if self.sensitivities is not None:
            data["sensitivities"] = self.sensitivities.to_dict()
        return data


@dataclass(frozen=True)
class ParameterSensitivity:
    """How the steering input and S at a trim change with one vehicle parameter.

    Attributes
    ----------
    name : str
        Parameter name (``model.parameter_names``).
    value : float
        Its value, SI.
    steering : float
        d(steering input)/dp at the fixed trim specification (rad or σ per unit of p).
    steering_elasticity : float
        (d steering/dp)·p/steering: % change of the steering input per % change of p (0 for a
        parameter whose value is 0).
    bayar : float
        dS/dp (N m/rad per unit of p), the trim re-solved.
    bayar_normalised : float
        (dS/dp)·p/(C·L): change of S/(C L) — minus the static margin — per relative change of p,
        C·L held.
    static_margin : float
        d(−S/(C L))/dp, per unit of p: the static margin's exact derivative, C·L following.
    """

    name: str
    value: float
    steering: float
    steering_elasticity: float
    bayar: float
    bayar_normalised: float
    static_margin: float = math.nan

    @property
    def key(self) -> str:
        """The vehicle-file key a sweep or design specification takes for it (``positions[1]``,
        ``shape[4]``, ``mass``)."""
        from ..model.parameters import file_key

        return file_key(self.name)

    def to_dict(self) -> dict[str, Any]:
        data = {k: (finite_or_none(v) if isinstance(v, float) else v) for k, v in self.__dict__.items()}
        return {**data, "key": self.key}


@dataclass
class Sensitivities:
    """Parameter sensitivities of the steering input and of Bayar's S at one trim.

    Notes
    -----
    The trim solves g(w, q) = 0 for w = (u, v, r, input_1, input_2) with q = (specification, p).
    By the implicit-function theorem dw/dp = −(∂g/∂w)⁻¹ ∂g/∂p, and for any quantity h(w, p) at the
    trim dh/dp = ∂h/∂p + ∂h/∂w · dw/dp. All partial derivatives are CasADi's exact ones.
    """

    steering_input: float
    bayar: float
    normaliser: float
    parameters: list[ParameterSensitivity]

    def top(self, count: int = 5, by: str = "steering") -> list[ParameterSensitivity]:
        """The ``count`` parameters that matter most, by ``|elasticity|`` (``by``: "steering" or "bayar")."""
        def magnitude(value: float) -> float:
            return abs(value) if math.isfinite(value) else -1.0

        key = {"steering": lambda s: magnitude(s.steering_elasticity),
               "bayar": lambda s: magnitude(s.bayar_normalised)}.get(by)
        if key is None:
            raise SpecificationError("by must be 'steering' or 'bayar'")
        return sorted(self.parameters, key=key, reverse=True)[:count]

    def __getitem__(self, name: str) -> ParameterSensitivity:
        for row in self.parameters:
            if row.name == name:
                return row
        raise KeyError(name)

    def to_dict(self) -> dict[str, Any]:
        return {"steering_input": finite_or_none(self.steering_input), "bayar": finite_or_none(self.bayar),
                "normaliser": finite_or_none(self.normaliser),
                "parameters": [p.to_dict() for p in self.parameters],
                "top_steering": [p.name for p in self.top(5, "steering")],
                "top_bayar": [p.name for p in self.top(5, "bayar")]}
