"""Notices to the user: the package's logger.

Everything the package has to tell that is not a result — a compiled library being built or
rebuilt, a fallback to CasADi's virtual machine, CSV instead of Parquet — goes to the
``"handling"`` logger (:mod:`logging`): fallbacks and repairs as warnings, progress as info. A
program that configures no logging sees the warnings on stderr; the command line shows both,
prefixed ``handling:``, on stderr (:func:`to_stderr`).
"""

from __future__ import annotations

import logging
import sys
import threading
from typing import TextIO

logger = logging.getLogger("handling")

_SAID: set[str] = set()
_LOCK = threading.Lock()


def notice(message: str, *, once: bool = True, level: int = logging.WARNING) -> None:
    """Tell the user something (once per process unless ``once=False``)."""
    if once:
        with _LOCK:
            if message in _SAID:
                return
            _SAID.add(message)
    logger.log(level, message)


def info(message: str) -> None:
    """Progress the user may want to see (the command line shows it; a library caller need not)."""
    logger.info(message)


class _StderrHandler(logging.StreamHandler):
    """Writes to whatever ``sys.stderr`` is at the time (tests and the CLI replace it)."""

    def __init__(self) -> None:
        super().__init__()
        self.setFormatter(logging.Formatter("handling: %(message)s"))

    @property
    def stream(self) -> TextIO:
        return sys.stderr

    @stream.setter
    def stream(self, value: TextIO) -> None:  # logging.StreamHandler sets it in __init__
        pass


def to_stderr(level: int = logging.INFO) -> None:
    """Show the package's notices on stderr (``handling: ...``), once per process."""
    if not any(isinstance(h, _StderrHandler) for h in logger.handlers):
        logger.addHandler(_StderrHandler())
    logger.setLevel(level)
    logger.propagate = False


def forget() -> None:
    """Forget which notices were given (so they are given again; for tests and long processes)."""
    with _LOCK:
        _SAID.clear()
