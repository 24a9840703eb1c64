"""Every shift law fitted to the same factors: the candidates of the law selection.

The polynomial, WLF and Arrhenius laws of :mod:`smpvisco.identification.shift.laws` and the
piecewise and table laws of :mod:`smpvisco.identification.shift.laws_tg`; a degenerate WLF
fit carries why (``ShiftFit.degenerate``), and :func:`~smpvisco.identification.shift.laws.
select_law` keeps it out of ``best``.
"""

from __future__ import annotations

from dataclasses import replace

from smpvisco.identification.shift import laws_tg
from smpvisco.identification.shift.laws import (
    fit_arrhenius_shift,
    fit_polynomial_shift,
    fit_wlf_shift,
)


def fit_shift_laws(T, log10a, weights, *, T_ref: float, order: int = 3, T_g=None):
    """Every shift law fitted to the same factors: ``({law: ShiftFit or None}, {law: why})``.

    The polynomial, WLF and Arrhenius laws here, the piecewise and table laws of
    :mod:`smpvisco.identification.shift.laws_tg`; a degenerate WLF fit carries why
    (``ShiftFit.degenerate``) and is kept out of ``best``.

    Parameters
    ----------
    T, log10a, weights : array_like
        Temperatures (degC), shift factors, 1/sigma per factor.
    T_ref : float
        Reference temperature (degC).
    order : int
        Order of the polynomial.
    T_g : float, optional
        The piecewise law's transition temperature (None: fitted).

    Returns
    -------
    (dict, dict)
        The fits (None where a law cannot be fitted) and the reason for each None.
    """
    fits = {"polynomial": fit_polynomial_shift(T, log10a, weights, order)}
    problems = {}
    for name, fitter in (("wlf", fit_wlf_shift), ("arrhenius", fit_arrhenius_shift)):
        try:
            fits[name] = fitter(T, log10a, weights, T_ref)
        except ValueError as exc:
            fits[name], problems[name] = None, str(exc)
    if fits["wlf"] is not None:
        why = laws_tg.wlf_degeneracy(fits["wlf"].function, T, log10a, weights)
        fits["wlf"] = replace(fits["wlf"], degenerate=why)
    laws_tg.add_tg_laws(fits, problems, T, log10a, weights, T_ref=T_ref, T_g=T_g)
    return fits, problems
