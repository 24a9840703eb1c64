"""Parametric bootstrap of the identification chain: bands on every identified quantity.

Why parametric, and at which level. The ingest step resamples each raw segment on
log-uniform bins and estimates, per file, the noise of one raw sample of log10 E from the
scatter about a straight line within each bin, as the instrument makes it: a part relative
to the stress and a part of fixed size, sigma(E)^2 = (s_rel^2 + (s_abs / E)^2) / ln(10)^2
(``noise_log10E_model`` in the ingest report, :mod:`smpvisco.identification.noise_model`).
Those straight-line fits are the local model of the raw data; drawing new raw samples from
them and resampling again changes each resampled point by sigma(E_i) / sqrt(n_i) z_i (n_i
raw samples in the bin, z_i standard normal, independent). The segment's temperature, the
mean of its readings, is redrawn with its standard error, temperature_sd_C / sqrt(n_raw)
(:func:`temperature_noise`). A replicate is therefore

    log10 E*_i = log10 E_i + sigma(E_i) / sqrt(n_i) z_i,   T*_k = T_k + se_T,k z'_k,

and goes through the whole chain (shift, spectrum, card, sweep) with the same settings as
the data, except that each neighbour pair's shift starts from the data's
(:meth:`ReplicateModel.replicate_config`); its shift factors are carried back to the data's
temperatures along its own shift function (:meth:`ReplicateModel.at_data_temperatures`).
Residual resampling was not chosen because its residuals would come from a global model
(shift + Prony) whose misfit is not noise and would be counted twice.

Other input formats (:class:`ReplicateModel`). The same idea, at the level each format
gives its data:

* frequency sweeps: ``smpvisco.identification.shift.frequency.sweep_noise`` estimates, per sweep
  and channel, sigma of log10 E' and log10 E'' from the residual of the smooth polynomial
  the shift weights its pairs with (in the ingest report). A replicate is
  log10 E'* = log10 E' + sigma' z', log10 E''* = log10 E'' + sigma'' z'', with z', z''
  independent from point to point but correlated with each other at one point by the
  pooled correlation of the two channels' residuals: E' and E'' are computed from one
  measured amplitude ratio and one phase angle, so an instrument's error in the amplitude
  moves both alike and one in the phase moves them apart; independent channels would be
  a claim the data can check, so they are asked (0.014 on the shipped virtual sweeps,
  which are drawn independently). Errors that drift slowly along a sweep are absorbed by
  the smooth polynomial and are neither estimated nor drawn. The replicate then goes
  through the joint shift, ``time_domain_master`` and the card, as the data do.
* a given master curve: sigma of log10 E (time domain) or of log10 E', log10 E'' and their
  correlation (frequency domain) from the residuals of the local cubic through each
  point's neighbours (``smpvisco.identification.curve_noise.curve_noise``); replicates as
  above, one sigma for the whole curve. Given shift factors with ``log10_aT_std`` are drawn
  as log10 a* = log10 a + std z, independently per temperature (only their marginal
  spread is given); without a std they are held fixed, and without shift factors a(T) = 1
  is. The bands' metadata (``replicate_model``) say which.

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

A least-squares card (``prony_least_squares.card: true``, the schema's default for own
data) gets other references (:func:`reference_cards`):

* discretisation: the least-squares card of the same route (E(t), or E' and E'' jointly
  for frequency inputs) on a tau grid of ``refined_terms_factor`` times the card's N, tau
  not refined (with four times the terms the grid is dense enough that freeing the times
  changes little, and refining 4N times costs seconds). On the same data a finer grid fits
  at least as well, so |card - refined| is the part of the card's curve that comes from
  having N terms: the ripple between relaxation times and, for ``n_terms: auto``, where
  the target RMS let the fit stop.
* model form: none. The least-squares card already fits the quantity the bands are drawn
  for, with no spectrum in between; the staircase fits it worse (its error is what the
  staircase's model-form reference measures), so |LS card - staircase| would be the
  staircase's error, not this card's. There is no better independent route to compare
  with, and none is invented: the total band of a least-squares card widens the noise
  band by the discretisation error only, which the bands' metadata (``references``) say.
"""

from __future__ import annotations

import json
import warnings
from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from smpvisco.core.errors import InputError
from smpvisco.identification import dma
from smpvisco.identification import spectrum as sp
from smpvisco.identification.chain import (
    TIME_DOMAIN_FORMATS,
    Identification,
    identify,
    least_squares_card_of_route,
    least_squares_route,
)
from smpvisco.identification.dma import temperature_range
from smpvisco.identification.formats.shift_factors import read_shift_factors
from smpvisco.identification.noise_model import NoiseModel
from smpvisco.identification.prony import PronySeries, prony_from_config, read_identification
from smpvisco.identification.prony_fit import least_squares_from_config
from smpvisco.identification.shift.time_domain import shift_segments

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
    """Standard deviation of log10 E of each resampled point, sigma(E_i) / sqrt(n_i).

    sigma(E) is the file's noise model of one raw sample,
    sqrt(s_rel^2 + (s_abs / E)^2) / ln 10 (``noise_log10E_model`` of the ingest report,
    :mod:`smpvisco.identification.noise_model`), at the point's modulus E_i; n_i raw
    samples are behind the point.

    Parameters
    ----------
    segments : DataFrame
        The ingest step's table, with its ``modulus_MPa`` and ``n_samples`` columns.
    ingest_report : dict
        The ingest report (``segments[*].noise_log10E_model`` per file).

    Returns
    -------
    ndarray
        One standard deviation per row of ``segments``.
    """
    if "n_samples" not in segments:
        raise InputError("segments", "no n_samples column: rerun the ingest step", "n_samples")
    per_file = {}
    for entry in ingest_report["segments"]:
        model = entry.get("noise_log10E_model")
        if model is None:
            reason = (
                "no resampling bin with 3 samples"
                if "noise_log10E_model" in entry
                else "an ingest report without a noise model: rerun the ingest step"
            )
            raise InputError(entry["file"], f"no noise estimate ({reason}): no bootstrap possible")
        per_file[str(entry["segment"])] = NoiseModel.from_dict(model)
    labels = segments["segment"].astype(str).to_numpy()
    unknown = sorted(set(labels) - set(per_file))
    if unknown:
        raise InputError("ingest report", f"no entry for segments {unknown}", "segments")
    modulus = segments["modulus_MPa"].to_numpy(dtype=float)
    sigma = np.empty(modulus.size)
    for label, model in per_file.items():
        rows = labels == label
        sigma[rows] = model.sd_log10E(modulus[rows])
    return sigma / np.sqrt(segments["n_samples"].to_numpy(dtype=float))


def temperature_noise(segments: pd.DataFrame, ingest_report: dict) -> np.ndarray:
    """Standard error of each row's segment temperature, the mean of the segment's readings.

    The readings scatter by ``temperature_sd_C`` about the specimen's temperature; their
    mean, the temperature the shift factor is reported at, has the standard error
    ``temperature_sd_C / sqrt(n_raw)`` (independent readings: a slow drift or a
    thermocouple's offset, common to many readings, is not seen in their scatter and not
    drawn).

    Parameters
    ----------
    segments : DataFrame
        The ingest step's table (``segment``).
    ingest_report : dict
        The ingest report (``segments[*].temperature_sd_C`` and ``n_raw``).

    Returns
    -------
    ndarray
        One standard error (degC) per row of ``segments``.
    """
    per_file = {
        str(e["segment"]): float(e["temperature_sd_C"]) / np.sqrt(float(e["n_raw"]))
        for e in ingest_report["segments"]
    }
    labels = segments["segment"].astype(str)
    unknown = sorted(set(labels) - set(per_file))
    if unknown:
        raise InputError("ingest report", f"no entry for segments {unknown}", "segments")
    return labels.map(per_file).to_numpy(dtype=float)


def replicate_segments(
    segments: pd.DataFrame, noise: np.ndarray, rng, temperature_se: np.ndarray | None = None
) -> pd.DataFrame:
    """One parametric replicate of the prepared segments (module docstring).

    Parameters
    ----------
    segments : DataFrame
        The ingested segments.
    noise : ndarray
        sigma of log10 E per row (:func:`sample_noise`).
    rng : numpy.random.Generator
        Draws log10 E first (one per row), then the temperatures (one per segment, in
        the order the segments first appear).
    temperature_se : ndarray, optional
        Standard error of the segment temperature per row (:func:`temperature_noise`);
        None keeps the temperatures.

    Returns
    -------
    DataFrame
    """
    out = segments.copy()
    log10_E = np.log10(out["modulus_MPa"].to_numpy()) + noise * rng.standard_normal(len(out))
    out["modulus_MPa"] = 10.0**log10_E
    if temperature_se is not None:
        codes, labels = pd.factorize(out["segment"])
        z = rng.standard_normal(labels.size)
        out["temperature_C"] = (
            out["temperature_C"].to_numpy(dtype=float) + temperature_se * z[codes]
        )
    return out


def correlated_pair(rng, n: int, correlation: float) -> tuple[np.ndarray, np.ndarray]:
    """Two standard normal vectors of length ``n`` with the given correlation per point
    (one ``(2, n)`` draw: the first row is the first vector)."""
    z = rng.standard_normal((2, int(n)))
    rho = float(np.clip(correlation, -1.0, 1.0))
    return z[0], rho * z[0] + np.sqrt(1.0 - rho * rho) * z[1]


def sweep_noise_per_point(frame: pd.DataFrame, ingest_report: dict) -> tuple:
    """sigma of log10 E' and log10 E'' of each row of the sweeps, and their correlation.

    Parameters
    ----------
    frame : DataFrame
        The ingested sweeps (``segment``, ...).
    ingest_report : dict
        With ``noise`` (``smpvisco.identification.shift.frequency.sweep_noise``).

    Returns
    -------
    (ndarray, ndarray, float)
    """
    noise = ingest_report.get("noise")
    if not noise or "sweeps" not in noise:
        raise InputError("ingest report", "no sweep noise estimate: rerun the ingest step", "noise")
    labels = frame["segment"].astype(str)
    per = {str(e["segment"]): e for e in noise["sweeps"]}
    unknown = sorted(set(labels) - set(per))
    if unknown:
        raise InputError("ingest report", f"no noise entry for sweeps {unknown}", "noise")
    sigma = [
        labels.map({k: e[f"noise_log10_{c}"] for k, e in per.items()}).to_numpy(dtype=float)
        for c in ("storage", "loss")
    ]
    return sigma[0], sigma[1], float(noise["correlation"])


def replicate_frequency(frame: pd.DataFrame, noise: tuple, rng) -> pd.DataFrame:
    """One replicate of frequency data: log10 E'* = log10 E' + sigma' z', the same for
    E'' with z'' correlated to z' as the channels' residuals are (module docstring)."""
    sigma_storage, sigma_loss, correlation = noise
    z_storage, z_loss = correlated_pair(rng, len(frame), correlation)
    out = frame.copy()
    out["storage_MPa"] = 10.0 ** (
        np.log10(out["storage_MPa"].to_numpy()) + sigma_storage * z_storage
    )
    out["loss_MPa"] = 10.0 ** (np.log10(out["loss_MPa"].to_numpy()) + sigma_loss * z_loss)
    return out


def master_noise(frame: pd.DataFrame, ingest_report: dict) -> tuple:
    """The noise model of a given master curve: ``("time", sigma)`` or ``("frequency",
    (sigma', sigma'', correlation))`` from the ingest report's ``noise``."""
    noise = ingest_report.get("noise") or {}
    keys = ("log10_E",) if "omega_rad_s" not in frame else ("log10_storage", "log10_loss")
    values = [noise.get(k) for k in keys]
    if any(v is None or not np.isfinite(v) for v in values):
        raise InputError(
            "ingest report",
            f"no noise estimate of the master curve ({', '.join(keys)}; it needs at least 5 "
            "points): rerun the ingest step",
            "noise",
        )
    if len(keys) == 1:
        return "time", float(values[0])
    n = len(frame)
    return "frequency", (np.full(n, values[0]), np.full(n, values[1]), float(noise["correlation"]))


def replicate_factors(factors: pd.DataFrame | None, rng) -> pd.DataFrame | None:
    """Given shift factors with ``log10_aT + log10_aT_std z`` where a std is given
    (independent per temperature: only the marginal std is known); held where it is not."""
    if factors is None:
        return None
    std = factors["log10_aT_std"].to_numpy(dtype=float)
    z = rng.standard_normal(len(factors))
    out = factors.copy()
    out["log10_aT"] = (
        out["log10_aT"].to_numpy(dtype=float) + np.where(np.isfinite(std), std, 0.0) * z
    )
    return out


@dataclass(frozen=True, eq=False)
class ReplicateModel:
    """How replicates of the ingested data of one ``dataset.format`` are drawn.

    For raw segments (``segments``, ``long``), ``noise`` is sigma of log10 E per row and
    ``temperature_se`` the standard error of each row's segment temperature: a replicate
    redraws both, and its shift factors are carried back to the data's temperatures along
    its own shift function (:meth:`at_data_temperatures`).
    """

    dataset_format: str
    frame: pd.DataFrame
    noise: object
    factors: pd.DataFrame | None = None  # given shift factors (master_curve)
    temperature_se: np.ndarray | None = None  # raw segments

    @classmethod
    def of(cls, frame, ingest_report, dataset_format="segments", shift_factors=None):
        """The model of the data (module docstring).

        Parameters
        ----------
        frame : DataFrame
            ``results/segments/segments.csv``.
        ingest_report : dict
            ``results/segments/ingest_report.json``.
        dataset_format : str
            ``dataset.format``.
        shift_factors : str or Path, optional
            ``dataset.shift_factors`` (``master_curve``).

        Returns
        -------
        ReplicateModel
        """
        if dataset_format in TIME_DOMAIN_FORMATS:
            return cls(
                dataset_format,
                frame,
                sample_noise(frame, ingest_report),
                temperature_se=temperature_noise(frame, ingest_report),
            )
        if dataset_format == "frequency":
            return cls(dataset_format, frame, sweep_noise_per_point(frame, ingest_report))
        if dataset_format != "master_curve":
            raise InputError("dataset", f"unknown format {dataset_format!r}", "format")
        factors = read_shift_factors(shift_factors) if shift_factors else None
        return cls(dataset_format, frame, master_noise(frame, ingest_report), factors)

    def draw(self, rng) -> tuple[pd.DataFrame, pd.DataFrame | None]:
        """One replicate: the data and (``master_curve``) the shift factors."""
        if self.dataset_format in TIME_DOMAIN_FORMATS:
            return replicate_segments(self.frame, self.noise, rng, self.temperature_se), None
        if self.dataset_format == "frequency":
            return replicate_frequency(self.frame, self.noise, rng), None
        domain, noise = self.noise
        if domain == "time":
            sample = replicate_segments(self.frame, np.full(len(self.frame), noise), rng)
        else:
            sample = replicate_frequency(self.frame, noise, rng)
        return sample, replicate_factors(self.factors, rng)

    def replicate_config(self, config: dict) -> dict:
        """The config a replicate is identified with: for raw segments, the data's own
        chain shift factors as the start of each neighbour pair's Newton
        (``mastercurve.start_log10_aT``, ``shift.time_domain`` module docstring, "Start").

        A replicate carries the data's noise and its own draw, twice the variance about
        the truth, so the grid scan of a nearly flat (glassy) pair finds minima at the edge
        of the overlap range that the data's scan does not; started from the data's
        shifts, the replicate's pairs stay in the data's minimum and its spread is that of
        the noise about it. On well-determined pairs Newton reaches the same root from
        either start.

        Parameters
        ----------
        config : dict
            The workflow config (section ``mastercurve``).

        Returns
        -------
        dict
        """
        if self.dataset_format not in TIME_DOMAIN_FORMATS:
            return config
        data = shift_segments(self.frame, source="data", **config["mastercurve"])
        chain = data.factors_chain
        start = dict(
            zip(chain["segment"].astype(str), chain["log10_aT"].astype(float), strict=True)
        )
        return {**config, "mastercurve": {**config["mastercurve"], "start_log10_aT": start}}

    def at_data_temperatures(self, prediction: dict, result: Identification) -> dict:
        """A replicate's shift factors at the data's segment temperatures.

        The replicate's factor of a segment belongs to its redrawn temperature T*; the
        band is for the factor at the data's temperature T, where the truth is judged and
        the factor reported. It is carried there along the replicate's own shift
        function f*: log10 a*(T) = log10 a*(T*) + f*(T) - f*(T*). Without the carry the
        temperature draw would not reach the factors, which the shift does not compute
        from temperatures; the reference segment's factor, 0 at T*, gets the spread of
        f* over the reference's temperature error.

        Parameters
        ----------
        prediction : dict
            :func:`identification_predictions` of the replicate.
        result : Identification
            The replicate's identification (its selected shift function).

        Returns
        -------
        dict
            ``prediction`` with ``log10_aT`` and ``temperature_C`` at the data's
            temperatures (unchanged when the temperatures were not drawn).
        """
        if self.temperature_se is None:
            return prediction
        data_T = self.frame.groupby(self.frame["segment"].astype(str))["temperature_C"].mean()
        drawn = np.asarray(prediction["temperature_C"], dtype=float)
        data = data_T.loc[prediction["segment"]].to_numpy(dtype=float)
        f = result.shift.shift_function
        carried = np.asarray(prediction["log10_aT"], dtype=float) + f.log10a(data) - f.log10a(drawn)
        return {**prediction, "log10_aT": carried.tolist(), "temperature_C": data.tolist()}

    def notes(self) -> dict:
        """What the bands' metadata say about the replicates (none for raw segments)."""
        if self.dataset_format in TIME_DOMAIN_FORMATS:
            return {}
        if self.dataset_format == "frequency":
            return {
                "data": "frequency sweeps: log10 E', log10 E'' + per-sweep, per-channel "
                "sigma z (residual of the smooth polynomial), E'/E'' correlated as measured",
                "correlation": self.noise[2],
            }
        domain, noise = self.noise
        out = {
            "data": f"given master curve ({domain} domain): + sigma z per point, sigma "
            "from the residuals of the local cubic through the neighbours"
        }
        if self.factors is None:
            out["shift"] = "none given: a(T) = 1 held fixed"
        elif np.all(np.isfinite(self.factors["log10_aT_std"].to_numpy(dtype=float))):
            out["shift"] = "given shift factors drawn with their log10_aT_std"
        else:
            out["shift"] = "given shift factors held fixed where no log10_aT_std is given"
        return out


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


def run_replicates(
    segments: pd.DataFrame,
    ingest_report: dict,
    config: dict,
    log10_t,
    replicates,
    *,
    seed: int,
    dataset_format: str = "segments",
    shift_factors=None,
) -> list[dict]:
    """Identify each replicate in ``replicates`` (indices) and return its
    :func:`identification_predictions` on the reduced times ``log10_t`` (no sweep: see
    :func:`with_sweep`).

    Parameters
    ----------
    segments : DataFrame
        The ingested data (any format: :class:`ReplicateModel`).
    ingest_report : dict
        The ingest report (its noise estimates).
    config : dict
        Sections ``mastercurve``, ``spectrum``, ``prony`` (and ``prony_least_squares``
        for the least-squares card).
    log10_t : array_like
        Reduced times of E(t).
    replicates : iterable of int
        Replicate indices; replicate r draws from ``default_rng([seed, r])``.
    seed : int
        ``uncertainty.seed``.
    dataset_format : str
        ``dataset.format``.
    shift_factors : str or Path, optional
        ``dataset.shift_factors`` (``master_curve``).

    Returns
    -------
    list of dict
    """
    model = ReplicateModel.of(segments, ingest_report, dataset_format, shift_factors)
    replicate_config = model.replicate_config(config)
    out = []
    for r in replicates:
        rng = np.random.default_rng([int(seed), int(r)])
        sample, factors = model.draw(rng)
        result = identify(
            sample,
            replicate_config,
            source=f"replicate {r}",
            dataset_format=dataset_format,
            shift_factors=factors,
        )
        prediction = model.at_data_temperatures(
            identification_predictions(result, log10_t, spectrum=config["spectrum"]), result
        )
        prediction["replicate"] = int(r)
        out.append(prediction)
    return out


def _stack(replicates: list[dict], key: str) -> np.ndarray:
    rows = [np.asarray(p[key], dtype=float) for p in replicates]
    width = max(r.size for r in rows)
    # cards may lose a term to the negative-modulus merge: pad so terms stay aligned by index
    return np.vstack([np.pad(r, (0, width - r.size), constant_values=np.nan) for r in rows])


ARRAY_KEYS = ("log10_aT", "log10_aT_fit", "log10_E", "log10_H", "storage_MPa", "tan_delta", "E")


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
    stacks = {key: _stack(replicates, key) for key in ARRAY_KEYS if key in replicates[0]}
    names = sorted(replicates[0]["scalars"])
    stacks.update(
        {f"scalar:{name}": np.array([[p["scalars"][name] for p in replicates]]).T for name in names}
    )
    out.update({key: percentile_band(values, levels) for key, values in stacks.items()})
    return out


# Quantiles at the positions p (R + 1) of the R sorted replicates (numpy's "weibull"
# method): the expected fraction of a distribution below the k-th of R draws is
# k / (R + 1), so a band between these quantiles contains a new draw of a calibrated
# noise with probability close to its level (0.91 at R = 30 for 90 %), where the linear
# positions p (R - 1) + 1 give 0.85 at R = 30 and 0.76 at R = 10. Below the first or above
# the last draw the band stops at the extreme replicate (R = 10: at most 0.82 for 90 %).
QUANTILE_METHOD = "weibull"


def percentile_band(values, levels) -> dict:
    """``median``, ``lo_<pct>``, ``hi_<pct>`` over the rows (replicates) of ``values``, per
    column (quantiles by :data:`QUANTILE_METHOD`); NaN where fewer than half the replicates
    have a value."""
    values = np.asarray(values, dtype=float)
    enough = np.sum(np.isfinite(values), axis=0) >= 0.5 * values.shape[0]
    quantiles = {"median": 0.5}
    for level in levels:
        pct = int(round(100 * level))
        quantiles.update({f"lo_{pct}": 0.5 - level / 2, f"hi_{pct}": 0.5 + level / 2})
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN columns: masked below
        return {
            name: np.where(
                enough, np.nanquantile(values, q, axis=0, method=QUANTILE_METHOD), np.nan
            ).tolist()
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


@dataclass(frozen=True, eq=False)
class ReferenceCards:
    """The cards the deterministic errors of a card are estimated against (module
    docstring): ``refined`` (discretisation) and ``model_form`` (None: no independent
    reference for the card's route), and what each is."""

    refined: PronySeries
    model_form: PronySeries | None
    notes: dict

    def errors(self, card, grid: PredictionGrid) -> dict:
        """:func:`card_errors` of ``card`` against these references."""
        return card_errors(card, refined=self.refined, least_squares=self.model_form, grid=grid)

    def as_dicts(self) -> dict:
        """The cards as ``PronySeries.to_dict`` dicts, keyed as the strip bands take them
        (``smpvisco.analysis.strip_bands.with_total_strip_bands``): ``refined`` (the
        discretisation reference) and ``least_squares`` (the model-form reference; None
        where the route has none)."""
        model_form = None if self.model_form is None else self.model_form.to_dict()
        return {"refined": self.refined.to_dict(), "least_squares": model_form}


def reference_cards(master, config: dict, factor: int, **route) -> ReferenceCards:
    """The reference cards of the configured route.

    Staircase card: the NNLS staircase with ``factor`` times the terms
    (:func:`refined_card`) and the least-squares card (:func:`least_squares_card`; for
    frequency inputs the joint fit to E' and E'', the card ``prony_least_squares.card``
    would give). Least-squares card: the least-squares card of the same route on a grid
    of ``factor`` times its N (``n_terms_grid``), tau not refined; no model-form
    reference (module docstring).

    Parameters
    ----------
    master : tuple
        ``(log10_t, log10_E, shift, poly)`` of the data (``prony.read_identification``).
    config : dict
        Sections ``mastercurve``, ``spectrum``, ``prony``, ``prony_least_squares``.
    factor : int
        ``uncertainty.refined_terms_factor``.
    **route
        ``least_squares`` (bool: the card's route), ``n_terms_grid`` (int: N of the
        least-squares card's grid), ``master_frequency`` (DataFrame or None: shifted E',
        E'' of a frequency input).

    Returns
    -------
    ReferenceCards
    """
    log10_t, log10_E, shift, poly = master
    frequency = route.get("master_frequency")
    frequency = frequency if frequency is not None and len(frequency) else None
    if not route.get("least_squares"):
        refined = refined_card(*master, config, factor)
        if frequency is None:
            other = least_squares_card(*master, config)
        else:
            other, _ = least_squares_card_of_route(
                (log10_t, log10_E),
                shift,
                config,
                poly=poly,
                master_frequency=frequency,
                source="least-squares card",
            )
        return ReferenceCards(refined, other, {})
    n_terms = int(factor) * int(route["n_terms_grid"])
    fine = {
        **config,
        "prony_least_squares": {**config["prony_least_squares"], "refine_tau": False},
    }
    refined, _ = least_squares_card_of_route(
        (log10_t, log10_E),
        shift,
        fine,
        poly=poly,
        master_frequency=frequency,
        n_terms=n_terms,
        source="refined least-squares card",
    )
    notes = {
        "card_route": "least_squares",
        "discretisation_reference": f"least-squares card on {n_terms} grid terms "
        f"({factor} x {route['n_terms_grid']}), tau not refined",
        "model_form_reference": "none: no independent route fits the data better than "
        "the least-squares card (the staircase fits them worse); the total band carries "
        "the discretisation error only",
    }
    return ReferenceCards(refined, None, notes)


def reference_cards_of_run(files, config: dict, factor: int) -> ReferenceCards:
    """:func:`reference_cards` of the workflow's card, from the run's artifacts: the one
    place the uncertainty steps (strip bands, temperature-memory map, membrane bands) get
    their references from, so that every route gets its own.

    Parameters
    ----------
    files : mapping
        Paths ``master_curve``, ``shift_fit``, ``fit`` (``results/mastercurve``,
        ``results/spectrum``), ``prony_metrics`` (``results/prony/metrics.json``: the N of
        the card's grid) and ``master_frequency`` (shifted E', E''; header only for
        time-domain inputs).
    config : dict
        Sections ``mastercurve``, ``spectrum``, ``prony``, ``prony_least_squares``.
    factor : int
        ``uncertainty.refined_terms_factor``.

    Returns
    -------
    ReferenceCards
    """
    master = read_identification(files["master_curve"], files["shift_fit"], files["fit"])
    with open(files["prony_metrics"]) as handle:
        n_terms_grid = json.load(handle)["n_terms_requested"]
    return reference_cards(
        master,
        config,
        factor,
        least_squares=least_squares_route(config),
        n_terms_grid=n_terms_grid,
        master_frequency=pd.read_csv(files["master_frequency"]),
    )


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
        least-squares card; left out when ``least_squares`` is None): each the array
        keys of :func:`card_difference` and ``scalar:<name>`` keys of
        :func:`scalar_card_difference`.
    """
    out = {}
    for kind, other in (("discretisation", refined), ("model_form", least_squares)):
        if other is None:  # no reference of this kind for the card's route
            continue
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
        :func:`card_errors`. No ``model_form`` (the route has no model-form reference):
        the total widens by the discretisation error alone and every entry says
        ``model_form_error: None``, not a zero that was never measured.

    Returns
    -------
    dict
        ``result``, completed in place.
    """
    levels = [int(round(100 * level)) for level in result["levels"]]
    keys = [
        *(k for k in ARRAY_KEYS if k in result),
        *(k for k in result if k.startswith("scalar:")),
    ]
    measured = model_form is not None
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
        entry["model_form_error"] = errors[1].tolist() if measured else None
        entry["total_error"] = widen.tolist()
        for pct in levels:
            entry[f"total_lo_{pct}"] = (np.asarray(entry[f"lo_{pct}"]) - widen).tolist()
            entry[f"total_hi_{pct}"] = (np.asarray(entry[f"hi_{pct}"]) + widen).tolist()
    return result
