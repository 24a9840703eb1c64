"""Predictions of the two models of a ``two_process`` record
(:mod:`smpvisco.identification.shift.two_process`): E(t) at T_ref and the sweep's E' and
tan d of the single-process and the two-process model, the two-process model's linearised
standard error (its ``sigma_models``), and where the data see what a prediction needs.

A record holds each model as its laws, the isotherms' residual shifts and the moduli on the
record's tau grid: the shift of a process at temperature T is its law plus the residual
shift interpolated between the isotherms (:class:`ResidualShiftLaw`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from smpvisco.identification import dma
from smpvisco.identification.shift.function import ShiftFunction


@dataclass(frozen=True)
class ResidualShiftLaw:
    """A law plus the isotherms' common residual shift, linear in T between isotherms and
    constant beyond them: log10 a(T) = law(T) + eps(T)."""

    law: object
    temperature_C: np.ndarray
    residual: np.ndarray

    def log10a(self, T):
        T = np.asarray(T, dtype=float)
        base = np.asarray(self.law.log10a(T), dtype=float)
        return base + np.interp(T, self.temperature_C, self.residual)


@dataclass(frozen=True)
class _Modes:
    """One law's modes in the duck type of a Prony card that ``dma.dynamic_moduli`` reads."""

    tau: np.ndarray
    E: np.ndarray
    shift: object
    E_eq: float = 0.0


def _modes(record: dict, model) -> tuple[float, list[_Modes]]:
    """E_eq and each law's modes of ``model``: ``single``, ``two`` or a model dict."""
    model = record[model] if isinstance(model, str) else model
    tau = 10.0 ** np.asarray(record["log10_tau"], dtype=float)
    moduli = np.asarray(model["moduli"], dtype=float)
    T = np.asarray(record["temperature_C"], dtype=float)
    residual = np.asarray(model["residual_shift"], dtype=float)
    laws = [ResidualShiftLaw(ShiftFunction.from_dict(d), T, residual) for d in model["laws"]]
    blocks = [
        _Modes(tau, moduli[1 + k * tau.size : 1 + (k + 1) * tau.size], law)
        for k, law in enumerate(laws)
    ]
    return float(moduli[0]), blocks


def model_predictions(record: dict, model, grid) -> dict:
    """E(t) at T_ref (log10, on ``grid.log10_t``) and the sweep's E' and tan d of one of the
    record's models (``single``, ``two`` or one of its ``sigma_models``) on a
    :class:`~smpvisco.analysis.uncertainty.replicate_predictions.PredictionGrid`."""
    E_eq, blocks = _modes(record, model)
    t = 10.0 ** np.asarray(grid.log10_t, dtype=float)
    relaxation = E_eq + sum(np.exp(-t[:, None] / b.tau[None, :]) @ b.E for b in blocks)
    omega = 2.0 * np.pi * grid.frequency_hz
    storage, loss = E_eq, 0.0
    for block in blocks:
        s, l_, _ = dma.dynamic_moduli(block, omega, grid.temperatures_C, grid.cell_average)
        storage, loss = storage + np.asarray(s), loss + np.asarray(l_)
    return {
        "log10_E": np.log10(relaxation),
        "storage_MPa": np.asarray(storage, dtype=float),
        "tan_delta": np.asarray(loss / storage, dtype=float),
    }


def visible_ranges(record: dict, model: str = "two") -> list[tuple[float, float]]:
    """Per process of ``model``, the reduced times at T_ref (log10) of its modes that some
    isotherm's window sees: isotherm j's raw times [lo_j, hi_j] moved by the process's
    shift there. A mode outside it changes no point, only the ridge keeps it small, and a
    prediction that needs it is the model's extrapolation."""
    windows = np.asarray(record["isotherm_log10_t"], dtype=float)
    T = np.asarray(record["temperature_C"], dtype=float)
    ranges = []
    for block in _modes(record, model)[1]:
        shift = np.asarray(block.shift.log10a(T), dtype=float)
        ranges.append((float(np.min(windows[:, 0] - shift)), float(np.max(windows[:, 1] - shift))))
    return ranges


def within_data(record: dict, grid) -> dict:
    """Per predicted quantity, the grid points whose reduced time lies inside what both
    models see: E(t) at T_ref at its times, the sweep at 1 / (omega a_p(T)) by each
    process's own law, inside each process's :func:`visible_ranges` (the single process's
    and each of the two). Outside it a model extrapolates, and the difference says nothing
    of the card."""
    omega = 2.0 * np.pi * grid.frequency_hz
    log10_t = np.asarray(grid.log10_t, dtype=float)
    inside_t = np.ones(log10_t.size, dtype=bool)
    inside_sweep = np.ones(np.size(grid.temperatures_C), dtype=bool)
    for model in ("single", "two"):
        blocks = _modes(record, model)[1]
        for (lo, hi), block in zip(visible_ranges(record, model), blocks, strict=True):
            shift = np.asarray(block.shift.log10a(grid.temperatures_C), dtype=float)
            sweep = -np.log10(omega) - shift
            inside_sweep &= (sweep >= lo) & (sweep <= hi)
            inside_t &= (log10_t >= lo) & (log10_t <= hi)
    return {"log10_E": inside_t, "storage_MPa": inside_sweep, "tan_delta": inside_sweep}


def single_shift(record: dict) -> ResidualShiftLaw:
    """The single-process model's log10 a(T): its law plus the residual shifts."""
    return _modes(record, "single")[1][0].shift


def model_spread(record: dict, grid, two: dict | None = None) -> dict:
    """The two-process model's linearised standard error of each prediction on ``grid``:
    the root sum of squares of its ``sigma_models``' predictions about its own (``two``,
    :func:`model_predictions` of ``"two"`` where the caller has it already)."""
    if two is None:
        two = model_predictions(record, "two", grid)
    total = {key: np.zeros(np.shape(value)) for key, value in two.items()}
    for model in record["two"].get("sigma_models", []):
        moved = model_predictions(record, model, grid)
        for key in total:
            total[key] += (moved[key] - two[key]) ** 2
    return {key: np.sqrt(value) for key, value in total.items()}
