"""Negative staircase moduli: merged into a neighbour, refused, or kept.

They come from a non-monotone H (negative h at the ends of the polynomial fit) or from
H(tau_min) > E_glassy. The second is generic at the glassy end with the paper's rules:
E_N = E_glassy - (H(tau_{N-1}) + H(tau_N))/2, and for a spectrum h that is still non-zero at
tau_min = t_min/2, H(tau_min) - E_eq exceeds E(t_min) - E_eq = integral h exp(-t_min/tau) by
about h (Ein(2) - E1(2)) = 1.27 h, so E_N can be slightly negative even for exact data. A
negative branch modulus is not a material. Rule (``on_negative``): ``merge`` (default) adds a
negative E_i to its larger neighbour and drops the term, which keeps sum E_i = E_neq, but only
while the negative moduli total less than ``negative_tolerance`` * E_neq (default 0.05). That
bound is the size of the ambiguity of E_glassy itself: on the shipped virtual data
max-measured, polynomial and spectrum-implied glassy moduli differ by 2-4 %, and the merge
there is 2.0 % (E_N = -13 MPa: H(tau_min) of the fitted polynomial's spectrum exceeds the
measured maximum, with h >= 0 everywhere). Beyond it the spectrum and the glassy modulus
disagree and the identification is refused; ``raise`` refuses any negative modulus; ``keep``
leaves them. Every merge is recorded (``PronyFit.negative_moduli`` of
:mod:`smpvisco.identification.staircase`) for the metrics and the report.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smpvisco.core.errors import InputError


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
