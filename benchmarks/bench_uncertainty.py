"""Benchmark: the cost of R bootstrap replicates per stage, as CPU time per replicate.

The three stages a replicate goes through in the workflow, each timed on the shipped data
with the package calls the scripts make (no Snakemake start-up):

* identification (``bootstrap_identification``): noise draw, shift, spectrum, staircase;
* sweep (``uncertainty_bands``): E' and tan d of the replicate's card on the DMA grid;
* strips (``simulate_replicate_strips``): every strip protocol of the config on the card.

Also the per-run costs that do not scale with R: the refined and the least-squares card
and their strip runs (the total bands). CPU time is the process time of this single
thread (OPENBLAS_NUM_THREADS=1), so it is what one core spends; the projected wall time
on 2 cores assumes the replicate jobs share the two cores evenly.

    .venv/bin/python benchmarks/bench_uncertainty.py [--replicates 4] [--R 50 20]
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import yaml  # noqa: E402

from smpvisco.analysis.uncertainty import card_references, replicate_predictions, replicate_runs  # noqa: E402
from smpvisco.analysis.uncertainty.strip_bands import strip_predictions  # noqa: E402
from smpvisco.identification.chain import identify, master_curve_arrays  # noqa: E402
from smpvisco.identification.dataset import load_dataset  # noqa: E402
from smpvisco.mechanics.protocols import protocols_from_config  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]


def cpu(call):
    """(result, CPU seconds) of ``call()``."""
    start = time.process_time()
    out = call()
    return out, time.process_time() - start


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=4, help="replicates timed")
    parser.add_argument("--R", type=int, nargs="+", default=[50, 20], help="R to project")
    args = parser.parse_args(argv)
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    options = {**config["dataset"], **config["ingest"]}
    segments, report = load_dataset(ROOT / config["dataset"]["path"], "segments", options)
    base = identify(segments, config)
    log10_t, log10_E = master_curve_arrays(base)
    grid = replicate_predictions.PredictionGrid.from_config(config, (log10_t.min(), log10_t.max()))
    recovery = config["recovery"]
    settings = {
        "step_control": recovery.get("step_control", {}),
        "metrics": recovery["metrics"],
        "dual_pairs": {"separation": recovery["dual_separation"], "merge": recovery["dual_merge"]},
        "dual_threshold_strain": recovery["dual_threshold_strain"],
        "dual_measure": recovery["dual_measure"],
    }
    protocols = protocols_from_config(config["protocols"])
    n = args.replicates

    draws, t_ident = cpu(
        lambda: replicate_runs.run_replicates(
            segments, report, config, grid.log10_t, range(n), seed=config["uncertainty"]["seed"]
        )
    )
    _, t_sweep = cpu(lambda: [replicate_predictions.with_sweep(d, grid) for d in draws])
    _, t_strips = cpu(lambda: [strip_predictions(d["card"], protocols, settings) for d in draws])
    per = {"identification": t_ident / n, "sweep": t_sweep / n, "strips": t_strips / n}

    master = (log10_t, log10_E, base.shift.shift_function, base.poly)
    factor = config["uncertainty"]["refined_terms_factor"]
    refined, t_refined = cpu(lambda: card_references.refined_card(*master, config, factor))
    least_squares, t_lsq = cpu(lambda: card_references.least_squares_card(*master, config))
    others = (refined, least_squares)
    _, t_other_strips = cpu(
        lambda: [strip_predictions(c.to_dict(), protocols, settings) for c in others]
    )

    print(f"shipped data, {n} replicates timed, {len(protocols)} strip protocols")
    print("CPU time per replicate:")
    for stage, seconds in per.items():
        print(f"  {stage:15s} {seconds:7.2f} s")
    print("once per run (total bands, independent of R):")
    print(f"  refined card     {t_refined:7.2f} s")
    print(f"  least-squares    {t_lsq:7.2f} s")
    print(f"  their strip runs {t_other_strips:7.2f} s")
    strip_r = config["uncertainty"]["strips"]["replicates"]
    for R in args.R:
        stages = {
            "identification": R * per["identification"],
            "sweep": R * per["sweep"],
            "strips": min(R, strip_r) * per["strips"],
        }
        total = sum(stages.values())
        parts = ", ".join(f"{k} {v:.0f} s" for k, v in stages.items())
        print(
            f"R = {R} (strips on {min(R, strip_r)}): CPU {total:.0f} s ({parts}); "
            f"about {total / 2:.0f} s wall on 2 cores"
        )


if __name__ == "__main__":
    main()
