"""The house (docs/ARCHITECTURE.md): wings whose imports point one way, no import circle,
small files, few top-level modules, and fault kinds that only their own modules name.

The imports are read from the source (every ``import``, at the top of a module or inside a
function), so a circle hidden in a function is found too. Two conventions of Python are
not edges: a module's own packages (Python initialises them first, whatever the module
imports), and ``from pkg import sub`` for a submodule ``sub`` (an edge to ``pkg.sub``).
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "gear_vib_node"

# bottom to top: a module imports from its own wing and the wings before it, never after
WINGS = ("errors", "jit", "host", "schema", "dsp", "model", "contract", "config",
         "recording", "numerics", "measurement", "pages", "plots", "analysis", "runtime",
         "ros", "batch", "viewing", "studies", "cli", "reproduce", "__main__", "__init__")
MAX_LINES = 600
MAX_TOP_LEVEL = 6
TOOTH_FAULT_FILES = 2  # its own module and the registry that lists it


def _modules() -> dict[str, Path]:
    out = {}
    for path in PACKAGE.rglob("*.py"):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _resolve(name: str) -> str | None:
    """The module of the package that ``name`` (a module or a name in one) lives in."""
    while name and name not in MODULES:
        name = name.rpartition(".")[0]
    return name or None


def _imported(module: str, path: Path) -> set[str]:
    """Every module of the package that ``module`` imports, anywhere in its source."""
    tree = ast.parse(path.read_text())
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join(up + ([node.module] if node.module else []))
            subs = [f"{base}.{a.name}" for a in node.names]
            found.update(s for s in subs if s in MODULES)
            if any(s not in MODULES for s in subs):
                found.add(base)
    out = set()
    for name in found:
        target = _resolve(name) if name.startswith("gear_vib_node") else None
        if target and target != module and not module.startswith(target + "."):
            out.add(target)
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the package's modules it imports."""
    return {m: _imported(m, p) for m, p in MODULES.items()}


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                found.append(sorted(comp))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def wing(module: str) -> str:
    """gear_vib_node.model.faults.crack -> model; the package itself -> __init__."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_the_walker_sees_imports_inside_functions():
    """The walk finds a function-level import: otherwise the test below could not fail."""
    graph = import_graph()
    # cli/simulate.py imports the offline runner inside cmd_simulate only
    assert "gear_vib_node.runtime.offline" in graph["gear_vib_node.cli.simulate"]
    assert cycles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [["a", "b", "c"]]


def test_no_import_circle():
    found = cycles(import_graph())
    assert not found, "import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_imports_point_down_the_wings():
    graph = import_graph()
    assert {wing(m) for m in graph} <= set(WINGS), (
        f"wings not in WINGS: {sorted({wing(m) for m in graph} - set(WINGS))}")
    upward = [f"{a} -> {b}" for a, targets in sorted(graph.items()) for b in sorted(targets)
              if WINGS.index(wing(b)) > WINGS.index(wing(a))]
    assert not upward, "imports up the wings:\n" + "\n".join(upward)


def test_architecture_lists_the_wings_in_order():
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text()
    block = re.search(r"<!-- wings:begin -->(.*?)<!-- wings:end -->", text, re.S)
    assert block, "docs/ARCHITECTURE.md: no wings block"
    named = re.findall(r"^\| `(\w+)/` \|", block.group(1), re.M)
    packages = [w for w in WINGS if (PACKAGE / w).is_dir()]
    assert named == packages, f"docs/ARCHITECTURE.md lists {named}, the package {packages}"


@pytest.mark.parametrize("folder", ["gear_vib_node", "bench"])
def test_no_file_over_the_limit(folder):
    long = {str(p.relative_to(ROOT)): n for p in (ROOT / folder).rglob("*.py")
            if (n := len(p.read_text().splitlines())) > MAX_LINES}
    assert not long, f"over {MAX_LINES} lines: {long}"


def test_few_modules_at_the_top():
    top = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert len(top) <= MAX_TOP_LEVEL, top


def _code_words(path: Path) -> set[str]:
    """The words of a module's code: names, attributes, arguments and strings that are
    not docstrings, split at anything but letters and digits (``fault.crack_depth_mm`` ->
    fault, crack, depth, mm). Comments, docstrings and a kind's ``DOC`` (its section of
    docs/FAULTS.md) are prose and may speak of any kind."""
    tree = ast.parse(path.read_text())
    docstrings = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docstrings.add(id(body[0].value))
        if (isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant)
                and isinstance(node.value.value, str)):
            docstrings.add(id(node.value))  # attribute docstrings after an assignment
        if (isinstance(node, ast.Assign) and isinstance(node.value, ast.Constant)
                and any(isinstance(t, ast.Name) and t.id == "DOC" for t in node.targets)):
            docstrings.add(id(node.value))  # a kind's section of docs/FAULTS.md: prose
    texts = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Name):
            texts.append(node.id)
        elif isinstance(node, ast.Attribute):
            texts.append(node.attr)
        elif isinstance(node, (ast.FunctionDef, ast.ClassDef, ast.AsyncFunctionDef)):
            texts.append(node.name)
        elif isinstance(node, ast.arg):
            texts.append(node.arg)
        elif isinstance(node, ast.alias):
            texts.append(node.asname or node.name)
        elif (isinstance(node, ast.Constant) and isinstance(node.value, str)
              and id(node) not in docstrings):
            texts.append(node.value)
    return {w.lower() for t in texts for w in re.split(r"[^A-Za-z0-9]+", t) if w}


def test_each_tooth_fault_kind_is_named_in_two_files_at_most():
    """Outside the studies (which draw the docs' figures of particular faults), a tooth
    fault's name is in its own module and the registry's list, nowhere else."""
    from gear_vib_node.model import faults

    words = {p: _code_words(p) for m, p in MODULES.items() if wing(m) != "studies"}
    for kind in faults.TOOTH_KINDS:
        naming = sorted(str(p.relative_to(ROOT)) for p, w in words.items() if kind.name in w)
        assert len(naming) <= TOOTH_FAULT_FILES, f"{kind.name} is named in {naming}"
        assert any(p.endswith(f"faults/{kind.name}.py") for p in naming)


def test_the_kind_check_sees_a_named_kind(tmp_path):
    """The word test catches a key in a string and a name in code, not a comment."""
    src = tmp_path / "m.py"
    src.write_text('"""A crack."""\n# a spall\nx = params["fault.pitting_area"]\nwear = 1\n'
                   'DOC = "breakage"\n')
    assert {"pitting", "wear"} <= _code_words(src)
    assert not {"crack", "spall", "breakage"} & _code_words(src)
