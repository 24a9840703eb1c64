"""Parametric replicates of the ingested data, at the level each input format gives it.

A replicate is new data drawn from the local model of the data's noise; it then goes
through the whole identification chain (shift, spectrum, card, sweep) with the data's
settings (:mod:`smpvisco.analysis.uncertainty.replicate_runs`).

Notes
-----
Raw segments (``segments``, ``long``). The ingest step resamples each raw segment on
log-uniform bins and estimates, per file, the noise of one raw sample of log10 E from the
scatter about a straight line within each bin: a part relative to the stress and a part of
fixed size, sigma(E)^2 = (s_rel^2 + (s_abs / E)^2) / ln(10)^2 (``noise_log10E_model`` in
the ingest report, :mod:`smpvisco.identification.noise_model`). Drawing new raw samples
from those straight-line fits and resampling again changes each resampled point by
sigma(E_i) / sqrt(n_i) z_i (n_i raw samples in the bin, z_i standard normal, independent).
The segment's temperature, the mean of its readings, is redrawn with its standard error,
temperature_sd_C / sqrt(n_raw) (:func:`temperature_noise`):

    log10 E*_i = log10 E_i + sigma(E_i) / sqrt(n_i) z_i,   T*_k = T_k + se_T,k z'_k.

Each neighbour pair's shift starts from the data's (:meth:`ReplicateModel.replicate_config`);
the replicate's shift factors are carried back to the data's temperatures along its own
shift function (:meth:`ReplicateModel.at_data_temperatures`). Residual resampling is not
used: its residuals would come from a global model (shift + Prony) whose misfit is not
noise and would be counted twice.

Frequency sweeps. ``smpvisco.identification.sweep_noise.sweep_noise`` estimates, per sweep
and channel, sigma of log10 E' and log10 E'' from the residual of the smooth polynomial the
shift weights its pairs with. A replicate is log10 E'* = log10 E' + sigma' z',
log10 E''* = log10 E'' + sigma'' z'', with z', z'' independent from point to point but
correlated at one point by the pooled correlation of the two channels' residuals (E' and
E'' come from one amplitude ratio and one phase angle, so an amplitude error moves both
alike and a phase error moves them apart). Errors that drift slowly along a sweep are
absorbed by the smooth polynomial and are neither estimated nor drawn.

A given master curve. sigma of log10 E (time domain) or of log10 E', log10 E'' and their
correlation (frequency domain) from the residuals of the local cubic through each point's
neighbours (``smpvisco.identification.curve_noise.curve_noise``); one sigma for the whole
curve. Given shift factors with ``log10_aT_std`` are drawn as log10 a* = log10 a + std z,
independently per temperature (only their marginal spread is given); without a std they
are held fixed, and without shift factors a(T) = 1 is. The bands' metadata
(``replicate_model``) say which.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
import pandas as pd

from smpvisco.analysis.uncertainty.misfit_draws import MisfitWalk, misfit_walk, offset_isotherms
from smpvisco.core.errors import InputError
from smpvisco.identification.chain import (
    TIME_DOMAIN_FORMATS,
    Identification,
    shift_data,
)
from smpvisco.identification.formats.shift_factors import read_shift_factors
from smpvisco.identification.noise_model import NoiseModel
from smpvisco.identification.shift.time_domain import shift_segments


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
        With ``noise`` (``smpvisco.identification.sweep_noise.sweep_noise``).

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
    misfit: MisfitWalk | None = None  # isotherm offsets for the chain's chi^2 > 1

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

    def with_misfit(self, config: dict) -> ReplicateModel:
        """This model with the isotherm offsets of the data's chain misfit
        (:mod:`smpvisco.analysis.uncertainty.misfit_draws`): raw segments and sweeps whose
        chain chi2_red exceeds 1; unchanged otherwise."""
        if self.dataset_format not in (*TIME_DOMAIN_FORMATS, "frequency"):
            return self
        data = shift_data(
            self.frame, config, dataset_format=self.dataset_format, source="data", model_form=False
        )
        walk = misfit_walk(data.factors, data.metrics.get("chain_chi2_reduced"))
        return replace(self, misfit=walk)

    def draw(self, rng) -> tuple[pd.DataFrame, pd.DataFrame | None]:
        """One replicate: the data and (``master_curve``) the shift factors; with a misfit
        walk, the isotherms offset along the axis after the point noise is drawn."""
        if self.dataset_format in TIME_DOMAIN_FORMATS:
            sample = replicate_segments(self.frame, self.noise, rng, self.temperature_se)
            return self._offset(sample, rng), None
        if self.dataset_format == "frequency":
            return self._offset(replicate_frequency(self.frame, self.noise, rng), rng), None
        domain, noise = self.noise
        if domain == "time":
            sample = replicate_segments(self.frame, np.full(len(self.frame), noise), rng)
        else:
            sample = replicate_frequency(self.frame, noise, rng)
        return sample, replicate_factors(self.factors, rng)

    def _offset(self, sample: pd.DataFrame, rng) -> pd.DataFrame:
        if self.misfit is None:
            return sample
        return offset_isotherms(sample, self.misfit.offsets(rng))

    def replicate_config(self, config: dict) -> dict:
        """The config a replicate is identified with: for raw segments, the data's own
        chain shift factors as the start of each neighbour pair's Newton
        (``mastercurve.start_log10_aT``, ``tts`` module docstring, "Start").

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
