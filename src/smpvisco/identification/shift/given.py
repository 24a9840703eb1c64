"""Shift laws fitted to given shift factors, and what the shifting step writes for a master curve.

The shift functions are fitted to given factors exactly as to the factors found by
shifting (weighted polynomial, WLF and Arrhenius, ``selected_fit`` polynomial | wlf |
arrhenius | best by AICc; :mod:`smpvisco.identification.shift.laws`). A master curve given
without them carries a(T) = 1: it is valid at T_ref only, which the metrics say
(``shift_known: false``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.formats.master_curve import MASTER_LABEL
from smpvisco.identification.shift.candidates import fit_shift_laws
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.laws import (
    LAWS,
    SELECTIONS,
    fit_metrics,
    select_law,
    shift_fit_content,
)


def _weights(factors) -> np.ndarray | None:
    std = factors["log10_aT_std"].to_numpy(dtype=float)
    if not np.all(np.isfinite(std)):
        return None
    floor = 0.1 * np.median(std[std > 0]) if np.any(std > 0) else 1.0
    return 1.0 / np.sqrt(std**2 + floor**2)


def fit_given_factors(factors, T_ref, polynomial_order=3, selected_fit="best", T_g=None) -> dict:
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
        :mod:`smpvisco.identification.shift.laws`).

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
    laws, problems = fit_shift_laws(
        T, y, _weights(factors), T_ref=float(T_ref), order=order, T_g=T_g
    )
    choice = select_law(laws, selected_fit)
    if laws[choice] is None:
        raise InputError(
            "shift factors",
            f"{choice} selected but it cannot be fitted to the factors: {problems[choice]}",
        )
    content = shift_fit_content(laws, choice, float(T_ref), selected_fit)
    return {**content, "shift_known": True, "source": "given shift factors"}


def master_curve_outputs(
    master: pd.DataFrame, T_ref, factors=None, *, polynomial_order=3, selected_fit="best", T_g=None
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
        shift_fit = fit_given_factors(factors, T_ref, polynomial_order, selected_fit, T_g=T_g)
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
