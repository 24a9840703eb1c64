"""The report's "modelling choices" table: each choice of the configuration, in words, with the
config key that sets it.
"""

from __future__ import annotations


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
