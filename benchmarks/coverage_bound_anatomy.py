"""Benchmark: what sets the coverage of a total band, from the records of a coverage study.

A total band is the noise band widened on each side by the card's deterministic error
estimate w (``total_error``), so its margin is the noise band's margin plus w
(``coverage_judging.band_margins``). Swapping w for another widening in that sum gives
the coverage the same realisations would have had with it, without rerunning them:

* ``w = 0``: the noise band;
* ``w = |mean error|``: the card's mean error over the K realisations, the deterministic
  part itself (known only from the truth; meaningful for one fixed truth, where every
  realisation has the same deterministic error, up to the mean of K noise draws);
* ``w = total_error``: the band as judged.

Per curve it also prints the median tightness |card - truth| / w at the bias-dominated
points (``coverage_statistics.BIAS_DOMINATED_SD``), the noise half-width and w in units of
the card's SD over the realisations, and the SD of w over the realisations against that
SD (how much of the card's own noise the estimate carries).

    .venv/bin/python benchmarks/coverage_bound_anatomy.py results/coverage_kinked
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from smpvisco.analysis.uncertainty.coverage_statistics import BIAS_DOMINATED_SD
from smpvisco.analysis.uncertainty.coverage_tables import identified

CURVES = ("log10_E", "storage_MPa", "tan_delta")


def anatomy(realisations: list[dict], key: str, kind: str = "90") -> dict:
    """The coverage of ``key``'s total band under other widenings (module docstring).

    Parameters
    ----------
    realisations : list of dict
        Judged coverage records (``point_error``, ``total_error``, ``margin``).
    key : str
        A curve (``log10_E``, ``storage_MPa``, ``tan_delta``).
    kind : str
        The level, ``90`` or ``95``.

    Returns
    -------
    dict
        ``noise``, ``exact_bias``, ``recorded`` (coverages), ``bias_dominated`` (points),
        ``tightness``, ``h_over_sd``, ``w_over_sd`` (medians over the bias-dominated
        points; NaN without them), ``w_sd_over_sd`` (median over all points).
    """
    err = np.array([r["point_error"][key] for r in realisations], dtype=float)
    w = np.array([r["total_error"][key] for r in realisations], dtype=float)
    noise = np.array([r["margin"][key][f"noise_{kind}"] for r in realisations], dtype=float)
    h = np.array([r["band_halfwidth_90"][key] for r in realisations], dtype=float)
    sd = err.std(axis=0, ddof=1)
    bias = np.abs(err.mean(axis=0))
    dominated = np.abs(np.median(err, axis=0)) / sd > BIAS_DOMINATED_SD
    with np.errstate(divide="ignore", invalid="ignore"):
        tight = np.abs(err[:, dominated]) / w[:, dominated]

    def median(values):
        values = np.asarray(values)[np.isfinite(values)]
        return float(np.median(values)) if values.size else float("nan")

    return {
        "noise": float(np.mean(noise >= 0)),
        "exact_bias": float(np.mean(noise + bias >= 0)),
        "recorded": float(np.mean(noise + w >= 0)),
        "bias_dominated": int(dominated.sum()),
        "points": int(dominated.size),
        "tightness": median(tight),
        "h_over_sd": median(h.mean(axis=0)[dominated] / sd[dominated]),
        "w_over_sd": median(w.mean(axis=0)[dominated] / sd[dominated]),
        "w_sd_over_sd": median(w.std(axis=0, ddof=1) / sd),
    }


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path, help="directory of realisation_<k>.json records")
    args = parser.parse_args(argv)
    paths = sorted(args.out.glob("realisation_*.json"), key=lambda p: int(p.stem.split("_")[1]))
    realisations = identified([json.loads(p.read_text()) for p in paths])
    truths = realisations[0].get("truths", "fixed")
    print(f"{args.out}: K = {len(realisations)} judged, truths {truths}")
    for key in CURVES:
        a = anatomy(realisations, key)
        print(
            f"{key:>12}: 90 % coverage with w = 0 {a['noise']:.3f}, w = |mean error| "
            f"{a['exact_bias']:.3f}, w = total_error {a['recorded']:.3f}; "
            f"{a['bias_dominated']} of {a['points']} points bias-dominated: tightness "
            f"{a['tightness']:.2f}, h/SD {a['h_over_sd']:.2f}, w/SD {a['w_over_sd']:.2f}; "
            f"SD(w)/SD(error) {a['w_sd_over_sd']:.2f}"
        )
    if truths != "fixed":
        print("(an ensemble: the mean error over realisations is no deterministic part)")


if __name__ == "__main__":
    main()
