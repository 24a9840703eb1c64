"""Snakemake adapter: master curve -> log-log polynomial, h and H by eq. 5-6 and by NNLS."""

import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification import spectrum as sp
from smpvisco.identification.prony import equilibrium_modulus

with pipeline_step(snakemake) as log:
    cfg = snakemake.params.spectrum
    master = pd.read_csv(snakemake.input.master_curve)
    log10_t, log10_E = master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy()
    poly = sp.fit_log_polynomial(
        log10_t, log10_E, cfg["polynomial_order"], source=snakemake.input.master_curve
    )
    E_eq = equilibrium_modulus(snakemake.params.E_eq_rule, log10_E, poly)
    ss = sp.schwarzl_staverman_spectrum(poly, E_eq, cfg["grid_points_per_decade"], cfg["ss_method"])
    nnls, choice = sp.nnls_spectrum(
        log10_t,
        log10_E,
        E_eq,
        points_per_decade=cfg["nnls_points_per_decade"],
        rule=cfg["nnls_rule"],
    )
    comparison = sp.compare_routes(ss, nnls, log10_t, log10_E)
    log.info("routes differ by max |dlog10 H| = %.3g", comparison["max_abs_delta_log10_H"])
    table = pd.concat(
        [ss.to_frame().assign(route=ss.method), nnls.to_frame().assign(route=nnls.method)]
    )
    atomic_write_csv(snakemake.output.spectrum, table)
    atomic_write_json(snakemake.output.fit, poly.to_dict())
    atomic_write_json(
        snakemake.output.metrics,
        {
            "polynomial_order": poly.order,
            "polynomial_rms_log10E": poly.rms_residual,
            "E_eq": E_eq,
            "negative_h": ss.negative.to_dict(),
            "nnls_lambda": choice.lam,
            "nnls_rule": choice.rule,
            "routes": comparison,
        },
    )
