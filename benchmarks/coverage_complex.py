"""Benchmark: coverage of the 90 % bands on the thermorheologically complex virtual specimen.

The virtual complex specimen (data/reference/virtual_complex.yaml) has two relaxation
processes with shift laws of their own, so that no single a(T) superposes its isotherms
and it has no true log10 a(T). This script runs the realisations of
``benchmarks/coverage_kinked.py`` on it (the same protocol, T_ref = T_g = 85 degC, the
law chosen by AICc among those across T_g, the least-squares card, the DMA sweep over
30-140 degC, no strips, R of ``uncertainty.coverage.replicates``): new raw data with
noise seed ``seed + k``, the identification chain, R bootstrap replicates, bands judged
against the truth. Judged are E(t) at T_ref, E' and tan d of the sweep; log10 a(T) is not
(:func:`smpvisco.analysis.uncertainty.coverage_realisations.truth_values`).

For each realisation it also records what the chain's own checks say of the same raw
data (``consistency_<k>.json``): the shift step's selected law and reduced chi^2 (chain
and global), the shift law's model-form record
(the shift step's ``model_form``, :mod:`smpvisco.identification.shift.law_crossval`: Birge factor,
model-form sigma), the superposition check of
:func:`smpvisco.identification.consistency.consistency_checks` on the master curve (its
warnings and each isotherm's RMS distance from the model-free master curve), and the lines
the report would print above the bands
(:func:`smpvisco.reporting.reliability_lines.reliability_lines`).

Printed: the table of ``coverage_kinked.py`` (per quantity the 90 % bands' covered/points,
coverage and interval; pooled counts with Clopper-Pearson intervals), CPU seconds per
realisation, and a summary of the checks.

``--chain-factor F`` runs the same study on the truth with the chain modes' law F times the
segmental one (:func:`scaled_truth`; the shipped truth has 0.9), written beside the records:
how the bands and the checks depend on the size of the complexity. Use another ``--out``
for each factor.

    OPENBLAS_NUM_THREADS=1 nice -n 19 .venv/bin/python benchmarks/coverage_complex.py --K 20
    OPENBLAS_NUM_THREADS=1 nice -n 19 .venv/bin/python benchmarks/coverage_complex.py --K 5 \
        --chain-factor 0.97 --out results/coverage_complex_0.97
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import yaml  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_identification import ROOT  # noqa: E402
from coverage_kinked import kinked_config, print_table, run_study  # noqa: E402

from smpvisco.analysis.uncertainty.coverage_realisations import (  # noqa: E402
    _raw_data,
    realisation_seeds,
)
from smpvisco.core.io import atomic_write_json, atomic_write_text  # noqa: E402
from smpvisco.identification.chain import shift_data  # noqa: E402
from smpvisco.identification.consistency import consistency_checks  # noqa: E402
from smpvisco.reporting.reliability_lines import reliability_lines  # noqa: E402
from smpvisco.synthetic import truth_file  # noqa: E402

TRUTH = ROOT / "data/reference/virtual_complex.yaml"


def scaled_truth(factor: float, out: Path) -> Path:
    """``virtual_complex.yaml`` with the chain modes' law ``factor`` times the segmental one
    (Ea and C1 scaled, T_g and C2 kept), written to ``out/truth.yaml``: how the study's
    figures depend on the difference between the two laws (0.9 in the shipped truth)."""
    raw = yaml.safe_load(TRUTH.read_text())
    segmental, chain = (p["shift"] for p in raw["processes"])
    chain.update(Ea=factor * segmental["Ea"], C1=factor * segmental["C1"])
    raw["description"] = f"virtual_complex.yaml with the chain modes' law {factor:g} x segmental"
    path = out / "truth.yaml"
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, yaml.safe_dump(raw, sort_keys=False))
    return path


def checks(cfg, seed: int, truth=TRUTH) -> dict:
    """The shift step's fit and the superposition check on realisation ``seed``'s data."""
    spec = truth_file.load_truth(truth)
    segments, _ = _raw_data(spec, cfg, seed)
    shifted = shift_data(segments, cfg, source=f"realisation {seed}")
    record, _ = consistency_checks(master_curve=shifted.master_curve)
    # the shift step's own model-form record (with the chain's covariance)
    shift_fit, metrics = shifted.shift_fit, shifted.metrics
    return {
        "seed": int(seed),
        "selected_law": shift_fit["selected"],
        "chain_chi2_reduced": metrics.get("chain_chi2_reduced"),
        "global_chi2_reduced": metrics.get("global_chi2_reduced"),
        "birge_factor": metrics.get("birge_factor"),
        "shift_law_model_form_sigma": metrics.get("shift_law_model_form_sigma"),
        "shift_law_model_form_dominates": metrics.get("shift_law_model_form_dominates"),
        "warnings": record["warnings"],
        "reliability_lines": reliability_lines({"mastercurve": metrics, "consistency": record}),
        "isotherm_rms_log10": {
            f"{r['temperature_C']:.0f}": r["rms_log10"] for r in record["isotherm_residuals"]
        },
    }


def _checks_summary(records: list[dict]) -> None:
    laws = sorted({r["selected_law"] for r in records})
    warned = sum(bool(r["warnings"]) for r in records)
    chi2 = np.array([r["global_chi2_reduced"] for r in records], dtype=float)
    rms = np.array([max(r["isotherm_rms_log10"].values()) for r in records])
    birge = np.array([r["birge_factor"] for r in records], dtype=float)
    sigma = np.array([r["shift_law_model_form_sigma"] for r in records], dtype=float)
    dominates = sum(bool(r["shift_law_model_form_dominates"]) for r in records)
    lines = sum(bool(r["reliability_lines"]) for r in records)
    print(
        f"checks: law {laws}; superposition warnings in {warned} of {len(records)}; "
        f"global chi2_red {np.min(chi2):.2f}-{np.max(chi2):.2f} (median {np.median(chi2):.2f}); "
        f"largest isotherm RMS {np.min(rms):.4f}-{np.max(rms):.4f} decades"
    )
    print(
        f"  Birge factor {np.min(birge):.2f}-{np.max(birge):.2f}; law model-form sigma "
        f"{np.min(sigma):.4f}-{np.max(sigma):.4f} decades, dominating the factors' noise in "
        f"{dominates}; report reliability lines in {lines} of {len(records)}"
    )
    kinds = sorted({line.split(":")[0][:60] for r in records for line in r["reliability_lines"]})
    print(f"  their kinds: {kinds}")
    worst = max(records, key=lambda r: max(r["isotherm_rms_log10"].values()))
    ranked = sorted(worst["isotherm_rms_log10"].items(), key=lambda kv: -kv[1])[:4]
    print(f"  seed {worst['seed']}, largest isotherm RMS (degC: decades): {ranked}")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--K", type=int, default=20, help="realisations")
    parser.add_argument("--replicates", type=int, default=None, help="R (default: config)")
    parser.add_argument("--out", type=Path, default=ROOT / "results/coverage_complex")
    parser.add_argument(
        "--chain-factor",
        type=float,
        default=None,
        help="the chain modes' law as this factor times the segmental one (default: the file's)",
    )
    args = parser.parse_args(argv)
    cfg = kinked_config(TRUTH)
    replicates = args.replicates or int(cfg["uncertainty"]["coverage"]["replicates"])
    truth = TRUTH if args.chain_factor is None else scaled_truth(args.chain_factor, args.out)
    realisations = run_study(cfg, args.K, replicates, args.out, truth)
    print_table(realisations, "fixed")
    records = []
    for k in range(args.K):
        path = args.out / f"consistency_{k}.json"
        if not path.exists():
            seed = realisation_seeds(cfg["uncertainty"]["coverage"], k)[0]
            atomic_write_json(path, checks(cfg, seed, truth))
        records.append(json.loads(path.read_text()))
    _checks_summary(records)


if __name__ == "__main__":
    main()
