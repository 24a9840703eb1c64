"""The identification steps: ingest -> shift -> spectrum -> card -> DMA sweep.

Each step is a function of typed inputs and config sections that returns a frozen result
with ``write(paths)`` and ``read(paths)`` (a classmethod); ``paths`` is the rule's
``output`` (or ``input``) object, or any mapping from the rule's output names to files.
The workflow's scripts are ``read -> step -> write``; :func:`smpvisco.identification.chain.
identify` (the bootstrap, the coverage study, library users) composes the same functions
without files, so a replicate is identified exactly as the data are.

The card (:class:`~smpvisco.identification.prony.PronySeries`) carries its reference
temperature and shift function, and ``shift_fit.json`` carries ``T_ref``: only the
shift step takes ``T_ref`` from the ``mastercurve`` config section.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.identification import dma
from smpvisco.identification import spectrum as sp
from smpvisco.identification.by_format import ingest_by_format, shift_by_format
from smpvisco.identification.card_choice import CardChoice, card_from_config
from smpvisco.identification.dataset import load_dataset
from smpvisco.identification.frequency_card import frequency_card
from smpvisco.identification.prony import PronySeries
from smpvisco.identification.prony_fit import least_squares_from_config
from smpvisco.identification.shift.function import ShiftFunction
from smpvisco.identification.staircase import equilibrium_modulus, prony_from_config

TIME_DOMAIN_FORMATS = ("segments", "long")
# master_curve_frequency.csv of a time-domain input: no rows, these columns
EMPTY_FREQUENCY_COLUMNS = ["segment", "temperature_C", "log10_omega_reduced"]


def _path(paths, name: str):
    """The file of output ``name``: ``paths[name]`` for a mapping, else ``paths.name``."""
    return paths[name] if isinstance(paths, Mapping) else getattr(paths, name)


def _read_json(path) -> dict:
    with open(path) as handle:
        return json.load(handle)


@dataclass(frozen=True, eq=False)
class Ingested:
    """The ingested data (``segments.csv``), the ingest report and its metrics."""

    frame: pd.DataFrame
    report: dict
    metrics: dict

    def write(self, paths) -> None:
        atomic_write_csv(_path(paths, "segments"), self.frame)
        atomic_write_json(_path(paths, "report"), self.report)
        atomic_write_json(_path(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> Ingested:
        return cls(
            pd.read_csv(_path(paths, "segments")),
            _read_json(_path(paths, "report")),
            _read_json(_path(paths, "metrics")),
        )


def ingest(files, dataset: dict, ingest_options: dict) -> Ingested:
    """Read the raw files of ``dataset.format``: segments and long tables by
    :func:`~smpvisco.identification.dataset.load_dataset` (trimmed, resampled; ``files``
    may also be one folder, read by ``ingest.pattern``), a master curve or frequency
    sweeps by :func:`~smpvisco.identification.by_format.ingest_by_format`.
    """
    one = isinstance(files, str | Path)
    if dataset["format"] not in TIME_DOMAIN_FORMATS:
        files = [files] if one else list(files)
        frame, report = ingest_by_format(files, dataset, ingest_options)
        return Ingested(frame, report, {k: v for k, v in report.items() if k != "files"})
    files = files if one else list(files)
    frame, report = load_dataset(files, dataset["format"], {**dataset, **ingest_options})
    metrics = {
        "n_segments": int(frame["segment"].nunique()),
        "n_points": int(len(frame)),
        "temperature_min_C": float(frame["temperature_C"].min()),
        "temperature_max_C": float(frame["temperature_C"].max()),
        "modulus_min_MPa": float(frame["modulus_MPa"].min()),
        "modulus_max_MPa": float(frame["modulus_MPa"].max()),
    }
    return Ingested(frame, report, metrics)


@dataclass(frozen=True, eq=False)
class ShiftedData:
    """What the shifting step gives for every input format (``shift_mastercurve``'s files).

    ``factors``: segment, temperature_C, log10_aT, log10_aT_std; ``master_curve``:
    log10_t_reduced, log10_E at T_ref; ``master_frequency``: the shifted E', E'' of a
    frequency input (None for time-domain inputs); ``shift_fit``: the shift_fit.json dict
    (with ``T_ref``); ``metrics``: the step's metrics.json.
    """

    factors: pd.DataFrame
    master_curve: pd.DataFrame
    master_frequency: pd.DataFrame | None
    shift_fit: dict
    metrics: dict = field(default_factory=dict)

    @property
    def shift_function(self) -> ShiftFunction:
        return ShiftFunction.from_dict(self.shift_fit[self.shift_fit["selected"]])

    @property
    def T_ref(self) -> float:
        return float(self.shift_fit["T_ref"])

    @property
    def master_arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """``(log10_t_reduced, log10_E)`` of the master curve."""
        return (
            self.master_curve["log10_t_reduced"].to_numpy(),
            self.master_curve["log10_E"].to_numpy(),
        )

    def write(self, paths) -> None:
        atomic_write_csv(_path(paths, "shift_factors"), self.factors)
        atomic_write_json(_path(paths, "shift_fit"), self.shift_fit)
        atomic_write_csv(_path(paths, "master_curve"), self.master_curve)
        frequency = self.master_frequency
        if frequency is None:
            frequency = pd.DataFrame(columns=EMPTY_FREQUENCY_COLUMNS)
        atomic_write_csv(_path(paths, "master_frequency"), frequency)
        atomic_write_json(_path(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> ShiftedData:
        """The files ``write`` wrote; an empty master_curve_frequency.csv reads as None and
        a missing ``metrics`` path as no metrics (the card step does not read them)."""
        frequency = pd.read_csv(_path(paths, "master_frequency"))
        try:
            metrics = _read_json(_path(paths, "metrics"))
        except (AttributeError, KeyError):
            metrics = {}
        return cls(
            pd.read_csv(_path(paths, "shift_factors")),
            pd.read_csv(_path(paths, "master_curve")),
            frequency if len(frequency) else None,
            _read_json(_path(paths, "shift_fit")),
            metrics,
        )


def shift(
    frame: pd.DataFrame,
    dataset_format: str,
    mastercurve: dict,
    *,
    shift_factors=None,
    source: str = "segments",
) -> ShiftedData:
    """The shifting step of ``dataset_format``
    (:func:`~smpvisco.identification.by_format.shift_by_format`).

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


@dataclass(frozen=True, eq=False)
class SpectrumResult:
    """The log-log polynomial of the master curve and, when computed, both spectra
    (``table``: the rows of spectrum.csv) with the step's metrics."""

    poly: sp.LogPolynomial
    table: pd.DataFrame | None = None
    metrics: dict = field(default_factory=dict)

    def write(self, paths) -> None:
        atomic_write_csv(_path(paths, "spectrum"), self.table)
        atomic_write_json(_path(paths, "fit"), self.poly.to_dict())
        atomic_write_json(_path(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> SpectrumResult:
        return cls(
            read_polynomial(_path(paths, "fit")),
            pd.read_csv(_path(paths, "spectrum")),
            _read_json(_path(paths, "metrics")),
        )


def read_polynomial(path) -> sp.LogPolynomial:
    """The polynomial of ``log_polynomial.json`` (what the card step needs of the spectrum
    step's files)."""
    return sp.LogPolynomial.from_dict(_read_json(path), str(path))


def spectrum(
    master_curve: pd.DataFrame,
    section: dict,
    E_eq_rule: str | None = None,
    *,
    spectra: bool = True,
    source: str = "master curve",
) -> SpectrumResult:
    """The log-log polynomial (``spectrum.polynomial_order``) of the master curve
    (``log10_t_reduced, log10_E``: ``ShiftedData.master_curve``); with
    ``spectra`` also h/H by eqs. 5-6 and by NNLS and their comparison (``E_eq_rule``:
    ``prony.E_eq_rule``). The card needs only the polynomial, so :func:`chain.identify
    <smpvisco.identification.chain.identify>` passes ``spectra=False``."""
    log10_t = master_curve["log10_t_reduced"].to_numpy()
    log10_E = master_curve["log10_E"].to_numpy()
    poly = sp.fit_log_polynomial(log10_t, log10_E, section["polynomial_order"], source=source)
    if not spectra:
        return SpectrumResult(poly)
    E_eq = equilibrium_modulus(E_eq_rule, log10_E, poly)
    ss = sp.schwarzl_staverman_spectrum(
        poly, E_eq, section["grid_points_per_decade"], section["ss_method"]
    )
    nnls, choice = sp.nnls_spectrum(
        log10_t,
        log10_E,
        E_eq,
        points_per_decade=section["nnls_points_per_decade"],
        rule=section["nnls_rule"],
    )
    comparison = sp.compare_routes(ss, nnls, log10_t, log10_E)
    table = pd.concat(
        [ss.to_frame().assign(route=ss.method), nnls.to_frame().assign(route=nnls.method)]
    )
    metrics = {
        "polynomial_order": poly.order,
        "polynomial_rms_log10E": poly.rms_residual,
        "E_eq": E_eq,
        "negative_h": ss.negative.to_dict(),
        "nnls_lambda": choice.lam,
        "nnls_rule": choice.rule,
        "routes": comparison,
    }
    return SpectrumResult(poly, table, metrics)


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


@dataclass(frozen=True, eq=False)
class SweepResult:
    """E', E'', tan d against temperature at one frequency (eq. 11) and the transition."""

    frame: pd.DataFrame
    metrics: dict

    def write(self, paths) -> None:
        atomic_write_csv(_path(paths, "sweep"), self.frame)
        atomic_write_json(_path(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> SweepResult:
        return cls(pd.read_csv(_path(paths, "sweep")), _read_json(_path(paths, "metrics")))


def sweep(series: PronySeries, temperatures, section: dict, measured=None) -> SweepResult:
    """The DMA temperature sweep of the card (``dma`` section), discrete and cell-averaged,
    over ``dma.T_min..T_max`` or the span of ``temperatures`` (the shift factors'); with a
    ``measured`` sweep (DataFrame) its comparison."""
    T_min, T_max = dma.temperature_range(section, temperatures)
    grid = (section["frequency_hz"], T_min, T_max, section["dT"])
    discrete = dma.sweep(series, *grid)
    smoothed = dma.sweep(series, *grid, cell_average=True)
    frame = discrete.join(smoothed.drop(columns="temperature_C").add_suffix("_cell_averaged"))
    chosen = smoothed if section["cell_average"] else discrete
    options = {
        "fraction": section["transition_fraction"],
        "min_prominence": section["min_prominence"],
    }
    metrics = {
        "T_min": T_min,
        "T_max": T_max,
        "transition": dma.transition_metrics(chosen, **options),
        "transition_discrete": dma.transition_metrics(discrete, **options),
    }
    if measured is not None:
        metrics["versus_measured"] = dma.compare_to_measured(chosen, measured)
        metrics["versus_measured_discrete"] = dma.compare_to_measured(discrete, measured)
        for key in ("versus_measured", "versus_measured_discrete"):
            m = metrics[key]
            m["tan_delta_peak_difference_C"] = (
                m["predicted_tan_delta_peak_C"] - m["measured_tan_delta_peak_C"]
            )
    return SweepResult(frame, metrics)
