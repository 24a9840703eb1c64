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
