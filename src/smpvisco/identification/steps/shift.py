"""The shifting step: shift factors, the shift laws and the master curve at T_ref."""

from __future__ import annotations

import pandas as pd

from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.identification.shift.law_crossval import add_model_form
from smpvisco.identification.steps.results import ShiftedData


def shift(
    frame: pd.DataFrame,
    dataset_format: str,
    mastercurve: dict,
    *,
    shift_factors=None,
    source: str = "segments",
    model_form: bool = True,
) -> ShiftedData:
    """The shifting step of ``dataset_format``
    (:func:`~smpvisco.identification.shift.by_format.shift_by_format`).

    Parameters
    ----------
    frame : DataFrame
        The ingested data (``Ingested.frame``).
    dataset_format : str
        ``segments`` | ``long`` | ``frequency`` | ``master_curve``.
    mastercurve : dict
        The ``mastercurve`` config section (with ``T_ref``).
    shift_factors : str, Path or DataFrame, optional
        ``master_curve`` only: the given shift factors.
    source : str
        Name of the input in error messages.
    model_form : bool
        Add the shift law's model-form record (``shift_fit["model_form"]``: leave-one-
        isotherm-out errors of each law, the spread between laws, the chain's misfit factor;
        :func:`~smpvisco.identification.shift.law_crossval.add_model_form`) and its metrics.
        Every banded identification needs it; a bootstrap replicate, whose bands come from
        the spread over replicates, does not.
    """
    out = shift_by_format(
        frame, dataset_format, mastercurve, shift_factors=shift_factors, source=source
    )
    if model_form:
        add_model_form(
            out["shift_fit"],
            out["metrics"],
            out["factors"],
            mastercurve,
            covariance=out.get("factor_covariance"),
        )
    return ShiftedData(
        out["factors"], out["master_curve"], out["master_frequency"], out["shift_fit"],
        out["metrics"],
    )  # fmt: skip
