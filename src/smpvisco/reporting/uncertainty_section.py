"""The report's uncertainty section: bootstrap intervals of the identified numbers and of the
strip temperatures, and whether the paper's values lie inside the 95 % bands.

"Paper value inside the 95 % band" is a verdict of its own: it says the paper's number is
compatible with our data's noise (and, for quantities read off the card, its discretisation
error), not that our model reproduces the claim behind it (the claims table judges that
against its stated band).
"""

from __future__ import annotations

import math

from smpvisco.analysis.claims import band_verdicts
from smpvisco.analysis.claims.verdicts import DUAL_MEASURES
from smpvisco.reporting import html

INSIDE = "paper value inside the 95 % band"
OUTSIDE = "paper value outside the 95 % band"

SCALARS = (
    ("G_eq", "G_eq [MPa]", "G_eq"),
    ("kappa", "kappa [MPa]", "kappa"),
    ("E_eq", "E_eq [MPa]", None),
    ("E_glassy", "E_glassy [MPa]", None),
    ("tan_delta_peak_C", "tan d peak [degC]", None),
    ("transition_onset_C", "transition onset [degC]", ("transition_span_C", 0)),
    ("transition_end_C", "transition end [degC]", ("transition_span_C", 1)),
)


def _interval(entry: dict, prefix: str, pct: int) -> str:
    lo, hi = entry.get(f"{prefix}lo_{pct}"), entry.get(f"{prefix}hi_{pct}")
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return "not computed"
    return f"{html.fmt(lo)} .. {html.fmt(hi)}"


def _paper_value(paper: dict, where):
    if where is None:
        return None
    if isinstance(where, tuple):
        values = paper.get(where[0])
        return None if values is None else values[where[1]]
    return paper.get(where)


def paper_in_band(paper_value, entry: dict, prefix: str = "total_") -> str:
    """The verdict on one paper value against the 95 % band (total where there is one;
    ``prefix=""``: the noise band)."""
    if paper_value is None:
        return ""
    if not prefix:
        entry = {k: v for k, v in entry.items() if not k.startswith("total_")}
    judged = band_verdicts.check(0, "", paper_value, entry)
    if not judged.band:
        return "not computed"
    if judged.inside:
        return INSIDE
    return f"{OUTSIDE} (by {html.fmt(judged.distance)})"


TOTAL = "90 % (total)"


def noise_model_text(replicate_model: dict | None) -> str:
    """What one replicate perturbs, from ``replicate_model`` of ``bands.json`` (absent for
    raw segments, ``smpvisco.analysis.uncertainty.replicate_noise.ReplicateModel.notes``).

    Parameters
    ----------
    replicate_model : dict or None
        ``data`` (and ``correlation`` for sweeps, ``shift`` for a given master curve).

    Returns
    -------
    str
    """
    if not replicate_model:
        return (
            "perturbs every resampled point of the raw segments by the noise its file "
            "shows (a relative and an absolute, force-resolution part per file, fitted to "
            "the scatter about a straight line in each resampling bin, over the square "
            "root of the raw samples in the bin) and redraws each segment's temperature "
            "read-out"
        )
    data = str(replicate_model.get("data", ""))
    if data.startswith("frequency sweeps"):
        rho = replicate_model.get("correlation")
        correlation = "" if rho is None else f" (correlation {html.fmt(rho)})"
        return (
            "perturbs log10 E' and log10 E'' of every point of the frequency sweeps by the "
            "noise of its sweep and channel (the residual of the smooth polynomial the joint "
            "shift weights with), the two channels correlated as their residuals are"
            f"{correlation}, and shifts and converts them again"
        )
    if data.startswith("given master curve"):
        shift = html.fmt(str(replicate_model.get("shift", "not stated")))
        return (
            "perturbs every point of the given master curve by the curve's noise (the "
            "residuals of the local cubic through each point's neighbours); shift "
            f"factors: {shift}"
        )
    return f"perturbs the data as follows: {html.fmt(data)}"


def references_text(references: dict | None, refined_terms=None) -> str:
    """Which reference cards the total band is widened against, from ``references`` of
    ``bands.json`` (absent for a staircase card: its refined and least-squares cards).

    Parameters
    ----------
    references : dict or None
        ``card_route``, ``discretisation_reference``, ``model_form_reference``
        (``smpvisco.analysis.uncertainty.card_references.reference_cards``).
    refined_terms : int, optional
        Terms of the refined card (``refined_terms`` of ``bands.json``).

    Returns
    -------
    str
    """
    if not references:
        terms = "" if refined_terms is None else f", {refined_terms} terms here"
        return (
            "The card is the staircase. Its total band widens the noise band on each side "
            "by the larger of two deterministic errors of the card: the discretisation "
            "error against a refined card (the staircase on the NNLS spectrum with "
            f"uncertainty.refined_terms_factor times the terms{terms}) and the model-form "
            "error against the least-squares card of the same master curve."
        )
    discretisation = references.get("discretisation_reference", "refined least-squares card")
    model_form = str(references.get("model_form_reference", "none")).removeprefix("none: ")
    return (
        "The card is the least-squares card. Its total band widens the noise band on each "
        f"side by the discretisation error alone, against the {html.fmt(discretisation)}. "
        "It has no model-form reference (model-form errors are shown as absent, not as "
        f"zero): {html.fmt(model_form)}."
    )


def scalar_rows(metrics: dict, paper: dict | None) -> list[dict]:
    """One row per identified scalar: median, noise and total 90 % intervals, paper check."""
    rows = []
    for key, label, where in SCALARS:
        entry = metrics.get(key)
        if not entry:
            continue
        value = _paper_value(paper or {}, where)
        rows.append(
            {
                "quantity": label,
                "median": entry["median"],
                "90 % (noise)": _interval(entry, "", 90),
                TOTAL: _interval(entry, "total_", 90),
                "paper": "" if value is None else value,
                "verdict": paper_in_band(value, entry),
            }
        )
    return rows


def strip_rows(metrics: dict, paper: dict | None) -> list[dict]:
    """Recovery temperatures per case with their 90 % intervals; separation and merge."""
    rows = []
    for key, entry in metrics.items():
        if not isinstance(entry, dict) or "median" not in entry:
            continue
        paper_value = None
        if paper and key == "separation_C":
            paper_value = paper.get("dual_separation_C")
        elif paper and key == "merge_C":
            paper_value = paper.get("dual_merge_C")
        rows.append(
            {
                "quantity": key,
                "median": entry["median"],
                "90 % (noise)": _interval(entry, "", 90),
                TOTAL: _interval(entry, "total_", 90),
                "paper": "" if paper_value is None else paper_value,
                "verdict": "" if paper_value is None else paper_in_band(paper_value, entry),
            }
        )
    return rows


def uncertainty_section(
    metrics: dict, strip_metrics: dict, figures: dict, paper, notes: dict | None = None
) -> str:
    """HTML of the section (``figures``: name -> PNG path, ``paper``: the config's section
    or None when the run makes no comparison with the paper).

    Parameters
    ----------
    metrics : dict
        ``results/uncertainty/metrics.json``.
    strip_metrics : dict
        ``results/uncertainty/strip_metrics.json`` (empty when the strips are off).
    figures : dict
        ``uncertainty`` and ``uncertainty_strips`` figure paths, where made.
    paper : dict or None
        The paper's values.
    notes : dict, optional
        What ``results/uncertainty/bands.json`` says about the run: ``replicate_model``,
        ``references`` (each absent for raw segments and a staircase card) and
        ``refined_terms``.

    Returns
    -------
    str
    """
    notes = notes or {}
    parts = [
        f"<p>Each of the {metrics.get('n_replicates', '?')} bootstrap replicates "
        f"{noise_model_text(notes.get('replicate_model'))}, and runs the chain to the card "
        "again with the data's settings (docs/uncertainty.md). The noise band carries that "
        "noise. "
        f"{references_text(notes.get('references'), notes.get('refined_terms'))} "
        "Whether the bands contain the truth is measured on a virtual specimen by the "
        "coverage study (`snakemake coverage`, docs/uncertainty.md). Figs. 1-6 draw the "
        "90 % bands; the claims table gives, beside each claim's own verdict, the 90/95 % "
        "intervals of its quantities and whether the paper's value lies inside the 95 % "
        "band.</p>"
    ]
    if "uncertainty" in figures:
        parts.append(html.figure(figures["uncertainty"], "Bootstrap bands of the identification"))
    columns = ["quantity", "median", "90 % (noise)", TOTAL]
    if paper:
        columns += ["paper", "verdict"]
    parts.append(html.table(scalar_rows(metrics, paper), columns))
    if strip_metrics:
        if "uncertainty_strips" in figures:
            parts.append(
                html.figure(figures["uncertainty_strips"], "Strip recovery with bootstrap bands")
            )
        columns = ["quantity", "median", "90 % (noise)", TOTAL]
        columns += ["paper", "verdict"] if paper else []
        parts.append(html.table(strip_rows(strip_metrics, paper), columns))
        parts.append(
            html.note(
                "The strip bands run the strip protocols on "
                f"{strip_metrics.get('n_replicates', '?')} replicate cards (noise) and on "
                "the reference cards named above (total band). The strip simulation's own "
                "time-step error is reported beside them (half-step convergence, strip "
                "metrics), not added."
            )
        )
    return "".join(parts)


BAND_COLUMN = "90 % / 95 % band"
BAND_VERDICT_COLUMN = "paper value inside the 95 % band"


def claim_band_checks(metrics: dict, config: dict) -> list | None:
    """The band checks of every claim (``smpvisco.analysis.claims.band_verdicts``), or None when
    the run drew no bands.

    Parameters
    ----------
    metrics : dict
        The report's metrics by stage (``uncertainty``, ``strip_uncertainty``,
        ``recovery_claims``; ``membrane_bands`` when the opt-in study ran).
    config : dict
        The workflow configuration (``paper``, ``recovery.dual_measure``).

    Returns
    -------
    list of BandCheck or None
    """
    if not metrics.get("uncertainty"):
        return None
    measure = (config.get("recovery") or {}).get("dual_measure", "strain")
    return band_verdicts.claim_band_checks(
        metrics["uncertainty"],
        metrics.get("strip_uncertainty") or {},
        metrics.get("recovery_claims") or {},
        config.get("paper"),
        measures=[measure] + [m for m in DUAL_MEASURES if m != measure],
        band_measure=measure,
        membrane=(metrics.get("membrane_bands") or {}).get("quantities"),
    )


def claim_band_metrics(metrics: dict, config: dict) -> dict:
    """What ``results/report/claim_bands.json`` holds: every claim quantity with its
    interval and band verdict (``band_verdicts.band_check_metrics``); ``{"bands": false}``
    when the run drew no bands.

    Parameters
    ----------
    metrics : dict
        The report's metrics by stage.
    config : dict
        The workflow configuration.

    Returns
    -------
    dict
    """
    checks = claim_band_checks(metrics, config)
    if checks is None:
        return {"bands": False}
    return {"bands": True, **band_verdicts.band_check_metrics(checks)}


def _interval_text(check) -> str:
    if not check.intervals:
        return f"{check.quantity}: no band"
    spans = " / ".join(f"{html.fmt(lo)} .. {html.fmt(hi)}" for lo, hi in check.intervals.values())
    return f"{check.quantity}: {spans} ({check.band})"


def _verdict_text(check) -> str:
    if check.inside is None:
        return ""
    if check.inside:
        return f"{check.quantity}: inside"
    distance = html.fmt(check.distance)
    return f"{check.quantity}: paper {distance} {check.direction} the band"


def with_band_columns(rows: list[dict], columns: list[str], checks) -> tuple[list, list]:
    """The claims table's rows and columns with the band and its verdict beside the
    claim's own verdict (unchanged when ``checks`` is None: no bands in this run).

    Parameters
    ----------
    rows : list of dict
        ``Verdict.as_row()`` of each claim (``number`` is the claim's label).
    columns : list of str
        The table's columns; the two new ones follow ``verdict``.
    checks : list of BandCheck or None
        :func:`claim_band_checks`.

    Returns
    -------
    tuple
        (rows, columns).
    """
    if checks is None:
        return rows, columns
    out = []
    for row in rows:
        own = [c for c in checks if c.label == str(row["number"])]
        verdict = band_verdicts.claim_verdict(own)
        texts = [t for t in map(_verdict_text, own) if t]
        summary = "no band" if not any(c.intervals for c in own) else "no paper value"
        if verdict is not None:
            summary = ("yes" if verdict else "no") + " (" + "; ".join(texts) + ")"
        band = "; ".join(_interval_text(c) for c in own if c.intervals) or "no band"
        out.append({**row, BAND_COLUMN: band, BAND_VERDICT_COLUMN: summary})
    at = columns.index("verdict") + 1 if "verdict" in columns else len(columns)
    return out, [*columns[:at], BAND_COLUMN, BAND_VERDICT_COLUMN, *columns[at:]]
