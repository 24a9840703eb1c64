"""Every card of one run at once: the paths a workflow rule names, one writer call.

The cards (one module per target code: :mod:`.abaqus`, :mod:`.ansys`, :mod:`.lsdyna`,
:mod:`.plain`) carry the shift law; :mod:`.context` holds what every card says about its run
(data, card route, law) and how a law is classified. Each exporter uses the law's closed
form where the target code has it (WLF, Arrhenius), else a generated user subroutine
(:mod:`.fortran`) or a cubic-Hermite table of log10 a(T) (:mod:`.table`), which serves any
law object with a ``log10a(T)`` method.
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json, atomic_write_text
from smpvisco.identification.card_exports.abaqus import abaqus_card, abaqus_utrs
from smpvisco.identification.card_exports.ansys import ansys_card
from smpvisco.identification.card_exports.context import ExportContext
from smpvisco.identification.card_exports.lsdyna import lsdyna_card
from smpvisco.identification.card_exports.plain import plain_card, shift_table_frame


def context_from_run(shift_factors_csv, shift_fit_json, *, dataset, card_route, paper):
    """The :class:`ExportContext` of a run: the data's temperature range from the shift
    factors table (column ``temperature_C``), the law's name from shift_fit.json."""
    T = pd.read_csv(shift_factors_csv)["temperature_C"].to_numpy(dtype=float)
    law_name = json.loads(Path(shift_fit_json).read_text())["selected"]
    return ExportContext(
        T_min=float(T.min()),
        T_max=float(T.max()),
        dataset=str(dataset),
        card_route=str(card_route),
        law_name=str(law_name),
        paper=bool(paper),
    )


def write_cards(series, context: ExportContext, paths) -> None:
    """Write the cards to ``paths`` (attributes ``abaqus``, ``abaqus_utrs``, ``ansys``,
    ``lsdyna``, ``card_json``, ``shift_table``)."""
    atomic_write_text(paths.abaqus, abaqus_card(series, context))
    atomic_write_text(paths.abaqus_utrs, abaqus_utrs(series, context))
    atomic_write_text(paths.ansys, ansys_card(series, context))
    atomic_write_text(paths.lsdyna, lsdyna_card(series, context))
    atomic_write_json(paths.card_json, plain_card(series, context))
    atomic_write_csv(paths.shift_table, shift_table_frame(series, context))
