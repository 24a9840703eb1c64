"""The card step: the material card of the configured route (staircase or least squares)."""

from __future__ import annotations

from types import SimpleNamespace

from smpvisco.identification import spectrum as sp
from smpvisco.identification.card_choice import CardChoice, card_from_config
from smpvisco.identification.frequency_card import frequency_card
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.prony_fit import least_squares_from_config
from smpvisco.identification.staircase import prony_from_config
from smpvisco.identification.steps.results import ShiftedData


def least_squares_route(config: dict) -> bool:
    """True when the configured card is the least-squares one (``prony_least_squares.card``)."""
    return bool((config.get("prony_least_squares") or {}).get("card", False))


def card(
    shifted: ShiftedData,
    poly: sp.LogPolynomial,
    config: dict,
    *,
    compare: bool = True,
    source: str = "master curve",
) -> CardChoice:
    """The card of the configured route (``prony_least_squares.card``) on the shifted data.

    With ``compare`` (``discretise_prony``) both routes run and the metrics and RMS(N)
    compare them (:func:`~smpvisco.identification.card_choice.card_from_config`); without
    (the bootstrap) only the card's route runs, by the same functions with the same
    sections, so the card is the same: the staircase (eqs. 7-9) of ``prony`` and
    ``spectrum``, or the least-squares fit (jointly to E' and E'' for frequency inputs).
    The metrics then hold only ``route`` and ``n_terms_grid`` (the N of the tau grid).

    Parameters
    ----------
    shifted : ShiftedData
        The shift step's result (master curve, selected shift function, T_ref).
    poly : LogPolynomial
        The spectrum step's polynomial.
    config : dict
        Sections ``prony``, ``spectrum``, ``prony_least_squares``.
    """
    log10_t, log10_E = shifted.master_arrays
    if compare:
        return card_from_config(
            log10_t,
            log10_E,
            shifted.shift_function,
            shifted.T_ref,
            config=config,
            poly=poly,
            master_frequency=shifted.master_frequency,
            source=source,
        )
    if least_squares_route(config):
        series, n_grid = least_squares_card_of_route(
            (log10_t, log10_E),
            shifted.shift_function,
            config,
            T_ref=shifted.T_ref,
            poly=poly,
            master_frequency=shifted.master_frequency,
            source=source,
        )
        return CardChoice(series, {"route": "least_squares", "n_terms_grid": n_grid}, None, ())
    fit = prony_from_config(
        log10_t,
        log10_E,
        shifted.shift_function,
        shifted.T_ref,
        config["prony"],
        config["spectrum"],
        poly=poly,
        source=source,
    )
    metrics = {"route": "staircase", "n_terms_grid": int(fit.n_terms_requested)}
    return CardChoice(fit.series, metrics, None, tuple(fit.negative_moduli))


def least_squares_card_of_route(
    master, shift, config: dict, *, T_ref=None, poly=None, master_frequency=None, n_terms=None,
    source,
) -> tuple[PronySeries, int]:  # fmt: skip
    """The least-squares card ``discretise_prony`` writes when ``prony_least_squares.card``.

    The fit to E(t) (``prony_fit.least_squares_from_config``); for frequency inputs (a
    non-empty ``master_frequency``) replaced by the joint fit to E' and E''
    (``frequency_card.frequency_card``), as ``card_choice.card_from_config`` does.

    Parameters
    ----------
    master : (array_like, array_like)
        The time-domain master curve ``(log10_t_reduced, log10_E)``.
    shift : ShiftFunction
        The selected shift function.
    config : dict
        Sections ``prony``, ``prony_least_squares`` (and ``mastercurve`` when ``T_ref`` is
        not given).
    T_ref : float, optional
        The reference temperature (``shift_fit.json``'s); default ``mastercurve.T_ref``.
    poly : LogPolynomial, optional
        For the ``polynomial_at_tmax`` E_eq rule.
    master_frequency : DataFrame, optional
        Shifted E', E'' (``log10_omega_reduced, log10_storage, log10_loss``).
    n_terms : int, optional
        Replaces ``prony_least_squares.n_terms`` (the refined reference of
        ``smpvisco.analysis.uncertainty``).
    source : str
        Name of the input in error messages.

    Returns
    -------
    (PronySeries, int)
        The card and the N of its tau grid.
    """

    log10_t, log10_E = master
    section = dict(config["prony_least_squares"])
    if n_terms is not None:
        section["n_terms"] = int(n_terms)
    prony = config["prony"]
    if T_ref is None:
        T_ref = config["mastercurve"]["T_ref"]
    if master_frequency is None or not len(master_frequency):
        lsq = least_squares_from_config(
            log10_t, log10_E, shift, T_ref, section=section, prony=prony, source=source, poly=poly
        )
        return lsq.series, lsq.n_terms_grid
    # the joint fit takes only the shift, T_ref and Poisson's ratios from the time-domain
    # result card_from_config passes it: the time-domain fit (with its tau refinement, the
    # larger part of a replicate's cost) is not needed for them
    carrier = SimpleNamespace(
        series=SimpleNamespace(
            shift=shift,
            T_ref=float(T_ref),
            nu_r=float(prony["nu_rubbery"]),
            nu_g=float(prony["nu_glassy"]),
        )
    )
    joint = frequency_card(
        carrier,
        master_frequency,
        log10_t,
        section=section,
        margin_decades=float(prony.get("margin_decades", 0.0)),
    )
    return joint.series, int(joint.n_terms)
