"""Prony series fitted to E' and E'' jointly, and the time-domain master curve it gives.

E'(omega) = E_eq + sum E_i x_i^2/(1 + x_i^2), E'' = sum E_i x_i/(1 + x_i^2),
x_i = omega tau_i: non-negative moduli fitted to log10 E' and log10 E'' jointly on a
fixed log-uniform tau grid, by the same Gauss-Newton NNLS steps as
:mod:`smpvisco.identification.least_squares_grid`. The time-domain master curve the rest of the
chain reads (spectrum, staircase, figures) is E(t) of a dense such fit (``dense_per_decade``
terms per decade) on t = 1/omega over the span of the shifted data
(:func:`time_domain_master`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd
from scipy.optimize import nnls

from smpvisco.identification.kramers_kronig import log_nnls, prony_design

LN10 = math.log(10.0)


_MAX_GAUSS_NEWTON = 30


@dataclass(frozen=True, eq=False)
class FrequencyFit:
    """Non-negative Prony moduli fitted to E' and E'' jointly on a fixed tau grid."""

    tau: np.ndarray  # s, descending
    E: np.ndarray  # MPa
    E_eq: float
    rms_log10_storage: float
    rms_log10_loss: float

    def relaxation_modulus(self, t):
        t = np.asarray(t, dtype=float)
        return self.E_eq + np.exp(-t[:, None] / self.tau[None, :]) @ self.E


def _design(omega, tau):
    x = omega[:, None] * tau[None, :]
    storage = np.column_stack([np.ones_like(omega), x * x / (1.0 + x * x)])
    loss = np.column_stack([np.zeros_like(omega), x / (1.0 + x * x)])
    return storage, loss


def fit_frequency_prony(log10_omega, log10_storage, log10_loss, tau, E_eq=None) -> FrequencyFit:
    """Joint least-squares fit of log10 E' and log10 E'' (Gauss-Newton NNLS steps).

    Parameters
    ----------
    log10_omega : array_like
        Reduced angular frequencies (rad/s).
    log10_storage, log10_loss : array_like
        The shifted moduli (MPa).
    tau : array_like
        Relaxation times (s), descending.
    E_eq : float, optional
        Equilibrium modulus held fixed (None: fitted, >= 0).

    Returns
    -------
    FrequencyFit
    """
    omega = 10.0 ** np.asarray(log10_omega, dtype=float)
    tau = np.asarray(tau, dtype=float)
    ys = np.asarray(log10_storage, dtype=float), np.asarray(log10_loss, dtype=float)
    S, L = _design(omega, tau)
    A = np.vstack([S, L])
    fixed = np.zeros(A.shape[0])
    if E_eq is not None:  # E_eq enters E' only
        fixed[: omega.size] = float(E_eq)
        A = A[:, 1:]
    target = np.concatenate(ys) * LN10
    model = 10.0 ** np.concatenate(ys)
    best, best_rms = None, math.inf
    for _ in range(_MAX_GAUSS_NEWTON):
        rhs = 1.0 + target - np.log(model) - fixed / model
        x, _ = nnls(A / model[:, None], rhs, maxiter=50 * A.shape[1])
        candidate = np.maximum(fixed + A @ x, 1e-300)
        rms = float(np.sqrt(np.mean((np.log10(candidate) - target / LN10) ** 2)))
        if not rms < best_rms * (1.0 - 1e-6):
            if rms < best_rms:
                best, best_rms = x, rms
            break
        best, best_rms, model = x, rms, candidate
    m = omega.size
    fitted = np.log10(np.maximum(fixed + A @ best, 1e-300))
    if E_eq is not None:
        best = np.concatenate([[float(E_eq)], best])
    return FrequencyFit(
        tau,
        best[1:],
        float(best[0]),
        float(np.sqrt(np.mean((fitted[:m] - ys[0]) ** 2))),
        float(np.sqrt(np.mean((fitted[m:] - ys[1]) ** 2))),
    )


def time_domain_master(
    master_frequency: pd.DataFrame, T_ref, dense_per_decade=3.0, points_per_decade=20
) -> tuple[pd.DataFrame, FrequencyFit]:
    """E(t) at T_ref from the shifted sweeps, through a dense joint Prony fit.

    Parameters
    ----------
    master_frequency : pandas.DataFrame
        ``log10_omega_reduced, log10_storage, log10_loss`` (from :func:`shift_sweeps`).
    T_ref : float
        Reference temperature (degC), written in the frame.
    dense_per_decade : float
        Terms per decade of the conversion fit.
    points_per_decade : int
        Sampling of the time-domain curve, t = 1/omega over the data span.

    Returns
    -------
    (pandas.DataFrame, FrequencyFit)
        ``segment, temperature_C, log10_t_reduced, log10_E`` and the conversion fit.
    """
    lw = master_frequency["log10_omega_reduced"].to_numpy(float)
    lo, hi = -lw.max(), -lw.min()  # log10 t = -log10 omega
    n = max(2, math.ceil(dense_per_decade * (hi - lo)) + 1)
    tau = 10.0 ** np.linspace(hi, lo, n)
    loss = master_frequency["log10_loss"].to_numpy(float)
    if np.all(np.isfinite(loss)):
        fit = fit_frequency_prony(lw, master_frequency["log10_storage"], loss, tau)
    else:  # E' alone was measured: the conversion fits it alone
        fit = _storage_only_fit(lw, master_frequency["log10_storage"].to_numpy(float), tau)
    log10_t = np.linspace(lo, hi, max(4, math.ceil(points_per_decade * (hi - lo)) + 1))
    curve = pd.DataFrame(
        {
            "segment": "from_frequency",
            "temperature_C": float(T_ref),
            "log10_t_reduced": log10_t,
            "log10_E": np.log10(fit.relaxation_modulus(10.0**log10_t)),
        }
    )
    return curve, fit


def _storage_only_fit(log10_omega, log10_storage, tau) -> FrequencyFit:
    """The conversion fit on E' alone (E'' not measured: its RMS is NaN)."""
    S, _ = prony_design(10.0**log10_omega, tau)
    x, fitted = log_nnls(S, log10_storage)
    rms = float(np.sqrt(np.mean((fitted - log10_storage) ** 2)))
    return FrequencyFit(tau, x[1:], float(x[0]), rms, float("nan"))
