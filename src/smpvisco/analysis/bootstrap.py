"""Parametric bootstrap of the identification chain: bands on every identified quantity.

Why parametric, and at which level. The ingest step resamples each raw segment on
log-uniform bins and estimates, per file, the per-sample noise sigma_f of log10 E about a
straight line within each bin (``noise_log10E_sample`` in the ingest report). Those
straight-line fits are the local model of the raw data; drawing new raw samples from them
with noise sigma_f and resampling again changes each resampled point by
sigma_f / sqrt(n_i) z_i (n_i raw samples in the bin, z_i standard normal, independent).
A replicate is therefore

    log10 E*_i = log10 E_i + sigma_f / sqrt(n_i) z_i,

and goes through the whole chain (shift, spectrum, staircase, sweep) with the same
settings as the data. Residual resampling was not chosen because its residuals would come
from a global model (shift + Prony) whose misfit is not noise and would be counted twice.

Seeds. Replicate r draws from ``numpy.random.default_rng([seed, r])``: its numbers do not
depend on how replicates are batched into jobs, so a local run and a cluster run give the
same bytes.

Bands are percentile intervals of the replicates (central, at the configured levels). They
carry the data's noise only. The Prony card adds a deterministic error of its own: with
about one term per decade, E(t) of the staircase ripples about the master curve by up to
two hundredths of a decade, ten times the noise band. That error is estimated the way a
mesh error is, against a refined discretisation of the same data: the staircase on the
regularised NNLS spectrum with ``refined_terms_factor`` times as many terms
(:func:`refined_card`), whose own error is several times smaller. The "total" band widens
the noise band on each side by |prediction of the card - prediction of the refined card|.
Whether either band covers the truth is measured by ``smpvisco.analysis.coverage``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification import dma
from smpvisco.identification.chain import Identification, identify
from smpvisco.identification.prony import prony_from_config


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
        d = config["dma"]
        return cls(
            log10_t=np.linspace(float(log10_t_span[0]), float(log10_t_span[1]), points),
            temperatures_C=dma.temperature_grid(d["T_min"], d["T_max"], d["dT"]),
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


def sample_noise(segments: pd.DataFrame, ingest_report: dict) -> np.ndarray:
    """Standard deviation of log10 E of each resampled point, sigma_f / sqrt(n_i).

    Parameters
    ----------
    segments : DataFrame
        The ingest step's table, with its ``n_samples`` column.
    ingest_report : dict
        The ingest report (``segments[*].noise_log10E_sample`` per file).

    Returns
    -------
    ndarray
        One standard deviation per row of ``segments``.
    """
    if "n_samples" not in segments:
        raise InputError("segments", "no n_samples column: rerun the ingest step", "n_samples")
    per_file = {}
    for entry in ingest_report["segments"]:
        sigma = entry.get("noise_log10E_sample")
        if sigma is None or not np.isfinite(sigma):
            raise InputError(
                entry["file"],
                "no noise estimate (no resampling bin with 3 samples): no bootstrap possible",
            )
        per_file[str(entry["segment"])] = float(sigma)
    labels = segments["segment"].astype(str)
    unknown = sorted(set(labels) - set(per_file))
    if unknown:
        raise InputError("ingest report", f"no entry for segments {unknown}", "segments")
    sigma_f = labels.map(per_file).to_numpy(dtype=float)
    return sigma_f / np.sqrt(segments["n_samples"].to_numpy(dtype=float))


def replicate_segments(segments: pd.DataFrame, noise: np.ndarray, rng) -> pd.DataFrame:
    """One parametric replicate of the prepared segments (module docstring)."""
    out = segments.copy()
    log10_E = np.log10(out["modulus_MPa"].to_numpy()) + noise * rng.standard_normal(len(out))
    out["modulus_MPa"] = 10.0**log10_E
    return out


def predictions(result: Identification, grid: PredictionGrid) -> dict:
    """Everything the bands are drawn for, from one identification.

    Returns
    -------
    dict
        ``log10_aT`` (per segment, in the shift table's order), ``log10_aT_fit`` and
        ``storage_MPa`` / ``tan_delta`` on the grid temperatures, ``log10_E`` on the grid
        times, the Prony card (``card``: ``PronySeries.to_dict``; and its ``tau``, ``E``)
        and the scalar moduli and transition.
    """
    series = result.series
    factors = result.shift.factors
    t = 10.0**grid.log10_t
    storage, loss, tan = dma.dynamic_moduli(
        series, 2.0 * np.pi * grid.frequency_hz, grid.temperatures_C, grid.cell_average
    )
    sweep = pd.DataFrame({"temperature_C": grid.temperatures_C, "tan_delta": tan})
    try:
        transition = dma.transition_metrics(sweep)
    except InputError:  # too few temperatures for a peak: the scalars stay NaN
        transition = {}
    return {
        "segment": factors["segment"].astype(str).tolist(),
        "temperature_C": factors["temperature_C"].tolist(),
        "log10_aT": factors["log10_aT"].tolist(),
        "log10_aT_fit": np.asarray(series.shift.log10a(grid.temperatures_C)).tolist(),
        "log10_E": np.log10(series.relaxation_modulus(t)).tolist(),
        "storage_MPa": np.asarray(storage).tolist(),
        "tan_delta": np.asarray(tan).tolist(),
        "card": series.to_dict(),
        "tau": list(map(float, series.tau)),
        "E": list(map(float, series.E)),
        "scalars": {
            "E_eq": float(series.E_eq),
            "G_eq": float(series.G_eq),
            "E_glassy": float(series.E_glassy),
            "kappa": float(series.kappa),
            "tan_delta_peak_C": transition.get("tan_delta_peak_C", float("nan")),
            "transition_onset_C": transition.get("onset_C", float("nan")),
            "transition_end_C": transition.get("end_C", float("nan")),
        },
    }


def run_replicates(
    segments: pd.DataFrame,
    ingest_report: dict,
    config: dict,
    grid: PredictionGrid,
    replicates,
    *,
    seed: int,
) -> list[dict]:
    """Identify each replicate in ``replicates`` (indices) and return its predictions."""
    noise = sample_noise(segments, ingest_report)
    out = []
    for r in replicates:
        rng = np.random.default_rng([int(seed), int(r)])
        sample = replicate_segments(segments, noise, rng)
        prediction = predictions(identify(sample, config, source=f"replicate {r}"), grid)
        prediction["replicate"] = int(r)
        out.append(prediction)
    return out


def _stack(replicates: list[dict], key: str) -> np.ndarray:
    rows = [np.asarray(p[key], dtype=float) for p in replicates]
    width = max(r.size for r in rows)
    # cards may lose a term to the negative-modulus merge: pad so terms stay aligned by index
    return np.vstack([np.pad(r, (0, width - r.size), constant_values=np.nan) for r in rows])


ARRAY_KEYS = ("log10_aT", "log10_aT_fit", "log10_E", "storage_MPa", "tan_delta", "E")


def bands(replicates: list[dict], levels=(0.9, 0.95)) -> dict:
    """Central percentile intervals over the replicates, per array element and scalar.

    Returns
    -------
    dict
        For each array key and each scalar: ``median`` and ``lo_<pct>`` / ``hi_<pct>`` per
        level (NaN where fewer than half the replicates have a value).
    """
    if len(replicates) < 2:
        raise InputError("bootstrap", f"{len(replicates)} replicates: at least 2 are needed")
    out = {"n_replicates": len(replicates), "levels": list(levels)}
    stacks = {key: _stack(replicates, key) for key in ARRAY_KEYS}
    names = sorted(replicates[0]["scalars"])
    stacks.update(
        {f"scalar:{name}": np.array([[p["scalars"][name] for p in replicates]]).T for name in names}
    )
    out.update({key: percentile_band(values, levels) for key, values in stacks.items()})
    return out


def percentile_band(values, levels) -> dict:
    """``median``, ``lo_<pct>``, ``hi_<pct>`` over the rows (replicates) of ``values``, per
    column; NaN where fewer than half the replicates have a value."""
    values = np.asarray(values, dtype=float)
    enough = np.sum(np.isfinite(values), axis=0) >= 0.5 * values.shape[0]
    quantiles = {"median": 0.5}
    for level in levels:
        pct = int(round(100 * level))
        quantiles.update({f"lo_{pct}": 0.5 - level / 2, f"hi_{pct}": 0.5 + level / 2})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: masked below
        return {
            name: np.where(enough, np.nanquantile(values, q, axis=0), np.nan).tolist()
            for name, q in quantiles.items()
        }


def band_metrics(result: dict) -> dict:
    """Flat metrics of the bands: scalar intervals and the widest half-widths of the arrays.

    Keys carry no dots (the tolerance checks address them by dotted paths).
    """
    levels = [int(round(100 * level)) for level in result["levels"]]
    out = {"n_replicates": result["n_replicates"]}
    for key, entry in result.items():
        if key.startswith("scalar:"):
            name = key.split(":", 1)[1]
            out[name] = {"median": entry["median"][0]}
            for pct in levels:
                for prefix in ("", "total_"):
                    for side in ("lo", "hi"):
                        key_ = f"{prefix}{side}_{pct}"
                        if key_ in entry:
                            out[name][key_] = entry[key_][0]
        elif key in ARRAY_KEYS:
            half = (np.asarray(entry["hi_90"]) - np.asarray(entry["lo_90"])) / 2.0
            finite = half[np.isfinite(half)]
            out[f"{key}_max_halfwidth_90"] = float(finite.max()) if finite.size else None
            out[f"{key}_median_halfwidth_90"] = float(np.median(finite)) if finite.size else None
    return out


def refined_card(log10_t, log10_E, shift, poly, config: dict, factor: int):
    """The staircase on the NNLS spectrum with ``factor`` times the configured terms.

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve (reduced time at T_ref, modulus in MPa).
    shift : ShiftFunction
        The selected shift function.
    poly : LogPolynomial
        The log-log polynomial of the master curve.
    config : dict
        The workflow config (``mastercurve``, ``spectrum``, ``prony``).
    factor : int
        Terms of the refined card per term of the configured one.

    Returns
    -------
    PronySeries
    """
    prony = {
        **config["prony"],
        "spectrum_route": "nnls",
        "n_terms": int(factor) * int(config["prony"]["n_terms"]),
    }
    fit = prony_from_config(
        log10_t,
        log10_E,
        shift,
        config["mastercurve"]["T_ref"],
        prony,
        config["spectrum"],
        poly=poly,
        source="refined card",
    )
    return fit.series


def _card_predictions(series, grid: PredictionGrid) -> dict:
    storage, _, tan = dma.dynamic_moduli(
        series, 2.0 * np.pi * grid.frequency_hz, grid.temperatures_C, grid.cell_average
    )
    return {
        "log10_E": np.log10(series.relaxation_modulus(10.0**grid.log10_t)),
        "storage_MPa": np.asarray(storage),
        "tan_delta": np.asarray(tan),
    }


def _envelope(values: np.ndarray, position: np.ndarray, half_window: float) -> np.ndarray:
    """Running maximum of ``values`` over the points within ``half_window`` of each."""
    near = np.abs(position[:, None] - position[None, :]) <= half_window
    return np.max(np.where(near, values[None, :], 0.0), axis=1)


def discretisation_error(card, refined, grid: PredictionGrid) -> dict:
    """|card - refined card| of the card's predictions, as a local envelope.

    The staircase's error ripples with the tau spacing of the card; where the estimate
    |card - refined| crosses zero the true error need not, since the refined card has a
    (smaller) ripple of its own. The estimate is therefore the running maximum over half a
    tau spacing either side in reduced log time: log10 t for E(t), log10 a(T) for the sweep.

    Parameters
    ----------
    card, refined : PronySeries
        The card of the workflow and the refined card (:func:`refined_card`).
    grid : PredictionGrid

    Returns
    -------
    dict
        ``log10_E``, ``storage_MPa``, ``tan_delta``: one non-negative error per grid point.
    """
    half = 0.5 * float(np.median(-np.diff(np.log10(card.tau))))
    # the envelope needs the ripple resolved: evaluate on at least 20 points per decade of
    # reduced time, then read it at the grid points
    lo, hi = float(np.min(grid.log10_t)), float(np.max(grid.log10_t))
    dense = replace(grid, log10_t=np.linspace(lo, hi, max(int(20 * (hi - lo)), 2) + 1))
    ours, theirs = _card_predictions(card, dense), _card_predictions(refined, dense)
    log10a = np.asarray(card.shift.log10a(grid.temperatures_C), dtype=float)
    position = {"log10_E": dense.log10_t, "storage_MPa": log10a, "tan_delta": log10a}
    out = {key: _envelope(np.abs(ours[key] - theirs[key]), position[key], half) for key in ours}
    out["log10_E"] = np.interp(grid.log10_t, dense.log10_t, out["log10_E"])
    return {key: value.tolist() for key, value in out.items()}


SWEEP_SCALARS = {
    "tan_delta_peak_C": "tan_delta_peak_C",
    "transition_onset_C": "onset_C",
    "transition_end_C": "end_C",
}


def scalar_discretisation_error(card, refined, grid: PredictionGrid) -> dict:
    """|card - refined card| of the scalars read off the sweep (tan d peak, transition).

    The moduli E_eq, E_glassy, G_eq and kappa follow from rules on the measured modulus
    range, not from the discretisation, and get no such error.
    """
    out = {}
    transitions = []
    for series in (card, refined):
        _, _, tan = dma.dynamic_moduli(
            series, 2.0 * np.pi * grid.frequency_hz, grid.temperatures_C, grid.cell_average
        )
        frame = pd.DataFrame({"temperature_C": grid.temperatures_C, "tan_delta": tan})
        try:
            transitions.append(dma.transition_metrics(frame))
        except InputError:
            transitions.append({})
    for name, key in SWEEP_SCALARS.items():
        a, b = (tr.get(key, float("nan")) for tr in transitions)
        out[name] = abs(float(a) - float(b))
    return out


def with_total_bands(result: dict, model_error: dict) -> dict:
    """Add ``total_lo_<pct>`` / ``total_hi_<pct>``: the noise band widened by the error
    (quantities without a discretisation error, the shift factors, get the noise band).

    ``model_error``: array keys and ``scalar:<name>`` keys (scalars: one number each)."""
    levels = [int(round(100 * level)) for level in result["levels"]]
    keys = [*ARRAY_KEYS, *(k for k in result if k.startswith("scalar:"))]
    for key in keys:
        entry = result[key]
        widen = np.asarray(model_error.get(key, np.zeros(len(entry["median"]))), dtype=float)
        widen = np.broadcast_to(widen, (len(entry["median"]),))
        entry["discretisation_error"] = widen.tolist()
        for pct in levels:
            entry[f"total_lo_{pct}"] = (np.asarray(entry[f"lo_{pct}"]) - widen).tolist()
            entry[f"total_hi_{pct}"] = (np.asarray(entry[f"hi_{pct}"]) + widen).tolist()
    return result
