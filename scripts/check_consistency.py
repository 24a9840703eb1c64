"""Snakemake adapter: shifted data -> Kramers-Kronig and superposition checks, their figures."""

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from smpvisco.core.io import atomic_write_json
from smpvisco.core.provenance import pipeline_step
from smpvisco.identification.consistency import consistency_checks
from smpvisco.identification.sweep_noise import sweep_noise
from smpvisco.reporting.consistency_plots import (
    kramers_kronig_figure,
    not_applicable_figure,
    van_gurp_palmen_figure,
)

with pipeline_step(snakemake) as log:
    master_frequency = pd.read_csv(snakemake.input.master_frequency)
    master_curve = pd.read_csv(snakemake.input.master_curve)
    noise = None
    if len(master_frequency):
        segments = pd.read_csv(snakemake.input.segments)
        # the measured channels' noise pooled (one modulus alone: its noise)
        noise = {
            s["segment"]: float(
                np.sqrt(np.nanmean([v**2 for k, v in s.items() if k.startswith("noise_log10")]))
            )
            for s in sweep_noise(segments)["sweeps"]
        }
    record, arrays = consistency_checks(master_frequency, master_curve, noise)
    for line in record["warnings"]:
        log.warning("%s", line)
    atomic_write_json(snakemake.output.metrics, record)
    label = snakemake.params.dataset
    if "kramers_kronig" in arrays:
        fig = kramers_kronig_figure(*arrays["kramers_kronig"], title=label)
    else:
        fig = not_applicable_figure("Kramers-Kronig check: needs measured E' and E''")
    fig.savefig(snakemake.output.kramers_kronig, dpi=110)
    plt.close(fig)
    if "residuals" in arrays:
        fig = van_gurp_palmen_figure(
            arrays.get("van_gurp_palmen"), arrays["residuals"], title=label
        )
    else:
        fig = not_applicable_figure("superposition check: needs two isotherms at least")
    fig.savefig(snakemake.output.superposition, dpi=110)
    plt.close(fig)
