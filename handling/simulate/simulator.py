"""The simulator: the graph ``f`` that the trim solves, integrated in time.

:class:`Simulator` integrates ẋ = f(x, u(t), p) of :class:`~handling.model.VehicleModel` with a
CasADi integrator — CVODES (variable-order BDF, exact Jacobian from CasADi) by default, or a
fixed-step method (explicit RK4 or implicit Radau collocation) — from an initial state (often a
trim) under inputs given as functions of time (:mod:`handling.simulate.signals`), either the
model's own inputs or the two handling inputs ``steering_input`` and ``mean_speed_input``. The
inputs are expressions of t inside the integrated graph; where one jumps or kinks the integrator
is stopped and restarted exactly there. A simulation that leaves the model's valid range stops,
says when and why, and returns what it computed up to then.
"""

from __future__ import annotations

import math
import re
from typing import Any, Callable, Hashable, Mapping, Sequence

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike, NDArray

from .. import interrupts
from ..errors import SimulationError, SpecificationError, TrimError
from ..model import ModelOptions, VehicleModel, model_function, shared_model
from ..model.evaluate import evaluate
from ..numbers import finite, flag
from ..trim import Trimmer, TrimResult
from ..trim.options import TrimOptions
from ..typing import FloatArray
from ..vehicle import SteeringKind, load_vehicle
from ..vehicle.files import VehicleLike
from .options import MAX_DURATION, MAX_STEPS, METHODS, SimulationOptions
from .metrics import roll_metrics
from .result import SimulationResult
from .signals import Signal, as_signal

#: Output sample rate of the named maneuvers, Hz.
DEFAULT_RATE = 100.0
#: how close to ±1 the load transfer ratio of a roll model comes at rollover (every wheel of one
#: side at zero load: the ratio is 1 to rounding there)
ROLLOVER_LTR = 1e-9

#: The two handling inputs that may replace the model's own input names.
HANDLING_INPUTS = ("steering_input", "mean_speed_input")

__all__ = ["DEFAULT_RATE", "HANDLING_INPUTS", "METHODS", "Simulator", "as_simulator", "simulate", "simulator"]


_CVODES_FLAGS = {
    "CV_TOO_MUCH_WORK": "too many integrator steps for one output interval: the solution changes "
                        "faster than the integrator can follow (it diverges or becomes singular)",
    "CV_TOO_MUCH_ACC": "the accuracy asked for cannot be reached in floating point",
    "CV_ERR_FAILURE": "the local error test failed repeatedly (a singularity or a discontinuity)",
    "CV_CONV_FAILURE": "the corrector (Newton) iterations failed repeatedly to converge",
    "CV_LSETUP_FAIL": "the Jacobian factorisation failed",
    "CV_LSOLVE_FAIL": "the linear solve failed",
    "CV_RHSFUNC_FAIL": "the equations of motion could not be evaluated",
    "CV_REPTD_RHSFUNC_ERR": "the equations of motion failed repeatedly",
}


def _explain(error: BaseException | None) -> str:
    text = str(error)
    match = re.search(r'"(CV_[A-Z_]+)"', text)
    if match:
        flag = match.group(1)
        return f"{_CVODES_FLAGS.get(flag, 'the integrator failed')} (CVODES {flag})"
    return "the integrator failed: " + text.strip().splitlines()[-1] if text.strip() else "the integrator failed"


def check_steering(kind: SteeringKind, value: float, what: str = "the steering input",
                   options: TrimOptions | None = None) -> None:
    """Refuse a steering input beyond the model's validity: an Ackermann steer angle larger than
    the trims' bound ``TrimOptions.max_steer_angle`` (60° by default; the one owner of that bound,
    applied to trims, limits, drivers and simulations alike); skid steering has no such bound.

    Parameters
    ----------
    kind : SteeringKind
    value : float
        The steering input, SI (rad for δ).
    what : str
        What holds it, for the message (an option name at the command line).
    options : TrimOptions, optional
        Whose bound holds (default: the default options).

    Raises
    ------
    SpecificationError
        Naming the value, the bound and what to give instead.
    """
    limit = (options or TrimOptions()).max_steer_angle
    if bool(kind.beyond_limit(value, 0.0, limit)):
        raise SpecificationError(
            f"{what}: a steer angle of {kind.format(value)} is beyond the model's validity bound of "
            f"{kind.format(limit)} (the trims' limit, TrimOptions.max_steer_angle); give at most "
            f"{kind.format(limit)} either way")


def fixed_steps(duration: float, step: float, intervals: int) -> int:
    """Steps of a fixed-step integration, checked against :data:`MAX_STEPS` before anything is built.

    Raises
    ------
    SpecificationError
        With the count, the limit and what to change.
    """
    count = max(int(math.ceil(duration / step - 1e-9)), intervals)
    if count > MAX_STEPS:
        raise SpecificationError(f"a fixed-step integration of {duration:g} s with steps of {step:g} s takes {count:.3g} "
                                 f"steps, more than the {MAX_STEPS:.0e} allowed; use a larger step (--step-size) or "
                                 "the variable-step cvodes method")
    return count


class Simulator:
    """Simulations of one vehicle; builds every CasADi integrator once and reuses it.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
        The vehicle (or a shipped name / TOML path).
    model_options : ModelOptions, optional
    model : VehicleModel, optional
        Reuse an already built model of the same structure (its graph is shared; the
        parameters are those of ``vehicle``).
    compiled : bool
        Integrate with the right-hand side and outputs compiled to C.
    trim_options : TrimOptions, optional
        The options of its trims (initial states, the closed loop's straight start) and whose
        steer-angle bound its inputs and drivers keep (default: the default options).

    Notes
    -----
    One integrator is built per (integration method and tolerances, integration grid, input
    signals) and cached (the most recent :data:`CACHE_SIZE`), as is the mapped function that
    samples inputs and outputs on an output grid; the model graph itself is built once, by
    :class:`VehicleModel`, and shared by every simulator of the same vehicle structure.
    Building a CVODES integrator of this model takes about 5–10 ms; a 20 s run at 100 Hz about
    10 ms.
    """

    def __init__(self, vehicle: VehicleLike, model_options: ModelOptions | None = None,
                 model: VehicleModel | None = None, compiled: bool = False,
                 trim_options: TrimOptions | None = None) -> None:
        compiled = flag(compiled, "compiled", none=False)  # "yes" would be truthy: refused by name
        if trim_options is not None and not isinstance(trim_options, TrimOptions):
            raise SpecificationError(f"trim_options must be a TrimOptions or None, got {type(trim_options).__name__}")
        self.trim_options = trim_options or TrimOptions()
        vehicle = load_vehicle(vehicle)
        self.vehicle = vehicle
        if model is None:
            model = shared_model(vehicle, model_options)
        self.model = model
        self.p = model.parameters(vehicle)
        # the right-hand side and the outputs: CasADi's virtual machine (SX graphs), or compiled
        # to C (handling.model.compiled; f with its Jacobian, which CVODES needs) inside MX graphs
        self.compiled = False
        # the symbols of the simulation's graphs: ca.SX, or ca.MX around the compiled Functions
        self._symbol: Any = ca.SX
        self._f, self._outputs = model.f, model.outputs
        if compiled:
            f = model_function(model, ("f",), lambda: model.f, compiled=True, jacobian=True)
            if f is not model.f:
                self.compiled = True
                self._f, self._symbol = f, ca.MX
                self._outputs = model_function(model, ("outputs",), lambda: model.outputs, compiled=True)
        self._trimmer: Trimmer | None = None

    # ---------------------------------------------------------------- trims
    @property
    def trimmer(self) -> Trimmer:
        """A :class:`~handling.trim.Trimmer` sharing this simulator's model graph."""
        if self._trimmer is None:
            self._trimmer = Trimmer(self.vehicle, model=self.model, options=self.trim_options)
        return self._trimmer

    def trim(self, **spec: Any) -> TrimResult:
        """A verified steady state of this vehicle.

        Parameters
        ----------
        **spec
            Two fixed quantities, as for :func:`handling.trim.trim` (e.g. ``radius=100,
            speed=7``).

        Returns
        -------
        TrimResult
            A successful trim (its ``x`` and ``u`` start a simulation).

        Raises
        ------
        TrimError
            If there is no steady state, with the trim's reason.
        """
        result = self.trimmer.solve(**spec)
        if not result.success:
            where = ", ".join(f"{k} = {v:g}" for k, v in spec.items())
            raise TrimError(f"{self.vehicle.name}: no steady state for {where}: {result.message}")
        return result

    # ---------------------------------------------------------------- inputs
    def _signals(self, inputs: Mapping[str, Any]) -> tuple[tuple[str, ...], tuple[Signal, ...]]:
        if not isinstance(inputs, Mapping):
            raise SpecificationError("inputs must be a mapping of input names to signals or numbers")
        names = set(inputs)
        own = tuple(self.model.input_names)
        if names == set(own):
            keys = own
        elif names == set(HANDLING_INPUTS):
            keys = HANDLING_INPUTS
        else:
            raise SpecificationError(
                f"{self.vehicle.name}: give the inputs either as {', '.join(own)} or as "
                f"{', '.join(HANDLING_INPUTS)}; got {', '.join(sorted(names)) or 'none'}")
        signals = tuple(as_signal(inputs[k], k) for k in keys)
        kind = self.vehicle.steering_kind
        for key, signal in zip(keys, signals):
            bounds = signal.bounds
            if bounds is not None and kind.handling_name(key) == "steering_input":
                check_steering(kind, max(bounds, key=abs), f"the input {key}", self.trim_options)
        return keys, signals

    def _input_expression(self, keys: tuple[str, ...], signals: tuple[Signal, ...], t: Any, segment_time: Any) -> Any:
        values = [s.expression(t, segment_time) for s in signals]
        if keys != HANDLING_INPUTS:
            return ca.vertcat(*values)
        return ca.vertcat(*self.vehicle.steering_kind.inputs(*values))

    # ---------------------------------------------------------------- building blocks
    def _dae(self, keys: tuple[str, ...], signals: tuple[Signal, ...], normalised: bool) -> dict[str, Any]:
        model, sym = self.model, self._symbol
        x = sym.sym("x", len(model.state_names))
        p = sym.sym("p", len(self.p))
        if normalised:
            # one interval [t_a, t_a + h] in the local time s in [0, 1]: t = t_a + h s
            s = sym.sym("s")
            extra = sym.sym("interval", 3)  # t_a, h, segment time
            t = extra[0] + extra[1] * s
            u = self._input_expression(keys, signals, t, extra[2])
            return {"x": x, "t": s, "p": ca.vertcat(extra, p), "ode": extra[1] * self._f(x, u, p)}
        t = sym.sym("t")
        segment_time = sym.sym("segment_time")
        u = self._input_expression(keys, signals, t, segment_time)
        return {"x": x, "t": t, "u": segment_time, "p": p, "ode": self._f(x, u, p)}

    def _cached(self, key: tuple[Hashable, ...], build: Callable[[], ca.Function]) -> ca.Function:
        """A Function of this simulator's kind (virtual machine or compiled), memoised on the model
        (integrators and samplers do not depend on the vehicle's values, which enter as ``p``)."""
        return self.model.function(("simulation", self.compiled, self.vehicle.steering) + key, build)

    def _integrator(self, keys: tuple[str, ...], signals: tuple[Signal, ...], grid: np.ndarray,
                    options: SimulationOptions) -> ca.Function:
        key = ("integrator", keys, signals, grid.tobytes(), options)

        def build() -> ca.Function:
            dae = self._dae(keys, signals, normalised=False)
            if options.method == "cvodes":
                opts: dict[str, Any] = {"abstol": options.absolute_tolerance, "reltol": options.relative_tolerance,
                                        "max_num_steps": options.max_steps, "disable_internal_warnings": True,
                                        "show_eval_warnings": False}
            else:
                elements = fixed_steps(grid[-1] - grid[0], options.step, len(grid) - 1)
                opts = {"number_of_finite_elements": elements}
                if options.method == "collocation":
                    opts.update({"collocation_scheme": "radau", "interpolation_order": options.collocation_degree})
            return ca.integrator("simulation", options.method, dae, float(grid[0]), [float(g) for g in grid], opts)

        return self._cached(key, build)

    def _stepper(self, keys: tuple[str, ...], signals: tuple[Signal, ...], options: SimulationOptions) -> ca.Function:
        """A CVODES integrator over one interval of free start and length (to locate failures)."""
        def build() -> ca.Function:
            dae = self._dae(keys, signals, normalised=True)
            return ca.integrator("locate", "cvodes", dae, 0.0, 1.0,
                                 {"abstol": options.absolute_tolerance, "reltol": options.relative_tolerance,
                                  "max_num_steps": options.max_steps, "disable_internal_warnings": True,
                                  "show_eval_warnings": False})

        return self._cached(("stepper", keys, signals, options), build)

    def _samplers_for(self, keys: tuple[str, ...], signals: tuple[Signal, ...], count: int) -> ca.Function:
        def build() -> ca.Function:
            sym = self._symbol
            t = sym.sym("t")
            segment_time = sym.sym("segment_time")
            x = sym.sym("x", len(self.model.state_names))
            p = sym.sym("p", len(self.p))
            u = self._input_expression(keys, signals, t, segment_time)
            sample = ca.Function("sample", [t, segment_time, x, p], [u, ca.densify(self._outputs(x, u, p))])
            # one map over the samples; p (input 3) is shared, not repeated
            return sample.map("samples", "serial", count, [3], [])

        return self._cached(("sampler", keys, signals, count), build)

    def validity_end(self, outputs: FloatArray, out_times: FloatArray) -> tuple[int, str] | None:
        """``(k, reason)`` of the first sample past the load transfer's validity, or None: a wheel's
        lift-off with the rigid load transfer; rollover — every wheel of one side lifted, ``|LTR| = 1`` —
        with a roll model (:mod:`handling.model.roll`), which carries single lifted wheels."""
        model = self.model
        if "lift_off" in model.replaced_margins:
            ratio = np.abs(outputs[model.output_index("load_transfer_ratio")])
            over = np.where(ratio >= 1.0 - ROLLOVER_LTR)[0]
            if not over.size:
                return None
            k = int(over[0])
            return k, (f"rollover at t = {out_times[k]:.6g} s: every wheel of one side has lifted off (load transfer "
                       "ratio ±1), and the roll model does not hold beyond, so the simulation stops there")
        lifted = np.where(outputs[model.output_index("lift_off")] > 0.5)[0]
        if not lifted.size:
            return None
        k = int(lifted[0])
        wheels = [c for c in model.contact_names if outputs[model.output_index(f"Fz_{c}"), k] <= 0.0]
        return k, (f"wheel lift-off at {', '.join(wheels) or 'a contact'} at t = {out_times[k]:.6g} s: the "
                   "model's load transfer does not hold past lift-off, so the simulation stops there")

    # ---------------------------------------------------------------- running
    def run(self, inputs: Mapping[str, Any], duration: float, initial_state: ArrayLike | TrimResult | None = None, *,
            rate: float = DEFAULT_RATE, times: Sequence[float] | None = None, options: SimulationOptions | None = None,
            stop_on_lift_off: bool = True, maneuver: str = "custom inputs") -> SimulationResult:
        """Integrate the model from ``initial_state`` under ``inputs``.

        Parameters
        ----------
        inputs : mapping of str to Signal or float
            Either the model's input names (``model.input_names``) or ``steering_input`` (δ in
            rad, or σ) and ``mean_speed_input`` (m/s). A steer angle beyond the trims' 60° is
            refused (:func:`check_steering`; a custom signal without ``bounds`` is not checked).
        duration : float
            Simulated time, s (from t = 0).
        initial_state : sequence of floats (one per model state, ``state_names``) or TrimResult, optional
            (u, v, r, X, Y, ψ) at t = 0; default: at rest at the origin.
        rate : float
            Output sample rate, Hz (ignored if ``times`` is given).
        times : sequence of float, optional
            Explicit increasing output times in [0, duration], starting at 0.
        options : SimulationOptions, optional
        stop_on_lift_off : bool
            Stop (with ``success = False``) at the first sample where a wheel has lifted off:
            the model's rigid load transfer does not hold past lift-off (as in the trim); with a
            roll model (a vehicle file's ``[suspension]``), at the first sample of rollover,
            every wheel of one side lifted.
        maneuver : str
            A label for the result.

        Returns
        -------
        SimulationResult

        Notes
        -----
        The inputs are expressions of t inside the integrated ODE ẋ = f(x, u(t), p), so the
        integrator sees the exact input; at every input breakpoint (steps, ramp corners, table
        rows) the integration grid gets an extra node where the integrator is stopped and
        restarted (CasADi does so where its piecewise-constant control changes; that control
        carries the time of the current smooth piece of the inputs). With the default CVODES
        the whole grid is integrated in one call. If it fails, the grid is re-integrated
        interval by interval and the failing interval bisected to find when it fails; the result
        ends at the last output time reached and says why it stopped.
        """
        options = options or SimulationOptions()
        duration = finite(duration, "duration")
        if not duration > 0:
            raise SpecificationError(f"duration must be > 0 s, got {duration:g}")
        if duration > MAX_DURATION:
            raise SpecificationError(f"a duration of {duration:g} s is longer than the {MAX_DURATION:g} s one simulation "
                                     "may take; simulate the maneuver in parts")
        keys, signals = self._signals(inputs)
        output_times = self._output_times(duration, rate, times)
        x0 = self._initial_state(initial_state)
        end = float(output_times[-1])
        breakpoints = sorted({b for s in signals for b in s.breakpoints if 0.0 < b < end})
        if options.method != "cvodes":  # sizes first: a fixed-step run beyond the limit is refused at once
            fixed_steps(end, options.step, len(output_times) + len(breakpoints) - 1)
        grid, is_output, segment = _integration_grid(output_times, breakpoints)

        states, reason, stop_time = self._integrate(keys, signals, grid, segment, x0, options)
        states = states[:, is_output[:states.shape[1]]]
        out_times = grid[is_output][:states.shape[1]]
        count = states.shape[1]
        samples = self._sample(keys, signals, grid, segment, is_output, states, count)
        inputs_on_grid, outputs, xdot = samples
        # non-finite derivatives: the equations of motion left their valid range
        bad = np.where(~np.all(np.isfinite(xdot), axis=0) | ~np.all(np.isfinite(states), axis=0))[0]
        if bad.size:
            k = int(bad[0])
            cut = max(k, 1)
            reason = (f"the equations of motion became non-finite (NaN or inf) at t = {out_times[k]:.6g} s; "
                      "the state left the model's valid range")
            stop_time = float(out_times[k])
            states, out_times = states[:, :cut], out_times[:cut]
            inputs_on_grid, outputs = inputs_on_grid[:, :cut], outputs[:, :cut]
        if stop_on_lift_off and len(out_times):
            stop = self.validity_end(outputs, out_times)
            if stop is not None:
                k, reason = stop
                stop_time = float(out_times[k])
                cut = k + 1
                states, out_times = states[:, :cut], out_times[:cut]
                inputs_on_grid, outputs = inputs_on_grid[:, :cut], outputs[:, :cut]

        model = self.model
        success = reason is None
        samples_text = f"{len(out_times)} samples"
        if success:
            message = (f"simulated {duration:g} s ({samples_text}) with {options.method}")
        else:
            message = f"stopped at t = {stop_time:.6g} s of {duration:g} s ({samples_text} kept): {reason}"
        return SimulationResult(
            success=success, message=message, vehicle=self.vehicle.name, maneuver=maneuver, t=out_times.copy(),
            states={name: states[i].copy() for i, name in enumerate(model.state_names)},
            inputs={name: inputs_on_grid[i].copy() for i, name in enumerate(model.input_names)},
            outputs={name: outputs[i].copy() for i, name in enumerate(model.output_names)},
            stop_time=None if success else stop_time, contact_names=list(model.contact_names),
            steering=self.vehicle.steering,
            metrics=roll_metrics(out_times, {name: outputs[i] for i, name in enumerate(model.output_names)},
                                 model.contact_names))

    def _output_times(self, duration: float, rate: float, times: Sequence[float] | None) -> FloatArray:
        if times is not None:
            out = np.asarray(times, dtype=float).ravel()
            if out.size < 2 or not np.all(np.isfinite(out)) or np.any(np.diff(out) <= 0):
                raise SpecificationError("times must be at least two finite, strictly increasing values")
            if out[0] != 0.0 or out[-1] > duration * (1 + 1e-12):
                raise SpecificationError(f"times must start at 0 and end by the duration {duration:g} s")
            return out
        rate = finite(rate, "rate")
        if not rate > 0:
            raise SpecificationError(f"rate must be > 0 Hz, got {rate:g}")
        intervals = int(math.ceil(duration * rate - 1e-9))
        if intervals > MAX_STEPS:
            raise SpecificationError(f"{intervals:.3g} output samples ({duration:g} s at {rate:g} Hz) is more than the "
                                     f"{MAX_STEPS:.0e} allowed; lower the rate or the duration")
        return np.linspace(0.0, duration, max(intervals, 1) + 1)

    def _initial_state(self, initial_state: ArrayLike | TrimResult | None) -> FloatArray:
        if initial_state is None:
            return np.zeros(len(self.model.state_names))
        if isinstance(initial_state, TrimResult):
            return initial_state.x
        x0 = np.asarray(initial_state, dtype=float).ravel()
        if x0.size != len(self.model.state_names) or not np.all(np.isfinite(x0)):
            raise SpecificationError(f"initial_state must be {len(self.model.state_names)} finite numbers "
                                     f"({', '.join(self.model.state_names)}), got {initial_state!r}")
        return x0

    def _integrate(self, keys: tuple[str, ...], signals: tuple[Signal, ...], grid: FloatArray, segment: FloatArray,
                   x0: FloatArray, options: SimulationOptions) -> tuple[FloatArray, str | None, float | None]:
        """States on the integration grid (possibly cut short), the failure reason and time."""
        integrator = self._integrator(keys, signals, grid, options)
        controls = ca.DM(segment).T
        with interrupts.solver_call() as call:
            states = np.array(integrator(x0=x0, p=self.p, u=controls)["xf"])
        if call.failed:
            if options.method != "cvodes":
                return x0[:, None], _explain(call.error), 0.0
            return self._locate_failure(keys, signals, grid, segment, x0, options, call.error)
        ok = np.all(np.isfinite(states), axis=0)
        if not ok.all():
            k = int(np.argmin(ok))
            reason = (f"the states became non-finite between t = {grid[k - 1]:.6g} s and {grid[k]:.6g} s"
                      + (" (the fixed-step integration is unstable: use a smaller step or cvodes)"
                         if options.method != "cvodes" else ""))
            return states[:, :k], reason, float(grid[k - 1])
        return states, None, None

    def _locate_failure(self, keys: tuple[str, ...], signals: tuple[Signal, ...], grid: FloatArray, segment: FloatArray,
                        x0: FloatArray, options: SimulationOptions,
                        error: RuntimeError | None) -> tuple[FloatArray, str | None, float | None]:
        """March the grid one interval at a time, then bisect the failing interval."""
        stepper = self._stepper(keys, signals, options)
        f = self.model.f

        def advance(x: FloatArray, t_a: float, h: float, piece: float) -> tuple[FloatArray | None, RuntimeError | None]:
            with interrupts.solver_call() as call:
                x_next = np.array(stepper(x0=x, p=np.concatenate([[t_a, h, piece], self.p]))["xf"]).ravel()
            if call.failed:
                return None, call.error
            return (x_next, None) if np.all(np.isfinite(x_next)) else (None, None)

        columns = [x0]
        x = x0
        reason = _explain(error)
        for k in range(1, len(grid)):
            x_next, failure = advance(x, grid[k - 1], grid[k] - grid[k - 1], segment[k])
            if x_next is None:
                # bisect [grid[k-1], grid[k]] for the last time reached
                low, high, x_low = grid[k - 1], grid[k], x
                for _ in range(40):
                    if high - low <= 1e-9 * max(1.0, abs(high)):
                        break
                    mid = 0.5 * (low + high)
                    x_mid, _ = advance(x, grid[k - 1], mid - grid[k - 1], segment[k])
                    if x_mid is None:
                        high = mid
                    else:
                        low, x_low = mid, x_mid
                reason = _explain(failure) if failure is not None else "the states became non-finite"
                for when in (low, high):
                    rates = np.array(f(x_low, self._input_at(keys, signals, when, segment[k]), self.p)).ravel()
                    if not np.all(np.isfinite(rates)):
                        reason = ("the equations of motion became non-finite (NaN or inf): the state or the "
                                  "inputs left the model's valid range")
                        break
                state_text = ", ".join(f"{n} = {v:.4g}" for n, v in zip(self.model.state_names[:3], x_low))
                reason = f"the integration failed at t = {low:.6g} s ({state_text}): {reason}"
                return np.array(columns).T, reason, float(low)
            columns.append(x_next)
            x = x_next
        # the one-shot call failed but the marching did not: keep the marched solution
        return np.array(columns).T, None, None

    def _input_at(self, keys: tuple[str, ...], signals: tuple[Signal, ...], t: float,
                  segment_time: float) -> FloatArray:
        ts, ss = ca.SX.sym("t"), ca.SX.sym("s")
        function = ca.Function("u", [ts, ss], [self._input_expression(keys, signals, ts, ss)])
        return np.array(function(t, segment_time)).ravel()

    def _sample(self, keys: tuple[str, ...], signals: tuple[Signal, ...], grid: FloatArray, segment: FloatArray,
                is_output: NDArray[np.bool_], states: FloatArray,
                count: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        if count == 0:
            empty = np.zeros((0, 0))
            return (np.zeros((len(self.model.input_names), 0)), np.zeros((len(self.model.output_names), 0)), empty)
        out_grid = grid[is_output][:count]
        # an output time belongs to the piece that starts there (right-continuous inputs)
        out_segment = _segment_of(out_grid, segment, grid)
        sampler = self._samplers_for(keys, signals, count)
        u, y = evaluate(sampler, [out_grid, out_segment, states, self.p])
        # the accelerations are what f integrates (u̇ = a_x + v r, v̇ = a_y − u r, ṙ)
        rows = [self.model.output_index(n) for n in ("longitudinal_acceleration", "lateral_acceleration",
                                                     "yaw_acceleration")]
        return u, y, y[rows]


def _integration_grid(output_times: np.ndarray,
                      breakpoints: Sequence[float]) -> tuple[FloatArray, NDArray[np.bool_], FloatArray]:
    """Union of output times and breakpoints, with the segment time of every interval.

    Returns ``(grid, is_output, segment)``: ``segment[k]`` is the mid-time of the smooth input
    piece that contains the interval ending at ``grid[k]`` (``segment[0] = segment[1]``).
    """
    duration = float(output_times[-1])
    tolerance = 1e-9 * max(1.0, duration)
    points = list(output_times)
    flags = [True] * len(points)
    snapped = []
    for b in breakpoints:
        k = int(np.searchsorted(output_times, b))
        near = [j for j in (k - 1, k) if 0 <= j < len(output_times) and abs(output_times[j] - b) <= tolerance]
        if near:
            snapped.append(float(output_times[near[0]]))
        else:
            snapped.append(float(b))
            points.append(float(b))
            flags.append(False)
    order = np.argsort(points, kind="stable")
    grid = np.asarray(points)[order]
    is_output = np.asarray(flags)[order]
    edges = sorted({0.0, duration, *[s for s in snapped if 0.0 < s < duration]})
    mids = np.array([0.5 * (a + b) for a, b in zip(edges, edges[1:])])
    # interval ending at grid[k] lies in the piece whose [edge_j, edge_{j+1}] contains it
    ends = grid[1:]
    piece = np.searchsorted(np.asarray(edges), ends, side="left") - 1
    piece = np.clip(piece, 0, len(mids) - 1)
    segment = np.empty(len(grid))
    segment[1:] = mids[piece]
    segment[0] = segment[1] if len(grid) > 1 else mids[0]
    return grid, is_output, segment


def _segment_of(times: np.ndarray, segment: np.ndarray, grid: np.ndarray) -> np.ndarray:
    """Segment time of the piece that starts at or before each time (right-continuous)."""
    index = np.searchsorted(grid, times, side="right")  # first interval ending after t
    index = np.clip(index, 1, len(grid) - 1)
    return segment[index]


def simulator(vehicle: VehicleLike, model_options: ModelOptions | None = None, compiled: bool = False) -> Simulator:
    """A cached :class:`Simulator` for a vehicle.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
        A vehicle, a shipped name or a TOML path.
    model_options : ModelOptions, optional
    compiled : bool
        Integrate the right-hand side compiled to C (:mod:`handling.compiled`).

    Returns
    -------
    Simulator

    Notes
    -----
    Vehicles of one structure share one :class:`~handling.model.VehicleModel` graph (the
    registry, :mod:`handling.model.registry`), and the integrators built on it; their parameters
    enter as ``p``, so making a simulator is cheap.
    """
    return Simulator(vehicle, model_options, compiled=compiled)


def as_simulator(vehicle: VehicleLike | VehicleModel | Simulator, model_options: ModelOptions | None = None,
                 compiled: bool = False) -> Simulator:
    """The simulator for a vehicle, a shipped name, a path, a model or a simulator."""
    if isinstance(vehicle, Simulator):
        return vehicle
    if isinstance(vehicle, VehicleModel):
        return Simulator(vehicle.vehicle, model=vehicle, compiled=compiled)
    return simulator(vehicle, model_options, compiled)


def simulate(vehicle: VehicleLike | VehicleModel | Simulator, inputs: Mapping[str, Any], duration: float,
             initial_state: ArrayLike | TrimResult | None = None, *, model_options: ModelOptions | None = None,
             compiled: bool = False, **run_options: Any) -> SimulationResult:
    """Simulate a vehicle under given inputs (see :meth:`Simulator.run`).

    Parameters
    ----------
    vehicle : Vehicle, str, path-like, VehicleModel or Simulator
    inputs : mapping of str to Signal or float
        The model's input names, or ``steering_input`` and ``mean_speed_input``.
    duration : float
        s.
    initial_state : sequence of floats (one per model state, ``state_names``) or TrimResult, optional
        Default: at rest.
    model_options : ModelOptions, optional
    compiled : bool
        Integrate with the right-hand side and outputs compiled to C (:mod:`handling.compiled`;
        falls back to the virtual machine with a notice where there is no C compiler).
    **run_options
        ``rate``, ``times``, ``options``, ``stop_on_lift_off``, ``maneuver`` of
        :meth:`Simulator.run`.

    Returns
    -------
    SimulationResult

    Notes
    -----
    Integrates ẋ = f(x, u(t), p), the model graph of :class:`~handling.model.VehicleModel`
    (thesis 3.1–3.44, docs/design.md §4), the same graph the trim solves for ẋ = 0.

    Examples
    --------
    >>> r = simulate("6rwtv", {"track_speed_left": -7.0, "track_speed_right": 7.0}, 20.0)
    >>> r.success  # doctest: +SKIP
    True
    """
    return as_simulator(vehicle, model_options, compiled).run(inputs, duration, initial_state, **run_options)
