"""The package's shape: layers as folders, imports only downwards, empty ``__init__`` files.

A rule's code digest covers every module its script imports; these rules keep that set
narrow (a plot edit must not rerun a simulation) and the layout readable from its folders.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "smpvisco"

# Lower number = lower layer. A module may import its own folder and any lower layer;
# layers of equal rank (fe, synthetic) may not import each other.
LAYERS = {
    "core": 0,
    "identification": 1,
    "mechanics": 2,
    "fe": 3,
    "synthetic": 3,
    "analysis": 4,
    "reporting": 5,
}


def modules():
    return sorted(p for p in PACKAGE.rglob("*.py") if p.name != "__init__.py")


def folder_of(path: Path) -> str:
    return path.relative_to(PACKAGE).parts[0]


def imported_folders(path: Path) -> set[str]:
    folders = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        for name in names:
            parts = name.split(".")
            if parts[0] == "smpvisco" and len(parts) > 1:
                folders.add(parts[1])
    return folders


def test_every_module_lives_in_a_layer_folder():
    stray = [p.relative_to(PACKAGE) for p in modules() if folder_of(p) not in LAYERS]
    assert not stray, f"modules outside the layer folders {sorted(LAYERS)}: {stray}"


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_imports_go_down_the_layers(path):
    own = folder_of(path)
    upward = {f for f in imported_folders(path) if f != own and LAYERS.get(f, 99) >= LAYERS[own]}
    assert not upward, f"{path.relative_to(PACKAGE)} ({own}) imports from {sorted(upward)}"


def test_init_files_are_empty():
    # An __init__ with code would join every digest of its folder's modules.
    filled = [p.relative_to(PACKAGE) for p in PACKAGE.rglob("__init__.py") if p.read_text()]
    assert not filled, filled


def test_the_layer_test_sees_a_violation(tmp_path):
    upward = tmp_path / "bad.py"
    upward.write_text("from smpvisco.reporting.plotting import fig\n")
    assert imported_folders(upward) == {"reporting"}


def imported_modules(path: Path, *, local_only: bool = False) -> set[str]:
    """Names ``smpvisco.x.y`` of the package's modules that ``path`` imports (``from
    smpvisco.x import y`` names ``smpvisco.x.y`` when y is a module). With ``local_only``:
    only the imports inside a function or class body."""
    tree = ast.parse(path.read_text())
    nodes = ast.walk(tree)
    if local_only:
        top = set(tree.body)
        nodes = (n for n in ast.walk(tree) if n not in top)
    names = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names.update(a.name for a in node.names if a.name.split(".")[0] == "smpvisco")
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            if node.module.split(".")[0] != "smpvisco":
                continue
            for a in node.names:
                dotted = f"{node.module}.{a.name}"
                names.add(dotted if module_path(dotted).is_file() else node.module)
    return {n for n in names if module_path(n).is_file()}


def module_path(dotted: str) -> Path:
    return PACKAGE.joinpath(*dotted.split(".")[1:]).with_suffix(".py")


def module_name(path: Path) -> str:
    return ".".join(("smpvisco", *path.relative_to(PACKAGE).with_suffix("").parts))


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_no_function_local_imports_of_the_package(path):
    # A local import hides a dependency from the reader and can hide an import cycle.
    local = imported_modules(path, local_only=True)
    assert not local, f"{path.relative_to(PACKAGE)} imports inside a function: {sorted(local)}"


def import_graph(paths) -> dict[str, set[str]]:
    """Module -> the package modules it imports (anywhere in its body)."""
    return {module_name(p): imported_modules(p) for p in paths}


def import_cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (or a self-import):
    each is a set of modules that import each other, directly or through others."""
    index, low, stack, on_stack, out = {}, {}, [], set(), []

    def visit(node):
        index[node] = low[node] = len(index)
        stack.append(node)
        on_stack.add(node)
        for succ in sorted(graph.get(node, ())):
            if succ not in index:
                visit(succ)
                low[node] = min(low[node], low[succ])
            elif succ in on_stack:
                low[node] = min(low[node], index[succ])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1 or node in graph.get(node, ()):
                out.append(sorted(component))

    for node in sorted(graph):
        if node not in index:
            visit(node)
    return out


def test_no_import_cycles_between_modules():
    cycles = import_cycles(import_graph(modules()))
    assert not cycles, f"modules that import each other: {cycles}"


MAX_LINES = 500


def too_long(path: Path) -> bool:
    """Over MAX_LINES lines without a line starting "Length:" in the module docstring
    (which says why the module is one idea nonetheless)."""
    text = path.read_text()
    if len(text.splitlines()) <= MAX_LINES:
        return False
    doc = ast.get_docstring(ast.parse(text)) or ""
    return not any(line.strip().startswith("Length:") for line in doc.splitlines())


@pytest.mark.parametrize("path", modules(), ids=lambda p: str(p.relative_to(PACKAGE)))
def test_modules_are_short_or_say_why(path):
    assert not too_long(path), (
        f"{path.relative_to(PACKAGE)} has over {MAX_LINES} lines and no 'Length:' line in its "
        "docstring saying why"
    )


def test_the_local_import_test_sees_one(tmp_path):
    module = tmp_path / "bad.py"
    module.write_text(
        "from smpvisco.core import errors\n\n\ndef f():\n"
        "    from smpvisco.core.io import atomic_path\n    return atomic_path\n"
    )
    assert imported_modules(module, local_only=True) == {"smpvisco.core.io"}
    assert imported_modules(module) == {"smpvisco.core.errors", "smpvisco.core.io"}


def test_the_cycle_test_sees_a_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}, "e": {"e"}}
    assert import_cycles(graph) == [["a", "b", "c"], ["e"]]
    assert import_cycles({"a": {"b"}, "b": set()}) == []


def test_the_length_test_sees_a_long_module(tmp_path):
    body = "x = 1\n" * MAX_LINES
    long = tmp_path / "long.py"
    long.write_text('"""One idea."""\n' + body)
    assert too_long(long)
    long.write_text('"""One idea.\n\nLength: one table of constants.\n"""\n' + body)
    assert not too_long(long)
    short = tmp_path / "short.py"
    short.write_text('"""One idea."""\n' + "x = 1\n" * (MAX_LINES - 1))
    assert not too_long(short)
