"""The ingest and shifting steps for every input format (``dataset.format``).

``segments`` and ``long`` are read by :mod:`smpvisco.identification.dataset` and shifted
by :mod:`smpvisco.identification.shift.time_domain`; ``frequency`` sweeps are read by
:mod:`smpvisco.identification.formats.sweeps` and shifted by
:mod:`smpvisco.identification.shift.frequency`; a ``master_curve`` (and its optional shift
factors) skips the shifting (:mod:`smpvisco.identification.shift.given`). A
frequency-domain master curve is carried to the time domain through a dense joint
least-squares Prony fit of E' and E'' (:func:`smpvisco.identification.frequency_prony.
time_domain_master`), on which spectrum and staircase run as on shifted segments.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.curve_noise import curve_noise
from smpvisco.identification.formats.domain import check_relaxation
from smpvisco.identification.formats.master_curve import MASTER_LABEL, read_master_curve
from smpvisco.identification.formats.shift_factors import read_shift_factors
from smpvisco.identification.formats.sweeps import read_frequency_sweeps
from smpvisco.identification.frequency_prony import time_domain_master
from smpvisco.identification.shift.frequency import shift_sweeps, sweep_noise
from smpvisco.identification.shift.given import master_curve_outputs
from smpvisco.identification.shift.time_domain import shift_segments


def frequency_frame(frame: pd.DataFrame) -> bool:
    """True when an ingested frame holds frequency-domain data (``omega_rad_s`` column)."""
    return "omega_rad_s" in frame.columns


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
        ``master_frequency`` (frequency inputs, else None), ``metrics``.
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


def ingest_by_format(files, dataset: dict, ingest: dict) -> tuple[pd.DataFrame, dict]:
    """Read a master curve or frequency sweeps into the frame ``segments.csv`` holds.

    Parameters
    ----------
    files : list of str
        The raw files of the dataset.
    dataset, ingest : dict
        The ``dataset`` and ``ingest`` config sections.

    Returns
    -------
    (pandas.DataFrame, dict)
        The frame (master curve: ``segment, temperature_C, time_s, modulus_MPa`` or the
        frequency columns) and an ingest report.
    """

    fmt = dataset["format"]
    if fmt == "master_curve":
        if len(files) != 1:
            raise InputError("dataset", f"master_curve needs one file, got {len(files)}", "path")
        master = read_master_curve(
            files[0],
            dataset.get("columns"),
            dataset.get("units"),
            dataset.get("sheet"),
            dataset.get("header_rows"),
        )
        master.insert(0, "segment", MASTER_LABEL)
        master.insert(1, "temperature_C", float("nan"))
        frame = master
    elif fmt == "frequency":
        frame = read_frequency_sweeps(files, {**dataset, **ingest})
        if frame["segment"].nunique() < 2:
            raise InputError(
                files[0],
                f"only one sweep ({frame['segment'].iloc[0]!r}) in the dataset: a master "
                "curve needs sweeps at two temperatures at least",
            )
    else:
        raise InputError("dataset", f"format {fmt!r} is read by smpvisco.identification.dataset")
    # the first modulus measured (a frequency file may give E'' or |E*| alone)
    modulus = next(
        frame[c]
        for c in ("modulus_MPa", "storage_MPa", "loss_MPa", "complex_MPa")
        if c in frame and frame[c].notna().any()
    )
    noise = curve_noise(frame) if fmt == "master_curve" else sweep_noise(frame)
    report = {
        "format": fmt,
        "files": [str(f) for f in files],
        "domain": "frequency" if frequency_frame(frame) else "time",
        "n_segments": int(frame["segment"].nunique()),
        "n_points": int(len(frame)),
        "temperature_min_C": _finite_or_none(frame["temperature_C"].min()),
        "temperature_max_C": _finite_or_none(frame["temperature_C"].max()),
        "modulus_min_MPa": float(modulus.min()),
        "modulus_max_MPa": float(modulus.max()),
        "noise": noise,
        # how each file was read (encoding, delimiter, header rows, channels measured,
        # temperature used) and each sweep's measured and set-point temperatures
        **frame.attrs.get("ingest", {}),
    }
    if "channels" in frame.attrs:
        report["channels"] = frame.attrs["channels"]
    return frame, report


def _finite_or_none(x):
    return float(x) if np.isfinite(x) else None
