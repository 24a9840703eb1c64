"""The paper's claims on two specimens side by side: paper, each run's value, band, verdict.

Each run is a finished workflow working directory (``snakemake --directory``). Its claims
are judged exactly as its own report judges them: the report's verdicts
(``report.all_verdicts``) and band checks (``uncertainty_section.claim_band_checks``) on the
metrics files the report reads, with the run's own config (its ``paper`` values, its
``recovery.dual_measure``). The table puts, per claim, the paper's value, then per run the
measured value, the 95 % band (the total band where the run has one), the verdict and
the gap; the last column says how each gap changed from the first run to the second.

``python -m smpvisco.reporting.specimens_section --run NAME:DIR[:OVERLAY] ...`` writes the
table as Markdown (``--markdown``) and as an HTML section (``--html``).
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path

import yaml

from smpvisco.reporting import html
from smpvisco.reporting.report import all_verdicts
from smpvisco.reporting.report_inputs import ReportInputs
from smpvisco.reporting.uncertainty_section import claim_band_checks

# The metrics the report reads, by the names build_report gives them, under a run's
# working directory (workflow/rules/*.smk); absent files are absent stages.
RUN_FILES = {
    "mastercurve": "results/mastercurve/metrics.json",
    "prony": "results/prony/metrics.json",
    "dma": "results/dma_sweep/metrics.json",
    "truth": "results/evaluation/identification_vs_truth.json",
    "recovery_claims": "results/recovery/claims.json",
    "membrane": "results/membrane/metrics.json",
    "uncertainty": "results/uncertainty/metrics.json",
    "strip_uncertainty": "results/uncertainty/strip_metrics.json",
    "membrane_bands": "results/uncertainty/membrane_bands.json",
}
BAND_PCT = 95


def run_metrics(workdir) -> dict:
    """The report's metrics of the run in ``workdir`` (only the files that exist)."""
    out = {}
    for name, relative in RUN_FILES.items():
        path = Path(workdir) / relative
        if path.exists():
            out[name] = json.loads(path.read_text())
    return out


def _band_text(checks) -> str:
    parts = []
    for c in checks:
        interval = c.intervals.get(BAND_PCT)
        if interval is None:
            continue
        lo, hi = interval
        parts.append(f"{c.quantity}: {html.format_value(lo)}-{html.format_value(hi)}")
    return "; ".join(parts) or "no band"


def claim_rows(metrics: dict, config: dict) -> dict[str, dict]:
    """Per claim label: paper, measured, gap, verdict and the 95 % band text of one run."""
    inputs = ReportInputs(config=config, metrics={k: v for k, v in metrics.items() if v})
    checks = claim_band_checks(inputs.metrics, config) or []
    rows = {}
    for v in all_verdicts(inputs):
        own = [c for c in checks if c.label == v.label]
        rows[v.label] = {
            "claim": v.claim,
            "paper": v.paper,
            "measured": v.measured,
            "gap": v.gap,
            "verdict": v.verdict,
            "band": _band_text(own),
        }
    return rows


# A gap's numbers are written with their sign (claims.verdicts: "+4.7 degC", "-1.2 %"); the
# unsigned numbers of a gap text are settings or counts (claim 4's "need >= 8.75"), no gap.
_NUMBER = re.compile(r"(?<![\w.])[-+]\d+(?:\.\d+)?")


def gap_change(old: str, new: str) -> str:
    """How each signed number of a gap text moved: ``|old| -> |new|`` per number,
    closer/farther; "–" where the gap is not numeric (claims 4-6: order, steps, counts)."""
    a, b = _NUMBER.findall(old or ""), _NUMBER.findall(new or "")
    if not a or len(a) != len(b):
        return "–"
    parts = []
    for x, y in zip(a, b, strict=True):
        x, y = abs(float(x)), abs(float(y))
        word = "closer" if y < x else "farther" if y > x else "same"
        parts.append(f"{x:g} -> {y:g} ({word})")
    return "; ".join(parts)


def side_by_side(runs: dict[str, dict[str, dict]]) -> tuple[list[dict], list[str]]:
    """Rows and columns of the table: the claims of the first run, in its order.

    Parameters
    ----------
    runs : dict
        Run name -> :func:`claim_rows`, two or more, the first the reference.

    Returns
    -------
    (list of dict, list of str)
    """
    names = list(runs)
    first = runs[names[0]]
    columns = ["claim", "paper"]
    for name in names:
        columns += [f"{name}: measured", f"{name}: {BAND_PCT} % band", f"{name}: verdict"]
        columns += [f"{name}: gap"]
    columns.append(f"gap {names[0]} -> {names[-1]}")
    rows = []
    for label, row in first.items():
        out = {"claim": f"{label}: {row['claim']}", "paper": row["paper"]}
        for name in names:
            r = runs[name].get(label, {})
            out[f"{name}: measured"] = r.get("measured", "–")
            out[f"{name}: {BAND_PCT} % band"] = r.get("band", "–")
            out[f"{name}: verdict"] = r.get("verdict", "–")
            out[f"{name}: gap"] = r.get("gap", "–")
        out[columns[-1]] = gap_change(row.get("gap"), runs[names[-1]].get(label, {}).get("gap"))
        rows.append(out)
    return rows, columns


def markdown(rows: list[dict], columns: list[str]) -> str:
    """The table as Markdown (``|`` inside a cell escaped)."""

    def cell(value) -> str:
        return str(value).replace("|", "\\|").replace("\n", " ")

    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(cell(r.get(c, "")) for c in columns) + " |" for r in rows]
    return "\n".join(lines) + "\n"


def specimens_section(rows: list[dict], columns: list[str]) -> str:
    """The HTML section of the report (a table and what it compares)."""
    return html.note(
        "The paper's claims on both virtual specimens, each judged by its own run as its "
        "report judges them; the last column: each number of the gap, first run -> last."
    ) + html.table(rows, columns)


def comparison_section(compare_with: list[dict], own_name: str, metrics: dict, config) -> str:
    """The report's section for ``report.compare_with``: each listed run (judged with this
    run's config: the same paper layer) first, this run last.

    Parameters
    ----------
    compare_with : list of dict
        ``name`` and ``workdir`` of each other run.
    own_name : str
        This run's name in the table.
    metrics : dict
        This run's metrics by stage (the report's).
    config : dict
        This run's config.

    Returns
    -------
    str
    """
    runs = {}
    for other in compare_with:
        workdir = Path(other["workdir"])
        if not (workdir / RUN_FILES["prony"]).exists():
            return html.note(f"run {other['name']!r}: no finished run in {workdir}")
        runs[other["name"]] = claim_rows(run_metrics(workdir), config)
    runs[own_name] = claim_rows(metrics, config)
    return specimens_section(*side_by_side(runs))


def _run_config(config_path, overlay) -> dict:
    config = yaml.safe_load(Path(config_path).read_text())
    if overlay:
        _merge(config, yaml.safe_load(Path(overlay).read_text()))
    return config


def _merge(base: dict, overlay: dict) -> None:
    """Snakemake's --configfile merge: nested dicts merged, everything else replaced."""
    for key, value in overlay.items():
        if isinstance(value, dict) and isinstance(base.get(key), dict):
            _merge(base[key], value)
        else:
            base[key] = value


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(
        prog="python -m smpvisco.reporting.specimens_section",
        description="The paper's claims of two or more runs side by side.",
    )
    parser.add_argument(
        "--run",
        action="append",
        required=True,
        help="NAME:DIR[:OVERLAY], the first run is the reference (e.g. old:runs/old)",
    )
    parser.add_argument("--config", default="config.yaml")
    parser.add_argument("--markdown", default=None)
    parser.add_argument("--html", default=None)
    args = parser.parse_args(argv)
    runs = {}
    for spec in args.run:
        name, workdir, *overlay = spec.split(":")
        config = _run_config(args.config, overlay[0] if overlay else None)
        runs[name] = claim_rows(run_metrics(workdir), config)
    rows, columns = side_by_side(runs)
    text = markdown(rows, columns)
    if args.markdown:
        Path(args.markdown).write_text(text)
    if args.html:
        Path(args.html).write_text(specimens_section(rows, columns))
    print(text)


if __name__ == "__main__":
    main()
