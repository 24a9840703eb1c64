"""The report's tables: recovered vs truth, the paper's claims, the tolerance checks, the
provenance of every artifact, and how to reproduce the run.
"""

from __future__ import annotations

from pathlib import Path

from smpvisco.analysis.claims import verdicts as claims_module
from smpvisco.reporting import html
from smpvisco.reporting.report_inputs import ReportInputs, dotted_value, fmt
from smpvisco.reporting.uncertainty_section import (
    with_band_columns,
)


def verdict_class(row) -> str:
    return {
        claims_module.REPRODUCED: "reproduced",
        claims_module.PARTLY: "partly",
        claims_module.NOT: "not",
    }.get(row.get("verdict"), "")


def truth_table(inputs: ReportInputs) -> str:
    truth = inputs.metrics.get("truth")
    if not truth:
        return html.note("No truth configured (evaluation.truth is null): real data.")
    rows = [
        {
            "quantity": "log10 a(T): max |recovered - truth| (absolute)",
            "value": dotted_value(truth, "shift.max_abs_absolute"),
            "note": "truth log10 a(T_ref) = "
            f"{fmt(dotted_value(truth, 'shift.truth_log10a_at_T_ref'))}",
        },
        {
            "quantity": "log10 a(T): RMS (offset at T_ref removed)",
            "value": dotted_value(truth, "shift.rms_relative"),
            "note": "",
        },
        {
            "quantity": "error / reported sigma, RMS",
            "value": dotted_value(truth, "shift.z_rms"),
            "note": "~1 when the uncertainty is honest",
        },
        {
            "quantity": "E_eq [MPa] vs truth E(t_max)",
            "value": dotted_value(truth, "modulus.E_eq"),
            "note": f"truth E(t_max) = {fmt(dotted_value(truth, 'modulus.truth_E_at_t_max'))}, "
            f"E_inf = {fmt(dotted_value(truth, 'modulus.truth_E_inf'))}",
        },
        {
            "quantity": "kappa [MPa]",
            "value": dotted_value(truth, "modulus.kappa"),
            "note": f"truth {fmt(dotted_value(truth, 'modulus.truth_kappa'))}",
        },
        {
            "quantity": "H(tau): max |dlog10 H|, Schwarzl-Staverman",
            "value": dotted_value(truth, "spectrum.ss_paper.max_abs_log10H"),
            "note": "interior",
        },
        {
            "quantity": "H(tau): max |dlog10 H|, NNLS",
            "value": dotted_value(truth, "spectrum.nnls.max_abs_log10H"),
            "note": "interior",
        },
        {
            "quantity": "discrete E(t): RMS log10 E vs truth",
            "value": dotted_value(truth, "modulus.prony_rms_log10E"),
            "note": "",
        },
        {
            "quantity": "E'(T): max relative error vs truth",
            "value": dotted_value(truth, "sweep.storage_max_rel_error"),
            "note": "noise-free truth",
        },
    ]
    return html.table(rows, ["quantity", "value", "note"])


def paper_table(verdicts, band_checks=None) -> str:
    rows, columns = with_band_columns(
        [v.as_row() for v in verdicts],
        ["number", "claim", "paper", "measured", "gap", "verdict", "note", "rule"],
        band_checks,
    )
    return html.table(rows, columns, verdict_class)


def tolerance_table(rows: list[dict]) -> str:
    if not rows:
        return html.note("Tolerance checks were not evaluated.")
    return html.table(
        rows,
        ["metric", "kind", "value", "target", "tolerance", "mode", "status", "reason", "why"],
        lambda r: "fail" if r.get("status", "FAIL") == "FAIL" else "",
    )


def provenance_table(records: list[dict]) -> str:
    rows = [
        {
            "rule": r.get("rule"),
            "outputs": ", ".join(
                f"{Path(p).name} ({d[:10]})" for p, d in sorted(r.get("outputs", {}).items())
            ),
            "inputs": len(r.get("inputs", {})),
            "version": r.get("project_version"),
            "finished": r.get("finished"),
        }
        for r in sorted(records, key=lambda r: r.get("rule", ""))
    ]
    return html.table(rows, ["rule", "outputs", "inputs", "version", "finished"])


def reproduce_section(config: dict) -> str:
    return (
        "<pre>make reproduce                     # full reproduction (creates .venv)\n"
        "make test                          # unit tests + end-to-end CI run\n"
        ".venv/bin/snakemake -j2 fig4       # one figure and only what it needs\n"
        ".venv/bin/snakemake -j2 check      # tolerance checks, non-zero exit on failure\n"
        ".venv/bin/snakemake -j2 --configfile my_specimen.yaml   # your own data</pre>"
        f"<p>This report: dataset <code>{html.escape(config['dataset']['name'])}</code>, "
        f"configuration <code>{html.escape(config['report']['configuration'])}</code>.</p>"
    )
