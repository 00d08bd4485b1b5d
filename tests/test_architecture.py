"""The package's shape (issue 9): no import cycle among ``coverage_ctrl`` modules, no function
over 80 lines, and every argument of the public API documented (in the style of
python-control's ``docstrings_test.py``)."""

from __future__ import annotations

import ast
import importlib
import inspect
import re
from pathlib import Path

import pytest

import coverage_ctrl

PACKAGE = Path(coverage_ctrl.__file__).resolve().parent
MAX_FUNCTION_LINES = 80


def _modules() -> dict[str, tuple[Path, bool]]:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        is_pkg = parts[-1] == "__init__"
        out[".".join(parts[:-1] if is_pkg else parts)] = (path, is_pkg)
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the ``coverage_ctrl`` modules it imports anywhere: at the top, inside a function
    or under ``if TYPE_CHECKING`` (a type-only import is a dependency too)."""
    mods = _modules()
    graph: dict[str, set[str]] = {}
    for name, (path, is_pkg) in mods.items():
        pkg = name if is_pkg else name.rsplit(".", 1)[0]
        deps: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                deps.update(a.name for a in node.names if a.name.startswith("coverage_ctrl"))
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = pkg.split(".")[:len(pkg.split(".")) - (node.level - 1)]
                    mod = ".".join(base + ([node.module] if node.module else []))
                else:
                    mod = node.module or ""
                if mod.startswith("coverage_ctrl"):
                    # "from . import scenarios" imports the module scenarios, not just the package
                    deps.update(f"{mod}.{a.name}" if f"{mod}.{a.name}" in mods else mod for a in node.names)
        graph[name] = {d for d in deps if d in mods and d != name}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as a list of nodes (first == last), or None."""
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    stack: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        stack.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                return [*stack[stack.index(w):], w]
            if w not in state and (found := visit(w)):
                return found
        stack.pop()
        state[v] = 2
        return None

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found
    return None


def test_find_cycle_finds_a_type_only_cycle_and_accepts_a_dag():
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": set()}) is None
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}}) == ["a", "b", "c", "a"]


def test_import_graph_sees_lazy_and_type_checking_imports(tmp_path):
    # the graph of the real package has the edges this session knows to exist
    graph = import_graph()
    assert "coverage_ctrl.control.problem" in graph["coverage_ctrl.simulation.run"]  # top-level
    assert "coverage_ctrl.analysis.audit" in graph["coverage_ctrl.apps.cli"]  # inside a function
    assert "coverage_ctrl.simulation.scenarios" in graph["coverage_ctrl.simulation.registry"]  # "from . import scenarios"


def test_no_import_cycle_among_package_modules():
    cycle = find_cycle(import_graph())
    assert cycle is None, f"import cycle: {' -> '.join(cycle)}"


#: The subpackages from the bottom up (``coverage_ctrl/__init__.py`` says why): a module may import
#: modules of its own subpackage and of those listed before it, never after.
LAYERS = ("_common", "geometry", "control", "simulation", "analysis", "verification", "paper", "apps")


def layer_of(module: str) -> int:
    """The index in :data:`LAYERS` of a package module's subpackage; the package itself and
    ``__main__`` sit above every layer."""
    parts = module.split(".")
    if len(parts) == 1 or parts[1] == "__main__":
        return len(LAYERS)
    if parts[1] not in LAYERS:
        raise AssertionError(f"{module} is in no layer: every module lives in one of {LAYERS}")
    return LAYERS.index(parts[1])


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Every import that points from a layer to one above it, as ``a -> b``."""
    return sorted(f"{a} -> {b}" for a, deps in graph.items() for b in deps if layer_of(b) > layer_of(a))


def test_upward_imports_finds_an_import_from_below():
    graph = {"coverage_ctrl.geometry.region": {"coverage_ctrl.control.blf"},
             "coverage_ctrl.control.blf": {"coverage_ctrl.geometry.region"}}
    assert upward_imports(graph) == ["coverage_ctrl.geometry.region -> coverage_ctrl.control.blf"]


def test_every_module_lives_in_a_layer_and_imports_point_down():
    graph = import_graph()
    for module in graph:
        layer_of(module)  # raises for a module outside the layers
    assert upward_imports(graph) == []


def test_the_package_has_no_flat_modules_left():
    # subpackages by concern: only the package's __init__ and __main__ sit at the top
    flat = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert flat == ["__init__.py", "__main__.py"], flat


def _long_tuple_returns(tree: ast.AST, limit: int = 4) -> list[int]:
    """Lines of ``return`` statements whose value is a tuple literal of more than ``limit`` elements."""
    return [node.lineno for node in ast.walk(tree) if isinstance(node, ast.Return)
            and isinstance(node.value, ast.Tuple) and len(node.value.elts) > limit]


def test_long_tuple_returns_finds_one():
    tree = ast.parse("def f():\n    return 1, 2, 3, 4, 5\n\ndef g():\n    return 1, 2\n")
    assert _long_tuple_returns(tree) == [2]


def test_no_function_returns_a_tuple_of_more_than_four_values():
    # internal results of more than four fields are named types (NamedTuple or frozen dataclass)
    found = [f"{name}:{line}" for name, (path, _) in _modules().items()
             for line in _long_tuple_returns(ast.parse(path.read_text()))]
    assert not found, "tuple literals of more than four values returned at " + ", ".join(found)


def code_lines(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """A function's lines from ``def`` to its end, less its docstring (examples are not code)."""
    lines = node.end_lineno - node.lineno + 1
    first = node.body[0]
    if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
        lines -= first.end_lineno - first.lineno + 1
    return lines


def test_code_lines_leaves_out_the_docstring():
    tree = ast.parse('def f(x):\n    """Doc.\n\n    More.\n    """\n    y = x\n    return y\n')
    assert code_lines(tree.body[0]) == 3


def test_no_function_over_80_lines():
    long = []
    for name, (path, _) in _modules().items():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = code_lines(node)
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{name}.{node.name}: {lines} lines")
    assert not long, "functions over 80 lines (docstrings left out): " + "; ".join(long)


# --- docstrings: every argument of the public API is documented ----------------------------------

#: Modules whose ``__all__`` is checked, besides the package's own.
DOCUMENTED_MODULES = ("coverage_ctrl.control.problem", "coverage_ctrl.control.dynamics", "coverage_ctrl.simulation.run",
                      "coverage_ctrl.simulation.registry", "coverage_ctrl.apps.sweep", "coverage_ctrl.control.controllers")
_SECTION = re.compile(r"^\s*(Parameters|Attributes|Other Parameters)\s*\n\s*-{3,}\s*$", re.M)
_ENTRY = re.compile(r"^\s{0,8}(\*{0,2}[A-Za-z_][\w]*(?:\s*,\s*\*{0,2}[A-Za-z_][\w]*)*)\s*:", re.M)
_NEXT = re.compile(r"^\s*[A-Z][A-Za-z ]+\n\s*-{3,}\s*$", re.M)


def documented_names(doc: str | None) -> set[str]:
    """The names a numpydoc docstring documents in its Parameters / Attributes sections."""
    names: set[str] = set()
    if not doc:
        return names
    doc = inspect.cleandoc(doc)
    for m in _SECTION.finditer(doc):
        body = doc[m.end():]
        nxt = _NEXT.search(body)
        body = body[:nxt.start()] if nxt else body
        for entry in _ENTRY.finditer(body):
            names.update(n.strip().lstrip("*") for n in entry.group(1).split(","))
    return names


def test_documented_names_reads_numpydoc_sections():
    doc = """Summary.

    Parameters
    ----------
    a, b : float
        Two.
    c : int, optional
    **kwargs : dict

    Returns
    -------
    d : float
    """
    assert documented_names(doc) == {"a", "b", "c", "kwargs"}


def _public_callables():
    seen = set()
    sources = [coverage_ctrl] + [importlib.import_module(m) for m in DOCUMENTED_MODULES]
    for mod in sources:
        for name in mod.__all__:
            obj = getattr(mod, name)
            if id(obj) in seen or not (inspect.isclass(obj) or inspect.isfunction(obj)):
                continue
            seen.add(id(obj))
            yield f"{obj.__module__}.{obj.__qualname__}", obj


def _arguments(obj) -> list[str]:
    target = obj
    if inspect.isclass(obj):
        if getattr(obj, "_is_protocol", False) or ("__init__" not in vars(obj) and not hasattr(
                obj, "__dataclass_fields__")):
            return []
        target = obj.__init__
    try:
        sig = inspect.signature(target)
    except (TypeError, ValueError):
        return []
    return [p.name for p in sig.parameters.values() if p.name not in ("self", "cls") and not p.name.startswith("_")]


def _doc_of(obj) -> str:
    doc = obj.__doc__ or ""
    if inspect.isclass(obj) and "__init__" in vars(obj) and obj.__init__.__doc__:
        doc += "\n" + obj.__init__.__doc__
    return doc


@pytest.mark.parametrize("qualname,obj", list(_public_callables()), ids=lambda v: v if isinstance(v, str) else "")
def test_every_public_argument_is_documented(qualname, obj):
    missing = [a for a in _arguments(obj) if a not in documented_names(_doc_of(obj))]
    assert not missing, f"{qualname}: undocumented argument(s) {missing}"


def test_the_docstring_check_fails_on_an_undocumented_argument():
    def f(alpha: float, beta: int) -> None:
        """Summary.

        Parameters
        ----------
        alpha : float
            Documented.
        """

    assert [a for a in _arguments(f) if a not in documented_names(_doc_of(f))] == ["beta"]


def test_every_class_and_function_of_the_package_namespace_has_an_example():
    # the doctests run (pyproject's --doctest-modules); this checks that there is one to run
    import inspect

    import coverage_ctrl

    public = [n for n in coverage_ctrl.__all__ if inspect.isclass(getattr(coverage_ctrl, n))
              or inspect.isfunction(getattr(coverage_ctrl, n))]
    missing = [n for n in public if ">>>" not in (inspect.getdoc(getattr(coverage_ctrl, n)) or "")]
    assert len(public) > 30 and not missing, missing


def test_every_public_class_and_function_of_every_public_module_has_an_example():
    # issue 9: not only the package namespace; private modules (a leading underscore) are exempt
    import importlib
    import inspect
    import pkgutil

    import coverage_ctrl

    public, missing = 0, []
    for info in pkgutil.walk_packages(coverage_ctrl.__path__, "coverage_ctrl."):
        if info.name.endswith("__main__") or any(part.startswith("_") for part in info.name.split(".")[1:]):
            continue
        module = importlib.import_module(info.name)
        for name in getattr(module, "__all__", []):
            obj = getattr(module, name, None)
            if (inspect.isclass(obj) or inspect.isfunction(obj)) and obj.__module__ == info.name:
                public += 1
                if ">>>" not in (inspect.getdoc(obj) or ""):
                    missing.append(f"{info.name}.{name}")
    assert public > 200 and not missing, missing
