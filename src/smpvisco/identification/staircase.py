"""The paper's staircase: a discrete Prony series from the cumulative spectrum (eqs. 7-9).

    H_disc(tau) = E_eq + sum_i E_i [tau < tau_i]                                 (eq. 7)
    tau_i = tau_max (tau_min / tau_max)^((i-1)/(N-1)),  i = 1..N                 (eq. 8, corrected)
    E_1 = (H(tau_1) + H(tau_2))/2 - E_eq
    E_i = (H(tau_{i+1}) - H(tau_{i-1}))/2,  1 < i < N                            (eq. 9, corrected)
    E_N = E_neq - sum_{i<N} E_i,   E_neq = E_glassy - E_eq

With tau descending and H including E_eq, H(tau_{i+1}) >= H(tau_{i-1}) for a
non-negative spectrum. The staircase telescopes: sum_{i<N} E_i = (H(tau_{N-1}) + H(tau_N))/2
- E_eq, so E_N = E_glassy - (H(tau_{N-1}) + H(tau_N))/2 and E_eq + sum E_i = E_glassy exactly.

Span rule for eq. 8: eq. 5 samples the master curve at t = 2 tau, so the relaxation times the
data resolve are tau in [t_min/2, t_max/2]; tau_max = t_max/2 * 10^margin and
tau_min = t_min/2 / 10^margin with ``margin_decades`` (config, default 0). Outside the
spectrum grid H is held constant (E_eq above, its shortest-tau value below), so terms beyond
the span get no weight except E_N, which takes the remainder by construction.

E_eq rules: ``min_measured`` (paper) = smallest modulus of the master curve,
``polynomial_at_tmax`` = the log-polynomial at the longest time. E_glassy rules:
``max_measured`` (paper) = largest modulus of the master curve, ``polynomial_at_tmin`` =
the log-polynomial at the data's t_min, extrapolated by ``margin_decades`` when that is > 0.

Staircase moduli that come out negative are merged, refused or kept by
:func:`smpvisco.identification.negative_moduli.resolve_negative_moduli`; the card and its
conversions to shear and bulk moduli are :class:`smpvisco.identification.prony.PronySeries`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification import spectrum as sp
from smpvisco.identification.negative_moduli import resolve_negative_moduli
from smpvisco.identification.prony import PronySeries, card_metrics
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.spectrum import LogPolynomial

SPECTRUM_ROUTES = ("schwarzl_staverman", "nnls")
E_EQ_RULES = ("min_measured", "polynomial_at_tmax")
E_GLASSY_RULES = ("max_measured", "polynomial_at_tmin")


def relaxation_times(tau_max: float, tau_min: float, n: int) -> np.ndarray:
    """Corrected eq. 8: tau_1 = tau_max, log-uniform, descending to tau_N = tau_min."""
    if n < 2:
        raise ValueError(f"need at least 2 relaxation times, got {n}")
    if not (tau_max > tau_min > 0):
        raise ValueError(f"need tau_max > tau_min > 0, got {tau_max!r}, {tau_min!r}")
    i = np.arange(n)
    return tau_max * (tau_min / tau_max) ** (i / (n - 1))


def tau_bounds(log10_t_min, log10_t_max, margin_decades=0.0, t_over_tau=2.0):
    """(tau_max, tau_min) from the master-curve span: t/2 at each end, widened by a margin."""
    tau_max = 10.0 ** (log10_t_max + margin_decades) / t_over_tau
    tau_min = 10.0 ** (log10_t_min - margin_decades) / t_over_tau
    return float(tau_max), float(tau_min)


def staircase_moduli(H, tau, E_eq: float, E_neq: float) -> np.ndarray:
    """Corrected eq. 9. ``H``: values H(tau_i) (array) or a callable H(tau); tau descending."""
    tau = np.asarray(tau, dtype=float)
    if tau.size < 2 or np.any(np.diff(tau) >= 0):
        raise ValueError("tau must hold at least 2 strictly descending values (i = 1 at tau_max)")
    Hi = np.asarray(H(tau) if callable(H) else H, dtype=float)
    if Hi.shape != tau.shape:
        raise ValueError(f"H has shape {Hi.shape}, tau {tau.shape}")
    E = np.empty_like(tau)
    E[0] = 0.5 * (Hi[0] + Hi[1]) - E_eq
    E[1:-1] = 0.5 * (Hi[2:] - Hi[:-2])
    E[-1] = E_neq - E[:-1].sum()
    return E


def equilibrium_modulus(rule, log10_E, poly=None) -> float:
    if rule == "min_measured":
        return float(10.0 ** np.min(log10_E))
    if rule == "polynomial_at_tmax":
        return float(10.0 ** poly.value(poly.log10_t_max))
    raise ValueError(f"unknown E_eq rule {rule!r} (one of {E_EQ_RULES})")


def glassy_modulus(rule, log10_E, poly=None, log10_t=None) -> float:
    """``polynomial_at_tmin`` evaluates the fit at ``log10_t`` (default: the data's t_min)."""
    if rule == "max_measured":
        return float(10.0 ** np.max(log10_E))
    if rule == "polynomial_at_tmin":
        log10_t = poly.log10_t_min if log10_t is None else log10_t
        return float(10.0 ** poly.value(log10_t))
    raise ValueError(f"unknown E_glassy rule {rule!r} (one of {E_GLASSY_RULES})")


def build_series(
    spectrum,
    shift: ShiftFunction,
    T_ref: float,
    tau,
    *,
    E_eq: float,
    E_glassy: float,
    nu_r: float,
    nu_g: float,
    on_negative="merge",
    negative_tolerance=0.05,
    source="master curve",
):
    """Eq. 9 on ``spectrum.H_at`` at the given tau, negative-modulus rule, moduli conversions.

    ``spectrum`` is any object with ``H_at(tau)``
    (``smpvisco.identification.spectrum.Spectrum``) whose H includes the same E_eq.
    Returns ``(PronySeries, [NegativeModulus])``.
    """
    tau = np.asarray(tau, dtype=float)
    E_neq = E_glassy - E_eq
    if not (E_eq > 0 and E_neq > 0):
        raise InputError(
            source, f"need 0 < E_eq < E_glassy, got E_eq={E_eq:.4g}, E_glassy={E_glassy:.4g} MPa"
        )
    E = staircase_moduli(spectrum.H_at(tau), tau, E_eq, E_neq)
    tau, E, negatives = resolve_negative_moduli(
        tau, E, E_neq, on_negative, negative_tolerance, source
    )
    series = PronySeries.from_tensile_moduli(
        T_ref=T_ref, shift=shift, tau=tau, E=E, E_eq=E_eq, nu_r=nu_r, nu_g=nu_g,
        E_neq=E_neq, E_glassy=E_glassy,
    )  # fmt: skip
    return series, negatives


@dataclass(frozen=True, eq=False)
class PronyFit:
    """Everything the identification of Sec. 3.2 produced, for artifacts and metrics."""

    series: PronySeries
    spectrum: object  # smpvisco.identification.spectrum.Spectrum
    poly: object  # smpvisco.identification.spectrum.LogPolynomial
    negative_moduli: tuple  # NegativeModulus records
    n_terms_requested: int

    def metrics(self, log10_t, log10_E) -> dict:
        m = card_metrics(
            self.series,
            (log10_t, log10_E),
            counts={"n_terms_requested": self.n_terms_requested},
            route={
                "polynomial_rms_log10E": self.poly.rms_residual,
                "n_negative_moduli": len(self.negative_moduli),
                "negative_moduli_total": float(sum(r.E for r in self.negative_moduli)),
            },
        )
        m.update(self.spectrum.negative.to_dict())
        return m


def prony_from_master_curve(
    log10_t,
    log10_E,
    shift: ShiftFunction,
    T_ref: float,
    *,
    n_terms: int = 28,
    polynomial_order: int = 7,
    grid_points_per_decade: int = 50,
    E_eq_rule: str = "min_measured",
    E_glassy_rule: str = "max_measured",
    nu_rubbery: float = 0.5,
    nu_glassy: float = 0.35,
    margin_decades: float = 0.0,
    ss_method: str = "paper",
    on_negative: str = "merge",
    negative_tolerance: float = 0.05,
    spectrum_route: str = "schwarzl_staverman",
    nnls_points_per_decade: float = 4.0,
    poly=None,
    source="master curve",
    spec=None,
) -> PronyFit:
    """The whole identification chain of Sec. 3.2: polynomial, eq. 5, eq. 6, eqs. 8-9.

    ``poly`` may be passed in (e.g. read back from ``log_polynomial.json``) instead of
    being refitted, and ``spec``, the spectrum of an earlier call on the same master curve
    and options (it does not depend on ``n_terms``: :func:`staircase_by_terms`). The keyword
    names follow config.yaml's ``spectrum``/``prony`` sections.

    ``spectrum_route``: where the staircase takes H from: ``schwarzl_staverman`` (the
    paper: eq. 5 on the polynomial) or ``nnls`` (the regularised non-negative route of
    :func:`smpvisco.identification.spectrum.nnls_spectrum`). A single global polynomial cannot
    follow a master curve with a sharp transition between two plateaus (it oscillates, h turns
    negative and the staircase breaks down); the NNLS route has no such limit.
    """

    log10_t = np.asarray(log10_t, dtype=float)
    log10_E = np.asarray(log10_E, dtype=float)
    if E_eq_rule not in E_EQ_RULES:
        raise ValueError(f"unknown E_eq rule {E_eq_rule!r} (one of {E_EQ_RULES})")
    if E_glassy_rule not in E_GLASSY_RULES:
        raise ValueError(f"unknown E_glassy rule {E_glassy_rule!r} (one of {E_GLASSY_RULES})")
    if ss_method not in sp.SS_METHODS:
        raise ValueError(f"unknown Schwarzl-Staverman method {ss_method!r}")
    if poly is None:
        poly = sp.fit_log_polynomial(log10_t, log10_E, polynomial_order, source=source)
    if spectrum_route not in SPECTRUM_ROUTES:
        raise ValueError(f"unknown spectrum route {spectrum_route!r} (one of {SPECTRUM_ROUTES})")
    E_eq = equilibrium_modulus(E_eq_rule, log10_E, poly)
    if spec is not None:
        pass  # given: the same master curve, rules and route
    elif spectrum_route == "nnls":
        spec, _ = sp.nnls_spectrum(
            log10_t, log10_E, E_eq, points_per_decade=nnls_points_per_decade, source=source
        )
    else:
        spec = sp.schwarzl_staverman_spectrum(poly, E_eq, grid_points_per_decade, ss_method)
    tau_max, tau_min = tau_bounds(
        poly.log10_t_min, poly.log10_t_max, margin_decades, sp.SS_METHODS[ss_method][1]
    )
    tau = relaxation_times(tau_max, tau_min, n_terms)
    E_glassy = glassy_modulus(E_glassy_rule, log10_E, poly, poly.log10_t_min - margin_decades)
    series, negatives = build_series(
        spec,
        shift,
        T_ref,
        tau,
        E_eq=E_eq,
        E_glassy=E_glassy,
        nu_r=nu_rubbery,
        nu_g=nu_glassy,
        on_negative=on_negative,
        negative_tolerance=negative_tolerance,
        source=source,
    )
    return PronyFit(series, spec, poly, tuple(negatives), int(n_terms))


def read_identification(master_curve_csv, shift_fit_json, log_polynomial_json):
    """The identification artifacts the staircase starts from: ``(log10_t, log10_E, shift,
    poly)`` from ``master_curve.csv``, the selected function of ``shift_fit.json`` and
    ``log_polynomial.json``."""

    master = pd.read_csv(master_curve_csv)
    with open(shift_fit_json) as handle:
        shift_fit = json.load(handle)
    with open(log_polynomial_json) as handle:
        poly = LogPolynomial.from_dict(json.load(handle), str(log_polynomial_json))
    return (
        master["log10_t_reduced"].to_numpy(),
        master["log10_E"].to_numpy(),
        ShiftFunction.from_dict(shift_fit[shift_fit["selected"]]),
        poly,
    )


def prony_from_config(
    log10_t,
    log10_E,
    shift,
    T_ref,
    prony: dict,
    spectrum: dict,
    *,
    poly=None,
    source="master curve",
    spec=None,
) -> PronyFit:
    """:func:`prony_from_master_curve` with the ``prony`` and ``spectrum`` config sections."""
    return prony_from_master_curve(
        log10_t,
        log10_E,
        shift,
        T_ref,
        poly=poly,
        spec=spec,
        polynomial_order=spectrum["polynomial_order"],
        grid_points_per_decade=spectrum["grid_points_per_decade"],
        ss_method=spectrum["ss_method"],
        nnls_points_per_decade=spectrum["nnls_points_per_decade"],
        source=source,
        **prony,
    )


def staircase_by_terms(
    log10_t, log10_E, shift, T_ref, prony: dict, spectrum: dict, *, poly=None, source="master curve"
):
    """N -> :func:`prony_from_config` with ``n_terms = N``, for many N on one master curve.

    The polynomial and the spectrum do not depend on N: the first call that succeeds
    computes them, the later ones reuse them (the RMS(N) curve of the staircase builds a
    card for every N of its range; the spectrum was most of each card's time).
    """
    shared = {"poly": poly, "spec": None}

    def card(n) -> PronyFit:
        fit = prony_from_config(
            log10_t,
            log10_E,
            shift,
            T_ref,
            {**prony, "n_terms": n},
            spectrum,
            poly=shared["poly"],
            source=source,
            spec=shared["spec"],
        )
        shared["poly"], shared["spec"] = fit.poly, fit.spectrum
        return fit

    return card
