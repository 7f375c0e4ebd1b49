"""Design by optimisation on the model graph: free parameters, targets and an objective subject to
the trim equations, solved by IPOPT with CasADi's exact derivatives through ``p``.

The unknowns are the free parameters θ (scaled to [0, 1] between their bounds) and, at every
operating point j, the trim unknowns z_j. The constraints are the trim equations G(z_j, κ_j, V_j,
p(θ)) = 0 (the same residual every trim solves), the validity margins of the steady states
(:func:`handling.trim.branch_equations.branch_functions`: no wheel lifted off, the steer angle and the
wheel slips of Ackermann vehicles within their limits, wheels above their radius) and the
targets; the objective is the one asked for (normalised by its value for the base design), or —
without one — the squared scaled distance from the base design, so that the design returned is
the nearest one that meets the targets. Linear criteria (the static margin and the others) enter
through :func:`handling.stability.stiffness.criteria_function` on the symbols: IPOPT gets their
exact first derivatives, and CasADi's Hessian of the Lagrangian.

A design that IPOPT cannot make feasible is solved again for the smallest violation of the
targets (a least-squares design, the trims still holding), and the bounds and margins that are
active there are what stops it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from .. import interrupts
from ..errors import SpecificationError
from ..trim.branch_equations import KEYS, branch_functions, unknown_count
from ..trim.validity import margins
from ..model import VehicleModel
from ..model.linear import LINEAR_QUANTITIES
from ..stability.stiffness import criteria_function
from ..trim import Trimmer
from ..trim.residual import robust_residual, robust_start
from ..typing import FloatArray
from ..vehicle import Vehicle
from .spec import DesignSpec, Free, Point, design_model

#: IPOPT settings (quiet; exact Hessian from CasADi)
IPOPT: dict[str, Any] = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.max_iter": 300,
         "ipopt.tol": 1e-10, "ipopt.constr_viol_tol": 1e-10}
#: a scaled parameter this close to 0 or 1 is at its bound; a margin this small is active
ACTIVE = 1e-6
#: the validity margins of a design are kept at least this far inside (per unit weight, rad, slip):
#: a design on a limit (a wheel just lifting off) is then still a steady state its trims accept
INSIDE = 1e-8


@dataclass
class Solution:
    """What IPOPT returned: success, the scaled parameters, the trims, the active bounds and margins."""

    success: bool
    status: str
    xi: np.ndarray
    z: list
    iterations: int
    active_bounds: list = field(default_factory=list)
    active_margins: list = field(default_factory=list)
    violation: float = 0.0


class DesignProblem:
    """The NLP of a :class:`~handling.design.spec.DesignSpec` on its vehicle's graph."""

    def __init__(self, spec: DesignSpec) -> None:
        self.spec = spec
        self.vehicle = spec.vehicle
        self.model = design_model(self.vehicle)
        self.trimmer = Trimmer(self.vehicle, model=self.model)
        self.p0 = self.model.parameters(self.vehicle)
        self.points = spec.points
        self.n = unknown_count(self.model)
        self.margins = margins(self.model, self.trimmer.options)
        self.index = {name: k for k, name in enumerate(self.model.parameter_names)}
        self.xi0 = np.array([np.clip((self._value(f) - f.lower) / (f.upper - f.lower), 0.0, 1.0) for f in spec.free])

    def _value(self, free: Free) -> float:
        return float(np.mean([self.p0[self.index[e]] for e in free.entries]))

    # ------------------------------------------------------------------ symbols
    def parameters(self, xi: ca.MX | ca.DM) -> ca.MX | ca.DM:
        """p(ξ): the base vehicle's p with the free entries set (symbols or numbers)."""
        p = ca.MX(ca.DM(self.p0)) if isinstance(xi, ca.MX) else ca.DM(self.p0)
        entries = []
        for k, free in enumerate(self.spec.free):
            theta = free.lower + (free.upper - free.lower) * xi[k]
            for e in free.entries:
                entries.append((self.index[e], theta))
        for i, value in entries:
            p[i] = value
        return p

    def quantity(self, name: str, z: Any, p: ca.MX | ca.DM, xi: ca.MX | ca.DM) -> Any:
        """A named quantity at the trim z (or a free parameter)."""
        model = self.model
        for k, free in enumerate(self.spec.free):
            if name in (free.key, free.name):
                return free.lower + (free.upper - free.lower) * xi[k]
        layout = model.trim_layout
        if name in LINEAR_QUANTITIES:
            return criteria_function(model)(layout.x(z), layout.inputs(z), p)[LINEAR_QUANTITIES.index(name)]
        if name in layout.names:  # a trim unknown: the state or an input
            return z[layout.index(name)]
        if name == "steering_input":
            return model.steering.steering_input(layout.input(z, 0), layout.input(z, 1))
        return layout.outputs(model, z, p)[model.output_index(name)]

    # ------------------------------------------------------------------ starts
    def start(self) -> list[FloatArray]:
        """Trims of the base design at every point, as z vectors (the NLP's start)."""
        out = []
        for point in self.points:
            result = self.trimmer.solve(radius=point.radius, speed=point.speed)
            if not result.success:
                raise SpecificationError(
                    f"design specification {self.spec.source!r}: the {self.vehicle.name} as given has no steady state "
                    f"at {point.describe()} ({result.message}); a design starts from a vehicle that holds every point "
                    "— choose a point it can hold, or start from a vehicle file closer to the design")
            state, inputs, _ = result.solution()
            w = np.array([state["u"], state["v"], state["r"], *[inputs[k] for k in self.model.input_names]])
            out.append(robust_start(self.model, w, self.p0))
        return out

    def value(self, name: str, point: Point | None, z: FloatArray | None, xi: FloatArray) -> float:
        """A quantity's number at the trim z of ``point`` for the design ξ."""
        return float(self.quantity(name, None if point is None or z is None else ca.DM(z), self.parameters(ca.DM(xi)),
                                   ca.DM(xi)))

    # ------------------------------------------------------------------ the NLP
    def _nlp(self, least_squares: bool) -> tuple[dict[str, ca.MX], FloatArray, FloatArray, list[tuple[Any, ...]]]:
        k, n = len(self.spec.free), self.n
        xi = ca.MX.sym("xi", k)
        zs = [ca.MX.sym(f"z{j}", n) for j in range(len(self.points))]
        p = self.parameters(xi)
        g, lbg, ubg = [], [], []
        labels: list[tuple[Any, ...]] = []  # ("trim", point), ("margin", point, Margin) or ("target", Target)
        for j, point in enumerate(self.points):
            kappa = 1.0 / point.radius
            g.append(robust_residual(self.model, KEYS)(zs[j], ca.vertcat(kappa, point.speed, p)))
            lbg += [0.0] * n
            ubg += [0.0] * n
            labels += [("trim", j)] * n
            _, _, h = branch_functions(self.model, "curvature", self.trimmer.options)(
                ca.vertcat(zs[j], kappa), point.speed, p)
            g.append(h)
            for m in self.margins:
                lbg.append(INSIDE)
                ubg.append(ca.inf)
                labels.append(("margin", j, m))
        violations = []
        for t in self.spec.targets:
            z = zs[self.points.index(t.point)] if t.point is not None else None
            q = self.quantity(t.quantity, z, p, xi)
            if least_squares:
                if t.value is not None:
                    violations.append((q - t.value) / max(abs(t.value), 1.0))
                if math.isfinite(t.lower):
                    violations.append(ca.fmin(q - t.lower, 0) / max(abs(t.lower), 1.0))
                if math.isfinite(t.upper):
                    violations.append(ca.fmax(q - t.upper, 0) / max(abs(t.upper), 1.0))
                continue
            g.append(q)
            lo = t.value if t.value is not None else t.lower
            hi = t.value if t.value is not None else t.upper
            lbg.append(lo if math.isfinite(lo) else -ca.inf)
            ubg.append(hi if math.isfinite(hi) else ca.inf)
            labels.append(("target", t))
        if least_squares:
            f = ca.sumsqr(ca.vertcat(*violations)) + 1e-6 * ca.sumsqr(xi - self.xi0)
        elif self.spec.objective is not None:
            o = self.spec.objective
            z = zs[self.points.index(o.point)] if o.point is not None else None
            q = self.quantity(o.quantity, z, p, xi)
            f = o.sense * q / self._objective_scale
        else:
            f = ca.sumsqr(xi - self.xi0)
        nlp = {"x": ca.vertcat(xi, *zs), "f": f, "g": ca.vertcat(*g)}
        return nlp, np.array(lbg), np.array(ubg), labels

    def solve(self, least_squares: bool = False) -> Solution:
        """IPOPT from the base design and its trims."""
        z0 = self.start()
        k = len(self.spec.free)
        if self.spec.objective is not None:
            o = self.spec.objective
            z = z0[self.points.index(o.point)] if o.point is not None else None
            self._objective_scale = max(abs(self.value(o.quantity, o.point, z, self.xi0)), 1e-6)
        nlp, lbg, ubg, labels = self._nlp(least_squares)
        solver = ca.nlpsol("design", "ipopt", nlp, IPOPT)
        x0 = np.concatenate([self.xi0, *z0])
        lbx = np.concatenate([np.zeros(k), np.full(self.n * len(self.points), -np.inf)])
        ubx = np.concatenate([np.ones(k), np.full(self.n * len(self.points), np.inf)])
        with interrupts.solver_call() as call:
            out = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        if call.failed:
            return Solution(False, f"IPOPT stopped: {call.error}", self.xi0, z0, 0)
        stats = solver.stats()
        x = np.array(out["x"]).ravel()
        x[:k] = np.clip(x[:k], 0.0, 1.0)  # IPOPT's bounds hold to its tolerance
        g = np.array(out["g"]).ravel()
        xi, trims = x[:k], [x[k + j * self.n: k + (j + 1) * self.n] for j in range(len(self.points))]
        violation = float(max(np.max(lbg - g, initial=0.0), np.max(g - ubg, initial=0.0)))
        bounds = [(f, "lower" if xi[i] < ACTIVE else "upper") for i, f in enumerate(self.spec.free)
                  if xi[i] < ACTIVE or xi[i] > 1 - ACTIVE]
        active = [(label[1], label[2]) for label, value, lo in zip(labels, g, lbg)
                  if label[0] == "margin" and value - lo < ACTIVE]
        return Solution(bool(stats["success"]) and violation < 1e-7, stats["return_status"], xi, trims,
                        int(stats["iter_count"]), bounds, active, violation)

    def vehicle_of(self, xi: FloatArray) -> Vehicle:
        """The designed vehicle: the base vehicle's file with the free keys set."""
        from ..vehicle import vehicle_from_dict

        data = self.vehicle.to_dict()
        for k, free in enumerate(self.spec.free):
            value = float(free.lower + (free.upper - free.lower) * xi[k])
            section = data[free.section]
            if free.axle is not None:
                values = list(section[free.name]) if isinstance(section[free.name], list) else [
                    section[free.name]] * self.vehicle.axle_count
                values[free.axle - 1] = value
                section[free.name] = values
            else:
                section[free.name] = value
        return vehicle_from_dict(data, f"design of {self.vehicle.name} ({self.spec.source})")
