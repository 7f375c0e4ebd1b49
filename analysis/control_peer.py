"""The benchmark's second peer: the trim of :mod:`analysis.numpy_model` solved the way a
python-control user would, with ``control.find_operating_point`` on a ``NonlinearIOSystem``.

The system's states are (u, v, r), its inputs the NumPy model's two (track speeds, or steer
angle and wheel speed), its update function the model's (u̇, v̇, ṙ) (position and heading
dropped: nothing in them depends on where the vehicle is) and its outputs the speed
V = sqrt(u² + v²) and the yaw rate r. A constant-radius steady state is the operating point with
all three derivatives zero and the outputs fixed at (V, V/R): five equations in the five states
and inputs, python-control's plain ``find_operating_point(sys, x0, u0, y0)`` form (every
derivative and output constrained, nothing else fixed). It calls ``scipy.optimize.root``
(MINPACK's hybrd, as fsolve does), here with the fsolve peer's ``xtol = 1e-12``; python-control
0.10.1 has the same search as ``find_eqpt``, without a way to pass root's options (its default
``xtol``, 1.5e-8, then holds).

python-control is an optional dependency (the ``test`` extra): :data:`control` is None without it.
"""

from __future__ import annotations

import math

import numpy as np

from .numpy_model import NumpyVehicle

try:
    import control
except ImportError:  # the benchmark's column then says "not installed"
    control = None

#: scipy.optimize.root's options, the fsolve peer's step tolerance (NumpyVehicle.trim)
ROOT_OPTIONS = {"xtol": 1e-12}
#: The relative tolerance to which the trims agree with the package's with ``ROOT_OPTIONS``: the
#: benchmark's single trim (measured 2e-15) and its 10RWTV grid's steering inputs (7e-13, 100 x 100)
TOLERANCE = 1e-10
#: The same with python-control 0.10.1's ``find_eqpt`` (root's default xtol; measured 7e-9 on the grid)
EQPT_TOLERANCE = 1e-7


def available() -> bool:
    """Whether python-control can be imported.

    Returns
    -------
    bool
        True when ``import control`` succeeded.
    """
    return control is not None


class ControlPeer:
    """The NumPy model as a ``control.NonlinearIOSystem``, trimmed by ``find_operating_point``.

    Parameters
    ----------
    peer : NumpyVehicle
        The NumPy model whose right-hand side the system evaluates.

    Attributes
    ----------
    system : control.NonlinearIOSystem
        States (u, v, r), the two inputs, outputs (V, r).
    tolerance : float
        The relative tolerance to which its trims agree with the package's: :data:`TOLERANCE`, or
        :data:`EQPT_TOLERANCE` on python-control 0.10.1.

    Raises
    ------
    ImportError
        Without python-control.
    """

    def __init__(self, peer: NumpyVehicle):
        if control is None:
            raise ImportError("python-control is not installed (pip install 'control>=0.10.1')")
        self.peer = peer
        inputs = ("steer_angle", "wheel_speed") if peer.ackermann else ("track_speed_left", "track_speed_right")

        def update(t, x, u, params):
            return peer.rhs(np.array([x[0], x[1], x[2], 0.0, 0.0, 0.0]), u)[:3]

        def output(t, x, u, params):
            return np.array([math.hypot(x[0], x[1]), x[2]])

        self.system = control.nlsys(update, output, states=("u", "v", "r"), inputs=inputs, outputs=("V", "r"),
                                    name=peer.vehicle.name)
        self.tolerance = TOLERANCE if hasattr(control, "find_operating_point") else EQPT_TOLERANCE

    def operating_point(self, radius: float, speed: float, state, inputs):
        """The steady state at ``radius`` and ``speed`` from a guess of the states and inputs.

        Parameters
        ----------
        radius : float
            Path radius, m (``inf`` for straight driving).
        speed : float
            Speed V of the reference point, m/s.
        state : array_like
            Guess of (u, v, r).
        inputs : array_like
            Guess of the two inputs.

        Returns
        -------
        states : numpy.ndarray
            (u, v, r) where ``scipy.optimize.root`` stopped.
        inputs : numpy.ndarray
            The two inputs there.
        result : scipy.optimize.OptimizeResult
            ``root``'s, whether or not it converged.
        """
        outputs = [speed, speed / radius]
        if not hasattr(control, "find_operating_point"):  # python-control 0.10.1: root's own tolerance
            return control.find_eqpt(self.system, state, inputs, outputs, return_result=True)
        point = control.find_operating_point(self.system, state, inputs, outputs,
                                             root_kwargs={"options": dict(ROOT_OPTIONS)}, return_result=True)
        return point.states, point.inputs, point.result

    def trim(self, radius: float, speed: float, guess):
        """Constant-radius trim, called as :meth:`NumpyVehicle.trim` (the same warm start).

        Parameters
        ----------
        radius : float
            Path radius, m.
        speed : float
            Speed, m/s.
        guess : array_like
            Guess of (v, input 1, input 2), as fsolve's; the states' guess is
            (sqrt(V² - v²), v, V/R).

        Returns
        -------
        solution : numpy.ndarray
            (v, input 1, input 2) at the operating point.
        converged : bool
            ``root`` reported success, or stopped with every residual below 1e-11 (the fsolve
            peer's rule).
        nfev : int
            Right-hand-side evaluations.
        """
        v = float(guess[0])
        state = [math.sqrt(max(speed ** 2 - v ** 2, 1e-12)), v, speed / radius]
        states, inputs, result = self.operating_point(radius, speed, state, guess[1:])
        converged = bool(result.success) or float(np.max(np.abs(result.fun))) < 1e-11
        solution = np.array([states[1], *inputs])
        return solution, converged, int(result.nfev)
