"""Coverage of the prediction bands on real data, without a truth: leave one isotherm out.

For each isotherm k the whole identification (shift, spectrum, card:
:func:`smpvisco.identification.chain.identify`) runs on the other isotherms; the card and its
shift law then predict isotherm k's measured curve (E'(omega) and E''(omega) of a sweep, E(t)
of a relaxation segment) at its temperature, with a band, and the measured points inside the
band are counted. The data k never entered the prediction, so the count is a coverage
frequency measured on real data.

The band of a predicted point, in log10 of the modulus, is +-z sigma with z the normal
quantile of the level and

    sigma^2 = (slope * sigma_law)^2 + sigma_local^2,

- ``sigma_law``: the fold's own shift-law sigma at T_k: the RMS of the leave-one-out
  prediction errors of its selected law over the fold's factors, with the Akaike-weighted
  spread between laws in quadrature (:mod:`smpvisco.identification.shift.law_crossval`):
  where a left-out isotherm sits along the axis, measured as exactly that; ``slope`` =
  d log10 E / d log10 (time or frequency) of the card there. A second band takes the
  factors' own std out of the leave-one-out RMS (the law's model-form sigma): narrower,
  since it trusts the factors' std, which the chain's chi^2 scales;
- ``sigma_local``: the RMS residual of the fold's master curve about its card within
  ``LOCAL_HALF_WINDOW`` decades of the predicted point's reduced time or frequency (at least
  ``LOCAL_MIN_POINTS`` nearest points): the card's local misfit and the points' noise.

The points of one isotherm share its shift error and are not independent: beside the
Clopper-Pearson interval of all points (which treats them as independent and is too narrow),
the interval of the mean of the per-isotherm fractions from resampling the isotherms is
given (:func:`~smpvisco.analysis.uncertainty.coverage_statistics.realisation_bootstrap_interval`).
"""

from __future__ import annotations

import math
import time

import numpy as np
import pandas as pd
from scipy.stats import norm

from smpvisco.analysis.uncertainty.coverage_statistics import (
    ACCEPTANCE,
    clopper_pearson,
    realisation_bootstrap_interval,
)
from smpvisco.core.errors import InputError
from smpvisco.identification import dma
from smpvisco.identification.chain import TIME_DOMAIN_FORMATS, identify
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.law_crossval import (
    choice_spread,
    model_form_record,
)

LOCAL_HALF_WINDOW = 0.5  # decades of reduced time or frequency
LOCAL_MIN_POINTS = 5
SLOPE_STEP = 0.01  # decades, central difference of the card's log-log slope
LEVELS = (0.9,)


def _law_sigma(shifted, mastercurve: dict, T: float) -> tuple[float, float]:
    """The law sigma at T of a fold's shift step, with the selected law's leave-one-out
    RMS and (second) with its model-form sigma (the factors' noise taken out); each
    combined with the spread between laws."""
    record = model_form_record(
        shifted.factors,
        shifted.shift_fit,
        shifted.metrics.get("chain_chi2_reduced"),
        order=int(mastercurve.get("polynomial_order", 3)),
        T_g=mastercurve.get("T_g"),
        laws=(shifted.shift_fit["selected"],),
    )
    weights = record["akaike_weights"]
    functions = {
        name: ShiftFunction.from_dict(shifted.shift_fit[name])
        for name in {*weights, record["selected"]}
    }
    choice = float(choice_spread(functions, weights, record["selected"], np.array([T]))[0])
    own = record["selected_model_form_sigma"]
    loo = (record["laws"].get(record["selected"]) or {}).get("loo_rms", float("nan"))
    return math.hypot(loo, choice), math.hypot(own, choice)


def _local_sigma(x_master, residual, x) -> np.ndarray:
    """RMS of ``residual`` within ``LOCAL_HALF_WINDOW`` of each x (at least the
    ``LOCAL_MIN_POINTS`` nearest)."""
    distance = np.abs(x_master[None, :] - np.asarray(x, dtype=float)[:, None])
    k = min(LOCAL_MIN_POINTS, x_master.size)
    nearest = np.sort(distance, axis=1)[:, k - 1 : k]
    near = distance <= np.maximum(LOCAL_HALF_WINDOW, nearest)
    return np.sqrt((near * residual[None, :] ** 2).sum(axis=1) / near.sum(axis=1))


def _frequency_channels(series, rest_master: pd.DataFrame, held: pd.DataFrame, T_ref, a_pred):
    """Per channel of a sweep: (measured, predicted, slope, sigma_local) in log10 MPa."""
    omega = held["omega_rad_s"].to_numpy(dtype=float)
    x_master = rest_master["log10_omega_reduced"].to_numpy(dtype=float)

    # a fitted law need not be 0 at T_ref (the polynomial is not pinned there): its value
    # there is taken out, so that card() is the card at the reduced frequency itself
    at_ref = float(series.shift.log10a(T_ref))

    def card(log10_omega_reduced):
        w = 10.0 ** (np.asarray(log10_omega_reduced, dtype=float) - at_ref)
        storage, loss, _ = dma.dynamic_moduli(series, w, T_ref)
        return np.log10(storage), np.log10(loss)

    x = np.log10(omega) + a_pred
    master_pred = card(x_master)
    at, up, down = card(x), card(x + SLOPE_STEP), card(x - SLOPE_STEP)
    out = {}
    for c, (column, master_column) in enumerate(
        (("storage_MPa", "log10_storage"), ("loss_MPa", "log10_loss"))
    ):
        if column not in held or master_column not in rest_master:
            continue
        measured = np.log10(held[column].to_numpy(dtype=float))
        master_y = rest_master[master_column].to_numpy(dtype=float)
        use = np.isfinite(master_y)
        if not np.any(np.isfinite(measured)) or not np.any(use):
            continue
        local = _local_sigma(x_master[use], master_y[use] - master_pred[c][use], x)
        slope = (up[c] - down[c]) / (2 * SLOPE_STEP)
        out[column] = (measured, at[c], slope, local)
    return out


def _time_channels(series, rest_master: pd.DataFrame, held: pd.DataFrame, a_pred):
    """The relaxation modulus of a segment: (measured, predicted, slope, sigma_local)."""
    log10_t = np.log10(held["time_s"].to_numpy(dtype=float))
    x_master = rest_master["log10_t_reduced"].to_numpy(dtype=float)

    def card(log10_t_reduced):
        return np.log10(series.relaxation_modulus(10.0 ** np.asarray(log10_t_reduced)))

    x = log10_t - a_pred
    residual = rest_master["log10_E"].to_numpy(dtype=float) - card(x_master)
    slope = (card(x + SLOPE_STEP) - card(x - SLOPE_STEP)) / (2 * SLOPE_STEP)
    measured = np.log10(held["modulus_MPa"].to_numpy(dtype=float))
    return {"modulus_MPa": (measured, card(x), slope, _local_sigma(x_master, residual, x))}


def hold_out(frame: pd.DataFrame, label, config: dict, dataset_format: str) -> dict:
    """One fold: identify without isotherm ``label`` and predict it (module docstring).

    Returns
    -------
    dict
        ``segment``, ``temperature_C``, the predicted ``log10_aT``, ``law_sigma`` (the
        fold's law's leave-one-out RMS with the spread between laws), ``model_form_sigma``
        (the same with the factors' noise taken out) and per channel the measured and
        predicted log10 moduli with their ``sigma`` (``z`` = (measured - predicted) /
        sigma; ``z_model_form`` with ``model_form_sigma`` in place of ``law_sigma``).
    """
    held = frame[frame["segment"].astype(str) == str(label)]
    rest = frame[frame["segment"].astype(str) != str(label)]
    T = float(held["temperature_C"].mean())
    # the fold's law sigma is the selected law's alone (_law_sigma), not the step's record
    result = identify(
        rest,
        config,
        source=f"without isotherm {label}",
        dataset_format=dataset_format,
        model_form=False,
    )
    series = result.series
    a_pred = float(series.shift.log10a(T))
    law_sigma, model_form_sigma = _law_sigma(result.shift, config["mastercurve"], T)
    if dataset_format in TIME_DOMAIN_FORMATS:
        channels = _time_channels(series, result.shift.master_curve, held, a_pred)
    else:
        T_ref = result.shift.T_ref
        channels = _frequency_channels(series, result.master_frequency, held, T_ref, a_pred)
    out = {
        "segment": str(label),
        "temperature_C": T,
        "log10_aT": a_pred,
        "law_sigma": law_sigma,
        "model_form_sigma": model_form_sigma,
        "selected": result.shift.shift_fit["selected"],
        "channels": {},
    }
    for name, (measured, predicted, slope, local) in channels.items():
        sigma = np.hypot(slope * law_sigma, local)
        sigma_model_form = np.hypot(slope * model_form_sigma, local)
        out["channels"][name] = {
            "measured": measured.tolist(),
            "predicted": predicted.tolist(),
            "sigma": sigma.tolist(),
            "sigma_local": local.tolist(),
            "slope": slope.tolist(),
            "z": ((measured - predicted) / sigma).tolist(),
            "z_model_form": ((measured - predicted) / sigma_model_form).tolist(),
        }
    return out


def coverage_summary(folds: list[dict], levels=LEVELS, key: str = "z") -> dict:
    """Coverage per level and channel of the band whose z-scores are ``key``: counts,
    Clopper-Pearson and isotherm-bootstrap intervals, and whether the 90 % band's
    coverage is in the acceptance range."""
    out = {}
    channels = sorted({name for fold in folds for name in fold["channels"]})
    for level in levels:
        pct = int(round(100 * level))
        z_level = float(norm.ppf(0.5 + level / 2))
        entry = {}
        for name in [*channels, "all"]:
            names = channels if name == "all" else [name]
            fractions, inside, total = [], 0, 0
            for fold in folds:
                z = np.concatenate(
                    [
                        np.asarray(fold["channels"][c][key], float)
                        for c in names
                        if c in fold["channels"]
                    ]
                    or [np.array([])]
                )
                z = z[np.isfinite(z)]
                if not z.size:
                    continue
                k = int(np.count_nonzero(np.abs(z) <= z_level))
                inside, total = inside + k, total + z.size
                fractions.append(k / z.size)
            if not total:
                continue
            coverage = inside / total
            lo, hi = ACCEPTANCE.get(pct, (level, level))
            entry[name] = {
                "inside": inside,
                "points": total,
                "isotherms": len(fractions),
                "coverage": coverage,
                "interval_points": list(clopper_pearson(inside, total)),
                "interval_isotherms": list(realisation_bootstrap_interval(fractions)),
                "in_acceptance": bool(lo <= coverage <= hi),
            }
        out[str(pct)] = entry
    return out


def leave_one_isotherm_out(frame: pd.DataFrame, config: dict, dataset_format: str) -> dict:
    """Every fold of :func:`hold_out` and :func:`coverage_summary`, with the CPU time.

    Parameters
    ----------
    frame : DataFrame
        The ingested data (``results/segments/segments.csv``): raw segments or sweeps.
    config : dict
        The workflow config (``mastercurve``, ``spectrum``, ``prony``,
        ``prony_least_squares``).
    dataset_format : str
        ``dataset.format`` (``master_curve`` has no isotherms to leave out).

    Returns
    -------
    dict
        ``folds``, ``coverage``, ``cpu_seconds``, ``skipped`` (isotherm -> why the others
        cannot be identified without it: in the time domain, neighbours that share no
        modulus once it is gone) and how the band was formed.
    """
    if dataset_format == "master_curve":
        raise ValueError("a given master curve has no isotherms to leave out")
    start = time.process_time()
    labels = list(dict.fromkeys(frame.sort_values("temperature_C")["segment"].astype(str)))
    folds, skipped = [], {}
    for label in labels:
        try:
            folds.append(hold_out(frame, label, config, dataset_format))
        except InputError as exc:  # e.g. its neighbours share no modulus without it
            skipped[label] = str(exc)
    return {
        "folds": folds,
        "coverage": coverage_summary(folds),
        "coverage_model_form_sigma": coverage_summary(folds, key="z_model_form"),
        "cpu_seconds": time.process_time() - start,
        "n_isotherms": len(labels),
        "skipped": skipped,
        "how": "each isotherm left out of the whole identification and predicted by the "
        "card of the others; band +-z sigma in log10 modulus, sigma^2 = (slope x law "
        "sigma)^2 + local RMS residual of the others' master curve about their card^2; law "
        "sigma = leave-one-out RMS of the others' law (coverage) or its model-form sigma, "
        "the factors' std taken out (coverage_model_form_sigma)",
    }


def factor_zscores(factors: pd.DataFrame, independent: pd.DataFrame, tolerance_C: float = 2.0):
    """z = (ours - theirs) / our std at the temperatures both sets hold (within
    ``tolerance_C``), the reference (std 0) left out; both must share T_ref.

    Returns
    -------
    dict
        ``temperature_C``, ``difference``, ``z`` per matched factor, ``rms_z`` and
        ``rms_difference``.
    """
    ours_T = factors["temperature_C"].to_numpy(dtype=float)
    theirs_T = independent["temperature_C"].to_numpy(dtype=float)
    rows = []
    for i, T in enumerate(ours_T):
        j = int(np.argmin(np.abs(theirs_T - T)))
        std = float(factors["log10_aT_std"].iloc[i])
        if abs(theirs_T[j] - T) > tolerance_C or not std > 0:
            continue
        diff = float(factors["log10_aT"].iloc[i] - independent["log10_aT"].iloc[j])
        rows.append((float(T), diff, diff / std))
    T_match, diff, z = (np.array(c) for c in zip(*rows, strict=True)) if rows else ([], [], [])
    return {
        "temperature_C": list(map(float, T_match)),
        "difference": list(map(float, diff)),
        "z": list(map(float, z)),
        "rms_z": float(np.sqrt(np.mean(np.square(z)))) if rows else float("nan"),
        "rms_difference": float(np.sqrt(np.mean(np.square(diff)))) if rows else float("nan"),
    }
