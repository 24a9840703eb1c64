"""docs/example_library.py runs as documented and gives a card and a recovery that make sense."""

import runpy
from pathlib import Path

import numpy as np
import pytest
import yaml

EXAMPLE = Path(__file__).resolve().parents[1] / "docs" / "example_library.py"


def test_example_runs_from_raw_segments_to_a_strip_simulation(capsys):
    out = runpy.run_path(str(EXAMPLE), run_name="example")["main"]()
    printed = capsys.readouterr().out
    for stage in ("ingest:", "shift:", "spectrum:", "card:", "tme_120:"):
        assert stage in printed
    assert "nan" not in printed.lower()  # every printed figure is a number
    card, metrics = out["card"], out["metrics"]
    # the staircase telescopes: E_eq + sum E_i = E_glassy to round-off
    assert card["E_eq"] + np.sum(card["E"]) == pytest.approx(card["E_glassy"], rel=1e-12)
    # the virtual specimen's truth makes the paper's rule give G_eq ~ 0.087 MPa
    # (docs/virtual-specimens.md); identification error of a few per cent at most
    paper = yaml.safe_load((EXAMPLE.parents[1] / "config.yaml").read_text())["paper"]
    assert card["G_eq"] == pytest.approx(paper["G_eq"], rel=0.03)
    assert metrics["T_recovery_10_C"] < metrics["T_recovery_50_C"] < 180.0
    assert metrics["recovery_final"] > 0.95  # free recovery to 180 degC is complete


def test_usage_library_snippet_runs():
    """The "As a library" block of docs/usage.md, executed as written."""
    usage = (EXAMPLE.parents[1] / "docs/usage.md").read_text()
    section = usage.split("## As a library", 1)[1]
    code = section.split("```python\n", 1)[1].split("```", 1)[0]
    namespace = {}
    exec(compile(code, "docs/usage.md", "exec"), namespace)  # noqa: S102
    frame = namespace["result"].frame
    assert frame["segment"].iloc[-1] == "recover"
    assert namespace["card"]["kappa"] > 0
