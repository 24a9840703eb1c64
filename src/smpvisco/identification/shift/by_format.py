"""The shifting step for every input format (``dataset.format``).

``segments`` and ``long`` are shifted by :mod:`smpvisco.identification.shift.time_domain`,
``frequency`` sweeps by :mod:`smpvisco.identification.shift.frequency`; a ``master_curve``
(and its optional shift factors) skips the shifting (:mod:`smpvisco.identification.shift.
given`). A frequency-domain master curve is carried to the time domain through a dense
joint least-squares Prony fit of E' and E'' (:func:`smpvisco.identification.frequency_prony.
time_domain_master`), on which spectrum and staircase run as on shifted segments.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.domain import check_relaxation, frequency_frame
from smpvisco.identification.formats.master_curve import MASTER_LABEL
from smpvisco.identification.formats.shift_factors import read_shift_factors
from smpvisco.identification.frequency_prony import time_domain_master
from smpvisco.identification.shift.frequency import shift_sweeps
from smpvisco.identification.shift.given import master_curve_outputs
from smpvisco.identification.shift.time_domain import shift_segments


def shift_by_format(
    frame: pd.DataFrame,
    dataset_format: str,
    mastercurve: dict,
    *,
    shift_factors=None,
    source="segments",
) -> dict:
    """The shifting step for every input format; what ``shift_mastercurve`` writes.

    Parameters
    ----------
    frame : pandas.DataFrame
        The ingested data: segments (``time_s, modulus_MPa``), one master curve, or
        frequency sweeps (``omega_rad_s, storage_MPa, loss_MPa``).
    dataset_format : str
        ``segments`` | ``long`` | ``master_curve`` | ``frequency``.
    mastercurve : dict
        The ``mastercurve`` config section.
    shift_factors : str, Path or DataFrame, optional
        master_curve only: the shift factors the curve was built with (a file, or the frame
        :func:`read_shift_factors` gives).
    source : str
        Names the input in error messages.

    Returns
    -------
    dict
        ``factors``, ``shift_fit``, ``master_curve`` (time domain, at T_ref),
        ``master_frequency`` (frequency inputs, else None), ``metrics`` and
        ``factor_covariance`` (the shifted factors' covariance; None for given factors).
    """
    out = _shift_by_format(
        frame, dataset_format, mastercurve, shift_factors=shift_factors, source=source
    )
    # the run's own temperature range (the report prints it; dma.T_min/T_max null take it)
    temperatures = out["factors"]["temperature_C"]
    out["metrics"]["temperature_min_C"] = float(temperatures.min())
    out["metrics"]["temperature_max_C"] = float(temperatures.max())
    return out


def _shift_by_format(frame, dataset_format, mastercurve, *, shift_factors, source) -> dict:

    T_ref = float(mastercurve["T_ref"])
    if dataset_format in ("segments", "long"):
        for label, seg in frame.groupby("segment", sort=False):
            check_relaxation(source, seg["time_s"], seg["modulus_MPa"], str(label))
        result = shift_segments(frame, source=source, **mastercurve)
        return {
            "factors": result.factors,
            "shift_fit": result.shift_fit_dict(),
            "master_curve": result.master_curve,
            "master_frequency": None,
            "metrics": result.metrics(),
            "factor_covariance": result.covariance,
        }
    if dataset_format == "frequency":
        options = {k: v for k, v in mastercurve.items() if k != "T_ref"}
        out = shift_sweeps(frame, T_ref, source=source, **options)
        out["master_curve"], fit = time_domain_master(out["master_frequency"], T_ref)
        out["metrics"].update(_conversion_metrics(fit))
        return out
    if dataset_format != "master_curve":
        raise InputError("dataset", f"unknown format {dataset_format!r}", where="format")
    if isinstance(shift_factors, pd.DataFrame):  # read already (bootstrap replicates)
        factors = shift_factors
    else:
        factors = None if not shift_factors else read_shift_factors(shift_factors)
    options = {
        k: mastercurve[k] for k in ("polynomial_order", "selected_fit", "T_g") if k in mastercurve
    }
    if not frequency_frame(frame):
        out = master_curve_outputs(frame, T_ref, factors, **options)
        out["master_frequency"] = None
        return out
    master_frequency = pd.DataFrame(
        {
            "segment": MASTER_LABEL,
            "temperature_C": T_ref,
            "log10_omega_reduced": np.log10(frame["omega_rad_s"].to_numpy(float)),
            "log10_storage": np.log10(frame["storage_MPa"].to_numpy(float)),
            "log10_loss": np.log10(frame["loss_MPa"].to_numpy(float)),
        }
    )
    curve, fit = time_domain_master(master_frequency, T_ref)
    time_frame = pd.DataFrame(
        {"time_s": 10.0 ** curve["log10_t_reduced"], "modulus_MPa": 10.0 ** curve["log10_E"]}
    )
    out = master_curve_outputs(time_frame, T_ref, factors, **options)
    out["master_frequency"] = master_frequency
    out["metrics"].update(_conversion_metrics(fit))
    return out


def _conversion_metrics(fit) -> dict:
    return {
        "frequency_to_time_n_terms": int(fit.tau.size),
        "frequency_fit_rms_log10_storage": fit.rms_log10_storage,
        "frequency_fit_rms_log10_loss": fit.rms_log10_loss,
    }
