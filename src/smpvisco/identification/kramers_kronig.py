"""Kramers-Kronig consistency of measured E' and E'': fit one, predict the other.

A Prony series E*(omega) = E_eq + sum_i E_i i omega tau_i / (1 + i omega tau_i) with
E_i >= 0 is causal, so its E' and E'' are a Kramers-Kronig pair. Fitting it to E' alone
and comparing the E'' it implies with the measured E'' (and the other way round) tests
whether the two measured moduli can belong to one linear viscoelastic material:

- *from storage*: E_eq and E_i fitted to log10 E' alone; its loss sum E_i x_i/(1 + x_i^2)
  compared with log10 E'';
- *from loss*: E_i fitted to log10 E'' alone; E'' carries no equilibrium modulus (E' is
  fixed by E'' only up to the constant E'(0)), so E_eq >= 0 is the one value chosen to
  match log10 E' best, and the E' implied is compared with the measured one.

Both fits are the log-space Gauss-Newton NNLS steps (:func:`log_nnls`, as in
:mod:`smpvisco.identification.least_squares_grid`), on a log-uniform tau grid of
``per_decade`` terms per decade over the reduced frequencies' span (tau from 1/(2 omega_max)
to 2/omega_min, widened by ``margin_decades``). The prediction is weakest at the window's
edges, where relaxation outside the window enters; ``interior`` RMS leaves out
``edge_decades`` at each end.

Verdict: the data are called inconsistent when either prediction's interior RMS exceeds
``KK_TOLERANCE_DECADES``. The interior keeps the window's truncation out of the verdict; what
is left is the noise carried from one channel to the other (E'' ~ (pi/2) dE'/d ln omega, so a
0.01-decade noise on E' gives a few hundredths on E'') and true inconsistency. 0.1 decade
(26 %) is several times the former: a consistent series sampled at 10 points per decade
predicts to under 0.01 (tests/test_consistency_checks.py), while pyvisco's
``freq_user_master.csv``, built from E' and E'' that do not belong together, is 0.46 off.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import minimize_scalar, nnls

LN10 = math.log(10.0)
KK_TOLERANCE_DECADES = 0.1
_MAX_GAUSS_NEWTON = 30


def log_nnls(A, log10_target, fixed=None, max_steps=_MAX_GAUSS_NEWTON):
    """Non-negative x minimising || log10(fixed + A x) - log10_target ||_2.

    Gauss-Newton: at the model M_k, log10(A x) ~ log10 M_k + (A x - M_k)/(M_k ln 10), one
    NNLS problem per step, M_0 = the data, until the objective stops falling.

    Returns
    -------
    (numpy.ndarray, numpy.ndarray)
        x and the fitted log10 values.
    """
    A = np.asarray(A, dtype=float)
    target = np.asarray(log10_target, dtype=float) * LN10
    fixed = np.zeros(A.shape[0]) if fixed is None else np.asarray(fixed, dtype=float)
    model = np.exp(target)
    best, best_rms = np.zeros(A.shape[1]), math.inf
    for _ in range(max_steps):
        rhs = 1.0 + target - np.log(model) - fixed / model
        x, _ = nnls(A / model[:, None], rhs, maxiter=50 * A.shape[1])
        candidate = np.maximum(fixed + A @ x, 1e-300)
        rms = float(np.sqrt(np.mean((np.log(candidate) - target) ** 2))) / LN10
        if not rms < best_rms * (1.0 - 1e-6):
            if rms < best_rms:
                best, best_rms = x, rms
            break
        best, best_rms, model = x, rms, candidate
    return best, np.log10(np.maximum(fixed + A @ best, 1e-300))


def prony_design(omega, tau):
    """Storage and loss design matrices; column 0 is E_eq (1 in E', 0 in E'')."""
    x = np.asarray(omega, float)[:, None] * np.asarray(tau, float)[None, :]
    storage = np.column_stack([np.ones(x.shape[0]), x * x / (1.0 + x * x)])
    loss = np.column_stack([np.zeros(x.shape[0]), x / (1.0 + x * x)])
    return storage, loss


def tau_grid(log10_omega, per_decade=3.0, margin_decades=0.0):
    """Log-uniform tau (s), descending, over the span of 1/omega (t/2 rule at both ends)."""
    lo, hi = -float(np.max(log10_omega)), -float(np.min(log10_omega))
    lo, hi = lo - margin_decades - math.log10(2.0), hi + margin_decades + math.log10(2.0)
    n = max(2, math.ceil(per_decade * (hi - lo)) + 1)
    return 10.0 ** np.linspace(hi, lo, n)


def _rms(a, b, mask=None):
    d = np.asarray(a) - np.asarray(b)
    if mask is not None:
        d = d[mask]
    return float(np.sqrt(np.mean(d**2))) if d.size else float("nan")


def best_E_eq(S_neq, log10_storage) -> float:
    """E_eq >= 0 that brings E_eq + S_neq closest to log10 E' (one-dimensional search)."""
    upper = float(np.min(10.0**log10_storage))

    def cost(E_eq):
        return float(np.sum((np.log10(np.maximum(E_eq + S_neq, 1e-300)) - log10_storage) ** 2))

    found = minimize_scalar(cost, bounds=(0.0, upper), method="bounded", options={"xatol": 1e-9})
    return float(found.x) if found.fun < cost(0.0) else 0.0


def kramers_kronig_check(
    log10_omega, log10_storage, log10_loss, *, per_decade=3.0, margin_decades=0.0, edge_decades=1.0
) -> dict:
    """Fit E' alone and E'' alone; how far each predicts the other (module docstring).

    Parameters
    ----------
    log10_omega : array_like
        Reduced angular frequencies (rad/s) of the master curve.
    log10_storage, log10_loss : array_like
        log10 E' and log10 E'' (MPa) at those frequencies.
    per_decade, margin_decades : float
        The tau grid.
    edge_decades : float
        Width of each end left out of the ``interior`` RMS.

    Returns
    -------
    dict
        ``from_storage`` and ``from_loss`` (each: ``fit_rms_log10`` on its own channel,
        ``predicted_rms_log10`` and ``predicted_interior_rms_log10`` on the other,
        ``predicted_bias_log10``, ``E_eq``, ``predicted``: the implied other channel),
        ``tolerance_log10``, ``consistent`` and ``warning`` (None or one line).
    """
    lw = np.asarray(log10_omega, dtype=float)
    ys = np.asarray(log10_storage, dtype=float)
    yl = np.asarray(log10_loss, dtype=float)
    if not (lw.shape == ys.shape == yl.shape and lw.ndim == 1 and lw.size >= 4):
        raise ValueError("need at least four points of log10 omega, log10 E' and log10 E''")
    omega = 10.0**lw
    tau = tau_grid(lw, per_decade, margin_decades)
    S, L = prony_design(omega, tau)
    interior = (lw >= lw.min() + edge_decades) & (lw <= lw.max() - edge_decades)
    if np.count_nonzero(interior) < 2:
        interior = np.ones_like(lw, dtype=bool)

    x_s, fit_s = log_nnls(S, ys)
    implied_loss = np.log10(np.maximum(L @ x_s, 1e-300))
    x_l, fit_l = log_nnls(L[:, 1:], yl)
    S_neq = S[:, 1:] @ x_l
    E_eq_l = best_E_eq(S_neq, ys)
    implied_storage = np.log10(np.maximum(E_eq_l + S_neq, 1e-300))

    def record(fit, own, implied, other, E_eq):
        return {
            "fit_rms_log10": _rms(fit, own),
            "predicted_rms_log10": _rms(implied, other),
            "predicted_interior_rms_log10": _rms(implied, other, interior),
            "predicted_bias_log10": float(np.mean(implied - other)),
            "E_eq": float(E_eq),
            "predicted": implied,
        }

    result = {
        "from_storage": record(fit_s, ys, implied_loss, yl, x_s[0]),
        "from_loss": record(fit_l, yl, implied_storage, ys, E_eq_l),
        "n_terms": int(tau.size),
        "tolerance_log10": KK_TOLERANCE_DECADES,
    }
    worst = max(
        result["from_storage"]["predicted_interior_rms_log10"],
        result["from_loss"]["predicted_interior_rms_log10"],
    )
    result["consistent"] = bool(worst <= KK_TOLERANCE_DECADES)
    result["warning"] = None
    if not result["consistent"]:
        a, b = result["from_storage"], result["from_loss"]
        result["warning"] = (
            "E' and E'' are not Kramers-Kronig consistent: a Prony fit of E' alone "
            f"({a['fit_rms_log10']:.3f} decades) implies an E'' {a['predicted_rms_log10']:.2f} "
            f"decades RMS off the measured one, a fit of E'' alone implies an E' "
            f"{b['predicted_rms_log10']:.2f} decades off (tolerance {KK_TOLERANCE_DECADES:g} "
            "in the interior): a card fitted to both compromises between them"
        )
    return result


def summary(check: dict) -> dict:
    """The check without its arrays (for JSON)."""
    return {
        k: ({kk: vv for kk, vv in v.items() if kk != "predicted"} if isinstance(v, dict) else v)
        for k, v in check.items()
    }
