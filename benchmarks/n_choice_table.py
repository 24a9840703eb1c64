"""N chosen on each shipped and example dataset, RMS at that N against the noise, roughness.

For each config it builds the least-squares card as the workflow does
(:func:`smpvisco.identification.card_choice.card_from_config`, ``prony_least_squares.card:
true``) with N chosen by the ``target`` criterion and by the discrepancy principle, and the
smooth (Tikhonov) card with lambda by GCV and by the L-curve, and prints one markdown table
(docs/method.md holds its output):

- noise: the scatter of the measured points about the model-free master curve (the shifted
  segments for time-domain data, E' and E'' of the shifted sweeps for frequency data);
- N (grid) and the card's terms (zero terms dropped), RMS on the points the card is fitted
  to (log10 E of the master curve, or E' and E'' pooled);
- roughness of the card's G_i (:func:`smpvisco.identification.n_choice.roughness`), and for
  the smooth cards that of the same fit on the same dense grid without the penalty
  (lambda = 0): the roughness the penalty removes.

    .venv/bin/python benchmarks/n_choice_table.py [--config FILE ...]
"""

from __future__ import annotations

import argparse
import copy
import math
import os
import sys
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_identification import ROOT, ingested_and_shifted, load_config  # noqa: E402

from smpvisco.identification.card_choice import card_from_config  # noqa: E402
from smpvisco.identification.n_choice import roughness  # noqa: E402
from smpvisco.identification.shift.function import ShiftFunction  # noqa: E402
from smpvisco.identification.superposition import scatter_noise  # noqa: E402
from smpvisco.identification.tikhonov import tikhonov_relaxation, tikhonov_spectrum  # noqa: E402

CONFIGS = (
    "config.yaml",
    "tests/config.virtual_acrylate.yaml",
    "tests/config.virtual_wlf.yaml",
    "tests/config.virtual_wlf_master.yaml",
    "tests/config.virtual_nafion_paper_dma.yaml",
    "tests/config.virtual_nafion_frequency.yaml",
    "tests/config.pyvisco_eplexor.yaml",
    "tests/config.pyvisco_user_raw.yaml",
)
VARIANTS = (
    ("target", {"auto": {"criterion": "target"}}),
    ("discrepancy", {"auto": {"criterion": "discrepancy"}}),
    ("gcv", {"smooth": "gcv"}),
    ("lcurve", {"smooth": "lcurve"}),
)


def fitted_rms(metrics) -> float:
    """RMS on the points the card is fitted to: the master curve, or the sweeps' E'/E''."""
    fit_to = metrics.get("fit_to")
    if fit_to is None:
        return metrics["prony_rms_log10E"]
    if metrics.get("smooth"):
        return metrics["smooth_rms_log10_fitted"]
    s, loss = metrics["frequency_rms_log10_storage"], metrics["frequency_rms_log10_loss"]
    if fit_to == "both":
        return math.sqrt(0.5 * (s**2 + loss**2))
    return s if fit_to == "storage" else loss


def unpenalised_roughness(metrics, master, frequency, variant) -> float:
    """Roughness of the smooth card's fit with lambda = 0 (same points, same dense grid)."""
    section = variant["prony_least_squares"]
    per_decade = float(section["smooth_terms_per_decade"])
    if frequency is not None and len(frequency):
        fit_to = metrics["fit_to"]
        spec = tikhonov_spectrum(
            frequency["log10_omega_reduced"].to_numpy(float),
            frequency["log10_storage"].to_numpy(float),
            frequency["log10_loss"].to_numpy(float),
            channels=("storage", "loss") if fit_to == "both" else (fit_to,),
            per_decade=per_decade,
            lambdas=[0.0],
        )
    else:
        held = section.get("E_eq", "rule") == "rule"
        spec = tikhonov_relaxation(
            *master,
            per_decade=per_decade,
            margin_decades=float(variant["prony"].get("margin_decades", 0.0)),
            E_eq=metrics["E_eq"] if held else None,
            lambdas=[0.0],
        )
    return roughness(spec.E[spec.E > 0])


def dataset_rows(path) -> list[dict]:
    """One row per variant for the config at ``path`` (relative to the repository)."""
    cfg = load_config(ROOT / path)
    _, result = ingested_and_shifted(cfg)
    lt, lE = result.master_arrays
    fit = result.shift_fit
    shift = ShiftFunction.from_dict(fit[fit["selected"]])
    frequency = result.master_frequency
    rows = []
    for name, change in VARIANTS:
        variant = copy.deepcopy(cfg)
        section = variant["prony_least_squares"]
        section["card"] = True
        section.update({k: v for k, v in change.items() if k != "auto"})
        section["auto"] = {**section.get("auto", {}), **change.get("auto", {})}
        m = card_from_config(
            lt, lE, shift, cfg["mastercurve"]["T_ref"], config=variant, master_frequency=frequency
        ).metrics
        unpenalised = (
            unpenalised_roughness(m, (lt, lE), frequency, variant) if "smooth" in change else None
        )
        noise = m.get("n_terms_noise_log10")
        rows.append(
            {
                "dataset": cfg["dataset"]["name"],
                "domain": "frequency" if m.get("fit_to") else "time",
                "variant": name,
                "noise": scatter_noise(lt, lE) if noise is None else noise,
                "n_grid": m["n_terms_requested"],
                "n_card": m["n_terms"],
                "rms": fitted_rms(m),
                "roughness": m["card_roughness_log10"],
                "roughness_unpenalised": unpenalised,
                "lambda": m.get("smooth_lambda"),
            }
        )
    return rows


def markdown(rows) -> str:
    head = (
        "| dataset | domain | card | noise | N grid | card terms | RMS | RMS / noise "
        "| roughness G_i | without penalty |\n|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines = [
        f"| {r['dataset']} | {r['domain']} | {r['variant']} | {r['noise']:.4f} | {r['n_grid']} "
        f"| {r['n_card']} | {r['rms']:.4f} | {r['rms'] / r['noise']:.2f} | {r['roughness']:.3f} "
        + ("| |" if r["roughness_unpenalised"] is None else f"| {r['roughness_unpenalised']:.3f} |")
        for r in rows
    ]
    return head + "\n".join(lines)


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--config", nargs="*", default=list(CONFIGS))
    args = parser.parse_args(argv)
    rows = []
    for path in args.config:
        rows.extend(dataset_rows(path))
        print(f"done {path}", file=sys.stderr)
    print(markdown(rows))


if __name__ == "__main__":
    main()
