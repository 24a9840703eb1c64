"""A smooth Prony card: non-negative moduli on a dense tau grid with a Tikhonov penalty.

The fit is the log-space Gauss-Newton NNLS of the least-squares card (the relative residual
of the model at the current iterate) with the rows lambda D2 x appended, D2 the second
difference of the moduli along the grid (E_eq, when fitted, is not part of the spectrum's
smoothness): the spectrum is smooth in log tau and every E_i >= 0, so the result is a
Prony card the downstream steps read as any other. It is the discrete analogue of the
regularised continuous spectrum of pyReSpect (second-derivative penalty, lambda by a
data-driven rule), with the card's own terms as the grid.

lambda: scanned over ``||A_w|| x 10^-6 .. ||A_w||`` (31 values, A_w the relative design) on
the problem linearised about the unregularised fit, and then the chosen lambda's problem is
relinearised about its own solution. Two rules:

- ``gcv`` (default): generalised cross-validation, GCV = n ||r||^2 / (n - df)^2, df the
  trace of the influence matrix on the active terms. It estimates the prediction error
  from the data alone and has a minimum inside the scan whenever the data carry noise; it
  is the rule of the NNLS spectrum (:func:`smpvisco.identification.spectrum.nnls_spectrum`)
  too.
- ``lcurve``: the corner of the L-curve, the largest curvature of log ||r|| against
  log ||D2 x|| over the scan. It needs no noise model but a curvature from 31 points of a
  non-negative (kinked) curve, and it misses: on pyvisco's Eplexor sweeps its corner is at
  lambda ~ 0 (the card as rough as without penalty), on the virtual Nafion's paper-DMA
  variant it over-smooths (RMS 3.2 times the noise, GCV 2.0); elsewhere the two agree
  (docs/method.md, table of benchmarks/n_choice_table.py). So it is offered, not the default.

Front ends: :func:`tikhonov_spectrum` fits the shifted sweeps' E' and/or E'' (frequency
inputs), :func:`tikhonov_relaxation` the master curve E(t) (time-domain inputs, E_eq held or
fitted as for the least-squares card); :func:`smooth_card` makes either a
:class:`~smpvisco.identification.prony.PronySeries` (config ``prony_least_squares.smooth``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from smpvisco.identification.decay import decay
from smpvisco.identification.kramers_kronig import best_E_eq, log_nnls, prony_design, tau_grid
from smpvisco.identification.least_squares_grid import checked_master_curve, prony_grid
from smpvisco.identification.n_choice import roughness, stacked_design, stacked_targets
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.prony_fit import material_card

LAMBDA_RULES = ("gcv", "lcurve")
LN10 = math.log(10.0)


@dataclass(frozen=True, eq=False)
class SmoothSpectrum:
    """A Tikhonov-regularised Prony spectrum on a dense tau grid."""

    tau: np.ndarray  # s, descending
    E: np.ndarray  # MPa, >= 0 (zeros kept)
    E_eq: float
    lam: float
    rule: str
    rms_log10: float  # on the points fitted
    roughness_log10: float
    scan: tuple  # ((lambda, residual norm, roughness norm, gcv), ...)


def _second_difference(n: int) -> np.ndarray:
    return np.diff(np.eye(n), 2, axis=0)


def _solve(Aw, rhs, D, lam):
    M = np.vstack([Aw, lam * D])
    b = np.concatenate([rhs, np.zeros(D.shape[0])])
    x, _ = nnls(M, b, maxiter=50 * M.shape[1])
    return x


def _gcv(Aw, rhs, D, lam, x) -> float:
    active = x > 0
    Aa, Da = Aw[:, active], D[:, active]
    r = Aw @ x - rhs
    if not np.any(active):
        return math.inf
    H = Aa @ np.linalg.solve(Aa.T @ Aa + lam**2 * Da.T @ Da + 1e-14 * np.eye(Aa.shape[1]), Aa.T)
    n = rhs.size
    return float(n * (r @ r) / max(n - np.trace(H), 1e-9) ** 2)


def _lcurve_corner(rho, eta) -> int:
    x, y = np.log(np.maximum(rho, 1e-300)), np.log(np.maximum(eta, 1e-300))
    dx, dy = np.gradient(x), np.gradient(y)
    ddx, ddy = np.gradient(dx), np.gradient(dy)
    kappa = (dx * ddy - dy * ddx) / np.maximum((dx * dx + dy * dy) ** 1.5, 1e-300)
    return int(np.argmax(kappa[1:-1]) + 1) if kappa.size > 2 else 0


def regularised_log_fit(
    A, log10_y, *, smooth_from=0, fixed=0.0, rule="gcv", lambdas=None, outer_steps=8
):
    """Non-negative x minimising ||log10(fixed + A x) - log10_y||^2 + lambda^2 ||D2 x||^2.

    Parameters
    ----------
    A : numpy.ndarray
        Design matrix (points x terms).
    log10_y : array_like
        The data, log10.
    smooth_from : int
        Columns before this one (E_eq) are left out of the penalty.
    fixed : float
        A constant part of the model (an E_eq held fixed).
    rule : str
        ``gcv`` | ``lcurve`` (module docstring).
    lambdas : array_like, optional
        The lambda scanned (default: the module docstring's 31 values).
    outer_steps : int
        Gauss-Newton relinearisations at the chosen lambda.

    Returns
    -------
    (numpy.ndarray, float, tuple, float)
        x, the chosen lambda, the scan and the RMS of log10 on the points.
    """
    if rule not in LAMBDA_RULES:
        raise ValueError(f"unknown rule {rule!r} (one of {LAMBDA_RULES})")
    y = np.asarray(log10_y, float) * LN10
    D = _second_difference(A.shape[1] - smooth_from)
    D = np.column_stack([np.zeros((D.shape[0], smooth_from)), D])
    offset = np.full(A.shape[0], float(fixed))
    _, fitted = log_nnls(A, y / LN10, fixed=offset if fixed else None)
    model = 10.0**fitted
    Aw, rhs = A / model[:, None], 1.0 + y - np.log(model) - offset / model
    scale = np.linalg.norm(Aw, 2)
    lambdas = scale * np.logspace(-6, 0, 31) if lambdas is None else np.asarray(lambdas, float)
    scan = []
    for lam in lambdas:
        x = _solve(Aw, rhs, D, lam)
        residual, rough = np.linalg.norm(Aw @ x - rhs), np.linalg.norm(D @ x)
        scan.append((float(lam), float(residual), float(rough), _gcv(Aw, rhs, D, lam, x)))
    scan_arr = np.array(scan)
    if rule == "gcv":
        k = int(np.argmin(scan_arr[:, 3]))
    else:
        k = _lcurve_corner(scan_arr[:, 1], scan_arr[:, 2])
    lam = float(scan_arr[k, 0])
    x = _solve(Aw, rhs, D, lam)
    for _ in range(outer_steps):
        model = np.maximum(offset + A @ x, 1e-300)
        x_new = _solve(A / model[:, None], 1.0 + y - np.log(model) - offset / model, D, lam)
        if np.allclose(x_new, x, rtol=1e-8, atol=1e-12 * max(x.max(), 1e-300)):
            break
        x = x_new
    fitted = np.log10(np.maximum(offset + A @ x, 1e-300))
    rms = float(np.sqrt(np.mean((fitted - y / LN10) ** 2)))
    return x, lam, tuple(map(tuple, scan)), rms


def tikhonov_spectrum(
    log10_omega,
    log10_storage,
    log10_loss,
    *,
    channels=("storage", "loss"),
    per_decade=5.0,
    rule="gcv",
    lambdas=None,
    outer_steps=8,
) -> SmoothSpectrum:
    """Smooth card fitted to the shifted sweeps' E' and/or E'' (frequency inputs).

    On :func:`smpvisco.identification.kramers_kronig.tau_grid` with ``per_decade`` terms per
    decade. Fitted to E'' alone, E_eq (which E'' does not carry) is the one that brings the
    card's E' closest to the measured one.
    """
    lw = np.asarray(log10_omega, float)
    y = stacked_targets(log10_storage, log10_loss, channels)
    tau = tau_grid(lw, per_decade)
    A = stacked_design(lw, channels, tau)
    has_eq = "storage" in channels
    if not has_eq:
        A = A[:, 1:]
    x, lam, scan, rms = regularised_log_fit(
        A, y, smooth_from=1 if has_eq else 0, rule=rule, lambdas=lambdas, outer_steps=outer_steps
    )
    if has_eq:
        E_eq, E = float(x[0]), x[1:]
    else:
        S, _ = prony_design(10.0**lw, tau)
        E, storage = x, np.asarray(log10_storage, float)
        E_eq = best_E_eq(S[:, 1:] @ E, storage) if np.all(np.isfinite(storage)) else 0.0
    return SmoothSpectrum(tau, E, E_eq, lam, rule, rms, roughness(E), scan)


def tikhonov_relaxation(
    log10_t,
    log10_E,
    *,
    per_decade=5.0,
    rule="gcv",
    margin_decades=0.0,
    E_eq=None,
    lambdas=None,
    outer_steps=8,
    source="master curve",
) -> SmoothSpectrum:
    """Smooth card fitted to the master curve E(t) (time-domain inputs).

    On the least-squares card's tau grid (:func:`smpvisco.identification.least_squares_grid.
    prony_grid`, the t/2 span rule widened by ``margin_decades``) with ``per_decade`` terms
    per decade; ``E_eq`` held at the given value (the E_eq rule) or fitted when None.
    """
    log10_t, log10_E = checked_master_curve(log10_t, log10_E, source)
    span = float(np.ptp(log10_t)) + 2.0 * margin_decades
    tau = prony_grid(log10_t, max(3, math.ceil(per_decade * span) + 1), margin_decades)
    decays = decay((10.0**log10_t)[:, None] / tau[None, :])
    if E_eq is None:
        A = np.column_stack([np.ones(log10_t.size), decays])
        x, lam, scan, rms = regularised_log_fit(
            A, log10_E, smooth_from=1, rule=rule, lambdas=lambdas, outer_steps=outer_steps
        )
        fitted_eq, E = float(x[0]), x[1:]
    else:
        E, lam, scan, rms = regularised_log_fit(
            decays, log10_E, fixed=float(E_eq), rule=rule, lambdas=lambdas, outer_steps=outer_steps
        )
        fitted_eq = float(E_eq)
    return SmoothSpectrum(tau, E, fitted_eq, lam, rule, rms, roughness(E), scan)


def smooth_card(spectrum: SmoothSpectrum, *, shift, T_ref, nu_rubbery, nu_glassy) -> PronySeries:
    """The material card of a smooth spectrum: its nonzero terms, shear and bulk moduli."""
    return material_card(
        spectrum, shift=shift, T_ref=T_ref, nu_rubbery=nu_rubbery, nu_glassy=nu_glassy
    )
