"""docs/method.md's table of N, RMS against the noise and roughness is the output of
benchmarks/n_choice_table.py, not typed by hand: the shipped config's rows are rebuilt."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]


def _table_module():
    spec = importlib.util.spec_from_file_location(
        "n_choice_table", ROOT / "benchmarks" / "n_choice_table.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_documented_rows_of_the_shipped_config_are_the_scripts():
    table = _table_module()
    rows = table.dataset_rows("config.yaml")
    assert [r["variant"] for r in rows] == ["target", "discrepancy", "gcv", "lcurve"]
    documented = (ROOT / "docs/method.md").read_text()
    for line in table.markdown(rows).splitlines()[2:]:
        assert line in documented, f"docs/method.md lacks the script's row {line!r}"
