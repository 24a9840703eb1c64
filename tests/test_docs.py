"""The repository is complete on its own: no tracked file points outside it, and every
repository path or ``smpvisco`` name that a doc, docstring or comment mentions exists."""

from __future__ import annotations

import importlib
import re
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
# Notes that lived outside the repository once; their content is in docs/ now.
OUTSIDE = re.compile(
    r"\.\./shared|shared/(notes|paper)|reading-the-paper|closing note|layout contract"
    r"|design\.md|/work/",
    re.IGNORECASE,
)
# a path inside the repository: a top-level folder, then a file with an extension
REPO_PATH = re.compile(
    r"(?<![\w./-])((?:src|scripts|tests|benchmarks|workflow|data|docs|reports)/[\w./-]*\w\.(?:py|md|yaml|smk|rst|csv|json))"
)
MARKDOWN = re.compile(r"(?<![\w/.-])([\w-]+(?:/[\w-]+)*\.md)\b")
# a package name; not a file name (smpvisco.yaml) and not a glob (atomic_write_*)
DOTTED = re.compile(r"(?<![\w./-])(smpvisco(?:\.\w+)+)(?![\w*])")
FILE_SUFFIXES = ("yaml", "py", "md", "json")
GENERATED = ("results/", "reports/figures", "reports/tolerances", "reports/report", "logs/")
# builds a throw-away package tree of its own to test the import scanner
FAKE_PACKAGE = ("tests/test_provenance.py",)


def tracked_text_files() -> list[Path]:
    names = subprocess.run(
        ["git", "ls-files"], cwd=REPO, capture_output=True, text=True, check=True
    ).stdout.split()
    out = []
    for name in names:
        # the raw data and this file (which spells the forbidden patterns) are not prose
        if name.startswith("data/raw/") or name == "tests/test_docs.py":
            continue
        path = REPO / name
        try:
            path.read_text()
        except (UnicodeDecodeError, FileNotFoundError):
            continue
        out.append(path)
    return out


FILES = tracked_text_files()


def _exists(ref: str, where: Path) -> bool:
    return (REPO / ref).exists() or (where.parent / ref).exists()


def _resolves(name: str) -> bool:
    """``smpvisco.a.b.c``: the longest importable module prefix, then attributes."""
    parts = name.split(".")
    for cut in range(len(parts), 1, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ImportError:
            continue
        for attr in parts[cut:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_files_are_found():
    assert len(FILES) > 50 and REPO / "docs" / "method.md" in FILES


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(REPO)))
def test_no_reference_outside_the_repository(path):
    hits = [m.group(0) for m in OUTSIDE.finditer(path.read_text())]
    assert not hits, f"{path.relative_to(REPO)} points outside the repository: {hits}"


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(REPO)))
def test_mentioned_files_exist(path):
    text = path.read_text()
    refs = {m.group(1) for m in REPO_PATH.finditer(text)} | {
        m.group(1) for m in MARKDOWN.finditer(text)
    }
    missing = sorted(
        r for r in refs if not r.startswith(GENERATED) and "*" not in r and not _exists(r, path)
    )
    assert not missing, f"{path.relative_to(REPO)} mentions files that do not exist: {missing}"


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(REPO)))
def test_mentioned_package_names_exist(path):
    if str(path.relative_to(REPO)) in FAKE_PACKAGE:
        return
    names = {m.group(1) for m in DOTTED.finditer(path.read_text())}
    # one-letter parts are placeholders of examples (``smpvisco.x.y``)
    names = {n for n in names if min(len(part) for part in n.split(".")) > 1}
    names = {n for n in names if n.rsplit(".", 1)[1] not in FILE_SUFFIXES}
    missing = sorted(n for n in names if not _resolves(n))
    assert not missing, f"{path.relative_to(REPO)} names what the package lacks: {missing}"


def test_readme_is_short_and_links_every_docs_page():
    """The README says what the project is, the two commands and the shortest own-data
    config; the details live on the docs pages, each linked from the README and the index."""
    readme = (REPO / "README.md").read_text()
    assert len(readme.split()) <= 1200, "README.md grew: move details to a docs/ page"
    index = (REPO / "docs" / "index.md").read_text()
    for page in sorted((REPO / "docs").glob("*.md")):
        if page.name != "index.md":
            assert f"](docs/{page.name})" in readme, f"README.md does not link docs/{page.name}"
            assert f"]({page.name})" in index, f"docs/index.md does not link {page.name}"
