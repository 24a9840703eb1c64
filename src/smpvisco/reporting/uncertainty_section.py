"""The report's uncertainty section: bootstrap intervals of the identified numbers and of the
strip temperatures, and whether the paper's values lie inside the 95 % bands.

"Paper value inside the 95 % band" is a verdict of its own: it says the paper's number is
compatible with our data's noise (and, for quantities read off the card, its discretisation
error), not that our model reproduces the claim behind it (the claims table judges that
against its stated band).
"""

from __future__ import annotations

import math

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
    return f"{html.format_value(lo)} .. {html.format_value(hi)}"


def _paper_value(paper: dict, where):
    if where is None:
        return None
    if isinstance(where, tuple):
        values = paper.get(where[0])
        return None if values is None else values[where[1]]
    return paper.get(where)


def paper_in_band(paper_value, entry: dict, prefix: str = "total_") -> str:
    """The verdict on one paper value against the 95 % band (total where there is one)."""
    if paper_value is None:
        return ""
    lo = entry.get(f"{prefix}lo_95", entry.get("lo_95"))
    hi = entry.get(f"{prefix}hi_95", entry.get("hi_95"))
    if lo is None or hi is None or not (math.isfinite(lo) and math.isfinite(hi)):
        return "not computed"
    if lo <= paper_value <= hi:
        return INSIDE
    gap = lo - paper_value if paper_value < lo else paper_value - hi
    return f"{OUTSIDE} (by {html.format_value(gap)})"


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
                "90 % (noise + discretisation)": _interval(entry, "total_", 90),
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
                "paper": "" if paper_value is None else paper_value,
                "verdict": "" if paper_value is None else paper_in_band(paper_value, entry, ""),
            }
        )
    return rows


def uncertainty_section(metrics: dict, strip_metrics: dict, figures: dict, paper) -> str:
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

    Returns
    -------
    str
    """
    parts = [
        "<p>Each of the "
        f"{metrics.get('n_replicates', '?')} bootstrap replicates perturbs every resampled "
        "point by the noise its raw file shows and runs the whole chain again "
        "(docs/uncertainty.md). The noise band carries that noise; the total band adds the "
        "card's discretisation error, estimated against a refined card. Whether the bands "
        "contain the truth is measured on the virtual specimen by the coverage study "
        "(`snakemake coverage`, docs/uncertainty.md).</p>"
    ]
    if "uncertainty" in figures:
        parts.append(html.figure(figures["uncertainty"], "Bootstrap bands of the identification"))
    columns = ["quantity", "median", "90 % (noise)", "90 % (noise + discretisation)"]
    if paper:
        columns += ["paper", "verdict"]
    parts.append(html.table(scalar_rows(metrics, paper), columns))
    if strip_metrics:
        if "uncertainty_strips" in figures:
            parts.append(
                html.figure(figures["uncertainty_strips"], "Strip recovery with bootstrap bands")
            )
        columns = ["quantity", "median", "90 % (noise)"] + (["paper", "verdict"] if paper else [])
        parts.append(html.table(strip_rows(strip_metrics, paper), columns))
        parts.append(
            html.note(
                "The strip bands carry the data's noise only; the card's discretisation error "
                "of the strip curves is measured by the N study (Fig. 4 numbers)."
            )
        )
    return "".join(parts)
