"""The lines at the top of the report when the bands' premises fail on these data.

The bands assume that the isotherms superpose (thermorheological simplicity) and that the
shift law follows the factors. Three measured signs that they do not, each one line:

- the superposition check of the consistency step names isotherms that do not superpose
  (``results/consistency/consistency.json`` ``warnings``);
- the shift law's model-form sigma (leave-one-isotherm-out,
  :mod:`smpvisco.identification.shift.law_crossval`) exceeds the factors' noise
  (``shift_law_model_form_dominates`` of the shift metrics);
- the overlaps disagree by more than the noise model: Birge factor sqrt(chi2_red) of the
  chain above ``BIRGE_NOTE``, the sign that a thermorheologically complex material gives
  (two processes with their own shift laws: their isotherms fan out about any master
  curve, while each law on its own follows the factors);
- neighbour pairs whose overlap is flat, so that the mismatch fixes their shift only
  loosely (``flat_overlap_pairs`` of the shift metrics,
  :mod:`smpvisco.identification.shift.pair_profile`);
- the relaxation segments prefer two processes with shift laws of their own over one
  master curve (``two_process_delta_aicc`` below ``TWO_PROCESS_NOTE``,
  :mod:`smpvisco.identification.shift.two_process`).

Each line says what the bands do about it: the bootstrap draws the misfit, the sweep's total
bands and the claim verdicts on them carry the law's model-form sigma, the total bands of
E(t), E' and tan d carry the two processes' difference.
"""

from __future__ import annotations

from smpvisco.reporting.report_inputs import fmt

# A Birge factor above this (chi2_red > 1.21) is named. The virtual specimens that superpose
# by construction reach chi2_red 0.77-1.07 (the noise model's own error); a two-process
# specimen whose laws differ by 3 % gives 1.3-1.56 and already bands that cover 0.56 of the
# truth (docs/uncertainty.md), which a threshold of 1.5 let pass without a line.
BIRGE_NOTE = 1.1
# The two-process model's AICc below the single master curve's by more than this prints its
# line: strong support (Burnham and Anderson's "essentially none" for the worse model at
# 10). Simple specimens reach -2 by chance (the kinked one: weights up to 0.73 in 12
# realisations), the complex one -1400 to -1600.
TWO_PROCESS_NOTE = -10.0


def reliability_lines(metrics: dict) -> list[str]:
    """The lines for this run's metrics (``mastercurve``, ``consistency``); none when the
    premises hold or were not checked."""
    lines = []
    for warning in (metrics.get("consistency") or {}).get("warnings") or []:
        if "do not superpose" in warning:
            lines.append(
                "The data are not thermorheologically simple: "
                f"{warning}. The master curve and every band built on it assume they are."
            )
    mc = metrics.get("mastercurve") or {}
    if mc.get("shift_law_model_form_dominates"):
        lines.append(
            f"The shift law ({mc.get('selected')}) does not follow the shift factors: its "
            "leave-one-isotherm-out model-form error, "
            f"{fmt(mc.get('shift_law_model_form_sigma'))} decades (RMS law sigma "
            f"{fmt(mc.get('shift_law_sigma_rms'))}), exceeds the factors' noise "
            f"({fmt(mc.get('shift_factor_noise_rms'))} decades). The sweep's total bands and "
            "the claim verdicts on them carry it."
        )
    birge = mc.get("birge_factor")
    if isinstance(birge, int | float) and birge > BIRGE_NOTE:
        lines.append(
            "The isotherms' overlaps disagree by more than their noise: reduced chi^2 of the "
            f"shift chain {fmt(mc.get('chain_chi2_reduced'))}, Birge factor "
            f"{fmt(birge)}. Either the noise is larger than measured or the data are not "
            "thermorheologically simple (relaxation processes with shift laws of their own); "
            "then no single shift law superposes them, the card is biased where the master "
            "curve joins isotherms that do not match, and bands built on one master curve "
            "need not bound that error; for relaxation segments the two-process check "
            "measures it (docs/uncertainty.md, the thermorheologically complex specimen). The "
            "factors' std carries the misfit, and the bootstrap offsets each isotherm along "
            "the axis by the part of that std the point noise does not give."
        )
    weight, delta = mc.get("two_process_weight"), mc.get("two_process_delta_aicc")
    if isinstance(delta, int | float) and delta < TWO_PROCESS_NOTE:
        lines.append(
            "The relaxation segments prefer two relaxation processes, each with a shift law "
            "of its own, over one master curve: delta AICc "
            f"{fmt(delta)}, Akaike weight {fmt(weight)}. The card "
            "is built on one master curve and is off where the two models differ; the total "
            "bands of E(t), E' and tan d are widened by that difference times the weight "
            "(docs/uncertainty.md, the two-process check)."
        )
    flat = mc.get("flat_overlap_pairs") or []
    if flat:
        lines.append(
            f"The overlap of {len(flat)} isotherm pair(s) is flat ({', '.join(map(str, flat))}): "
            "the mismatch stays within the noise over a wide range of shifts, so their shift "
            "is loosely fixed. The factors' std carries the profile interval of each such pair."
        )
    return lines
