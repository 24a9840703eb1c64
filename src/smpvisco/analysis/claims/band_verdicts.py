"""Whether the paper's values lie inside the bootstrap bands: a verdict beside each claim's.

``smpvisco.analysis.claims.verdicts`` judges whether our model reproduces a claim within the band
each verdict states. This module asks a different question of the same claim quantities:
does the paper's number lie inside the 95 % bootstrap band of ours? Inside means the
paper's value is compatible with this data set's noise (and, where the band carries it,
the card's discretisation and model-form error: the ``total_`` band of
``smpvisco.analysis.uncertainty``); it does not mean the claim behind it is reproduced, and a
claim can be reproduced within its tolerance with the paper's value outside a narrow band.

The bands come from the metrics of the uncertainty stage (``results/uncertainty/
metrics.json``: the identified scalars; ``strip_metrics.json``: the strip temperatures).
The membrane's claim 8 has bands only when the opt-in study ran (``snakemake
membrane_bands``, ``smpvisco.analysis.uncertainty.membrane_bands``: the ``quantities`` of
``results/uncertainty/membrane_bands.json``). Claims whose quantities have no band (the G_i
and tau spans of claim 2, the qualitative claims 5 and 6, claim 8 without that study) get
checks without an interval, so the report can say "no band" rather than leave the verdict out.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from smpvisco.analysis.claims.verdicts import DUAL_MEASURES

JUDGED_PCT = 95  # the verdict's band
SHOWN_PCTS = (90, 95)  # the intervals shown beside it


@dataclass(frozen=True)
class BandCheck:
    """One claim quantity against its band.

    ``band`` names the band the intervals come from (``total``: noise plus the card's
    error; ``noise``: the data's noise only; ``""``: no band). ``inside`` is None when the
    quantity has no band or the paper gives no value for it. ``distance`` is 0 inside and
    otherwise how far the paper's value lies beyond the nearer end of the judged band, in
    the quantity's unit; ``direction`` says on which side (``above`` / ``below``).
    """

    claim: int
    quantity: str
    paper: float | None = None
    median: float | None = None
    intervals: dict[int, tuple[float, float]] = field(default_factory=dict)
    band: str = ""
    inside: bool | None = None
    distance: float | None = None
    direction: str = ""
    variant: str = ""

    @property
    def label(self) -> str:
        """The claim's label as the claims table writes it (``7 (strain)``)."""
        return f"{self.claim} ({self.variant})" if self.variant else str(self.claim)


def _finite(value) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def band_interval(entry: dict | None, pct: int) -> tuple[tuple[float, float] | None, str]:
    """The ``pct`` % interval of a metrics entry: the total band where the entry has one,
    else the noise band.

    Parameters
    ----------
    entry : dict or None
        A band entry of the metrics (``median``, ``lo_<pct>``, ``hi_<pct>`` and optionally
        ``total_lo_<pct>``, ``total_hi_<pct>``).
    pct : int
        The level in percent.

    Returns
    -------
    tuple
        ``((lo, hi), band name)``, or ``(None, "")`` when the entry has no finite interval
        at that level.
    """
    for prefix, name in (("total_", "total"), ("", "noise")):
        lo, hi = (entry or {}).get(f"{prefix}lo_{pct}"), (entry or {}).get(f"{prefix}hi_{pct}")
        if _finite(lo) and _finite(hi):
            return (float(lo), float(hi)), name
    return None, ""


def check(claim: int, quantity: str, paper_value, entry: dict | None, variant: str = ""):
    """Judge one paper value against the 95 % band of its quantity.

    Parameters
    ----------
    claim : int
        The claim's number.
    quantity : str
        What is judged, for the report (with its unit).
    paper_value : float or None
        The paper's value (None: the paper gives none; the interval is still shown).
    entry : dict or None
        The quantity's band entry in the metrics (None: no band).
    variant : str
        The claim's reading, for claims judged more than one way (claim 7).

    Returns
    -------
    BandCheck
    """
    judged, band = band_interval(entry, JUDGED_PCT)
    intervals = {}
    for pct in SHOWN_PCTS:
        interval, name = band_interval(entry, pct)
        if interval is not None and name == band:
            intervals[pct] = interval
    paper = float(paper_value) if _finite(paper_value) else None
    median = (entry or {}).get("median")
    common = dict(
        claim=claim,
        quantity=quantity,
        paper=paper,
        median=float(median) if _finite(median) else None,
        intervals=intervals,
        band=band,
        variant=variant,
    )
    if judged is None or paper is None:
        return BandCheck(**common)
    lo, hi = judged
    if lo <= paper <= hi:
        return BandCheck(**common, inside=True, distance=0.0)
    below = paper < lo
    return BandCheck(
        **common,
        inside=False,
        distance=(lo - paper) if below else (paper - hi),
        direction="below" if below else "above",
    )


def _paper(paper: dict | None, key: str, index: int | None = None):
    value = (paper or {}).get(key)
    if index is not None:
        value = value[index] if isinstance(value, list | tuple) and len(value) > index else None
    return value


def _identification_checks(metrics: dict, paper: dict | None) -> list[BandCheck]:
    """Claims 1 (G_eq, kappa), 2 (no band on the spans) and 3 (transition onset and end)."""
    m = metrics or {}
    return [
        check(1, "G_eq [MPa]", _paper(paper, "G_eq"), m.get("G_eq")),
        check(1, "kappa [MPa]", _paper(paper, "kappa"), m.get("kappa")),
        check(2, "G_i and tau spans [decades]", None, None),
        check(
            3,
            "transition onset [degC]",
            _paper(paper, "transition_span_C", 0),
            m.get("transition_onset_C"),
        ),
        check(
            3,
            "transition end [degC]",
            _paper(paper, "transition_span_C", 1),
            m.get("transition_end_C"),
        ),
    ]


def _activation_checks(strips: dict, model: dict, paper: dict | None) -> list[BandCheck]:
    """Claim 4: the activation temperature of every Td; the paper's value (the separation
    temperature of the dual programming, Sec. 4) applies at the middle Td, as in
    ``verdicts.claim4_activation``."""
    c4 = (model or {}).get("claim_4") or {}
    cases, programming = c4.get("cases") or [], c4.get("programming_C") or []
    if not cases:
        return [check(4, "activation temperature [degC]", None, None)]
    pct = int(round(100 * float(c4.get("level", 0.1))))
    paper_Td = sorted(float(t) for t in (paper or {}).get("tme_programming_C") or [])
    middle = paper_Td[len(paper_Td) // 2] if paper_Td else None
    out = []
    for case, Td in zip(cases, programming, strict=True):
        value = _paper(paper, "dual_separation_C") if middle == float(Td) else None
        quantity = f"T at {pct} % recovery, Td = {float(Td):g} degC [degC]"
        out.append(check(4, quantity, value, (strips or {}).get(f"{case}_T_recovery_{pct}_C")))
    return out


def _dual_checks(strips: dict, paper: dict | None, measures, band_measure: str):
    """Claim 7 per reading: the strip bands are computed on ``band_measure`` only."""
    out = []
    for measure in measures:
        own = measure == band_measure
        for key, paper_key, what in (
            ("separation_C", "dual_separation_C", "separation"),
            ("merge_C", "dual_merge_C", "merge"),
        ):
            entry = (strips or {}).get(key) if own else None
            out.append(check(7, f"{what} [degC]", _paper(paper, paper_key), entry, measure))
    return out


# claim 8 in the paper's order (membrane_sequence_C) -> the banded quantity: the most-open
# and most-closed temperatures between increments (the readings at an increment are
# quantised to the 2 degC output step, smpvisco.analysis.uncertainty.membrane_bands)
MEMBRANE_SEQUENCE = (
    ("onset", "onset_C"),
    ("most open", "most_open_vertex_C"),
    ("most closed", "most_closed_vertex_C"),
    ("complete", "complete_C"),
)


def _membrane_checks(membrane: dict | None, paper: dict | None) -> list[BandCheck]:
    """Claim 8: the four temperatures of the hole-pattern switch, when the opt-in membrane
    bands were computed; otherwise one check without a band."""
    if not membrane:
        return [check(8, "membrane recovery temperatures [degC]", None, None)]
    return [
        check(
            8, f"membrane {name} [degC]", _paper(paper, "membrane_sequence_C", i), membrane.get(key)
        )
        for i, (name, key) in enumerate(MEMBRANE_SEQUENCE)
    ]


def claim_band_checks(
    uncertainty: dict,
    strips: dict,
    recovery_claims: dict,
    paper: dict | None,
    *,
    measures=DUAL_MEASURES,
    band_measure: str = "strain",
    membrane: dict | None = None,
) -> list[BandCheck]:
    """Every claim quantity against its band, claims 1-8 in order.

    Parameters
    ----------
    uncertainty : dict
        ``results/uncertainty/metrics.json`` (empty: no bands).
    strips : dict
        ``results/uncertainty/strip_metrics.json`` (empty when the strips are off).
    recovery_claims : dict
        ``results/recovery/claims.json`` (its ``model`` block names the cases of claim 4).
    paper : dict or None
        The paper's values (config ``paper``); None or absent values are not judged.
    measures : sequence of str
        The readings claim 7 is judged on (``verdicts.recovery_claims``).
    band_measure : str
        The reading the strip bands of claim 7 are computed on (``recovery.dual_measure``).
    membrane : dict or None
        The ``quantities`` of ``results/uncertainty/membrane_bands.json`` (the opt-in
        membrane bands); None or empty: claim 8 has no band.

    Returns
    -------
    list of BandCheck
    """
    model = (recovery_claims or {}).get("model") or {}
    return [
        *_identification_checks(uncertainty, paper),
        *_activation_checks(strips, model, paper),
        check(5, "stress distribution (qualitative)", None, None),
        check(6, "multi-stage recovery (qualitative)", None, None),
        *_dual_checks(strips, paper, measures, band_measure),
        *_membrane_checks(membrane, paper),
    ]


def claim_verdict(checks: list[BandCheck]) -> bool | None:
    """One claim's band verdict from its checks: True if every judged paper value lies
    inside its band, False if one lies outside, None if none could be judged.

    Parameters
    ----------
    checks : list of BandCheck
        The checks of one claim (one label).

    Returns
    -------
    bool or None
    """
    judged = [c.inside for c in checks if c.inside is not None]
    return None if not judged else all(judged)


def band_check_metrics(checks: list[BandCheck]) -> dict:
    """Flat metrics of the checks: per claim and quantity the paper value, the median, the
    intervals, the band and the verdict (keys without dots, as the checks address them).

    Parameters
    ----------
    checks : list of BandCheck

    Returns
    -------
    dict
        ``claim_<label>_<n>`` -> {quantity, paper, median, lo_<pct>, hi_<pct>, band,
        inside, distance, direction}.
    """
    out, counts = {}, {}
    for c in checks:
        label = c.label.replace(" (", "_").replace(")", "")
        counts[label] = counts.get(label, 0) + 1
        entry = {"quantity": c.quantity, "paper": c.paper, "median": c.median, "band": c.band}
        for pct, (lo, hi) in c.intervals.items():
            entry.update({f"lo_{pct}": lo, f"hi_{pct}": hi})
        entry.update(inside=c.inside, distance=c.distance, direction=c.direction)
        out[f"claim_{label}_{counts[label]}"] = entry
    return out
