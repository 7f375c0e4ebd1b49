"""The API reference (``docs/``, Sphinx): it builds with warnings as errors, and every public name —
what the package's and each public module's ``__all__`` lists — is in it, documented.

Sphinx runs once for the file, as ``python -P -m sphinx -W --keep-going -b html docs OUT`` in a
temporary folder: it imports the installed package, as the other tests do, and writes its
autosummary pages to ``docs/generated/`` (not committed). README.md says how to build it by hand.
"""

import dataclasses
import importlib
import inspect
import pathlib
import pickle
import posixpath
import subprocess
import sys
import types

import pytest
from docutils import nodes
from sphinx import addnodes
from sphinx.util.inventory import InventoryFile

import handling
from test_architecture import LAYERS

ROOT = pathlib.Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs"
#: the modules whose ``__all__`` is the public API: the package, the foundation's errors and units,
#: the layers
PUBLIC_MODULES = ["handling", "handling.errors", "handling.units", *(f"handling.{layer}" for layer in LAYERS)]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The finished ``sphinx-build`` (its output folder beside it): html, as the reference is read
    (its inventory, objects.inv, names every entry); one process, -j 2 gains nothing here."""
    out = tmp_path_factory.mktemp("api_reference")
    run = subprocess.run([sys.executable, "-P", "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
                          "-d", str(out / "doctrees"), str(DOCS), str(out / "html")],
                         cwd=out, capture_output=True, text=True, timeout=600)
    return run, out


def inventory_names(path: pathlib.Path) -> set[str]:
    """Every Python object the built reference documents (its ``objects.inv``)."""
    with path.open("rb") as stream:
        inventory = InventoryFile.load(stream, "", posixpath.join)
    return {name for kind, entries in inventory.items() if kind.startswith("py:") for name in entries}


def entry_texts(doctrees: pathlib.Path) -> dict[str, str]:
    """What each object's entry in the built pages says, by full name: its own paragraphs, without
    its members' entries (or numpydoc's comment that it processed the docstring)."""
    texts = {}
    for path in (doctrees / "generated").glob("*.doctree"):
        for desc in pickle.loads(path.read_bytes()).findall(addnodes.desc):
            content = [child for child in desc.children if isinstance(child, addnodes.desc_content)]
            own = " ".join(child.astext() for part in content for child in part.children
                           if not isinstance(child, (addnodes.desc, nodes.comment)))
            for signature in (child for child in desc.children if isinstance(child, addnodes.desc_signature)):
                for name in signature["ids"]:
                    texts[name] = own.strip()
    return texts


def public_names(modules) -> dict[str, object]:
    """``{"handling.trim.trim": object}`` for every name in each module's ``__all__``."""
    return {f"{module.__name__}.{name}": getattr(module, name) for module in modules for name in module.__all__}


def has_docstring(value) -> bool:
    """A class or function with a docstring of its own (a dataclass's or named tuple's generated
    signature is none)."""
    doc = (value.__doc__ or "").strip()
    return bool(doc) and not (inspect.isclass(value) and doc.startswith(f"{value.__name__}("))


def missing_from_reference(names: dict, inventory: set[str]) -> list[str]:
    return sorted(name for name in names if name not in inventory)


def undocumented(names: dict, texts: dict[str, str]) -> list[str]:
    """Public classes and functions without a docstring, and public names (constants among them:
    their ``#:`` comment) whose entry says nothing."""
    return sorted(name for name, value in names.items()
                  if (inspect.isclass(value) or inspect.isroutine(value)) and not has_docstring(value)
                  or not texts.get(name))


def test_the_api_reference_builds_without_warnings(built):
    run, _ = built
    assert run.returncode == 0, f"sphinx-build -W failed (exit {run.returncode}):\n{run.stderr[-8000:]}"


def test_every_public_name_is_documented_in_the_reference(built):
    run, out = built
    if run.returncode != 0 and not (out / "html" / "objects.inv").exists():
        pytest.fail(f"no reference was built:\n{run.stderr[-4000:]}")
    modules = [importlib.import_module(name) for name in PUBLIC_MODULES]
    inventory = inventory_names(out / "html" / "objects.inv")
    assert set(PUBLIC_MODULES) <= inventory, sorted(set(PUBLIC_MODULES) - inventory)
    names = public_names(modules)
    assert len(names) > 200 and "handling.trim.trim" in names and "handling.__version__" in names
    assert not missing_from_reference(names, inventory), missing_from_reference(names, inventory)
    missing = undocumented(names, entry_texts(out / "doctrees"))
    assert not missing, f"public names without documentation in the reference: {missing}"


def test_the_checks_catch_a_missing_name_and_missing_documentation():
    """The two checks above can fail: a module with a name left out of the reference, a function
    without a docstring, a dataclass whose only docstring is the generated one and a constant
    without its comment."""
    module = types.ModuleType("handling.example")

    def documented():
        """Does something."""

    def bare():
        pass

    @dataclasses.dataclass
    class Plain:
        value: float

    module.documented, module.bare, module.Plain, module.LIMIT, module.TOLERANCE = documented, bare, Plain, 2.0, 0.1
    module.__all__ = ["documented", "bare", "Plain", "LIMIT", "TOLERANCE"]
    names = public_names([module])
    inventory = {"handling.example.documented", "handling.example.bare", "handling.example.Plain",
                 "handling.example.TOLERANCE"}
    texts = {"handling.example.documented": "Does something.", "handling.example.bare": "",
             "handling.example.Plain": "Bases: object", "handling.example.TOLERANCE": "The tolerance."}
    assert missing_from_reference(names, inventory) == ["handling.example.LIMIT"]
    assert undocumented(names, texts) == ["handling.example.LIMIT", "handling.example.Plain", "handling.example.bare"]
    assert has_docstring(handling.load_vehicle) and not has_docstring(Plain)
