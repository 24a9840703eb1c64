"""Log-uniform resampling of a relaxation record and the noise of its samples.

Bins with edges at 10^(k / points_per_decade); within each bin the mean of log10 t and
the mean of log10 E (geometric means, exact for a power law, which is linear in log-log)
are one resampled point.  Averaging n raw samples reduces the noise by sqrt(n).  The
per-sample noise of log10 E is estimated from the scatter about a straight line fitted in
log-log within each bin holding >= 3 samples (pooled over the bins, n - 2 degrees of
freedom each).  From the same bins' scatter, :meth:`LogBins.noise_model` gives the noise as
the instrument makes it, a part relative to the stress and a part of fixed size (the force
resolution), fitted by maximum likelihood (:mod:`smpvisco.identification.noise_model`).

The resampling is a streaming reduction (:class:`LogBins`): samples are added chunk by
chunk, and a bin is reduced from all its samples in order once a later sample lies beyond
it, so every sum is the one over the whole record and the results do not depend on the
chunk size.  A record whose time is not ascending is binned at the end
(:class:`WholeRecord`).
"""

from __future__ import annotations

import math

import numpy as np

from smpvisco.identification.noise_model import NoiseModel, fit_noise_model


def _bin_index(x, points_per_decade: int):
    # The 1e-9 guards samples that sit exactly on an edge against log10 round-off.
    return np.floor(x * points_per_decade + 1e-9).astype(np.int64)


def _bin_sums(x, y, inverse, counts):
    """Bin means of x and y, and for the bins of >= 3 samples (``usable``) the squared
    residuals of y about the bin's straight line and their degrees of freedom."""
    x_mean = np.bincount(inverse, weights=x) / counts
    y_mean = np.bincount(inverse, weights=y) / counts
    dx = x - x_mean[inverse]
    dy = y - y_mean[inverse]
    sxy = np.bincount(inverse, weights=dx * dy)
    sxx = np.bincount(inverse, weights=np.square(dx, out=dx))
    syy = np.bincount(inverse, weights=np.square(dy, out=dy))
    usable = (counts >= 3) & (sxx > 0)
    ssr = syy[usable] - sxy[usable] ** 2 / sxx[usable]
    return x_mean, y_mean, ssr, int(np.sum(counts[usable] - 2)), usable


def _pooled_noise(ssr, dof: int) -> float:
    return math.sqrt(max(float(np.sum(ssr)), 0.0) / dof) if dof > 0 else float("nan")


def _bins_noise_model(y_mean, counts, ssr, usable) -> NoiseModel | None:
    """The relative + absolute noise model from the usable bins' residuals."""
    return fit_noise_model(10.0 ** y_mean[usable], ssr, counts[usable] - 2)


class LogBins:
    """:func:`log_resample` as a streaming reduction over samples in ascending time.

    :meth:`add` takes the samples chunk by chunk.  A bin is reduced once a later sample
    lies beyond it, from all its samples in their order, so every sum is accumulated
    exactly as over the whole record and the result does not depend on where the chunks
    end; the samples of the bin still open at the end of a chunk are carried to the next
    (at most one bin: about 11 % of a uniformly sampled record at 20 points per decade).
    """

    def __init__(self, points_per_decade: int):
        self.points_per_decade = points_per_decade
        self._open = (np.empty(0), np.empty(0))  # log10 t, log10 E of the open bin
        self._open_bin = None
        self._closed = []  # (x_mean, y_mean, counts, ssr, usable) of reduced runs of bins
        self._dof = 0

    def add(self, time_s, modulus_MPa) -> None:
        """Add samples (time ascending, and later than every sample added before)."""
        x = np.log10(np.asarray(time_s, dtype=float))
        y = np.log10(np.asarray(modulus_MPa, dtype=float))
        self._add_binned(x, y, _bin_index(x, self.points_per_decade))

    def _add_binned(self, x, y, bins) -> None:
        if not bins.size:
            return
        if np.any(bins[1:] < bins[:-1]) or (
            self._open_bin is not None and bins[0] < self._open_bin
        ):
            raise ValueError("LogBins.add: samples must come in ascending time")
        if self._open_bin is not None:
            x = np.concatenate((self._open[0], x))
            y = np.concatenate((self._open[1], y))
            bins = np.concatenate((np.full(self._open[0].size, self._open_bin), bins))
        last = int(np.searchsorted(bins, bins[-1]))
        self._reduce(x[:last], y[:last], bins[:last])
        self._open, self._open_bin = (x[last:].copy(), y[last:].copy()), int(bins[-1])

    def _reduce(self, x, y, bins) -> None:
        if not bins.size:
            return
        starts = np.concatenate(([0], np.flatnonzero(bins[1:] != bins[:-1]) + 1))
        counts = np.diff(np.append(starts, bins.size))
        inverse = np.repeat(np.arange(counts.size), counts)
        x_mean, y_mean, ssr, dof, usable = _bin_sums(x, y, inverse, counts)
        self._closed.append((x_mean, y_mean, counts, ssr, usable))
        self._dof += dof

    def _close(self):
        """Reduce the open bin; the concatenated bin arrays (None without samples)."""
        if self._open_bin is not None:
            x, y = self._open
            self._reduce(x, y, np.full(x.size, self._open_bin))
            self._open, self._open_bin = (np.empty(0), np.empty(0)), None
        if not self._closed:
            return None
        return tuple(np.concatenate(c) for c in zip(*self._closed, strict=True))

    def result(self):
        """``(time_s, modulus_MPa, counts, noise)`` as :func:`log_resample` returns them."""
        closed = self._close()
        if closed is None:
            empty = np.empty(0)
            return empty, empty, np.empty(0, dtype=np.int64), float("nan")
        x_mean, y_mean, counts, ssr, _ = closed
        return 10.0**x_mean, 10.0**y_mean, counts, _pooled_noise(ssr, self._dof)

    def noise_model(self) -> NoiseModel | None:
        """The relative + absolute noise model of the samples added
        (:mod:`smpvisco.identification.noise_model`; None without a usable bin)."""
        closed = self._close()
        if closed is None:
            return None
        _, y_mean, counts, ssr, usable = closed
        return _bins_noise_model(y_mean, counts, ssr, usable)


def log_resample(time_s, modulus_MPa, points_per_decade: int):
    """Geometric-mean resampling on log-uniform bins (edges 10^(k / points_per_decade)).

    Returns (time_s, modulus_MPa, counts, noise), with ``noise`` the pooled per-sample
    standard deviation of log10 E about a straight line within each bin of >= 3 samples
    (NaN if there is no such bin).  Samples in ascending time go through :class:`LogBins`;
    others are binned with a sort of the bin indices.
    """
    return _log_resample_with_model(time_s, modulus_MPa, points_per_decade)[:4]


def _log_resample_with_model(time_s, modulus_MPa, points_per_decade: int):
    """:func:`log_resample` and, fifth, the samples' :class:`NoiseModel` (or None)."""
    x = np.log10(np.asarray(time_s, dtype=float))
    y = np.log10(np.asarray(modulus_MPa, dtype=float))
    bins = _bin_index(x, points_per_decade)
    if bins.size and np.all(bins[1:] >= bins[:-1]):
        resampler = LogBins(points_per_decade)
        resampler._add_binned(x, y, bins)
        return (*resampler.result(), resampler.noise_model())
    _, inverse, counts = np.unique(bins, return_inverse=True, return_counts=True)
    x_mean, y_mean, ssr, dof, usable = _bin_sums(x, y, inverse, counts)
    model = _bins_noise_model(y_mean, counts, ssr, usable)
    return 10.0**x_mean, 10.0**y_mean, counts, _pooled_noise(ssr, dof), model


class WholeRecord:
    """The kept samples of a record whose time is not ascending, binned at the end."""

    def __init__(self, points_per_decade: int):
        self.points_per_decade = points_per_decade
        self._parts = []

    def add(self, time_s, modulus_MPa) -> None:
        self._parts.append((time_s, modulus_MPa))

    def _binned(self):
        time_s, modulus_MPa = (np.concatenate(c) for c in zip(*self._parts, strict=True))
        return _log_resample_with_model(time_s, modulus_MPa, self.points_per_decade)

    def result(self):
        return self._binned()[:4]

    def noise_model(self) -> NoiseModel | None:
        return self._binned()[4]
