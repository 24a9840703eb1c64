"""The noise of log10 E of a raw relaxation segment as the instrument makes it.

A stress-relaxation test measures a force. Its error has two parts: one proportional to
the signal (the load cell's gain, the cross-section and the strain read-out, a fraction
s_rel of the stress) and one of fixed size (the force resolution, s_abs in units of the
modulus once divided by cross-section and hold strain). The modulus of one sample is then
E (1 + s_rel z_1) + s_abs z_2, and to first order

    var log10 E = (s_rel^2 + (s_abs / E)^2) / ln(10)^2.

One number per file (the pooled scatter about straight lines in the resampling bins,
``noise_log10E_sample``) describes the first part only: where the stress relaxes by
decades along a segment, the relative noise of the last points, where the force is
smallest, exceeds that of the first, and a single sigma is too large for the early points
and too small for the late ones.

Estimate. Each resampling bin j of n_j >= 3 samples gives the residual sum of squares
SSR_j about its straight line, with n_j - 2 degrees of freedom: for normal noise
SSR_j / (n_j - 2) is an unbiased estimate of v(E_j) with variance 2 v(E_j)^2 / (n_j - 2),
E_j the bin's geometric mean modulus. The two variances a = (s_rel / ln 10)^2 and
b = (s_abs / ln 10)^2 enter v = a + b / E^2 linearly, so the maximum-likelihood estimate
(the scaled chi-square likelihood of every bin) is the fixed point of weighted least
squares with weights (n_j - 2) / v_j^2 (Fisher scoring of a gamma model with identity
link), here with a and b kept non-negative. Its covariance is the inverse Fisher
information, sum_j (n_j - 2) / (2 v_j^2) x_j x_j^T with x_j = (1, 1 / E_j^2).

A steep stretch of a segment curves within a bin, and the straight line leaves part of
the curvature in SSR_j: the estimate is then biased high, as the pooled sigma is (by 4 %
in the relative variance on 0.2 + 500 exp(-(t / 5 s)^0.5) MPa sampled every 0.05 s up to
1000 s, 20 bins per decade).

Where the modulus hardly changes along a file (a glassy segment), a and b cannot be told
apart, but their sum at the file's own moduli, the only thing the bootstrap uses, is as
well determined as the pooled sigma. A per-bin estimate was not chosen: bins of 3-10
samples leave 1-8 degrees of freedom each (a relative standard error of 50-140 % per
bin), and the early bins hold fewer than 3 samples and would have none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

LN10 = math.log(10.0)
# Fisher scoring stops when no bin's variance changes by more than this fraction.
_TOLERANCE = 1e-12
_MAX_ITERATIONS = 100


@dataclass(frozen=True)
class NoiseModel:
    """var log10 E = (relative_sd^2 + (absolute_sd_MPa / E)^2) / ln(10)^2 per raw sample.

    ``covariance`` is that of the two variances (relative_sd / ln 10)^2 and
    (absolute_sd_MPa / ln 10)^2, from the Fisher information; ``bins`` and ``dof`` are
    the resampling bins and the degrees of freedom behind the estimate.
    """

    relative_sd: float
    absolute_sd_MPa: float
    covariance: np.ndarray
    bins: int
    dof: int

    @property
    def variances(self) -> np.ndarray:
        """(a, b) of var log10 E = a + b / E^2."""
        return np.array([self.relative_sd, self.absolute_sd_MPa]) ** 2 / LN10**2

    def sd_log10E(self, modulus_MPa) -> np.ndarray:
        """Standard deviation of log10 E of one raw sample at the modulus ``modulus_MPa``.

        Parameters
        ----------
        modulus_MPa : array_like
            Moduli (MPa).

        Returns
        -------
        ndarray
        """
        a, b = self.variances
        E = np.asarray(modulus_MPa, dtype=float)
        return np.sqrt(a + b / E**2)

    def to_dict(self) -> dict:
        """The JSON form of the ingest report (``noise_log10E_model``)."""
        return {
            "relative_sd": self.relative_sd,
            "absolute_sd_MPa": self.absolute_sd_MPa,
            "variance_covariance": self.covariance.tolist(),
            "bins": self.bins,
            "dof": self.dof,
        }

    @classmethod
    def from_dict(cls, d: dict) -> NoiseModel:
        """Inverse of :meth:`to_dict`."""
        return cls(
            relative_sd=float(d["relative_sd"]),
            absolute_sd_MPa=float(d["absolute_sd_MPa"]),
            covariance=np.asarray(d["variance_covariance"], dtype=float),
            bins=int(d["bins"]),
            dof=int(d["dof"]),
        )


def fit_noise_model(modulus_MPa, ssr, dof) -> NoiseModel | None:
    """Maximum-likelihood relative and absolute noise from the bins' residuals (module
    docstring).

    Parameters
    ----------
    modulus_MPa : array_like
        Geometric mean modulus of each bin (MPa).
    ssr : array_like
        Residual sum of squares of log10 E about the bin's straight line in log-log.
    dof : array_like
        Its degrees of freedom (samples in the bin - 2), each >= 1.

    Returns
    -------
    NoiseModel or None
        None when no bin has a degree of freedom.
    """
    E = np.asarray(modulus_MPa, dtype=float)
    ssr = np.maximum(np.asarray(ssr, dtype=float), 0.0)
    dof = np.asarray(dof, dtype=float)
    if not dof.size or dof.sum() <= 0:
        return None
    s2 = ssr / dof
    design = np.column_stack([np.ones_like(E), 1.0 / E**2])
    scale = np.max(design, axis=0)  # columns of order one for the NNLS solve
    x = design / scale
    pooled = max(float(ssr.sum() / dof.sum()), np.finfo(float).tiny)
    v = np.full(E.size, pooled)
    coef = np.array([pooled, 0.0])
    # imported here, not at the top: the jobs that only read a noise model skip scipy.optimize
    from scipy.optimize import nnls

    for _ in range(_MAX_ITERATIONS):
        root_w = np.sqrt(dof) / v
        scaled, _ = nnls(x * root_w[:, None], s2 * root_w)
        coef = scaled / scale
        new_v = np.maximum(design @ coef, np.finfo(float).tiny)
        converged = np.max(np.abs(new_v - v) / v) <= _TOLERANCE
        v = new_v
        if converged:
            break
    information = (design * (dof / (2.0 * v**2))[:, None]).T @ design
    covariance = np.linalg.pinv(information)
    relative, absolute = LN10 * np.sqrt(coef)
    return NoiseModel(
        relative_sd=float(relative),
        absolute_sd_MPa=float(absolute),
        covariance=covariance,
        bins=int(E.size),
        dof=int(dof.sum()),
    )
