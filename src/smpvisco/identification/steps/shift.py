"""The shifting step: shift factors, the shift laws and the master curve at T_ref."""

from __future__ import annotations

import pandas as pd

from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.identification.steps.results import ShiftedData


def shift(
    frame: pd.DataFrame,
    dataset_format: str,
    mastercurve: dict,
    *,
    shift_factors=None,
    source: str = "segments",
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
    """
    out = shift_by_format(
        frame, dataset_format, mastercurve, shift_factors=shift_factors, source=source
    )
    return ShiftedData(
        out["factors"], out["master_curve"], out["master_frequency"], out["shift_fit"],
        out["metrics"],
    )  # fmt: skip
