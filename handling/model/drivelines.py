"""Drivelines: how the drive's speed input reaches the wheels, each with its own trim unknowns
and equations.

A driveline is one class: a :class:`Driveline` built on the model's assembly (``graph``: its
symbols, the contacts and their loads, :mod:`handling.model.graph`), which says

- :attr:`~Driveline.unknowns`: the trim unknowns it adds (declared ``Variable`` s with units;
  also outputs of the same names), none for a drive whose wheel speeds the inputs impose;
- :meth:`~Driveline.loop`: the load/acceleration loop of the model form, with its own
  unknowns solved inside the graph (the simulations and linearisations);
- :meth:`~Driveline.steady_forms` and :meth:`~Driveline.trim_form`: the steady form and the
  trim's form (:class:`~handling.model.layout.TrimForm`), with its unknowns given so that the
  trim solves them beside the equilibrium;
- :meth:`~Driveline.at`: the contacts and the parts' steady states at given values of them.

:class:`LockedDrive` is every wheel at the drive's speed input (and every skid steerer: each
side's speed is an input); the open differentials are
:class:`handling.model.differential.OpenDifferentialDrive`. The assembly looks a vehicle's
driveline up in :data:`handling.model.graph.DRIVELINES`; nothing else knows which it is.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Protocol

import casadi as ca

from ..typing import Value
from ..vehicle import Vehicle
from .contacts import ContactForces, ContactKinematics, ContactLoads
from .declarations import Variable
from .layout import TrimForm
from .options import OPEN_LOAD_ITERATIONS, SX_OPTIONS, ModelOptions
from .soft_ground import Shares

#: a driveline's steady form: ``f_steady (x, u, d, p)``, with open differentials and the gap of their equations
SteadyForms = ca.Function | tuple[ca.Function, ca.Function]
#: the model form at the solved load loop: the accelerations, every contact's forces and kinematics and the
#: driveline's unknowns d (None for a drive without)
SteadyModel = tuple[ca.SX | ca.DM, list[ContactForces], list[ContactKinematics], ca.SX | None]
#: the same and the load loop's Function ``(a, x, u, p) -> residual`` (:meth:`Driveline.loop`)
LoopSolution = tuple[ca.SX | ca.DM, list[ContactForces], list[ContactKinematics], ca.SX | None, ca.Function]


class Assembly(Protocol):
    """What a driveline reads of the model's assembly (:mod:`handling.model.graph`, which builds it)."""

    vehicle: Vehicle
    options: ModelOptions
    n: int
    x: ca.SX
    u_in: ca.SX
    p: ca.SX
    a: ca.SX
    loads: ContactLoads
    steady_accel: ca.SX
    contacts: list[ContactKinematics]
    steady_contacts: list[ContactKinematics]
    has_states: bool

    def steady_equations(self, forces: list[ContactForces]) -> ca.SX: ...

    def assemble(self, accel: ca.SX | ca.DM, forces: list[ContactForces], contacts: list[ContactKinematics],
                 d: ca.SX | None, steady: bool = False) -> tuple[ca.SX, list[str], list[Value], dict[str, str]]: ...


def newton_loop(loop: Callable[[ca.SX | ca.DM], Iterable[ca.SX | ca.DM]], steps: int) -> ca.SX | ca.DM:
    """The accelerations after ``steps`` Newton steps on the load loop from a = 0 (``loop(a)``
    gives the residual and its Jacobian)."""
    accel: ca.SX | ca.DM = ca.DM.zeros(2)
    for _ in range(steps):
        value, jac = loop(accel)
        accel = accel - ca.solve(jac, value)
    return accel


@dataclass(frozen=True)
class ShareForm:
    """The steady form with the forces of the road wheels' shares of the tracks given
    (:class:`~handling.model.soft_ground.Shares`), for a trim that computes them by calls of one
    Function per share and differentiates through them by the chain rule
    (:func:`handling.trim.residual.share_residual`): the quadrature and its derivatives appear
    once in the generated code instead of once per share in every derivative — the soft-ground
    trim compiles in a fraction of the time, to the same numbers (to rounding).

    Attributes
    ----------
    inputs : casadi.Function
        ``(x, u, p) -> k``: the values each share's quadrature reads, a column per share
        (n_k × m) — of the steady state (the parts' states at their steady values, the steady
        accelerations' loads).
    steady : casadi.Function
        ``(x, u, p, S) -> xdot``: the steady form (``f_steady``) with the shares' forces S given,
        a column (f_x, f_y, m_z) per share (3 × m).
    outputs : casadi.Function
        ``(x, u, p, S) -> y``: every model output of the steady state with the forces S, at the
        steady accelerations a = (−v r, u r) — the load loop's solution at a steady state
        (docs/design.md §5), so the :attr:`TrimForm.outputs` there to rounding, without the loop.
    linear_loads : casadi.Function
        ``(x, u, p) -> load``: the normal loads before the clamp at zero at the steady
        accelerations (:attr:`TrimForm.linear_loads` at a steady state, without the loop).
    share : casadi.Function
        ``(k) -> f``: one share's (f_x, f_y, m_z) from its column of ``k`` (never inlined: a call
        node of the graphs that use it).
    quadrature : casadi.Function
        The same quadrature of the entries of k one by one (:func:`~handling.model.terramechanics.template`,
        inlined where it is called).
    """

    inputs: ca.Function
    steady: ca.Function
    outputs: ca.Function
    linear_loads: ca.Function
    share: ca.Function
    quadrature: ca.Function

    @property
    def count(self) -> int:
        """m, the number of shares."""
        return int(self.inputs.size2_out(0))

    def forces(self, k: ca.SX) -> ca.SX:
        """S (3 × m): every share's forces from the columns of ``k``, one call each."""
        return ca.horzcat(*[self.share(k[:, i]) for i in range(self.count)])

    def share_jacobian(self, columns: Iterable[int]) -> ca.Function:
        """``(k) -> (f, J)``: one share's forces and their Jacobian with respect to the entries
        ``columns`` of its column of ``k`` (3 × len(columns)), in one pass (never inlined)."""
        k = ca.SX.sym("k", self.share.size1_in(0))
        forces = ca.vertcat(*self.quadrature(*ca.vertsplit(k)))
        return ca.Function("track_share_jacobian", [k], [forces, ca.jacobian(forces, k[list(columns)])], ["k"],
                           ["f", "jac"], dict(SX_OPTIONS, never_inline=True))


class Driveline:
    """A driveline on the assembly ``graph`` (see the module docstring). Subclasses give
    :meth:`loop`, :meth:`steady_forms` and :meth:`trim_form`; the defaults are those of a drive
    without unknowns of its own."""

    #: the trim unknowns the driveline adds (``Variable`` s), in their order
    unknowns: tuple[Variable, ...] = ()

    def __init__(self, graph: Assembly) -> None:
        self.graph = graph

    @property
    def split(self) -> ca.SX | None:
        """The symbols of the driveline's unknowns the steering kind distributes the wheel speed
        by (:meth:`SteeringKind.contact_inputs <handling.vehicle.steering.SteeringKind.contact_inputs>`),
        or None where the inputs impose the wheel speeds."""
        return None

    def at(self, contacts: list[ContactKinematics], d: ca.SX | None) -> list[ContactKinematics]:
        """The contact kinematics at the driveline's unknowns ``d``."""
        return contacts

    def steady_values(self, steady: ca.SX, d: ca.SX | None) -> ca.SX:
        """The parts' steady states ``steady`` at the driveline's unknowns ``d``."""
        return steady

    def declared(self, d: ca.SX | None) -> list[tuple[Variable, Value]]:
        """``[(Variable, value)]`` of the driveline's unknowns as outputs."""
        return []

    def loop(self, contacts: list[ContactKinematics],
             wheel_speed: Value | None = None) -> LoopSolution:
        """The load/acceleration loop on the kinematics ``contacts`` (``wheel_speed``: the drive's
        wheel-speed input they were made for): (a, forces, contacts, d, load_loop), d the
        driveline's unknowns solved in the graph."""
        raise NotImplementedError

    def steady_forms(self) -> SteadyForms:
        """The steady form (u̇ = v̇ = ṙ = 0, a = (−v r, u r)): what :meth:`trim_form` takes."""
        raise NotImplementedError

    def trim_form(self, model_f: ca.Function, steady: SteadyForms, outputs: ca.Function, linear_loads: ca.Function,
                  steady_model: SteadyModel | None) -> tuple[TrimForm, ca.Function]:
        """(:class:`TrimForm`, ``f_steady (x, u, p)``) from the model's ``f``, the
        :meth:`steady_forms`, the steady outputs and linear loads ``(x, u, p)`` and the model
        form at the parts' steady values ``steady_model`` (a, forces, contacts, d; None without
        parts)."""
        raise NotImplementedError

    def share_form(self) -> ShareForm | None:
        """The steady form with the tracks' shares kept apart (:class:`ShareForm`), or None where
        the trim solves on the graph as it is (no law along the tracks; a drive whose own
        unknowns the trim solves)."""
        return None

    def form_at(self) -> ca.Function | None:
        """``(a, x, u, p) -> (xdot, y)``: the model form (ẋ and every output) at given
        accelerations a, the load loop not solved — ``f`` and ``outputs`` are it at the loop's
        solution; their Jacobians follow the solution by the implicit-function theorem
        (:func:`handling.model.linearise.jacobian_function`). None where the loop solves more
        than the accelerations (the open differentials' speed differences)."""
        return None


class LockedDrive(Driveline):
    """Every wheel's peripheral speed imposed by the inputs: a locked Ackermann drive (the
    thesis's ASWV, every wheel at the wheel-speed input V_w) and every skid steerer (each side's
    speed an input). No unknowns of its own.

    Notes
    -----
    The load/acceleration loop ρ(a) = m a − ΣF(F_z(a)) is affine in a for fixed kinematics (the
    loads are affine in a, every force linear in its load; docs/design.md §4): Newton steps with
    the exact Jacobian from a = 0 solve it, one to rounding on firm ground, more where a wheel
    lifts off or the soft ground's compaction makes it non-affine.
    """

    def loop(self, contacts: list[ContactKinematics],
             wheel_speed: Value | None = None) -> LoopSolution:
        graph = self.graph
        x, u_in, p, a, opts = graph.x, graph.u_in, graph.p, graph.a, graph.options
        residual = graph.loads.loop_residual(graph.loads.forces(a, contacts), a)
        load_loop = ca.Function("load_loop", [a, x, u_in, p], [residual], ["a", "x", "u", "p"], ["residual"])
        newton = ca.Function("load_loop_newton", [a, x, u_in, p], [residual, ca.jacobian(residual, a)])
        steps = max(opts.load_iterations, OPEN_LOAD_ITERATIONS) if graph.vehicle.ground.law == "bekker_janosi" \
            else opts.load_iterations  # soft ground: the compaction makes the loop non-affine
        accel = newton_loop(lambda accel: newton(accel, x, u_in, p), steps)
        return accel, graph.loads.forces(accel, contacts), contacts, None, load_loop

    def steady_forms(self) -> SteadyForms:
        graph = self.graph
        x, u_in, p = graph.x, graph.u_in, graph.p
        forces = graph.loads.forces(graph.steady_accel, graph.steady_contacts)
        return ca.Function("f_steady", [x, u_in, p], [graph.steady_equations(forces)], ["x", "u", "p"], ["xdot"])

    def trim_form(self, model_f: ca.Function, steady: SteadyForms, outputs: ca.Function, linear_loads: ca.Function,
                  steady_model: SteadyModel | None) -> tuple[TrimForm, ca.Function]:
        graph = self.graph
        x, u_in, p = graph.x, graph.u_in, graph.p
        d = ca.SX.sym("d", 0)
        given = ["x", "u", "d", "p"]
        nothing = ca.SX(0, 1)
        if not isinstance(steady, ca.Function):
            raise TypeError("a locked drive's steady form is one Function (steady_forms)")
        form = TrimForm(
            steady=ca.Function("f_steady_split", [x, u_in, d, p], [steady(x, u_in, p)], given, ["xdot"]),
            gap=ca.Function("split_gap_steady", [x, u_in, d, p], [nothing], given, ["gap"]),
            outputs=ca.Function("outputs_split", [x, u_in, d, p], [outputs(x, u_in, p)], given, ["y"]),
            linear_loads=ca.Function("linear_loads_split", [x, u_in, d, p], [linear_loads(x, u_in, p)], given,
                                     ["load"]),
            start=ca.Function("split_start", [x, u_in, p], [nothing], ["x", "u", "p"], ["d0"]),
            unknowns=())
        return form, steady

    def form_at(self) -> ca.Function | None:
        graph = self.graph
        forces = graph.loads.forces(graph.a, graph.contacts)
        xdot, _, values, _ = graph.assemble(graph.a, forces, graph.contacts, None)
        return ca.Function("model_at", [graph.a, graph.x, graph.u_in, graph.p], [xdot, ca.vertcat(*values)],
                           ["a", "x", "u", "p"], ["xdot", "y"])

    def share_form(self) -> ShareForm | None:
        graph = self.graph
        if graph.vehicle.contact != "track" or not graph.loads.law.geometry:
            return None
        x, u_in, p = graph.x, graph.u_in, graph.p
        shares = Shares()
        forces = graph.loads.forces(graph.steady_accel, graph.steady_contacts, shares)
        if not shares.symbols or shares.function is None:
            return None
        xdot = graph.steady_equations(forces)
        _, _, values, _ = graph.assemble(graph.steady_accel, forces, graph.steady_contacts, None,
                                         steady=graph.has_states)
        given = ca.horzcat(*shares.symbols)
        columns = ca.horzcat(*[ca.vertcat(*column) for column in shares.inputs])
        k = ca.SX.sym("k", columns.size1())
        share = ca.Function("track_share", [k], [ca.vertcat(*shares.function(*ca.vertsplit(k)))], ["k"], ["f"],
                            dict(SX_OPTIONS, never_inline=True))
        return ShareForm(
            inputs=ca.Function("share_inputs", [x, u_in, p], [columns], ["x", "u", "p"], ["k"], SX_OPTIONS),
            steady=ca.Function("f_steady_shares", [x, u_in, p, given], [xdot], ["x", "u", "p", "S"], ["xdot"],
                               SX_OPTIONS),
            outputs=ca.Function("outputs_shares", [x, u_in, p, given], [ca.vertcat(*values)], ["x", "u", "p", "S"],
                                ["y"], SX_OPTIONS),
            linear_loads=ca.Function("linear_loads_steady", [x, u_in, p], [ca.vertcat(*[fc.linear_load for fc in forces])],
                                     ["x", "u", "p"], ["load"], SX_OPTIONS),
            share=share, quadrature=shares.function)
