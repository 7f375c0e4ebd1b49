"""The ``handling`` command: the parser and :func:`main`, which owns the exit status."""

from __future__ import annotations

import argparse
import contextlib
import errno
import importlib
import logging
import os
import sys
import traceback
from collections.abc import Sequence
from typing import TYPE_CHECKING

from .. import __version__, interrupts, notices, tabular
from ..errors import HandlingError
from .arguments import attach_negative_values, check_output_paths, value_options

if TYPE_CHECKING:
    from typing import NoReturn

#: The sub-commands, in the order ``handling --help`` lists them: each command's name and the module
#: of :mod:`handling.cli` whose ``register(sub)`` adds its parser. A run imports the module of the
#: command it runs only (:func:`build_parser`): a simulation's, a sweep's and the stability
#: analysis's layers are a fifth of what ``handling trim`` would otherwise import.
COMMANDS = {"vehicles": "vehicles", "terrains": "terrains", "trim": "trim", "simulate": "simulate",
            "stability": "stability", "frequency-response": "frequency", "limits": "limits",
            "performance": "performance", "equilibria": "equilibria", "design": "design", "report": "report",
            "sweep": "sweep", "traction": "traction"}

#: Exit statuses (see :mod:`handling.cli`).
OK, NO_ANSWER, BAD_INPUT, INTERRUPTED = 0, 1, 2, 130


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser that raises instead of exiting, so that main() returns the status."""

    def error(self, message: str) -> NoReturn:
        raise _UsageError(f"{self.prog}: error: {message}\n{self.format_usage().strip()}")


class _UsageError(Exception):
    pass


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The parser of the ``handling`` command and its sub-commands; with ``command`` (one of
    :data:`COMMANDS`) of that sub-command alone, which is all a run of it needs (``--help``, no
    command or an unknown one take the whole parser, which lists them all)."""
    parser = _Parser(prog="handling", description="Handling analysis of heavy wheeled and tracked vehicles.")
    parser.add_argument("--version", action="version", version=f"handling {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for name in [command] if command in COMMANDS else COMMANDS:
        importlib.import_module(f"{__package__}.{COMMANDS[name]}").register(sub)
    for each in sub.choices.values():  # the same two options on every command
        known = {option for action in each._actions for option in action.option_strings}
        if "--quiet" not in known:
            each.add_argument("--quiet", action="store_true", help="print nothing on stdout (errors still on stderr)")
        each.add_argument("--verbose", action="store_true",
                             help="also show the package's debug notices on stderr (the handling logger at DEBUG)")
    return parser


def _command(argv: Sequence[str]) -> str | None:
    """The sub-command ``argv`` names: its first word that is no option (the ``handling`` command's
    own options, ``--version`` and ``--help``, take no value), if that is one of :data:`COMMANDS`."""
    word = next((item for item in argv if not item.startswith("-")), None)
    return word if word in COMMANDS else None


def _say(text: str) -> None:
    try:
        print(text, file=sys.stderr)
    except (OSError, ValueError):  # stderr itself is gone: nothing left to tell
        pass


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit status (0 success, 1 a computation failed for some
    point, 2 bad input, 130 interrupted)."""
    _closed_streams()
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = build_parser(_command(argv))
    argv = attach_negative_values(argv, value_options(parser))
    try:
        args = parser.parse_args(argv)
    except _UsageError as error:
        _say(str(error))
        return BAD_INPUT
    except SystemExit as stop:  # --help and --version
        return int(stop.code or 0)
    if not getattr(args, "command", None):
        parser.print_help(sys.stderr)
        return BAD_INPUT
    notices.to_stderr(logging.DEBUG if getattr(args, "verbose", False)
                      else logging.WARNING if getattr(args, "quiet", False) else logging.INFO)
    command = f"handling {args.command}"
    try:
        with interrupts.watch():
            try:
                check_output_paths(args)
                status = _run(args)
            except Exception as error:  # an interrupt a C extension reported as another error
                interrupt = interrupts.disguised(error)
                if interrupt is None:
                    raise
                raise interrupt from error
        sys.stdout.flush()
        return status
    except KeyboardInterrupt as stop:
        kept = getattr(args, "kept_on_interrupt", None)
        what = "SIGTERM" if isinstance(stop, interrupts.Terminated) else "interrupted"
        _say(f"{command}: {what}" + (f"; {kept}" if kept else "; nothing was finished"))
        return INTERRUPTED
    except HandlingError as error:
        _say(f"{command}: error: {error}")
        return BAD_INPUT if isinstance(error, ValueError) else NO_ANSWER
    except BrokenPipeError:  # piped into head: the reader has what it wanted
        _quiet_stdout()
        return OK
    except OSError as error:  # writing to stdout failed (a full disk, /dev/full)
        _quiet_stdout()
        reason = error.strerror or errno.errorcode.get(error.errno or 0, str(error))
        _say(f"{command}: error: cannot write the output ({reason}); nothing more was written")
        return BAD_INPUT
    except MemoryError:
        _say(f"{command}: error: out of memory; ask for fewer points at a time")
        return BAD_INPUT
    except Exception as error:  # a bug: say so plainly, with where, but still no traceback dump
        frame = traceback.extract_tb(error.__traceback__)[-1]
        _say(f"{command}: internal error: {type(error).__name__}: {error} (at {frame.filename}:{frame.lineno}); "
             "please report it")
        return NO_ANSWER


class _ClosedStream:
    """``sys.stdout`` (or ``sys.stderr``) when the process was started with it closed (``>&-``).

    Writing to a closed stdout raises the ``OSError`` the command line reports, instead of Python
    dropping every line in silence; a closed stderr swallows what is written (as Unix tools do:
    there is nobody to tell), where ``None`` would send ``print(..., file=sys.stderr)`` to stdout.
    Flushing at exit is quiet.
    """

    closed = False

    def __init__(self, name: str) -> None:
        self.name = name

    def write(self, text: str) -> int:
        if self.name == "error":
            return len(text)
        raise OSError(errno.EBADF, f"standard {self.name} is closed")

    def flush(self) -> None:
        pass

    def fileno(self) -> int:
        raise OSError(errno.EBADF, f"standard {self.name} is closed")


def _closed_streams() -> None:
    """A process started with stdout or stderr closed: file descriptors 1 and 2 are taken by
    /dev/null (else the next file opened — a CSV, a compiled library — would get the number, and
    whatever C code prints would land in it), and a closed ``sys.stdout`` refuses writes (so that
    the command says its output is lost, exit 2, instead of printing nothing)."""
    import os

    for fd, name in ((1, "output"), (2, "error")):
        try:
            os.fstat(fd)
            continue
        except OSError:
            pass
        try:
            devnull = os.open(os.devnull, os.O_WRONLY)
            if devnull != fd:
                os.dup2(devnull, fd)
                os.close(devnull)
        except OSError:
            continue
        attribute = "stdout" if fd == 1 else "stderr"
        if getattr(sys, attribute) is None:
            setattr(sys, attribute, _ClosedStream(name))


def _run(args: argparse.Namespace) -> int:
    """The command; with ``--csv -`` its table goes to standard output and everything else it
    prints to stderr (one stream, one content); with ``--quiet`` nothing else goes anywhere."""
    dash = getattr(args, "csv", None) == tabular.STANDARD_OUTPUT
    if not dash and not getattr(args, "quiet", False):
        return int(args.func(args))
    token = tabular.standard_output.set(sys.stdout)
    try:
        with contextlib.ExitStack() as stack:
            sink = stack.enter_context(open(os.devnull, "w")) if getattr(args, "quiet", False) else sys.stderr
            stack.enter_context(contextlib.redirect_stdout(sink))
            return int(args.func(args))
    finally:
        tabular.standard_output.reset(token)


def _quiet_stdout() -> None:
    """Stop Python from complaining again at exit about a stdout that cannot be written."""
    try:
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
    except (OSError, ValueError, AttributeError):
        pass


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
