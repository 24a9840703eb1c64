"""The numbers shown beside each figure: the paper's value, ours and a note, per quantity
(Figs. 1-3 from the identification, 4-6 from the strips, 8 from the membrane).
"""

from __future__ import annotations

from smpvisco.reporting.law_rows import law_parameter_rows
from smpvisco.reporting.report_inputs import ReportInputs, dotted_value, fmt

E_EQ_RULE_WORDS = {
    "min_measured": "smallest measured modulus",
    "polynomial_at_tmax": "log-log polynomial at the longest time",
}


E_GLASSY_RULE_WORDS = {
    "max_measured": "largest measured modulus",
    "polynomial_at_tmin": "log-log polynomial at the shortest time",
}


def _fig1_numbers(prony: dict, truth: dict, config: dict) -> list[dict]:
    pr, paper = config["prony"], config.get("paper") or {}
    E_eq_rule = E_EQ_RULE_WORDS.get(pr["E_eq_rule"], pr["E_eq_rule"])
    E_glassy_rule = E_GLASSY_RULE_WORDS.get(pr["E_glassy_rule"], pr["E_glassy_rule"])
    return [
        {
            "quantity": "G_eq [MPa]",
            "paper": paper.get("G_eq"),
            "ours": prony.get("G_eq"),
            "note": f"E_eq = {E_eq_rule}, nu_r = {pr['nu_rubbery']:g}",
        },
        {
            "quantity": "kappa [MPa]",
            "paper": paper.get("kappa"),
            "ours": prony.get("kappa"),
            "note": f"E_neq / 3(1 - 2 nu_g), nu_g = {pr['nu_glassy']:g}, "
            f"E_glassy = {E_glassy_rule}",
        },
        {
            "quantity": "N (terms)",
            "paper": None,
            "ours": prony.get("n_terms"),
            "note": f"requested {prony.get('n_terms_requested')}; negative staircase terms merged: "
            f"{prony.get('n_negative_moduli')}",
        },
        {
            "quantity": "RMS log10 E, discrete vs master curve",
            "paper": None,
            "ours": prony.get("prony_rms_log10E"),
            "note": "paper: 'good agreement'",
        },
        {
            "quantity": "RMS log10 E, discrete vs truth",
            "paper": None,
            "ours": dotted_value(truth, "modulus.prony_rms_log10E"),
            "note": "virtual specimen only",
        },
        *_measured_fit_rows(prony),
    ]


def _measured_fit_rows(prony: dict) -> list[dict]:
    """Frequency inputs: the card against the measured E' and E'' and their noise."""
    if prony.get("n_terms_noise_log10") is None:
        return []
    reached = "reached" if prony.get("n_terms_reached_noise") else "not reached (plateau)"
    return [
        {
            "quantity": "RMS log10 E', E'' of the card vs the measured points",
            "paper": None,
            "ours": f"{fmt(prony.get('frequency_rms_log10_storage'))}, "
            f"{fmt(prony.get('frequency_rms_log10_loss'))}",
            "note": f"fitted to: {prony.get('fitted_to')}",
        },
        {
            "quantity": "noise of the measured points [decades]",
            "paper": None,
            "ours": prony.get("n_terms_noise_log10"),
            "note": f"scatter about the model-free master curve; at N: {reached}",
        },
        {
            "quantity": "roughness of the card's E_i [decades]",
            "paper": None,
            "ours": prony.get("roughness_log10"),
            "note": "RMS second difference of log10 E_i along tau (0: geometric decay)",
        },
    ]


def _fig2_numbers(shift: dict, truth: dict, config: dict) -> list[dict]:
    order = int(config["mastercurve"]["polynomial_order"])
    paper = list((config.get("paper") or {}).get("shift_polynomial") or [])  # highest first
    # the paper's coefficients are comparable only with a fit of the same order
    same_order = len(paper) == order + 1
    rows = [
        {
            "quantity": f"c{k} (T^{k})",
            "paper": paper[order - k] if same_order else None,
            "ours": shift.get(f"polynomial_c{k}"),
            "note": f"order-{order} polynomial fit of log10 a(T)"
            + ("" if same_order or not paper else f"; the paper's fit has order {len(paper) - 1}"),
        }
        for k in range(order, -1, -1)
    ]
    return rows + [
        {
            "quantity": "max |log10 a - truth| (offset at T_ref removed)",
            "paper": None,
            "ours": dotted_value(truth, "shift.max_abs_relative"),
            "note": "virtual specimen only",
        },
        {
            "quantity": "WLF fit C1, C2",
            "paper": None,
            "ours": f"{fmt(shift.get('wlf_C1'))}, {fmt(shift.get('wlf_C2'))}",
            "note": f"rms {fmt(shift.get('wlf_rms_log10a'))} vs polynomial "
            f"{fmt(shift.get('polynomial_rms_log10a'))} decades",
        },
        *_shift_law_rows(shift, config),
    ]


def _shift_law_rows(shift: dict, config: dict) -> list[dict]:
    """The Arrhenius fit and the choice among the laws, with every candidate's AICc."""
    scores = {
        law: shift.get(f"{law}_aicc")
        for law in ("polynomial", "wlf", "arrhenius")
        if shift.get(f"{law}_aicc") is not None
    }
    rule = config["mastercurve"]["selected_fit"]
    return [
        {
            "quantity": "Arrhenius fit Ea [kJ/mol]",
            "paper": None,
            "ours": shift.get("arrhenius_Ea_kJ_per_mol"),
            "note": f"rms {fmt(shift.get('arrhenius_rms_log10a'))} decades",
        },
        {
            "quantity": "shift law used (selected_fit: " + rule + ")",
            "paper": "eq. 10 (cubic)",
            "ours": shift.get("selected"),
            "note": "AICc of the weighted fits: "
            + ", ".join(f"{law} {fmt(v)}" for law, v in scores.items())
            + ("; best = lowest AICc" if rule == "best" else ""),
        },
    ]


def _fig3_numbers(dma: dict, config: dict) -> list[dict]:
    transition = dma.get("transition", {})
    versus = dma.get("versus_measured", {})
    span = (config.get("paper") or {}).get("transition_span_C") or [None, None]
    dm = config["dma"]
    fraction = 100 * float(dm["transition_fraction"])
    return [
        {
            "quantity": "transition onset [degC]",
            "paper": span[0],
            "ours": transition.get("onset_C"),
            "note": f"tan d above baseline + {fraction:g} % of peak",
        },
        {
            "quantity": "transition end [degC]",
            "paper": span[1],
            "ours": transition.get("end_C"),
            "note": f"end rule: {transition.get('end_rule')}",
        },
        {
            "quantity": "tan d peak [degC]",
            "paper": None,
            "ours": transition.get("tan_delta_peak_C"),
            "note": f"measured: {fmt(versus.get('measured_tan_delta_peak_C'))}; raw discrete "
            f"sweep: {fmt(dotted_value(dma, 'transition_discrete.tan_delta_peak_C'))}",
        },
        {
            "quantity": "max |E' / E'_measured - 1|",
            "paper": None,
            "ours": versus.get("storage_max_rel_error"),
            "note": f"{fmt(dma.get('T_min'))}-{fmt(dma.get('T_max'))} degC",
        },
    ]


def identification_numbers(inputs: ReportInputs) -> dict[int, list[dict]]:
    """Numbers of Figs. 1-3, with notes that follow the configured rules and orders."""
    m, config = inputs.metrics, inputs.config
    truth = m.get("truth", {})
    return {
        1: _fig1_numbers(m.get("prony", {}), truth, config),
        2: _fig2_numbers(m.get("mastercurve", {}), truth, config)
        + law_parameter_rows(m.get("shift_fit", {})),
        3: _fig3_numbers(m.get("dma", {}), config),
    }


def recovery_numbers(metrics: dict) -> dict[int, list[dict]]:
    """Per-figure numbers of the strip simulations: model, virtual experiment and their gap."""
    claims = metrics.get("recovery_claims") or {}
    model, virtual = claims.get("model") or {}, claims.get("virtual") or {}
    gaps = claims.get("model_vs_virtual") or {}
    out: dict[int, list[dict]] = {4: [], 5: [], 6: []}
    c4m, c4v = dotted_value(model, "claim_4") or {}, dotted_value(virtual, "claim_4") or {}
    for k, case in enumerate(c4m.get("cases", [])):
        out[4].append(
            {
                "quantity": f"{case}: T at 10 % recovery [degC]",
                "paper": None,
                "ours": c4m["activation_C"][k],
                "note": f"virtual experiment {fmt((c4v.get('activation_C') or [None] * 9)[k])}; "
                f"max |strain gap| model vs virtual "
                f"{fmt(dotted_value(gaps, case + '.max_abs_strain_difference'))}",
            }
        )
    n_study = metrics.get("n_study") or {}
    for key, value in n_study.items():
        if key.startswith("max_abs_strain_difference_N"):
            n = key.rsplit("N", 1)[1]
            out[4].append(
                {
                    "quantity": f"N study: N = {n}, max |strain gap| (temperature memory)",
                    "paper": None,
                    "ours": value,
                    "note": f"reference: {n_study.get('reference')}; largest shift of the "
                    f"10/50/90 % temperatures {fmt(n_study.get('max_abs_delta_T_C_N' + n))} degC",
                }
            )
    for hold in dotted_value(model, "claim_6.holds") or []:
        out[5].append(
            {
                "quantity": f"recovery at end of {hold['segment']}",
                "paper": None,
                "ours": hold["recovery_end"],
                "note": f"gained during the hold {fmt(hold['recovery_during_hold'])}",
            }
        )
    for measure in ("strain", "recovered_strain"):
        block = dotted_value(model, f"claim_7.{measure}") or {}
        vblock = dotted_value(virtual, f"claim_7.{measure}") or {}
        if block:
            out[6].append(
                {
                    "quantity": f"separation (155,85)/(120,85) [degC], {measure}",
                    "paper": dotted_value(model, "claim_7.paper_separation_C"),
                    "ours": block.get("separation_C"),
                    "note": f"virtual experiment {fmt(vblock.get('separation_C'))}",
                }
            )
            out[6].append(
                {
                    "quantity": f"merge (155,120)/(155,85) [degC], {measure}",
                    "paper": dotted_value(model, "claim_7.paper_merge_C"),
                    "ours": block.get("merge_C"),
                    "note": f"virtual experiment {fmt(vblock.get('merge_C'))}",
                }
            )
    return {k: v for k, v in out.items() if v}


def membrane_numbers(metrics: dict) -> dict[int, list[dict]]:
    membrane = metrics.get("membrane") or {}
    seq = membrane.get("recovery") or {}
    if not seq:
        return {}
    paper = metrics.get("paper_membrane_sequence_C") or [None] * 4
    labels = {
        "onset_C": "recovery starts [degC]",
        "most_open_C": "holes most open (aspect ratio minimum) [degC]",
        "most_closed_C": "holes most closed (aspect ratio maximum) [degC]",
        "complete_C": "recovery complete [degC]",
    }
    rows = [
        {"quantity": label, "paper": paper[k], "ours": seq.get(key), "note": ""}
        for k, (key, label) in enumerate(labels.items())
    ]
    for name, shape in (membrane.get("pattern") or {}).items():
        if name.startswith(("compress", "stretch", "release")):
            rows.append(
                {
                    "quantity": f"after {name}: mean hole aspect ratio",
                    "paper": None,
                    "ours": shape["aspect_ratio_mean"],
                    "note": "alternating ellipses"
                    if shape["alternating"]
                    else "no alternating pattern",
                }
            )
    pattern = membrane.get("pattern") or {}
    before, after = pattern.get("compress_80"), pattern.get("release")
    if before and after:
        rows.append(
            {
                "quantity": "effect of the release at 40 degC on the mean aspect ratio",
                "paper": "negligible",
                "ours": after["aspect_ratio_mean"] / before["aspect_ratio_mean"] - 1.0,
                "note": f"{before['aspect_ratio_mean']:.2f} -> {after['aspect_ratio_mean']:.2f}"
                " (relative change): the 80 degC programming is partly elastic",
            }
        )
    rows.append(
        {
            "quantity": "mesh, DOFs, steps, mean Newton iterations",
            "paper": None,
            "ours": f"{membrane.get('mesh')}, {membrane.get('n_dofs')}, {membrane.get('n_steps')}, "
            f"{fmt(membrane.get('mean_newton_iterations'), 3)}",
            "note": f"wall time {fmt(membrane.get('wall_time_s'), 3)} s; branch switches "
            f"{membrane.get('branch_switches_accepted')}",
        }
    )
    return {8: rows}
