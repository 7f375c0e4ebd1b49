"""The stability report's computations written the way a user would without this package: the
benchmark's peer of ``handling report`` (:mod:`handling.report.stability`).

On :class:`analysis.numpy_model.NumpyVehicle` (NumPy right-hand side, ``scipy.optimize.fsolve``
trims), for one vehicle and the report's grid (:class:`handling.report.stability.ReportGrid`):

* constant-radius sweeps (ISO 4138): trims marched up in speed with warm starts, the end of the
  steady states bisected ``refine`` times; at every trim the per-contact cornering stiffness
  C = −∂F_y/∂α (s_x and F_z held) by central differences of the force law, Bayar's
  S = Σ x_i C_i, the static margin −S/(C L) and its class, the eigenvalues of a central-difference
  Jacobian of (u̇, v̇, ṙ), and the understeer gradient dδ/da_y (or dσ/da_y) by central
  differences of re-solved trims along speed;
* the constant-input sweep (δ = 0.1 rad or σ = 0.1) with the yaw-rate and curvature gains;
* at the report's operating points, the sensitivities of the steering input and of S to every
  vehicle parameter by central differences of re-solved trims.

Figures and Markdown are not part of it (the package's report draws them after these numbers).
Mirrors the package's default options only, like :mod:`analysis.numpy_model`.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from scipy.optimize import fsolve

from .numpy_model import EPS, SLIP_EPS, NumpyVehicle

#: Parameters whose sensitivities the peer computes, as (name, section, field, axle index or None).
PARAMETERS = [("mass", "hull", "mass", None), ("yaw_inertia", "hull", "yaw_inertia", None),
              ("cg_height", "hull", "cg_height", None), ("track_width", "hull", "track_width", None),
              ("frontal_area", "hull", "frontal_area", None), ("drag_coefficient", "hull", "drag_coefficient", None),
              ("friction", "ground", "friction", None), ("rolling_resistance", "ground", "rolling_resistance", None),
              ("rolling_resistance_speed", "ground", "rolling_resistance_speed", None),
              ("air_density", "environment", "air_density", None), ("gravity", "environment", "gravity", None)]
PER_AXLE = [("position", "axles", "positions"), ("suspension_stiffness", "axles", "suspension_stiffness"),
            ("peak", "ground", "peak"), ("shape", "ground", "shape")]


def _smooth_abs(value):
    return np.sqrt(value * value + EPS * EPS)


class PeerAnalysis:
    """Steady states and linear criteria of one vehicle with NumPy and SciPy only."""

    def __init__(self, vehicle, tolerance: float = 0.005):
        self.vehicle = vehicle
        self.peer = NumpyVehicle(vehicle)
        self.tolerance = tolerance
        self.span = self.peer.x[0] - self.peer.x[-1]

    # ------------------------------------------------------------------ steady states
    def inputs_of(self, steering_input: float, speed_input: float) -> np.ndarray:
        """(δ, V_p) for Ackermann, (V_L, V_R) from σ and the mean speed for skid steering."""
        if self.peer.ackermann:
            return np.array([steering_input, speed_input])
        return speed_input * np.array([1.0 - 0.5 * steering_input, 1.0 + 0.5 * steering_input])

    def steering_of(self, inputs) -> float:
        if self.peer.ackermann:
            return float(inputs[0])
        return float((inputs[1] - inputs[0]) / (0.5 * (inputs[0] + inputs[1])))

    def guess(self, radius: float, speed: float) -> np.ndarray:
        """Kinematic guess (v = 0, inputs of rolling without slip) for fsolve's (v, input 1, input 2)."""
        if self.peer.ackermann:
            return np.array([0.0, math.atan(self.peer.base / radius), speed])
        half = 0.5 * self.peer.t * speed / radius
        return np.array([0.0, speed - half, speed + half])

    def radius_trim(self, radius, speed, guess):
        """(state (u, v, r), inputs) on a radius at a speed, or None."""
        solution, ok, _ = self.peer.trim(radius, speed, guess)
        if not ok or not np.all(np.isfinite(solution)):
            return None
        v = solution[0]
        state = np.array([math.sqrt(speed * speed - v * v), v, speed / radius])
        if self.peer.ackermann and abs(solution[1]) > math.radians(60.0):
            return None
        return state, solution[1:]

    def input_trim(self, inputs, guess):
        """The steady (u, v, r) at fixed inputs, or None."""
        scale = np.array([1.0, 1.0, self.peer.iz / (self.peer.m * self.span)])

        def equations(z):
            return self.peer.rhs(np.array([z[0], z[1], z[2], 0.0, 0.0, 0.0]), inputs)[:3] * scale

        solution, info, flag, _ = fsolve(equations, guess, full_output=True, xtol=1e-12)
        converged = flag == 1 or float(np.max(np.abs(info["fvec"]))) < 1e-11
        if not converged or solution[0] <= 0:
            return None
        return solution

    # ------------------------------------------------------------------ linear criteria
    def cornering_stiffness(self, state, inputs) -> np.ndarray:
        """Per-axle C = −∂F_y/∂α, N/rad: central differences of the flexible pad in s_y, times
        ∂s_y/∂α with s_x and the peripheral speed held (u_w held, v_w = |u_w| tan α)."""
        peer = self.peer
        e = peer.evaluate(np.array([*state, 0.0, 0.0, 0.0]), inputs)
        sx, sy, fz = e["sx"], e["sy"], e["fz"]
        peak, shape = peer.peak[peer.axle], peer.shape[peer.axle]

        def lateral(s_y):
            resultant = np.sqrt(sx ** 2 + s_y ** 2 + SLIP_EPS ** 2)
            return -peak * peer.mu * (-np.expm1(-shape * resultant)) / resultant * s_y

        h = 1e-6
        d_force = (lateral(sy + h) - lateral(sy - h)) / (2 * h) * fz
        u_w, v_w, v_p = e["uw"], e["vw"], e["vp"]
        d_slip = (_smooth_abs(u_w) ** 2 + v_w ** 2) / (_smooth_abs(u_w) * _smooth_abs(v_p))
        contact = -d_force * d_slip
        return contact.reshape(peer.n, 2).sum(axis=1)

    def criteria(self, state, inputs) -> dict:
        stiffness = self.cornering_stiffness(state, inputs)
        s = float(self.peer.x @ stiffness)
        margin = -s / (stiffness.sum() * self.span)
        classification = ("neutral" if abs(margin) <= self.tolerance else
                          "understeer" if margin > 0 else "oversteer")
        return {"cornering_stiffness": stiffness, "S": s, "static_margin": margin,
                "classification": classification}

    def eigenvalues(self, state, inputs) -> np.ndarray:
        """Eigenvalues of the central-difference Jacobian of (u̇, v̇, ṙ)."""
        a = np.empty((3, 3))
        for j in range(3):
            h = 1e-6 * max(1.0, abs(state[j]))
            plus, minus = np.array([*state, 0, 0, 0], float), np.array([*state, 0, 0, 0], float)
            plus[j] += h
            minus[j] -= h
            a[:, j] = (self.peer.rhs(plus, inputs)[:3] - self.peer.rhs(minus, inputs)[:3]) / (2 * h)
        return np.linalg.eigvals(a)

    def lateral_acceleration(self, state, inputs) -> float:
        return float(self.peer.evaluate(np.array([*state, 0, 0, 0]), inputs)["ay"])

    # ------------------------------------------------------------------ sweeps
    def _march(self, speeds, solve, refine: int):
        good, previous = [], None
        for speed in sorted(speeds):
            point = solve(speed, previous)
            if point is None:
                low = good[-1] if good else None
                high = speed
                if low is not None:
                    for _ in range(refine):
                        middle = 0.5 * (low[0] + high)
                        trial = solve(middle, low)
                        if trial is None:
                            high = middle
                        else:
                            low = (middle, *trial)
                return good, high
            good.append((speed, *point))
            previous = good[-1]
        return good, None

    def constant_radius(self, radius: float, speeds, refine: int) -> dict:
        def solve(speed, previous):
            guess = (self.guess(radius, speed) if previous is None else
                     np.array([previous[1][1] * speed / previous[0], previous[2][0] if self.peer.ackermann else
                               previous[2][0] * speed / previous[0], previous[2][1] * speed / previous[0]]))
            return self.radius_trim(radius, speed, guess)

        good, end = self._march(speeds, solve, refine)
        rows = []
        for speed, state, inputs in good:
            guess = np.array([state[1], *inputs])
            h = 1e-4 * speed
            ahead, behind = self.radius_trim(radius, speed + h, guess), self.radius_trim(radius, speed - h, guess)
            gradient = math.nan
            if ahead is not None and behind is not None:
                gradient = ((self.steering_of(ahead[1]) - self.steering_of(behind[1]))
                            / (self.lateral_acceleration(*ahead) - self.lateral_acceleration(*behind)))
            rows.append({"speed": speed, "steering_input": self.steering_of(inputs), "state": state,
                         "lateral_acceleration": self.lateral_acceleration(state, inputs),
                         "gradient_total": gradient, "eigenvalues": self.eigenvalues(state, inputs),
                         **self.criteria(state, inputs)})
        return {"radius": radius, "points": rows, "end": end}

    def constant_input(self, speeds, steering_input: float, refine: int) -> dict:
        def solve(speed, previous):
            inputs = self.inputs_of(steering_input, speed)
            if previous is None:
                guess = np.array([speed, 0.0, 0.0])
                # from straight driving at this speed input, then the kinematic yaw rate
                guess[2] = (speed * math.tan(steering_input) / self.peer.base if self.peer.ackermann else
                            (inputs[1] - inputs[0]) / self.peer.t)
            else:
                guess = previous[1] * speed / previous[0]
            state = self.input_trim(inputs, guess)
            return None if state is None else (state, inputs)

        good, end = self._march(speeds, solve, refine)
        rows = [{"speed_input": speed, "yaw_rate_gain": state[2] / steering_input,
                 "curvature_gain": state[2] / max(math.hypot(state[0], state[1]), EPS) / steering_input,
                 "state": state}  # the package's κ = r/max(V, 0.01 m/s) (handling.model.hull)
                for speed, state, _ in good]
        return {"points": rows, "end": end}

    # ------------------------------------------------------------------ sensitivities
    def _variant(self, name: str, section: str, key: str, index, value: float):
        part = getattr(self.vehicle, section)
        if index is None:
            part = dataclasses.replace(part, **{key: value})
        else:
            values = list(getattr(part, key))
            values[index] = value
            part = dataclasses.replace(part, **{key: tuple(values)})
        return PeerAnalysis(dataclasses.replace(self.vehicle, **{section: part}), self.tolerance)

    def parameters(self):
        """(name, section, field, index, value) of every parameter the peer differentiates."""
        rows = [(name, section, key, None, float(getattr(getattr(self.vehicle, section), key)))
                for name, section, key, _ in PARAMETERS]
        for name, section, key in PER_AXLE:
            for i, value in enumerate(getattr(getattr(self.vehicle, section), key)):
                rows.append((f"{name}_{i + 1}", section, key, i, float(value)))
        return rows

    def sensitivities(self, radius: float, speed: float) -> dict:
        """d(steering input)/dp and dS/dp at a radius and speed, central differences of re-solved trims."""
        base = self.radius_trim(radius, speed, self.guess(radius, speed))
        if base is None:
            return {}
        guess = np.array([base[0][1], *base[1]])
        out = {}
        for name, section, key, index, value in self.parameters():
            h = 1e-5 * abs(value) if value != 0 else 1e-6
            ends = []
            for sign in (1.0, -1.0):
                variant = self._variant(name, section, key, index, value + sign * h)
                point = variant.radius_trim(radius, speed, guess)
                if point is None:
                    break
                ends.append((variant.steering_of(point[1]), variant.criteria(*point)["S"]))
            if len(ends) == 2:
                out[name] = {"steering": (ends[0][0] - ends[1][0]) / (2 * h), "bayar": (ends[0][1] - ends[1][1]) / (2 * h)}
        return out


def study(vehicle, grid, tolerance: float = 0.005, static_speed: float = 1.0, steering_input: float = 0.1) -> dict:
    """Everything the package's :func:`handling.report.stability.study` computes, the peer's way."""
    analysis = PeerAnalysis(vehicle, tolerance)
    straight = analysis.radius_trim(math.inf, static_speed, analysis.guess(math.inf, static_speed))
    static = None if straight is None else analysis.criteria(*straight)
    points = {}
    for radius, speed in grid.points:
        point = analysis.radius_trim(radius, speed, analysis.guess(radius, speed))
        if point is not None:
            points[(radius, speed)] = {"steering_input": analysis.steering_of(point[1]),
                                       "eigenvalues": analysis.eigenvalues(*point), **analysis.criteria(*point),
                                       "sensitivities": analysis.sensitivities(radius, speed)}
    return {"static": static, "points": points,
            "radius_sweeps": {r: analysis.constant_radius(r, grid.speeds, grid.refine) for r in grid.radii},
            "gains": analysis.constant_input(grid.gain_speeds, steering_input, grid.refine + 2)}
