"""Continuous relaxation spectrum from a master curve (paper eqs. 4-6), two routes.

Conventions (CONTRIBUTING.md): h(tau) is the spectrum per unit ln(tau); H(tau) is the
cumulative spectrum *including* E_eq, so H -> E_eq for large tau.

    E(t) = E_eq + integral h(tau) exp(-t/tau) d ln tau                           (eq. 4)
    H(tau) = E_eq + integral_{ln tau}^{inf} h(z) d ln z                          (eq. 6)

Route 1, the paper's (eq. 5): fit log10 E as a polynomial in log10 t (order 7 in the
paper) and apply the Schwarzl-Staverman second approximation

    h(tau) = -E(t) [s - s^2 - s2 / ln 10]  at t = 2 tau,
    s = d log10 E / d log10 t,  s2 = d^2 log10 E / d (log10 t)^2.

What eq. 5 is, and how accurate (derivation). Write x = ln t, u = ln tau, D = d/dx.
Eq. 4 is a convolution on the log axis, E(x) - E_eq = integral h(u) K(x - u) du with
K(y) = exp(-e^y). For h = e^{lambda u} it gives E - E_eq = Gamma(-lambda) e^{lambda x},
so formally E - E_eq = Gamma(-D) h and the exact inverse is h = [1/Gamma(1 - D)] (-D E).
In natural logs, D E = E s and D^2 E = E (s^2 + s2/ln 10), so eq. 5 reads
h = (D^2 - D) E at x = u + ln 2, i.e. h(tau) = t^2 d^2E/dt^2 at t = 2 tau: the order-2
member of the Post-Widder sequence t^k E^(k)(t) (-1)^k/(k-1)! at t = k tau. The printed
formula is therefore exactly Schwarzl and Staverman's second approximation (no sign or
factor typo; it is implemented as printed). Substituting eq. 4 shows what it computes:

    h_SS(u) = integral h(u + ln 2 - z) w^2 e^{-w} dz,   w = e^z,

an average of the true h over ln tau with the density of ln W, W ~ Gamma(2, 1). That
kernel has unit mass (so the total E_neq is preserved), its mode at t/tau = 2 (hence
t = 2 tau), mean psi(2) = 1 - gamma and variance psi'(2) = pi^2/6 - 1. Expanding,
h_SS(u) = h(u) + 0.270 h'(u) + 0.359 h''(u) + ... ("second order" names the highest
derivative, not the order of accuracy): the error is set by the slope and curvature of
h on the ln tau axis. For a pure power law E = A t^-n the exact spectrum is
h = A tau^-n / Gamma(n) and eq. 5 gives exactly Gamma(2 + n) / 2^n times it.

``method="moment_matched"`` is the variant that matches 1/Gamma(1 - D) through D^2:
h = -dE/dln t + (pi/sqrt 6) d^2E/d(ln t)^2 at t = exp(pi/sqrt 6 - gamma) tau (= 2.0245 tau),
i.e. h = -E [s - c (s^2 + s2/ln 10)] with c = pi/sqrt 6; its error is O(h'''). It is
offered for comparison; the paper's form is the default.

Span rule: the spectrum is evaluated only where eq. 5 samples the fitted polynomial,
t in [t_min, t_max] of the data, i.e. tau in [t_min / b, t_max / b] (b = 2 for eq. 5).
H is integrated from the top of that span, so H(tau_top) = E_eq: spectral weight at
longer times is, by construction, part of E_eq.

Negative h: near the ends of a polynomial fit eq. 5 can return h < 0. Nothing is
clipped. The values are counted and their tau range and integral are reported
(``NegativeSpectrum``); H integrates the signed h (so H is the exact integral of the eq.-5
spectrum and is non-monotone where h < 0). A negative Prony modulus that results is
then reported or refused by ``smpvisco.identification.negative_moduli`` (the ``on_negative`` rule).

Route 2, independent: regularised non-negative least squares on the master-curve data
themselves (no polynomial, no derivatives). On a log-uniform tau grid with trapezoid
weights w_k in ln tau,

    minimise  sum_j [(E_eq + sum_k w_k h_k exp(-t_j/tau_k) - E_j) / E_j]^2
              + lambda^2 sum_k [(h_{k-1} - 2 h_k + h_{k+1}) / E_ref,k]^2,   h >= 0,

with relative residuals (E spans several decades) and the second differences scaled by
the measured modulus at t = 2 tau_k, E_ref,k, so the smoothing is relative too.
lambda is chosen by generalised cross validation on the unconstrained Tikhonov problem (a
linear smoother, all lambdas from one generalised eigen-decomposition; the non-negativity
constraint is inactive over most of a smooth positive spectrum, so its GCV is a good
proxy); the non-negative problem is then solved once at that lambda with
scipy.optimize.nnls. (An L-curve corner rule was tried and dropped: on noisy synthetic
data its curvature has a second, larger maximum in the flat part that oversmooths.)
Dense data are first averaged in bins of 1/20 decade of t (conditioning and speed).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial

from smpvisco.core.errors import InputError
from smpvisco.identification.decay import decay

LN10 = np.log(10.0)
EULER_GAMMA = 0.5772156649015329

# (curvature coefficient c, t/tau ratio b) of the two Schwarzl-Staverman type formulas:
# h = -E [s - c (s^2 + s2/ln 10)] at t = b tau.
SS_METHODS = {
    "paper": (1.0, 2.0),
    "moment_matched": (np.pi / np.sqrt(6.0), float(np.exp(np.pi / np.sqrt(6.0) - EULER_GAMMA))),
}


# --- the polynomial fit of the master curve -------------------------------------------------


@dataclass(frozen=True)
class LogPolynomial:
    """log10 E as a polynomial in log10 t, fitted on the scaled abscissa in [-1, 1].

    ``coefficients`` are in the scaled variable (numpy ``Polynomial`` window [-1, 1]),
    ``log10_t_min``/``log10_t_max`` is the data span (the domain mapped onto the window).
    """

    coefficients: tuple[float, ...]
    log10_t_min: float
    log10_t_max: float
    rms_residual: float = float("nan")

    @property
    def order(self) -> int:
        return len(self.coefficients) - 1

    def _polynomial(self) -> Polynomial:
        return Polynomial(
            self.coefficients, domain=[self.log10_t_min, self.log10_t_max], window=[-1, 1]
        )

    def value(self, log10_t):
        """log10 E."""
        return self._polynomial()(np.asarray(log10_t, dtype=float))

    def slope(self, log10_t):
        """s = d log10 E / d log10 t."""
        return self._polynomial().deriv(1)(np.asarray(log10_t, dtype=float))

    def curvature(self, log10_t):
        """s2 = d^2 log10 E / d (log10 t)^2."""
        return self._polynomial().deriv(2)(np.asarray(log10_t, dtype=float))

    def modulus(self, t):
        return 10.0 ** self.value(np.log10(np.asarray(t, dtype=float)))

    def to_dict(self) -> dict:
        return {
            "coefficients_scaled": list(self.coefficients),
            "log10_t_min": self.log10_t_min,
            "log10_t_max": self.log10_t_max,
            "order": self.order,
            "rms_residual_log10E": self.rms_residual,
            "abscissa": "x = (2 log10 t - (log10_t_min + log10_t_max)) / "
            "(log10_t_max - log10_t_min); log10 E = sum_k c_k x^k",
        }

    @classmethod
    def from_dict(cls, d: dict, source="log_polynomial.json") -> LogPolynomial:
        try:
            return cls(
                tuple(float(c) for c in d["coefficients_scaled"]),
                float(d["log10_t_min"]),
                float(d["log10_t_max"]),
                float(d.get("rms_residual_log10E", float("nan"))),
            )
        except KeyError as exc:
            raise InputError(source, "missing key", where=str(exc.args[0])) from None


def _validated_curve(log10_t, log10_E, source, min_points):
    log10_t = np.asarray(log10_t, dtype=float).ravel()
    log10_E = np.asarray(log10_E, dtype=float).ravel()
    if log10_t.shape != log10_E.shape:
        raise InputError(source, f"log10_t has {log10_t.size} values, log10_E {log10_E.size}")
    bad = ~(np.isfinite(log10_t) & np.isfinite(log10_E))
    if bad.any():
        raise InputError(source, "non-finite value", where=f"row {int(np.flatnonzero(bad)[0])}")
    if log10_t.size < min_points:
        raise InputError(source, f"{log10_t.size} points, at least {min_points} needed")
    if np.ptp(log10_t) <= 0:
        raise InputError(source, "log10_t spans no range")
    return log10_t, log10_E


def fit_log_polynomial(log10_t, log10_E, order=7, source="master curve") -> LogPolynomial:
    """Least-squares polynomial of log10 E in log10 t (paper: order 7), scaled abscissa."""
    log10_t, log10_E = _validated_curve(log10_t, log10_E, source, order + 2)
    span = [float(log10_t.min()), float(log10_t.max())]
    p = Polynomial.fit(log10_t, log10_E, order, domain=span, window=[-1, 1])
    rms = float(np.sqrt(np.mean((p(log10_t) - log10_E) ** 2)))
    return LogPolynomial(tuple(float(c) for c in p.coef), span[0], span[1], rms)


# --- route 1: Schwarzl-Staverman ----------------------------------------------------------


def schwarzl_staverman(poly, tau, method="paper"):
    """h(tau) per unit ln tau from eq. 5 (``method="paper"``) or its moment-matched variant.

    ``poly`` needs ``value``, ``slope`` and ``curvature`` in log10 units (a
    ``LogPolynomial`` or anything duck-typed like it). Evaluated at t = b tau.
    """
    try:
        c, b = SS_METHODS[method]
    except KeyError:
        raise ValueError(f"unknown Schwarzl-Staverman method {method!r}") from None
    log10_t = np.log10(np.asarray(tau, dtype=float) * b)
    E = 10.0 ** poly.value(log10_t)
    s = poly.slope(log10_t)
    s2 = poly.curvature(log10_t)
    return -E * (s - c * (s * s + s2 / LN10))


@dataclass(frozen=True)
class NegativeSpectrum:
    """Where h < 0 (count of grid points, their tau range, most negative h, integral)."""

    count: int
    tau_min: float
    tau_max: float
    h_min: float
    integral: float  # integral of the negative part over ln tau (<= 0), MPa

    def to_dict(self) -> dict:
        return {
            "negative_h_count": self.count,
            "negative_h_tau_min": self.tau_min,
            "negative_h_tau_max": self.tau_max,
            "negative_h_min": self.h_min,
            "negative_h_integral": self.integral,
        }


def _trapezoid_weights(ln_tau):
    d = np.diff(ln_tau)
    w = np.zeros_like(ln_tau)
    w[:-1] += 0.5 * d
    w[1:] += 0.5 * d
    return w


def negative_report(tau, h) -> NegativeSpectrum:
    tau = np.asarray(tau, dtype=float)
    h = np.asarray(h, dtype=float)
    neg = h < 0
    if not neg.any():
        return NegativeSpectrum(0, float("nan"), float("nan"), float("nan"), 0.0)
    w = _trapezoid_weights(np.log(tau))
    return NegativeSpectrum(
        int(neg.sum()),
        float(tau[neg].min()),
        float(tau[neg].max()),
        float(h[neg].min()),
        float(np.sum(w * np.minimum(h, 0.0))),
    )


@dataclass(frozen=True, eq=False)
class Spectrum:
    """h and H on an ascending log-uniform tau grid, with the E_eq the H includes."""

    tau: np.ndarray
    h: np.ndarray
    H: np.ndarray
    E_eq: float
    method: str
    negative: NegativeSpectrum

    def H_at(self, tau):
        """H(tau) interpolated in ln tau; E_eq above the grid, H(tau_grid_min) below it."""
        return np.interp(np.log(np.asarray(tau, dtype=float)), np.log(self.tau), self.H)

    def relaxation_modulus(self, t):
        """E(t) = E_eq + integral h exp(-t/tau) d ln tau over the grid (trapezoid, eq. 4)."""
        t = np.asarray(t, dtype=float)
        w = _trapezoid_weights(np.log(self.tau)) * self.h
        return self.E_eq + decay(t[..., None] / self.tau) @ w

    def to_frame(self):
        import pandas as pd

        return pd.DataFrame({"tau_s": self.tau, "h_MPa": self.h, "H_MPa": self.H})


def spectrum_grid(log10_t_min, log10_t_max, points_per_decade=50, t_over_tau=2.0):
    """Ascending log-uniform tau grid over the span tau = t / b, t in [t_min, t_max]."""
    lo = log10_t_min - np.log10(t_over_tau)
    hi = log10_t_max - np.log10(t_over_tau)
    n = max(int(np.ceil((hi - lo) * points_per_decade)) + 1, 3)
    return np.logspace(lo, hi, n)


def cumulative_spectrum(tau, h, E_eq):
    """H(tau) = E_eq + integral_{ln tau}^{ln tau_top} h d ln z, trapezoid (eq. 6 with E_eq).

    ``tau`` ascending; H at the top of the grid is E_eq. Signed h is integrated as is.
    """
    tau = np.asarray(tau, dtype=float)
    h = np.asarray(h, dtype=float)
    if tau.ndim != 1 or tau.size < 2 or np.any(np.diff(tau) <= 0):
        raise ValueError("tau must be a strictly ascending 1-D grid")
    pieces = 0.5 * (h[1:] + h[:-1]) * np.diff(np.log(tau))
    tail = np.concatenate([np.cumsum(pieces[::-1])[::-1], [0.0]])
    return E_eq + tail


def log10_cumulative_on(spectrum: Spectrum, log10_tau) -> np.ndarray:
    """log10 H at the relaxation times ``log10_tau``; NaN outside the spectrum's grid
    (beyond the master curve's span H is not determined) and where H <= 0.

    Parameters
    ----------
    spectrum : Spectrum
    log10_tau : array_like
        log10 of the relaxation times (s).

    Returns
    -------
    ndarray
    """
    x = np.asarray(log10_tau, dtype=float)
    H = np.interp(x, np.log10(spectrum.tau), spectrum.H, left=np.nan, right=np.nan)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(H > 0, np.log10(np.where(H > 0, H, 1.0)), np.nan)


def schwarzl_staverman_spectrum(
    poly: LogPolynomial, E_eq: float, points_per_decade=50, method="paper"
) -> Spectrum:
    """Route 1: h by eq. 5 on the span grid, H by eq. 6 including E_eq."""
    if method not in SS_METHODS:
        raise ValueError(f"unknown Schwarzl-Staverman method {method!r}")
    b = SS_METHODS[method][1]
    tau = spectrum_grid(poly.log10_t_min, poly.log10_t_max, points_per_decade, b)
    h = schwarzl_staverman(poly, tau, method)
    return Spectrum(
        tau,
        h,
        cumulative_spectrum(tau, h, E_eq),
        float(E_eq),
        f"ss_{method}",
        negative_report(tau, h),
    )


# --- route 2: regularised NNLS --------------------------------------------------------------


def _binned(log10_t, log10_E, bins_per_decade=20):
    """Average log10 E in bins of 1/bins_per_decade decade (overlapping segments, noise)."""
    edges = np.floor(log10_t * bins_per_decade).astype(np.int64)
    keys, inverse, counts = np.unique(edges, return_inverse=True, return_counts=True)
    if keys.size == log10_t.size:
        return log10_t, log10_E
    mean_t = np.bincount(inverse, weights=log10_t) / counts
    mean_E = np.bincount(inverse, weights=log10_E) / counts
    return mean_t, mean_E


@dataclass(frozen=True)
class RegularisationChoice:
    rule: str
    lam: float
    lam_grid: np.ndarray
    criterion: np.ndarray  # GCV value per lambda


def _choose_lambda(A, b, L, rule, lam_grid):
    """lambda for the unconstrained Tikhonov problem, via one generalised eigen-decomposition.

    With B = L^T L + delta I (delta tiny, to make B definite: L has the linear functions
    as null space) and A^T A v = mu B v, V^T B V = I, the Tikhonov solution at lambda is
    x = V diag(1/(mu + lambda^2)) V^T A^T b and the smoother trace is sum mu/(mu + lambda^2).
    """
    from scipy.linalg import eigh

    AtA = A.T @ A
    LtL = L.T @ L
    delta = 1e-10 * np.trace(LtL) / LtL.shape[0]
    mu, V = eigh(AtA, LtL + delta * np.eye(LtL.shape[0]))
    mu = np.clip(mu, 0.0, None)
    beta = V.T @ (A.T @ b)
    AV = A @ V
    m = b.size
    lam2 = lam_grid[:, None] ** 2
    coeff = beta[None, :] / (mu[None, :] + lam2)  # (n_lambda, n)
    residual = np.linalg.norm(b[None, :] - coeff @ AV.T, axis=1)
    if rule != "gcv":
        raise ValueError(f"unknown regularisation rule {rule!r} (gcv)")
    dof = m - np.sum(mu[None, :] / (mu[None, :] + lam2), axis=1)
    criterion = m * residual**2 / np.maximum(dof, 1e-12) ** 2
    k = int(np.argmin(criterion))
    return RegularisationChoice(rule, float(lam_grid[k]), lam_grid, criterion)


def nnls_spectrum(
    log10_t,
    log10_E,
    E_eq: float,
    *,
    tau=None,
    points_per_decade=10.0,
    rule="gcv",
    lam=None,
    source="master curve",
):
    """Route 2: regularised non-negative least squares for h on a log-uniform tau grid.

    ``tau`` (ascending) defaults to the eq.-5 span grid tau in [t_min/2, t_max/2] at
    ``points_per_decade``. ``lam`` fixes lambda (then ``rule`` is ignored). Returns
    ``(Spectrum, RegularisationChoice | None)``.
    """
    if rule != "gcv":
        raise ValueError(f"unknown regularisation rule {rule!r} (gcv)")
    log10_t, log10_E = _validated_curve(log10_t, log10_E, source, 5)
    lt, lE = _binned(log10_t, log10_E)
    if tau is None:
        tau = spectrum_grid(lt.min(), lt.max(), points_per_decade, 2.0)
    tau = np.asarray(tau, dtype=float)
    E = 10.0**lE
    t = 10.0**lt
    w = _trapezoid_weights(np.log(tau))
    A = decay(t[:, None] / tau[None, :]) * w[None, :] / E[:, None]
    b = (E - E_eq) / E
    E_ref = 10.0 ** np.interp(np.log10(2.0 * tau), lt[np.argsort(lt)], lE[np.argsort(lt)])
    n = tau.size
    L = (np.eye(n - 2, n) - 2 * np.eye(n - 2, n, 1) + np.eye(n - 2, n, 2)) / E_ref[1:-1, None]
    choice = None
    if lam is None:
        # lambda is searched relative to the scale at which data and penalty balance
        scale = np.sqrt(np.trace(A.T @ A) / np.trace(L.T @ L))
        choice = _choose_lambda(A, b, L, rule, scale * np.logspace(-6, 1, 36))
        lam = choice.lam
    # imported here: the modules that import this one for the spectrum's other routes and
    # its data types (the FE and strip jobs among them) then load no scipy.optimize
    from scipy.optimize import nnls

    h, _ = nnls(np.vstack([A, lam * L]), np.concatenate([b, np.zeros(n - 2)]), maxiter=50 * n)
    spec = Spectrum(
        tau, h, cumulative_spectrum(tau, h, E_eq), float(E_eq), "nnls", negative_report(tau, h)
    )
    return spec, choice


# --- comparing the routes -----------------------------------------------------------------


def rms_log10_error(spectrum: Spectrum, log10_t, log10_E) -> dict:
    """RMS and max |log10 E_reconstructed - log10 E_data| of a spectrum's eq.-4 E(t)."""
    E_model = spectrum.relaxation_modulus(10.0 ** np.asarray(log10_t, dtype=float))
    d = np.log10(np.maximum(E_model, 1e-300)) - np.asarray(log10_E, dtype=float)
    return {"rms": float(np.sqrt(np.mean(d**2))), "max": float(np.max(np.abs(d)))}


def compare_routes(
    first: Spectrum, second: Spectrum, log10_t, log10_E, interior_margin_decades=1.0
) -> dict:
    """max |delta log10 H| over the interior of ``first``'s grid; RMS E(t) error of each route.

    Interior: the grid span shrunk by ``interior_margin_decades`` at each end, where both
    routes are least affected by what lies outside the data window.
    """
    lo = np.log10(first.tau[0]) + interior_margin_decades
    hi = np.log10(first.tau[-1]) - interior_margin_decades
    inside = (np.log10(first.tau) >= lo) & (np.log10(first.tau) <= hi)
    H1 = first.H[inside]
    H2 = second.H_at(first.tau[inside])
    with np.errstate(divide="ignore", invalid="ignore"):
        dlog = np.abs(np.log10(H2) - np.log10(H1))
    e1 = rms_log10_error(first, log10_t, log10_E)
    e2 = rms_log10_error(second, log10_t, log10_E)
    return {
        "interior_log10_tau": [float(lo), float(hi)],
        "max_abs_delta_log10_H": float(np.max(dlog)) if dlog.size else float("nan"),
        f"rms_log10_E_{first.method}": e1["rms"],
        f"max_log10_E_{first.method}": e1["max"],
        f"rms_log10_E_{second.method}": e2["rms"],
        f"max_log10_E_{second.method}": e2["max"],
    }
