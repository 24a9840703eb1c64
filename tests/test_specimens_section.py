"""The side-by-side claims table of two specimens (smpvisco.reporting.specimens_section)."""

from __future__ import annotations

import json
from pathlib import Path

import yaml

from smpvisco.analysis.claims import verdicts as claims
from smpvisco.reporting import specimens_section as section

ROOT = Path(__file__).resolve().parents[1]
CONFIG = yaml.safe_load((ROOT / "config.yaml").read_text())


def write_run(workdir: Path, G_eq: float, kappa: float, onset: float, end: float) -> None:
    """A run directory holding only the identification metrics the claims 1-3 read."""
    files = {
        "prony": {"G_eq": G_eq, "kappa": kappa},
        "dma": {"transition": {"onset_C": onset, "end_C": end, "end_rule": "crossing"}},
    }
    for name, content in files.items():
        path = workdir / section.RUN_FILES[name]
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(content))


def test_gap_change_per_number():
    assert section.gap_change(
        "onset +4.7 degC, end -13.4 degC", "onset +0.5 degC, end -14.0 degC"
    ) == ("4.7 -> 0.5 (closer); 13.4 -> 14 (farther)")
    assert section.gap_change("–", "+1.0 %") == "–"
    # claim 4's gap holds settings, not gaps: no pair of meaningless equal numbers
    text = "ordered; steps 41.6 / 17.8 degC (need >= 8.75); middle 73.9 degC"
    assert section.gap_change(text, text.replace("41.6", "40.2")) == "–"


def test_side_by_side_judges_each_run_as_its_report(tmp_path):
    write_run(tmp_path / "old", 0.0876, 735.3, 54.7, 126.6)
    write_run(tmp_path / "new", 0.0871, 744.0, 50.5, 139.0)
    runs = {
        name: section.claim_rows(section.run_metrics(tmp_path / name), CONFIG)
        for name in ("old", "new")
    }
    # the verdicts are the report's own (claims.claim3_transition_span on the same metrics)
    own = claims.claim3_transition_span(
        json.loads((tmp_path / "new" / section.RUN_FILES["dma"]).read_text()), CONFIG["paper"]
    )
    assert runs["new"]["3"]["verdict"] == own.verdict == claims.REPRODUCED
    assert runs["old"]["3"]["verdict"] == claims.PARTLY
    rows, columns = section.side_by_side(runs)
    row3 = next(r for r in rows if r["claim"].startswith("3:"))
    assert row3["gap old -> new"] == "4.7 -> 0.5 (closer); 13.4 -> 1 (closer)"
    # no bands in these runs, and the strip and membrane claims are not computed
    assert row3["new: 95 % band"] == "no band"
    assert next(r for r in rows if r["claim"].startswith("8:"))["new: verdict"] == claims.MISSING
    text = section.markdown(rows, columns)
    assert text.count("\n") == len(rows) + 2 and "| 3: " in text


def test_comparison_section_puts_the_other_runs_first(tmp_path):
    write_run(tmp_path / "old", 0.0876, 735.3, 54.7, 126.6)
    write_run(tmp_path / "new", 0.0871, 744.0, 50.5, 139.0)
    own = section.run_metrics(tmp_path / "new")
    compare = [{"name": "old", "workdir": str(tmp_path / "old")}]
    text = section.comparison_section(compare, "new", own, CONFIG)
    assert "old: measured" in text and "gap old -&gt; new" in text
    assert text.index("old: verdict") < text.index("new: verdict")
    missing = [{"name": "old", "workdir": str(tmp_path / "nowhere")}]
    assert "no finished run" in section.comparison_section(missing, "new", own, CONFIG)
