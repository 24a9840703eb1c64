"""The identification chain in memory: ingested data -> shift -> spectrum -> material card.

The workflow runs these steps as separate rules with an artifact after each
(``shift_mastercurve``, ``compute_spectrum``, ``discretise_prony``); the bootstrap
replicates (``smpvisco.analysis.uncertainty``) and library users need the same chain
without files. Both call the same package functions with the same config sections, so a
replicate is identified exactly as the data are:

* shifting by the dataset's format (:func:`smpvisco.identification.by_format.
  shift_by_format`: segments and long tables by ``shift.time_domain.shift_segments``,
  frequency sweeps jointly on E' and E'' and carried to the time domain, a given master
  curve not at all);
* the log-log polynomial of the master curve (``compute_spectrum``);
* the card of the configured route (``prony_least_squares.card``), as
  :func:`smpvisco.identification.card_choice.card_from_config` chooses it: the staircase
  (eqs. 8-9) on the configured spectrum, or the least-squares fit to E(t), for frequency
  inputs to E' and E'' jointly. The RMS(N) comparison that ``discretise_prony`` also
  writes does not change the card and is not computed here.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import SimpleNamespace

import numpy as np
import pandas as pd

from smpvisco.identification import spectrum as sp
from smpvisco.identification.by_format import shift_by_format
from smpvisco.identification.frequency_card import frequency_card
from smpvisco.identification.prony import PronyFit, PronySeries, prony_from_config
from smpvisco.identification.prony_fit import least_squares_from_config
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.shift.time_domain import shift_segments

TIME_DOMAIN_FORMATS = ("segments", "long")


@dataclass(frozen=True, eq=False)
class ShiftedData:
    """What the shifting step gives for any input format (``shift_mastercurve``'s files).

    ``factors``: segment, temperature_C, log10_aT, log10_aT_std; ``master_curve``:
    log10_t_reduced, log10_E at T_ref; ``master_frequency``: the shifted E', E'' of a
    frequency input (None for time-domain inputs); ``shift_fit``: the shift_fit.json dict.
    """

    factors: pd.DataFrame
    master_curve: pd.DataFrame
    master_frequency: pd.DataFrame | None
    shift_fit: dict

    @property
    def shift_function(self) -> ShiftFunction:
        return ShiftFunction.from_dict(self.shift_fit[self.shift_fit["selected"]])


@dataclass(frozen=True)
class Identification:
    """What one pass of the chain gives: the shift result, the polynomial and the card.

    ``shift`` is a ``shift.time_domain.ShiftResult`` for segments and long tables, else a
    :class:`ShiftedData`; both have ``factors``, ``master_curve`` and ``shift_function``.
    ``prony`` is the staircase fit when the card is the staircase (None for a
    least-squares card); ``route`` names the card's route and ``n_terms_grid`` the N of
    its tau grid before zero terms were dropped (least squares) or the N requested
    (staircase).
    """

    shift: object
    poly: sp.LogPolynomial
    prony: PronyFit | None
    card: PronySeries | None = None
    route: str = "staircase"
    n_terms_grid: int | None = None

    @property
    def series(self) -> PronySeries:
        return self.card if self.card is not None else self.prony.series

    @property
    def master_frequency(self) -> pd.DataFrame | None:
        return getattr(self.shift, "master_frequency", None)


def least_squares_route(config: dict) -> bool:
    """True when the configured card is the least-squares one (``prony_least_squares.card``)."""
    return bool((config.get("prony_least_squares") or {}).get("card", False))


def shift_data(frame, config: dict, *, dataset_format="segments", shift_factors=None, source):
    """The shifting step of ``dataset_format`` (``shift_mastercurve``).

    Parameters
    ----------
    frame : DataFrame
        The ingested data (``results/segments/segments.csv``).
    config : dict
        The workflow config (section ``mastercurve``).
    dataset_format : str
        ``segments`` | ``long`` | ``frequency`` | ``master_curve``.
    shift_factors : str, Path or DataFrame, optional
        ``master_curve`` only: the given shift factors (a file, or the frame
        :func:`smpvisco.identification.formats.shift_factors.read_shift_factors` reads from it).
    source : str
        Name of the input in error messages.

    Returns
    -------
    ShiftResult or ShiftedData
    """

    if dataset_format in TIME_DOMAIN_FORMATS:
        return shift_segments(frame, source=source, **config["mastercurve"])
    out = shift_by_format(
        frame, dataset_format, config["mastercurve"], shift_factors=shift_factors, source=source
    )
    return ShiftedData(
        out["factors"], out["master_curve"], out["master_frequency"], out["shift_fit"]
    )


def identify(
    segments: pd.DataFrame,
    config: dict,
    source: str = "segments",
    *,
    dataset_format: str = "segments",
    shift_factors=None,
) -> Identification:
    """Run shift, log-log polynomial and the configured card on ingested data.

    Parameters
    ----------
    segments : DataFrame
        The ingest step's table: ``segment, temperature_C, time_s, modulus_MPa`` (segments,
        long, a time-domain master curve) or ``omega_rad_s, storage_MPa, loss_MPa``
        (frequency sweeps, a frequency-domain master curve).
    config : dict
        The workflow config (sections ``mastercurve``, ``spectrum``, ``prony`` and, for the
        least-squares card, ``prony_least_squares``).
    source : str
        Name of the input in error messages.
    dataset_format : str
        ``dataset.format`` of the data.
    shift_factors : str, Path or DataFrame, optional
        ``master_curve`` only: the shift factors the curve was built with.

    Returns
    -------
    Identification
    """
    shift = shift_data(
        segments, config, dataset_format=dataset_format, shift_factors=shift_factors, source=source
    )
    master = shift.master_curve
    log10_t = master["log10_t_reduced"].to_numpy()
    log10_E = master["log10_E"].to_numpy()
    spectrum = config["spectrum"]
    poly = sp.fit_log_polynomial(log10_t, log10_E, spectrum["polynomial_order"], source=source)
    if least_squares_route(config):
        card, n_grid = least_squares_card_of_route(
            (log10_t, log10_E),
            shift.shift_function,
            config,
            poly=poly,
            master_frequency=getattr(shift, "master_frequency", None),
            source=source,
        )
        return Identification(
            shift=shift,
            poly=poly,
            prony=None,
            card=card,
            route="least_squares",
            n_terms_grid=n_grid,
        )
    fit = prony_from_config(
        log10_t,
        log10_E,
        shift.shift_function,
        config["mastercurve"]["T_ref"],
        config["prony"],
        spectrum,
        poly=poly,
        source=source,
    )
    return Identification(shift=shift, poly=poly, prony=fit, n_terms_grid=fit.n_terms_requested)


def least_squares_card_of_route(
    master, shift, config: dict, *, poly=None, master_frequency=None, n_terms=None, source
) -> tuple[PronySeries, int]:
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
        Sections ``mastercurve``, ``prony``, ``prony_least_squares``.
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
    card = frequency_card(
        carrier,
        master_frequency,
        log10_t,
        section=section,
        margin_decades=float(prony.get("margin_decades", 0.0)),
    )
    return card.series, int(card.n_terms)


def master_curve_arrays(result: Identification) -> tuple[np.ndarray, np.ndarray]:
    """``(log10_t_reduced, log10_E)`` of the shifted data."""
    master = result.shift.master_curve
    return master["log10_t_reduced"].to_numpy(), master["log10_E"].to_numpy()
