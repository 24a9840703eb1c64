"""The identification chain in memory: prepared segments -> shift -> spectrum -> Prony card.

The workflow runs these steps as separate rules with an artifact after each; the bootstrap
replicates (``smpvisco.analysis.bootstrap``) and library users need the same chain
without files. Both call the same package functions with the same config sections, so a
replicate is identified exactly as the data are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.identification import spectrum as sp
from smpvisco.identification.prony import PronyFit, prony_from_config
from smpvisco.identification.tts import ShiftResult, shift_segments


@dataclass(frozen=True)
class Identification:
    """What one pass of the chain gives: the shift result and the Prony fit."""

    shift: ShiftResult
    poly: sp.LogPolynomial
    prony: PronyFit

    @property
    def series(self):
        return self.prony.series


def identify(segments: pd.DataFrame, config: dict, source: str = "segments") -> Identification:
    """Run shift, log-log polynomial and staircase on prepared segments.

    Parameters
    ----------
    segments : DataFrame
        ``segment, temperature_C, time_s, modulus_MPa`` as written by the ingest step.
    config : dict
        The workflow config (sections ``mastercurve``, ``spectrum``, ``prony``).
    source : str
        Name of the input in error messages.

    Returns
    -------
    Identification
    """
    shift = shift_segments(segments, source=source, **config["mastercurve"])
    master = shift.master_curve
    log10_t = master["log10_t_reduced"].to_numpy()
    log10_E = master["log10_E"].to_numpy()
    spectrum = config["spectrum"]
    poly = sp.fit_log_polynomial(log10_t, log10_E, spectrum["polynomial_order"], source=source)
    fit = prony_from_config(
        log10_t,
        log10_E,
        shift.shift_function,
        config["mastercurve"]["T_ref"],
        config["prony"],
        spectrum,
        poly=poly,
        source=source,
    )
    return Identification(shift=shift, poly=poly, prony=fit)


def master_curve_arrays(result: Identification) -> tuple[np.ndarray, np.ndarray]:
    """``(log10_t_reduced, log10_E)`` of the shifted data."""
    master = result.shift.master_curve
    return master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy()
