"""The final report: every figure of the paper beside ours, numbers, claims with verdicts.

``build_report(inputs)`` returns one self-contained HTML document (figures embedded). The
inputs are plain data already read from the workflow's artifacts (see
``scripts/build_report.py``); a stage that was not run shows as "not computed".
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from smpvisco.analysis import claims as claims_module
from smpvisco.core.config_rules import has_paper_layer
from smpvisco.reporting import html
from smpvisco.reporting.consistency_section import consistency_section
from smpvisco.reporting.mesh_convergence_section import mesh_convergence_sections
from smpvisco.reporting.uncertainty_section import (
    claim_band_checks,
    uncertainty_section,
    with_band_columns,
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


@dataclass
class ReportInputs:
    config: dict
    figures: dict[int, Path] = field(default_factory=dict)
    metrics: dict[str, dict] = field(default_factory=dict)  # stage name -> metrics dict
    tolerances: list[dict] = field(default_factory=list)
    provenance: list[dict] = field(default_factory=list)
    choices: list[dict] = field(default_factory=list)  # {"topic", "choice", "where"}
    extra_figures: dict[str, Path] = field(default_factory=dict)  # unnumbered: name -> PNG
    run: str = ""  # digest of every artifact the report describes (results/manifest.json)


def _fmt(value, digits=4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "–"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _get(d: dict, dotted: str):
    for part in dotted.split("."):
        if not isinstance(d, dict) or part not in d:
            return None
        d = d[part]
    return d


def _row(topic: str, choice: str, where: str) -> dict:
    return {"topic": topic, "choice": choice, "where": f"config.yaml: {where}"}


def _identification_choices(config: dict) -> list[dict]:
    ing, mc, sp, pr = (config[k] for k in ("ingest", "mastercurve", "spectrum", "prony"))
    return [
        _row(
            "strain-rise transient",
            f"samples before {ing['trim_rise_times']} rise times dropped; "
            "the rest read at t - t_rise/2 (second-order correction of the finite rise)",
            "ingest",
        ),
        _row(
            "resampling",
            f"log-uniform, {ing['points_per_decade']} points per decade, geometric means",
            "ingest",
        ),
        _row(
            "shifting method (paper: 'Ferry')",
            "automatic horizontal shifts minimising the log E "
            f"mismatch of overlapping neighbours, then a global refinement ({mc['refine']}); "
            "uncertainty by propagation of the point noise",
            "mastercurve",
        ),
        _row(
            "shift function used by the simulations",
            f"{mc['selected_fit']} (polynomial of eq. 10 form "
            f"of order {mc['polynomial_order']}, or WLF)",
            "mastercurve.selected_fit",
        ),
        _row(
            "eq. 5 variant",
            f"{sp['ss_method']} (as printed; a moment-matched variant exists)",
            "spectrum.ss_method",
        ),
        _row(
            "span of tau_i (eq. 8)",
            "tau_max = t_max/2 and tau_min = t_min/2 of the master curve "
            f"(t = 2 tau in eq. 5), margin {pr['margin_decades']} decades",
            "prony",
        ),
        *_card_choices(config),
    ]


def _card_choices(config: dict) -> list[dict]:
    """The settings of the card's route: the staircase (eqs. 8-9) or, with
    ``prony_least_squares.card``, the least-squares card (``smpvisco.identification.prony_fit``)."""
    pr = config["prony"]
    ls = config.get("prony_least_squares") or {}
    if not ls.get("card"):
        return [
            _row("number of terms N", f"{pr['n_terms']} (about one per decade)", "prony.n_terms"),
            _row("source of H for the staircase", pr["spectrum_route"], "prony.spectrum_route"),
            _row("E_eq and E_glassy", f"{pr['E_eq_rule']} and {pr['E_glassy_rule']}", "prony"),
            _row(
                "negative staircase terms",
                f"{pr['on_negative']} (refused above "
                f"{100 * pr['negative_tolerance']:g} % of E_neq)",
                "prony.on_negative",
            ),
        ]
    auto = ls.get("auto") or {}
    if ls.get("n_terms", "auto") != "auto":
        n_terms = f"{ls['n_terms']} terms"
    elif auto.get("criterion", "target") == "target":
        n_terms = (
            f"auto: the smallest N whose fit has RMS log10 E <= {auto.get('target_rms_log10E')} "
            f"(N >= {auto.get('n_min')}, at most {auto.get('max_per_decade')} per decade)"
        )
    else:
        n_terms = (
            f"auto: N by BIC (N >= {auto.get('n_min')}, at most "
            f"{auto.get('max_per_decade')} per decade)"
        )
    E_eq = (
        f"rule {pr['E_eq_rule']} (prony.E_eq_rule)"
        if ls.get("E_eq", "rule") == "rule"
        else "fitted"
    )
    return [
        _row(
            "material card",
            "least squares: the moduli fitted to E(t) of the master curve (for frequency "
            "inputs to E' and E'' jointly) on a log-uniform tau grid, not the staircase of "
            "eqs. 8-9 (written beside it)",
            "prony_least_squares.card",
        ),
        _row("number of terms N", n_terms, "prony_least_squares.n_terms"),
        _row(
            "relaxation times",
            "freed after the grid fit (bounded least squares)"
            if ls.get("refine_tau", True)
            else "the log-uniform grid",
            "prony_least_squares.refine_tau",
        ),
        _row("E_eq", E_eq, "prony_least_squares.E_eq"),
    ]


def _dma_choices(dm: dict) -> list[dict]:
    return [
        _row(
            "tan d transition onset/end",
            f"tan d crosses baseline + {dm['transition_fraction']} x "
            "(peak - baseline); the end is the valley after the peak when tan d does not fall that "
            "far",
            "dma.transition_fraction",
        ),
        _row(
            "ripple of eq. 11 with one term per decade",
            f"metrics on the sweep averaged over one "
            f"tau spacing: {dm['cell_average']}; the raw sweep is plotted and reported too",
            "dma.cell_average",
        ),
    ]


def _membrane_choices(membrane: dict) -> list[dict]:
    g = membrane["geometry"]
    rows = [
        _row(
            "membrane geometry (paper: none given)",
            f"hole radius {g['radius_over_pitch']} x "
            f"pitch, thickness {g['thickness_over_pitch']} x pitch, 2 x 2 holes per cell, "
            f"bottom-left hole {100 * g['ellipticity']:g} % elliptical",
            "membrane.geometry",
        ),
        _row(
            "membrane in-plane boundary condition",
            f"{membrane.get('in_plane', 'fixed')}: "
            "periodic with the in-plane average deformation fixed (hot press)",
            "membrane.in_plane",
        ),
        _row("volumetric locking", "Q1/P0 mean dilatation (Simo-Taylor-Pister)", "smpvisco.fe"),
        _row(
            "reaching the buckled branch",
            "stability monitored by negative pivots; branch "
            "switching along the critical eigenvector when needed (the 0.14 % ellipse bends "
            "the viscoelastic path into the pattern by itself)",
            "membrane.buckling",
        ),
    ]
    choices = (membrane.get("protocol") or {}).get("choices", [])
    return rows + [_row("membrane protocol", c, "membrane.protocol") for c in choices]


def modelling_choices(config: dict) -> list[dict]:
    """Every choice the paper left open, with the value this run used.

    Parameters
    ----------
    config : dict
        The workflow configuration (config.yaml after schema validation).

    Returns
    -------
    list of dict
        One row per choice: ``topic``, ``choice`` (the value used, in words) and ``where``
        (the config key that sets it).
    """
    out = _identification_choices(config) + _dma_choices(config["dma"])
    for name, protocol in (config.get("protocols") or {}).items():
        out += [
            _row(f"protocol {name}", c, f"protocols.{name}") for c in protocol.get("choices", [])
        ]
    if config.get("membrane"):
        out += _membrane_choices(config["membrane"])
    return out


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


def _verdict_class(row) -> str:
    return {
        claims_module.REPRODUCED: "reproduced",
        claims_module.PARTLY: "partly",
        claims_module.NOT: "not",
    }.get(row.get("verdict"), "")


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
                related, ["number", "claim", "measured", "gap", "verdict", "note"], _verdict_class
            )
        )
    return "".join(parts)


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
            "ours": _get(truth, "modulus.prony_rms_log10E"),
            "note": "virtual specimen only",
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
            "ours": _get(truth, "shift.max_abs_relative"),
            "note": "virtual specimen only",
        },
        {
            "quantity": "WLF fit C1, C2",
            "paper": None,
            "ours": f"{_fmt(shift.get('wlf_C1'))}, {_fmt(shift.get('wlf_C2'))}",
            "note": f"rms {_fmt(shift.get('wlf_rms_log10a'))} vs polynomial "
            f"{_fmt(shift.get('polynomial_rms_log10a'))} decades",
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
            "note": f"rms {_fmt(shift.get('arrhenius_rms_log10a'))} decades",
        },
        {
            "quantity": "shift law used (selected_fit: " + rule + ")",
            "paper": "eq. 10 (cubic)",
            "ours": shift.get("selected"),
            "note": "AICc of the weighted fits: "
            + ", ".join(f"{law} {_fmt(v)}" for law, v in scores.items())
            + ("; best = lowest AICc" if rule == "best" else ""),
        },
    ]


def _law_parameters(function: dict | None) -> str:
    """One law's parameters as text (``shift_fit.json``'s form of each law)."""
    if not function:
        return "not fitted"
    kind = function.get("kind")
    if kind == "polynomial":
        coefficients = function["coefficients"][::-1]  # c0 first
        return ", ".join(f"c{k} = {_fmt(c)}" for k, c in enumerate(coefficients))
    if kind == "table":
        return f"table of {len(function['temperature_C'])} factors (monotone cubic between them)"
    names = {"Ea": "Ea [J/mol]", "C1": "C1", "C2": "C2 [K]", "T_g": "T_g [degC]"}
    return ", ".join(
        f"{label} = {_fmt(function[k])}" for k, label in names.items() if k in function
    )


def _law_parameter_rows(shift_fit: dict) -> list[dict]:
    """Every fitted law's parameters, RMS and AICc, the selected one and the degenerate ones
    marked (from ``shift_fit.json``, so that they show with or without a paper layer)."""
    fits = shift_fit.get("fits") or {}
    selection = shift_fit.get("selection") or {}
    degenerate = selection.get("degenerate") or {}
    rows = []
    for law, summary in fits.items():
        note = (
            "not fitted"
            if summary is None
            else (
                f"rms {_fmt(summary.get('rms_log10a'))} decades, AICc {_fmt(summary.get('aicc'))}"
            )
        )
        if law == shift_fit.get("selected"):
            note += "; selected"
        if law in degenerate:
            note += f"; {degenerate[law]} (not a result: left out of best)"
        rows.append(
            {
                "quantity": f"{law} law parameters",
                "paper": None,
                "ours": _law_parameters(shift_fit.get(law)),
                "note": note,
            }
        )
    return rows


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
            "note": f"measured: {_fmt(versus.get('measured_tan_delta_peak_C'))}; raw discrete "
            f"sweep: {_fmt(_get(dma, 'transition_discrete.tan_delta_peak_C'))}",
        },
        {
            "quantity": "max |E' / E'_measured - 1|",
            "paper": None,
            "ours": versus.get("storage_max_rel_error"),
            "note": f"{_fmt(dma.get('T_min'))}-{_fmt(dma.get('T_max'))} degC",
        },
    ]


def _identification_numbers(inputs: ReportInputs) -> dict[int, list[dict]]:
    """Numbers of Figs. 1-3, with notes that follow the configured rules and orders."""
    m, config = inputs.metrics, inputs.config
    truth = m.get("truth", {})
    return {
        1: _fig1_numbers(m.get("prony", {}), truth, config),
        2: _fig2_numbers(m.get("mastercurve", {}), truth, config)
        + _law_parameter_rows(m.get("shift_fit", {})),
        3: _fig3_numbers(m.get("dma", {}), config),
    }


def _recovery_numbers(metrics: dict) -> dict[int, list[dict]]:
    """Per-figure numbers of the strip simulations: model, virtual experiment and their gap."""
    claims = metrics.get("recovery_claims") or {}
    model, virtual = claims.get("model") or {}, claims.get("virtual") or {}
    gaps = claims.get("model_vs_virtual") or {}
    out: dict[int, list[dict]] = {4: [], 5: [], 6: []}
    c4m, c4v = _get(model, "claim_4") or {}, _get(virtual, "claim_4") or {}
    for k, case in enumerate(c4m.get("cases", [])):
        out[4].append(
            {
                "quantity": f"{case}: T at 10 % recovery [degC]",
                "paper": None,
                "ours": c4m["activation_C"][k],
                "note": f"virtual experiment {_fmt((c4v.get('activation_C') or [None] * 9)[k])}; "
                f"max |strain gap| model vs virtual "
                f"{_fmt(_get(gaps, case + '.max_abs_strain_difference'))}",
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
                    f"10/50/90 % temperatures {_fmt(n_study.get('max_abs_delta_T_C_N' + n))} degC",
                }
            )
    for hold in _get(model, "claim_6.holds") or []:
        out[5].append(
            {
                "quantity": f"recovery at end of {hold['segment']}",
                "paper": None,
                "ours": hold["recovery_end"],
                "note": f"gained during the hold {_fmt(hold['recovery_during_hold'])}",
            }
        )
    for measure in ("strain", "recovered_strain"):
        block = _get(model, f"claim_7.{measure}") or {}
        vblock = _get(virtual, f"claim_7.{measure}") or {}
        if block:
            out[6].append(
                {
                    "quantity": f"separation (155,85)/(120,85) [degC], {measure}",
                    "paper": _get(model, "claim_7.paper_separation_C"),
                    "ours": block.get("separation_C"),
                    "note": f"virtual experiment {_fmt(vblock.get('separation_C'))}",
                }
            )
            out[6].append(
                {
                    "quantity": f"merge (155,120)/(155,85) [degC], {measure}",
                    "paper": _get(model, "claim_7.paper_merge_C"),
                    "ours": block.get("merge_C"),
                    "note": f"virtual experiment {_fmt(vblock.get('merge_C'))}",
                }
            )
    return {k: v for k, v in out.items() if v}


def _membrane_numbers(metrics: dict) -> dict[int, list[dict]]:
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
            f"{_fmt(membrane.get('mean_newton_iterations'), 3)}",
            "note": f"wall time {_fmt(membrane.get('wall_time_s'), 3)} s; branch switches "
            f"{membrane.get('branch_switches_accepted')}",
        }
    )
    return {8: rows}


def _truth_table(inputs: ReportInputs) -> str:
    truth = inputs.metrics.get("truth")
    if not truth:
        return html.note("No truth configured (evaluation.truth is null): real data.")
    rows = [
        {
            "quantity": "log10 a(T): max |recovered - truth| (absolute)",
            "value": _get(truth, "shift.max_abs_absolute"),
            "note": f"truth log10 a(T_ref) = {_fmt(_get(truth, 'shift.truth_log10a_at_T_ref'))}",
        },
        {
            "quantity": "log10 a(T): RMS (offset at T_ref removed)",
            "value": _get(truth, "shift.rms_relative"),
            "note": "",
        },
        {
            "quantity": "error / reported sigma, RMS",
            "value": _get(truth, "shift.z_rms"),
            "note": "~1 when the uncertainty is honest",
        },
        {
            "quantity": "E_eq [MPa] vs truth E(t_max)",
            "value": _get(truth, "modulus.E_eq"),
            "note": f"truth E(t_max) = {_fmt(_get(truth, 'modulus.truth_E_at_t_max'))}, "
            f"E_inf = {_fmt(_get(truth, 'modulus.truth_E_inf'))}",
        },
        {
            "quantity": "kappa [MPa]",
            "value": _get(truth, "modulus.kappa"),
            "note": f"truth {_fmt(_get(truth, 'modulus.truth_kappa'))}",
        },
        {
            "quantity": "H(tau): max |dlog10 H|, Schwarzl-Staverman",
            "value": _get(truth, "spectrum.ss_paper.max_abs_log10H"),
            "note": "interior",
        },
        {
            "quantity": "H(tau): max |dlog10 H|, NNLS",
            "value": _get(truth, "spectrum.nnls.max_abs_log10H"),
            "note": "interior",
        },
        {
            "quantity": "discrete E(t): RMS log10 E vs truth",
            "value": _get(truth, "modulus.prony_rms_log10E"),
            "note": "",
        },
        {
            "quantity": "E'(T): max relative error vs truth",
            "value": _get(truth, "sweep.storage_max_rel_error"),
            "note": "noise-free truth",
        },
    ]
    return html.table(rows, ["quantity", "value", "note"])


def _paper_table(verdicts, band_checks=None) -> str:
    rows, columns = with_band_columns(
        [v.as_row() for v in verdicts],
        ["number", "claim", "paper", "measured", "gap", "verdict", "note", "rule"],
        band_checks,
    )
    return html.table(rows, columns, _verdict_class)


def _tolerance_table(rows: list[dict]) -> str:
    if not rows:
        return html.note("Tolerance checks were not evaluated.")
    return html.table(
        rows,
        ["metric", "kind", "value", "target", "tolerance", "mode", "status", "reason", "why"],
        lambda r: "fail" if r.get("status", "FAIL") == "FAIL" else "",
    )


def _provenance_table(records: list[dict]) -> str:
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


def _reproduce_section(config: dict) -> str:
    return (
        "<pre>make reproduce                     # full reproduction (creates .venv)\n"
        "make test                          # unit tests + end-to-end CI run\n"
        ".venv/bin/snakemake -j2 fig4       # one figure and only what it needs\n"
        ".venv/bin/snakemake -j2 check      # tolerance checks, non-zero exit on failure\n"
        ".venv/bin/snakemake -j2 --configfile my_specimen.yaml   # your own data</pre>"
        f"<p>This report: dataset <code>{html.escape(config['dataset']['name'])}</code>, "
        f"configuration <code>{html.escape(config['report']['configuration'])}</code>.</p>"
    )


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
    return intro + belongs + _ranges(inputs) + summary + _checks_line(inputs.tolerances)


def _ranges(inputs: ReportInputs) -> str:
    """The temperatures, times and frequency this run covers (from its own artifacts)."""
    mc, dm, cfg = (inputs.metrics.get(k) or {} for k in ("mastercurve", "dma", "prony"))
    dma = inputs.config["dma"]
    rows = [
        {
            "range": "measured temperatures",
            "value": f"{_fmt(mc.get('temperature_min_C'))} to "
            f"{_fmt(mc.get('temperature_max_C'))} degC, {_fmt(mc.get('n_segments'))} "
            f"segments or sweeps ({inputs.config['dataset']['format']})",
        },
        {"range": "reference temperature T_ref", "value": f"{_fmt(mc.get('T_ref'))} degC"},
        {
            "range": "DMA sweep prediction (eq. 11)",
            "value": f"{_fmt(dm.get('T_min'))} to {_fmt(dm.get('T_max'))} degC at "
            f"{_fmt(dma['frequency_hz'])} Hz"
            + ("" if dma.get("T_min") is not None else " (dma.T_min null: the measured range)"),
        },
        {
            "range": "relaxation times of the card",
            "value": f"{_fmt(cfg.get('tau_min'))} to {_fmt(cfg.get('tau_max'))} s, "
            f"N = {_fmt(cfg.get('n_terms'))}",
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
    numbers = _identification_numbers(inputs)
    numbers.update(_recovery_numbers(inputs.metrics))
    numbers.update(
        _membrane_numbers(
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
        sections.append(("Claims of the paper, one by one", _paper_table(verdicts, band_checks)))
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
    sections += [
        ("Virtual specimen: truth against recovered", _truth_table(inputs)),
        (
            "Modelling choices the paper left open" if with_paper else "Modelling choices",
            html.table(inputs.choices, ["topic", "choice", "where"]),
        ),
        ("Tolerance checks (correctness and stability)", _tolerance_table(inputs.tolerances)),
        ("Provenance of every artifact", _provenance_table(inputs.provenance)),
        ("How to reproduce", _reproduce_section(inputs.config)),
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
