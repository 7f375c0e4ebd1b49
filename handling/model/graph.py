"""The symbolic vehicle model: one CasADi graph of the planar equations of motion.

:class:`VehicleModel` builds, once per vehicle structure (axle count, steering kind, steered
axles, options), the CasADi Functions that everything else calls:

``f(x, u, p) -> xdot``
    the state derivative (the right-hand side that the trim solves and the simulator
    integrates), and
``outputs(x, u, p) -> y``
    every named output (per-contact loads, forces, slips; accelerations; radius; torques, ...).

The vehicle parameters enter as a symbolic vector ``p`` (names in :attr:`parameter_names`), so
one model serves every variant of the same structure and parameter sensitivities come from
CasADi's exact derivatives. States, inputs and outputs are named (:attr:`state_names`,
:attr:`input_names`, :attr:`output_names`).
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Callable, Hashable, TypeVar

import casadi as ca
import numpy as np
from numpy.typing import ArrayLike

from ..errors import SpecificationError
from ..typing import FloatArray, Value
from ..vehicle import Vehicle, load_vehicle
from ..vehicle.files import VehicleLike
from ..vehicle.parameters import DRIVELINES as VEHICLE_DRIVELINES
from . import physics
from . import hull
from .contacts import OUTPUTS as CONTACT_OUTPUTS
from .contacts import ContactForces, ContactKinematics, ContactLoads, contact_kinematics, output_values, wheel_loads
from .declarations import names, units
from .hull import STATE_NAMES
from .differential import OpenDifferentialDrive
from .drivelines import Driveline, LockedDrive, ShareForm, SteadyForms
from .layout import STEADY_STATE, TrimForm, TrimLayout
from .memo import FunctionMemo
from .parts import PartContext, declared_margins, declared_states
from .powertrain import vehicle_parts
from .options import ModelOptions
from .parameters import parameter_vector

#: How many Functions built on one graph (trim solvers, Jacobians, integrators, ...) a model keeps.
FUNCTION_CACHE_SIZE = 256
#: what a memoised builder makes: a Function, or a marker (registry's "not compiled")
_Built = TypeVar("_Built")

#: the drivelines by the name a vehicle file gives (:mod:`handling.model.drivelines`); a skid
#: steerer's sides are inputs, so it has the locked drive
DRIVELINES = {"locked": LockedDrive, "open": OpenDifferentialDrive}
if set(DRIVELINES) != set(VEHICLE_DRIVELINES):  # pragma: no cover - a driveline added to one table only
    raise ImportError(f"the model's drivelines {sorted(DRIVELINES)} differ from those a vehicle file may name "
                      f"{sorted(VEHICLE_DRIVELINES)} (handling.vehicle.parameters.DRIVELINES)")


class VehicleModel:
    """The CasADi graph of one vehicle structure.

    Parameters
    ----------
    vehicle : Vehicle, str or path-like
        The vehicle (or a shipped name / TOML path). Its parameters are the defaults of ``p``.
    options : ModelOptions, optional

    Attributes
    ----------
    f : casadi.Function
        ``f(x, u, p) -> xdot``.
    outputs : casadi.Function
        ``outputs(x, u, p) -> y``, y ordered as :attr:`output_names`.
    load_loop : casadi.Function
        ``load_loop(a, x, u, p) -> residual``: m a − ΣF for the accelerations a = (a_x, a_y),
        with the loads and forces evaluated at a. Zero at the accelerations that ``f`` uses.
    state_names, input_names, output_names, parameter_names, contact_names : list of str
    output_units : dict
        SI unit of every output (``"N"``, ``"m/s"``, ``"rad"``, ``"-"``, ...).
    p : numpy.ndarray
        The vehicle's own parameter values.

    Notes
    -----
    Equations of motion (thesis 3.1–3.5, 3.13–3.24, 3.40–3.44; docs/design.md §4):

    .. math::
        m(\\dot u - v r) = \\textstyle\\sum F_x + F_{aero} - m g\\sin\\theta,\\quad
        m(\\dot v + u r) = \\sum F_y,\\quad
        I_z \\dot r = \\sum (x_c F_{y,c} - y_c F_{x,c}),

    with the contact forces (shear force of the force law plus rolling resistance, rotated to
    the body frame for steered wheels) summed over all 2n contacts, and
    :math:`\\dot X = u\\cos\\psi - v\\sin\\psi`, :math:`\\dot Y = u\\sin\\psi + v\\cos\\psi`,
    :math:`\\dot\\psi = r`.

    *The load/acceleration loop.* The normal loads depend on a_x = u̇ − v r and a_y = v̇ + u r
    (pitch and roll transfer), and the accelerations on the forces, which depend on the loads.
    The thesis breaks the loop with the previous time step's value; here it is solved exactly
    inside the graph: for fixed kinematics the residual ρ(a) = m a − ΣF(F_z(a)) is affine in a
    (the loads are affine in a and every force is linear in its load), so one Newton step from
    a = 0 with the exact 2×2 Jacobian ∂ρ/∂a (built by CasADi) solves it to rounding. A wheel
    that lifts off (its load clamped at zero, flagged by the ``lift_off`` output) makes ρ
    piecewise affine; further steps (``options.load_iterations``) settle that case, which the
    trims and transients refuse as outside the model.

    *Drivelines* (Ackermann steering, ``vehicle.driveline``). ``"locked"``: every wheel's
    peripheral speed is the wheel-speed input V_w (the thesis's ASWV). ``"open"``: an open
    differential on each axle, V_L,i = V_w − d_i and V_R,i = V_w + d_i with d solved in the
    graph for equal drive torque, F_x,L,i = F_x,R,i (massless wheels: torque = r_w F_x), at the
    loads of the current accelerations — so inside the load/acceleration loop. Per axle the
    condition is one monotone equation in d_i, bracketed by ``|d_i − d0,i| < |c_i|`` (d0 the
    kinematic split, c the common sliding speed); ``options.differential_iterations`` (default
    8) unrolled safeguarded Newton steps solve it (exact CasADi Jacobian, bisection when a
    Newton step leaves the bracket, ``casadi.if_else`` only), and the load loop then takes at
    least :data:`OPEN_LOAD_ITERATIONS` (4) Newton steps with the exact Jacobian of the
    converged inner solution. The equal-torque residual at the returned state is below 1e-13
    of the wheel load (tested). The outputs ``differential_<i>`` give d_i, m/s;
    ``Vp_<contact>`` the wheel speeds. Details: :class:`~handling.model.differential.OpenDifferentials`.
    For the trim the model also has the graph with d *given*, so that d can be unknowns of the
    trim's Newton system (:func:`handling.trim.residual.split_residual`) instead of iterations
    unrolled in its graph: :attr:`trim_form`.

    *The steady form* (trims). With u̇ = v̇ = ṙ = 0 the accelerations are a = (−v r, u r), so the
    loads follow from the state: ``f_steady`` ``(x, u, p)`` gives (ΣF_x − m a_x)/m,
    (ΣF_y − m a_y)/m and M_z/I_z with the forces at those loads, zero exactly where ẋ of ``f``
    is (the load loop is affine with a non-singular Jacobian, so at a root its solution is that
    a), at one evaluation of the contact model instead of two; with open differentials it is
    ``f`` itself (their d solved inside).

    *The trim's form*, :attr:`trim_form` (:class:`~handling.model.layout.TrimForm`): the steady
    form, the driveline's own equations, the outputs and the linear loads ``(x, u, d, p)`` and
    the first guess of d ``(x, u, p)``, with d the driveline's unknowns — the open differentials'
    speed differences, or none (d empty) for every other drive: one form for every driveline, no
    attribute that exists for one and is None for another. :attr:`trim_layout` says where each
    trim unknown is.
    """

    def __init__(self, vehicle: VehicleLike, options: ModelOptions | None = None) -> None:
        vehicle = load_vehicle(vehicle)
        self.vehicle = vehicle
        self.options = options or ModelOptions()
        if not isinstance(self.options, ModelOptions):
            raise SpecificationError(f"options must be a ModelOptions, got {type(self.options).__name__}")
        self.structure = vehicle.structure
        self.steering = vehicle.steering_kind
        n = vehicle.axle_count
        self.axle_count = n
        self.contact_names = [f"{i + 1}{side}" for i in range(n) for side in ("L", "R")]
        #: the model's parts (:mod:`handling.model.parts`): those the vehicle file switches on (its
        #: powertrain and steering lock, :func:`~handling.model.powertrain.vehicle_parts`), then
        #: ``options.parts``, each with its declared states
        self.parts = declared_states((*vehicle_parts(vehicle), *self.options.parts), self.contact_names)
        for part, _ in self.parts:
            part.check(vehicle)
        self.parameter_names, self.p = self._parameter_vector(vehicle)
        part_states = [variable for _, states in self.parts for variable in states]
        #: the model state: the hull's six, then every part's (:mod:`handling.model.parts`)
        self.state_names = [*STATE_NAMES, *names(part_states)]
        self.state_units = {**units(hull.STATES), **units(part_states)}
        #: the states a linearisation keeps: (u, v, r) and every part's (X, Y, ψ are pure integrators)
        self.linear_state_names = [*STEADY_STATE, *names(part_states)]
        self.input_names = list(vehicle.input_names)
        self._functions = FunctionMemo(FUNCTION_CACHE_SIZE)
        self._build()
        #: where each trim unknown is (the state, the inputs, the open differentials' d): its one owner
        self.trim_layout = TrimLayout(self.input_names, names(self.trim_form.unknowns), self.state_names)

    def _parameter_vector(self, vehicle: Vehicle) -> tuple[list[str], FloatArray]:
        """The names and values of ``p``: the vehicle's, then every part's own (those the vehicle
        file switches on with this vehicle's values)."""
        vehicle_names, values = parameter_vector(vehicle)
        own = [entry for part in (*vehicle_parts(vehicle), *self.options.parts) for entry in part.parameters()]
        return ([*vehicle_names, *(variable.name for variable, _ in own)],
                np.concatenate([values, np.array([value for _, value in own], dtype=float)]))

    # ------------------------------------------------------------------ public helpers
    def parameters(self, vehicle: VehicleLike | None = None) -> FloatArray:
        """The numeric ``p`` of ``vehicle`` (default: the model's own), checked to share the
        model's structure."""
        if vehicle is None:
            return self.p.copy()
        vehicle = load_vehicle(vehicle)
        if vehicle.structure != self.structure:
            raise SpecificationError(
                f"vehicle {vehicle.name!r} has another structure (axles, steering, steered axles, force law, "
                f"driveline) "
                f"than the model of {self.vehicle.name!r}; build a VehicleModel for it")
        return self._parameter_vector(vehicle)[1]

    def output_index(self, name: str) -> int:
        """Position of a named output in ``y``."""
        try:
            return self._output_index[name]
        except KeyError:
            raise SpecificationError(f"unknown output {name!r}; see VehicleModel.output_names") from None

    def output_dict(self, y: ArrayLike | ca.DM) -> dict[str, float]:
        """Map a numeric output vector to ``{name: value}``."""
        y = np.asarray(y, dtype=float).ravel()
        return dict(zip(self.output_names, y.tolist()))

    def has(self, key: Hashable) -> bool:
        """Whether a Function is memoised under ``key`` (see :meth:`function`)."""
        return key in self._functions

    def bound_to(self, vehicle: VehicleLike) -> "VehicleModel":
        """The same graph (and the same memoised Functions) for another vehicle of this structure:
        a model whose ``vehicle`` and ``p`` are that vehicle's."""
        vehicle = load_vehicle(vehicle)
        p = self.parameters(vehicle)  # checks the structure
        bound = copy.copy(self)
        bound.vehicle, bound.p = vehicle, p
        return bound

    @property
    def share_form(self) -> ShareForm | None:
        """The steady form with the tracks' shares kept apart, for the trim
        (:class:`~handling.model.drivelines.ShareForm`; built on first use); None without a law
        along the tracks, or with a drive whose own unknowns the trim solves."""
        return self.function(("share_form",), self._share_form)

    @property
    def form_at(self) -> ca.Function | None:
        """``(a, x, u, p) -> (xdot, y)``: ẋ and every output at given accelerations a, the load loop
        not solved (``f`` and ``outputs`` are it at ``accelerations``; built on first use); None
        where the loop also solves the open differentials' speed differences
        (:meth:`Driveline.form_at <handling.model.drivelines.Driveline.form_at>`)."""
        return self.function(("form_at",), self._form_at)

    def memo_keys(self) -> list[Hashable]:
        """The keys of the Functions memoised on this graph (see :meth:`function`)."""
        return self._functions.keys()

    def function(self, key: Hashable, build: Callable[[], _Built]) -> _Built:
        """A Function built on this graph, memoised under ``key`` (built with ``build()`` once).

        Every layer that derives a Function from the model (trim residuals and solvers, the
        Jacobians, stiffnesses, integrators) keeps it here, so it lives as long as the graph and
        no longer; at most :data:`FUNCTION_CACHE_SIZE` are kept, the least recently used dropped
        first (and rebuilt when asked for again). Safe from several threads: each Function is
        built once, and the solvers CasADi cannot share between threads (``newton``,
        integrators, IPOPT) are this thread's own copy (:mod:`handling.model.memo`).
        """
        return self._functions.get(key, build)

    # ------------------------------------------------------------------ graph building
    def _build(self) -> None:
        """Build every Function of the model (see the class docstring): the contacts' kinematics
        and loads (:mod:`handling.model.contacts`), the steady form, the driveline's form of the
        load/acceleration loop, and the assembly of ẋ and the outputs (:class:`_Assembly`).

        With parts that have states (:mod:`handling.model.parts`) the model form is built twice:
        on the contacts as the parts make them from their states (``f``, ``outputs``, …) and on
        the contacts at the parts' steady values (the steady forms, ``steady_state``)."""
        graph = _Assembly(self)
        x, u_in, p = graph.x, graph.u_in, graph.p
        steady = graph.steady_functions()
        accel, forces, contacts, d, self.load_loop = graph.drive.loop(graph.contacts, graph.wheel_speed)
        xdot, names, values, output_units = graph.assemble(accel, forces, contacts, d)
        self.f = ca.Function("f", [x, u_in, p], [xdot], ["x", "u", "p"], ["xdot"])
        self.output_names = names
        self.output_units = output_units
        self._output_index = {name: k for k, name in enumerate(names)}
        #: Rows of ``y`` holding the longitudinal slip of each contact (in ``contact_names`` order).
        self.slip_rows = np.array([self._output_index[f"sx_{c}"] for c in self.contact_names], dtype=int)
        #: Rows of ``y`` holding the sinkage of each contact (soft ground; empty otherwise).
        self.sinkage_rows = np.array([self._output_index[f"sinkage_{c}"] for c in self.contact_names
                                      if f"sinkage_{c}" in self._output_index], dtype=int)
        #: the parts' validity margins (:class:`~handling.model.declarations.Margin` s naming the
        #: outputs that hold them) and ``{code: Reason}`` of their reason codes (:mod:`handling.model.parts`)
        self.part_margins, self.part_reasons = declared_margins([part for part, _ in self.parts], self.contact_names,
                                                                self._output_index)
        #: rows of ``y`` holding those margins (in ``part_margins`` order)
        self.part_margin_rows = np.array([self._output_index[m.named_output] for m in self.part_margins], dtype=int)
        #: the codes of the model's own margins that a part replaces (:meth:`ModelPart.replaced_margins
        #: <handling.model.parts.ModelPart.replaced_margins>`: ``lift_off`` with a roll model)
        self.replaced_margins = frozenset(code for part, _ in self.parts for code in part.replaced_margins())
        self.outputs = ca.Function("outputs", [x, u_in, p], [ca.vertcat(*values)], ["x", "u", "p"], ["y"])
        self.accelerations = ca.Function("accelerations", [x, u_in, p], [accel], ["x", "u", "p"], ["a"])
        #: the normal loads before the clamp at zero (negative past lift-off): a smooth lift-off margin
        self.linear_loads = ca.Function("linear_loads", [x, u_in, p],
                                        [ca.vertcat(*[fc.linear_load for fc in forces])], ["x", "u", "p"], ["load"])
        steady_model = None
        if graph.has_states:  # the model form once more, at the parts' steady values
            accel, forces, contacts, d, _ = graph.drive.loop(graph.steady_contacts, graph.steady_wheel_speed)
            steady_model = (accel, forces, contacts, d)
            _, _, values, _ = graph.assemble(accel, forces, contacts, d, steady=True)
            steady_outputs = ca.Function("steady_outputs", [x, u_in, p], [ca.vertcat(*values)], ["x", "u", "p"],
                                         ["y"])
            steady_loads = ca.Function("steady_linear_loads", [x, u_in, p],
                                       [ca.vertcat(*[fc.linear_load for fc in forces])], ["x", "u", "p"], ["load"])
            state = ca.vertcat(x[:len(STATE_NAMES)], graph.steady_values(d))
        else:
            steady_outputs, steady_loads, state = self.outputs, self.linear_loads, x
        #: ``(x, u, p) -> x``: the model state of the steady state whose hull states x holds, every
        #: part's states at their steady values (x itself without parts: :mod:`handling.model.parts`)
        self.steady_state = ca.Function("steady_state", [x, u_in, p], [state], ["x", "u", "p"], ["state"])
        trim_form, self.f_steady = graph.drive.trim_form(self.f, steady, steady_outputs, steady_loads, steady_model)
        self.trim_form: TrimForm = trim_form
        self._share_form = graph.drive.share_form  # built on first use (share_form), on this graph
        self._form_at = graph.drive.form_at  # likewise (form_at)
        # the contacts under the static loads (no load transfer): straight-line traction tests
        static = graph.loads.forces(ca.DM.zeros(2), contacts)
        self.traction_forces = ca.Function(
            "traction_forces", [x, u_in, p],
            [ca.vertcat(*[getattr(fc, key) if getattr(fc, key) is not None else 0.0 for fc in static])
             for key in ("f_x", "load", "resistance", "sinkage")],
            ["x", "u", "p"], ["shear", "load", "resistance", "sinkage"])


class _Assembly:
    """The symbols of one model graph and the steps that build its Functions (used once, by
    :meth:`VehicleModel._build`)."""

    kinematics: list[ContactKinematics]
    model_kinematics: list[ContactKinematics]
    steady_contacts: list[ContactKinematics]
    steady_wheel_speed: Value | None
    wheel_speed: Value | None
    loads: ContactLoads
    steady_accel: ca.SX

    def __init__(self, model: "VehicleModel") -> None:
        vehicle, opts, n = model.vehicle, model.options, model.axle_count
        self.vehicle, self.options, self.n, self.steering = vehicle, opts, n, model.steering
        self.contact_names = model.contact_names
        self.parts = model.parts
        hull_state = ca.SX.sym("x", len(STATE_NAMES))
        self.part_states = [ca.SX.sym(f"x_{type(part).__name__}", len(states)) for part, states in self.parts]
        self.has_parts = bool(self.parts)
        #: some part has states (the steady forms are then built on the parts' steady values)
        self.has_states = any(states for _, states in self.parts)
        self.part_output_units: dict[str, str] = {}
        self.x = ca.vertcat(hull_state, *self.part_states) if self.has_states else hull_state
        self.u_in = ca.SX.sym("u", 2)
        self.p = ca.SX.sym("p", len(model.parameter_names))
        self.a = ca.SX.sym("a", 2)
        self.par: dict[str, Value] = {name: self.p[i] for i, name in enumerate(model.parameter_names)}
        par = self.par
        # the ground a plane: its grade and cross slope under the body at the heading ψ (the file's at ψ = 0)
        par["grade"], par["cross_slope"] = physics.body_slopes(par["grade"], par["cross_slope"], self.x[5])
        eps = opts.speed_scale
        u, v, r = self.x[0], self.x[1], self.x[2]
        self.positions = [par[f"position_{i + 1}"] for i in range(n)]
        self.speed = ca.sqrt(u * u + v * v)
        self.speed_smooth = physics.smooth_abs(self.speed, eps)
        self.speed_scale = eps
        #: the driveline: its own unknowns, equations and load loop (:mod:`handling.model.drivelines`)
        self.drive: Driveline = DRIVELINES[vehicle.driveline or "locked"](self)
        self.drag = physics.aerodynamic_drag(u, self.speed_smooth, par["air_density"], par["frontal_area"],
                                             par["drag_coefficient"])
        springs = [par[f"suspension_stiffness_{i + 1}"] for i in range(n)]
        self.context = PartContext(par, (u, v, r), self.u_in, eps, opts.slip, tuple(self.contact_names),
                                   lambda a_x: wheel_loads(par, self.positions, springs, a_x, self.drag))
        #: the contacts' kinematics at the commanded inputs, before any part changed them (the
        #: steady forms: a part that changes the inputs gives them back in its steady state)
        self.kinematics, self.steady_wheel_speed = self._kinematics(self.u_in)
        #: the inputs as the parts make them from their states, and the kinematics there (the model form)
        self.model_inputs = self._through_parts_inputs(self.part_states)
        self.model_kinematics, self.wheel_speed = (self._kinematics(self.model_inputs)
                                                   if self.model_inputs is not self.u_in
                                                   else (self.kinematics, self.steady_wheel_speed))
        #: the parts' states in a steady state (expressions of the kinematics), one column
        self.steady = ca.vertcat(*[ca.vertcat(*part.steady_states(self.kinematics, self.context))
                                   for part, _ in self.parts]) if self.has_states else ca.SX(0, 1)
        steady_states = self._split_by_part(self.steady) if self.has_states else []
        #: the contacts as the force laws see them: from the parts' states (the model form), and
        #: at the parts' steady values (the steady forms); one list without parts
        self.contacts: list[ContactKinematics] = self._through_parts(self.part_states, self.model_kinematics)
        self.steady_contacts = self._through_parts(steady_states, self.kinematics) if self.has_states else self.contacts
        self.loads = ContactLoads(vehicle, self.contacts, par, (u, v, r), opts, self.drag, self.speed_smooth)

    def _kinematics(self, inputs: ca.SX) -> tuple[list[ContactKinematics], Value | None]:
        """Every contact's kinematics for the vehicle's two ``inputs`` (the steering kind's map),
        and the drive's one wheel-speed input (None where it has none)."""
        par, (u, v, r), opts = self.par, self.context.state, self.options
        angles, peripheral, wheel_speed = self.steering.contact_inputs(
            inputs[0], inputs[1], self.positions, self.vehicle.axles.steered, par["track_width"], par.get("ackermann"),
            self.drive.split)
        return contact_kinematics(self.positions, par["track_width"], angles, peripheral, u, v, r, opts.slip,
                                  opts.speed_scale), wheel_speed

    def _through_parts_inputs(self, states: Sequence[ca.SX]) -> ca.SX:
        """The inputs as every part in turn makes them for its ``states`` (the commanded ones,
        the same symbol, where no part changes them)."""
        inputs = self.u_in
        for (part, _), value in zip(self.parts, states):
            inputs = part.inputs(inputs, value, self.context)
        return inputs

    def _through_parts(self, states: Sequence[ca.SX], kinematics: list[ContactKinematics]) -> list[ContactKinematics]:
        """The contacts as every part in turn makes them for its ``states``, from ``kinematics``."""
        contacts = kinematics
        for (part, _), value in zip(self.parts, states):
            contacts = list(part.contacts(contacts, value, self.context))
        return contacts

    def _split_by_part(self, column: ca.SX) -> list[ca.SX]:
        """A column of every part's states cut into one column per part."""
        pieces, start = [], 0
        for _, states in self.parts:
            pieces.append(column[start:start + len(states)])
            start += len(states)
        return pieces

    def steady_values(self, d: ca.SX | None) -> ca.SX:
        """The parts' steady states, at the driveline's unknowns ``d``."""
        return self.drive.steady_values(self.steady, d)

    def steady_equations(self, forces: list[ContactForces]) -> ca.SX:
        """(ΣF − m a)/m and M_z/I_z at the steady accelerations a = (−v r, u r)."""
        mass, inertia = self.par["mass"], self.par["yaw_inertia"]
        imbalance = self.loads.loop_residual(forces, self.steady_accel)
        return ca.vertcat(-imbalance[0] / mass, -imbalance[1] / mass, self.loads.yaw_moment(forces) / inertia)

    def steady_functions(self) -> SteadyForms:
        """The steady form: with u̇ = v̇ = ṙ = 0 the accelerations are a = (−v r, u r), so the loads
        follow from the state without the load loop; the imbalance vanishes exactly where ẋ of f
        does. The driveline builds it (:meth:`Driveline.steady_forms
        <handling.model.drivelines.Driveline.steady_forms>`), with the parts' states at their
        steady values."""
        x = self.x
        self.steady_accel = ca.vertcat(-x[1] * x[2], x[0] * x[2])
        return self.drive.steady_forms()

    def assemble(self, accel: ca.SX | ca.DM, forces: list[ContactForces], contacts: list[ContactKinematics],
                 d: ca.SX | None, steady: bool = False) -> tuple[ca.SX, list[str], list[Value], dict[str, str]]:
        """ẋ, the names, values and units of the outputs for the accelerations, contact forces and
        contact kinematics given (and, with open differentials, the speed differences d); with
        ``steady`` the parts' states are at their steady values (the steady forms).

        Notes
        -----
        ẋ = (a_x + v r, a_y − u r, M_z/I_z, u cos ψ − v sin ψ, u sin ψ + v cos ψ, r) (thesis
        3.1–3.5), then every part's state derivatives; the outputs of docs/design.md §4 as the
        contacts, the hull, the driveline and the parts declare them.
        """
        x, par = self.x, self.par
        u, v, r, psi = x[0], x[1], x[2], x[5]
        a_x, a_y = accel[0], accel[1]
        yaw_acceleration = self.loads.yaw_moment(forces) / par["yaw_inertia"]
        rows: list[Value] = [a_x + v * r, a_y - u * r, yaw_acceleration,
                             u * ca.cos(psi) - v * ca.sin(psi), u * ca.sin(psi) + v * ca.cos(psi), r]
        names: list[str] = []
        values: list[Value] = []
        output_units: dict[str, str] = {}
        for con, fc, cname in zip(contacts, forces, self.contact_names):
            for output, value in zip(CONTACT_OUTPUTS, output_values(con, fc)):
                if value is not None:
                    names.append(f"{output.name}_{cname}")
                    values.append(value)
                    output_units[names[-1]] = output.unit
        scalars = self._scalar_outputs(accel, forces, contacts, yaw_acceleration)
        assert [name for name, _ in scalars] == [v.name for v in hull.OUTPUTS], "the hull's outputs as declared"
        output_units.update(units(hull.OUTPUTS), steering_input=self.steering.unit)
        declared = self.drive.declared(d)
        if self.has_parts:
            kinematics = self.drive.at(self.kinematics if steady else self.model_kinematics, d)
            held = self._split_by_part(self.steady_values(d)) if steady else self.part_states
            known = dict(zip(names, values)) | dict(scalars)
            for (part, states), symbols, value in zip(self.parts, self.part_states, held):
                derivatives = list(part.dynamics(kinematics, known, symbols, self.context))
                if len(derivatives) != len(states):
                    raise SpecificationError(f"{type(part).__name__} declares {len(states)} states but gives "
                                             f"{len(derivatives)} derivatives; give one per state")
                rows += derivatives
                declared += list(zip(states, ca.vertsplit(value)))
        scalars += [(variable.name, value) for variable, value in declared]
        if self.has_parts:
            known = dict(zip(names, values)) | dict(scalars)
            if steady:  # the parts' outputs of a steady state see its accelerations, as its steady states do
                known.update(longitudinal_acceleration=self.steady_accel[0], lateral_acceleration=self.steady_accel[1])
            scalars += self._part_outputs(known, held)
        output_units.update(units(variable for variable, _ in declared))
        output_units.update(self.part_output_units)
        return ca.vertcat(*rows), names + [name for name, _ in scalars], values + [value for _, value in scalars], \
            output_units

    def _part_outputs(self, values: dict[str, Value], held: Sequence[ca.SX]) -> list[tuple[str, Value]]:
        """``[(name, value)]`` of every part's own outputs (:meth:`ModelPart.outputs
        <handling.model.parts.ModelPart.outputs>`), in the order of the parts."""
        out = []
        for (part, _), value in zip(self.parts, held):
            for variable, expression in part.outputs(dict(values), value, self.context):
                if variable.name in values:
                    raise SpecificationError(f"{type(part).__name__} declares the output {variable.name!r}, which "
                                             "the model has already; give it a name of its own")
                values[variable.name] = expression
                self.part_output_units[variable.name] = variable.unit
                out.append((variable.name, expression))
        return out

    def _scalar_outputs(self, accel: ca.SX | ca.DM, forces: list[ContactForces], contacts: list[ContactKinematics],
                        yaw_acceleration: Value) -> list[tuple[str, Value]]:
        """The vehicle's own outputs (speeds, accelerations, the handling inputs, the sides'
        torques and powers, the turning moment and μ_t, the resistances, the lift-off flag)."""
        x, par, positions, u_in = self.x, self.par, self.positions, self.u_in
        u, v, r = x[0], x[1], x[2]
        radius_arm = par["rolling_radius"]
        left = [k for k, con in enumerate(contacts) if con.side > 0]
        right = [k for k, con in enumerate(contacts) if con.side < 0]
        # the L of μ_t: the track's ground contact where the law loads it along the track (thesis
        # (2.8), Wong), else the axle span over which the contacts stand (docs/design.md §4)
        span = par["contact_length"] if "contact_length" in par else positions[0] - positions[-1]
        turning_moment = -sum(con.x * fc.f_yb + fc.m_z for con, fc in zip(contacts, forces))
        return [
            ("speed", self.speed),
            ("sideslip", ca.atan2(v, u)),
            ("radius", self.speed / r),
            ("curvature", r / ca.fmax(self.speed, self.speed_scale)),  # exact r/V above the speed scale
            ("longitudinal_acceleration", accel[0]),
            ("lateral_acceleration", accel[1]),
            ("yaw_acceleration", yaw_acceleration),
            ("steering_input", self.steering.steering_input(u_in[0], u_in[1])),
            ("mean_speed_input", self.steering.mean_speed_input(u_in[0], u_in[1])),
            ("torque_left", radius_arm * sum(forces[k].f_x for k in left)),
            ("torque_right", radius_arm * sum(forces[k].f_x for k in right)),
            ("power_left", sum(forces[k].f_x * contacts[k].peripheral for k in left)),
            ("power_right", sum(forces[k].f_x * contacts[k].peripheral for k in right)),
            ("turning_moment", turning_moment),
            ("lateral_friction_coefficient", 4.0 * turning_moment / (par["mass"] * par["gravity"] * span)),
            ("rolling_resistance", -sum(fc.f_roll for fc in forces)),
            ("aerodynamic_drag", -self.drag),
            ("lift_off", ca.sum1(ca.vertcat(*[fc.linear_load < 0 for fc in forces])) > 0),
        ]


