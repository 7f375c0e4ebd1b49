"""Open differentials: the equal-torque condition of every driven axle, solved inside the graph
(:class:`OpenDifferentials`), and the driveline they make (:class:`OpenDifferentialDrive`)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca

from ..typing import Value
from .contacts import FORCE_FIELDS, ContactForces, ContactKinematics
from .declarations import Variable
from .drivelines import Assembly, Driveline, LoopSolution, SteadyForms, SteadyModel, newton_loop
from .layout import TrimForm
from .options import OPEN_LOAD_ITERATIONS


def unknowns(axles: int) -> tuple[Variable, ...]:
    """The open differentials' own trim unknowns (and outputs): each axle's half speed
    difference d_i, declared with its unit."""
    return tuple(Variable(f"differential_{i + 1}", "m/s", f"half speed difference of axle {i + 1}'s open "
                          "differential, (V_R - V_L)/2") for i in range(axles))


def _given(d: ca.SX | None) -> ca.SX:
    """The open differentials' speed differences d, which every form of theirs has."""
    if d is None:
        raise TypeError("the open differentials' speed differences d are missing")
    return d


class OpenDifferentials:
    r"""The equal-torque condition of an open differential on every axle, solved in the graph.

    Per axle i the wheel peripheral speeds are V_L,i = V_w − d_i and V_R,i = V_w + d_i (the
    axle's mean is the wheel-speed input V_w). An open differential gives both wheels the same
    drive torque; with massless wheels the torque is r_w F_x (F_x the shear force of the force
    law in the wheel frame; rolling resistance acts apart), so d solves

    .. math:: g_i(d_i) = F_{x,L,i}(V_w - d_i) - F_{x,R,i}(V_w + d_i) = 0 .

    *Bracket.* Let u_L, u_R be the wheels' rolling speeds (wheel-frame u_w; body-frame u_c with
    the thesis's slips), d0 = (u_R − u_L)/2 the kinematic split that gives both wheels the same
    longitudinal sliding speed c = V_w − (u_L + u_R)/2, and d = d0 + e. The sliding speeds are
    then c − e (left) and c + e (right), and every force law gives F_x the sign of its sliding
    speed V_p − u. For |e| > |c| the two wheels slide in opposite directions, so
    g(d0 − B) > 0 > g(d0 + B) with B = sqrt(c² + ε²) > |c|: the root lies in (d0 − B, d0 + B).
    It is unique where F_x grows with the wheel's peripheral speed (more speed, more traction:
    every law of :mod:`handling.force_laws` below its peak); past a falling peak (Magic Formula
    at large slip) the bracketed root found is the one the iteration reaches from d0.

    *Solution.* For given accelerations the loads are fixed and g_i depends on d_i only, so the
    Jacobian ∂g/∂d (built by CasADi) is diagonal. Each of ``iterations`` unrolled steps takes
    the Newton step d − g ⊘ diag(∂g/∂d) if it stays inside the current bracket and bisects the
    bracket otherwise, then shrinks the bracket by the sign of g at the new point (a
    safeguarded Newton method, "rtsafe"; Press et al., *Numerical Recipes*, §9.4), with
    ``casadi.if_else`` — no Python branch on symbols. It starts from d0 (exact for straight
    driving, where d = 0) and, inside the load/acceleration loop, from the previous iterate.
    The bracket test is inclusive, so that once the bracket has collapsed onto the root the
    Newton step (of zero length) is still taken; the final steps are therefore Newton steps, and
    the derivatives of d through the unrolled steps are those of the implicit function
    −(∂g/∂d)⁻¹ ∂g/∂(·). Eight steps reach 1e-15 of the wheel load from d0 over the states of
    trims and transients up to the friction limit (tests/test_driveline.py).

    *Load loop.* The normal loads depend on the accelerations a; with d(a) the loop residual
    ρ(a) = m a − ΣF(a, d(a)) is no longer affine in a. It is solved by Newton steps on a with
    the exact Jacobian of the converged inner solution, ∂ρ/∂a − ∂ρ/∂d (∂g/∂d)⁻¹ ∂g/∂a.
    """

    def __init__(self, contact_forces: Callable[[ca.SX], list[ContactForces]],
                 loop_residual_of: Callable[[list[ContactForces], ca.SX], ca.SX], contacts: list[ContactKinematics],
                 split: ca.SX, a: ca.SX, x: ca.SX, u_in: ca.SX, p: ca.SX, wheel_speed: Value, speed_scale: float,
                 iterations: int) -> None:
        n = split.numel()
        self.iterations = iterations
        self.split, self.args = split, (x, u_in, p)
        symbolic = contact_forces(a)
        gap = ca.vertcat(*[symbolic[2 * i].f_x - symbolic[2 * i + 1].f_x for i in range(n)])
        slope = ca.jacobian(gap, split)
        if not slope.sparsity().is_subset(ca.Sparsity.diag(n)):  # pragma: no cover - structural guard
            raise AssertionError("open differentials: the equal-torque Jacobian must be diagonal")
        self._newton = ca.Function("differential_newton", [split, a, x, u_in, p], [gap, ca.diag(slope)])
        rolling_left = ca.vertcat(*[contacts[2 * i].u_slip for i in range(n)])
        rolling_right = ca.vertcat(*[contacts[2 * i + 1].u_slip for i in range(n)])
        self.start = 0.5 * (rolling_right - rolling_left)
        half_width = ca.sqrt((wheel_speed - 0.5 * (rolling_left + rolling_right)) ** 2 + speed_scale ** 2)
        self.lower, self.upper = self.start - half_width, self.start + half_width
        self._keys = [key for key in FORCE_FIELDS if getattr(symbolic[0], key) is not None]  # sinkage: soft ground
        self._absent = [key for key in FORCE_FIELDS if getattr(symbolic[0], key) is None]
        self._flat = ca.Function("open_forces", [split, a, x, u_in, p],
                                 [ca.vertcat(*[ca.SX(getattr(fc, key)) for fc in symbolic for key in self._keys])])
        residual = loop_residual_of(symbolic, a)
        self._loop = ca.Function("open_load_loop", [a, split, x, u_in, p],
                                 [residual, ca.jacobian(residual, a), ca.jacobian(residual, split),
                                  ca.jacobian(gap, a)])

    def solve_split(self, accel: ca.SX | ca.DM, start: ca.SX | None = None) -> ca.SX:
        """d at the accelerations ``accel`` (from ``start``, default the kinematic split d0)."""
        d = self.start if start is None else start
        lower, upper = self.lower, self.upper
        gap, slope = self._newton(d, accel, *self.args)
        for _ in range(self.iterations):
            trial = d - gap / slope
            inside = (trial >= lower) * (trial <= upper)
            d = ca.if_else(inside, trial, 0.5 * (lower + upper))
            gap, slope = self._newton(d, accel, *self.args)
            lower = ca.if_else(gap > 0, d, lower)
            upper = ca.if_else(gap > 0, upper, d)
        return d

    def forces(self, accel: ca.SX | ca.DM, d: ca.SX) -> list[ContactForces]:
        """Per-contact loads and forces at the accelerations and speed differences given."""
        values = self._flat(d, accel, *self.args)
        width = len(self._keys)
        absent: dict[str, Any] = dict.fromkeys(self._absent)  # sinkage off soft ground
        return [ContactForces(**{key: values[c * width + k] for k, key in enumerate(self._keys)}, **absent)
                for c in range(values.numel() // width)]

    def loads_and_forces(self, accel: ca.SX) -> list[ContactForces]:
        """Per-contact loads and forces at ``accel``, with d solved there."""
        return self.forces(accel, self.solve_split(accel))

    def solve_loop(self, steps: int) -> tuple[ca.SX | ca.DM, ca.SX]:
        """Accelerations and speed differences of the load/acceleration loop (``steps`` Newton
        steps on a from a = 0, each with d re-solved from the previous d)."""
        accel: ca.SX | ca.DM = ca.DM.zeros(2)
        d = self.solve_split(accel)
        for _ in range(steps):
            value, by_accel, by_split, gap_by_accel = self._loop(accel, d, *self.args)
            _, slope = self._newton(d, accel, *self.args)
            jacobian = by_accel - ca.mtimes(by_split, gap_by_accel / ca.repmat(slope, 1, 2))
            accel = accel - ca.solve(jacobian, value)
            d = self.solve_split(accel, d)
        return accel, d


class OpenDifferentialDrive(Driveline):
    """An open differential on every axle of an Ackermann-steered vehicle (``driveline =
    "open"``): V_L,i = V_w − d_i, V_R,i = V_w + d_i, with each axle's half speed difference d_i
    an unknown of its own — solved inside the graph for the model form (:class:`OpenDifferentials`),
    and beside the equilibrium by the trim, whose extra equations are the equal drive torques
    F_x,L,i = F_x,R,i at the steady loads.
    """

    def __init__(self, graph: Assembly) -> None:
        super().__init__(graph)
        self.unknowns = unknowns(graph.n)
        self._split = ca.SX.sym("d", graph.n)
        self.start: ca.SX | None = None  # the kinematic split d0, set by loop()

    @property
    def split(self) -> ca.SX | None:
        return self._split

    def at(self, contacts: list[ContactKinematics], d: ca.SX | None) -> list[ContactKinematics]:
        return contacts if d is self._split else [con.substituted(self._split, _given(d)) for con in contacts]

    def steady_values(self, steady: ca.SX, d: ca.SX | None) -> ca.SX:
        return ca.substitute(steady, self._split, _given(d))

    def declared(self, d: ca.SX | None) -> list[tuple[Variable, Value]]:
        return list(zip(self.unknowns, ca.vertsplit(_given(d))))

    def loop(self, contacts: list[ContactKinematics],
             wheel_speed: Value | None = None) -> LoopSolution:
        graph = self.graph
        x, u_in, p, a, opts, loads = graph.x, graph.u_in, graph.p, graph.a, graph.options, graph.loads
        if wheel_speed is None:
            raise TypeError("open differentials share the drive's wheel-speed input (Ackermann steering)")
        differential = OpenDifferentials(lambda accel: loads.forces(accel, contacts), loads.loop_residual, contacts,
                                         self._split, a, x, u_in, p, wheel_speed, opts.speed_scale,
                                         opts.differential_iterations)
        residual = loads.loop_residual(differential.loads_and_forces(a), a)
        load_loop = ca.Function("load_loop", [a, x, u_in, p], [residual], ["a", "x", "u", "p"], ["residual"])
        self.start = differential.start
        # d solved inside the graph (simulations, linearisations), and the slips and wheel speeds
        # at the solved speed differences
        accel, d = differential.solve_loop(max(opts.load_iterations, OPEN_LOAD_ITERATIONS))
        forces = differential.forces(accel, d)
        return accel, forces, [con.substituted(self._split, d) for con in contacts], d, load_loop

    def steady_forms(self) -> SteadyForms:
        """The steady form and the equal-torque gaps with d given ``(x, u, d, p)``."""
        graph = self.graph
        x, u_in, p, split = graph.x, graph.u_in, graph.p, self._split
        forces = graph.loads.forces(graph.steady_accel, graph.steady_contacts)
        steady = ca.Function("f_steady_split", [x, u_in, split, p], [graph.steady_equations(forces)],
                             ["x", "u", "d", "p"], ["xdot"])
        gap = ca.Function("split_gap_steady", [x, u_in, split, p],
                          [ca.vertcat(*[forces[2 * i].f_x - forces[2 * i + 1].f_x for i in range(graph.n)])],
                          ["x", "u", "d", "p"], ["gap"])
        return steady, gap

    def trim_form(self, model_f: ca.Function, steady: SteadyForms, outputs: ca.Function, linear_loads: ca.Function,
                  steady_model: SteadyModel | None) -> tuple[TrimForm, ca.Function]:
        """d given (unknowns of the trim's Newton system, with the equal-torque equations beside
        the equilibrium), the load loop solved for that d, the parts' states at their steady
        values; the steady form ``(x, u, p)`` is the model form itself, which solves d inside."""
        graph = self.graph
        x, u_in, p, a, split, opts = graph.x, graph.u_in, graph.p, graph.a, self._split, graph.options
        loads, contacts = graph.loads, graph.steady_contacts
        residual_given = loads.loop_residual(loads.forces(a, contacts), a)
        loop_given = ca.Function("load_loop_split", [a, x, u_in, split, p],
                                 [residual_given, ca.jacobian(residual_given, a)])
        steps = max(opts.load_iterations, OPEN_LOAD_ITERATIONS)
        accel_given = newton_loop(lambda accel: loop_given(accel, x, u_in, split, p), steps)
        forces_given = loads.forces(accel_given, contacts)
        _, _, values_given, _ = graph.assemble(accel_given, forces_given, contacts, split, steady=True)
        given = ["x", "u", "d", "p"]
        if not isinstance(steady, tuple) or self.start is None:
            raise TypeError("the open differentials' trim form is built on their steady forms, after loop()")
        steady_given, gap = steady
        form = TrimForm(
            steady=steady_given, gap=gap,
            outputs=ca.Function("outputs_split", [x, u_in, split, p], [ca.vertcat(*values_given)], given, ["y"]),
            linear_loads=ca.Function("linear_loads_split", [x, u_in, split, p],
                                     [ca.vertcat(*[fc.linear_load for fc in forces_given])], given, ["load"]),
            start=ca.Function("split_start", [x, u_in, p], [self.start], ["x", "u", "p"], ["d0"]),
            unknowns=self.unknowns)
        if steady_model is None:
            return form, model_f
        f_steady = ca.Function("f_steady", [x, u_in, p], [graph.assemble(*steady_model)[0]], ["x", "u", "p"],
                               ["xdot"])
        return form, f_steady
