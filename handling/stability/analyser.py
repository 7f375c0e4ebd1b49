"""Stability analysis at an operating point: stiffnesses, Bayar's criterion, stability factors, modes,
sensitivities.

:class:`StabilityAnalyser` puts the linear criteria on the numbers of a trim (docs/design.md §6;
thesis §3.5): numeric per-contact stiffnesses from the force law at the trim's slips and loads
(:mod:`handling.stability.stiffness`) — cornering stiffness C = −∂F_y/∂α and longitudinal slip
stiffness C_s = ∂F_x/∂s_x — summed per axle and per side, then the linear n-axle formulas of
:class:`~handling.model.LinearCriteria`: Bayar's S = Σ x_i C_i and its classification, the
stability factor K (Ackermann, published and with the drive's yaw damping), K_skid, the
equivalent wheelbase and the characteristic or critical speed. Exact Jacobians and modes come
from :func:`handling.model.linearise`; the sensitivities of the steering input and of S to every
vehicle parameter from CasADi's derivatives through ``p`` and the implicit-function theorem on
the trim equations (:class:`~handling.stability.results.Sensitivities`). The non-linear sweeps
along constant radius and constant input are :class:`~handling.stability.sweeps.SteadyStateSweeps`,
which the analyser inherits.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any, Literal, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecificationError
from ..numbers import flag, non_negative
from ..model import (LINEAR_QUANTITIES, NEUTRAL_TOLERANCE, LinearCriteria, ModelOptions, VehicleModel, classify,
                     classify_many, linearise, shared_model)
from ..model.evaluate import evaluate_points
from ..model.linearise import LINEAR_STATES, jacobian_request, quasi_steady_output_jacobian
from ..model.registry import compiled_model_functions
from ..trim import Specification, TrimOptions, Trimmer, TrimResult
from ..trim.engine import compile_for
from ..typing import FloatArray
from ..vehicle import load_vehicle
from ..vehicle.files import VehicleLike
from .results import ContactStiffness, ParameterSensitivity, Sensitivities, StabilityResult
from .stiffness import (axle_levers, criteria_function, derivatives_request, stiffness_function,
                        stiffness_request, trim_derivatives)
from .sweeps import SteadyStateSweeps


class StabilityAnalyser(SteadyStateSweeps):
    """Stability analysis of one vehicle.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
    model_options : ModelOptions, optional
    trim_options : TrimOptions, optional
    tolerance : float
        Half-width of the neutral band of the static margin (default :data:`NEUTRAL_TOLERANCE`).
    model : VehicleModel, optional
        The graph to use (default: the registry's graph of the vehicle's structure); its
        Jacobian and stiffness Functions are shared by every vehicle of the structure.
    compiled : bool
        Evaluate the Jacobians, stiffnesses and trim derivatives with Functions compiled to C
        (:mod:`handling.model.compiled`; compiled at the first analysis, side by side, then loaded
        from the disk cache), and every trim (the batched pass, the homotopies of its certificate)
        too. False: the analysis Functions on CasADi's virtual machine, the trims as the trim engine
        decides by default (compiled from :data:`~handling.trim.engine.COMPILE_AT` points on, or
        where the library is cached already).
    """

    def __init__(self, vehicle: VehicleLike, model_options: ModelOptions | None = None,
                 trim_options: TrimOptions | None = None, tolerance: float = NEUTRAL_TOLERANCE,
                 model: VehicleModel | None = None, compiled: bool = False) -> None:
        vehicle = load_vehicle(vehicle)
        tolerance = non_negative(tolerance, "tolerance")
        classify(0.0, tolerance)  # validates the tolerance
        self.vehicle = vehicle
        self.tolerance = tolerance
        self.compiled = bool(flag(compiled, "compiled", none=False))
        model = model if model is not None else shared_model(vehicle, model_options)
        self.trimmer = Trimmer(vehicle, options=trim_options, model=model, compiled=True if compiled else None)
        self.model: VehicleModel = model
        self.p = self.trimmer.p
        self._compiled_for: set[tuple[str, str] | None] = set()  # the trim keys _compile has compiled for

    # ------------------------------------------------------------------ at a point
    def at_point(self, x: ArrayLike, u: ArrayLike, p: ArrayLike | None = None, trim: TrimResult | None = None,
                 spec: Mapping[str, float] | None = None) -> StabilityResult:
        """Stiffnesses, linear criteria and modes at a state and input (normally a trim).

        Parameters
        ----------
        x : array_like
            (u, v, r) or the full state.
        u : array_like
            The two inputs.
        p : array_like, optional
            Parameters (default: the analyser's vehicle).

        Notes
        -----
        Per contact: C and C_s from the force law (see :func:`~handling.stability.stiffness.stiffness_expressions`), the
        effective C_eff = −(∂F_y/∂v)/(∂α/∂v) from the rows of the exact output Jacobian C (the
        load/acceleration loop makes the loads follow). Per axle the two contacts are summed
        (C_eff with the mean ∂α/∂v of the two); per side the longitudinal ones. Steer ratios
        k_i = ∂δ_i/∂δ (mean of the two wheels) from D. Then :class:`LinearCriteria`
        (docs/design.md §6) with C_x the mean of the two sides.
        """
        model, vehicle = self.model, self.vehicle
        p = self.p if p is None else np.asarray(p, dtype=float)
        self._compile()
        lin = linearise(model, x, u, p, compiled=self.compiled)
        cornering, longitudinal, _, levers = (np.array(v).ravel() for v in stiffness_function(model, self.compiled)(
            model.trim_layout.x(lin.state), lin.inputs, p, lin.outputs))
        y = dict(zip(model.output_names, lin.outputs.tolist()))
        by_state = quasi_steady_output_jacobian(model, lin, p)  # the parts' states follow their steady values
        v_column = LINEAR_STATES.index("v")
        contacts, effective = [], []
        for k, name in enumerate(model.contact_names):
            d_force = by_state[model.output_index(f"Fy_{name}"), v_column]
            d_angle = by_state[model.output_index(f"alpha_{name}"), v_column]
            effective.append((d_force, d_angle))
            contacts.append(ContactStiffness(
                name=name, normal_force=y[f"Fz_{name}"], slip=y[f"sx_{name}"], lateral_slip=y[f"sy_{name}"],
                slip_angle=y[f"alpha_{name}"], cornering=float(cornering[k]),
                cornering_effective=-d_force / d_angle if d_angle != 0 else math.nan,
                longitudinal=float(longitudinal[k])))
        n = model.axle_count
        axle = cornering.reshape(n, 2).sum(axis=1)
        axle_effective = np.array([
            -(effective[2 * i][0] + effective[2 * i + 1][0]) / (0.5 * (effective[2 * i][1] + effective[2 * i + 1][1]))
            for i in range(n)])
        sides = {"left": float(longitudinal[0::2].sum()), "right": float(longitudinal[1::2].sum())}
        ratios = np.zeros(n)
        if vehicle.axles.steered:  # Ackermann steering: the steer ratios of the geometry
            j = lin.input_names.index("steer_angle")
            for i in range(n):
                ratios[i] = 0.5 * (lin.D[model.output_index(f"delta_{i + 1}L"), j]
                                   + lin.D[model.output_index(f"delta_{i + 1}R"), j])
        par = dict(zip(model.parameter_names, p.tolist()))
        positions = np.array(axle_levers(model, cornering, levers, [par[f"position_{i + 1}"] for i in range(n)]))
        common = dict(steering=vehicle.steering, mass=par["mass"], track_width=par["track_width"],
                      span=par["position_1"] - par[f"position_{n}"], positions=positions, steer_ratios=ratios,
                      longitudinal_stiffness=0.5 * (sides["left"] + sides["right"]), tolerance=self.tolerance,
                      imposed_side_speeds=vehicle.steering_kind.imposes_side_speeds(vehicle.driveline))
        return StabilityResult(
            success=True, message="linear criteria at the operating point", vehicle=vehicle.name,
            steering=vehicle.steering, spec=dict(spec or {}), trim=trim, contacts=contacts,
            axle_cornering_stiffness=axle, axle_cornering_stiffness_effective=axle_effective,
            side_longitudinal_stiffness=sides, linear=LinearCriteria(cornering_stiffness=axle, **common),
            linear_effective=LinearCriteria(cornering_stiffness=axle_effective, **common), linearisation=lin)

    def criteria(self, states: ArrayLike, inputs: ArrayLike, p: ArrayLike | None = None, compiled: bool | None = None,
                 threads: int | None = None) -> dict[str, NDArray[Any]]:
        """The linear criteria at many steady states in one mapped call.

        Parameters
        ----------
        states : array_like
            (N, 3) or (N, 6): u, v, r (and the pose, ignored) of each point, as ``TrimBatch.state``.
        inputs : array_like
            (N, 2) the inputs of each point.
        p : array_like, optional
            Parameters (default: the analyser's vehicle).
        compiled : bool, optional
            As :func:`handling.trim.engine.compile_for` (default: compiled from
            :data:`~handling.trim.engine.COMPILE_AT` points on, or once it is compiled).
        threads : int, optional
            Threads of the mapped call (default: the trim engine's).

        Returns
        -------
        dict
            One (N,) array per entry of :data:`~handling.model.linear.LINEAR_QUANTITIES` and
            ``classification`` (:func:`~handling.model.linear.classify_many` with the analyser's
            tolerance) — the same numbers as :meth:`at_point` ``.linear`` point by point (to
            rounding; tested). Points with non-finite states or inputs give nan and
            ``"undefined"``.

        Notes
        -----
        :func:`~handling.stability.stiffness.criteria_function` mapped over the points (docs/design.md §6).
        """
        states = np.asarray(states, dtype=float)
        inputs = np.asarray(inputs, dtype=float)
        states = states.reshape(-1, states.shape[-1]) if states.ndim else states
        n = states.shape[0]
        if states.shape[1] not in (3, len(self.model.state_names)) or inputs.shape != (n, len(self.model.input_names)):
            raise SpecificationError(f"criteria need (N, 3) states and (N, {len(self.model.input_names)}) inputs, "
                                     f"got {states.shape} and {inputs.shape}")
        x = np.asfortranarray(self.model.trim_layout.x(states.T))  # (u, v, r) the first of either
        p = self.p if p is None else np.asarray(p, dtype=float)
        point = criteria_function(self.model, compile_for(n, compiled))
        (values,) = evaluate_points(self.model, point, ("linear_criteria",), [x, np.asfortranarray(inputs.T), p],
                                    threads or self.trimmer.threads)
        out = dict(zip(LINEAR_QUANTITIES, values))
        out["classification"] = classify_many(out["static_margin"], self.tolerance)
        return out

    def at_trim(self, sensitivities: bool = True, guess: ArrayLike | None = None, **spec: Any) -> StabilityResult:
        """Trim for a specification (see :func:`handling.trim.trim`) and analyse it.

        Returns a result with ``success`` False and the trim's message when there is no steady
        state.
        """
        result = self.trimmer.solve(guess=guess, **spec)
        if not result.success:
            return StabilityResult(False, result.message, self.vehicle.name, self.vehicle.steering,
                                   {k: float(v) for k, v in spec.items() if v is not None}, trim=result)
        if sensitivities:  # the derivatives compile beside the Jacobians and stiffnesses
            self._compile(Specification.of(self.vehicle, spec).keys)
        analysis = self.at_point(result.x, result.u, trim=result, spec=result.spec)
        analysis.message = "steady state found; linear criteria, modes" + (
            " and sensitivities" if sensitivities else "") + " at the trim"
        if sensitivities:
            analysis.sensitivities = self.sensitivities(result, **spec)
        return analysis

    def _compile(self, keys: tuple[str, str] | None = None) -> None:
        """With ``compiled``: compile what an analysis at a point evaluates — the Jacobians, the
        stiffnesses and, for the trim quantities ``keys``, the trim derivatives — at once, their C
        compilers side by side (on first use; loaded from the disk cache after)."""
        if not self.compiled or keys in self._compiled_for:  # nothing to do after the first time, per point
            return
        requests = [jacobian_request(self.model), stiffness_request(self.model)]
        if keys is not None:
            requests.append(derivatives_request(self.model, keys))
        compiled_model_functions(self.model, requests)
        self._compiled_for.add(keys)

    # ------------------------------------------------------------------ sensitivities
    @overload
    def _implicit(self, result: TrimResult, spec: Mapping[str, Any],
                  full: Literal[False] = False) -> tuple[tuple[str, str], FloatArray, FloatArray]: ...
    @overload
    def _implicit(self, result: TrimResult, spec: Mapping[str, Any],
                  full: Literal[True]) -> tuple[tuple[str, str], FloatArray, FloatArray, FloatArray]: ...
    def _implicit(self, result: TrimResult, spec: Mapping[str, Any], full: bool = False
                  ) -> tuple[tuple[str, str], FloatArray, FloatArray] | tuple[tuple[str, str], FloatArray, FloatArray,
                                                                               FloatArray]:
        specification = Specification.of(self.vehicle, spec)
        keys, values = specification.keys, specification.values[:, 0]
        w = result.w
        q = np.concatenate([values, self.p])
        g_w, g_q, h, h_w, h_q, _ = (np.array(v) for v in trim_derivatives(self.model, keys, self.compiled)(w, q))
        dw_dq = -np.linalg.solve(g_w, g_q)
        if full:
            return keys, h.ravel(), h_w @ dw_dq + h_q, dw_dq
        return keys, h.ravel(), h_w @ dw_dq + h_q

    def sensitivities(self, result: TrimResult, **spec: Any) -> Sensitivities:
        """Exact derivatives of the steering input and of S with respect to every parameter.

        Parameters
        ----------
        result : TrimResult
            A successful trim of this analyser's vehicle.
        **spec
            The specification it was trimmed for (default: ``result.spec``); it is held fixed.
        """
        result.check()
        spec = spec or dict(result.spec)
        keys, h, dh_dq = self._implicit(result, spec)
        steering, bayar, normaliser = h[0], h[4], h[5]
        rows = []
        for k, name in enumerate(self.model.parameter_names):
            value = float(self.p[k])
            d_steer, d_bayar, d_normaliser = dh_dq[0, len(keys) + k], dh_dq[4, len(keys) + k], dh_dq[5, len(keys) + k]
            rows.append(ParameterSensitivity(
                name=name, value=value, steering=float(d_steer),
                steering_elasticity=float(d_steer * value / steering) if steering != 0 else math.nan,
                bayar=float(d_bayar), bayar_normalised=float(d_bayar * value / normaliser),
                static_margin=float(-(d_bayar * normaliser - bayar * d_normaliser) / normaliser ** 2)))
        return Sensitivities(steering_input=float(steering), bayar=float(bayar), normaliser=float(normaliser),
                             parameters=rows)


def analyser(vehicle: VehicleLike, model_options: ModelOptions | None = None,
             tolerance: float = NEUTRAL_TOLERANCE) -> StabilityAnalyser:
    """A :class:`StabilityAnalyser` (cheap: the graph and its Functions come from the registry)."""
    return StabilityAnalyser(vehicle, model_options, tolerance=tolerance)


def analyse(vehicle: VehicleLike, *, tolerance: float = NEUTRAL_TOLERANCE, sensitivities: bool = True,
            model_options: ModelOptions | None = None, **spec: Any) -> StabilityResult:
    """Trim a vehicle and return its stability analysis there.

    Examples
    --------
    >>> result = analyse("8rwtv", radius=100.0, speed=7.0)        # doctest: +SKIP
    >>> result.classification, result.bayar, result.stability_factor  # doctest: +SKIP
    """
    return analyser(vehicle, model_options, tolerance).at_trim(sensitivities=sensitivities, **spec)
