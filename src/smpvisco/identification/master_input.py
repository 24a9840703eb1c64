"""An already shifted master curve as input (``dataset.format: master_curve``).

The table (CSV or spreadsheet, :mod:`smpvisco.identification.tables`) holds one curve at
T_ref: ``time`` and ``modulus`` (relaxation), or ``frequency`` with ``storage`` and
``loss`` (or ``complex`` and ``tan_delta``). Shifting is skipped; the rest of the chain
runs on it. A frequency-domain master curve is carried to the time domain through a dense
joint least-squares Prony fit of E' and E'' (:func:`smpvisco.identification.frequency.
time_domain_master`), on which spectrum and staircase run as on shifted segments.

Optionally ``dataset.shift_factors`` names the shift factors the curve was built with
(columns ``temperature`` and ``log10_aT``, or ``aT``; an optional ``log10_aT_std``). The
shift functions are then fitted to them exactly as to the factors found by shifting
(weighted polynomial, WLF and Arrhenius, ``selected_fit`` polynomial | wlf | arrhenius |
best by AICc). Without
them the card carries a(T) = 1: it is valid at T_ref only, which the metrics say
(``shift_known: false``).
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification import tables
from smpvisco.identification.shift import ShiftFunction
from smpvisco.identification.tts import (
    LAWS,
    SELECTIONS,
    fit_metrics,
    fit_shift_laws,
    select_law,
    shift_fit_content,
)

MASTER_LABEL = "master"
SHIFT_NAMES = {
    "log10_aT": ("log10_at", "log10 at", "log10 a_t", "log a_t", "log at", "log(at)", "log10(at)"),
    "aT": ("at", "a_t", "a(t)", "shift factor"),
    "log10_aT_std": ("log10_at_std", "std", "log10 at std"),
}


def read_master_curve(
    path, columns: Mapping | None = None, units: Mapping | None = None, sheet=None
) -> pd.DataFrame:
    """The master-curve table in package units.

    Parameters
    ----------
    path : str or Path
        CSV or spreadsheet.
    columns, units : mapping, optional
        ``dataset.columns`` / ``dataset.units`` (role -> name / unit).
    sheet : str or int, optional
        Spreadsheet sheet.

    Returns
    -------
    pandas.DataFrame
        ``time_s, modulus_MPa`` (relaxation) or ``omega_rad_s, storage_MPa, loss_MPa``
        (frequency), sorted, with the domain in ``frame.attrs["domain"]``.
    """
    table = tables.read_table(path, sheet=sheet)
    time = tables.find_column(table, "time", columns)
    freq = tables.find_column(table, "frequency", columns)
    if (time is None) == (freq is None):
        raise InputError(
            path,
            "need exactly one of a time or a frequency column "
            f"(columns: {sorted(table.columns)}; map them in dataset.columns)",
        )
    if time is not None:
        modulus = _required(table, "modulus", columns)
        t = tables.numeric(table, time, "time", units)
        E = tables.numeric(table, modulus, "modulus", units)
        _positive(table, time, t)
        _positive(table, modulus, E)
        tables.check_relaxation(path, t, E)
        order = np.argsort(t, kind="stable")
        frame = pd.DataFrame({"time_s": t[order], "modulus_MPa": E[order]})
        frame.attrs["domain"] = "time"
        return frame
    from smpvisco.identification.frequency import storage_and_loss

    omega = tables.numeric(table, freq, "frequency", units)
    _positive(table, freq, omega)
    storage, loss = storage_and_loss(table, columns, units)
    tables.check_frequency(path, omega, storage)
    order = np.argsort(omega, kind="stable")
    frame = pd.DataFrame(
        {"omega_rad_s": omega[order], "storage_MPa": storage[order], "loss_MPa": loss[order]}
    )
    frame.attrs["domain"] = "frequency"
    return frame


def _required(table, role, columns) -> str:
    name = tables.find_column(table, role, columns)
    if name is None:
        raise InputError(
            table.source,
            f"no {role} column (columns: {sorted(table.columns)}; map it in dataset.columns)",
        )
    return name


def _positive(table, name, values) -> None:
    bad = np.flatnonzero(values <= 0)
    if bad.size:
        raise InputError(
            table.source, "must be positive", where=f"row {table.rows[bad[0]]}, column {name!r}"
        )


def read_shift_factors(path, columns: Mapping | None = None, units: Mapping | None = None):
    """Shift factors of a master curve: ``temperature_C, log10_aT, log10_aT_std``.

    Parameters
    ----------
    path : str or Path
        CSV or spreadsheet with ``temperature`` and ``log10_aT`` (or ``aT``) columns.
    columns, units : mapping, optional
        ``dataset.columns`` / ``dataset.units`` (for the temperature column).

    Returns
    -------
    pandas.DataFrame
        Sorted by temperature; ``log10_aT_std`` NaN where not given.
    """
    table = tables.read_table(path)
    temperature = _required(table, "temperature", columns)
    T = tables.numeric(table, temperature, "temperature", units)

    def first(role):
        return next((n for n in SHIFT_NAMES[role] if n in table.columns), None)

    log_name, a_name, std_name = first("log10_aT"), first("aT"), first("log10_aT_std")
    if log_name is not None:
        log10a = tables.numeric(table, log_name, "log10_aT")
    elif a_name is not None:
        a = tables.numeric(table, a_name, "aT")
        _positive(table, a_name, a)
        log10a = np.log10(a)
    else:
        raise InputError(path, f"no log10_aT or aT column (columns: {sorted(table.columns)})")
    std = tables.numeric(table, std_name, "std") if std_name else np.full(T.size, np.nan)
    if T.size < 2 or np.unique(T).size != T.size:
        raise InputError(path, "need at least two shift factors at distinct temperatures")
    order = np.argsort(T)
    return pd.DataFrame(
        {
            "segment": [f"T{k + 1}" for k in range(T.size)],
            "temperature_C": T[order],
            "log10_aT": log10a[order],
            "log10_aT_std": std[order],
        }
    )


def _weights(factors) -> np.ndarray | None:
    std = factors["log10_aT_std"].to_numpy(dtype=float)
    if not np.all(np.isfinite(std)):
        return None
    floor = 0.1 * np.median(std[std > 0]) if np.any(std > 0) else 1.0
    return 1.0 / np.sqrt(std**2 + floor**2)


def fit_given_factors(factors, T_ref, polynomial_order=3, selected_fit="best") -> dict:
    """Polynomial, WLF and Arrhenius shift functions fitted to given factors; the
    ``shift_fit`` dict (the law chosen as for shifting: configured, or lowest AICc).

    Parameters
    ----------
    factors : pandas.DataFrame
        From :func:`read_shift_factors`.
    T_ref : float
        Reference temperature (degC).
    polynomial_order : int
        Order of the polynomial shift function.
    selected_fit : str
        ``polynomial`` | ``wlf`` | ``arrhenius`` | ``best`` (lowest AICc,
        :mod:`smpvisco.identification.tts`).

    Returns
    -------
    dict
        ``results/mastercurve/shift_fit.json`` content.
    """
    if selected_fit not in SELECTIONS:
        raise InputError("mastercurve options", f"unknown selection {selected_fit!r}")
    T = factors["temperature_C"].to_numpy(dtype=float)
    y = factors["log10_aT"].to_numpy(dtype=float)
    order = min(int(polynomial_order), T.size - 1)
    laws, problems = fit_shift_laws(T, y, _weights(factors), T_ref=float(T_ref), order=order)
    choice = select_law(laws, selected_fit)
    if laws[choice] is None:
        raise InputError(
            "shift factors",
            f"{choice} selected but it cannot be fitted to the factors: {problems[choice]}",
        )
    content = shift_fit_content(laws, choice, float(T_ref), selected_fit)
    return {**content, "shift_known": True, "source": "given shift factors"}


def master_curve_outputs(
    master: pd.DataFrame, T_ref, factors=None, *, polynomial_order=3, selected_fit="best"
) -> dict:
    """What the shifting step writes, for a master-curve input (shifting skipped).

    Parameters
    ----------
    master : pandas.DataFrame
        ``time_s, modulus_MPa`` at T_ref (a frequency master curve is converted first).
    T_ref : float
        Its reference temperature (degC).
    factors : pandas.DataFrame, optional
        Shift factors it was built with (:func:`read_shift_factors`).
    polynomial_order, selected_fit
        As for shifting (``mastercurve`` config).

    Returns
    -------
    dict
        ``factors``, ``shift_fit``, ``master_curve`` (frames / dict) and ``metrics``.
    """
    if factors is None:
        zero = ShiftFunction.polynomial([0.0]).to_dict()
        shift_fit = {
            **{name: None for name in LAWS},
            "polynomial": zero,
            "selected": "polynomial",
            "T_ref": float(T_ref),
            "fits": {name: None for name in LAWS},
            "selection": None,
            "shift_known": False,
            "source": "none given: a(T) = 1, the card holds at T_ref only",
        }
        factors = pd.DataFrame(
            {
                "segment": [MASTER_LABEL],
                "temperature_C": [float(T_ref)],
                "log10_aT": [0.0],
                "log10_aT_std": [0.0],
            }
        )
    else:
        shift_fit = fit_given_factors(factors, T_ref, polynomial_order, selected_fit)
    curve = pd.DataFrame(
        {
            "segment": MASTER_LABEL,
            "temperature_C": float(T_ref),
            "log10_t_reduced": np.log10(master["time_s"].to_numpy(dtype=float)),
            "log10_E": np.log10(master["modulus_MPa"].to_numpy(dtype=float)),
        }
    )
    metrics = {
        "input": "master_curve",
        "n_segments": 0,
        "T_ref": float(T_ref),
        **fit_metrics(shift_fit),
        "shift_known": shift_fit["shift_known"],
        "n_shift_factors": int(len(factors)) if shift_fit["shift_known"] else 0,
    }
    return {"factors": factors, "shift_fit": shift_fit, "master_curve": curve, "metrics": metrics}


# --------------------------------------------------------------------------- dispatch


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
    from smpvisco.identification import frequency
    from smpvisco.identification.tts import shift_segments

    T_ref = float(mastercurve["T_ref"])
    if dataset_format in ("segments", "long"):
        for label, seg in frame.groupby("segment", sort=False):
            tables.check_relaxation(source, seg["time_s"], seg["modulus_MPa"], str(label))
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
        out = frequency.shift_sweeps(frame, T_ref, source=source, **options)
        out["master_curve"], fit = frequency.time_domain_master(out["master_frequency"], T_ref)
        out["metrics"].update(_conversion_metrics(fit))
        return out
    if dataset_format != "master_curve":
        raise InputError("dataset", f"unknown format {dataset_format!r}", where="format")
    if isinstance(shift_factors, pd.DataFrame):  # read already (bootstrap replicates)
        factors = shift_factors
    else:
        factors = None if not shift_factors else read_shift_factors(shift_factors)
    options = {k: mastercurve[k] for k in ("polynomial_order", "selected_fit") if k in mastercurve}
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
    curve, fit = frequency.time_domain_master(master_frequency, T_ref)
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
    from smpvisco.identification import frequency

    fmt = dataset["format"]
    if fmt == "master_curve":
        if len(files) != 1:
            raise InputError("dataset", f"master_curve needs one file, got {len(files)}", "path")
        master = read_master_curve(
            files[0], dataset.get("columns"), dataset.get("units"), dataset.get("sheet")
        )
        master.insert(0, "segment", MASTER_LABEL)
        master.insert(1, "temperature_C", float("nan"))
        frame = master
    elif fmt == "frequency":
        frame = frequency.read_frequency_sweeps(files, {**dataset, **ingest})
    else:
        raise InputError("dataset", f"format {fmt!r} is read by smpvisco.identification.ingest")
    modulus = frame["modulus_MPa"] if "modulus_MPa" in frame else frame["storage_MPa"]
    noise = curve_noise(frame) if fmt == "master_curve" else frequency.sweep_noise(frame)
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
    }
    return frame, report


def local_cubic_residuals(x, y) -> np.ndarray:
    """Residual of each point from the cubic through its two neighbours on either side,
    scaled to the point noise: ``e_i = (y_i - p_i(x_i)) / sqrt(1 + sum_j w_ij^2)`` with
    ``p_i(x_i) = sum_j w_ij y_j`` (Lagrange weights), so that for independent noise of one
    sigma each has variance sigma^2 (a difference-based estimate, as Gasser, Sroka and
    Jennen-Steinmetz's with neighbours on one side each; the cubic makes it exact for a
    curve whose shape over four sampling steps is cubic, where the straight line through
    two neighbours would count the curvature of a glass transition as noise). Points
    whose stencil holds coinciding x are skipped.

    Parameters
    ----------
    x, y : array_like
        The curve, sorted by x.

    Returns
    -------
    numpy.ndarray
        One scaled residual per usable point (the two at each end have no stencil).
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.size < 5:
        return np.empty(0)
    centre = np.arange(2, x.size - 2)
    nodes = np.stack([centre - 2, centre - 1, centre + 1, centre + 2])  # (4, m)
    xn = x[nodes]
    ok = np.all(np.diff(xn, axis=0) > 0, axis=0) & (xn[1] < x[centre]) & (x[centre] < xn[2])
    xn, nodes, centre = xn[:, ok], nodes[:, ok], centre[ok]
    w = np.ones_like(xn)
    for j in range(4):
        for k in range(4):
            if k != j:
                w[j] *= (x[centre] - xn[k]) / (xn[j] - xn[k])
    e = y[centre] - np.sum(w * y[nodes], axis=0)
    return e / np.sqrt(1.0 + np.sum(w * w, axis=0))


def curve_noise(frame: pd.DataFrame) -> dict:
    """Noise of a given master curve: sigma of log10 E (time domain) or of log10 E' and
    log10 E'' (frequency domain; with the correlation of the two channels), from the
    residuals of the local cubic through each point's neighbours in log-log
    (:func:`local_cubic_residuals`).

    Parameters
    ----------
    frame : pandas.DataFrame
        :func:`read_master_curve`'s frame (sorted by time or frequency).

    Returns
    -------
    dict
        ``log10_E`` or ``log10_storage``, ``log10_loss`` and ``correlation``: standard
        deviations per point (decades) and the residual correlation.
    """
    if "omega_rad_s" not in frame:
        x = np.log10(frame["time_s"].to_numpy(float))
        e = local_cubic_residuals(x, np.log10(frame["modulus_MPa"].to_numpy(float)))
        return {"log10_E": float(np.sqrt(np.mean(e**2))) if e.size else float("nan")}
    x = np.log10(frame["omega_rad_s"].to_numpy(float))
    e = [
        local_cubic_residuals(x, np.log10(frame[c].to_numpy(float)))
        for c in ("storage_MPa", "loss_MPa")
    ]
    sigma = [float(np.sqrt(np.mean(r**2))) if r.size else float("nan") for r in e]
    scale = sigma[0] * sigma[1] * e[0].size
    return {
        "log10_storage": sigma[0],
        "log10_loss": sigma[1],
        "correlation": float(e[0] @ e[1]) / scale if scale > 0 else 0.0,
    }


def _finite_or_none(x):
    return float(x) if np.isfinite(x) else None


def temperature_range(dma: dict, temperatures) -> tuple[float, float]:
    """(T_min, T_max) of the DMA sweep prediction: the config's, or the data's span.

    Parameters
    ----------
    dma : dict
        The ``dma`` config section; ``T_min`` / ``T_max`` null take the data's span (the
        measured segment or sweep temperatures), rounded inwards to the ``dT`` grid (a
        multiple of dT from a multiple of dT, so the sweep grid fits it exactly).
    temperatures : array_like
        Temperatures of the shift factors (degC).

    Returns
    -------
    (float, float)
    """
    T = np.asarray(temperatures, dtype=float)
    dT = float(dma.get("dT") or 0.5)
    lo = float(np.ceil(T.min() / dT - 1e-9) * dT) if dma.get("T_min") is None else dma["T_min"]
    lo = float(lo)
    if dma.get("T_max") is not None:
        hi = float(dma["T_max"])
    else:
        hi = lo + float(np.floor((T.max() - lo) / dT + 1e-9) * dT)
    if not hi > lo:
        raise InputError(
            "dma options",
            f"no temperature range ({lo:g}..{hi:g} degC): a master curve without shift "
            "factors holds at T_ref only; give dma.T_min and dma.T_max or the shift factors",
            "T_min",
        )
    return lo, hi
