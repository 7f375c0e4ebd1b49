"""Compiling CasADi Functions to C, with an on-disk cache.

:func:`compile_function` generates C for a Function (CasADi code generation), compiles it with
the system C compiler into a shared library and loads it back with ``casadi.external``;
:func:`compile_functions` does it for several, their compilers running side by side. The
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
from collections.abc import Sequence
from typing import IO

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
    return compile_functions([function], jacobian=jacobian, rebuild=rebuild)[0]


def compile_functions(functions: Sequence[ca.Function], *, jacobian: bool = False,
                      rebuild: bool = False) -> list[ca.Function]:
    """:func:`compile_function` of each of ``functions``, the compilers of those not cached yet
    running side by side (a process each): a first use that needs several large libraries takes
    about as long as the largest one where there are as many cores.

    Their C is generated one after another; each library is cached, loaded and reported on its
    own (a notice for one that cannot be compiled, which is returned as it is).
    """
    keys = [function_key(function, jacobian) for function in functions]
    result = list(functions)
    with _LOCK:
        first: dict[str, int] = {}  # one library per graph, however often it is asked for
        for k, key in enumerate(keys):
            first.setdefault(key, k)
        pending = [k for key, k in first.items() if rebuild or key not in _LOADED]
        if pending:
            compiled = _compile_pending([functions[k] for k in pending], [keys[k] for k in pending], jacobian,
                                        rebuild)
            done = {keys[k]: function for k, function in zip(pending, compiled)}
        for k, key in enumerate(keys):
            result[k] = done[key] if pending and key in done else _LOADED.get(key, functions[k])
    return result


def _compile_pending(functions: list[ca.Function], keys: list[str], jacobian: bool,
                     rebuild: bool) -> list[ca.Function]:
    """:func:`compile_functions` of the Functions not loaded in this process (``_LOCK`` held)."""
    cc = compiler()
    if cc is None:
        notice("no C compiler found (set CC or install gcc); computing on CasADi's virtual machine, "
               "with the same numbers")
        return functions
    if cc in _HUNG:
        return functions  # it timed out before (that notice said so): not waited for again
    folder = cache_dir()
    problem = _unusable(folder)
    if problem:
        notice(f"the compiled-code cache folder {folder} cannot be used ({problem}); computing on CasADi's "
               "virtual machine, with the same numbers (set HANDLING_CACHE_DIR to a writable folder)")
        return functions
    out = list(functions)
    builds: list[tuple[int, pathlib.Path, pathlib.Path]] = []  # (index, library, record) to build
    for k, (function, key) in enumerate(zip(functions, keys)):
        library = folder / f"{function.name()}-{key[:20]}.so"
        record = library.with_suffix(".json")
        if library.exists() and not rebuild:
            loaded = _load(function.name(), library, record)
            if loaded is not None:
                _LOADED[key] = out[k] = loaded
                continue
            notice(f"cached library {library.name} in {folder} is corrupt or incomplete; rebuilding it")
        builds.append((k, library, record))
    if not builds:
        return out
    problems = _build([(functions[k], library, record, keys[k]) for k, library, record in builds], cc, jacobian)
    for (k, library, record), problem in zip(builds, problems):
        if problem:
            notice(problem + "; computing on CasADi's virtual machine, with the same numbers")
            continue
        loaded = _load(functions[k].name(), library, record)
        if loaded is None:
            notice(f"the compiled library {library} could not be loaded back; computing on CasADi's virtual "
                   "machine, with the same numbers")
            continue
        _LOADED[keys[k]] = out[k] = loaded
    return out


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


def _run_compilers(commands: Sequence[list[str]], cwd: str,
                   labels: Sequence[str]) -> list[subprocess.CompletedProcess | CompileTimeout]:
    """Run the compilers side by side, at most :func:`compile_timeout` seconds in all; on a
    terminal, a one-line elapsed-time display while they work. Each result is the finished run
    (its output in ``stderr``) or :class:`CompileTimeout` (still running at the limit: killed).

    Each compiler runs in its own process group, so that a timeout or an interrupt stops it with
    every process it started (a driver's ``cc1``, a wrapper script's children); its output goes to
    a file, so no pipe fills while another compiler is waited for.
    """
    limit = compile_timeout()
    terminal = sys.stderr.isatty()
    started = time.monotonic()
    processes: list[subprocess.Popen] = []
    logs: list[IO[str]] = []
    results: list[subprocess.CompletedProcess | CompileTimeout | None] = [None] * len(commands)
    try:
        for k, command in enumerate(commands):
            logs.append(open(os.path.join(cwd, f"compiler-{k}.log"), "w+", encoding="utf-8", errors="replace"))
            processes.append(subprocess.Popen(command, cwd=cwd, stdin=subprocess.DEVNULL, stdout=logs[k],
                                              stderr=subprocess.STDOUT, text=True, start_new_session=True))
        while True:
            for k, process in enumerate(processes):
                if results[k] is None and process.poll() is not None:
                    logs[k].seek(0)
                    results[k] = subprocess.CompletedProcess(commands[k], process.returncode, "", logs[k].read())
            elapsed = time.monotonic() - started
            running = [k for k, result in enumerate(results) if result is None]
            if not running:
                break
            if limit is not None and elapsed >= limit:
                for k in running:
                    _kill_group(processes[k])
                    results[k] = CompileTimeout()
                break
            if terminal:
                print(f"\rhandling: compiling {', '.join(labels[k] for k in running)}: {elapsed:4.0f} s", end="",
                      file=sys.stderr, flush=True)
            step = 0.1 if limit is None else max(0.0, min(0.1, limit - elapsed))
            try:  # wait for the first still running (the others are looked at every step)
                processes[running[0]].wait(timeout=step)
            except subprocess.TimeoutExpired:
                pass
    except BaseException:
        for process in processes:
            _kill_group(process)
        raise
    finally:
        for log in logs:
            log.close()
        if terminal:
            print("\r\033[K", end="", file=sys.stderr, flush=True)
    return [result for result in results if result is not None]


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


def _build(items: Sequence[tuple[ca.Function, pathlib.Path, pathlib.Path, str]], cc: str,
           jacobian: bool) -> list[str | None]:
    """Generate, compile (side by side) and install the libraries of ``(function, library, record,
    key)``; for each, the reason it failed, or None."""
    problems: list[str | None] = [None] * len(items)
    with tempfile.TemporaryDirectory(prefix="handling-cg-") as work:
        commands, levels = [], []
        for function, library, _, key in items:
            source = f"{function.name()}_{key[:12]}.c"  # two Functions of one name compile apart
            generator = ca.CodeGenerator(source, {"with_header": False, "mex": False})
            generator.add(function)
            if jacobian:
                generator.add(function.jacobian())
            generator.generate(work + os.sep)
            size = (pathlib.Path(work) / source).stat().st_size
            levels.append(optimisation(size))
            info(f"compiling {function.name()} to C with {pathlib.Path(cc).name} {levels[-1]} ({size / 1e6:.1f} MB "
                 f"of C; once, then cached in {library.parent})")
            commands.append([cc, levels[-1], *FLAGS, source, "-o", str(pathlib.Path(work) / library.name), "-lm"])
        try:
            runs = _run_compilers(commands, work, [function.name() for function, _, _, _ in items])
        except OSError as error:
            return [f"the C compiler {cc} could not be run ({error.strerror or error})"] * len(items)
        for k, ((function, library, record, key), run) in enumerate(zip(items, runs)):
            if isinstance(run, CompileTimeout):
                _HUNG.add(cc)
                problems[k] = (f"the C compiler {cc} did not finish compiling {function.name()} within "
                               f"{compile_timeout():g} s and was stopped (set HANDLING_COMPILE_TIMEOUT to a number of "
                               "seconds to wait longer, or CC to another compiler); it is not tried again in this run")
            elif run.returncode != 0:
                detail = (run.stderr or run.stdout or "").strip().splitlines()
                problems[k] = (f"the C compiler {cc} failed on {function.name()} "
                               f"({detail[-1][:300] if detail else 'no message'})")
            else:
                try:
                    _install(pathlib.Path(work) / library.name, library)
                    _write_atomically(record, json.dumps(
                        {"key": key, "function": function.name(), "sha256": _checksum(library),
                         "flags": [levels[k], *FLAGS], "handling": __version__, "casadi": CASADI_VERSION},
                        indent=2))
                except OSError as error:
                    problems[k] = (f"the compiled-code cache folder {library.parent} cannot be written "
                                   f"({error.strerror or error})")
    return problems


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
