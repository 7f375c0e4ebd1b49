"""The package's type annotations: mypy passes on it with the configuration of pyproject.toml
(``[tool.mypy]``: every function annotated), and every public name — each ``__all__`` of the
package, its foundation modules and its layers — has its parameters and return annotated with
names that resolve at run time (a public function added without them fails here).
"""

import dataclasses
import importlib
import inspect
import os
import pathlib
import subprocess
import sys
import typing

ROOT = pathlib.Path(__file__).resolve().parent.parent
#: the modules whose ``__all__`` is the public API
PUBLIC_MODULES = ["handling", "handling.errors", "handling.units", "handling.typing", "handling.vehicle",
                  "handling.model", "handling.trim", "handling.simulate", "handling.stability", "handling.limits",
                  "handling.design", "handling.report", "handling.sweep", "handling.cli"]


def test_mypy_passes_on_the_package(tmp_path):
    """``python -m mypy`` from the repository root (its configuration: pyproject.toml), with a
    fresh cache (two workers where the mypy version has them; the cache is what they share)."""
    env = {**os.environ, "MYPY_NUM_WORKERS": os.environ.get("MYPY_NUM_WORKERS", "2")}
    result = subprocess.run([sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
                             "--cache-dir", str(tmp_path / "mypy_cache")],
                            cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, f"mypy found problems:\n{result.stdout}{result.stderr}"


def _is_own(function: object, package: str) -> bool:
    return getattr(function, "__module__", None) is not None and function.__module__.split(".")[0] == package


def function_problems(function: typing.Callable, label: str, bound: bool = False) -> list[str]:
    """What is missing from a function's annotations: each parameter (beyond ``self`` or
    ``cls`` where ``bound``) and the return, resolved with :func:`typing.get_type_hints`."""
    function = inspect.unwrap(function)
    try:
        hints = typing.get_type_hints(function)
    except Exception as error:  # a name the annotations use is not importable at run time
        return [f"{label}: its annotations do not resolve ({error!r})"]
    parameters = list(inspect.signature(function).parameters.values())[1 if bound else 0:]
    missing = [p.name for p in parameters if p.name not in hints] + ([] if "return" in hints else ["return"])
    return [f"{label}: no annotation of {', '.join(missing)}"] if missing else []


def class_problems(cls: type, label: str, package: str = "handling") -> list[str]:
    """A class's attributes and dataclass fields resolved, and every public method, property,
    class or static method and ``__init__`` it has from ``package`` (its own or inherited)
    checked with :func:`function_problems`."""
    try:
        hints = typing.get_type_hints(cls)
    except Exception as error:
        return [f"{label}: its attribute annotations do not resolve ({error!r})"]
    problems = [f"{label}.{f.name}: no annotation" for f in dataclasses.fields(cls) if f.name not in hints] \
        if dataclasses.is_dataclass(cls) else []
    seen = set()
    for klass in cls.__mro__:
        for key, value in vars(klass).items():
            if key.startswith("_") and key != "__init__":
                continue
            if isinstance(value, property):
                functions = [(f, True) for f in (value.fget, value.fset) if f is not None]
            elif isinstance(value, staticmethod):
                functions = [(value.__func__, False)]
            elif isinstance(value, classmethod):
                functions = [(value.__func__, True)]
            elif inspect.isfunction(value):
                functions = [(value, True)]
            else:
                continue
            for function, bound in functions:
                if _is_own(function, package) and id(function) not in seen:
                    seen.add(id(function))
                    problems += function_problems(function, f"{label}.{key}", bound)
    return problems


def public_problems(namespace: object, label: str, package: str = "handling") -> list[str]:
    """:func:`function_problems` and :func:`class_problems` of every name of ``__all__`` (the
    class of an instance of the package's own: a steering kind, a unit)."""
    problems = []
    for name in namespace.__all__:
        value = getattr(namespace, name)
        if inspect.isclass(value):
            problems += class_problems(value, f"{label}.{name}", package)
        elif inspect.isroutine(value):
            problems += function_problems(value, f"{label}.{name}")
        elif _is_own(type(value), package):
            problems += class_problems(type(value), f"{label}.{name} ({type(value).__name__})", package)
    return problems


def test_every_public_name_is_annotated():
    problems = [problem for module in PUBLIC_MODULES
                for problem in public_problems(importlib.import_module(module), module)]
    assert not problems, "\n".join(problems)


def test_the_annotation_check_can_fail():
    class Public:
        def __init__(self, value: float) -> None:
            self.value = value

        def scaled(self, factor):
            return self.value * factor

    def plain(x: float, *rest) -> float:
        return x

    def missing_name(x: "Undefined") -> float:  # noqa: F821 (the point of the check)
        return 0.0

    namespace = type("Namespace", (), {"__all__": ["Public", "plain", "missing_name"], "Public": Public,
                                       "plain": plain, "missing_name": missing_name})
    problems = public_problems(namespace, "fake", package=__name__.split(".")[0])
    assert problems[0] == "fake.Public.scaled: no annotation of factor, return"
    assert problems[1] == "fake.plain: no annotation of rest"
    assert problems[2].startswith("fake.missing_name: its annotations do not resolve")
    assert len(problems) == 3
