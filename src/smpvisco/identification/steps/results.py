"""The identification steps' typed results: ingest -> shift -> spectrum -> card -> DMA sweep.

Each step is a function of typed inputs and config sections (:mod:`.ingest`, :mod:`.shift`,
:mod:`.spectrum`, :mod:`.card`, :mod:`.sweep`) that returns a frozen result of
:mod:`.results` with ``write(paths)`` and ``read(paths)`` (a classmethod); ``paths`` is the
rule's ``output`` (or ``input``) object, or any mapping from the rule's output names to
files. The workflow's scripts are ``read -> step -> write``; :func:`smpvisco.identification.
chain.identify` (the bootstrap, the coverage study, library users) composes the same
functions without files, so a replicate is identified exactly as the data are.

One module per step, and the package's ``__init__`` is empty: a rule's code digest
(:func:`smpvisco.core.provenance.code_digest`) follows the imports of its script, so the
card step does not rerun when a reader changes, nor the ingest step when a shift law does.

The card (:class:`~smpvisco.identification.prony.PronySeries`) carries its reference
temperature and shift function, and ``shift_fit.json`` carries ``T_ref``: only the
shift step takes ``T_ref`` from the ``mastercurve`` config section.

``paths`` of ``write``/``read`` is found by :func:`output_file`.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from smpvisco.core.io import atomic_write_csv, atomic_write_json
from smpvisco.identification import spectrum as sp
from smpvisco.identification.shift.function import ShiftFunction

# master_curve_frequency.csv of a time-domain input: no rows, these columns
EMPTY_FREQUENCY_COLUMNS = ["segment", "temperature_C", "log10_omega_reduced"]


def output_file(paths, name: str):
    """The file of output ``name``: ``paths[name]`` for a mapping, else ``paths.name``."""
    return paths[name] if isinstance(paths, Mapping) else getattr(paths, name)


def read_json(path) -> dict:
    with open(path) as handle:
        return json.load(handle)


@dataclass(frozen=True, eq=False)
class Ingested:
    """The ingested data (``segments.csv``), the ingest report and its metrics."""

    frame: pd.DataFrame
    report: dict
    metrics: dict

    def write(self, paths) -> None:
        atomic_write_csv(output_file(paths, "segments"), self.frame)
        atomic_write_json(output_file(paths, "report"), self.report)
        atomic_write_json(output_file(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> Ingested:
        return cls(
            pd.read_csv(output_file(paths, "segments")),
            read_json(output_file(paths, "report")),
            read_json(output_file(paths, "metrics")),
        )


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
        atomic_write_csv(output_file(paths, "shift_factors"), self.factors)
        atomic_write_json(output_file(paths, "shift_fit"), self.shift_fit)
        atomic_write_csv(output_file(paths, "master_curve"), self.master_curve)
        frequency = self.master_frequency
        if frequency is None:
            frequency = pd.DataFrame(columns=EMPTY_FREQUENCY_COLUMNS)
        atomic_write_csv(output_file(paths, "master_frequency"), frequency)
        atomic_write_json(output_file(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> ShiftedData:
        """The files ``write`` wrote; an empty master_curve_frequency.csv reads as None and
        a missing ``metrics`` path as no metrics (the card step does not read them)."""
        frequency = pd.read_csv(output_file(paths, "master_frequency"))
        try:
            metrics = read_json(output_file(paths, "metrics"))
        except (AttributeError, KeyError):
            metrics = {}
        return cls(
            pd.read_csv(output_file(paths, "shift_factors")),
            pd.read_csv(output_file(paths, "master_curve")),
            frequency if len(frequency) else None,
            read_json(output_file(paths, "shift_fit")),
            metrics,
        )


@dataclass(frozen=True, eq=False)
class SpectrumResult:
    """The log-log polynomial of the master curve and, when computed, both spectra
    (``table``: the rows of spectrum.csv) with the step's metrics."""

    poly: sp.LogPolynomial
    table: pd.DataFrame | None = None
    metrics: dict = field(default_factory=dict)

    def write(self, paths) -> None:
        atomic_write_csv(output_file(paths, "spectrum"), self.table)
        atomic_write_json(output_file(paths, "fit"), self.poly.to_dict())
        atomic_write_json(output_file(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> SpectrumResult:
        return cls(
            read_polynomial(output_file(paths, "fit")),
            pd.read_csv(output_file(paths, "spectrum")),
            read_json(output_file(paths, "metrics")),
        )


def read_polynomial(path) -> sp.LogPolynomial:
    """The polynomial of ``log_polynomial.json`` (what the card step needs of the spectrum
    step's files)."""
    return sp.LogPolynomial.from_dict(read_json(path), str(path))


@dataclass(frozen=True, eq=False)
class SweepResult:
    """E', E'', tan d against temperature at one frequency (eq. 11) and the transition."""

    frame: pd.DataFrame
    metrics: dict

    def write(self, paths) -> None:
        atomic_write_csv(output_file(paths, "sweep"), self.frame)
        atomic_write_json(output_file(paths, "metrics"), self.metrics)

    @classmethod
    def read(cls, paths) -> SweepResult:
        return cls(
            pd.read_csv(output_file(paths, "sweep")), read_json(output_file(paths, "metrics"))
        )
