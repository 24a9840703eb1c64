"""Verdicts on the paper's claims (docs/method.md, "Claims and verdicts", claims 1-8).

Each function takes the workflow's metrics (plain dicts) and the paper's values (config
``paper``) and returns a :class:`Verdict`: the claim, the paper's number, ours, the gap and
one of ``reproduced`` / ``partly`` / ``not reproduced`` / ``not computed``. The bands that
separate the verdicts are stated in each verdict's ``rule`` so the report shows them; they
are judgement calls about what "the same" means for each kind of number, fixed here once
and not adjusted to results.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

REPRODUCED, PARTLY, NOT, MISSING = "reproduced", "partly", "not reproduced", "not computed"


@dataclass(frozen=True)
class Verdict:
    number: int
    claim: str
    paper: str
    measured: str
    gap: str
    verdict: str
    rule: str
    variant: str = ""  # which reading, when one claim is judged more than one way

    @property
    def label(self) -> str:
        return f"{self.number} ({self.variant})" if self.variant else str(self.number)

    def as_row(self) -> dict:
        return {**asdict(self), "number": self.label}


def _missing(number, claim, paper, rule) -> Verdict:
    return Verdict(number, claim, paper, "–", "–", MISSING, rule)


def _finite(*values) -> bool:
    return all(v is not None and isinstance(v, int | float) and math.isfinite(v) for v in values)


def _band(rel_gaps: list[float], tight: float, loose: float) -> str:
    worst = max(abs(g) for g in rel_gaps)
    return REPRODUCED if worst <= tight else PARTLY if worst <= loose else NOT


def claim1_moduli(prony: dict, paper: dict) -> Verdict:
    rule = "reproduced if both within 5 %, partly if within 15 %"
    claim = "G_eq = 0.087 MPa and kappa = 744.4 MPa"
    paper_text = f"G_eq = {paper['G_eq']} MPa, kappa = {paper['kappa']} MPa"
    if not prony or not _finite(prony.get("G_eq"), prony.get("kappa")):
        return _missing(1, claim, paper_text, rule)
    gaps = [prony["G_eq"] / paper["G_eq"] - 1.0, prony["kappa"] / paper["kappa"] - 1.0]
    return Verdict(
        1,
        claim,
        paper_text,
        f"G_eq = {prony['G_eq']:.4f} MPa, kappa = {prony['kappa']:.1f} MPa",
        f"{100 * gaps[0]:+.1f} %, {100 * gaps[1]:+.1f} %",
        _band(gaps, 0.05, 0.15),
        rule,
    )


def claim2_spectrum_span(prony: dict) -> Verdict:
    rule = (
        "reproduced if the G_i span 3 +/- 0.5 decades and the tau_i 24 +/- 2 decades; "
        "partly if one of the two holds"
    )
    claim = "the discrete G_i span only ~3 decades over a ~1e24 s range of tau"
    paper_text = "~3 decades of G_i over ~24 decades of tau"
    if not prony or not _finite(prony.get("log10_G_range_decades"), prony.get("tau_max")):
        return _missing(2, claim, paper_text, rule)
    g = prony["log10_G_range_decades"]
    t = math.log10(prony["tau_max"] / prony["tau_min"])
    hits = [abs(g - 3.0) <= 0.5, abs(t - 24.0) <= 2.0]
    verdict = REPRODUCED if all(hits) else PARTLY if any(hits) else NOT
    return Verdict(
        2,
        claim,
        paper_text,
        f"{g:.2f} decades of G_i over {t:.1f} decades of tau",
        f"{g - 3.0:+.2f} decades (G), {t - 24.0:+.1f} decades (tau)",
        verdict,
        rule,
    )


def claim3_transition_span(dma: dict, paper: dict) -> Verdict:
    rule = "reproduced if onset and end both within 5 degC, partly if within 15 degC"
    lo, hi = paper["transition_span_C"]
    claim = f"the glass transition from tan d at 1 Hz spans {lo:g}-{hi:g} degC"
    paper_text = f"{lo:g}-{hi:g} degC"
    transition = (dma or {}).get("transition", {})
    onset, end = transition.get("onset_C"), transition.get("end_C")
    if not _finite(onset, end):
        return _missing(3, claim, paper_text, rule)
    gaps = [onset - lo, end - hi]
    worst = max(abs(g) for g in gaps)
    verdict = REPRODUCED if worst <= 5 else PARTLY if worst <= 15 else NOT
    return Verdict(
        3,
        claim,
        paper_text,
        f"{onset:.1f}-{end:.1f} degC (end rule: {transition.get('end_rule')})",
        f"onset {gaps[0]:+.1f} degC, end {gaps[1]:+.1f} degC",
        verdict,
        rule,
    )


def claim8_membrane(membrane: dict, paper: dict) -> Verdict:
    rule = (
        "reproduced if the four temperatures are within 10 degC and in the same order, "
        "partly if the order holds and at least two are within 10 degC"
    )
    claim = (
        "membrane recovery: little change until ~70 degC, holes open until ~85, close to "
        "larger-aspect ellipses until ~125, full recovery at 170"
    )
    expected = paper["membrane_sequence_C"]
    paper_text = " / ".join(f"{t:g}" for t in expected) + " degC"
    seq = (membrane or {}).get("recovery", {})
    keys = ("onset_C", "most_open_C", "most_closed_C", "complete_C")
    values = [seq.get(k) for k in keys]
    if not _finite(*values):
        return _missing(8, claim, paper_text, rule)
    gaps = [v - e for v, e in zip(values, expected, strict=True)]
    ordered = all(a < b for a, b in zip(values, values[1:], strict=False))
    close = sum(abs(g) <= 10 for g in gaps)
    verdict = REPRODUCED if ordered and close == 4 else PARTLY if ordered and close >= 2 else NOT
    return Verdict(
        8,
        claim,
        paper_text,
        " / ".join(f"{v:.1f}" for v in values) + " degC",
        ", ".join(f"{g:+.1f}" for g in gaps) + " degC",
        verdict,
        rule,
    )


def _of(block: dict, *keys):
    for key in keys:
        if not isinstance(block, dict) or key not in block:
            return None
        block = block[key]
    return block


def claim4_activation(model: dict, paper: dict) -> Verdict:
    rule = "reproduced if the activation temperature strictly increases with Td"
    claim = "the recovery activation temperature rises with the programming temperature"
    programming = paper.get("tme_programming_C", [])
    paper_text = "order " + " < ".join(f"{t:g}" for t in programming) + " degC (programming)"
    c4 = _of(model, "claim_4")
    if not c4:
        return _missing(4, claim, paper_text, rule)
    pairs = ", ".join(
        f"Td {td:g}: {ta:.1f}"
        for td, ta in zip(c4["programming_C"], c4["activation_C"], strict=True)
    )
    ok = bool(c4["increases_with_programming"])
    return Verdict(
        4,
        claim,
        paper_text,
        f"T at {100 * c4['level']:.0f} % recovery: {pairs} degC",
        "ordered" if ok else "order violated",
        REPRODUCED if ok else NOT,
        rule,
    )


def claim5_stress_distribution(model: dict) -> Verdict:
    rule = (
        "reproduced if the peak moves to smaller tau for lower Td AND every distribution is "
        "narrower than the spectrum (sd of log10 tau); partly if one of the two"
    )
    claim = "Fig. 4b: stress distribution peaks at smaller tau for lower Td, narrower than spectrum"
    c5 = _of(model, "claim_5")
    if not c5:
        return _missing(5, claim, "qualitative", rule)
    shapes = c5["per_programming"]
    peaks = ", ".join(f"Td {k}: {v['peak_log10_tau']:.1f}" for k, v in shapes.items())
    widths = ", ".join(f"{v['sd_decades']:.1f}" for v in shapes.values())
    hits = [
        bool(c5["peak_log10_tau_increases_with_programming"]),
        bool(c5["narrower_than_spectrum_sd_decades"]),
    ]
    return Verdict(
        5,
        claim,
        "qualitative",
        f"peak log10 tau {peaks}; sd {widths} decades vs spectrum "
        f"{c5['spectrum']['sd_decades']:.1f}",
        "–"
        if all(hits)
        else f"peak order {'ok' if hits[0] else 'violated'}, narrower {'yes' if hits[1] else 'no'}",
        REPRODUCED if all(hits) else PARTLY if any(hits) else NOT,
        rule,
    )


def claim6_multi_stage(model: dict) -> Verdict:
    rule = (
        "reproduced if recovery is partial before the last hold, grows in every hold, and the "
        "rate in each hold is below that of the heating ramp before it; partly if two of three"
    )
    claim = "multi-stage: partial recovery at each hold, slow continued recovery during each hold"
    c6 = _of(model, "claim_6")
    if not c6:
        return _missing(6, claim, "qualitative", rule)
    holds = ", ".join(
        f"{h['temperature_C']:.0f} degC: {h['recovery_end']:.2f} (+{h['recovery_during_hold']:.3f})"
        for h in c6["holds"]
    )
    hits = [c6["partial_before_last"], c6["all_holds_gain"], c6["hold_rate_below_ramp_rate"]]
    n = sum(bool(h) for h in hits)
    return Verdict(
        6,
        claim,
        "qualitative",
        f"recovery at end of hold (gain during hold): {holds}",
        f"{n} of 3 conditions hold",
        REPRODUCED if n == 3 else PARTLY if n == 2 else NOT,
        rule,
    )


def claim7_dual(model: dict, measure: str, paper: dict) -> Verdict:
    rule = (
        f"on the '{measure}' measure: reproduced if the (155,85)/(120,85) curves coincide at "
        "first and separate within 10 degC of the paper's temperature AND the (155,120)/(155,85) "
        "curves differ first and merge within 10 degC of it; partly if either half holds or "
        "both temperatures are within 20 degC"
    )
    claim = "dual: (155,85)/(120,85) separate near 80 degC; (155,120)/(155,85) merge near 130"
    sep_p, mrg_p = paper["dual_separation_C"], paper["dual_merge_C"]
    paper_text = f"separate {sep_p:g} degC, merge {mrg_p:g} degC"
    block = _of(model, "claim_7", measure)
    if not block:
        return _missing(7, claim, paper_text, rule)
    sep, mrg = block["separation_C"], block["merge_C"]
    if not _finite(sep, mrg):

        def text(value):
            return f"{value:.1f} degC" if _finite(value) else "never"

        return Verdict(
            7,
            claim,
            paper_text,
            f"separate {text(sep)}, merge {text(mrg)} [{measure}]",
            "a temperature does not exist",
            NOT,
            rule,
            measure,
        )
    first = block["separation_pair_coincides_at_first"] and abs(sep - sep_p) <= 10
    second = block["merge_pair_differs_then_merges"] and abs(mrg - mrg_p) <= 10
    near = abs(sep - sep_p) <= 20 and abs(mrg - mrg_p) <= 20
    verdict = REPRODUCED if first and second else PARTLY if first or second or near else NOT
    coincide = "coincide first" if block["separation_pair_coincides_at_first"] else "differ at 40"
    return Verdict(
        7,
        claim,
        paper_text,
        f"separate {sep:.1f} degC ({coincide}), merge {mrg:.1f} degC [{measure}]",
        f"{sep - sep_p:+.1f} degC, {mrg - mrg_p:+.1f} degC",
        verdict,
        rule,
        measure,
    )


DUAL_MEASURES = ("strain", "recovered_strain")


def recovery_claims(recovery: dict, paper: dict, measure: str = "strain") -> list[Verdict]:
    """Claims 4-7 on the identified model's simulations (``recovery["model"]``).

    Claim 7 depends on how Fig. 6 is read (strain, or strain recovered since unloading), so
    it is judged on the configured measure first and then on the other one as well.
    """
    model = (recovery or {}).get("model") or {}
    measures = [measure] + [m for m in DUAL_MEASURES if m != measure]
    return [
        claim4_activation(model, paper),
        claim5_stress_distribution(model),
        claim6_multi_stage(model),
        *(claim7_dual(model, m, paper) for m in measures),
    ]
