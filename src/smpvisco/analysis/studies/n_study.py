"""The N study: the identification repeated with N Prony terms, each card run through strip
protocols and compared with a reference run.

The staircase of eqs. 8-9 fixes the relaxation times once N is chosen, so the number of
terms is the one free discretisation parameter of the material card. For each N the card is
rebuilt from the same master curve, spectrum fit and shift function
(``prony_from_config`` with ``n_terms = N``), every case is run with the strip driver, and
the run is compared with the reference of its case: the virtual experiment when the
specimen has a truth, else the finest N of the study. ``n_study`` returns the table the
workflow writes as ``results/recovery/n_study.csv``;
``smpvisco.analysis.claims.recovery_claims.n_study_summary`` condenses it for the checks.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.analysis.claims.recovery import recovery_metrics
from smpvisco.analysis.claims.recovery_claims import run_comparison
from smpvisco.identification.prony import PronySeries, fit_error
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.staircase import PronyFit, prony_from_config
from smpvisco.mechanics.material import ViscoelasticMaterial
from smpvisco.mechanics.protocols import Protocol
from smpvisco.mechanics.uniaxial import StepControl, UniaxialResult, run_protocol


@dataclass(frozen=True)
class StaircaseInputs:
    """What the staircase of each N starts from: the master curve, its shift function and
    log-log fit (not the chain's whole result,
    ``smpvisco.identification.chain.Identification``).

    ``prony`` and ``spectrum`` are the config sections of the same names; ``n_terms`` in
    ``prony`` is overridden by the study.
    """

    log10_t: np.ndarray
    log10_E: np.ndarray
    shift: ShiftFunction
    poly: object  # smpvisco.identification.spectrum.LogPolynomial
    T_ref: float
    prony: dict
    spectrum: dict
    source: str = "master curve"


@dataclass(frozen=True)
class StudyRuns:
    """The strip cases of the study and how their runs are stepped and measured.

    ``metrics`` is the ``recovery.metrics`` config section (``unload_segment``, ``levels``,
    ``rate_smoothing_C``).
    """

    protocols: dict[str, Protocol]
    cases: list[str]
    control: StepControl
    metrics: dict


def card_with_n_terms(identification: StaircaseInputs, n_terms: int) -> PronyFit:
    """The material card of ``identification`` with ``n_terms`` Prony terms.

    Parameters
    ----------
    identification : StaircaseInputs
        Master curve, shift function, log-log fit and the prony/spectrum settings.
    n_terms : int
        Number of terms requested (negative staircase terms may merge, leaving fewer).

    Returns
    -------
    PronyFit
        The fit; ``.series`` is the card.
    """
    ident = identification
    return prony_from_config(
        ident.log10_t,
        ident.log10_E,
        ident.shift,
        ident.T_ref,
        {**ident.prony, "n_terms": int(n_terms)},
        ident.spectrum,
        poly=ident.poly,
        source=ident.source,
    )


def _metrics(frame: pd.DataFrame, settings: dict) -> dict:
    return recovery_metrics(
        frame,
        unload_segment=settings["unload_segment"],
        levels=settings["levels"],
        smoothing_C=settings["rate_smoothing_C"],
    )


def run_cases(card: PronySeries, runs: StudyRuns) -> dict[str, tuple[UniaxialResult, dict]]:
    """Every case of ``runs`` on one material card.

    Parameters
    ----------
    card : PronySeries
        A Prony material card (with its shift function).
    runs : StudyRuns
        Protocols, cases, step control and metric settings.

    Returns
    -------
    dict
        case -> (the strip result, its recovery metrics).
    """
    material = ViscoelasticMaterial.from_prony(card)
    shift = card.shift
    out = {}
    for case in runs.cases:
        result = run_protocol(material, shift, runs.protocols[case], runs.control)
        out[case] = (result, _metrics(result.frame, runs.metrics))
    return out


def _row(key: tuple, entry: tuple, reference: tuple, settings: dict) -> dict:
    (n, case), ((result, metrics), n_branches, error) = key, entry
    ref_frame, ref_metrics = reference
    row = {"n_terms_requested": int(n), "n_terms": n_branches, "case": case}
    row["prony_rms_log10E"] = error["rms_log10E"]
    row.update(
        run_comparison(
            result.frame,
            ref_frame,
            metrics,
            ref_metrics,
            settings["levels"],
            settings["unload_segment"],
        )
    )
    row.update({k: v for k, v in metrics.items() if k.startswith("T_recovery_")})
    row.update({"shape_fixity": metrics["shape_fixity"], "n_steps": result.n_steps})
    row["wall_time_s"] = result.wall_time_s
    return row


def n_study(
    identification: StaircaseInputs,
    runs: StudyRuns,
    n_terms,
    *,
    references: dict[str, pd.DataFrame] | None = None,
    reference_label: str = "reference",
    log=None,
) -> tuple[pd.DataFrame, str]:
    """The identification repeated for each N in ``n_terms``, each card run on every case.

    Parameters
    ----------
    identification : StaircaseInputs
        What every card is built from.
    runs : StudyRuns
        The strip cases and how they are run and measured.
    n_terms : iterable of int
        Numbers of Prony terms to study.
    references : dict, optional
        case -> history frame of the reference run (the virtual experiment). Without it the
        finest N of the study is the reference of every case.
    reference_label : str
        Name of the reference in the returned label when ``references`` is given.
    log : logging.Logger, optional
        Receives one line per run.

    Returns
    -------
    table : pandas.DataFrame
        One row per (N, case): terms requested and kept, the card's RMS misfit of the master
        curve, the gaps of :func:`smpvisco.analysis.claims.recovery_claims.run_comparison` against
        the reference, the recovery temperatures, shape fixity, steps and wall time.
    label : str
        What the runs were compared with.
    """
    n_values = sorted(int(n) for n in n_terms)
    done = {}
    for n in n_values:
        fit = card_with_n_terms(identification, n)
        error = fit_error(fit.series, identification.log10_t, identification.log10_E)
        n_branches = fit.series.tau.size
        for case, run in run_cases(fit.series, runs).items():
            done[n, case] = (run, n_branches, error)
            if log is not None:
                log.info(
                    "N = %d, %s: %d steps, %.2f s", n, case, run[0].n_steps, run[0].wall_time_s
                )
    if references:
        label = reference_label
        ref = {c: (references[c], _metrics(references[c], runs.metrics)) for c in runs.cases}
    else:
        label = f"finest N = {n_values[-1]} (no truth configured)"
        ref = {
            c: (done[n_values[-1], c][0][0].frame, done[n_values[-1], c][0][1]) for c in runs.cases
        }
    rows = [_row(key, entry, ref[key[1]], runs.metrics) for key, entry in done.items()]
    return pd.DataFrame(rows), label
