"""What each replicate predicts, on a fixed grid: the quantities the bands are drawn for.

:class:`PredictionGrid` fixes where (reduced times of E(t), the DMA section's temperatures
and frequency); :func:`identification_predictions` reads the identified quantities
(log10 a(T), the master curve, the spectrum, the card) off one identification and
:func:`sweep_predictions` the card's DMA sweep and the scalars read off it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification import dma
from smpvisco.identification import spectrum as sp
from smpvisco.identification.chain import (
    Identification,
)
from smpvisco.identification.dma import temperature_range
from smpvisco.identification.prony import PronySeries

# scalars read off the predicted sweep -> their keys in dma.transition_metrics
SWEEP_SCALARS = {
    "tan_delta_peak_C": "tan_delta_peak_C",
    "transition_onset_C": "onset_C",
    "transition_end_C": "end_C",
}


def reduced_times(log10_t_span, points: int = 41) -> np.ndarray:
    """``points`` reduced times (log10 s at T_ref), uniform over the master-curve span."""
    return np.linspace(float(log10_t_span[0]), float(log10_t_span[1]), int(points))


@dataclass(frozen=True)
class PredictionGrid:
    """Where the predictions of each replicate are evaluated."""

    log10_t: np.ndarray  # reduced times (s) at T_ref for E(t)
    temperatures_C: np.ndarray  # for log10 a(T), E', tan d
    frequency_hz: float
    cell_average: bool

    @classmethod
    def from_config(cls, config: dict, log10_t_span, points: int = 41) -> PredictionGrid:
        """E(t) over the master-curve span; the DMA section's temperatures and frequency."""
        return cls.on_times(config, reduced_times(log10_t_span, points))

    @classmethod
    def on_times(cls, config: dict, log10_t, *, data_temperatures_C=None) -> PredictionGrid:
        """E(t) at the given reduced times; the DMA section's temperatures and frequency.

        A null ``dma.T_min`` / ``T_max`` takes the data's span (``data_temperatures_C``, the
        shift factors' temperatures), exactly as the sweep prediction of the card does.
        """
        d = config["dma"]
        temperatures = data_temperatures_C
        if temperatures is None:
            if d.get("T_min") is None or d.get("T_max") is None:
                raise ValueError("dma.T_min/T_max null: the data's temperatures are needed")
            temperatures = (d["T_min"], d["T_max"])
        T_min, T_max = temperature_range(d, temperatures)
        return cls(
            log10_t=np.asarray(log10_t, dtype=float),
            temperatures_C=dma.temperature_grid(T_min, T_max, d["dT"]),
            frequency_hz=float(d["frequency_hz"]),
            cell_average=bool(d["cell_average"]),
        )

    def to_dict(self) -> dict:
        return {
            "log10_t": self.log10_t.tolist(),
            "temperatures_C": self.temperatures_C.tolist(),
            "frequency_hz": self.frequency_hz,
            "cell_average": self.cell_average,
        }

    @classmethod
    def from_dict(cls, d: dict) -> PredictionGrid:
        return cls(
            log10_t=np.asarray(d["log10_t"], dtype=float),
            temperatures_C=np.asarray(d["temperatures_C"], dtype=float),
            frequency_hz=float(d["frequency_hz"]),
            cell_average=bool(d["cell_average"]),
        )


def identification_predictions(result: Identification, log10_t, *, spectrum=None) -> dict:
    """What one identification gives before any sweep: shift factors, E(t), the
    spectrum, the card.

    Parameters
    ----------
    result : Identification
    log10_t : array_like
        Reduced times (s) at T_ref for E(t); also the relaxation times of the spectrum.
    spectrum : dict, optional
        The ``spectrum`` section (``grid_points_per_decade``, ``ss_method``): with it, the
        Schwarzl-Staverman H(tau) of eq. 6 (with the card's E_eq) of the replicate's
        polynomial, at tau = 10**log10_t (``log10_H``, NaN beyond the master curve's
        span).

    Returns
    -------
    dict
        ``segment``, ``temperature_C``, ``log10_aT`` (per segment, in the shift table's
        order), ``log10_E`` on the times, ``log10_H`` (with ``spectrum``), the Prony card
        (``card``: ``PronySeries.to_dict``; and its ``tau``, ``E``) and the scalar moduli.
    """
    series = result.series
    factors = result.shift.factors
    t = 10.0 ** np.asarray(log10_t, dtype=float)
    extra = {}
    if spectrum is not None:
        continuous = sp.schwarzl_staverman_spectrum(
            result.poly, series.E_eq, spectrum["grid_points_per_decade"], spectrum["ss_method"]
        )
        H = sp.log10_cumulative_on(continuous, log10_t)
        # None, not NaN, where H is undetermined: the predictions are JSON
        extra["log10_H"] = [float(v) if np.isfinite(v) else None for v in H]
    return {
        **extra,
        "segment": factors["segment"].astype(str).tolist(),
        "temperature_C": factors["temperature_C"].tolist(),
        "log10_aT": factors["log10_aT"].tolist(),
        "log10_E": np.log10(series.relaxation_modulus(t)).tolist(),
        "card": series.to_dict(),
        "tau": list(map(float, series.tau)),
        "E": list(map(float, series.E)),
        "scalars": {
            "E_eq": float(series.E_eq),
            "G_eq": float(series.G_eq),
            "E_glassy": float(series.E_glassy),
            "kappa": float(series.kappa),
        },
    }


def sweep_predictions(card, grid: PredictionGrid) -> dict:
    """The temperature sweep of one card: log10 a(T), E', tan d and the transition.

    Separate from the identification so that a change of the ``dma`` section reruns only
    this step, not the replicates' identifications.

    Parameters
    ----------
    card : PronySeries or dict
        A card (``PronySeries.to_dict`` form accepted).
    grid : PredictionGrid

    Returns
    -------
    dict
        ``log10_aT_fit``, ``storage_MPa``, ``tan_delta`` on the grid temperatures and the
        scalars ``tan_delta_peak_C``, ``transition_onset_C``, ``transition_end_C``.
    """
    series = card if isinstance(card, PronySeries) else PronySeries.from_dict(card, "card")
    storage, _, tan = dma.dynamic_moduli(
        series, 2.0 * np.pi * grid.frequency_hz, grid.temperatures_C, grid.cell_average
    )
    sweep = pd.DataFrame({"temperature_C": grid.temperatures_C, "tan_delta": tan})
    try:
        transition = dma.transition_metrics(sweep)
    except InputError:  # too few temperatures for a peak: the scalars stay NaN
        transition = {}
    return {
        "log10_aT_fit": np.asarray(series.shift.log10a(grid.temperatures_C)).tolist(),
        "storage_MPa": np.asarray(storage).tolist(),
        "tan_delta": np.asarray(tan).tolist(),
        "scalars": {
            name: float(transition.get(key, float("nan"))) for name, key in SWEEP_SCALARS.items()
        },
    }


def with_sweep(prediction: dict, grid: PredictionGrid) -> dict:
    """``prediction`` (:func:`identification_predictions`) with its card's sweep added."""
    sweep = sweep_predictions(prediction["card"], grid)
    return {
        **prediction,
        **{k: v for k, v in sweep.items() if k != "scalars"},
        "scalars": {**prediction["scalars"], **sweep["scalars"]},
    }


def predictions(result: Identification, grid: PredictionGrid) -> dict:
    """Everything the bands are drawn for, from one identification: the identification's
    predictions on ``grid.log10_t`` and the card's sweep on the grid temperatures."""
    return with_sweep(identification_predictions(result, grid.log10_t), grid)
