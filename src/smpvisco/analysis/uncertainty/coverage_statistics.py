"""Statistics of coverage estimates: intervals on a coverage, verdicts, calibrated references.

A coverage over K realisations is a binomial proportion (Clopper-Pearson interval) for
scalars and a realisation-bootstrap interval for curves; :func:`verdict` compares it with
the nominal level and :data:`ACCEPTANCE`. :func:`calibrated_percentile_coverage` and
:func:`rms_spread_of_normal_draws` give what a calibrated noise would score with R
replicates, by simulation of standard normal draws.
"""

from __future__ import annotations

import numpy as np

from smpvisco.analysis.uncertainty import percentile_bands

# the acceptance range for a 90 % band; other levels are judged against their
# nominal value only
ACCEPTANCE = {90: (0.80, 0.97)}


CONFIDENCE = 0.95  # of the interval on each coverage


BOOTSTRAP_DRAWS = 10000  # resamples of the realisations (curves' interval)


BOOTSTRAP_SEED = 0


def clopper_pearson(k: int, n: int, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Exact (Clopper-Pearson) interval of a binomial proportion, k successes of n.

    Parameters
    ----------
    k, n : int
        Realisations whose band covers the truth; realisations.
    confidence : float
        Two-sided confidence of the interval.

    Returns
    -------
    tuple of float
        Lower and upper limit; 0 and 1 at k = 0 and k = n.
    """
    from scipy.stats import beta

    alpha = 1.0 - confidence
    lo = 0.0 if k == 0 else float(beta.ppf(alpha / 2, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - alpha / 2, k + 1, n - k))
    return lo, hi


def realisation_bootstrap_interval(
    fractions, confidence: float = CONFIDENCE, *, draws: int = BOOTSTRAP_DRAWS
) -> tuple[float, float]:
    """Percentile interval of the mean of per-realisation fractions, resampling realisations.

    The points of one curve are judged on the same realisation and are correlated, so the
    K x points judgements are not binomial; the realisations are independent, so resampling
    them (with a fixed seed) keeps the correlation inside each.

    Parameters
    ----------
    fractions : array_like
        Per realisation, the fraction of the curve's points whose band covers the truth.
    confidence : float
        Two-sided confidence of the interval.
    draws : int
        Bootstrap resamples.

    Returns
    -------
    tuple of float
    """
    fractions = np.asarray(fractions, dtype=float)
    rng = np.random.default_rng(BOOTSTRAP_SEED)
    picks = rng.integers(0, fractions.size, size=(int(draws), fractions.size))
    means = fractions[picks].mean(axis=1)
    alpha = 1.0 - confidence
    lo, hi = np.quantile(means, [alpha / 2, 1 - alpha / 2])
    return float(lo), float(hi)


def verdict(coverage: float, interval: tuple[float, float], pct: int) -> str:
    """The coverage against the nominal level and, for 90 % bands, the 80-97 % range.

    Parameters
    ----------
    coverage : float
        The measured coverage.
    interval : tuple of float
        Its confidence interval.
    pct : int
        The band's nominal level in percent.

    Returns
    -------
    str
        ``inside 80-97 %``; ``consistent with 0.90 (interval contains 0.90) but outside
        80-97 %``; ``inconsistent``. Levels without a range: ``consistent with 0.95
        (interval contains 0.95)`` or ``inconsistent``.
    """
    nominal = pct / 100.0
    consistent = interval[0] <= nominal <= interval[1]
    if pct in ACCEPTANCE:
        lo, hi = ACCEPTANCE[pct]
        if lo <= coverage <= hi:
            return f"inside {round(100 * lo)}-{round(100 * hi)} %"
        if consistent:
            return (
                f"consistent with {nominal:.2f} (interval contains {nominal:.2f}) but outside "
                f"{round(100 * lo)}-{round(100 * hi)} %"
            )
        return "inconsistent"
    return (
        f"consistent with {nominal:.2f} (interval contains {nominal:.2f})"
        if consistent
        else ("inconsistent")
    )


def calibrated_percentile_coverage(n: int, level: float, *, draws: int = 100_000) -> float:
    """Expected coverage of a central percentile band of ``n`` replicates whose spread is
    exactly the estimate's noise (normal errors, the replicates' quantiles as in
    :func:`smpvisco.analysis.uncertainty.percentile_bands.percentile_band`).

    The band contains the truth when the estimate's own error lies between the replicates'
    quantiles: a new draw between the empirical quantiles of ``n``, which with the
    positions p (n + 1) is close to ``level`` (0.91 at n = 30 for 90 %) except where the
    band stops at the extreme replicates (0.82 at n = 10).
    Monte Carlo with a fixed seed; its standard error is about 0.001.

    Parameters
    ----------
    n : int
        Replicates behind the band.
    level : float
        Nominal level of the band.
    draws : int
        Monte Carlo bands.

    Returns
    -------
    float
    """
    rng = np.random.default_rng([BOOTSTRAP_SEED, int(n)])
    replicates = rng.standard_normal((int(draws), int(n)))
    lo, hi = np.quantile(
        replicates,
        [0.5 - level / 2, 0.5 + level / 2],
        axis=1,
        method=percentile_bands.QUANTILE_METHOD,
    )
    new = rng.standard_normal(int(draws))
    return float(np.mean((lo <= new) & (new <= hi)))


# A point is bias-dominated when |median over realisations of (estimate - truth)| exceeds
# BIAS_DOMINATED_SD standard deviations of the estimate over realisations. Why 2: a
# calibrated 90 % noise band is the estimate +- 1.645 SD, and with a bias of b SD it
# contains the truth with probability Phi(1.645 - b) - Phi(-1.645 - b): 0.90 at b = 0,
# 0.50 at b = 1.645, 0.36 at b = 2, 0.13 at b = 2.5. Beyond 2 SD a noise band's coverage
# has collapsed below one half, and the error has the bias's sign in Phi(2) = 97.7 % of
# realisations, so whether the total band contains the truth is decided by whether its
# deterministic widening bounds the bias, the same way in nearly every realisation of one
# truth: a bound that holds or fails, not a coverage frequency.
BIAS_DOMINATED_SD = 2.0


def bias_in_noise_sds(errors) -> np.ndarray:
    """Per point, the estimate's bias in units of its noise.

    Parameters
    ----------
    errors : array_like
        Realisations x points: estimate - truth.

    Returns
    -------
    ndarray
        |median over realisations| / SD over realisations (``ddof=1``); NaN where both
        are 0 (a point fixed by construction) or there is one realisation.
    """
    errors = np.asarray(errors, dtype=float)
    if errors.shape[0] < 2:
        return np.full(errors.shape[1], np.nan)
    sd = np.std(errors, axis=0, ddof=1)
    median = np.abs(np.median(errors, axis=0))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where((sd == 0) & (median == 0), np.nan, median / sd)


def rms_spread_of_normal_draws(n: int, statistic: str, *, draws: int = 20_000) -> float:
    """Root mean square, over sets of ``n`` standard normal draws, of their 90 % half-width
    (quantiles as in the bands) or of their standard deviation (``ddof=1``).

    The half-width of 30 draws has an RMS of about 1.5, not 1.645; the SD's is 1 (its
    square is unbiased). Dividing an observed RMS spread by this scale gives an unbiased
    noise variance for normal errors. Monte Carlo with a fixed seed.

    Parameters
    ----------
    n : int
        Draws per set (the replicates behind a band).
    statistic : str
        ``halfwidth_90`` or ``sd``.
    draws : int
        Monte Carlo sets.

    Returns
    -------
    float
    """
    x = np.random.default_rng([BOOTSTRAP_SEED, int(n), 1]).standard_normal((int(draws), int(n)))
    if statistic == "halfwidth_90":
        lo, hi = np.quantile(x, [0.05, 0.95], axis=1, method=percentile_bands.QUANTILE_METHOD)
        spread = (hi - lo) / 2
    elif statistic == "sd":
        spread = np.std(x, axis=1, ddof=1)
    else:
        raise ValueError(f"unknown statistic {statistic!r}")
    return float(np.sqrt(np.mean(spread**2)))
