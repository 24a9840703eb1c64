"""Snakemake adapter: master curve -> log-log polynomial, h and H by eq. 5-6 and by NNLS."""

import pandas as pd

from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.steps.spectrum import spectrum as spectrum_step

with pipeline_step(snakemake) as log:
    master = pd.read_csv(snakemake.input.master_curve)
    result = spectrum_step(
        master,
        snakemake.params.spectrum,
        snakemake.params.E_eq_rule,
        source=snakemake.input.master_curve,
    )
    comparison = result.metrics["routes"]
    log.info("routes differ by max |dlog10 H| = %.3g", comparison["max_abs_delta_log10_H"])
    result.write(snakemake.output)
