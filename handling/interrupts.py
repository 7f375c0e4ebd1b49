"""Ctrl-C and SIGTERM: stop promptly, whatever CasADi's C++ code makes of the interrupt.

CasADi checks for interrupts inside long computations and reports one as an ordinary
``RuntimeError`` (or, from some call paths, a ``SystemError``), so a solver failure handler that
catches ``RuntimeError`` would swallow the user's Ctrl-C and carry on. Every solver call whose
failure is an answer goes through :func:`solver_call`, the one owner of that rule: a failure is
recorded, an interrupt (however it arrived) is raised as ``KeyboardInterrupt``. :func:`watch` (used by the command line and the sweep runner) installs a
handler for SIGINT and SIGTERM that records the signal and raises ``KeyboardInterrupt``; without it
an interrupt is still recognised from CasADi's message.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType
from typing import NoReturn

_PENDING = threading.Event()
_SIGNAL: list[int] = []


class Terminated(KeyboardInterrupt):
    """SIGTERM, handled like Ctrl-C (the finished work is kept)."""


def _handler(signum: int, frame: FrameType | None) -> NoReturn:
    _PENDING.set()
    _SIGNAL[:] = [signum]
    raise Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def pending() -> bool:
    """An interrupt arrived (under :func:`watch`) and has not been cleared."""
    return _PENDING.is_set()


def check(error: BaseException | None = None) -> None:
    """Raise ``KeyboardInterrupt`` if the user interrupted, else return.

    Parameters
    ----------
    error : exception, optional
        The error a CasADi call raised; an interrupt is also recognised from its message.
    """
    if _PENDING.is_set():
        raise (Terminated() if _SIGNAL == [signal.SIGTERM] else KeyboardInterrupt()) from error
    if error is not None:
        text = str(error)
        if "KeyboardInterrupt" in text or "nterrupt" in text.split("\n", 1)[0]:
            raise KeyboardInterrupt() from error


def disguised(error: BaseException) -> KeyboardInterrupt | None:
    """The user's interrupt that arrived as ``error``, or None.

    An interrupt raised while NumPy converts a CasADi matrix (``DM.__array__`` is Python code
    called from C) comes out as a ``SystemError`` ("returned a result with an exception set")
    whose context is the ``KeyboardInterrupt``; CasADi's own calls report one as a
    ``RuntimeError`` (see :func:`check`).
    """
    try:
        check(error)
    except KeyboardInterrupt as stop:
        return stop
    context = error.__cause__ or error.__context__
    return context if isinstance(context, KeyboardInterrupt) else None


class SolverCall:
    """What a call under :func:`solver_call` came to: ``error`` is the solver's failure, or None."""

    __slots__ = ("error",)

    def __init__(self) -> None:
        self.error: RuntimeError | None = None

    @property
    def failed(self) -> bool:
        return self.error is not None


@contextlib.contextmanager
def solver_call() -> Iterator[SolverCall]:
    """A CasADi call whose failure is an answer (the solver did not converge), not an error.

    Within the block a ``RuntimeError`` is recorded in the yielded :class:`SolverCall` and
    suppressed, unless it is the user's interrupt (:func:`disguised`), which is raised as
    ``KeyboardInterrupt``, as is one that arrived as a ``SystemError``; any other ``SystemError``
    (a bug) propagates. After a call that returned, an interrupt that arrived meanwhile is raised
    too (:func:`check`). The caller reads ``call.failed`` before using what the block assigned::

        with interrupts.solver_call() as call:
            z = np.array(solver(z0, q)).ravel()
        if call.failed:
            return None
    """
    call = SolverCall()
    try:
        yield call
    except RuntimeError as error:
        stop = disguised(error)
        if stop is not None:
            raise stop from error
        call.error = error
        return
    except SystemError as error:
        stop = disguised(error)
        if stop is not None:
            raise stop from error
        raise
    check()


@contextlib.contextmanager
def watch() -> Iterator[None]:
    """Within the block, SIGINT and SIGTERM raise ``KeyboardInterrupt`` (SIGTERM as
    :class:`Terminated`) and are remembered, so that :func:`check` re-raises them wherever CasADi
    turned them into another error. Only in the main thread; elsewhere it does nothing."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}
    _PENDING.clear()
    _SIGNAL.clear()
    for sig in previous:
        signal.signal(sig, _handler)
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
        _PENDING.clear()
