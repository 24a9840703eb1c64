"""The report's section on the physical consistency of the measurements.

What :func:`smpvisco.identification.consistency.consistency_checks` recorded: its warnings,
the Kramers-Kronig numbers (each modulus fitted alone, the other predicted), each isotherm's
distance from the master curve and the adjacent-isotherm mismatch, with the two figures.
"""

from __future__ import annotations

from smpvisco.reporting import html

KK_ROWS = (
    ("from_storage", "E' alone", "E''"),
    ("from_loss", "E'' alone", "E'"),
)


def _kk_rows(kk: dict) -> list[dict]:
    return [
        {
            "fit": name,
            "RMS of the fit [decades]": kk[key]["fit_rms_log10"],
            "predicted": other,
            "RMS of the prediction [decades]": kk[key]["predicted_rms_log10"],
            "interior RMS [decades]": kk[key]["predicted_interior_rms_log10"],
            "E_eq [MPa]": kk[key]["E_eq"],
        }
        for key, name, other in KK_ROWS
    ]


def consistency_section(record: dict, figures: dict) -> str:
    """HTML of the section (``figures``: name -> PNG path of the run's extra figures)."""
    parts = []
    warnings = record.get("warnings") or []
    if warnings:
        parts += [html.note("Warning: " + line) for line in warnings]
    else:
        parts.append(html.note("No consistency check failed."))
    kk = record.get("kramers_kronig")
    if kk:
        parts.append(html.table(_kk_rows(kk)))
        parts.append(
            html.note(
                f"Tolerance {kk['tolerance_log10']} decades on the interior RMS of either "
                f"prediction ({kk['n_terms']} terms on a log-uniform tau grid)."
            )
        )
    if "kramers_kronig" in figures:
        parts.append(html.figure(figures["kramers_kronig"], "Kramers-Kronig check"))
    residuals = record.get("isotherm_residuals") or []
    if residuals:
        parts.append(html.table(residuals))
    mismatch = record.get("adjacent_mismatch") or []
    if mismatch:
        parts.append(html.table(mismatch))
    if "superposition" in figures:
        parts.append(
            html.figure(
                figures["superposition"],
                "Superposition: van Gurp-Palmen plot and each isotherm's distance from the "
                "master curve",
            )
        )
    return "\n".join(parts)
