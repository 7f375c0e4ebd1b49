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

import casadi as ca

from .layout import TrimForm
from .options import OPEN_LOAD_ITERATIONS


def newton_loop(loop, steps: int):
    """The accelerations after ``steps`` Newton steps on the load loop from a = 0 (``loop(a)``
    gives the residual and its Jacobian)."""
    accel = ca.DM.zeros(2)
    for _ in range(steps):
        value, jac = loop(accel)
        accel = accel - ca.solve(jac, value)
    return accel


class Driveline:
    """A driveline on the assembly ``graph`` (see the module docstring). Subclasses give
    :meth:`loop`, :meth:`steady_forms` and :meth:`trim_form`; the defaults are those of a drive
    without unknowns of its own."""

    #: the trim unknowns the driveline adds (``Variable`` s), in their order
    unknowns: tuple = ()

    def __init__(self, graph):
        self.graph = graph

    @property
    def split(self):
        """The symbols of the driveline's unknowns the steering kind distributes the wheel speed
        by (:meth:`SteeringKind.contact_inputs <handling.vehicle.steering.SteeringKind.contact_inputs>`),
        or None where the inputs impose the wheel speeds."""
        return None

    def at(self, contacts: list, d) -> list:
        """The contact kinematics at the driveline's unknowns ``d``."""
        return contacts

    def steady_values(self, steady, d):
        """The parts' steady states ``steady`` at the driveline's unknowns ``d``."""
        return steady

    def declared(self, d) -> list:
        """``[(Variable, value)]`` of the driveline's unknowns as outputs."""
        return []

    def loop(self, contacts, wheel_speed=None):
        """The load/acceleration loop on the kinematics ``contacts`` (``wheel_speed``: the drive's
        wheel-speed input they were made for): (a, forces, contacts, d, load_loop), d the
        driveline's unknowns solved in the graph."""
        raise NotImplementedError

    def steady_forms(self):
        """The steady form (u̇ = v̇ = ṙ = 0, a = (−v r, u r)): what :meth:`trim_form` takes."""
        raise NotImplementedError

    def trim_form(self, model_f, steady, outputs, linear_loads, steady_model) -> tuple:
        """(:class:`TrimForm`, ``f_steady (x, u, p)``) from the model's ``f``, the
        :meth:`steady_forms`, the steady outputs and linear loads ``(x, u, p)`` and the model
        form at the parts' steady values ``steady_model`` (a, forces, contacts, d; None without
        parts)."""
        raise NotImplementedError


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

    def loop(self, contacts, wheel_speed=None):
        graph = self.graph
        x, u_in, p, a, opts = graph.x, graph.u_in, graph.p, graph.a, graph.options
        residual = graph.loads.loop_residual(graph.loads.forces(a, contacts), a)
        load_loop = ca.Function("load_loop", [a, x, u_in, p], [residual], ["a", "x", "u", "p"], ["residual"])
        newton = ca.Function("load_loop_newton", [a, x, u_in, p], [residual, ca.jacobian(residual, a)])
        steps = max(opts.load_iterations, OPEN_LOAD_ITERATIONS) if graph.vehicle.ground.law == "bekker_janosi" \
            else opts.load_iterations  # soft ground: the compaction makes the loop non-affine
        accel = newton_loop(lambda accel: newton(accel, x, u_in, p), steps)
        return accel, graph.loads.forces(accel, contacts), contacts, None, load_loop

    def steady_forms(self):
        graph = self.graph
        x, u_in, p = graph.x, graph.u_in, graph.p
        forces = graph.loads.forces(graph.steady_accel, graph.steady_contacts)
        return ca.Function("f_steady", [x, u_in, p], [graph.steady_equations(forces)], ["x", "u", "p"], ["xdot"])

    def trim_form(self, model_f, steady, outputs, linear_loads, steady_model) -> tuple:
        graph = self.graph
        x, u_in, p = graph.x, graph.u_in, graph.p
        d = ca.SX.sym("d", 0)
        given = ["x", "u", "d", "p"]
        nothing = ca.SX(0, 1)
        form = TrimForm(
            steady=ca.Function("f_steady_split", [x, u_in, d, p], [steady(x, u_in, p)], given, ["xdot"]),
            gap=ca.Function("split_gap_steady", [x, u_in, d, p], [nothing], given, ["gap"]),
            outputs=ca.Function("outputs_split", [x, u_in, d, p], [outputs(x, u_in, p)], given, ["y"]),
            linear_loads=ca.Function("linear_loads_split", [x, u_in, d, p], [linear_loads(x, u_in, p)], given,
                                     ["load"]),
            start=ca.Function("split_start", [x, u_in, p], [nothing], ["x", "u", "p"], ["d0"]),
            unknowns=())
        return form, steady
