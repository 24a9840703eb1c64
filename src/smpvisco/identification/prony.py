"""The material card: a discrete Prony series (paper eq. 3) and its fit figures.

    E(t) = E_eq + sum_i E_i exp(-t / tau_i)                                      (eq. 3)

Moduli: G_eq = E_eq/(2(1+nu_r)), G_i = E_i/(2(1+nu_g)), kappa = E_neq/(3(1-2 nu_g)),
E_neq = E_glassy - E_eq. The card is read by every simulation (``results/prony/prony.json``);
both routes that identify it (the paper's staircase, :mod:`smpvisco.identification.staircase`,
and least squares, :mod:`smpvisco.identification.prony_fit`) report it through
:func:`card_metrics`. FE exports of the card (with its shift law):
``smpvisco.identification.card_exports``.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.identification.decay import decay
from smpvisco.identification.shift.function import ShiftFunction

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
        if T is None:  # tau_i a with a = 1 is tau_i exactly: no factor to apply
            return self.E_eq + decay(t[..., None] / self.tau) @ self.E
        t, a = np.broadcast_arrays(t, self.shift.a(T))
        reduced = t[..., None] / (self.tau * a[..., None])
        return self.E_eq + decay(reduced) @ self.E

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
    def from_tensile_moduli(
        cls, *, T_ref, shift, tau, E, E_eq, nu_r, nu_g, E_neq=None, E_glassy=None
    ) -> PronySeries:
        """The card of the tensile branch moduli ``E`` and ``E_eq`` (MPa).

        The shear moduli follow from G = E / (2 (1 + nu)), with the glassy Poisson ratio
        ``nu_g`` for the branches and the rubbery ``nu_r`` for the equilibrium spring, and
        the bulk modulus of the branches from kappa = E_neq / (3 (1 - 2 nu_g)).
        ``E_neq`` defaults to sum(E) and ``E_glassy`` to E_eq + E_neq.
        """
        E = np.asarray(E, dtype=float)
        E_neq = float(E.sum() if E_neq is None else E_neq)
        return cls(
            T_ref=float(T_ref),
            shift=shift,
            tau=np.asarray(tau, dtype=float),
            E=E,
            G=E / (2.0 * (1.0 + nu_g)),
            E_eq=float(E_eq),
            G_eq=float(E_eq / (2.0 * (1.0 + nu_r))),
            E_glassy=float(E_eq + E_neq if E_glassy is None else E_glassy),
            E_neq=E_neq,
            kappa=float(E_neq / (3.0 * (1.0 - 2.0 * nu_g))),
            nu_r=float(nu_r),
            nu_g=float(nu_g),
        )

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


def fit_error(series: PronySeries, log10_t, log10_E) -> dict:
    """RMS and max |log10 E_Prony(t) - log10 E_master| over the master-curve points."""
    log10_t = np.asarray(log10_t, dtype=float)
    d = np.log10(series.relaxation_modulus(10.0**log10_t)) - np.asarray(log10_E, dtype=float)
    return {"rms_log10E": float(np.sqrt(np.mean(d**2))), "max_log10E": float(np.max(np.abs(d)))}
