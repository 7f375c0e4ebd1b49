"""Compiling CasADi Functions to C, with an on-disk cache.

:func:`compile_function` generates C for a Function (CasADi code generation), compiles it with
the system C compiler into a shared library and loads it back with ``casadi.external``. The
library is cached under :func:`cache_dir`, keyed by a SHA-256 of the package version, the CasADi
version, the compiler flags and the serialized Function itself — so the key changes whenever the
graph changes (another vehicle structure, other model options, another package version).
Vehicle *values* are not part of the key: they enter every Function as the input ``p``, so one
compiled graph serves every vehicle file of the same structure, and a changed file can never be
answered by stale numbers.

Nothing about the cache can stop a computation: a cached library whose checksum does not match
its record is rebuilt with one notice; a cache folder that cannot be created, read or written
(a file in its place, no permission, a full disk), a missing C compiler, one that fails or one
that does not finish within :data:`COMPILE_TIMEOUT` (``$HANDLING_COMPILE_TIMEOUT``), each give
one notice naming the folder or the compiler, and the Function is returned as it is — on
CasADi's virtual machine, with the same numbers. Libraries and records are written under
temporary names and renamed into place, and a failed write leaves no temporary file behind, so
processes that compile into one cache at the same time never see a half-written library.
"""

from __future__ import annotations

import hashlib
import json
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile
import threading
import time

import casadi as ca

from .. import __version__
from ..notices import info, notice

#: the CasADi version the cache keys name (its stubs leave out the module's __version__)
CASADI_VERSION: str = ca.__version__  # type: ignore[attr-defined]
FLAGS = ["-fPIC", "-shared"]
#: optimisation level by size of the generated C: gcc's -O2/-O3 passes grow faster than linearly
#: with the size of one function (register allocation over thousands of live values). From about
#: 160 kB -O1 compiles in a half to a fifth of the time and runs as fast, within 12 % (gcc 12, one
#: core): the soft-ground trim points (0.17-0.26 MB) in half the time at the same speed; the
#: 10RWTV's Jacobians for the stability analysis (0.5 MB) 3.5 s instead of 17 s, 13 % faster; the
#: simulator's f and its Jacobian (0.4-0.6 MB) 4-7 s instead of 6-15 s, 0-12 % slower. Below,
#: -O3 costs little more and the batched firm-ground trim points (0.09-0.15 MB) run 12 % faster
#: for it. From 1 MB -O0: there -O1 takes three to four times as long as -O0 and the library it
#: gives runs only about 1.5 times as fast, so the compile outweighs the run for any use short of
#: some hundred thousand calls (the 10RWTV on sandy loam, gcc 12, one core: the stability
#: analysis's Jacobians, 2.8 MB, 20.5 s at -O1 and 177 µs a call, 5.8 s at -O0 and 261 µs;
#: its trim derivatives, 3.1 MB, 23-26 s and 5.6 s). Below 1 MB -O0 runs two to three times slower.
OPTIMISATION = (("-O3", 0), ("-O1", 160_000), ("-O0", 1_000_000))
#: Longest a compiler may take for one library, s (override: ``$HANDLING_COMPILE_TIMEOUT``, in
#: seconds; ``0`` or ``none`` waits for ever). The largest graph (the open-differential ASWV's
#: model, ~5 MB of C at -O1) compiles in about 26 s on one free core, a few times that on a loaded
#: machine; ten minutes is more than twenty times the longest compile measured, so a compiler still
#: running then is hung (a licence server, a network file system, a wrapper waiting for input) and
#: the run goes on without it, on the virtual machine, with the same numbers.
COMPILE_TIMEOUT = 600.0
_LOCK = threading.RLock()
_LOADED: dict[str, ca.Function] = {}
#: compilers that timed out in this process (not tried again: each try would wait the whole limit)
_HUNG: set[str] = set()


def compile_timeout() -> float | None:
    """The compile time limit in seconds (:data:`COMPILE_TIMEOUT`, or ``$HANDLING_COMPILE_TIMEOUT``;
    None: no limit). A value that is not a number >= 0 gives one notice and the default."""
    text = os.environ.get("HANDLING_COMPILE_TIMEOUT", "").strip()
    if not text:
        return COMPILE_TIMEOUT
    if text.lower() in ("none", "0", "0.0", "inf"):
        return None
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not (value > 0 and value == value):
        notice(f"HANDLING_COMPILE_TIMEOUT={text!r} is not a number of seconds > 0 (or 0/none for no limit); "
               f"using {COMPILE_TIMEOUT:g} s")
        return COMPILE_TIMEOUT
    return value


def cache_dir() -> pathlib.Path:
    """The cache folder: ``$HANDLING_CACHE_DIR``, else ``$XDG_CACHE_HOME/handling``, else
    ``~/.cache/handling``."""
    if os.environ.get("HANDLING_CACHE_DIR"):
        return pathlib.Path(os.environ["HANDLING_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "handling"


def compiler() -> str | None:
    """The C compiler used (``$CC``, else gcc, else cc, else clang), or None if there is none."""
    for name in (os.environ.get("CC"), "gcc", "cc", "clang"):
        if name and shutil.which(name):
            return shutil.which(name)
    return None


def function_key(function: ca.Function, jacobian: bool = False) -> str:
    """The cache key of a Function: SHA-256 of versions, flags and the serialized graph."""
    digest = hashlib.sha256()
    rule = " ".join(f"{flag}>={size}" for flag, size in OPTIMISATION)
    for part in (__version__, CASADI_VERSION, " ".join(FLAGS), rule, function.name(), f"jacobian={jacobian}"):
        digest.update(part.encode())
        digest.update(b"\0")
    digest.update(function.serialize().encode())
    return digest.hexdigest()


def optimisation(source_size: int) -> str:
    """The optimisation flag for generated C of ``source_size`` bytes (:data:`OPTIMISATION`)."""
    return [flag for flag, size in OPTIMISATION if source_size >= size][-1]


def forget_loaded() -> None:
    """Forget the libraries loaded by this process (they are loaded again from the disk cache)
    and the compilers that timed out (they are tried again)."""
    with _LOCK:
        _LOADED.clear()
        _HUNG.clear()


def _checksum(path: pathlib.Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def cached_function(function: ca.Function, *, jacobian: bool = False) -> ca.Function | None:
    """The compiled version of ``function`` if it is already in this process or in the disk cache
    (loaded, never built), else None."""
    key = function_key(function, jacobian)
    with _LOCK:
        if key in _LOADED:
            return _LOADED[key]
        if compiler() is None:
            return None
        folder = cache_dir()
        library = folder / f"{function.name()}-{key[:20]}.so"
        try:
            if not library.is_file():
                return None
        except OSError:
            return None
        loaded = _load(function.name(), library, library.with_suffix(".json"))
        if loaded is not None:
            _LOADED[key] = loaded
        return loaded


def compile_function(function: ca.Function, *, jacobian: bool = False, rebuild: bool = False) -> ca.Function:
    """The compiled (C) version of ``function``, built on first use and cached on disk.

    Parameters
    ----------
    function : casadi.Function
        Any code-generatable Function (SX graphs, ``fast_newton`` rootfinders, maps).
    jacobian : bool
        Also generate the Jacobian (``jac_<name>``), which CasADi's external Function then offers
        to solvers that need derivatives (CVODES, Newton); without it they cannot differentiate
        the compiled Function.
    rebuild : bool
        Ignore the cache and compile again.

    Returns
    -------
    casadi.Function
        The loaded external Function (same inputs and outputs), or ``function`` itself when it
        cannot be compiled or cached here (one notice says why).
    """
    key = function_key(function, jacobian)
    with _LOCK:
        if key in _LOADED and not rebuild:
            return _LOADED[key]
        cc = compiler()
        if cc is None:
            notice("no C compiler found (set CC or install gcc); computing on CasADi's virtual machine, "
                   "with the same numbers")
            return function
        if cc in _HUNG:
            return function  # it timed out before (that notice said so): not waited for again
        folder = cache_dir()
        problem = _unusable(folder)
        if problem:
            notice(f"the compiled-code cache folder {folder} cannot be used ({problem}); computing on CasADi's "
                   "virtual machine, with the same numbers (set HANDLING_CACHE_DIR to a writable folder)")
            return function
        library = folder / f"{function.name()}-{key[:20]}.so"
        record = library.with_suffix(".json")
        if library.exists() and not rebuild:
            loaded = _load(function.name(), library, record)
            if loaded is not None:
                _LOADED[key] = loaded
                return loaded
            notice(f"cached library {library.name} in {folder} is corrupt or incomplete; rebuilding it")
        problem = _build(function, cc, library, record, key, jacobian)
        if problem:
            notice(problem + "; computing on CasADi's virtual machine, with the same numbers")
            return function
        loaded = _load(function.name(), library, record)
        if loaded is None:
            notice(f"the compiled library {library} could not be loaded back; computing on CasADi's virtual "
                   "machine, with the same numbers")
            return function
        _LOADED[key] = loaded
        return loaded


def _unusable(folder: pathlib.Path) -> str | None:
    """Why ``folder`` cannot hold the cache (None if it can): created if missing, then a
    writable folder."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        return "a file is in its place"
    except OSError as error:
        return error.strerror or str(error)
    if not folder.is_dir():
        return "it is not a folder"
    if not os.access(folder, os.W_OK | os.X_OK):
        return "no permission to write in it"
    return None


def _load(name: str, library: pathlib.Path, record: pathlib.Path) -> ca.Function | None:
    try:
        data = json.loads(record.read_text(encoding="utf-8"))
        if not isinstance(data, dict) or data.get("sha256") != _checksum(library):
            return None
        return ca.external(name, str(library))
    except (OSError, ValueError, RuntimeError, UnicodeDecodeError):
        return None


class CompileTimeout(Exception):
    """The compiler ran longer than :func:`compile_timeout` and was stopped."""


def _run_compiler(command: list[str], cwd: str, label: str) -> subprocess.CompletedProcess:
    """Run the compiler, at most :func:`compile_timeout` seconds; on a terminal, a one-line
    elapsed-time display while it works.

    The compiler runs in its own process group, so that a timeout or an interrupt stops it with
    every process it started (a driver's ``cc1``, a wrapper script's children), which would
    otherwise keep its output pipes open.

    Raises
    ------
    CompileTimeout
        When the limit passed (the compiler and its children are killed).
    """
    limit = compile_timeout()
    process = subprocess.Popen(command, cwd=cwd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, text=True, start_new_session=True)
    started = time.monotonic()
    terminal = sys.stderr.isatty()
    try:
        while True:
            remaining = None if limit is None else limit - (time.monotonic() - started)
            if remaining is not None and remaining <= 0:
                raise CompileTimeout()
            step = remaining if not terminal else (0.25 if remaining is None else min(0.25, remaining))
            try:
                out, err = process.communicate(timeout=step)
                break
            except subprocess.TimeoutExpired:
                if terminal:
                    print(f"\rhandling: compiling {label}: {time.monotonic() - started:4.0f} s", end="",
                          file=sys.stderr, flush=True)
    except BaseException:
        _kill_group(process)
        raise
    finally:
        if terminal:
            print("\r\033[K", end="", file=sys.stderr, flush=True)
    return subprocess.CompletedProcess(command, process.returncode, out, err)


def _kill_group(process: subprocess.Popen) -> None:
    """Kill the compiler's process group and reap it (its pipes closed)."""
    try:
        os.killpg(process.pid, 9)
    except (ProcessLookupError, PermissionError, OSError):
        process.kill()
    try:
        process.communicate(timeout=5.0)
    except (subprocess.TimeoutExpired, OSError, ValueError):
        pass


def _build(function: ca.Function, cc: str, library: pathlib.Path, record: pathlib.Path, key: str,
           jacobian: bool) -> str | None:
    """Generate, compile and install a library; the reason it failed, or None."""
    with tempfile.TemporaryDirectory(prefix="handling-cg-") as work:
        source = f"{function.name()}.c"
        generator = ca.CodeGenerator(source, {"with_header": False, "mex": False})
        generator.add(function)
        if jacobian:
            generator.add(function.jacobian())
        generator.generate(work + os.sep)
        target = pathlib.Path(work) / library.name
        size = (pathlib.Path(work) / source).stat().st_size
        level = optimisation(size)
        info(f"compiling {function.name()} to C with {pathlib.Path(cc).name} {level} ({size / 1e6:.1f} MB of C; "
             f"once, then cached in {library.parent})")
        command = [cc, level, *FLAGS, source, "-o", str(target), "-lm"]
        try:
            run = _run_compiler(command, work, function.name())
        except OSError as error:
            return f"the C compiler {cc} could not be run ({error.strerror or error})"
        except CompileTimeout:
            _HUNG.add(cc)
            return (f"the C compiler {cc} did not finish compiling {function.name()} within {compile_timeout():g} s "
                    "and was stopped (set HANDLING_COMPILE_TIMEOUT to a number of seconds to wait longer, or CC to "
                    "another compiler); it is not tried again in this run")
        if run.returncode != 0:
            detail = (run.stderr or run.stdout or "").strip().splitlines()
            return f"the C compiler {cc} failed on {function.name()} ({detail[-1][:300] if detail else 'no message'})"
        try:
            _install(target, library)
            _write_atomically(record, json.dumps(
                {"key": key, "function": function.name(), "sha256": _checksum(library), "flags": [level, *FLAGS],
                 "handling": __version__, "casadi": CASADI_VERSION}, indent=2))
        except OSError as error:
            return f"the compiled-code cache folder {library.parent} cannot be written ({error.strerror or error})"
    return None


def _install(built: pathlib.Path, library: pathlib.Path) -> None:
    """Copy a built library into the cache under a temporary name, then rename it into place."""
    temporary = library.with_name(f".{library.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        shutil.copyfile(built, temporary)
        os.replace(temporary, library)
    finally:
        temporary.unlink(missing_ok=True)


def _write_atomically(path: pathlib.Path, text: str) -> None:
    temporary = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        temporary.write_text(text, encoding="utf-8")
        os.replace(temporary, path)
    finally:
        temporary.unlink(missing_ok=True)
