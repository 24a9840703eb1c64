"""The shifting step: shift factors, the shift laws and the master curve at T_ref."""

from __future__ import annotations

import pandas as pd

from smpvisco.identification.shift.by_format import shift_by_format
from smpvisco.identification.shift.law_crossval import add_model_form
from smpvisco.identification.shift.two_process import two_process_record
from smpvisco.identification.steps.results import ShiftedData

# the formats whose master curve is made of relaxation segments at their own temperatures
SEGMENT_FORMATS = ("segments", "long")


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
        Relaxation segments also get the two-process record (``shift_fit["two_process"]``:
        one master curve against two processes with shift laws of their own,
        :func:`~smpvisco.identification.shift.two_process.two_process_record`). Every
        banded identification needs them; a bootstrap replicate, whose bands come from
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
        if dataset_format in SEGMENT_FORMATS:
            _add_two_process(out)
    return ShiftedData(
        out["factors"], out["master_curve"], out["master_frequency"], out["shift_fit"],
        out["metrics"],
    )  # fmt: skip


def _add_two_process(out: dict) -> None:
    record = two_process_record(out["master_curve"], out["factors"], out["shift_fit"])
    if record is None:
        return
    out["shift_fit"]["two_process"] = record
    out["metrics"]["two_process_delta_aicc"] = record["delta_aicc"]
    out["metrics"]["two_process_weight"] = record["weight_two"]
