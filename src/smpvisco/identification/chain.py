"""The identification chain in memory: ingested data -> shift -> spectrum -> material card.

The composition of the step functions of :mod:`smpvisco.identification.steps` that the
workflow's rules run one by one with an artifact after each (``shift_mastercurve``,
``compute_spectrum``, ``discretise_prony``); the bootstrap replicates
(``smpvisco.analysis.uncertainty``), the coverage study and library users get the same
chain without files, so a replicate is identified exactly as the data are:

* :func:`~smpvisco.identification.steps.shift.shift` by the dataset's format;
* :func:`~smpvisco.identification.steps.spectrum.spectrum`: the log-log polynomial of the master
  curve (the spectra the card does not need are not computed);
* :func:`~smpvisco.identification.steps.card.card` of the configured route
  (``prony_least_squares.card``) without the other route's comparison and RMS(N), which
  do not change the card.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.identification import spectrum as sp
from smpvisco.identification.card_choice import CardChoice
from smpvisco.identification.formats.domain import TIME_DOMAIN_FORMATS
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.steps.card import card as card_step
from smpvisco.identification.steps.card import least_squares_card_of_route, least_squares_route
from smpvisco.identification.steps.results import ShiftedData
from smpvisco.identification.steps.shift import shift as shift_step
from smpvisco.identification.steps.spectrum import spectrum as spectrum_step

__all__ = [
    "TIME_DOMAIN_FORMATS",
    "Identification",
    "ShiftedData",
    "identify",
    "least_squares_card_of_route",
    "least_squares_route",
    "master_curve_arrays",
    "shift_data",
]


@dataclass(frozen=True, eq=False)
class Identification:
    """What one pass of the chain gives: the shift result, the polynomial and the card.

    ``shift`` is the shift step's :class:`~smpvisco.identification.steps.results.ShiftedData`,
    ``poly`` the spectrum step's polynomial, ``choice`` the card step's result.
    """

    shift: ShiftedData
    poly: sp.LogPolynomial
    choice: CardChoice

    @property
    def series(self) -> PronySeries:
        return self.choice.series

    @property
    def route(self) -> str:
        return self.choice.metrics["route"]

    @property
    def n_terms_grid(self) -> int:
        """The N of the card's tau grid before zero terms were dropped (least squares) or
        the N requested (staircase)."""
        return int(self.choice.metrics["n_terms_grid"])

    @property
    def master_frequency(self) -> pd.DataFrame | None:
        return self.shift.master_frequency


def shift_data(
    frame, config: dict, *, dataset_format="segments", shift_factors=None, source, model_form=True
):
    """:func:`~smpvisco.identification.steps.shift.shift` with the workflow config
    (section ``mastercurve``)."""
    return shift_step(
        frame,
        dataset_format,
        config["mastercurve"],
        shift_factors=shift_factors,
        source=source,
        model_form=model_form,
    )


def identify(
    segments: pd.DataFrame,
    config: dict,
    source: str = "segments",
    *,
    dataset_format: str = "segments",
    shift_factors=None,
    model_form: bool = True,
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
    model_form : bool
        With the shift law's model-form record, as the workflow's shift step writes it
        (:func:`~smpvisco.identification.steps.shift.shift`); a bootstrap replicate skips it.

    Returns
    -------
    Identification
    """
    shifted = shift_data(
        segments,
        config,
        dataset_format=dataset_format,
        shift_factors=shift_factors,
        source=source,
        model_form=model_form,
    )
    poly = spectrum_step(
        shifted.master_curve, config["spectrum"], spectra=False, source=source
    ).poly
    choice = card_step(shifted, poly, config, compare=False, source=source)
    return Identification(shifted, poly, choice)


def master_curve_arrays(result: Identification) -> tuple[np.ndarray, np.ndarray]:
    """``(log10_t_reduced, log10_E)`` of the shifted data."""
    return result.shift.master_arrays
