"""The spectrum step: the log-log polynomial of the master curve and both spectra."""

from __future__ import annotations

import pandas as pd

from smpvisco.identification import spectrum as sp
from smpvisco.identification.staircase import equilibrium_modulus
from smpvisco.identification.steps.results import SpectrumResult


def spectrum(
    master_curve: pd.DataFrame,
    section: dict,
    E_eq_rule: str | None = None,
    *,
    spectra: bool = True,
    source: str = "master curve",
) -> SpectrumResult:
    """The log-log polynomial (``spectrum.polynomial_order``) of the master curve
    (``log10_t_reduced, log10_E``: ``ShiftedData.master_curve``); with
    ``spectra`` also h/H by eqs. 5-6 and by NNLS and their comparison (``E_eq_rule``:
    ``prony.E_eq_rule``). The card needs only the polynomial, so :func:`chain.identify
    <smpvisco.identification.chain.identify>` passes ``spectra=False``."""
    log10_t = master_curve["log10_t_reduced"].to_numpy()
    log10_E = master_curve["log10_E"].to_numpy()
    poly = sp.fit_log_polynomial(log10_t, log10_E, section["polynomial_order"], source=source)
    if not spectra:
        return SpectrumResult(poly)
    E_eq = equilibrium_modulus(E_eq_rule, log10_E, poly)
    ss = sp.schwarzl_staverman_spectrum(
        poly, E_eq, section["grid_points_per_decade"], section["ss_method"]
    )
    nnls, choice = sp.nnls_spectrum(
        log10_t,
        log10_E,
        E_eq,
        points_per_decade=section["nnls_points_per_decade"],
        rule=section["nnls_rule"],
    )
    comparison = sp.compare_routes(ss, nnls, log10_t, log10_E)
    table = pd.concat(
        [ss.to_frame().assign(route=ss.method), nnls.to_frame().assign(route=nnls.method)]
    )
    metrics = {
        "polynomial_order": poly.order,
        "polynomial_rms_log10E": poly.rms_residual,
        "E_eq": E_eq,
        "negative_h": ss.negative.to_dict(),
        "nnls_lambda": choice.lam,
        "nnls_rule": choice.rule,
        "routes": comparison,
    }
    return SpectrumResult(poly, table, metrics)
