"""Layer 4, transients: the model graph integrated in time.

:mod:`~handling.simulate.signals` (inputs as functions of time), :mod:`~handling.simulate.options`
(integrator settings), :mod:`~handling.simulate.simulator` (:class:`Simulator`,
:func:`simulate`), :mod:`~handling.simulate.result` (:class:`SimulationResult`),
:mod:`~handling.simulate.maneuvers` (the thesis's named maneuvers) and
:mod:`~handling.simulate.metrics` (ISO 7401 step-response metrics); closed loop:
:mod:`~handling.simulate.courses` (ISO 3888 courses, paths), :mod:`~handling.simulate.driver`
(the preview driver's parameters) and :mod:`~handling.simulate.closed_loop` (:func:`follow`,
:func:`find_max_speed`).
"""

from .closed_loop import course_metrics, find_max_speed, follow
from .courses import Course, iso3888_1, iso3888_2, read_path
from .driver import PreviewDriver, load_driver
from .maneuvers import (MANEUVERS, constant_radius, inner_track_slowdown, point_turn, sine_sweep,
                        speed_and_steering_ramp, step_steer, table_inputs)

from .metrics import step_response_metrics
from .options import MAX_STEPS, METHODS, SimulationOptions
from .result import SimulationResult
from .signals import Chirp, Constant, Ramp, Signal, Sine, Step, Table, as_signal, read_input_table
from .simulator import DEFAULT_RATE, HANDLING_INPUTS, Simulator, as_simulator, simulate, simulator

__all__ = ["Course", "PreviewDriver", "course_metrics", "find_max_speed", "follow", "iso3888_1", "iso3888_2",
           "load_driver", "read_path", "DEFAULT_RATE", "HANDLING_INPUTS", "MANEUVERS", "MAX_STEPS", "METHODS", "Chirp", "Constant", "Ramp", "Signal",
           "SimulationOptions", "SimulationResult", "Simulator", "Sine", "Step", "Table", "as_signal", "as_simulator",
           "constant_radius", "inner_track_slowdown", "point_turn", "read_input_table", "simulate", "simulator",
           "sine_sweep", "speed_and_steering_ramp", "step_response_metrics", "step_steer", "table_inputs"]
