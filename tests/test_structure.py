"""The package's structure: every module imports on its own (no other module of the package loaded), the import
graph between the package's modules (module-level and deferred imports alike) has no cycle, each
module imports only from its own layer or lower ones (LAYERS), and no module imports another
module's private name.  Each checker is also run on a made-up graph
that breaks its rule, so that a checker that finds nothing is seen to be able to find something."""

import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "psng"


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = sorted(module_name(p) for p in PACKAGE.rglob("*.py"))


def package_imports(path: Path) -> list[tuple[str, list[str]]]:
    """(imported psng module, names taken from it) of every import in ``path``, at any depth:
    ``from psng.a import b`` names module ``psng.a`` (or ``psng.a.b`` where that is a module)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names if a.name.startswith("psng")]
        elif isinstance(node, ast.ImportFrom):
            assert node.level == 0, f"{path}: relative import (the package uses absolute imports)"
            if node.module and node.module.startswith("psng"):
                for a in node.names:
                    sub = f"{node.module}.{a.name}"
                    out.append((sub, []) if sub in MODULES else (node.module, [a.name]))
    return out


def import_graph() -> dict[str, set[str]]:
    graph = {}
    for p in PACKAGE.rglob("*.py"):
        graph[module_name(p)] = {m for m, _ in package_imports(p) if m in MODULES and m != "psng"} - {module_name(p)}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first == last), or None (depth-first search)."""
    state, stack = {}, []

    def visit(node):
        state[node] = "open"
        stack.append(node)
        for nxt in sorted(graph.get(node, ())):
            if state.get(nxt) == "open":
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (found := visit(nxt)):
                return found
        state[node] = "done"
        stack.pop()
        return None

    for node in sorted(graph):
        if node not in state and (found := visit(node)):
            return found
    return None


def private_imports(imports: dict[str, list[tuple[str, list[str]]]]) -> list[str]:
    """``importer: module.name`` for every private name (a leading underscore, not a dunder)
    imported from another module; a compiled extension module (``_moments``) is a module, not a name."""
    return [
        f"{who}: {mod}.{name}"
        for who, pairs in imports.items()
        for mod, names in pairs
        for name in names
        if name.startswith("_") and not name.startswith("__") and mod != who and not compiled(mod, name)
    ]


def compiled(package: str, name: str) -> bool:
    """Whether ``package.name`` is a compiled extension module of the package (its C source)."""
    return (PACKAGE.parent.joinpath(*package.split("."), f"{name}.c")).exists()


def test_the_checkers_find_a_cycle_and_a_private_import_where_there_is_one():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert private_imports({"psng.x": [("psng.y", ["_hidden", "public"])]}) == ["psng.x: psng.y._hidden"]


def test_the_package_import_graph_has_no_cycle():
    graph = import_graph()
    assert len(graph) == len(MODULES) > 30
    cycle = find_cycle(graph)
    assert cycle is None, "import cycle: " + " -> ".join(cycle)


#: The layers of the package, lowest first (docs/architecture.md): a module imports only from its own
#: layer or lower ones.  Entry points (``__main__``) stand above every layer.  The plan of the Monte
#: Carlo (which jobs and files exist) is vocabulary, below the rest of psng.config.
LAYERS = (
    ("vocabulary", ("psng", "psng.labels", "psng.units", "psng.seeds", "psng.flatsky", "psng.paper", "psng.config.plan")),
    ("filters", ("psng.filters",)),
    ("io", ("psng.io", "psng.integrity")),
    ("theory", ("psng.theory",)),
    ("sky", ("psng.sky",)),
    ("simulation", ("psng.simulation",)),
    ("analysis", ("psng.analysis",)),
    ("sphere", ("psng.sphere",)),
    ("config", ("psng.config",)),
    ("outputs", ("psng.outputs",)),
)


def layer_of(module: str) -> int:
    """The index in :data:`LAYERS` of ``module`` (its longest matching prefix)."""
    best = None
    for i, (_, prefixes) in enumerate(LAYERS):
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and (best is None or len(prefix) > best[1]):
                best = (i, len(prefix))
    if best is None:
        raise KeyError(f"{module}: in no layer of LAYERS (add it)")
    return best[0]


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """``a -> b`` for every import of a higher layer's module ``b`` by ``a`` (entry points exempt)."""
    return sorted(
        f"{a} ({LAYERS[layer_of(a)][0]}) -> {b} ({LAYERS[layer_of(b)][0]})"
        for a, bs in graph.items()
        if not a.endswith("__main__")
        for b in bs
        if layer_of(b) > layer_of(a)
    )


def test_the_layer_check_finds_an_upward_import():
    assert upward_imports({"psng.filters.wavelets": {"psng.sky.spectra"}}) == ["psng.filters.wavelets (filters) -> psng.sky.spectra (sky)"]
    assert upward_imports({"psng.sky.spectra": {"psng.filters.wavelets"}, "psng.outputs.__main__": {"psng.outputs.x"}}) == []


def test_every_module_imports_only_its_own_layer_or_lower_ones():
    graph = import_graph()
    assert all(layer_of(m) >= 0 for m in graph)  # every module has a layer
    assert upward_imports(graph) == []


def test_no_module_imports_a_private_name_of_another():
    imports = {module_name(p): package_imports(p) for p in PACKAGE.rglob("*.py")}
    assert private_imports(imports) == []


#: Run in one fresh interpreter with arguments PACKAGE MODULE...: each module in turn imported with
#: no module of the package loaded (the package and its submodules are taken out of sys.modules
#: before each), so that a module that imports only after another was imported first fails as it
#: would alone; third-party packages stay loaded (they are the cost of a fresh interpreter per
#: module). Prints {module: its traceback, or ""} as JSON.
IMPORT_EACH_ALONE = """
import importlib, json, sys, traceback
package, result = sys.argv[1], {}
for module in sys.argv[2:]:
    for name in [n for n in sys.modules if n == package or n.startswith(package + ".")]:
        del sys.modules[name]
    try:
        importlib.import_module(module)
        result[module] = ""
    except BaseException:
        result[module] = traceback.format_exc()
print(json.dumps(result))
"""

IMPORTABLE = [m for m in MODULES if not m.endswith("__main__")]


@pytest.fixture(scope="module")
def imported_alone():
    """{module: "" or its traceback} of IMPORT_EACH_ALONE over every module but the entry points."""
    proc = subprocess.run([sys.executable, "-c", IMPORT_EACH_ALONE, "psng", *IMPORTABLE], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_importing_each_module_alone_finds_an_import_that_needs_another_first(tmp_path):
    """IMPORT_EACH_ALONE on a made-up package whose ``a`` uses a name that only an earlier import
    of ``b`` (by someone else) puts there: ``b`` then ``a`` passes in one interpreter that keeps its
    modules, and fails for ``a`` here, as ``python -c "import madeup.a"`` would."""
    pkg = tmp_path / "madeup"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "b.py").write_text("import madeup\nmadeup.shared = 1\n")
    (pkg / "a.py").write_text("import madeup\nx = madeup.shared\n")
    run = [sys.executable, "-c", IMPORT_EACH_ALONE, "madeup", "madeup.b", "madeup.a"]
    result = json.loads(subprocess.run(run, capture_output=True, text=True, cwd=tmp_path, check=True).stdout)
    assert result["madeup.b"] == "" and "AttributeError" in result["madeup.a"], result
    kept = subprocess.run([sys.executable, "-c", "import madeup.b, madeup.a"], capture_output=True, text=True, cwd=tmp_path)
    assert kept.returncode == 0, kept.stderr


@pytest.mark.parametrize("module", IMPORTABLE)
def test_every_module_imports_alone_in_a_fresh_interpreter(module, imported_alone):
    assert imported_alone[module] == "", imported_alone[module]
