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

from smpvisco.identification.decay import decay
from smpvisco.identification.kramers_kronig import log_nnls, prony_design
from smpvisco.identification.scaled_nnls import RowScaledNNLS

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
    rms_log10_complex: float = float("nan")  # set when |E*| alone was fitted

    def relaxation_modulus(self, t):
        t = np.asarray(t, dtype=float)
        return self.E_eq + decay(t[:, None] / self.tau[None, :]) @ self.E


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
    solver = RowScaledNNLS(A)
    target_log10 = target / LN10
    for _ in range(_MAX_GAUSS_NEWTON):
        rhs = 1.0 + target - np.log(model) - fixed / model
        x = solver.solve(model, rhs)
        candidate = np.maximum(fixed + A @ x, 1e-300)
        rms = float(np.sqrt(np.mean((np.log10(candidate) - target_log10) ** 2)))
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
    fit = fit_measured(master_frequency, tau)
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


def measured(master_frequency: pd.DataFrame) -> tuple[str, ...]:
    """The channels measured: ``storage`` and/or ``loss``, else ``complex`` (|E*| alone)."""

    def finite(c):
        column = "log10_" + c
        return column in master_frequency and bool(np.all(np.isfinite(master_frequency[column])))

    found = tuple(c for c in ("storage", "loss") if finite(c))
    return found or (("complex",) if finite("complex") else ())


def fit_measured(master_frequency: pd.DataFrame, tau) -> FrequencyFit:
    """The Prony fit on what was measured: E' and E'' jointly, else the one modulus there
    is (E' alone, E'' alone with E_eq = 0, |E*| alone)."""
    lw = master_frequency["log10_omega_reduced"].to_numpy(float)
    channels = measured(master_frequency)
    y = {c: master_frequency["log10_" + c].to_numpy(float) for c in channels}
    if channels == ("storage", "loss"):
        return fit_frequency_prony(lw, y["storage"], y["loss"], tau)
    if channels == ("storage",):
        return _storage_only_fit(lw, y["storage"], tau)
    if channels == ("loss",):
        return loss_only_fit(lw, y["loss"], tau)
    return fit_complex_prony(lw, y["complex"], tau)


def loss_only_fit(log10_omega, log10_loss, tau) -> FrequencyFit:
    """E'' alone: the moduli E_i fitted to it; E_eq, which E'' does not carry (no term of
    E'' holds it), is 0 and the E' the card implies is E' - E_eq (RMS of E' NaN)."""
    _, L = prony_design(10.0 ** np.asarray(log10_omega, float), tau)
    E, fitted = log_nnls(L[:, 1:], log10_loss)
    rms = float(np.sqrt(np.mean((fitted - log10_loss) ** 2)))
    return FrequencyFit(np.asarray(tau, float), E, 0.0, float("nan"), rms)


def fit_complex_prony(log10_omega, log10_complex, tau) -> FrequencyFit:
    """|E*| alone: non-negative E_eq, E_i minimising || log10 |E*|(x) - data ||.

    |E*| = sqrt(E'^2 + E''^2) is not linear in the moduli, but at the model (E'_k, E''_k)
    log |E*| = log |E*|_k - 1 + (E'_k S + E''_k L) x / |E*|_k^2 to first order (S x and L
    x are E' and E''), an NNLS step of the form :func:`log_nnls` takes with the design
    (E'_k S + E''_k L) / |E*|_k; the steps start from the fit of E' = |E*| and stop when
    the RMS stops falling (``_MAX_GAUSS_NEWTON`` at most).
    """
    y = np.asarray(log10_complex, dtype=float)
    S, L = prony_design(10.0 ** np.asarray(log10_omega, float), tau)
    x, _ = log_nnls(S, y)
    target = y * LN10

    def rms_of(x_):
        model = np.hypot(S @ x_, L @ x_)
        return float(np.sqrt(np.mean((np.log10(np.maximum(model, 1e-300)) - y) ** 2)))

    best, best_rms = x, rms_of(x)
    for _ in range(_MAX_GAUSS_NEWTON):
        e1, e2 = S @ best, L @ best
        m2 = np.maximum(e1 * e1 + e2 * e2, 1e-300)
        design = (e1[:, None] * S + e2[:, None] * L) / m2[:, None]
        rhs = 1.0 + target - 0.5 * np.log(m2)
        candidate, _ = nnls(design, rhs, maxiter=50 * design.shape[1])
        rms = rms_of(candidate)
        if not rms < best_rms * (1.0 - 1e-6):
            break
        best, best_rms = candidate, rms
    nan = float("nan")
    return FrequencyFit(np.asarray(tau, float), best[1:], float(best[0]), nan, nan, best_rms)


def _storage_only_fit(log10_omega, log10_storage, tau) -> FrequencyFit:
    """The conversion fit on E' alone (E'' not measured: its RMS is NaN)."""
    S, _ = prony_design(10.0**log10_omega, tau)
    x, fitted = log_nnls(S, log10_storage)
    rms = float(np.sqrt(np.mean((fitted - log10_storage) ** 2)))
    return FrequencyFit(tau, x[1:], float(x[0]), rms, float("nan"))
