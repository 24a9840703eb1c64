"""The number of Prony terms: chosen on the measured points at their noise, or on the master curve.

N on the measurements. The card's RMS is measured on the points as measured (the shifted
E' and E'' of the sweeps, or the shifted segments), not on a curve derived from them. No
smooth master curve gets below the scatter of the shifted points about the model-free
master curve (:func:`smpvisco.identification.superposition.isotherm_residuals`: measurement
noise plus whatever the isotherms fail to superpose), so that scatter, pooled over the
points, is the data's noise level sigma. The discrepancy principle (Morozov) takes the
smallest N whose RMS is at most ``DISCREPANCY_FACTOR`` x sigma; if no N in the range gets
there (a card that cannot fit both E' and E'', e.g. data that are not Kramers-Kronig
consistent), the smallest N whose RMS is within ``PLATEAU_FRACTION`` (5 %) of the lowest RMS
reached: more terms no longer improve the fit to the measurements (5 % of an RMS of 0.05
decade is 0.0025 decade, 0.6 % in modulus, invisible on any figure of the fit). The
criterion ``bic`` (n ln(RSS/n) + (N + 1) ln n on the same points) is offered beside it.

N on the master curve (:func:`choose_n_terms`, config ``prony_least_squares.auto``): the
least-squares fit on the tau grid (:mod:`smpvisco.identification.least_squares_grid`) is
repeated for N = ``n_min`` .. ceil(``max_per_decade`` x data span in decades) and N is the
smallest whose RMS log10 E is at most ``target_rms_log10E`` (criterion ``target``; where no N
reaches it, the plateau rule above), the one with the smallest BIC (criterion ``bic``; the
master-curve points of overlapping segments are correlated, so BIC tends to larger N than
needed), or the discrepancy rule at the scatter of the master curve's points (criterion
``discrepancy``). The whole curve RMS(N) is returned for the report (:func:`rms_versus_n`
tabulates it beside the staircase's).

The default criterion of time-domain data stays ``target``; ``discrepancy`` is there on
request. On the shipped time-domain datasets (``benchmarks/n_choice_table.py``, its table in
docs/method.md) the scatter of the shifted segments about the model-free master curve is
0.0005-0.002 decade, and the points of overlapping segments are correlated, so the
discrepancy rule asks for fits below what the superposition itself resolves: it takes 1.15
to 1.75 times the N of ``target`` (49 instead of 28 terms on the virtual Nafion) for at most
0.0003 decade less RMS, and the extra terms alternate (roughness 0.97-1.28 decades against
0.03-0.17): they fit noise. The target's cards are already within 2 times the noise. On
frequency inputs the two differ little (N 44 against 37 on the virtual sweeps, 28 against
31 on pyvisco's Eplexor export).

The smooth (Tikhonov) card that a roughness penalty gives instead is
:mod:`smpvisco.identification.tikhonov`.

Roughness (:func:`roughness`): the RMS second difference of log10 G_i along the grid (terms
below 1e-3 of the largest floored there), in decades. 0 for a geometric decay; neighbours
alternating by a factor r give 2 log10 r (0.8 for r = 2.5).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification.kramers_kronig import log_nnls, prony_design
from smpvisco.identification.least_squares_grid import (
    checked_master_curve,
    fit_on_grid,
    prony_grid,
)
from smpvisco.identification.prony import fit_error
from smpvisco.identification.superposition import scatter_noise

DISCREPANCY_FACTOR = 1.1  # Morozov's tau > 1: the fit need not go below the noise
PLATEAU_FRACTION = 0.05  # "no longer improves": within 5 % of the best RMS reached
ROUGHNESS_FLOOR = 1e-3
N_CRITERIA = ("discrepancy", "bic")


def roughness(G) -> float:
    """RMS second difference of log10 G_i (module docstring); NaN for fewer than 3 terms."""
    G = np.asarray(G, dtype=float)
    if G.size < 3 or not np.any(G > 0):
        return float("nan")
    logG = np.log10(np.maximum(G, ROUGHNESS_FLOOR * G.max()))
    return float(np.sqrt(np.mean(np.diff(logG, 2) ** 2)))


def stacked_design(log10_omega, channels, tau):
    S, L = prony_design(10.0 ** np.asarray(log10_omega, float), tau)
    blocks = {"storage": S, "loss": L}
    return np.vstack([blocks[c] for c in channels])


def stacked_targets(log10_storage, log10_loss, channels):
    values = {"storage": log10_storage, "loss": log10_loss}
    return np.concatenate([np.asarray(values[c], float) for c in channels])


@dataclass(frozen=True, eq=False)
class NChoice:
    """N chosen on the measured points, with the RMS(N) curve and the noise level."""

    n_terms: int
    criterion: str
    noise_log10: float
    rms_curve: tuple  # ((N, rms), ...)
    reached_noise: bool
    E: np.ndarray  # moduli of the chosen fit (grid terms, zeros included)
    E_eq: float
    tau: np.ndarray

    def summary(self) -> dict:
        return {
            "n_terms": self.n_terms,
            "criterion": self.criterion,
            "noise_log10": self.noise_log10,
            "rms_at_n": dict(self.rms_curve)[self.n_terms],
            "reached_noise": self.reached_noise,
            "roughness_log10": roughness(self.E),
            "rms_curve": [list(p) for p in self.rms_curve],
        }


def choose_n_on_measurements(
    log10_omega,
    log10_storage,
    log10_loss,
    noise_log10: float,
    n_values,
    *,
    channels=("storage", "loss"),
    criterion="discrepancy",
    margin_decades=0.0,
) -> NChoice:
    """N for a Prony card fitted to the measured (shifted) E' and/or E'' (module docstring).

    Parameters
    ----------
    log10_omega, log10_storage, log10_loss : array_like
        The shifted measured points (reduced rad/s, log10 MPa).
    noise_log10 : float
        The data's noise level sigma (decades): their scatter about the model-free master
        curve (:func:`smpvisco.identification.superposition.isotherm_residuals`).
    n_values : iterable of int
        The N tried, increasing.
    channels : tuple
        ``("storage", "loss")``, ``("storage",)`` or ``("loss",)``: what the card is fit to.
    criterion : str
        ``discrepancy`` | ``bic``.
    margin_decades : float
        Widening of the tau span beyond the data's t/2 rule.
    """
    if criterion not in N_CRITERIA:
        raise ValueError(f"unknown criterion {criterion!r} (one of {N_CRITERIA})")
    lw = np.asarray(log10_omega, float)
    y = stacked_targets(log10_storage, log10_loss, channels)
    span_lo, span_hi = -lw.max(), -lw.min()
    curve, fits = [], []
    for n in n_values:
        tau = 10.0 ** np.linspace(
            span_hi + margin_decades - math.log10(2.0),
            span_lo - margin_decades - math.log10(2.0),
            int(n),
        )
        A = stacked_design(lw, channels, tau)
        if "storage" not in channels:
            A = A[:, 1:]
        x, fitted = log_nnls(A, y)
        rms = float(np.sqrt(np.mean((fitted - y) ** 2)))
        curve.append((int(n), rms))
        fits.append((x, tau))
    k, reached = select_on_noise(curve, noise_log10, criterion, y.size)
    x, tau = fits[k]
    E_eq, E = (float(x[0]), x[1:]) if "storage" in channels else (0.0, x)
    return NChoice(curve[k][0], criterion, float(noise_log10), tuple(curve), reached, E, E_eq, tau)


def select_on_noise(curve, noise_log10, criterion, m) -> tuple[int, bool]:
    """Index into ``curve`` of the N chosen (module docstring) and whether it meets the noise."""
    rms = np.array([r for _, r in curve])
    reached = rms <= DISCREPANCY_FACTOR * noise_log10
    if criterion == "bic":
        bic = [m * math.log(max(r**2, 1e-300)) + (n + 1) * math.log(m) for n, r in curve]
        k = int(np.argmin(bic))
    elif np.any(reached):
        k = int(np.argmax(reached))
    else:
        k = int(np.argmax(rms <= (1.0 + PLATEAU_FRACTION) * rms.min()))
    return k, bool(reached[k])


# --------------------------------------------------------------------------- N on the master curve


AUTO_CRITERIA = ("target", "bic", "discrepancy")


@dataclass(frozen=True)
class AutoTerms:
    """How N is chosen when ``n_terms: auto`` (config ``prony.auto``)."""

    criterion: str = "target"
    target_rms_log10E: float = 0.004
    n_min: int = 2
    max_per_decade: float = 2.0

    @classmethod
    def from_mapping(cls, d) -> AutoTerms:
        auto = cls(**(d or {}))
        if auto.criterion not in AUTO_CRITERIA:
            raise InputError(
                "prony options", f"unknown criterion {auto.criterion!r}", "auto.criterion"
            )
        if not (auto.target_rms_log10E > 0 and auto.n_min >= 1 and auto.max_per_decade > 0):
            raise InputError(
                "prony options",
                "need target_rms_log10E > 0, n_min >= 1 and max_per_decade > 0",
                "auto",
            )
        return auto


def n_range(log10_t, max_per_decade=2.0, n_min=2) -> range:
    """N = n_min .. ceil(max_per_decade x span of the master curve in decades).

    Parameters
    ----------
    log10_t : array_like
        Reduced times of the master curve.
    max_per_decade : float
        Largest number of terms per decade.
    n_min : int
        Smallest N.

    Returns
    -------
    range
    """
    span = float(np.ptp(np.asarray(log10_t, dtype=float)))
    return range(max(n_min, 2), max(n_min + 1, math.ceil(max_per_decade * span)) + 1)


def choose_n_terms(
    log10_t, log10_E, auto: AutoTerms, margin_decades=0.0, source="master curve", E_eq=None
):
    """N by ``auto.criterion`` and the RMS(N) curve (fixed-grid fits for every N tried).

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve.
    auto : AutoTerms
        Criterion, target and the range of N.
    margin_decades : float
        Widening of the tau span (as the staircase's ``margin_decades``).
    source : str
        Names the input in error messages.
    E_eq : float, optional
        Fixed equilibrium modulus (None: fitted).

    Returns
    -------
    (int, list of (int, float))
        The chosen N and ``[(N, rms_log10E), ...]``.
    """
    log10_t, log10_E = checked_master_curve(log10_t, log10_E, source)
    curve, bic = [], []
    for n in n_range(log10_t, auto.max_per_decade, auto.n_min):
        fit = fit_on_grid(log10_t, log10_E, prony_grid(log10_t, n, margin_decades), source, E_eq)
        curve.append((n, fit.rms_log10E))
        m = log10_E.size
        bic.append(m * math.log(max(fit.rms_log10E**2, 1e-300)) + (n + 1) * math.log(m))
        if auto.criterion == "target" and fit.rms_log10E <= auto.target_rms_log10E:
            return n, curve
    if auto.criterion == "bic":
        return curve[int(np.argmin(bic))][0], curve
    if auto.criterion == "discrepancy":
        noise = scatter_noise(log10_t, log10_E)
        return curve[select_on_noise(curve, noise, "discrepancy", log10_E.size)[0]][0], curve
    return curve[plateau_index(curve)][0], curve


def plateau_index(curve) -> int:
    """Index of the smallest N within PLATEAU_FRACTION of the lowest RMS: where a
    target is out of reach, more terms that no longer improve the fit are not taken."""
    rms = np.array([r for _, r in curve])
    return int(np.argmax(rms <= (1.0 + PLATEAU_FRACTION) * rms.min()))


def rms_versus_n(
    log10_t, log10_E, n_values, staircase=None, margin_decades=0.0, E_eq=None, *, known=None
):
    """RMS log10 E of the fixed-grid least-squares fit (and of the staircase) for each N.

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve.
    n_values : iterable of int
        Numbers of terms (>= 2).
    staircase : callable, optional
        ``staircase(n) -> PronySeries`` (the paper's route); NaN where it is refused.
    margin_decades : float
        Widening of the tau span, as for the fits.
    E_eq : float, optional
        Fixed equilibrium modulus of the least-squares fits (None: fitted).
    known : mapping, optional
        ``{N: rms}`` of least-squares fits already made of this master curve on the same
        grids and E_eq (those :func:`choose_n_terms` made): taken, not refitted.

    Returns
    -------
    pandas.DataFrame
        ``n_terms, rms_log10E_least_squares, rms_log10E_staircase``.
    """
    log10_t, log10_E = checked_master_curve(log10_t, log10_E, "master curve")
    known = known or {}
    rows = []
    for n in n_values:
        if int(n) in known:
            rms = float(known[int(n)])
        else:
            grid = prony_grid(log10_t, int(n), margin_decades)
            rms = fit_on_grid(log10_t, log10_E, grid, E_eq=E_eq).rms_log10E
        stair = float("nan")
        if staircase is not None:
            try:
                stair = fit_error(staircase(int(n)), log10_t, log10_E)["rms_log10E"]
            except InputError:
                pass  # the staircase refused this N (negative moduli): no value
        rows.append((int(n), rms, stair))
    return pd.DataFrame(
        rows, columns=["n_terms", "rms_log10E_least_squares", "rms_log10E_staircase"]
    )
