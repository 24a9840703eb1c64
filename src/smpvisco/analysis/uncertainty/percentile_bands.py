"""Percentile bands over the bootstrap replicates and their flat metrics.

The bands are central percentile intervals of the replicates at the configured levels. They
carry the data's noise only; the card's own deterministic errors are added by
:mod:`smpvisco.analysis.uncertainty.total_bands`.
"""

from __future__ import annotations

import warnings

import numpy as np

from smpvisco.core.errors import InputError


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
# noise with probability close to its level, where the linear positions p (R - 1) + 1
# fall short of it. Below the first or above the last draw the band stops at the extreme
# replicate. The coverages of both choices are in docs/uncertainty.md.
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
