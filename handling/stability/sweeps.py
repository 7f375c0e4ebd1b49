"""Non-linear steady-state sweeps: trims along constant radius and along constant steering input.

:class:`SteadyStateSweeps` (a base of :class:`~handling.stability.StabilityAnalyser`) trims along
increasing speed with warm starts — constant radius (ISO 4138 / SAE J266: steering input against
lateral acceleration, the understeer gradient) and constant steering input (yaw-rate, curvature
and radius gains, thesis Figs 45–47) — with exact gradients along the path (implicit-function
theorem), the linear criteria at every trim, and where the steady states end, found by
bisection. The results are the classes of :mod:`handling.stability.steady_state`.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable
from typing import Any, Literal, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import SpecificationError
from ..model import VehicleModel, classify_many
from ..model.evaluate import evaluate_points
from ..model.linearise import decays
from ..trim import Specification, Trimmer, TrimResult
from ..typing import FloatArray
from ..vehicle import Vehicle
from .ends import FINE, LEVELS, BranchEnd, branch_end
from .stiffness import trim_derivatives
from .steady_state import ConstantInputSweep, ConstantRadiusSweep, SteadyStatePoint

#: Steering input of the thesis's constant-input gain runs (δ = 0.1 rad, σ = 0.1; §4.4.1).
GAIN_STEERING_INPUT = 0.1

#: Speed at which the low-speed reference steering input (or curvature gain) is trimmed, m/s.
REFERENCE_SPEED = 0.5
#: a sweep's specification at its speeds (one, or an array of them): ``{quantity: value}``
MakeSpec = Callable[[Any], dict[str, Any]]


def _stack(values: np.ndarray, n: int) -> np.ndarray:
    """A mapped output (rows, cols * N) as a stack (N, rows, cols)."""
    rows = values.shape[0]
    return values.reshape(rows, n, values.shape[1] // n).transpose(1, 0, 2)


class SteadyStateSweeps:
    """Constant-radius and constant-input sweeps; needs ``trimmer``, ``model``, ``p``, ``vehicle``,
    ``tolerance``, ``compiled`` and ``criteria`` (a :class:`~handling.stability.StabilityAnalyser`)."""

    trimmer: Trimmer
    model: VehicleModel
    p: FloatArray
    vehicle: Vehicle
    tolerance: float
    compiled: bool

    def criteria(self, states: ArrayLike, inputs: ArrayLike, p: ArrayLike | None = None,
                 compiled: bool | None = None, threads: int | None = None) -> dict[str, NDArray[Any]]:
        """The linear criteria at many steady states (:meth:`StabilityAnalyser.criteria
        <handling.stability.StabilityAnalyser.criteria>`)."""
        raise NotImplementedError

    def _along(self, keys: tuple[str, str], h: FloatArray, dw_dq: FloatArray, dh_dq: FloatArray, column: int,
               u: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Derivatives of h along one specification quantity, total and with the speed-dependent
        resistances held, for a stack of steady states (leading axis: the points).

        Notes
        -----
        The rolling resistance F_z (f_r + k_r V) (thesis 3.18) and the drag ½ρ A C_d V u (3.16)
        change with speed along any sweep; that changes the slips and hence the steering input
        with no lateral acceleration involved, and dominates d(steering)/da_y as a_y → 0. A speed
        change dV acts on the resistances exactly as df_r = k_r dV and dρ/ρ = dV/V + du/u, so
        dh/ds|held = dh/ds − (∂h/∂f_r k_r dV/ds + ∂h/∂ρ ρ (dV/ds / V + du/ds / u)), with the
        parameter derivatives taken with the trim re-solved (implicit-function theorem).
        """
        n_spec = len(keys)
        names = self.model.parameter_names
        par = dict(zip(names, self.p.tolist()))
        total = dh_dq[..., column]
        speed, d_speed, d_u = h[..., 3], dh_dq[..., 3, column], dw_dq[..., 0, column]
        rolling = dh_dq[..., n_spec + names.index("rolling_resistance")]
        density = dh_dq[..., n_spec + names.index("air_density")]
        held = total - rolling * (par["rolling_resistance_speed"] * d_speed)[..., None] \
            - density * (par["air_density"] * (d_speed / speed + d_u / u))[..., None]
        return total, held

    def _points(self, good: list[tuple[float, TrimResult]], make_spec: MakeSpec, kind: str,
                reference: float) -> list[SteadyStatePoint]:
        """The points of a sweep from its trims, every derivative of all of them in one mapped call.

        Notes
        -----
        Per trim w of the residual g(w, q) = 0 (q: the two specified quantities and p) the
        implicit-function theorem gives dw/dq = −g_w⁻¹ g_q and dh/dq = h_w dw/dq + h_q for
        h = (steering input, a_y, curvature, V, S, C L) (:func:`~handling.stability.stiffness.trim_derivatives`,
        solved as a stack); the gradient along the sweep is the ratio of two entries of dh/ds
        (:meth:`_along`); K measured from the trims is put on the static-margin scale with the
        linear sums at the same trim (:meth:`criteria`); the modes are the eigenvalues of
        A = ∂(u̇, v̇, ṙ)/∂(u, v, r).
        """
        if not good:
            return []
        n = len(good)
        trims = [result for _, result in good]
        spec = Specification.of(self.vehicle, make_spec(np.array([speed for speed, _ in good])))
        keys = spec.keys
        w = np.asfortranarray([r.w for r in trims]).T
        q = np.vstack([spec.values, np.repeat(self.p[:, None], n, axis=1)])
        function = trim_derivatives(self.model, keys, self.compiled)
        g_w, g_q, h, h_w, h_q, a = (_stack(v, n) for v in evaluate_points(
            self.model, function, ("trim_derivatives", keys), [w, np.asfortranarray(q)], self.trimmer.threads))
        h = h[..., 0]
        dw_dq = -np.linalg.solve(g_w, g_q)
        dh_dq = h_w @ dw_dq + h_q
        column = keys.index("speed" if kind == "radius" else "mean_speed_input")
        total, held = self._along(keys, h, dw_dq, dh_dq, column, w[0])
        layout = self.model.trim_layout
        criteria = self.criteria(layout.state(w).T, layout.inputs(w).T)
        out = {name: np.array([r.solution()[2][name] for r in trims])
               for name in ("speed", "radius", "lateral_acceleration", "steering_input", "curvature", "sideslip",
                            "mean_speed_input")}
        if kind == "radius":
            gradient_total, gradient = total[:, 0] / total[:, 1], held[:, 0] / held[:, 1]
            k_trim = gradient / (reference / spec.fixed("curvature"))
        else:
            gradient_total, gradient = total[:, 2] / total[:, 3], held[:, 2] / held[:, 3]
            steering_input = spec.fixed("steering_input")
            curvature_gain = out["curvature"] / steering_input
            # K = κ0 d(1/κ)/d(V²) = −κ0 (dκ/dV) / (2 V κ²), κ per unit input
            k_trim = -reference * (gradient / steering_input) / (2 * out["speed"] * curvature_gain ** 2)
        par = dict(zip(self.model.parameter_names, self.p.tolist()))
        span = par["position_1"] - par[f"position_{self.model.axle_count}"]
        C, S = criteria["C"], criteria["S"]
        margin = k_trim * (C * criteria["Q_eff"] - S ** 2) / (par["mass"] * C * span)
        classes = classify_many(margin, self.tolerance)
        stable = decays(np.linalg.eigvals(a))
        return [SteadyStatePoint(
            speed=float(out["speed"][k]), radius=float(out["radius"][k]),
            lateral_acceleration=float(out["lateral_acceleration"][k]),
            steering_input=float(out["steering_input"][k]), yaw_rate=float(w[2, k]),
            curvature=float(out["curvature"][k]), sideslip=float(out["sideslip"][k]),
            mean_speed_input=float(out["mean_speed_input"][k]), gradient=float(gradient[k]),
            gradient_total=float(gradient_total[k]), stability_factor_trim=float(k_trim[k]),
            static_margin_trim=float(margin[k]), classification_trim=str(classes[k]),
            static_margin_linear=float(criteria["static_margin"][k]),
            classification_linear=str(criteria["classification"][k]),
            stability_factor_linear=float(criteria["stability_factor"][k]), stable=bool(stable[k]))
            for k in range(n)]

    def _batched_march(self, speeds: list[float], make_spec: MakeSpec) -> list[tuple[float, TrimResult]]:
        """The leading trims of a march along ``speeds``, found in batched runs.

        The march trims each speed warm-started from the previous speed's trim. Batched: every
        speed first from its own first guess; then, in rounds (:meth:`_rounds`), every speed not
        yet settled from the current trim at the speed before it. The rounds stop at the first
        speed whose Newton solve fails. No run continues from straight driving, so speeds beyond
        the end cost one Newton solve per round.
        """
        n = len(speeds)
        if n < 2:
            return []
        spec = self.trimmer.specification(make_spec(np.asarray(speeds)))
        cold = self.trimmer.run(spec, continuation=False, neighbours=False, robust=False)
        if not cold.success[0]:
            return []
        return self._rounds(spec, speeds, np.array(cold.w), [(speeds[0], cold.point(0))])

    def _rounds(self, spec: Specification, speeds: Sequence[float], current: np.ndarray,
                good: list[tuple[float, TrimResult]]) -> list[tuple[float, TrimResult]]:
        """The march's trims along ``speeds`` (of ``spec``) in batched rounds, from the settled
        ``good`` (the first of them) and the current trims or guesses ``current`` (5, N).

        Each round solves every speed not yet settled from the current trim at the speed before
        it. A speed whose start is settled gets exactly the march's step (the same Newton from
        the same start) and is settled; so is the next one while the new trim equals the one its
        start came from. Each round settles at least one speed; the rounds stop at the first
        speed whose Newton solve fails.
        """
        n = len(speeds)
        while len(good) < n:
            settled = len(good)
            warm = self.trimmer.run(spec.subset(np.arange(settled, n)), current[:, settled - 1:n - 1],
                                    continuation=False, neighbours=False, robust=False)
            # the next speed started from current[k]: still the march's step if the new trim equals it
            with np.errstate(invalid="ignore"):
                same = np.all(np.abs(warm.w - current[:, settled:n]) <= 1e-12 + 1e-9 * np.abs(current[:, settled:n]),
                              axis=0)
            for i in range(n - settled):
                if not warm.success[i]:
                    return good
                good.append((speeds[settled + i], warm.point(i)))
                if not same[i]:
                    break
            solved = np.flatnonzero(warm.success)
            current[:, settled + solved] = warm.w[:, solved]
        return good

    def _closing_in(self, good: list[tuple[float, TrimResult]], failed: float, make_spec: MakeSpec, mode: str,
                    fixed: float) -> tuple[Literal["end"], BranchEnd, float] | tuple[Literal["reached"], TrimResult] | None:
        """Close in on the end of the march between its last steady state and ``failed`` (the first
        speed without one) with :data:`~handling.stability.ends.FINE` finer speeds per level, and
        solve the end directly (:func:`~handling.stability.ends.branch_end`).

        Returns ``("end", BranchEnd, last speed with a steady state)``, ``("reached", trim)`` where
        the finer steps reach ``failed`` after all, or None where the end is neither a fold nor a
        margin between the speeds (the march then bisects, :meth:`_march`).
        """
        low, trim = good[-1]
        before = (good[-2][0], good[-2][1].w) if len(good) > 1 else None
        high = failed
        for level in range(LEVELS):
            speeds = [low, *np.linspace(low, high, FINE + 1)[1:].tolist()]
            spec = self.trimmer.specification(make_spec(np.asarray(speeds)))
            chain = self._rounds(spec, speeds, np.repeat(trim.w[:, None], len(speeds), axis=1), [(low, trim)])
            if len(chain) == len(speeds):
                return ("reached", chain[-1][1]) if level == 0 else None
            if len(chain) > 1:
                before = (chain[-2][0], chain[-2][1].w)
                low, trim = chain[-1]
            high = speeds[len(chain)]
            end = branch_end(self, mode, fixed, (low, trim.w), before, high)
            if isinstance(end, BranchEnd):
                return "end", end, low
            if end is None:
                return None
        return None

    def _march(self, speeds: Iterable[float], make_spec: MakeSpec, refine: int, mode: str, fixed: float,
               where: str) -> tuple[list[tuple[float, TrimResult]], float | None, str, float | None]:
        """Trim along increasing speeds with warm starts; where a speed has no steady state, find the
        end of the steady states between it and the last good one.

        Returns ``(good, end, end_message, last)``: the (speed, trim) pairs, the speed at which the
        steady states end (None if every speed has one), why, and the highest speed with a trim.

        Notes
        -----
        The march closes in on its end with finer warm-started steps and solves the end directly
        — the fold of the branch, or the validity margin that reaches zero
        (:mod:`handling.stability.ends`) — at the cost of a few trims. ``end`` is then the speed
        of the fold or of the margin's zero and ``last`` the speed of the last step before it.
        Where neither ends the branch (``mode``, ``fixed``: the branch of
        :mod:`handling.trim.branch_equations`; ``where`` names it in messages), the end is
        bisected (``refine`` halvings) with warm starts and proven by one solve that continues
        from straight driving (:class:`~handling.trim.robust.RobustSolver`); ``end`` is then the
        lowest speed found without a steady state. Where that solve finds a steady state after
        all, the speed of the grid the march stopped at is proven the same way: if it has a
        steady state the march goes on from it, otherwise the bisection is repeated with proven
        solves.
        """
        speeds = sorted(float(s) for s in speeds)
        if not speeds or speeds[0] <= 0:
            raise SpecificationError("speeds must be a non-empty list of positive values, m/s")

        def warm(point: tuple[float, TrimResult]) -> FloatArray:
            return point[1].w

        def bisect(low: tuple[float, TrimResult], high: tuple[float, TrimResult],
                   continuation: bool) -> tuple[tuple[float, TrimResult], tuple[float, TrimResult]]:
            for _ in range(refine):
                middle = 0.5 * (low[0] + high[0])
                if not low[0] < middle < high[0]:
                    break
                trial = self.trimmer.solve(guess=warm(low), continuation=continuation, **make_spec(middle))
                if trial.success:
                    low = (middle, trial)
                else:
                    high = (middle, trial)
            return low, high

        good = self._batched_march(speeds, make_spec)
        k = len(good)
        while k < len(speeds):
            speed = speeds[k]
            closing = self._closing_in(good, speed, make_spec, mode, fixed) if good else None
            if closing is not None and closing[0] == "reached":  # march on in batched rounds from there
                rest = speeds[k:]
                spec = self.trimmer.specification(make_spec(np.asarray(rest)))
                good += self._rounds(spec, rest, np.repeat(closing[1].w[:, None], len(rest), axis=1),
                                     [(speed, closing[1])])
                k = len(good)
                continue
            if closing is not None:
                _, end, last = closing
                label = "V =" if mode == "speed" else "a speed input of"
                return good, end.speed, f"no steady state {where} above {label} {end.speed:.5g} m/s: {end.describe()}", last
            guess = warm(good[-1]) if good else None
            result = self.trimmer.solve(guess=guess, continuation=not good, **make_spec(speed))
            if result.success:
                good.append((speed, result))
                k += 1
                continue
            if not good:  # the first speed, proven by the continuation from straight driving
                return good, speed, result.message, None
            failure = (speed, result)
            low, high = bisect(good[-1], failure, continuation=False)
            check = self.trimmer.solve(guess=warm(low), **make_spec(high[0]))
            if not check.success:
                return good, high[0], check.message, low[0]
            proof = check if high is failure else self.trimmer.solve(guess=warm((high[0], check)), **make_spec(speed))
            if proof.success:  # the warm start missed it: march on from the proven steady state
                good.append((speed, proof))
                k += 1
                continue
            low, high = bisect((high[0], check), (speed, proof), continuation=True)
            return good, high[0], high[1].message, low[0]
        return good, None, "", (good[-1][0] if good else None)

    def constant_radius(self, radius: float, speeds: Sequence[float], refine: int = 6) -> ConstantRadiusSweep:
        """Steady-state steering input along a constant radius (ISO 4138 / SAE J266).

        Parameters
        ----------
        radius : float
            R, m (+ left).
        speeds : sequence of float
            Vehicle speeds, m/s (sorted ascending internally).
        refine : int
            Bisection steps that locate the highest speed with a steady state where the end of the
            steady states is neither a fold nor a validity margin (those are solved directly).
        """
        radius = float(radius)
        if not math.isfinite(radius) or radius == 0:
            raise SpecificationError("a constant-radius sweep needs a finite, non-zero radius")
        reference = self.trimmer.solve(radius=radius, speed=REFERENCE_SPEED)
        if not reference.success:
            return ConstantRadiusSweep(self.vehicle.name, self.vehicle.steering, self.tolerance, [], False,
                                       f"no steady state at {REFERENCE_SPEED} m/s on R = {radius:g} m: "
                                       f"{reference.message}", None, reference.message, radius=radius)
        delta0 = reference.steering_input
        good, end, end_message, last = self._march(speeds, lambda s: {"radius": radius, "speed": s}, refine,
                                                   "speed", 1.0 / radius, f"on R = {radius:g} m")
        points = self._points(good, lambda s: {"radius": radius, "speed": s}, "radius", delta0)
        message = (f"{len(points)} steady states on R = {radius:g} m" +
                   (f"; none at {end:.3g} m/s and above" if end is not None else ""))
        return ConstantRadiusSweep(self.vehicle.name, self.vehicle.steering, self.tolerance, points, bool(points),
                                   message, end, end_message, last, radius=radius, reference_steering=delta0)

    def constant_input(self, speeds: Sequence[float], steering_input: float = GAIN_STEERING_INPUT,
                       refine: int = 8) -> ConstantInputSweep:
        """Gains against speed at a fixed steering input (δ rad or σ), thesis Figs 45–47.

        Parameters
        ----------
        speeds : sequence of float
            Speed *inputs*: the wheel speed (Ackermann) or the mean track/wheel speed (skid), m/s.
        steering_input : float
            δ in rad (Ackermann) or σ (skid); default 0.1 as in the thesis.
        refine : int
            Bisection steps that locate the speed above which no steady state exists, where that
            end is neither a fold nor a validity margin (those are solved directly).
        """
        steering_input = float(steering_input)
        if not math.isfinite(steering_input) or steering_input == 0:
            raise SpecificationError("a constant-input sweep needs a finite, non-zero steering input")

        def spec(speed: float | FloatArray) -> dict[str, Any]:
            return {"steering_input": steering_input, "mean_speed_input": speed}

        reference = self.trimmer.solve(**spec(REFERENCE_SPEED))
        if not reference.success:
            return ConstantInputSweep(self.vehicle.name, self.vehicle.steering, self.tolerance, [], False,
                                      f"no steady state at a speed input of {REFERENCE_SPEED} m/s: "
                                      f"{reference.message}", None, reference.message,
                                      steering_input=steering_input)
        kappa0 = reference.solution()[2]["curvature"] / steering_input
        good, end, end_message, last = self._march(speeds, spec, refine, "mean_speed_input", steering_input,
                                                   f"at a steering input of {steering_input:g}")
        points = self._points(good, spec, "input", kappa0)
        message = (f"{len(points)} steady states at steering input {steering_input:g}" +
                   (f"; none at a speed input of {end:.3g} m/s and above" if end is not None else
                    "; a steady state at every speed of the range"))
        return ConstantInputSweep(self.vehicle.name, self.vehicle.steering, self.tolerance, points, bool(points),
                                  message, end, end_message, last, steering_input=steering_input,
                                  reference_curvature_gain=kappa0,
                                  end_vehicle_speed=points[-1].speed if (points and end is not None) else None)
