"""Discrete Prony series from the cumulative spectrum (paper eqs. 3, 7-9).

    E(t) = E_eq + sum_i E_i exp(-t / tau_i)                                      (eq. 3)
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

Moduli: G_eq = E_eq/(2(1+nu_r)), G_i = E_i/(2(1+nu_g)), kappa = E_neq/(3(1-2 nu_g)).

Negative E_i. They come from a non-monotone H (negative h at the ends of the polynomial
fit) or from H(tau_min) > E_glassy. The second is generic at the glassy end with the paper's
rules: E_N = E_glassy - (H(tau_{N-1}) + H(tau_N))/2, and for a spectrum h that is still
non-zero at tau_min = t_min/2, H(tau_min) - E_eq exceeds E(t_min) - E_eq =
integral h exp(-t_min/tau) by about h (Ein(2) - E1(2)) = 1.27 h, so E_N can be slightly
negative even for exact data. A negative branch modulus is not a material. Rule
(``on_negative``): ``merge`` (default) adds a negative E_i to its larger neighbour and
drops the term, which keeps sum E_i = E_neq, but only while the negative moduli total
less than ``negative_tolerance`` * E_neq (default 0.05). That bound is the size of the
ambiguity of E_glassy itself: on the shipped virtual data max-measured, polynomial and
spectrum-implied glassy moduli differ by 2-4 %, and the merge there is 2.0 % (E_N = -13 MPa:
H(tau_min) of the fitted polynomial's spectrum exceeds the measured maximum, with h >= 0
everywhere). Beyond it the spectrum and
the glassy modulus disagree and the identification is refused; ``raise`` refuses any
negative modulus; ``keep`` leaves them. Every merge is recorded
(``PronyFit.negative_moduli``) for the metrics and the report.

FE exports of the card (with its shift law): ``smpvisco.identification.card_exports``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.identification import spectrum as sp
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.spectrum import LogPolynomial

SPECTRUM_ROUTES = ("schwarzl_staverman", "nnls")
E_EQ_RULES = ("min_measured", "polynomial_at_tmax")
E_GLASSY_RULES = ("max_measured", "polynomial_at_tmin")
PRONY_KEYS = (
    "T_ref",
    "shift",
    "tau",
    "E",
    "G",
    "E_eq",
    "G_eq",
    "E_glassy",
    "E_neq",
    "kappa",
    "nu_r",
    "nu_g",
)


# --- eqs. 8 and 9 ----------------------------------------------------------------------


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


def tau_mass_span(tau, G, tail: float = 0.01) -> float:
    """Decades of tau that carry all but ``tail`` of sum G_i at each end (cumulative G over
    log tau, linear between the terms): the relaxation-time range of the model itself, not
    of the t = 2 tau rule that places its end terms."""
    order = np.argsort(tau)
    x, g = np.log10(np.asarray(tau, dtype=float)[order]), np.asarray(G, dtype=float)[order]
    if g.size < 2 or not np.all(g >= 0) or g.sum() <= 0:
        return float("nan")
    weight = np.cumsum(g) / g.sum()
    return float(np.interp(1.0 - tail, weight, x) - np.interp(tail, weight, x))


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


# --- the material card -------------------------------------------------------------------


def _frozen(values) -> np.ndarray:
    a = np.array(values, dtype=float)
    a.flags.writeable = False
    return a


@dataclass(frozen=True, eq=False)
class PronySeries:
    """The material card every simulation reads (``results/prony/prony.json``)."""

    T_ref: float
    shift: ShiftFunction
    tau: np.ndarray  # s, descending, i = 1 at tau_max
    E: np.ndarray  # MPa
    G: np.ndarray  # MPa
    E_eq: float
    G_eq: float
    E_glassy: float
    E_neq: float
    kappa: float
    nu_r: float
    nu_g: float

    def __post_init__(self):
        for name in ("tau", "E", "G"):
            object.__setattr__(self, name, _frozen(getattr(self, name)))
        if not (self.tau.shape == self.E.shape == self.G.shape) or self.tau.ndim != 1:
            raise ValueError("tau, E and G must be 1-D arrays of one length")

    @property
    def G_instantaneous(self) -> float:
        """G_0 = G_eq + sum G_i, the shear modulus of the instantaneous (glassy) response."""
        return float(self.G_eq + self.G.sum())

    def relaxation_modulus(self, t, T=None):
        """E(t) by eq. 3; at temperature T the times are tau_i a(T) (T=None: reference)."""
        t = np.asarray(t, dtype=float)
        a = np.ones_like(t) if T is None else self.shift.a(T)
        t, a = np.broadcast_arrays(t, a)
        reduced = t[..., None] / (self.tau * a[..., None])
        return self.E_eq + np.exp(-reduced) @ self.E

    def to_dict(self) -> dict:
        return {
            "T_ref": float(self.T_ref),
            "shift": self.shift.to_dict(),
            "tau": self.tau.tolist(),
            "E": self.E.tolist(),
            "G": self.G.tolist(),
            "E_eq": float(self.E_eq),
            "G_eq": float(self.G_eq),
            "E_glassy": float(self.E_glassy),
            "E_neq": float(self.E_neq),
            "kappa": float(self.kappa),
            "nu_r": float(self.nu_r),
            "nu_g": float(self.nu_g),
        }

    @classmethod
    def from_dict(cls, d: dict, source="prony.json") -> PronySeries:
        missing = [k for k in PRONY_KEYS if k not in d]
        if missing:
            raise InputError(source, "missing key", where=missing[0])
        try:
            shift = ShiftFunction.from_dict(d["shift"])
        except (KeyError, ValueError, TypeError) as exc:
            raise InputError(source, f"bad shift function: {exc}", where="shift") from None
        tau = np.asarray(d["tau"], dtype=float)
        for key in ("tau", "E", "G"):
            values = np.asarray(d[key], dtype=float)
            if values.ndim != 1 or values.size != tau.size or not np.all(np.isfinite(values)):
                raise InputError(source, f"must be {tau.size} finite numbers", where=key)
        if np.any(tau <= 0) or np.any(np.diff(tau) >= 0):
            raise InputError(
                source, "relaxation times must be positive and descending", where="tau"
            )
        scalars = {}
        for key in ("T_ref", "E_eq", "G_eq", "E_glassy", "E_neq", "kappa", "nu_r", "nu_g"):
            try:
                scalars[key] = float(d[key])
            except (TypeError, ValueError):
                raise InputError(source, "not a number", where=key) from None
        return cls(shift=shift, tau=tau, E=d["E"], G=d["G"], **scalars)

    def save_json(self, path) -> None:
        atomic_write_json(path, self.to_dict())

    @classmethod
    def load_json(cls, path) -> PronySeries:
        path = Path(path)
        try:
            d = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise InputError(
                path, f"not valid JSON: {exc.msg}", where=f"line {exc.lineno}"
            ) from None
        return cls.from_dict(d, source=path)

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame(
            {
                "i": np.arange(1, self.tau.size + 1),
                "tau_s": self.tau,
                "E_MPa": self.E,
                "G_MPa": self.G,
            }
        )

    def to_csv(self, path) -> None:
        atomic_write_csv(path, self.to_frame())


@dataclass(frozen=True)
class NegativeModulus:
    """A staircase modulus that came out negative, and what was done with it."""

    i: int  # 1-based index in the staircase before any merge
    tau: float
    E: float
    merged_into_tau: float | None  # None: kept as is ("keep") or refused ("raise")

    def to_dict(self) -> dict:
        return {
            "i": self.i,
            "tau_s": self.tau,
            "E_MPa": self.E,
            "merged_into_tau_s": self.merged_into_tau,
        }


def resolve_negative_moduli(tau, E, E_neq, rule="merge", tolerance=0.05, source="master curve"):
    """Apply the negative-modulus rule; returns ``(tau, E, [NegativeModulus])``.

    ``merge`` (default): while some E_i < 0, add it to its larger adjacent term and drop
    term i. This keeps sum E_i = E_neq (so E_eq + sum E_i = E_glassy and kappa stay
    consistent) and changes N; it is refused (InputError) when the negative moduli total
    more than ``tolerance`` * E_neq, because then the spectrum itself is unusable, not just
    its ends. ``raise``: any negative modulus is an InputError. ``keep``: left as is.
    """
    if rule not in ("merge", "raise", "keep"):
        raise ValueError(f"unknown negative-modulus rule {rule!r} (merge | raise | keep)")
    tau = np.array(tau, dtype=float)
    E = np.array(E, dtype=float)
    negative = np.flatnonzero(E < 0)
    if negative.size == 0:
        return tau, E, []
    listing = ", ".join(f"i={i + 1} (tau={tau[i]:.3g} s, E={E[i]:.3g} MPa)" for i in negative[:5])
    total = float(-E[negative].sum())
    hint = (
        "the cumulative spectrum is not monotone there (negative h at the ends of the "
        "polynomial fit, or H(tau_min) above E_glassy); try fewer terms, a smaller "
        "margin, another polynomial order or the polynomial_at_tmin glassy rule, or the "
        "least-squares card (prony_least_squares.card: true), which fits E(t) itself and "
        "has no negative moduli"
    )
    if rule == "keep":
        return (
            tau,
            E,
            [NegativeModulus(int(i) + 1, float(tau[i]), float(E[i]), None) for i in negative],
        )
    if rule == "raise" or total > tolerance * E_neq:
        why = (
            ""
            if rule == "raise"
            else (f" total {total:.3g} MPa exceeds {tolerance:g} of E_neq = {E_neq:.4g} MPa:")
        )
        raise InputError(source, f"{negative.size} negative Prony moduli {listing};{why} {hint}")
    original = np.arange(1, tau.size + 1)
    records = []
    while np.any(E < 0):
        k = int(np.flatnonzero(E < 0)[0])
        neighbours = [j for j in (k - 1, k + 1) if 0 <= j < E.size]
        if len(E) <= 2:
            raise InputError(source, f"negative Prony moduli {listing}; nothing left to merge")
        j = max(neighbours, key=lambda n: E[n])
        records.append(NegativeModulus(int(original[k]), float(tau[k]), float(E[k]), float(tau[j])))
        E[j] += E[k]
        tau, E, original = np.delete(tau, k), np.delete(E, k), np.delete(original, k)
    return tau, E, records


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
    series = PronySeries(
        T_ref=float(T_ref),
        shift=shift,
        tau=tau,
        E=E,
        G=E / (2.0 * (1.0 + nu_g)),
        E_eq=float(E_eq),
        G_eq=float(E_eq / (2.0 * (1.0 + nu_r))),
        E_glassy=float(E_glassy),
        E_neq=float(E_neq),
        kappa=float(E_neq / (3.0 * (1.0 - 2.0 * nu_g))),
        nu_r=float(nu_r),
        nu_g=float(nu_g),
    )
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


def card_metrics(series: PronySeries, master, *, head=None, counts=None, route=None) -> dict:
    """The metrics of a material card, as both Prony routes write them.

    Parameters
    ----------
    series
        The card.
    master
        ``(log10_t, log10_E)`` of the master curve, for the ``prony_*`` fit errors.
    head, counts, route
        Route-specific entries, placed first, after ``n_terms``, and after the tau span
        (the order of the keys is the order in the metrics files).

    Returns
    -------
    dict
        Moduli, term counts, tau and G ranges, the tau span of 98 % of sum G_i, the
        route's entries and the fit errors ``prony_*`` on the master curve.
    """
    s = series
    m = {
        **(head or {}),
        "E_eq": s.E_eq,
        "G_eq": s.G_eq,
        "E_glassy": s.E_glassy,
        "E_neq": s.E_neq,
        "kappa": s.kappa,
        "G_instantaneous": s.G_instantaneous,
        "n_terms": int(s.tau.size),
        **(counts or {}),
        "tau_max": float(s.tau[0]),
        "tau_min": float(s.tau[-1]),
        "G_max": float(s.G.max()),
        "G_min": float(s.G.min()),
        "log10_G_range_decades": float(np.log10(s.G.max() / s.G.min()))
        if s.G.min() > 0
        else float("nan"),
        "log10_tau_span_98_decades": tau_mass_span(s.tau, s.G),
        **(route or {}),
    }
    m.update({f"prony_{k}": v for k, v in fit_error(s, *master).items()})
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
) -> PronyFit:
    """The whole identification chain of Sec. 3.2: polynomial, eq. 5, eq. 6, eqs. 8-9.

    ``poly`` may be passed in (e.g. read back from ``log_polynomial.json``) instead of
    being refitted. The keyword names follow config.yaml's ``spectrum``/``prony`` sections.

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
    if spectrum_route == "nnls":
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
    log10_t, log10_E, shift, T_ref, prony: dict, spectrum: dict, *, poly=None, source="master curve"
) -> PronyFit:
    """:func:`prony_from_master_curve` with the ``prony`` and ``spectrum`` config sections."""
    return prony_from_master_curve(
        log10_t,
        log10_E,
        shift,
        T_ref,
        poly=poly,
        polynomial_order=spectrum["polynomial_order"],
        grid_points_per_decade=spectrum["grid_points_per_decade"],
        ss_method=spectrum["ss_method"],
        nnls_points_per_decade=spectrum["nnls_points_per_decade"],
        source=source,
        **prony,
    )


def fit_error(series: PronySeries, log10_t, log10_E) -> dict:
    """RMS and max |log10 E_Prony(t) - log10 E_master| over the master-curve points."""
    log10_t = np.asarray(log10_t, dtype=float)
    d = np.log10(series.relaxation_modulus(10.0**log10_t)) - np.asarray(log10_E, dtype=float)
    return {"rms_log10E": float(np.sqrt(np.mean(d**2))), "max_log10E": float(np.max(np.abs(d)))}
