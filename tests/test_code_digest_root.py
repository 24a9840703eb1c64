"""The code digest of a rule covers the package modules its script imports (regression:
after the move of provenance.py into core/ the package root pointed at core/, so no module
of identification/ etc. entered any digest and edits there reran nothing)."""

from __future__ import annotations

from pathlib import Path

from smpvisco.core import provenance

ROOT = Path(__file__).resolve().parents[1]


def test_package_root_is_the_package():
    assert (provenance._package_root() / "identification" / "shift" / "time_domain.py").is_file()


def test_digest_changes_with_an_imported_module(tmp_path):
    script = ROOT / "scripts" / "shift_mastercurve.py"
    package = tmp_path / "smpvisco"
    for path in provenance._package_root().rglob("*.py"):
        target = package / path.relative_to(provenance._package_root())
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(path.read_text())
    before = provenance.code_digest(script, package_root=package)
    frequency = package / "identification" / "shift" / "frequency.py"
    frequency.write_text(frequency.read_text() + "\n# edited\n")
    assert provenance.code_digest(script, package_root=package) != before
