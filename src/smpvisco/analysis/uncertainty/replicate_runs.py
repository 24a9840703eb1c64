"""Batches of bootstrap replicates: draw, identify, predict.

Replicate r draws from ``numpy.random.default_rng([seed, r])``: its numbers do not depend
on how replicates are batched into jobs, so a local run and a cluster run give the same
bytes.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.analysis.uncertainty.replicate_noise import ReplicateModel
from smpvisco.analysis.uncertainty.replicate_predictions import identification_predictions
from smpvisco.identification.chain import (
    identify,
)


def run_replicates(
    segments: pd.DataFrame,
    ingest_report: dict,
    config: dict,
    log10_t,
    replicates,
    *,
    seed: int,
    dataset_format: str = "segments",
    shift_factors=None,
) -> list[dict]:
    """Identify each replicate in ``replicates`` (indices) and return its
    :func:`identification_predictions` on the reduced times ``log10_t`` (no sweep: see
    :func:`with_sweep`).

    Parameters
    ----------
    segments : DataFrame
        The ingested data (any format: :class:`ReplicateModel`).
    ingest_report : dict
        The ingest report (its noise estimates).
    config : dict
        Sections ``mastercurve``, ``spectrum``, ``prony`` (and ``prony_least_squares``
        for the least-squares card).
    log10_t : array_like
        Reduced times of E(t).
    replicates : iterable of int
        Replicate indices; replicate r draws from ``default_rng([seed, r])``.
    seed : int
        ``uncertainty.seed``.
    dataset_format : str
        ``dataset.format``.
    shift_factors : str or Path, optional
        ``dataset.shift_factors`` (``master_curve``).

    Returns
    -------
    list of dict
    """
    model = ReplicateModel.of(segments, ingest_report, dataset_format, shift_factors)
    model = model.with_misfit(config)
    replicate_config = model.replicate_config(config)
    out = []
    for r in replicates:
        rng = np.random.default_rng([int(seed), int(r)])
        sample, factors = model.draw(rng)
        result = identify(
            sample,
            replicate_config,
            source=f"replicate {r}",
            dataset_format=dataset_format,
            shift_factors=factors,
            model_form=False,
        )
        prediction = model.at_data_temperatures(
            identification_predictions(result, log10_t, spectrum=config["spectrum"]), result
        )
        prediction["replicate"] = int(r)
        out.append(prediction)
    return out
