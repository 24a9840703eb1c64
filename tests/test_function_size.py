"""The developer guide's function-size rule for src/: no function longer than 80 lines and
none with more than 6 positional parameters (self/cls and keyword-only ones not counted).

Functions that broke the rule before it was checked are listed in ``NOT_YET_SPLIT``; the
list may only shrink: remove an entry with the change that splits the function.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "src" / "smpvisco"
MAX_LINES = 80
MAX_POSITIONAL = 6

NOT_YET_SPLIT: set[tuple[str, str]] = set()  # every function complies now


def function_sizes(path: Path):
    """(name, line, lines, positional parameters) of every function in ``path``."""
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            args = node.args
            positional = [a for a in args.posonlyargs + args.args if a.arg not in ("self", "cls")]
            yield node.name, node.lineno, node.end_lineno - node.lineno + 1, len(positional)


def offenders() -> dict:
    out = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = path.relative_to(PACKAGE).as_posix()
        for name, line, lines, positional in function_sizes(path):
            if lines > MAX_LINES or positional > MAX_POSITIONAL:
                out[(module, name)] = (
                    f"{module}:{line} {name}: {lines} lines, {positional} positional"
                )
    return out


def test_counting_follows_the_rule(tmp_path):
    source = tmp_path / "m.py"
    body = "\n".join(f"    x{i} = {i}" for i in range(79))
    source.write_text(
        "class C:\n    def m(self, a, b, c, d, e, f, *, g=1):\n        pass\n"
        f"def long(a):\n{body}\n"
    )
    sizes = {name: (lines, positional) for name, _, lines, positional in function_sizes(source)}
    assert sizes == {"m": (2, 6), "long": (80, 1)}


def test_no_new_long_functions_or_long_positional_lists():
    found = offenders()
    new = sorted(v for k, v in found.items() if k not in NOT_YET_SPLIT)
    assert not new, "split these or make their options keyword-only:\n" + "\n".join(new)


def test_the_allowlist_only_holds_functions_that_still_break_the_rule():
    # an entry whose function was split must go, so the list can only shrink
    stale = sorted(NOT_YET_SPLIT - set(offenders()))
    assert not stale, f"split already, remove from NOT_YET_SPLIT: {stale}"
