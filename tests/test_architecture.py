"""The package's architecture, read from its imports: layers pointing one way, no cycles, no
private names borrowed across modules, every module in the installed package.

The layers, lowest first, are :data:`FOUNDATION` and :data:`LAYERS` — stated once here; the
package docstring and README.md's layout table say the same (tested).

A module may import its own layer and the layers below it, never one above; ``handling/__init__.py``
and the documented alias ``handling/batch.py`` re-export from the layers and stand outside them.
"""

import ast
import importlib.metadata
import pathlib
import re
import sys

import pytest

import handling

ROOT = pathlib.Path(__file__).resolve().parent.parent
SOURCE = ROOT / "handling"
FOUNDATION = {"errors", "notices", "interrupts", "numbers", "tabular", "inputs", "units", "typing"}
LAYERS = ["vehicle", "model", "trim", "simulate", "stability", "limits", "design", "report", "sweep", "cli"]
OUTSIDE = {"handling", "handling.batch", "handling.__main__"}


def module_name(path: pathlib.Path, root: pathlib.Path = ROOT) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


def layer_of(module: str) -> int:
    """0 for the foundation, 1.. for the layers in order."""
    parts = module.split(".")
    if len(parts) < 2:
        return -1
    if parts[1] in FOUNDATION:
        return 0
    return LAYERS.index(parts[1]) + 1


def imports(path: pathlib.Path, root: pathlib.Path = ROOT):
    """(imported module, names, line) of every import of the package inside ``path``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] == "handling":
                yield target, [alias.name for alias in node.names], node.lineno
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] == "handling":
                    yield alias.name, [], node.lineno


def modules_of(root: pathlib.Path) -> dict[str, pathlib.Path]:
    return {module_name(path, root): path for path in sorted((root / "handling").rglob("*.py"))}


MODULES = modules_of(ROOT)


def resolve(target: str, names: list[str], modules=MODULES) -> list[str]:
    """The modules an import statement loads: ``from handling.model import physics`` is the
    module ``handling.model.physics``; ``from handling.model import VehicleModel`` the package;
    ``from handling import __version__`` nothing (the version string is not a layer)."""
    found = []
    for name in names or [None]:
        if target == "handling" and name == "__version__":
            continue
        candidate = f"{target}.{name}" if name else target
        found.append(candidate if candidate in modules else target)
    return found


def back_arrows(modules, root=ROOT) -> list[str]:
    violations = []
    for module, path in modules.items():
        if module in OUTSIDE:
            continue
        own = layer_of(module)
        for target, names, line in imports(path, root):
            for imported in resolve(target, names, modules):
                if imported in OUTSIDE:
                    violations.append(f"{module}:{line} imports {imported}, which only re-exports")
                elif layer_of(imported) > own:
                    violations.append(f"{module}:{line} imports {imported} from a higher layer")
    return violations


def cycles_of(modules, root=ROOT) -> list[list[str]]:
    graph = {module: set() for module in modules}
    for module, path in modules.items():
        for target, names, _ in imports(path, root):
            for imported in resolve(target, names, modules):
                if imported in modules and imported != module:
                    # a package's __init__ importing its own modules is how packages work
                    if module.startswith(imported + ".") or imported.startswith(module + "."):
                        continue
                    graph[module].add(imported)
    state, stack, cycles = {}, [], []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for neighbour in sorted(graph[node]):
            if state.get(neighbour) == "open":
                cycles.append(stack[stack.index(neighbour):] + [neighbour])
            elif neighbour not in state:
                visit(neighbour)
        stack.pop()
        state[node] = "done"

    for node in graph:
        if node not in state:
            visit(node)
    return cycles


def private_imports(modules, root=ROOT) -> list[str]:
    violations = []
    for module, path in modules.items():
        for target, names, line in imports(path, root):
            private = [name for name in names if name.startswith("_") and name != "__version__"]
            if private:
                violations.append(f"{module}:{line} imports {private} from {target}")
    return violations


def test_every_layer_imports_only_itself_and_the_layers_below():
    violations = back_arrows(MODULES)
    assert not violations, "\n".join(violations)


def test_no_import_cycles_between_modules():
    cycles = cycles_of(MODULES)
    assert not cycles, "import cycles: " + "; ".join(" -> ".join(c) for c in cycles)


def test_no_private_name_is_imported_from_another_module():
    violations = private_imports(MODULES)
    assert not violations, "\n".join(violations)


def small_package(root: pathlib.Path, files: dict) -> dict:
    """Write ``files`` (path -> text) under ``root``, with an empty ``__init__.py`` in every package
    folder that has none, and return its modules (:func:`modules_of`): a package breaking a rule
    on purpose, to show a check can fail."""
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        for folder in path.relative_to(root).parents:
            if str(folder) != "." and not (root / folder / "__init__.py").exists():
                (root / folder / "__init__.py").write_text("")
    return modules_of(root)


def test_the_checks_catch_a_back_arrow_a_cycle_and_a_private_import(tmp_path):
    """The three checks above can fail: on a small package that breaks each rule once."""
    modules = small_package(tmp_path, {
        "handling/model/graph.py": "from ..trim import engine\n",          # a back-arrow
        "handling/trim/engine.py": "from .spec import _private\n",          # a private name
        "handling/trim/spec.py": "from . import engine\n_private = 1\n",   # a cycle with engine
    })
    assert back_arrows(modules, tmp_path) == ["handling.model.graph:1 imports handling.trim.engine from a higher layer"]
    assert cycles_of(modules, tmp_path) == [["handling.trim.engine", "handling.trim.spec", "handling.trim.engine"]]
    assert private_imports(modules, tmp_path) == ["handling.trim.engine:1 imports ['_private'] from handling.trim.spec"]


def test_modules_are_small_enough_to_read_in_one_sitting():
    long = {module: len(path.read_text().splitlines()) for module, path in MODULES.items()}
    assert not {m: n for m, n in long.items() if n > 700}, long


#: where a ``RuntimeError`` may be caught outside :mod:`handling.interrupts`, neither a solver
#: call: a Function CasADi cannot serialise is built again (memo), a cached library CasADi cannot
#: load is compiled again (compiled)
RUNTIME_ERROR_CAUGHT = {"handling.model.memo", "handling.model.compiled"}


def solver_failure_handlers(modules) -> list[str]:
    """Every ``except`` naming ``RuntimeError`` outside the owner of the interrupt rule
    (:func:`handling.interrupts.solver_call`) and :data:`RUNTIME_ERROR_CAUGHT`."""
    found = []
    for module, path in modules.items():
        if module == "handling.interrupts" or module in RUNTIME_ERROR_CAUGHT:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ExceptHandler) and node.type is not None:
                names = {n.id for n in ast.walk(node.type) if isinstance(n, ast.Name)}
                if "RuntimeError" in names:
                    found.append(f"{module}:{node.lineno} catches RuntimeError (use interrupts.solver_call)")
    return found


def test_solver_failures_are_caught_in_one_place():
    """A solver's failure is caught by interrupts.solver_call only, which re-raises the user's
    interrupt however CasADi reported it (the idiom was copied twelve times, and a later fix
    reached two of the copies)."""
    assert not solver_failure_handlers(MODULES), "\n".join(solver_failure_handlers(MODULES))


def test_the_solver_failure_check_can_fail(tmp_path):
    modules = small_package(tmp_path, {
        "handling/trim/robust.py": "try:\n    pass\nexcept (ValueError, RuntimeError):\n    pass\n"})
    assert solver_failure_handlers(modules) == [
        "handling.trim.robust:3 catches RuntimeError (use interrupts.solver_call)"]


#: the names of the steering kinds (the ``steering`` key of a vehicle file)
KIND_NAMES = {"ackermann", "skid"}


def steering_kind_comparisons(modules) -> list[str]:
    """Every comparison with a steering kind's name — a string ``"ackermann"``/``"skid"``, a
    vehicle's ``.steering`` name, or ``ACKERMANN.name``/``SKID.name`` — outside its owner
    :mod:`handling.vehicle.steering` (code that differs by kind asks the kind)."""
    def names_a_kind(node) -> bool:
        if isinstance(node, ast.Constant) and node.value in KIND_NAMES:
            return True
        if isinstance(node, ast.Attribute) and node.attr == "steering":
            return True
        return (isinstance(node, ast.Attribute) and node.attr == "name" and isinstance(node.value, ast.Name)
                and node.value.id in ("ACKERMANN", "SKID"))

    found = []
    for module, path in modules.items():
        if module == "handling.vehicle.steering":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            sides = [node.left, *node.comparators] if isinstance(node, ast.Compare) else []
            registry = any(isinstance(side, ast.Name) and side.id == "STEERING_KINDS" for side in sides)
            if any(names_a_kind(side) for side in sides) and not registry:  # a name checked against the registry is validation
                found.append(f"{module}:{node.lineno} compares a steering kind's name (ask the SteeringKind)")
    return found


def test_no_module_but_the_steering_kinds_own_compares_a_kinds_name():
    assert not steering_kind_comparisons(MODULES), "\n".join(steering_kind_comparisons(MODULES))


def test_the_steering_kind_check_can_fail(tmp_path):
    modules = small_package(tmp_path, {"handling/report/trims.py": (
        "a = vehicle.steering == 'skid'\nb = 'ackermann' in kinds\nc = kind.name == ACKERMANN.name\nd = x == 'y'\n"
        "e = vehicle.steering in STEERING_KINDS\n")})
    assert [line.split(" ")[0] for line in steering_kind_comparisons(modules)] == [
        "handling.report.trims:1", "handling.report.trims:2", "handling.report.trims:3"]


#: the functions that convert between degrees and radians (math's and NumPy's)
ANGLE_FUNCTIONS = {"degrees", "radians", "rad2deg", "deg2rad"}


def degree_conversions(modules) -> list[str]:
    """Every conversion between degrees and radians outside the units table
    :mod:`handling.units`: a call of ``math.degrees``/``radians`` or ``np.degrees``/``radians``/
    ``rad2deg``/``deg2rad`` (or their import by name), and a literal 180 multiplied or divided
    with π (``180.0 / math.pi``, ``x * np.pi / 180``)."""
    def is_pi(node) -> bool:
        return ((isinstance(node, ast.Attribute) and node.attr == "pi") or (isinstance(node, ast.Name) and node.id == "pi")
                or (isinstance(node, ast.Constant) and isinstance(node.value, float) and abs(node.value - 3.141592653589793) < 1e-6))

    def factors(node) -> list:
        """The operands of a product or quotient chain (``a * b / c``: a, b, c)."""
        if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Mult, ast.Div)):
            return factors(node.left) + factors(node.right)
        return [node]

    found = {}
    for module, path in modules.items():
        if module == "handling.units":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Attribute) and node.attr in ANGLE_FUNCTIONS and isinstance(node.value, ast.Name)
                    and node.value.id in ("math", "np", "numpy")):
                found.setdefault((module, node.lineno), f"{module}:{node.lineno} converts degrees and radians "
                                                        f"with {node.value.id}.{node.attr} (use handling.units)")
            elif (isinstance(node, ast.ImportFrom) and node.module in ("math", "numpy")
                  and ANGLE_FUNCTIONS & {alias.name for alias in node.names}):
                found.setdefault((module, node.lineno), f"{module}:{node.lineno} imports a degree conversion from "
                                                        f"{node.module} (use handling.units)")
            elif isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Mult, ast.Div)):
                operands = factors(node)
                if any(is_pi(o) for o in operands) and any(
                        isinstance(o, ast.Constant) and not isinstance(o.value, bool) and o.value == 180 for o in operands):
                    found.setdefault((module, node.lineno), f"{module}:{node.lineno} converts degrees and radians "
                                                            f"with 180 and π (use handling.units)")
    return [found[key] for key in sorted(found)]


def test_degrees_and_radians_are_converted_only_by_the_units_table():
    """The interface's units have one owner (handling.units): 29 conversions in 14 files were
    written at their call sites."""
    assert not degree_conversions(MODULES), "\n".join(degree_conversions(MODULES))


def test_the_degree_conversion_check_can_fail(tmp_path):
    modules = small_package(tmp_path, {
        "handling/units.py": "import math\nDEG = 180.0 / math.pi\nRAD = math.radians(1.0)\n",
        "handling/report/trims.py": (
            "import math\nimport numpy as np\nfrom math import radians\na = math.degrees(x)\nb = np.deg2rad(y)\n"
            "c = x * 180.0 / math.pi\nd = np.pi / 180 * y\ne = 180 * x + math.pi / 2\nf = x / 3.141592653589793 * 180\n")})
    assert [line.split(" ")[0] for line in degree_conversions(modules)] == [
        "handling.report.trims:3", "handling.report.trims:4", "handling.report.trims:5", "handling.report.trims:6",
        "handling.report.trims:7", "handling.report.trims:9"]


#: the longest function a reader should meet (lines, its docstring included)
LONGEST_FUNCTION = 120


def long_functions(modules, limit: int = LONGEST_FUNCTION) -> list[str]:
    """Every function or method of more than ``limit`` lines."""
    found = []
    for module, path in modules.items():
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > limit:
                    found.append(f"{module}:{node.lineno} {node.name} has {length} lines (at most {limit})")
    return found


def test_functions_are_short_enough_to_read_in_one_sitting():
    """The model's build was one 277-line closure, the trim engine's run 159 lines, the sweep's 199:
    each is now steps a reader can follow."""
    assert not long_functions(MODULES), "\n".join(long_functions(MODULES))


def test_the_function_length_check_can_fail(tmp_path):
    modules = small_package(tmp_path, {"handling/__init__.py": "def long():\n" + "    x = 1\n" * 130})
    assert long_functions(modules) == ["handling:1 long has 131 lines (at most 120)"]


#: the names the package gives a vector of trim unknowns (or of the branch coordinates Y = (z, λ))
TRIM_VECTORS = {"w", "z", "w0", "w_k", "w_end", "w_last", "w_start", "z0", "guess", "guesses", "Y", "Yp", "root",
                "trial", "start"}


def trim_indices(modules) -> list[str]:
    """Every literal index or slice bound of 3 or more into a vector of trim unknowns outside
    their owner :mod:`handling.model.layout` (the inputs and the open differentials' speed
    differences are asked for by name: ``layout.inputs(z)``, ``layout.split(z)``, ...)."""
    def constants(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, int):
            return [node.value]
        if isinstance(node, ast.Slice):
            return [b.value for b in (node.lower, node.upper) if isinstance(b, ast.Constant) and isinstance(b.value, int)]
        if isinstance(node, ast.Tuple):
            return [value for element in node.elts for value in constants(element)]
        return []

    found = []
    for module, path in modules.items():
        if module == "handling.model.layout":
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if (isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id in TRIM_VECTORS
                    and any(value >= 3 for value in constants(node.slice))):
                found.append(f"{module}:{node.lineno} {ast.unparse(node)} (ask the model's trim_layout by name)")
    return found


def test_no_module_but_the_layout_indexes_the_trim_unknowns_beyond_the_state():
    """UNKNOWNS = 5, z[3:5], w[3] and w[4] were written in about fifteen files."""
    assert not trim_indices(MODULES), "\n".join(trim_indices(MODULES))


def test_the_trim_index_check_can_fail(tmp_path):
    modules = small_package(tmp_path, {"handling/trim/residual.py": "a = z[3:5]\nb = w[4]\nc = w[0]\nd = y[7]\n"})
    assert [line.split(" ")[0] for line in trim_indices(modules)] == [
        "handling.trim.residual:1", "handling.trim.residual:2"]


#: the names the package gives a model state vector (one point, points as columns or rows, a
#: closed loop's augmented state)
STATE_VECTORS = {"x", "xs", "xk", "x0", "xa", "states", "state", "Xs", "Xc"}

#: the model's assembly: the only modules that know where a state is
STATE_OWNERS = {"handling.model.graph", "handling.model.layout", "handling.model.hull"}


def state_literals(modules) -> list[str]:
    """Every literal index or slice bound of 3 or more into a model state vector, and every state
    symbol of a literal size, outside the assembly (the hull's pose and the parts' states are
    asked for by name: ``model.state_names.index("X")``; sizes are ``len(model.state_names)``)."""
    found = []
    for module, path in modules.items():
        if module in STATE_OWNERS:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name) and node.value.id in STATE_VECTORS:
                parts = node.slice.elts if isinstance(node.slice, ast.Tuple) else [node.slice]
                bounds = [b for part in parts for b in ((part.lower, part.upper) if isinstance(part, ast.Slice) else
                                                        (part,))]
                if any(isinstance(b, ast.Constant) and isinstance(b.value, int) and b.value >= 3 for b in bounds):
                    found.append(f"{module}:{node.lineno} {ast.unparse(node)} (ask model.state_names by name)")
            if (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "sym"
                    and len(node.args) == 2 and isinstance(node.args[0], ast.Constant)
                    and str(node.args[0].value).startswith("x") and isinstance(node.args[1], ast.Constant)):
                found.append(f"{module}:{node.lineno} {ast.unparse(node)} (the size is len(model.state_names))")
    return found


def test_no_module_but_the_assembly_knows_where_a_state_is():
    """The closed loop's xa[:6], xa[6] and the optimal driver's six-row collocation were the hull's
    six states written out; a part's states (docs/design.md §13.4) would have broken them."""
    assert not state_literals(MODULES), "\n".join(state_literals(MODULES))


def test_the_state_literal_check_can_fail(tmp_path):
    modules = small_package(tmp_path, {"handling/simulate/loop.py": "a = xa[:6]\nb = x[5]\nc = x[0]\n"
                                       "d = ca.SX.sym('xk', 6)\ne = states[:, 7]\n"})
    assert [line.split(" ")[0] for line in state_literals(modules)] == [
        "handling.simulate.loop:1", "handling.simulate.loop:2", "handling.simulate.loop:4",
        "handling.simulate.loop:5"]


def test_the_package_docstring_and_the_readme_state_the_layers_in_this_order():
    """Four versions of the layer order disagreed (the package docstring, this file's docstring,
    LAYERS and the README); LAYERS is the statement and the others must repeat it."""
    chain = [name.strip().strip("`") for name in
             next(line for line in handling.__doc__.splitlines() if "→" in line).split("→")]
    assert chain == LAYERS
    mentioned = {name.rsplit(".", 1)[-1] for name in re.findall(r":mod:`handling\.(\w+)`", handling.__doc__)}
    assert FOUNDATION <= mentioned, FOUNDATION - mentioned
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    rows = [line for line in readme[readme.index("## Layout"):].splitlines() if line.startswith("| ")][1:]
    folders = [re.search(r"`(\w+)/`", row.split("|")[2]) for row in rows]
    assert [f.group(1) for f in folders if f] == LAYERS
    foundation = {name[:-3] for name in re.findall(r"`(\w+\.py)`", rows[0].split("|")[2])}
    assert foundation == FOUNDATION


def test_the_tests_run_against_the_installed_package():
    """CI installs the package (a wheel, not the source tree) and tests that: a module left out of
    the wheel would be missing here."""
    installed = pathlib.Path(handling.__file__).resolve().parent
    assert installed != SOURCE.resolve(), (
        "the tests imported handling from the source tree; install it (pip install .) and run them with "
        "python -P -m pytest, as the README says")
    files = {str(path.relative_to(SOURCE)) for path in SOURCE.rglob("*") if path.suffix in (".py", ".toml")}
    shipped = {str(path.relative_to(installed)) for path in installed.rglob("*") if path.suffix in (".py", ".toml")}
    assert files <= shipped, f"missing from the installed package: {sorted(files - shipped)}"
    assert importlib.metadata.version("handling") == handling.__version__
    assert (installed / "py.typed").exists()  # PEP 561: the package's type hints are for its users
    import handling_analysis  # the studies, installed from analysis/ under their own name

    studies = pathlib.Path(handling_analysis.__file__).resolve().parent
    assert {p.name for p in (ROOT / "analysis").glob("*.py")} <= {p.name for p in studies.glob("*.py")}


def test_the_packages_listed_for_the_wheel_are_every_package_of_the_source():
    """pyproject.toml lists the packages explicitly (the studies map analysis/ to handling_analysis):
    a subpackage added to handling/ and not to the list would be left out of the wheel."""
    import tomllib

    listed = set(tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    present = {".".join(path.parent.relative_to(ROOT).parts) for path in SOURCE.rglob("__init__.py")}
    assert present <= listed and listed - present == {"handling_analysis"}


@pytest.mark.parametrize("name", ["handling.trim.trim", "handling.trim.Trimmer", "handling.batch.batch_trim",
                                  "handling.simulate.simulate", "handling.VehicleModel", "handling.load_vehicle",
                                  "handling.sweep.read_results", "handling.cli.main"])
def test_the_documented_import_paths_keep_working(name):
    module, _, attribute = name.rpartition(".")
    assert callable(getattr(__import__(module, fromlist=[attribute]), attribute))
    assert sys.modules[module]


def test_the_command_line_and_the_package_import_no_plotting_tables_or_scipy():
    """SciPy, matplotlib and pyarrow are imported where they are used (a figure, a CSV or Parquet
    file, a spline or a root bracket), not by ``import handling`` or the command line's parser:
    each costs a command that needs none of them a tenth of a second or more (SciPy's interpolate
    0.3-0.7 s)."""
    import subprocess

    code = ("import sys, handling, handling.cli; "
            "print(sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'matplotlib', 'pyarrow', 'dask', 'tqdm'}))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]", out
