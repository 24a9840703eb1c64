"""The material card by least squares on the master curve (beside the paper's staircase).

The staircase (:mod:`smpvisco.identification.staircase`, eqs. 8-9) reads its moduli off a
continuous spectrum; its error is that of the spectrum plus the discretisation. This route
fits the series itself to the data (:func:`smpvisco.identification.least_squares_grid.fit_on_grid`,
optionally freeing the times with ``refine_tau``), with N fixed or chosen by
:func:`smpvisco.identification.n_choice.choose_n_terms` (``n_terms: auto``).

E_eq: ``E_eq: rule`` (default) holds it at the staircase's value (``prony.E_eq_rule``, the
paper's smallest measured modulus), so both cards share the equilibrium modulus the
paper's G_eq is defined by; ``E_eq: fitted`` fits it (>= 0) as the long-time limit of the
series, which lies below the last measured modulus when the data still relax there.

Terms with E_i = 0 (NNLS solutions are sparse) are dropped from the card: they change
nothing in E(t). E_glassy = E_eq + sum E_i is the fitted instantaneous modulus, E_neq =
sum E_i, and the shear and bulk moduli follow the staircase's conversions
(:class:`smpvisco.identification.prony.PronySeries`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smpvisco.core.errors import InputError
from smpvisco.identification.least_squares_grid import (
    checked_master_curve,
    fit_on_grid,
    prony_grid,
    refine_times,
)
from smpvisco.identification.n_choice import AutoTerms, choose_n_terms
from smpvisco.identification.prony import PronySeries, card_metrics
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.staircase import equilibrium_modulus

ROUTES = ("staircase", "least_squares")


@dataclass(frozen=True, eq=False)
class LeastSquaresProny:
    """The least-squares route's result: the card, the fit and the RMS(N) curve."""

    series: PronySeries
    n_terms_grid: int  # N of the grid (before zero terms were dropped)
    refined: bool
    rms_curve: tuple  # ((N, rms_log10E), ...) for the N tried (one entry if N was fixed)
    criterion: str | None  # "target" | "bic" when N was chosen, else None
    E_eq_fixed: bool = False  # E_eq held at a given value (the E_eq rule), not fitted

    def metrics(self, log10_t, log10_E) -> dict:
        # every term of a least-squares card has E_i > 0 (zero terms are dropped)
        return card_metrics(
            self.series,
            (log10_t, log10_E),
            head={"route": "least_squares"},
            counts={
                "n_terms_requested": self.n_terms_grid,
                "n_terms_criterion": self.criterion,
                "tau_refined": self.refined,
            },
            route={"n_negative_moduli": 0, "negative_moduli_total": 0.0},
        )


def material_card(fit, *, shift, T_ref, nu_rubbery, nu_glassy) -> PronySeries:
    """The card of a least-squares fit: nonzero terms, shear and bulk moduli.

    Parameters
    ----------
    fit : GridFit or FrequencyFit
        ``tau`` (descending), ``E``, ``E_eq``.
    shift : ShiftFunction
        The shift function the card carries.
    T_ref : float
        Reference temperature (degC).
    nu_rubbery, nu_glassy : float
        Poisson's ratios for G_eq and the G_i, kappa.

    Returns
    -------
    PronySeries
    """
    keep = np.asarray(fit.E) > 0
    tau, E = np.asarray(fit.tau)[keep], np.asarray(fit.E)[keep]
    return PronySeries.from_tensile_moduli(
        T_ref=T_ref, shift=shift, tau=tau, E=E, E_eq=fit.E_eq, nu_r=nu_rubbery, nu_g=nu_glassy
    )


def least_squares_prony(
    log10_t,
    log10_E,
    shift: ShiftFunction,
    T_ref: float,
    *,
    n_terms="auto",
    auto=None,
    refine_tau: bool = False,
    margin_decades: float = 0.0,
    E_eq: float | None = None,
    nu_rubbery: float = 0.5,
    nu_glassy: float = 0.35,
    source="master curve",
) -> LeastSquaresProny:
    """The material card by least squares on the master curve (module docstring).

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve at ``T_ref``.
    shift : ShiftFunction
        The shift function the card carries.
    T_ref : float
        Reference temperature (degC).
    n_terms : int or "auto"
        Terms of the tau grid, or chosen by ``auto``.
    auto : mapping or AutoTerms, optional
        The ``prony.auto`` config section.
    refine_tau : bool
        Free the relaxation times after the grid fit.
    margin_decades : float
        Widening of the tau span beyond t/2 of the data at each end.
    E_eq : float, optional
        Equilibrium modulus held fixed (e.g. by the staircase's ``E_eq_rule``); None: fitted.
    nu_rubbery, nu_glassy : float
        Poisson's ratios for G_eq and the G_i, kappa.
    source : str
        Names the input in error messages.

    Returns
    -------
    LeastSquaresProny
    """
    log10_t, log10_E = checked_master_curve(log10_t, log10_E, source)
    auto = auto if isinstance(auto, AutoTerms) else AutoTerms.from_mapping(auto)
    criterion = None
    if n_terms == "auto":
        n, curve = choose_n_terms(log10_t, log10_E, auto, margin_decades, source, E_eq)
        criterion = auto.criterion
    elif isinstance(n_terms, int) and not isinstance(n_terms, bool) and n_terms >= 2:
        n, curve = int(n_terms), None
    else:
        raise InputError("prony options", f"n_terms must be >= 2 or 'auto', got {n_terms!r}")
    grid = prony_grid(log10_t, n, margin_decades)
    fit = fit_on_grid(log10_t, log10_E, grid, source, E_eq, reduced=not refine_tau)
    if refine_tau:
        fit = refine_times(log10_t, log10_E, fit, fixed_E_eq=E_eq is not None)
    if curve is None:
        curve = [(n, fit.rms_log10E)]
    keep = fit.E > 0
    if not (fit.E_eq > 0 and np.any(keep)):
        raise InputError(
            source,
            f"least-squares Prony fit gave E_eq = {fit.E_eq:.3g} MPa and "
            f"{np.count_nonzero(keep)} nonzero terms: the master curve does not relax to a "
            "positive equilibrium modulus in the window (check the data's domain and units)",
        )
    series = material_card(
        fit, shift=shift, T_ref=T_ref, nu_rubbery=nu_rubbery, nu_glassy=nu_glassy
    )
    return LeastSquaresProny(
        series, n, bool(refine_tau), tuple(curve), criterion, E_eq_fixed=E_eq is not None
    )


def least_squares_from_config(
    log10_t, log10_E, shift, T_ref, *, section: dict, prony: dict, source="master curve", poly=None
) -> LeastSquaresProny:
    """:func:`least_squares_prony` with the ``prony_least_squares`` and ``prony`` sections.

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve.
    shift : ShiftFunction
        The shift function the card carries.
    T_ref : float
        Reference temperature (degC).
    section : dict
        ``prony_least_squares`` (``n_terms``, ``refine_tau``, ``auto``).
    prony : dict
        ``prony`` (Poisson's ratios and ``margin_decades`` are shared with the staircase).
    source : str
        Names the input in error messages.
    poly : LogPolynomial, optional
        For the ``polynomial_at_tmax`` E_eq rule.

    Returns
    -------
    LeastSquaresProny
    """
    E_eq = None
    if section.get("E_eq", "rule") == "rule":
        E_eq = equilibrium_modulus(prony["E_eq_rule"], np.asarray(log10_E, dtype=float), poly)
    return least_squares_prony(
        log10_t,
        log10_E,
        shift,
        T_ref,
        n_terms=section.get("n_terms", "auto"),
        auto=section.get("auto"),
        refine_tau=bool(section.get("refine_tau", False)),
        margin_decades=float(prony.get("margin_decades", 0.0)),
        E_eq=E_eq,
        nu_rubbery=float(prony["nu_rubbery"]),
        nu_glassy=float(prony["nu_glassy"]),
        source=source,
    )
