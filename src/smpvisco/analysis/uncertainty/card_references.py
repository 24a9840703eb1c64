"""Reference cards: the cards a Prony card's deterministic errors are estimated against.

The card's errors are the same in every replicate, so no resampling sees them; each is
estimated against another card of the same master curve, the way a mesh error is estimated
against a refined mesh.

Notes
-----
Staircase card (eqs. 8-9):

* discretisation: the staircase on the regularised NNLS spectrum with
  ``refined_terms_factor`` times the terms (:func:`refined_card`); with about one term per
  decade E(t) of the staircase ripples about the master curve.
* model form: the least-squares card of the same master curve (:func:`least_squares_card`),
  which fits E(t) itself instead of integrating a spectrum; the staircase route (a
  spectrum, then eq. 9's moduli from H at each tau_i) misplaces the long-time relaxation
  that sets recovery from high programming temperatures.

Least-squares card (``prony_least_squares.card: true``):

* discretisation: the least-squares card of the same route (E(t), or E' and E'' jointly for
  frequency inputs) on a tau grid of ``refined_terms_factor`` times the card's N, tau not
  refined. On the same data a finer grid fits at least as well, so |card - refined| is the
  part of the card's curve that comes from having N terms.
* model form: none. The least-squares card already fits the quantity the bands are drawn
  for; |LS card - staircase| would be the staircase's error, not this card's, and no other
  independent route exists. The bands' metadata (``references``) say so.

Measured sizes of these errors are in docs/uncertainty.md.
"""

from __future__ import annotations

import json
from dataclasses import dataclass

import pandas as pd

from smpvisco.analysis.uncertainty.replicate_predictions import PredictionGrid
from smpvisco.analysis.uncertainty.total_bands import card_errors
from smpvisco.identification.chain import (
    least_squares_card_of_route,
    least_squares_route,
)
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.prony_fit import least_squares_from_config
from smpvisco.identification.staircase import prony_from_config, read_identification


def refined_card(log10_t, log10_E, shift, poly, config: dict, factor: int):
    """The staircase on the NNLS spectrum with ``factor`` times the configured terms.

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve (reduced time at T_ref, modulus in MPa).
    shift : ShiftFunction
        The selected shift function.
    poly : LogPolynomial
        The log-log polynomial of the master curve.
    config : dict
        The workflow config (``mastercurve``, ``spectrum``, ``prony``).
    factor : int
        Terms of the refined card per term of the configured one.

    Returns
    -------
    PronySeries
    """
    prony = {
        **config["prony"],
        "spectrum_route": "nnls",
        "n_terms": int(factor) * int(config["prony"]["n_terms"]),
    }
    fit = prony_from_config(
        log10_t,
        log10_E,
        shift,
        config["mastercurve"]["T_ref"],
        prony,
        config["spectrum"],
        poly=poly,
        source="refined card",
    )
    return fit.series


def least_squares_card(log10_t, log10_E, shift, poly, config: dict):
    """The card of the least-squares route on the same master curve (model-form error).

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve (reduced time at T_ref, modulus in MPa).
    shift : ShiftFunction
        The selected shift function.
    poly : LogPolynomial
        The log-log polynomial of the master curve (for the E_eq rule).
    config : dict
        The workflow config (``mastercurve``, ``prony``, ``prony_least_squares``).

    Returns
    -------
    PronySeries
    """
    fit = least_squares_from_config(
        log10_t,
        log10_E,
        shift,
        config["mastercurve"]["T_ref"],
        section=config["prony_least_squares"],
        prony=config["prony"],
        poly=poly,
        source="least-squares card",
    )
    return fit.series


@dataclass(frozen=True, eq=False)
class ReferenceCards:
    """The cards the deterministic errors of a card are estimated against (module
    docstring): ``refined`` (discretisation) and ``model_form`` (None: no independent
    reference for the card's route), and what each is."""

    refined: PronySeries
    model_form: PronySeries | None
    notes: dict

    def errors(self, card, grid: PredictionGrid) -> dict:
        """:func:`card_errors` of ``card`` against these references."""
        return card_errors(card, refined=self.refined, least_squares=self.model_form, grid=grid)

    def as_dicts(self) -> dict:
        """The cards as ``PronySeries.to_dict`` dicts, keyed as the strip bands take them
        (``smpvisco.analysis.uncertainty.strip_bands.with_total_strip_bands``): ``refined`` (the
        discretisation reference) and ``least_squares`` (the model-form reference; None
        where the route has none)."""
        model_form = None if self.model_form is None else self.model_form.to_dict()
        return {"refined": self.refined.to_dict(), "least_squares": model_form}


def reference_cards(master, config: dict, factor: int, **route) -> ReferenceCards:
    """The reference cards of the configured route.

    Staircase card: the NNLS staircase with ``factor`` times the terms
    (:func:`refined_card`) and the least-squares card (:func:`least_squares_card`; for
    frequency inputs the joint fit to E' and E'', the card ``prony_least_squares.card``
    would give). Least-squares card: the least-squares card of the same route on a grid
    of ``factor`` times its N (``n_terms_grid``), tau not refined; no model-form
    reference (module docstring).

    Parameters
    ----------
    master : tuple
        ``(log10_t, log10_E, shift, poly)`` of the data (``prony.read_identification``).
    config : dict
        Sections ``mastercurve``, ``spectrum``, ``prony``, ``prony_least_squares``.
    factor : int
        ``uncertainty.refined_terms_factor``.
    **route
        ``least_squares`` (bool: the card's route), ``n_terms_grid`` (int: N of the
        least-squares card's grid), ``master_frequency`` (DataFrame or None: shifted E',
        E'' of a frequency input).

    Returns
    -------
    ReferenceCards
    """
    log10_t, log10_E, shift, poly = master
    frequency = route.get("master_frequency")
    frequency = frequency if frequency is not None and len(frequency) else None
    if not route.get("least_squares"):
        refined = refined_card(*master, config, factor)
        if frequency is None:
            other = least_squares_card(*master, config)
        else:
            other, _ = least_squares_card_of_route(
                (log10_t, log10_E),
                shift,
                config,
                poly=poly,
                master_frequency=frequency,
                source="least-squares card",
            )
        return ReferenceCards(refined, other, {})
    n_terms = int(factor) * int(route["n_terms_grid"])
    fine = {
        **config,
        "prony_least_squares": {**config["prony_least_squares"], "refine_tau": False},
    }
    refined, _ = least_squares_card_of_route(
        (log10_t, log10_E),
        shift,
        fine,
        poly=poly,
        master_frequency=frequency,
        n_terms=n_terms,
        source="refined least-squares card",
    )
    notes = {
        "card_route": "least_squares",
        "discretisation_reference": f"least-squares card on {n_terms} grid terms "
        f"({factor} x {route['n_terms_grid']}), tau not refined",
        "model_form_reference": "none: no independent route fits the data better than "
        "the least-squares card (the staircase fits them worse); the total band carries "
        "the discretisation error only",
    }
    return ReferenceCards(refined, None, notes)


def reference_cards_of_run(files, config: dict, factor: int) -> ReferenceCards:
    """:func:`reference_cards` of the workflow's card, from the run's artifacts: the one
    place the uncertainty steps (strip bands, temperature-memory map, membrane bands) get
    their references from, so that every route gets its own.

    Parameters
    ----------
    files : mapping
        Paths ``master_curve``, ``shift_fit``, ``fit`` (``results/mastercurve``,
        ``results/spectrum``), ``prony_metrics`` (``results/prony/metrics.json``: the N of
        the card's grid) and ``master_frequency`` (shifted E', E''; header only for
        time-domain inputs).
    config : dict
        Sections ``mastercurve``, ``spectrum``, ``prony``, ``prony_least_squares``.
    factor : int
        ``uncertainty.refined_terms_factor``.

    Returns
    -------
    ReferenceCards
    """
    master = read_identification(files["master_curve"], files["shift_fit"], files["fit"])
    with open(files["prony_metrics"]) as handle:
        n_terms_grid = json.load(handle)["n_terms_requested"]
    return reference_cards(
        master,
        config,
        factor,
        least_squares=least_squares_route(config),
        n_terms_grid=n_terms_grid,
        master_frequency=pd.read_csv(files["master_frequency"]),
    )
