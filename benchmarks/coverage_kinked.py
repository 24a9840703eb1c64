"""Benchmark: coverage of the 90 % bands on the virtual kinked specimen over K realisations.

The virtual kinked specimen (data/reference/virtual_kinked.yaml: Arrhenius below 85 degC,
WLF above) has no raw data shipped and no protocols of its own for the strips, so the
workflow's ``coverage`` target (built for the dataset of the run) does not apply; this
script runs the same realisations in one process
(:func:`smpvisco.analysis.uncertainty.coverage_realisations.realisation`: new raw data with
noise seed ``seed + k``, the identification chain, R bootstrap replicates, bands judged
against the truth) with the config.yaml sections set for this specimen (T_ref = T_g = 85
degC, the law chosen by AICc among those across T_g, the DMA sweep over its protocol's
30-140 degC, the least-squares card, the schema's default), no strips, and the replicate
count of the Nafion study (``uncertainty.coverage.replicates``). Realisations already
written to ``--out`` are read back, so a run can be resumed or extended; the table is
:func:`smpvisco.analysis.uncertainty.coverage_tables.coverage_table`.

``--truths fixed`` (the default): every realisation the truth file's specimen, new noise
only. ``--truths ensemble``: realisation k its own truth,
:func:`smpvisco.analysis.uncertainty.coverage_realisations.realisation_truth` with the
config's ``uncertainty.coverage.truth_perturbation`` (the spreads of the Nafion study; the
piecewise law's Ea and C1 scaled together, T_g kept:
:func:`smpvisco.synthetic.truth_ensemble.perturbed_truth`), so that the card's
deterministic error varies from one realisation to the next and a total band's coverage is
a frequency (docs/uncertainty.md). Use another ``--out`` for each mode: the records of one
are not those of the other.

Printed: per quantity the 90 % bands' covered/points, coverage and 95 % interval, the
row's regime (bias- or noise-dominated) and for a total band the median tightness
|card - truth| / total_error at its bias-dominated points; pooled
over all judged points, inside/total with its Clopper-Pearson interval (the points of one
realisation are correlated: the per-quantity bootstrap intervals are the honest ones); CPU
seconds per realisation.

    OPENBLAS_NUM_THREADS=1 nice -n 19 .venv/bin/python benchmarks/coverage_kinked.py --K 20
    OPENBLAS_NUM_THREADS=1 nice -n 19 .venv/bin/python benchmarks/coverage_kinked.py --K 24 \
        --truths ensemble --out results/coverage_kinked_ensemble
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_identification import ROOT, load_config  # noqa: E402

from smpvisco.analysis.uncertainty.coverage_realisations import (  # noqa: E402
    realisation,
    realisation_seeds,
    realisation_truth,
)
from smpvisco.analysis.uncertainty.coverage_statistics import clopper_pearson  # noqa: E402
from smpvisco.analysis.uncertainty.coverage_tables import (  # noqa: E402
    coverage_table,
    identified,
)
from smpvisco.core.io import atomic_write_json  # noqa: E402
from smpvisco.synthetic import truth_file  # noqa: E402

TRUTH = ROOT / "data/reference/virtual_kinked.yaml"


def kinked_config(truth=TRUTH) -> dict:
    """config.yaml with the sections a kinked-specimen realisation reads set for it (and for
    another truth of the same protocol and T_g, ``truth``)."""
    cfg = load_config(ROOT / "config.yaml")
    spec = truth_file.load_truth(truth)
    cfg["dataset"] = {**cfg["dataset"], "name": spec.name, "temperature_sweep": None}
    cfg["mastercurve"] = {
        **cfg["mastercurve"],
        "T_ref": spec.T_ref,
        "T_g": 85.0,
        "selected_fit": "best",
    }
    cfg["dma"] = {**cfg["dma"], "T_min": 30.0, "T_max": 140.0}
    # the schema's default card: the paper's 28-term staircase of the Nafion has negative
    # moduli on this master curve, the least-squares card fits E(t) itself
    cfg["prony_least_squares"] = {**cfg["prony_least_squares"], "card": True}
    return cfg


def _run(cfg, k: int, replicates: int, out: Path, truth=TRUTH) -> tuple[dict, float]:
    path = out / f"realisation_{k}.json"
    coverage = cfg["uncertainty"]["coverage"]
    truths = coverage.get("truths", "fixed")
    if path.exists():
        result = json.loads(path.read_text())
        if result.get("truths", "fixed") != truths:
            raise SystemExit(f"{path} is of a {result.get('truths')} study, not {truths}")
        return result, float("nan")
    seed, bootstrap_seed = realisation_seeds(coverage, k)
    start = time.process_time()
    result = realisation(
        realisation_truth(truth, coverage, k),
        cfg,
        seed,
        replicates=replicates,
        bootstrap_seed=bootstrap_seed,
        refined_terms_factor=cfg["uncertainty"]["refined_terms_factor"],
        truths=truths,
    )
    cpu = time.process_time() - start
    atomic_write_json(path, result)
    return result, cpu


def _pooled(realisations, kind: str) -> tuple[int, int]:
    inside = total = 0
    for r in identified(realisations):
        for entry in r["covered"].values():
            values = np.asarray(entry.get(kind, []), dtype=float)
            values = values[np.isfinite(values)]
            inside += int(values.sum())
            total += int(values.size)
    return inside, total


def run_study(cfg, K: int, replicates: int, out: Path, truth=TRUTH) -> list[dict]:
    """K realisations (read back where ``out`` has them), with one line each."""
    out.mkdir(parents=True, exist_ok=True)
    realisations = []
    for k in range(K):
        result, cpu = _run(cfg, k, replicates, out, truth)
        realisations.append(result)
        state = " (identification stopped)" if "failed" in result else ""
        print(
            f"realisation {k}: {cpu:.0f} s CPU{state}"
            if np.isfinite(cpu)
            else f"realisation {k}: read{state}"
        )
        sys.stdout.flush()
    return realisations


def print_table(realisations: list[dict], truths: str) -> None:
    """The 90 % rows of the coverage table and the pooled counts (module docstring)."""
    rows = coverage_table(realisations)
    print(f"truths {truths}: K = {rows[0]['K']} judged, {rows[0]['failed']} failed")
    for row in rows:
        if not row["band"].endswith("_90"):
            continue
        tight = row.get("tightness_median", float("nan"))
        print(
            f"{row['quantity']:>28} {row['band']:>9}: {row['covered']:7.1f}/{row['K']} x "
            f"{row['points']} points, coverage {row['coverage_mean']:.3f} "
            f"[{row['interval_lo']:.3f}, {row['interval_hi']:.3f}] {row['regime']} "
            f"({row['bias_dominated_points']} bias-dominated"
            + (f", tightness {tight:.2f}" if np.isfinite(tight) else "")
            + f") {row['verdict']}"
        )
    for kind in ("noise_90", "total_90"):
        inside, total = _pooled(realisations, kind)
        lo, hi = clopper_pearson(inside, total)
        print(
            f"pooled {kind}: {inside}/{total} = {inside / max(total, 1):.3f} "
            f"(Clopper-Pearson [{lo:.3f}, {hi:.3f}])"
        )


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--K", type=int, default=20, help="realisations")
    parser.add_argument("--replicates", type=int, default=None, help="R (default: config)")
    parser.add_argument("--out", type=Path, default=ROOT / "results/coverage_kinked")
    parser.add_argument(
        "--truths", choices=("fixed", "ensemble"), default="fixed", help="one truth or drawn"
    )
    args = parser.parse_args(argv)
    cfg = kinked_config()
    cfg["uncertainty"] = {
        **cfg["uncertainty"],
        "coverage": {**cfg["uncertainty"]["coverage"], "truths": args.truths},
    }
    replicates = args.replicates or int(cfg["uncertainty"]["coverage"]["replicates"])
    realisations = run_study(cfg, args.K, replicates, args.out)
    print_table(realisations, args.truths)


if __name__ == "__main__":
    main()
