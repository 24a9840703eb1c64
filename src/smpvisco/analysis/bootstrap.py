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
carry the data's noise only. The Prony card adds deterministic errors of its own, the same
in every replicate, which no resampling can see; each is estimated against another card of
the same master curve, the way a mesh error is estimated against a refined mesh:

* discretisation: with about one term per decade, E(t) of the staircase ripples about the
  master curve by up to two hundredths of a decade, ten times the noise band. Reference:
  the staircase on the regularised NNLS spectrum with ``refined_terms_factor`` times the
  terms (:func:`refined_card`).
* model form: the staircase route itself (a spectrum, then eq. 9's moduli from H at each
  tau_i) misplaces the long-time relaxation that sets recovery from high programming
  temperatures. On the virtual Nafion's exact master curve, with the true shift function,
  the 28-term staircase recovers T10 at Td = 155 degC 0.86 degC below the truth, as the
  card from noisy data does; the refined card carries 0.17 degC of that error in the same
  direction, so |card - refined| sees 0.69 of it. The least-squares card of the same exact
  curve, which fits E(t) itself instead of integrating a spectrum, is 0.02 degC off.
  Reference: the least-squares card (:func:`least_squares_card`).

Both estimate the same error of the card against two independent references, so the
"total" band widens the noise band on each side by the larger of the two (their sum would
count the shared part twice). Whether either band covers the truth is measured by
``smpvisco.analysis.coverage``.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification import dma
from smpvisco.identification.chain import Identification, identify
from smpvisco.identification.master_input import temperature_range
from smpvisco.identification.prony import PronySeries, prony_from_config
from smpvisco.identification.prony_fit import least_squares_from_config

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


def identification_predictions(result: Identification, log10_t) -> dict:
    """What one identification gives before any sweep: shift factors, E(t), the card.

    Parameters
    ----------
    result : Identification
    log10_t : array_like
        Reduced times (s) at T_ref for E(t).

    Returns
    -------
    dict
        ``segment``, ``temperature_C``, ``log10_aT`` (per segment, in the shift table's
        order), ``log10_E`` on the times, the Prony card (``card``: ``PronySeries.to_dict``;
        and its ``tau``, ``E``) and the scalar moduli.
    """
    series = result.series
    factors = result.shift.factors
    t = 10.0 ** np.asarray(log10_t, dtype=float)
    return {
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


def run_replicates(
    segments: pd.DataFrame,
    ingest_report: dict,
    config: dict,
    log10_t,
    replicates,
    *,
    seed: int,
) -> list[dict]:
    """Identify each replicate in ``replicates`` (indices) and return its
    :func:`identification_predictions` on the reduced times ``log10_t`` (no sweep: see
    :func:`with_sweep`)."""
    noise = sample_noise(segments, ingest_report)
    out = []
    for r in replicates:
        rng = np.random.default_rng([int(seed), int(r)])
        sample = replicate_segments(segments, noise, rng)
        result = identify(sample, config, source=f"replicate {r}")
        prediction = identification_predictions(result, log10_t)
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


def least_squares_card(log10_t, log10_E, shift, poly, config: dict):
    """The card of the least-squares route on the same master curve (model-form error).

    Parameters
    ----------
    log10_t, log10_E : array_like
        The master curve (reduced time at T_ref, modulus in MPa).
    shift : ShiftFunction
        The selected shift function.
    poly : LogPolynomial
        The log-log polynomial of the master curve (for the E_eq rule).
    config : dict
        The workflow config (``mastercurve``, ``prony``, ``prony_least_squares``).

    Returns
    -------
    PronySeries
    """
    fit = least_squares_from_config(
        log10_t,
        log10_E,
        shift,
        config["mastercurve"]["T_ref"],
        section=config["prony_least_squares"],
        prony=config["prony"],
        poly=poly,
        source="least-squares card",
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


def card_difference(card, other, grid: PredictionGrid) -> dict:
    """|card - other card| of the card's predictions, as a local envelope.

    The staircase's error ripples with the tau spacing of the card; where the estimate
    |card - other| crosses zero the true error need not, since the other card has a
    (smaller) ripple of its own. The estimate is therefore the running maximum over half a
    tau spacing either side in reduced log time: log10 t for E(t), log10 a(T) for the sweep.

    Parameters
    ----------
    card, other : PronySeries
        The card of the workflow and a card of the same master curve by another route:
        the refined card (:func:`refined_card`, the discretisation error) or the
        least-squares card (:func:`least_squares_card`, the model-form error).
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
    ours, theirs = _card_predictions(card, dense), _card_predictions(other, dense)
    log10a = np.asarray(card.shift.log10a(grid.temperatures_C), dtype=float)
    position = {"log10_E": dense.log10_t, "storage_MPa": log10a, "tan_delta": log10a}
    out = {key: _envelope(np.abs(ours[key] - theirs[key]), position[key], half) for key in ours}
    out["log10_E"] = np.interp(grid.log10_t, dense.log10_t, out["log10_E"])
    return {key: value.tolist() for key, value in out.items()}


def scalar_card_difference(card, other, grid: PredictionGrid) -> dict:
    """|card - other card| of the scalars read off the sweep (tan d peak, transition).

    The moduli E_eq, E_glassy, G_eq and kappa follow from rules on the measured modulus
    range that every route shares, and get no such error.
    """
    ours = sweep_predictions(card, grid)["scalars"]
    theirs = sweep_predictions(other, grid)["scalars"]
    return {name: abs(ours[name] - theirs[name]) for name in SWEEP_SCALARS}


def card_errors(card, *, refined, least_squares, grid: PredictionGrid) -> dict:
    """The two deterministic errors of the card's predictions, arrays and sweep scalars.

    Returns
    -------
    dict
        ``discretisation`` (against the refined card) and ``model_form`` (against the
        least-squares card): each the array keys of :func:`card_difference` and
        ``scalar:<name>`` keys of :func:`scalar_card_difference`.
    """
    out = {}
    for kind, other in (("discretisation", refined), ("model_form", least_squares)):
        error = card_difference(card, other, grid)
        scalars = scalar_card_difference(card, other, grid)
        error.update({f"scalar:{name}": value for name, value in scalars.items()})
        out[kind] = error
    return out


def with_total_bands(result: dict, discretisation: dict, model_form: dict | None = None) -> dict:
    """Add ``total_lo_<pct>`` / ``total_hi_<pct>``: the noise band widened on each side by
    the larger of the discretisation and the model-form error (module docstring).

    Quantities without either error (the shift factors, the moduli set by rules) get the
    noise band. Each entry also carries ``discretisation_error``, ``model_form_error`` and
    their maximum ``total_error``.

    Parameters
    ----------
    result : dict
        :func:`bands`.
    discretisation, model_form : dict
        Array keys and ``scalar:<name>`` keys (scalars: one number each), as in
        :func:`card_errors`. No ``model_form``: zero.

    Returns
    -------
    dict
        ``result``, completed in place.
    """
    levels = [int(round(100 * level)) for level in result["levels"]]
    keys = [*ARRAY_KEYS, *(k for k in result if k.startswith("scalar:"))]
    model_form = model_form or {}
    for key in keys:
        entry = result[key]
        n = len(entry["median"])
        errors = [
            np.broadcast_to(np.asarray(source.get(key, np.zeros(n)), dtype=float), (n,))
            for source in (discretisation, model_form)
        ]
        widen = np.fmax(*errors)
        entry["discretisation_error"] = errors[0].tolist()
        entry["model_form_error"] = errors[1].tolist()
        entry["total_error"] = widen.tolist()
        for pct in levels:
            entry[f"total_lo_{pct}"] = (np.asarray(entry[f"lo_{pct}"]) - widen).tolist()
            entry[f"total_hi_{pct}"] = (np.asarray(entry[f"hi_{pct}"]) + widen).tolist()
    return result
