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
from dataclasses import asdict, dataclass, replace

import numpy as np

REPRODUCED, PARTLY, NOT, MISSING = "reproduced", "partly", "not reproduced", "not computed"
# the config's paper layer has no value for this claim (paper.<key> absent or null)
NOT_APPLICABLE = "not applicable"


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
    note: str = ""  # shown beside the verdict wherever the row is shown (e.g. circularity)

    @property
    def label(self) -> str:
        return f"{self.number} ({self.variant})" if self.variant else str(self.number)

    def as_row(self) -> dict:
        return {**asdict(self), "number": self.label}


def _missing(number, claim, paper, rule) -> Verdict:
    return Verdict(number, claim, paper, "–", "–", MISSING, rule)


def _without_paper_value(number, claim, keys, rule) -> Verdict:
    return Verdict(
        number, claim, "–", "–", "–", NOT_APPLICABLE, rule,
        note=f"no paper value: paper.{' / paper.'.join(keys)} absent or null in the config",
    )  # fmt: skip


def _absent(paper: dict, *keys) -> list[str]:
    return [k for k in keys if (paper or {}).get(k) is None]


def _finite(*values) -> bool:
    return all(v is not None and isinstance(v, int | float) and math.isfinite(v) for v in values)


def _band(rel_gaps: list[float], tight: float, loose: float) -> str:
    worst = max(abs(g) for g in rel_gaps)
    return REPRODUCED if worst <= tight else PARTLY if worst <= loose else NOT


def claim1_moduli(prony: dict, paper: dict) -> Verdict:
    rule = "reproduced if both within 5 %, partly if within 15 %"
    present = [k for k in ("G_eq", "kappa") if k not in _absent(paper, "G_eq", "kappa")]
    claim = " and ".join(f"{k} = {paper[k]:g} MPa" for k in present) or "G_eq and kappa"
    if not present:
        return _without_paper_value(1, claim, ("G_eq", "kappa"), rule)
    paper_text = ", ".join(f"{k} = {paper[k]} MPa" for k in present)
    if not prony or not _finite(*(prony.get(k) for k in present)):
        return _missing(1, claim, paper_text, rule)
    gaps = [prony[k] / paper[k] - 1.0 for k in present]
    digits = {"G_eq": ".4f", "kappa": ".1f"}
    return Verdict(
        1,
        claim,
        paper_text,
        ", ".join(f"{k} = {prony[k]:{digits[k]}} MPa" for k in present),
        ", ".join(f"{100 * g:+.1f} %" for g in gaps),
        _band(gaps, 0.05, 0.15),
        rule,
    )


def _paper_sum_G(prony: dict, paper: dict):
    """sum G_i implied by the paper's kappa, E_neq = 3 kappa (1 - 2 nu_g), G = E/(2(1 + nu_g)),
    with the glassy Poisson's ratio of this card (nu_g = E_neq / (2 sum G_i) - 1)."""
    sum_G = prony["G_instantaneous"] - prony["G_eq"]
    nu_g = prony["E_neq"] / (2.0 * sum_G) - 1.0
    return sum_G, 3.0 * paper["kappa"] * (1.0 - 2.0 * nu_g) / (2.0 * (1.0 + nu_g))


def claim2_spectrum_span(prony: dict, paper: dict) -> Verdict:
    rule = (
        "reproduced if the G_i span 3 +/- 0.5 decades, the relaxation times that carry 98 % of "
        "sum G_i (1 % left out at each end) span 24 +/- 2 decades, and sum G_i is within 15 % "
        "of the paper's 3 kappa (1 - 2 nu_g) / (2 (1 + nu_g)); partly if two of the three hold. "
        "The tau span is the model's own, not tau_1..tau_N of the card: those end terms sit at "
        "t/2 of the ends of the master curve (t = 2 tau) and say as much about the data span "
        "as about the material (shown beside it)"
    )
    claim = "the discrete G_i span only ~3 decades over a ~1e24 s range of tau"
    paper_text = "~3 decades of G_i over ~24 decades of tau"
    if _absent(paper, "kappa"):
        return _without_paper_value(2, claim, ("kappa",), rule)
    keys = (
        "log10_G_range_decades",
        "tau_max",
        "tau_min",
        "G_instantaneous",
        "G_eq",
        "E_neq",
        "log10_tau_span_98_decades",
    )
    values = [(prony or {}).get(k) for k in keys]
    if not _finite(*values) or not (values[1] > values[2] > 0) or not values[3] > values[4]:
        return _missing(2, claim, paper_text, rule)
    g = prony["log10_G_range_decades"]
    t = prony["log10_tau_span_98_decades"]
    t_card = math.log10(prony["tau_max"] / prony["tau_min"])
    sum_G, paper_sum_G = _paper_sum_G(prony, paper)
    magnitude = sum_G / paper_sum_G - 1.0
    hits = [abs(g - 3.0) <= 0.5, abs(t - 24.0) <= 2.0, abs(magnitude) <= 0.15]
    n = sum(hits)
    return Verdict(
        2,
        claim,
        f"{paper_text}; sum G_i = {paper_sum_G:.1f} MPa (from kappa)",
        f"{g:.2f} decades of G_i over {t:.1f} decades of tau (98 % of sum G_i; the card's "
        f"tau_1..tau_N: {t_card:.1f}); sum G_i = {sum_G:.1f} MPa",
        f"{g - 3.0:+.2f} decades (G), {t - 24.0:+.1f} decades (tau), "
        f"{100 * magnitude:+.1f} % (sum G)",
        REPRODUCED if n == 3 else PARTLY if n == 2 else NOT,
        rule,
    )


def claim3_transition_span(dma: dict, paper: dict) -> Verdict:
    rule = "reproduced if onset and end both within 5 degC, partly if within 15 degC"
    if _absent(paper, "transition_span_C"):
        return _without_paper_value(
            3, "the glass transition span from tan d", ("transition_span_C",), rule
        )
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
    if _absent(paper, "membrane_sequence_C"):
        return _without_paper_value(8, claim, ("membrane_sequence_C",), rule)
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


ACTIVATION_STEP_FRACTION = 0.25
ACTIVATION_BAND_C = 10.0


def claim4_activation(model: dict, paper: dict) -> Verdict:
    programming = [float(t) for t in paper.get("tme_programming_C") or []]
    steps = sorted(np.diff(sorted(programming)).tolist())
    min_step = ACTIVATION_STEP_FRACTION * (steps[0] if steps else float("nan"))
    middle = sorted(programming)[len(programming) // 2] if programming else float("nan")
    paper_T = paper.get("dual_separation_C")
    rule = (
        "reproduced if the activation temperature strictly increases with Td, every step "
        f"between neighbouring Td is at least {ACTIVATION_STEP_FRACTION:g} of the Td step "
        f"({min_step:g} degC for the paper's {steps[0] if steps else 0:g} degC steps) and the "
        f"activation after programming at {middle:g} degC is within {ACTIVATION_BAND_C:g} degC "
        f"of the paper's {paper_T} degC (Sec. 4: the dual-programming curves separate at the "
        "activation temperature of that programming); partly if it increases and one of the "
        "two holds; not reproduced otherwise"
    )
    claim = "the recovery activation temperature rises with the programming temperature"
    absent = _absent(paper, "tme_programming_C", "dual_separation_C")
    if absent:
        return _without_paper_value(4, claim, absent, rule)
    paper_text = (
        "order "
        + " < ".join(f"{t:g}" for t in programming)
        + f" degC (programming); {paper_T} degC at Td = {middle:g}"
    )
    c4 = _of(model, "claim_4")
    if not c4:
        return _missing(4, claim, paper_text, rule)
    Td, T_act = c4["programming_C"], c4["activation_C"]
    pairs = ", ".join(f"Td {td:g}: {ta:.1f}" for td, ta in zip(Td, T_act, strict=True))
    ordered = bool(c4["increases_with_programming"])
    rises = np.diff(T_act).tolist()
    spaced = _finite(*rises, min_step) and bool(rises) and min(rises) >= min_step
    at_middle = dict(zip(Td, T_act, strict=True)).get(middle)
    near = _finite(at_middle, paper_T) and abs(at_middle - paper_T) <= ACTIVATION_BAND_C
    hits = int(spaced) + int(near)
    steps_text = ", ".join(f"{r:+.1f}" for r in rises) if _finite(*rises) else "–"
    middle_text = (
        f"{at_middle - paper_T:+.1f} degC at Td {middle:g}" if _finite(at_middle, paper_T) else "–"
    )
    return Verdict(
        4,
        claim,
        paper_text,
        f"T at {100 * c4['level']:.0f} % recovery: {pairs} degC",
        f"{'ordered' if ordered else 'order violated'}; steps {steps_text} degC "
        f"(need >= {min_step:g}); {middle_text}",
        REPRODUCED if ordered and hits == 2 else PARTLY if ordered and hits == 1 else NOT,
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
    absent = _absent(paper, "dual_separation_C", "dual_merge_C")
    if absent:
        return Verdict(
            **{**asdict(_without_paper_value(7, claim, absent, rule)), "variant": measure}
        )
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


CIRCULAR_CLAIMS = (1, 2, 3)


def circularity_note(truth: dict, paper: dict) -> str:
    """Why claims 1-3 are circular on this run, or "" when they are not.

    A virtual specimen whose truth carries the paper's own numbers (its kappa equal to the
    paper's within 0.1 %, or its shift at T_ref equal to the paper's eq. 10 there) was built
    from the paper's identification results, so recovering them tests the identification
    chain, not the paper's claims. ``truth``: the evaluation metrics
    (``results/evaluation/identification_vs_truth.json``); empty for real data.
    """
    reasons = []
    kappa = _of(truth, "modulus", "truth_kappa")
    if _finite(kappa, paper.get("kappa")) and abs(kappa / paper["kappa"] - 1.0) <= 1e-3:
        reasons.append(f"kappa = {kappa:g} MPa")
    coefficients, T_ref = paper.get("shift_polynomial"), _of(truth, "shift", "T_ref_C")
    offset = _of(truth, "shift", "truth_log10a_at_T_ref")
    if coefficients and _finite(offset, T_ref):
        eq10 = sum(c * T_ref ** (len(coefficients) - 1 - k) for k, c in enumerate(coefficients))
        if abs(eq10 - offset) <= 1e-6:
            reasons.append("the shift of eq. 10")
    if not reasons:
        return ""
    return (
        "circular: the synthetic specimen's truth was built from the paper's numbers ("
        + ", ".join(reasons)
        + "; its spectrum was chosen so that G_eq ~ 0.087 MPa, the G_i span and the tan d "
        "transition appear), so this row shows that the chain recovers what was put in, "
        "not that the paper's claim holds for measured data"
    )


def with_circularity(verdicts: list[Verdict], note: str) -> list[Verdict]:
    """``verdicts`` with ``note`` on the claims in :data:`CIRCULAR_CLAIMS`."""
    if not note:
        return list(verdicts)
    return [replace(v, note=note) if v.number in CIRCULAR_CLAIMS else v for v in verdicts]
