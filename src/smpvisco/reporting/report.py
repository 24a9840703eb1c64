"""The final report: every figure of the paper beside ours, numbers, claims with verdicts.

``build_report(inputs)`` returns one self-contained HTML document (figures embedded). The
inputs are plain data already read from the workflow's artifacts
(:class:`smpvisco.reporting.report_inputs.ReportInputs`, filled by
``scripts/build_report.py``); a stage that was not run shows as "not computed". The
sections are built by the ``*_section`` modules and :mod:`smpvisco.reporting.figure_numbers`;
a new section is one more module and one more entry in :func:`build_report`.
"""

from __future__ import annotations

from pathlib import Path

from smpvisco.analysis.claims import verdicts as claims_module
from smpvisco.core.config_rules import has_paper_layer
from smpvisco.reporting import html
from smpvisco.reporting.consistency_section import consistency_section
from smpvisco.reporting.figure_numbers import (
    identification_numbers,
    membrane_numbers,
    recovery_numbers,
)
from smpvisco.reporting.mesh_convergence_section import mesh_convergence_sections
from smpvisco.reporting.reliability_lines import reliability_lines
from smpvisco.reporting.report_inputs import ReportInputs, fmt
from smpvisco.reporting.tables_section import (
    paper_table,
    provenance_table,
    reproduce_section,
    tolerance_table,
    truth_table,
    verdict_class,
)
from smpvisco.reporting.uncertainty_section import (
    claim_band_checks,
    uncertainty_section,
)

PAPER_FIGURES = {
    1: (
        "Fig. 1: master curve and discrete spectrum",
        "The relaxation segments (190 to 40 degC in 6 degC steps) shifted to T0 = 160 degC give "
        "a master curve without a clear rubbery plateau; a discrete model (eq. 3) built from the "
        "Schwarzl-Staverman spectrum (eq. 5-9) agrees well with it. The discrete G_i decrease "
        "only ~3 decades over ~1e24 s of relaxation times (Fig. 1b). G_eq = 0.087 MPa, "
        "kappa = 744.4 MPa.",
    ),
    2: (
        "Fig. 2: shift factor",
        "The shift factor is described by a cubic polynomial in T (eq. 10), which fits the "
        "experimental shift factors well.",
    ),
    3: (
        "Fig. 3: DMA temperature sweep",
        "E' and tan d at 1 Hz, 40-172 degC, predicted by eq. 11 agree quantitatively with the "
        "measurement across the glass transition; tan d shows the transition spans 50-140 degC.",
    ),
    4: (
        "Fig. 4: temperature memory",
        "The activation temperature of free recovery rises with the programming temperature "
        "(85 < 120 < 155 degC). At the end of cooling the distribution of non-equilibrium stresses "
        "over tau_i is narrower than the spectrum and peaks at smaller tau for lower Td.",
    ),
    5: (
        "Fig. 5: multi-stage recovery",
        "At each recovery temperature the specimen recovers partially, and recovery continues "
        "during each hold at a much reduced rate.",
    ),
    6: (
        "Fig. 6: dual programming",
        "The (155,85) and (120,85) curves coincide at first and separate at 80 degC; the "
        "(155,120) and (155,85) curves differ at first and merge at 130 degC.",
    ),
    7: (
        "Fig. 7: membrane unit cell",
        "A periodic unit cell of a membrane with circular holes, hexahedral elements with one "
        "element through the thickness.",
    ),
    8: (
        "Fig. 8: switchable pattern transformation",
        "Programmed at 160, 120 and 80 degC, the holes recover on heating: little change until "
        "70 degC, opening until ~85 degC, closing to ellipses of larger aspect ratio until "
        "~125 degC, reopening to circles, full recovery at 170 degC.",
    ),
}


def all_verdicts(inputs: ReportInputs) -> list[claims_module.Verdict]:
    """The verdicts on claims 1-8 from the run's metrics, sorted by claim number.

    Parameters
    ----------
    inputs : ReportInputs
        Metrics by stage and the configuration (its ``paper:`` values).

    Returns
    -------
    list of Verdict
    """
    m, paper = inputs.metrics, inputs.config.get("paper") or {}
    if not has_paper_layer(inputs.config):
        return []  # another material: no paper claims (config without a paper layer)
    verdicts = [
        claims_module.claim1_moduli(m.get("prony", {}), paper),
        claims_module.claim2_spectrum_span(m.get("prony", {}), paper),
        claims_module.claim3_transition_span(m.get("dma", {}), paper),
    ]
    measure = inputs.config.get("recovery", {}).get("dual_measure", "strain")
    verdicts += claims_module.recovery_claims(m.get("recovery_claims", {}), paper, measure)
    verdicts.append(claims_module.claim8_membrane(m.get("membrane", {}), paper))
    note = claims_module.circularity_note(m.get("truth") or {}, paper)
    return sorted(claims_module.with_circularity(verdicts, note), key=lambda v: v.number)


def _figure_section(number: int, inputs: ReportInputs, numbers: list[dict], verdicts) -> str:
    _, paper_says = PAPER_FIGURES[number]
    with_paper = has_paper_layer(inputs.config)
    parts = [f"<p><strong>The paper:</strong> {html.escape(paper_says)}</p>"] if with_paper else []
    path = inputs.figures.get(number)
    if path is not None and Path(path).is_file():
        parts.append(
            html.figure(
                path, f"Fig. {number} reproduced (dataset: {inputs.config['dataset']['name']})"
            )
        )
    else:
        parts.append(html.note(f"Fig. {number} was not produced in this run."))
    if numbers:
        columns = (
            ["quantity", "paper", "ours", "note"] if with_paper else ["quantity", "ours", "note"]
        )
        parts.append(html.table(numbers, columns))
    related = [v.as_row() for v in verdicts]
    if related:
        parts.append(
            html.table(
                related, ["number", "claim", "measured", "gap", "verdict", "note"], verdict_class
            )
        )
    return "".join(parts)


def paper_sequence(config: dict) -> list:
    """The paper's membrane recovery temperatures (onset, open, closed, complete).

    Parameters
    ----------
    config : dict
        The workflow configuration.

    Returns
    -------
    list
        Four temperatures, or four None when the config has none.
    """
    return list((config.get("paper") or {}).get("membrane_sequence_C") or [None] * 4)


def _summary(inputs: ReportInputs, verdicts) -> str:
    """What the data are, which run this is, and the verdicts by kind."""
    synthetic = inputs.metrics.get("truth") is not None
    intro = html.note(
        "The input data of this run are SYNTHETIC: a virtual specimen whose truth is written "
        "down in data/reference/. The paper's raw measurements are not public. Curves labelled "
        "'virtual' stand in for the paper's experiments."
        if synthetic
        else "No truth file is configured: the inputs are treated as measured data."
    )
    summary = html.table(
        [
            {"verdict": k, "claims": ", ".join(v.label for v in verdicts if v.verdict == k)}
            for k in (
                claims_module.REPRODUCED,
                claims_module.PARTLY,
                claims_module.NOT,
                claims_module.MISSING,
                claims_module.NOT_APPLICABLE,
            )
        ],
        ["verdict", "claims"],
    )
    if not has_paper_layer(inputs.config):
        summary = html.note(
            "No paper layer in this run's config (no paper: values): the paper's claims are "
            "not judged and its curves are not drawn."
        )
    belongs = (
        html.note(
            f"This report belongs to run {inputs.run}: the digest of every artifact it "
            "describes. results/manifest.json names the same run, and marks it stale when a "
            "later run of the workflow fails, so artifacts left from this run do not pass as "
            "the later run's."
        )
        if inputs.run
        else ""
    )
    warnings = "".join(html.note(f"Warning: {line}") for line in reliability_lines(inputs.metrics))
    return warnings + intro + belongs + _ranges(inputs) + summary + _checks_line(inputs.tolerances)


def _ranges(inputs: ReportInputs) -> str:
    """The temperatures, times and frequency this run covers (from its own artifacts)."""
    mc, dm, cfg = (inputs.metrics.get(k) or {} for k in ("mastercurve", "dma", "prony"))
    dma = inputs.config["dma"]
    rows = [
        {
            "range": "measured temperatures",
            "value": f"{fmt(mc.get('temperature_min_C'))} to "
            f"{fmt(mc.get('temperature_max_C'))} degC, {fmt(mc.get('n_segments'))} "
            f"segments or sweeps ({inputs.config['dataset']['format']})",
        },
        {"range": "reference temperature T_ref", "value": f"{fmt(mc.get('T_ref'))} degC"},
        {
            "range": "DMA sweep prediction (eq. 11)",
            "value": f"{fmt(dm.get('T_min'))} to {fmt(dm.get('T_max'))} degC at "
            f"{fmt(dma['frequency_hz'])} Hz"
            + ("" if dma.get("T_min") is not None else " (dma.T_min null: the measured range)"),
        },
        {
            "range": "relaxation times of the card",
            "value": f"{fmt(cfg.get('tau_min'))} to {fmt(cfg.get('tau_max'))} s, "
            f"N = {fmt(cfg.get('n_terms'))}",
        },
    ]
    return html.table(rows, ["range", "value"])


def _checks_line(rows: list[dict]) -> str:
    if not rows:
        return ""
    status = [r.get("status") for r in rows]
    applies = [r["metric"] for r in rows if r.get("status") != "not applicable"]
    return html.note(
        f"Tolerance checks that apply to this run ({len(applies)}): {', '.join(applies)}; "
        f"{status.count('pass')} pass, {status.count('FAIL')} fail, "
        f"{status.count('not applicable')} not applicable (listed with the reason below)."
    )


def build_report(inputs: ReportInputs) -> str:
    """The final report: every figure beside the paper's statement, numbers, verdicts,
    truth comparison, modelling choices, tolerance checks and provenance.

    Parameters
    ----------
    inputs : ReportInputs
        Plain data already read from the workflow's artifacts; a stage that was not run shows
        as "not computed".

    Returns
    -------
    str
        One self-contained HTML document (figures embedded as base64).
    """
    verdicts = all_verdicts(inputs)
    by_figure = {1: [1, 2], 2: [], 3: [3], 4: [4, 5], 5: [6], 6: [7], 7: [], 8: [8]}
    numbers = identification_numbers(inputs)
    numbers.update(recovery_numbers(inputs.metrics))
    numbers.update(
        membrane_numbers(
            {**inputs.metrics, "paper_membrane_sequence_C": paper_sequence(inputs.config)}
        )
    )
    with_paper = has_paper_layer(inputs.config)
    sections = [("Summary", _summary(inputs, verdicts))]
    for number, (title, _) in PAPER_FIGURES.items():
        if not with_paper and number not in inputs.figures:
            continue  # another material: only the figures this run made
        related = [v for v in verdicts if v.number in by_figure[number]]
        sections.append((title, _figure_section(number, inputs, numbers.get(number, []), related)))
    if with_paper:
        band_checks = claim_band_checks(inputs.metrics, inputs.config)
        sections.append(("Claims of the paper, one by one", paper_table(verdicts, band_checks)))
    if inputs.metrics.get("consistency"):
        sections.append(
            (
                "Physical consistency of the measurements",
                consistency_section(inputs.metrics["consistency"], inputs.extra_figures),
            )
        )
    if inputs.metrics.get("uncertainty"):
        sections.append(
            (
                "Uncertainty: bootstrap bands",
                uncertainty_section(
                    inputs.metrics["uncertainty"],
                    inputs.metrics.get("strip_uncertainty", {}),
                    inputs.extra_figures,
                    inputs.config.get("paper"),
                    notes=inputs.metrics.get("uncertainty_notes"),
                ),
            )
        )
    sections += mesh_convergence_sections(inputs.metrics, inputs.extra_figures)
    sections += inputs.extra_sections  # e.g. the claims of other specimens beside this run's
    sections += [
        ("Virtual specimen: truth against recovered", truth_table(inputs)),
        (
            "Modelling choices the paper left open" if with_paper else "Modelling choices",
            html.table(inputs.choices, ["topic", "choice", "where"]),
        ),
        ("Tolerance checks (correctness and stability)", tolerance_table(inputs.tolerances)),
        ("Provenance of every artifact", provenance_table(inputs.provenance)),
        ("How to reproduce", reproduce_section(inputs.config)),
    ]
    return html.document(report_title(inputs.config), sections)


def report_title(config: dict) -> str:
    """The report's title: the dataset's name, and the paper only when its layer is on.

    Parameters
    ----------
    config : dict
        The workflow configuration.

    Returns
    -------
    str
    """
    name = config["dataset"]["name"]
    if has_paper_layer(config):
        return f"{name}: the method of Xiao, Guo & Nguyen (RSC Adv. 2015) and its claims"
    return f"{name}: DMA identification, material card and predictions"
